#!/usr/bin/env bash
# Wall time of workflow/Snakefile (snakemake --cores CORES) against `shapekit build --threads CORES` on the
# same input and options, and the per-job overhead the workflow adds (docs/pipeline.md, "Measured").
#
# Usage: scripts/bench_workflow.sh OUT N [SCHEDULE]      procedural set of N >= 2 models (shapekit synth --cars N;
#                                                       the PCA's leave-one-out needs two)
#        scripts/bench_workflow.sh OUT apollocar3d [SCHEDULE]   the 79 ApolloCar3D models in ../shared
# Env: CORES (2), SHAPEKIT (build/bin/shapekit), SHAPEKIT_SHARED_DIR (../shared).
# Prints one line per measurement; the bundles stay under OUT.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$1 set=$2 schedule=${3:-default}
cores=${CORES:-2}
sk=$(realpath "${SHAPEKIT:-build/bin/shapekit}")
shared=$(realpath "${SHAPEKIT_SHARED_DIR:-../shared}")
mkdir -p "$out"
out=$(realpath "$out")
if [[ $set == apollocar3d ]]; then
  in=$shared/data/apollocar3d
else
  in=$out/input
  [[ -d $in ]] || "$sk" synth --out "$in" --cars "$set" >/dev/null
fi
snakefile=$PWD/workflow/Snakefile
clusters=()  # fewer than 4 models: one cluster per model
[[ $set =~ ^[0-9]+$ && $set -lt 4 ]] && clusters=(--clusters "$set")
cat >"$out/config.yaml" <<EOF
cad: $in/car_models_json
models: $in/car_models.csv
annotations: $in/keypoints_vote.json
intrinsics: $in/camera_intrinsic.json
out: $out/workflow/bundle
work: $out/workflow/work
report: ""
shapekit: $sk
options: {schedule: $schedule, eval: default, clusters: ${clusters[1]:-null}}
EOF
seconds() {
  local t0=$(date +%s.%N)
  "$@" >"$out/last.log" 2>&1 || { echo "failed: $* (see $out/last.log)" >&2; exit 1; }
  echo "$(date +%s.%N) - $t0" | bc
}

t_build=$(seconds "$sk" build --cad "$in/car_models_json" --models "$in/car_models.csv" \
  --annotations "$in/keypoints_vote.json" --intrinsics "$in/camera_intrinsic.json" --schedule "$schedule" \
  --eval default "${clusters[@]}" --threads "$cores" --out "$out/build" --quiet)
echo "build: $t_build s"
(cd "$out" && t=$(seconds snakemake -s "$snakefile" --configfile config.yaml --cores "$cores") && echo "workflow: $t s")
# Every conversion job again, each finding its conversion and evaluation done (build's cache): what a job
# costs beyond its work. Then the whole-set jobs again on a finished bundle.
n=$(($(wc -l <"$in/car_models.csv") - 1))
(cd "$out" && t=$(seconds snakemake -s "$snakefile" --configfile config.yaml --cores "$cores" --forcerun convert \
  --until convert) && echo "$n conversion jobs, all cached: $t s")
(cd "$out" && t=$(seconds snakemake -s "$snakefile" --configfile config.yaml --cores "$cores" --forcerun cluster) &&
  echo "whole-set jobs (cluster, pca, landmarks) on a finished bundle: $t s")
python3 - "$out/build" "$out/workflow/bundle" <<'EOF'
import hashlib, os, sys
def content(b):
    out = {}
    for root, _, files in os.walk(b):
        if os.path.relpath(root, b).split(os.sep)[0] == "steps":
            continue
        for f in files:
            if f.endswith((".obj", ".npy")):
                out[os.path.relpath(os.path.join(root, f), b)] = hashlib.sha256(open(os.path.join(root, f), "rb").read()).hexdigest()
    return out
a, b = content(sys.argv[1]), content(sys.argv[2])
same = sum(a[k] == b.get(k) for k in a)
print(f"identical .obj/.npy files: {same} of {len(a)} (workflow has {len(b)})")
EOF
