#!/usr/bin/env bash
# Evaluates GSNet's released meshes (all 79, files {id}.obj scaled by 0.35) against the ApolloCar3D CAD
# models with `shapekit eval`, both cores, and writes the per-car JSON (docs/evaluation.md has the figures).
#
#   scripts/eval_gsnet.sh [JSON_OUT] [extra shapekit eval flags]
#   BUILD=other-build-folder scripts/eval_gsnet.sh out/eval-gsnet.json
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD:-$root/build}
shared=${SHAPEKIT_SHARED_DIR:-$root/../shared}
json=${1:-$root/out/eval-gsnet.json}
shift $(( $# > 0 ? 1 : 0 ))

time "$build/bin/shapekit" eval \
  --cad "$shared/data/apollocar3d/car_models_json" \
  --meshes "$shared/reference/gsnet-release/car_deform_result" \
  --models "$shared/data/apollocar3d/car_models.csv" \
  --scale 2.857142857142857 \
  --threads 2 \
  --json "$json" "$@"
