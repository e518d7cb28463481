# shapekit workflow configuration (docs/pipeline.md, "Many models"). Relative paths are relative to the
# folder snakemake runs in. Override any key with --configfile FILE or --config key=value.

# Inputs, in ApolloCar3D's layout (`shapekit synth --out demo/input` writes this one).
cad: demo/input/car_models_json        # folder of CAD models, one per row of car_models.csv
models: demo/input/car_models.csv
annotations: demo/input/keypoints_vote.json
intrinsics: demo/input/camera_intrinsic.json

# Outputs.
out: workflow-out/bundle          # the shape bundle (what `shapekit build --out` writes)
work: workflow-out/work           # one shard folder per model (cars/NAME), the jobs' logs
report: workflow-out/report       # `shapekit inspect`'s HTML report; "" for none

shapekit: ""                      # the CLI; "": build/bin/shapekit of this checkout if built, else on PATH

# `shapekit build`'s options, passed unchanged to every job (null: build's default). Same options give the
# same bundle as `shapekit build` on one machine.
options:
  template: null
  schedule: default
  views: null
  eval: default
  clusters: null
  restarts: null
  normalization: null
  max_components: null
  explained_variance: null
  split: null
  gsnet: null

# Build the bundle from the models that converted; failed ones are listed in manifest.json with their error.
allow_failures: false

# Resources, so a scheduler can pack the jobs. runtime in minutes; timeout_s kills one model's conversion.
resources:
  convert:
    threads: 1          # one model per job, its views serial (as `build` converts each car on one thread)
    mem_mb: 1000
    runtime: 30
    timeout_s: 1200
  gather:               # clustering, PCA, landmarks (one job each, serial steps over all models)
    threads: 1
    mem_mb: 4000
    runtime: 60
  report:
    threads: 1
    mem_mb: 2000
    runtime: 30
