#!/usr/bin/env bash
# Converts all 79 ApolloCar3D CAD models with `shapekit deform` on both cores, prints the wall time and a
# summary of the per-car JSON files, then evaluates the result and GSNet's release with `shapekit eval`.
#
#   scripts/convert_all.sh [OUT_DIR] [extra shapekit deform flags, e.g. --reference]
#   BUILD=other-build-folder scripts/convert_all.sh out/deform-default
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD:-$root/build}
shared=${SHAPEKIT_SHARED_DIR:-$root/../shared}
out=${1:-$root/out/deform}
shift $(( $# > 0 ? 1 : 0 ))
cli="$build/bin/shapekit"

start=$(date +%s.%N)
status=0
"$cli" deform --cad "$shared/data/apollocar3d/car_models_json" --out "$out" --threads 2 "$@" || status=$?
end=$(date +%s.%N)
echo "wall time: $(echo "$end - $start" | bc) s (deform exit status $status)"

/usr/bin/python3 - "$out" <<'PY'
import json, pathlib, statistics, sys
rows = [json.loads(p.read_text()) for p in sorted(pathlib.Path(sys.argv[1]).glob("*.json"))]
if rows:
    t = [r["seconds"] for r in rows]
    q = [r["quality"] for r in rows]
    print(f"cars: {len(rows)}  per-car seconds: median {statistics.median(t):.2f}, max {max(t):.2f}")
    print(f"train IoU: mean {statistics.mean(x['train_iou'] for x in q):.4f}, min {min(x['train_iou'] for x in q):.4f}")
    print(f"flipped faces: total {sum(x['flipped_faces'] for x in q)}, cars with any {sum(x['flipped_faces'] > 0 for x in q)}")
    print(f"self-intersections: total {sum(x['self_intersections'] for x in q)}, cars with any {sum(x['self_intersections'] > 0 for x in q)}")
    print(f"closed: {sum(bool(x['closed']) for x in q)} of {len(q)}")
PY

"$cli" eval --cad "$shared/data/apollocar3d/car_models_json" --meshes "$out"
"$cli" eval --cad "$shared/data/apollocar3d/car_models_json" --meshes "$shared/reference/gsnet-release/car_deform_result" \
  --models "$shared/data/apollocar3d/car_models.csv" --scale 2.857142857142857
exit $status
