#!/usr/bin/env bash
# Measures the shape-space choices documented in docs/shape_space.md on a folder of same-topology meshes
# (default: GSNet's 79 released meshes, scale 0.35):
#   1. clustering normalization (none / center / center-scale): sizes, inertia, silhouette, agreement with
#      GSNet's released clusters, and the leave-one-out table of each;
#   2. the explained-variance threshold sweep (LOO error vs components) on the default clustering;
#   3. our inertia against scikit-learn's KMeans(n_clusters=4, n_init=10);
#   4. one PCA at a few component counts, and GSNet's own released bundle, under the same error measure.
# Its tables are GSNet's design, each cluster's PCA on its own (--shrinkage 0); scripts/dnc_loo_report.sh
# measures the shrinkage.
# Usage: scripts/shape_space_report.sh [SHAPEKIT] [MESHES] [INPUT_SCALE] [WORKDIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cli="${1:-$here/build/bin/shapekit}"
gsnet="$here/../shared/reference/gsnet-release"
meshes="${2:-$gsnet/car_deform_result}"
scale="${3:-0.35}"
work="${4:-$(mktemp -d /tmp/shape-space-report-XXXXXX)}"
models="$here/../shared/data/apollocar3d/car_models.csv"
py=/usr/bin/python3
models_opt=()
[[ -f "$models" ]] && models_opt=(--models "$models")

echo "## 1. clustering normalization (k = 4, 100 restarts, seed 0)"
for n in none center center-scale; do
  "$cli" cluster --meshes "$meshes" --input-scale "$scale" --k 4 --normalize "$n" "${models_opt[@]}" --out "$work/$n"
  "$cli" pca --meshes "$meshes" --clusters "$work/$n/clusters.json" --out "$work/$n/bundle" \
    --shrinkage 0 --loo-report "$work/$n/loo.md" > /dev/null
  echo "### --normalize $n"
  cat "$work/$n/loo.md"
done

if [[ -d "$gsnet/merge_mean_car_shape" ]]; then
  echo "### agreement with GSNet's released clusters (each car to the nearest released mean)"
  "$py" - "$meshes" "$scale" "$gsnet" "$work" <<'PY'
import json, os, sys
import numpy as np
from sklearn.metrics import adjusted_rand_score
meshes, scale, gsnet, work = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
def rd(p): return np.array([[float(t) for t in l.split()[1:4]] for l in open(p) if l.startswith("v ")])
names = sorted(n[:-4] for n in os.listdir(meshes) if n.endswith(".obj"))
X = np.stack([rd(os.path.join(meshes, n + ".obj")) for n in names]) / scale
M = np.stack([rd(f"{gsnet}/merge_mean_car_shape/merge_mean_car_model_{k}.obj") for k in range(4)]) / 0.35
theirs = ((X[:, None] - M[None]) ** 2).sum((2, 3)).argmin(1)
print(f"GSNet's sizes (nearest released mean): {sorted(np.bincount(theirs).tolist(), reverse=True)}")
for n in ("none", "center", "center-scale"):
    c = json.load(open(f"{work}/{n}/clusters.json"))
    lab = {m["name"]: k for k, cl in enumerate(c["clusters"]) for m in cl["members"]}
    ours = np.array([lab[x] for x in names])
    print(f"--normalize {n}: adjusted Rand index vs GSNet {adjusted_rand_score(theirs, ours):.3f}")
PY
fi

echo "## 2. explained-variance threshold sweep (--normalize center clustering)"
echo "| threshold | components | LOO divide-and-conquer (mm) | LOO single PCA (mm) |"
echo "|---|---|---|---|"
for t in 0.5 0.7 0.8 0.85 0.9 0.95 0.98 1.0; do
  "$cli" pca --meshes "$meshes" --clusters "$work/center/clusters.json" --out "$work/sweep-$t" \
    --shrinkage 0 --explained-variance "$t" > /dev/null
  "$py" -c "import json,sys; j=json.load(open(sys.argv[1])); l=j['loo_mm']; \
print('| $t | %s = %d | %.2f | %.2f |' % (' + '.join(str(c['n_components']) for c in j['clusters']), \
l['single_pca_components'], l['divide_and_conquer'], l['single_pca']))" "$work/sweep-$t/basis.json"
done

echo "## 3. inertia against scikit-learn"
SHAPEKIT_CLI="$cli" SHAPEKIT_SHARED_DIR="$here/../shared" "$py" "$here/tests/test_kmeans_sklearn.py" | grep -v clusters.json

echo "## 4. one PCA by component count (LOO), and GSNet's released bundle (in-sample)"
"$py" - "$meshes" "$scale" "$gsnet" <<'PY'
import os, sys
import numpy as np
meshes, scale, gsnet = sys.argv[1], float(sys.argv[2]), sys.argv[3]
def rd(p): return np.array([[float(t) for t in l.split()[1:4]] for l in open(p) if l.startswith("v ")])
names = sorted(n[:-4] for n in os.listdir(meshes) if n.endswith(".obj"))
X = np.stack([rd(os.path.join(meshes, n + ".obj")).reshape(-1) for n in names]) / scale
def err(a, b): return 1000 * np.linalg.norm((a - b).reshape(-1, 3), axis=1).mean()
fits = []
for i in range(len(X)):
    T = np.delete(X, i, 0); mu = T.mean(0)
    fits.append((mu, np.linalg.svd(T - mu, full_matrices=False)[2]))
for r in (5, 10, 20, 28, 38, 40):
    e = [err(X[i], mu + (X[i] - mu) @ Vt[:r].T @ Vt[:r]) for i, (mu, Vt) in enumerate(fits)]
    print(f"one PCA, {r} components, LOO: {np.mean(e):.2f} mm")
if os.path.isdir(f"{gsnet}/pca_components"):
    M = [rd(f"{gsnet}/merge_mean_car_shape/merge_mean_car_model_{k}.obj").reshape(-1) / 0.35 for k in range(4)]
    B = [np.load(f"{gsnet}/pca_components/new_merge_{k}_components.npy").reshape(-1, X.shape[1]) for k in range(4)]
    e = [min(err(x, M[k] + (x - M[k]) @ B[k].T @ B[k]) for k in range(4)) for x in X]
    print(f"GSNet's released bundle ({' + '.join(str(len(b)) for b in B)} components), each car in its best "
          f"cluster, in-sample: {np.mean(e):.2f} mm")
PY
echo "work folder: $work"
