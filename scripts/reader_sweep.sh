#!/bin/bash
# Every mesh file under a folder through shapekit's readers (`shapekit info`) and, with --deform, through
# the conversion's preparation and a short conversion (`shapekit deform --schedule quick`), one file at a
# time under a time limit. Bad input must end in one line naming the file, never a crash or a hang; this
# is how a folder of foreign files is checked before a long run, and how docs/conversion.md's sweep of
# Online3DViewer's test files (kovacsv/Online3DViewer, test/testfiles, MIT) was made.
#
#   scripts/reader_sweep.sh DIR OUT_TSV [--deform]
#
# OUT_TSV gets one row per file: path (relative to DIR), stage (info or deform), exit status, seconds,
# lines on stderr, whether stderr names the file (1/0), and the first 300 characters of stderr. The summary
# on stdout counts read, refused, crashed (a signal or an exit status other than 0 and 1), timed out
# (status 124), and refusals that are not one line naming the file (for deform, which adds a summary,
# refusals that do not name it); the script exits 1 when any file crashed, timed out or was refused
# otherwise than so.
set -uo pipefail
DIR=${1:?usage: reader_sweep.sh DIR OUT_TSV [--deform]}
OUT=${2:?usage: reader_sweep.sh DIR OUT_TSV [--deform]}
DEFORM=${3:-}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CLI=${SHAPEKIT:-$ROOT/build/bin/shapekit}
LIMIT=${SWEEP_SECONDS:-300}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
: > "$OUT.tmp"

# run STAGE FILE COMMAND...: one row of the table.
run() {
  local stage=$1 file=$2
  shift 2
  local start rc
  start=$(date +%s%N)
  timeout "$LIMIT" "$@" > "$WORK/out" 2> "$WORK/err"
  rc=$?
  local ms lines named=0
  ms=$((($(date +%s%N) - start) / 1000000))
  lines=$(wc -l < "$WORK/err")
  grep -qF -- "$file" "$WORK/err" && named=1
  printf '%s\t%s\t%d\t%d.%03d\t%d\t%d\t%s\n' "${file#"$DIR"/}" "$stage" "$rc" $((ms / 1000)) $((ms % 1000)) \
    "$lines" "$named" \
    "$(head -c 300 "$WORK/err" | tr '\n\t' '  ')" >> "$OUT.tmp"
  return $rc
}

# Files only: a glTF's .bin buffers, textures and material libraries are read through the file naming them.
find "$DIR" -type f ! -iname '*.bin' ! -iname '*.png' ! -iname '*.jpg' ! -iname '*.jpeg' ! -iname '*.mtl' \
  ! -iname '*.md' ! -iname '*.txt' ! -iname 'LICENSE*' | LC_ALL=C sort | while IFS= read -r file; do
  if run info "$file" "$CLI" info --no-interior "$file" && [ "$DEFORM" = --deform ]; then
    rm -rf "$WORK/deform"
    run deform "$file" "$CLI" deform --cad "$file" --out "$WORK/deform" --threads 1 --schedule quick
  fi
done
mv "$OUT.tmp" "$OUT"

awk -F'\t' '
  { n[$2]++ }
  $3 == 0 { ok[$2]++ }
  # deform adds its summary to the one line per failed file, so only the naming is checked there
  $3 == 1 { refused[$2]++; if (!($6 == 1 && ($2 == "deform" || $5 == 1))) bad[$2]++ }
  $3 == 124 { hung[$2]++ }
  $3 != 0 && $3 != 1 && $3 != 124 { crashed[$2]++ }
  END {
    fail = 0
    for (s in n) {
      printf "%s: %d files, %d read, %d refused (%d not one line naming the file), %d crashed, %d timed out\n",
        s, n[s], ok[s], refused[s], bad[s], crashed[s], hung[s]
      fail += bad[s] + crashed[s] + hung[s]
    }
    exit (fail > 0)
  }' "$OUT"
