"""The shapekit Python module against GSNet's formula computed independently in numpy from the release files.

Runs under Debian's /usr/bin/python3 with PYTHONPATH=build/python; exits 77 (skipped) where the module or
the shared data is missing.
"""
import math
import os
import sys
import tempfile

import numpy as np

from python_test_support import gsnet_release_dir, require_shapekit

shapekit = require_shapekit()

# An error quoting bytes that are not UTF-8 (here a corrupt mesh line) keeps its message, the bytes escaped.
with tempfile.TemporaryDirectory() as bad:
    os.makedirs(os.path.join(bad, "merge_mean_car_shape"))
    os.makedirs(os.path.join(bad, "pca_components"))
    with open(os.path.join(bad, "merge_mean_car_shape", "merge_mean_car_model_0.obj"), "wb") as f:
        f.write(b"v 0 0 0\nv 1 0 \xff\xfe\nf 1 2 3\n")
    open(os.path.join(bad, "pca_components", "new_merge_0_components.npy"), "wb").close()
    try:
        shapekit.ShapeBasis(bad)
        print("FAIL a corrupt bundle loaded")
        sys.exit(1)
    except shapekit.Error as e:
        if "merge_mean_car_model_0.obj" not in str(e) or "\\xff\\xfe" not in str(e):
            print(f"FAIL non-UTF-8 bytes in an error: {str(e)!r}")
            sys.exit(1)
        print(f"ok   non-UTF-8 bytes in an error are escaped: {e}")

GSNET = gsnet_release_dir()

SCALE = 1 / 0.35
FX, FY, CX, CY = 2304.5479, 2305.8757, 1686.2379, 1354.9849
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def read_obj_vertices(path):
    with open(path) as f:
        return np.array([[float(x) for x in line.split()[1:4]] for line in f if line.startswith("v ")])


# GSNet's release, read with numpy alone.
means = [read_obj_vertices(os.path.join(GSNET, "merge_mean_car_shape", f"merge_mean_car_model_{k}.obj")) for k in range(4)]
comps = [np.load(os.path.join(GSNET, "pca_components", f"new_merge_{k}_components.npy")) for k in range(4)]
kpts = np.load(os.path.join(GSNET, "kpts_mapping", "kpts_mapping.npy")).astype(int)[:, 0, 0]


def numpy_blend(p, c):
    """V = Σ_k p_k (mean_k + c_k · B_k), in metres."""
    V = np.zeros((1352, 3))
    offset = 0
    for k in range(4):
        n = comps[k].shape[0]
        V += p[k] * (means[k] + np.tensordot(c[offset:offset + n], comps[k], axes=1))
        offset += n
    return V * SCALE


def numpy_project(P, pose):
    roll, pitch, yaw, tx, ty, tz = pose
    Rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    Ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    C = (Rz @ Ry @ Rx @ (P * np.array([-1, -1, 1])).T).T + np.array([tx, ty, tz])
    return np.stack([FX * C[:, 0] / C[:, 2] + CX, FY * C[:, 1] / C[:, 2] + CY], axis=1)


b = shapekit.ShapeBasis(GSNET, scale=SCALE)
check(b.num_clusters == 4 and b.components == [10, 5, 5, 8] and b.num_vertices == 1352, "loads GSNet's release")
check(np.array_equal(b.landmark_ids, kpts), "landmark ids are kpts_mapping's top votes")

rng = np.random.default_rng(0)
worst = 0.0
for _ in range(5):
    logits = rng.normal(size=4)
    p = np.exp(logits) / np.exp(logits).sum()
    c = rng.normal(size=28)
    V = b.blend(p, c)
    worst = max(worst, np.abs(V - numpy_blend(p, c)).max())
check(worst < 1e-12, f"blend agrees with numpy's GSNet formula (max |diff| = {worst:.2e} m)")

N = 16
P = rng.dirichlet(np.ones(4), size=N)
C = rng.normal(size=(N, 28))
VB = b.blend(P, C)
check(VB.shape == (N, 1352, 3) and VB.flags.c_contiguous and VB.dtype == np.float64, "batched blend is (N, 1352, 3) float64")
batch_err = max(np.abs(VB[i] - numpy_blend(P[i], C[i])).max() for i in range(N))
check(batch_err < 1e-12, f"batched blend agrees with numpy (max |diff| = {batch_err:.2e} m)")

LB = b.landmarks(VB)
check(LB.shape == (N, 66, 3) and np.array_equal(LB, VB[:, kpts]), "landmarks are the kpts_mapping vertices")
check(np.abs(b.blend_landmarks(P[0], C[0]) - LB[0]).max() < 1e-12, "blend_landmarks equals landmarks(blend)")

poses = np.column_stack([rng.normal(scale=0.1, size=N), rng.uniform(-3, 3, size=N), rng.normal(scale=0.1, size=N),
                         rng.uniform(-8, 8, size=N), rng.uniform(1, 3, size=N), rng.uniform(8, 40, size=N)])
K = np.array([FX, FY, CX, CY])
UV = shapekit.project(LB, poses, K)
proj_err = max(np.abs(UV[i] - numpy_project(LB[i], poses[i])).max() for i in range(N))
check(UV.shape == (N, 66, 2) and proj_err < 1e-8, f"projection follows the README convention (max |diff| = {proj_err:.2e} px)")
check(np.array_equal(shapekit.project(LB[3], poses[3], K), UV[3]), "single and batched projection agree")

# The reprojection loss and its gradient against numpy and finite differences.
kp = np.zeros((66, 3))
kp[::2, :2] = UV[0, ::2] + rng.normal(scale=4, size=(33, 2))
kp[::2, 2] = 2
loss = shapekit.reprojection_loss(UV[0], kp)
check(abs(loss - ((UV[0, ::2] - kp[::2, :2]) ** 2).sum()) < 1e-6 * loss, "reprojection loss sums visible squared errors")
g = b.reprojection_gradient(P[0], C[0], poses[0], K, kp)
h = 1e-6
fd = np.array([(shapekit.reprojection_loss(shapekit.project(b.blend_landmarks(P[0], C[0] + h * e), poses[0], K), kp)
                - shapekit.reprojection_loss(shapekit.project(b.blend_landmarks(P[0], C[0] - h * e), poses[0], K), kp))
               / (2 * h) for e in np.eye(28)])
check(abs(g["loss"] - loss) < 1e-6 * loss and np.abs(g["d_coeffs"] - fd).max() < 1e-5 * np.abs(fd).max(),
      "reprojection gradient w.r.t. coefficients matches finite differences")

dV_dp, dV_dc = b.blend_jacobian(P[0], C[0])
check(dV_dc.shape == (3 * 1352, 28) and np.abs(dV_dc[:, 3] - (P[0, 0] * comps[0][3] * SCALE).ravel()).max() < 1e-12,
      "blend Jacobian column = p_k · B_k")

distance, grad = shapekit.plane_distance(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.2, 0.5]]))
check(abs(distance - 0.5) < 1e-15 and grad.shape == (4, 3), "plane distance")
d_wheels, _ = b.wheel_plane_distance(b.blend(np.array([1.0, 0, 0, 0]), np.zeros(28)))
check(0 <= d_wheels < 0.03, f"wheel centroids of mean 0 nearly coplanar ({d_wheels * 100:.2f} cm)")

for bad, what in [(lambda: b.blend(np.ones(3), np.zeros(28)), "wrong probability count"),
                  (lambda: b.blend(np.ones(4), np.zeros(27)), "wrong coefficient count"),
                  (lambda: b.blend(np.ones((2, 4)), np.zeros(28)), "batched and single mixed"),
                  (lambda: b.landmarks(np.zeros((1351, 3))), "wrong vertex count"),
                  (lambda: shapekit.ShapeBasis(os.path.join(GSNET, "car_deform_result")), "not a bundle")]:
    try:
        bad()
        check(False, f"refuses {what}")
    except shapekit.Error as e:
        check(isinstance(e, ValueError), f"refuses {what}: {e}")

# Surface-point landmarks: GSNet's release with a surface_points.json whose point j lies on a face of its
# landmark vertex, with uneven weights; landmarks = L @ V and the landmark blend agree with numpy.
import json
import shutil
with tempfile.TemporaryDirectory() as sp_dir:
    for sub in ("merge_mean_car_shape", "pca_components", "kpts_mapping"):
        shutil.copytree(os.path.join(GSNET, sub), os.path.join(sp_dir, sub))
    faces = np.array([[int(t.split("/")[0]) - 1 for t in line.split()[1:4]] for line in
                      open(os.path.join(GSNET, "merge_mean_car_shape", "merge_mean_car_model_0.obj")) if line.startswith("f ")])
    points = []
    for j, v in enumerate(kpts):
        f = int(np.flatnonzero((faces == v).any(axis=1))[0])
        w = np.array([0.2 + 0.003 * j, 0.5, 0.3 - 0.003 * j])
        points.append({"face": f, "vertices": faces[f].tolist(), "weights": w.tolist()})
    with open(os.path.join(sp_dir, "kpts_mapping", "surface_points.json"), "w") as out:
        json.dump({"meaning": "test", "vertex_count": 1352, "face_count": len(faces), "faces_sha256": "0" * 64,
                   "options": {"enabled": True, "rings": 2, "subdivisions": 12, "truncation_px": 20.0},
                   "landmark_vertices": kpts.tolist(), "points": points}, out)
    bs = shapekit.ShapeBasis(sp_dir, scale=SCALE, landmarks="surface_point")
    check(bs.landmark_kind == "surface_point" and b.landmark_kind == "vertex", "landmark kind selectable")
    Lnp = np.zeros((66, 1352))
    for j, q in enumerate(points):
        np.add.at(Lnp[j], q["vertices"], q["weights"])
    check(np.abs(bs.landmark_map - Lnp).max() < 1e-15, "surface-point landmark map = the file's weights")
    check(np.abs(b.landmark_map[np.arange(66), kpts] - 1).max() == 0 and (b.landmark_map != 0).sum() == 66,
          "vertex landmark map = one 1 per row at kpts_mapping[:, 0, 0]")
    V = numpy_blend(P[0], C[0])
    check(np.abs(bs.landmarks(V) - Lnp @ V).max() < 1e-12 and
          np.abs(bs.blend_landmarks(P[0], C[0]) - Lnp @ V).max() < 1e-9,
          "surface-point landmarks and their blend = L @ V in numpy")
    try:
        shapekit.ShapeBasis(sp_dir, landmarks="corner")
        check(False, "refuses an unknown landmark kind")
    except shapekit.Error as e:
        check(isinstance(e, ValueError), f"refuses an unknown landmark kind: {e}")

sys.exit(1 if failures else 0)
