#!/usr/bin/env bash
# Two conversion set-ups on the same cars (docs/conversion.md, "Speed, third round"): ROUNDS alternating
# `shapekit deform` runs of OLD and NEW (wall time per run, CPU sum of the per-car cpu_seconds; the machine
# drifts, so compare the medians), then `shapekit eval` (100 views at 256², 20 000 samples, flipped faces
# against the template) on the last run of each, into OUT_DIR/old and OUT_DIR/new.
#
#   [OLD_FLAGS="..."] scripts/speed_benchmark.sh OUT_DIR CAD_DIR ROUNDS OLD_SHAPEKIT NEW_SHAPEKIT [NEW flags]
#   e.g. scripts/speed_benchmark.sh out/speed8 DIR_WITH_THE_8 2 /work/main/build/bin/shapekit build/bin/shapekit
# OLD_FLAGS: extra deform flags of the OLD runs, split at spaces (scripts/symmetry_benchmark.sh passes
# --no-symmetry with the same binary on both sides).
set -euo pipefail
out=$1 cad=$2 rounds=$3 old=$4 new=$5
shift 5
read -r -a old_flags <<< "${OLD_FLAGS:-}"
mkdir -p "$out"
"$new" template --out "$out/template.obj" > /dev/null
for r in $(seq 1 "$rounds"); do
  for which in old new; do
    cli=$old flags=("${old_flags[@]}")
    if [ "$which" = new ]; then cli=$new flags=("$@"); fi
    rm -rf "$out/$which"
    start=$(date +%s.%N)
    "$cli" deform --cad "$cad" --out "$out/$which" --threads 2 "${flags[@]}" > "$out/$which.log" 2>&1
    end=$(date +%s.%N)
    cpu=$(/usr/bin/python3 -c "import json,pathlib,sys; print(round(sum(json.loads(p.read_text())['cpu_seconds'] for p in pathlib.Path(sys.argv[1]).glob('*.json')), 2))" "$out/$which")
    echo "round $r $which: wall $(echo "$end - $start" | bc) s, CPU sum $cpu s" | tee -a "$out/times.txt"
  done
done
for which in old new; do
  echo "== $which"
  "$new" eval --cad "$cad" --meshes "$out/$which" --template "$out/template.obj" --json "$out/eval-$which.json" \
    --threads 2 | tail -n 12
done
