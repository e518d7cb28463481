#!/usr/bin/env bash
# Symmetric against non-symmetric conversion on the same cars (docs/conversion.md, "Symmetric conversion"):
# scripts/speed_benchmark.sh with `--no-symmetry` as OLD (OUT_DIR/old) and the default as NEW (OUT_DIR/new),
# the same binary and extra flags on both, then the mean nearest-mirror-vertex distance per car (each vertex
# mirrored about the CAD's normalization plane, the distance to the nearest vertex: 0 for an exactly
# symmetric mesh).
#
#   scripts/symmetry_benchmark.sh OUT_DIR CAD_DIR [ROUNDS] [extra shapekit deform flags]
#   e.g. CAD_DIR = a folder with the 8 test cars' .json (links into ../shared/data/apollocar3d/car_models_json)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cli="${BUILD:-$root/build}/bin/shapekit"
out=$1 cad=$2 rounds=${3:-2}
shift $(( $# > 3 ? 3 : $# ))
OLD_FLAGS="--no-symmetry $*" "$root/scripts/speed_benchmark.sh" "$out" "$cad" "$rounds" "$cli" "$cli" "$@"
for mode in old new; do
  echo "== symmetry $([ "$mode" = old ] && echo off || echo on)"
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
