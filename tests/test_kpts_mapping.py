"""`shapekit landmarks` on the shared annotations with GSNet's released meshes (split a): numpy must load
kpts_mapping.npy as int64 (66, 10, 2) consistent with landmarks.json, and the held-out reprojection errors the
CLI reports, ours and GSNet's table's, must agree with an independent numpy recomputation under the README's
convention and image split (SplitMix64(image id) & 1). Exit 77 (skip) where numpy or the shared data is absent."""
import json
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
except ImportError as e:
    print(f"skip: {e}")
    sys.exit(77)

SHARED = os.environ.get("SHAPEKIT_SHARED_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "shared"))
APOLLO = os.path.join(SHARED, "data", "apollocar3d")
GSNET = os.path.join(SHARED, "reference", "gsnet-release")
CLI = os.environ.get("SHAPEKIT_CLI", "")
if not os.path.isfile(os.path.join(APOLLO, "keypoints_vote.json")) or not CLI:
    print(f"skip: {APOLLO} or SHAPEKIT_CLI missing")
    sys.exit(77)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from apollo_convention import split_part, to_camera  # noqa: E402  (after the skip: it needs numpy)


def vertices(path):
    with open(path) as f:
        return np.array([[float(t) for t in line.split()[1:4]] for line in f if line.startswith("v ")]) / 0.35


def held_out_errors(landmarks, annotations, meshes, K):
    errors, within = [], []
    for a in annotations:
        p = a["pose"]
        cam = to_camera(np.asarray(p), meshes[a["category_id"]][landmarks])
        uv = np.c_[K["fx"] * cam[:, 0] / cam[:, 2] + K["cx"], K["fy"] * cam[:, 1] / cam[:, 2] + K["cy"]]
        kp = np.array(a["keypoints"], dtype=float).reshape(66, 3)
        m = kp[:, 2] > 0
        e = np.linalg.norm(uv[m] - kp[m, :2], axis=1)
        errors += list(e)
        within += list(e <= 0.05 * max(a["bbox"][2], a["bbox"][3]))
    return np.median(errors), np.mean(errors), np.mean(within), len(errors)


def main():
    with tempfile.TemporaryDirectory() as out:
        ref = os.path.join(GSNET, "kpts_mapping", "kpts_mapping.npy")
        cmd = [CLI, "landmarks", "--meshes", os.path.join(GSNET, "car_deform_result"), "--scale", "2.857142857142857",
               "--annotations", os.path.join(APOLLO, "keypoints_vote.json"), "--models",
               os.path.join(APOLLO, "car_models.csv"), "--intrinsics", os.path.join(APOLLO, "camera_intrinsic.json"),
               "--out", out, "--split", "a", "--reference", ref]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            print(run.stdout, run.stderr)
            return 1
        table = np.load(os.path.join(out, "kpts_mapping", "kpts_mapping.npy"))
        assert table.shape == (66, 10, 2) and table.dtype == np.int64, (table.shape, table.dtype)
        assert ((table[:, :, 0] >= -1) & (table[:, :, 0] < 1352)).all() and (table[:, 0, 0] >= 0).all()
        assert (np.diff(table[:, :, 1], axis=1) <= 0).all(), "votes must be best first"
        doc = json.load(open(os.path.join(out, "landmarks.json")))
        assert len(doc["keypoints"]) == 66
        for k, e in enumerate(doc["keypoints"]):
            assert e["vertex"] == table[k, 0, 0] and e["votes"] == table[k, 0, 1], k
            assert e["margin"] == table[k, 0, 1] - max(table[k, 1, 1], 0), k

        K = json.load(open(os.path.join(APOLLO, "camera_intrinsic.json")))
        data = json.load(open(os.path.join(APOLLO, "keypoints_vote.json")))
        held = [a for a in data["annotations"] if split_part(a["image_id"]) == 1]
        meshes = {i: vertices(os.path.join(GSNET, "car_deform_result", f"{i}.obj"))
                  for i in {a["category_id"] for a in held}}
        gsnet = np.load(ref).astype(int)[:, 0, 0]
        for name, landmarks in (("held_out", table[:, 0, 0]), ("reference", gsnet)):
            median, mean, within, pairs = held_out_errors(landmarks, held, meshes, K)
            got = doc["error"][name]
            assert got["count"] == pairs, (name, got, pairs)
            for key, want in (("median_px", median), ("mean_px", mean), ("within_5pct", within)):
                assert abs(got[key] - want) < 1e-6 * max(1, abs(want)), (name, key, got[key], want)
            print(f"{name}: median {median:.2f} px, mean {mean:.2f} px, within 5% {within:.3f}, {pairs} pairs")
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
