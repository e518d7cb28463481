"""Cross-check of `shapekit cluster` against scikit-learn's KMeans(n_clusters=4, n_init=10) on GSNet's 79
released meshes (79 x 4056, metres), both as they are (--normalize none) and centred (our default): our
inertia must be no worse than scikit-learn's, and our reported inertia and silhouette must agree with values recomputed here.
Exit 77 (skip) where scikit-learn or the shared data is absent."""
import json
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
    from sklearn.cluster import KMeans
    from sklearn.metrics import silhouette_score
except ImportError as e:
    print(f"skip: {e}")
    sys.exit(77)

SHARED = os.environ.get("SHAPEKIT_SHARED_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "shared"))
MESHES = os.path.join(SHARED, "reference", "gsnet-release", "car_deform_result")
CLI = os.environ.get("SHAPEKIT_CLI", "")
if not os.path.isdir(MESHES) or not CLI:
    print(f"skip: {MESHES} or SHAPEKIT_CLI missing")
    sys.exit(77)


def read_obj_vertices(path):
    with open(path) as f:
        return np.array([[float(t) for t in line.split()[1:4]] for line in f if line.startswith("v ")])


names = sorted(n[:-4] for n in os.listdir(MESHES) if n.endswith(".obj"))
X = np.stack([read_obj_vertices(os.path.join(MESHES, n + ".obj")) / 0.35 for n in names])  # (79, 1352, 3)
raw = X.reshape(len(names), -1)
centred = (X - X.mean(axis=1, keepdims=True)).reshape(len(names), -1)
assert raw.shape == (79, 4056), raw.shape

failures = []
for normalization, data in (("none", raw), ("center", centred)):
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([CLI, "cluster", "--meshes", MESHES, "--input-scale", "0.35", "--k", "4",
                        "--normalize", normalization, "--out", out], check=True)
        with open(os.path.join(out, "clusters.json")) as f:
            ours = json.load(f)
    row = {n: i for i, n in enumerate(names)}
    labels = np.full(len(names), -1)
    for k, c in enumerate(ours["clusters"]):
        for m in c["members"]:
            labels[row[m["name"]]] = k
    assert (labels >= 0).all(), "a mesh is in no cluster"
    recomputed = sum(((data[labels == k] - data[labels == k].mean(axis=0)) ** 2).sum() for k in range(4))
    sk = KMeans(n_clusters=4, n_init=10, random_state=0).fit(data)
    sk_sil = silhouette_score(data, sk.labels_)
    print(f"{normalization}: inertia ours {ours['inertia']:.6f} (recomputed {recomputed:.6f}), "
          f"scikit-learn {sk.inertia_:.6f}; silhouette ours {ours['silhouette']:.6f}, scikit-learn {sk_sil:.6f}; "
          f"sizes ours {ours['sizes']}, scikit-learn {sorted(np.bincount(sk.labels_).tolist(), reverse=True)}")
    if abs(recomputed - ours["inertia"]) > 1e-9 * max(1.0, recomputed):
        failures.append(f"{normalization}: reported inertia differs from the recomputed one")
    if ours["inertia"] > sk.inertia_ * (1 + 1e-9):
        failures.append(f"{normalization}: our inertia {ours['inertia']} exceeds scikit-learn's {sk.inertia_}")
    if abs(silhouette_score(data, labels) - ours["silhouette"]) > 1e-9:
        failures.append(f"{normalization}: reported silhouette differs from scikit-learn's silhouette_score on our labels")

if failures:
    print("FAIL: " + "; ".join(failures))
    sys.exit(1)
print("ok")
