#!/usr/bin/env bash
# The symmetric conversion's mirror plane (docs/conversion.md, "The sagittal plane"): scripts/speed_benchmark.sh
# with `--mirror-plane box` as OLD (OUT_DIR/old) and `--mirror-plane search`, the default, as NEW
# (OUT_DIR/new), the same binary and extra flags on both, then per car the plane used, its distance from the
# box centre and the CAD's robust mirror distance there (the conversion record's quality.mirror_plane).
#
#   scripts/mirror_plane_benchmark.sh OUT_DIR CAD_DIR [ROUNDS] [extra shapekit deform flags]
#   e.g. CAD_DIR = a folder with the 8 test cars' .json (links into ../shared/data/apollocar3d/car_models_json)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cli="${BUILD:-$root/build}/bin/shapekit"
out=$1 cad=$2 rounds=${3:-1}
shift $(( $# > 3 ? 3 : $# ))
OLD_FLAGS="--mirror-plane box $*" "$root/scripts/speed_benchmark.sh" "$out" "$cad" "$rounds" "$cli" "$cli" \
  --mirror-plane search "$@"
for which in old new; do
  echo "== mirror plane $([ "$which" = old ] && echo box || echo search)"
  grep "asymmetric CAD" "$out/$which.log" || true
  /usr/bin/python3 - "$out/$which" <<'PY'
import json, pathlib, sys
for js in sorted(pathlib.Path(sys.argv[1]).glob("*.json")):
    rec = json.loads(js.read_text())
    p = rec["quality"]["mirror_plane"]
    print(f"  {js.stem:28s} plane {1000 * p['offset']:7.2f} mm, box centre {1000 * p['box_center']:7.2f} mm, "
          f"robust mirror distance {1000 * p['distance']:.2f} mm (box: {1000 * p['box_asymmetry'] * p['size']:.2f}), "
          f"far {100 * p['far_share']:.2f} %, CAD mirror IoU {rec['quality']['cad_mirror_iou']:.4f}")
PY
done
