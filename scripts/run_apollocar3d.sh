#!/usr/bin/env bash
# The real workload: ApolloCar3D's 79 CAD models → shape bundle → report, compared with GSNet's release.
#
#   scripts/run_apollocar3d.sh [extra shapekit build options...]
#
# Environment (defaults in brackets):
#   SHAPEKIT  the CLI                                    [build/bin/shapekit]
#   APOLLO    ApolloCar3D folder                         [../shared/data/apollocar3d]
#   GSNET     GSNet's release, compared when present     [../shared/reference/gsnet-release]
#   OUT       output folder (bundle/ and report/)        [out/apollocar3d]
#   SCHEDULE  conversion schedule (quick, default, reference, RES:SIGMA:ITERS,...)   [default]
#   EVAL      evaluation preset (quick, default)         [default]
# The build is resumable: rerun the same command after an interruption and finished cars are skipped.
# docs/pipeline.md has the measured times and the sharded variant (GNU parallel, Slurm).
set -euo pipefail

SHAPEKIT=${SHAPEKIT:-build/bin/shapekit}
APOLLO=${APOLLO:-../shared/data/apollocar3d}
GSNET=${GSNET:-../shared/reference/gsnet-release}
OUT=${OUT:-out/apollocar3d}
SCHEDULE=${SCHEDULE:-default}
EVAL=${EVAL:-default}

for f in car_models.csv camera_intrinsic.json keypoints_vote.json car_models_json; do
  [[ -e "$APOLLO/$f" ]] || { echo "run_apollocar3d.sh: $APOLLO/$f not found (set APOLLO)" >&2; exit 1; }
done
[[ -x "$SHAPEKIT" ]] || { echo "run_apollocar3d.sh: $SHAPEKIT not found (build first, or set SHAPEKIT)" >&2; exit 1; }

compare=()
if [[ -d "$GSNET/car_deform_result" ]]; then compare=(--gsnet "$GSNET"); fi

"$SHAPEKIT" build \
  --cad "$APOLLO/car_models_json" --models "$APOLLO/car_models.csv" \
  --annotations "$APOLLO/keypoints_vote.json" --intrinsics "$APOLLO/camera_intrinsic.json" \
  --schedule "$SCHEDULE" --eval "$EVAL" "${compare[@]}" --out "$OUT/bundle" "$@"
"$SHAPEKIT" inspect "$OUT/bundle" --out "$OUT/report"
echo "report: $OUT/report/index.html"
