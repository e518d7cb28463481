#!/usr/bin/env bash
# The divide-and-conquer leave-one-out figures of docs/shape_space.md ("Shrinkage toward the set") on a
# folder of same-topology meshes: k-means (k = 4, the defaults), then `shapekit pca` at each shrinkage,
# one Markdown row each (LOO and in-sample, divide-and-conquer and one PCA with the same total), then the
# strict protocol (clusters refitted without each held-out car) at shrinkage 0 and the default.
# Usage: scripts/dnc_loo_report.sh [SHAPEKIT] [MESHES] [INPUT_SCALE] [WORKDIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cli="${1:-$here/build/bin/shapekit}"
meshes="${2:-/work/runs/m79}"
scale="${3:-1}"
work="${4:-$(mktemp -d /tmp/dnc-loo-report-XXXXXX)}"
py=/usr/bin/python3

"$cli" cluster --meshes "$meshes" --input-scale "$scale" --k 4 --out "$work"
echo "| shrinkage | components | LOO D&C (mm) | LOO single PCA (mm) | in-sample D&C (mm) | in-sample single PCA (mm) |"
echo "|---|---|---|---|---|---|"
for t in 0 1 3 5 10 20 30 40 80 160; do
  "$cli" pca --meshes "$meshes" --clusters "$work/clusters.json" --out "$work/s$t" --shrinkage "$t" > /dev/null
  "$py" -c "import json,sys; j=json.load(open(sys.argv[1])); l=j['loo_mm']; \
print('| $t | %s = %d | %.2f | %.2f | %.2f | %.2f |' % (' + '.join(str(c['n_components']) for c in j['clusters']), \
l['single_pca_components'], l['divide_and_conquer'], l['single_pca'], l['in_sample_divide_and_conquer'], \
l['in_sample_single_pca']))" "$work/s$t/basis.json"
done
for t in 0 40; do
  echo "### shrinkage $t, strict protocol"
  "$cli" pca --meshes "$meshes" --clusters "$work/clusters.json" --out "$work/r$t" --shrinkage "$t" \
    --loo-recluster | tail -1
done
