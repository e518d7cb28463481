#!/usr/bin/env bash
# The symmetric conversion's mirror plane (docs/conversion.md, "The sagittal plane"): `shapekit deform
# --mirror-plane box` against `--mirror-plane search` (the default) on the same cars, ROUNDS alternating runs
# of each on one thread, then `shapekit eval` (100 views, 20 000 samples, flipped faces against the template)
# on the last run of each, and per car the plane used, its distance from the box centre and the CAD's
# robust mirror distance there (the conversion record's quality.mirror_plane).
#
#   scripts/mirror_plane_benchmark.sh OUT_DIR CAD_DIR [ROUNDS] [extra shapekit deform flags]
#   e.g. CAD_DIR = a folder with the 8 test cars' .json (links into ../shared/data/apollocar3d/car_models_json)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cli="${BUILD:-$root/build}/bin/shapekit"
out=$1 cad=$2 rounds=${3:-1}
shift $(( $# > 3 ? 3 : $# ))
mkdir -p "$out"
"$cli" template --out "$out/template.obj" > /dev/null
for r in $(seq 1 "$rounds"); do
  for mode in box search; do
    rm -rf "$out/$mode"
    start=$(date +%s.%N)
    "$cli" deform --cad "$cad" --out "$out/$mode" --threads 1 --mirror-plane "$mode" "$@" > "$out/$mode.log" 2>&1
    end=$(date +%s.%N)
    echo "round $r mirror plane $mode: wall $(echo "$end - $start" | bc) s" | tee -a "$out/walls.txt"
  done
done
for mode in box search; do
  echo "== mirror plane $mode"
  "$cli" eval --cad "$cad" --meshes "$out/$mode" --template "$out/template.obj" --json "$out/eval-$mode.json" \
    --threads 2 | tail -n 12
  grep "asymmetric CAD" "$out/$mode.log" || true
  /usr/bin/python3 - "$out/$mode" <<'PY'
import json, pathlib, sys
d = pathlib.Path(sys.argv[1])
cpu = 0.0
for js in sorted(d.glob("*.json")):
    rec = json.loads(js.read_text())
    p = rec["quality"]["mirror_plane"]
    cpu += rec["cpu_seconds"]
    print(f"  {js.stem:28s} plane {1000 * p['offset']:7.2f} mm, box centre {1000 * p['box_center']:7.2f} mm, "
          f"robust mirror distance {1000 * p['distance']:.2f} mm (box: {1000 * p['box_asymmetry'] * p['size']:.2f}), "
          f"far {100 * p['far_share']:.2f} %, CAD mirror IoU {rec['quality']['cad_mirror_iou']:.4f}")
print(f"  CPU s, sum over cars: {cpu:.1f}")
PY
done
