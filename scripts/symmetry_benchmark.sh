#!/usr/bin/env bash
# Symmetric against non-symmetric conversion on the same cars (docs/conversion.md, "Symmetric conversion"):
# ROUNDS alternating `shapekit deform` runs of each (wall time per run; the machine drifts, so compare the
# medians), then `shapekit eval` (100 views, 20 000 samples, flipped faces against the template) on the last
# run of each, and the mean nearest-mirror-vertex distance per car (each vertex mirrored about the CAD's
# normalization plane, the distance to the nearest vertex: 0 for an exactly symmetric mesh).
#
#   scripts/symmetry_benchmark.sh OUT_DIR CAD_DIR [ROUNDS] [extra shapekit deform flags]
#   e.g. CAD_DIR = a folder with the 8 test cars' .json (links into ../shared/data/apollocar3d/car_models_json)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cli="${BUILD:-$root/build}/bin/shapekit"
out=$1 cad=$2 rounds=${3:-2}
shift $(( $# > 3 ? 3 : $# ))
mkdir -p "$out"
"$cli" template --out "$out/template.obj" > /dev/null
for r in $(seq 1 "$rounds"); do
  for mode in off on; do
    flags=(); [ "$mode" = off ] && flags=(--no-symmetry)
    rm -rf "$out/$mode"
    start=$(date +%s.%N)
    "$cli" deform --cad "$cad" --out "$out/$mode" --threads 2 "${flags[@]}" "$@" > "$out/$mode.log" 2>&1
    end=$(date +%s.%N)
    echo "round $r symmetry $mode: wall $(echo "$end - $start" | bc) s" | tee -a "$out/walls.txt"
  done
done
for mode in off on; do
  echo "== symmetry $mode"
  "$cli" eval --cad "$cad" --meshes "$out/$mode" --template "$out/template.obj" --json "$out/eval-$mode.json" \
    --threads 2 | tail -n 12
  /usr/bin/python3 - "$out/$mode" <<'PY'
import json, pathlib, statistics, sys
d = pathlib.Path(sys.argv[1])
cpu, near, cadm = [], [], []
for js in sorted(d.glob("*.json")):
    rec = json.loads(js.read_text())
    cpu.append(rec["cpu_seconds"])
    cadm.append(rec["quality"].get("cad_mirror_iou", -1))
    plane = rec["normalization"]["center"][0]
    V = [tuple(map(float, l.split()[1:4])) for l in open(d / (js.stem + ".obj")) if l.startswith("v ")]
    # Nearest vertex to each mirrored vertex, by a sweep over x-sorted vertices.
    xs = sorted(V)
    import bisect
    keys = [p[0] for p in xs]
    tot = 0.0
    for x, y, z in V:
        mx = 2 * plane - x
        best = float("inf")
        i = bisect.bisect_left(keys, mx)
        for step in (1, -1):
            j = i if step == 1 else i - 1
            while 0 <= j < len(xs) and abs(xs[j][0] - mx) < best:
                q = xs[j]
                best = min(best, ((q[0] - mx) ** 2 + (q[1] - y) ** 2 + (q[2] - z) ** 2) ** 0.5)
                j += step
        tot += best
    near.append(tot / len(V))
print(f"cars {len(cpu)}: CPU s per car median {statistics.median(cpu):.2f}, sum {sum(cpu):.1f}; "
      f"nearest-mirror-vertex distance mean {1000 * statistics.mean(near):.2f} mm "
      f"(max {1000 * max(near):.2f} mm); CAD mirror IoU mean {statistics.mean(cadm):.4f}, min {min(cadm):.4f}")
PY
done
