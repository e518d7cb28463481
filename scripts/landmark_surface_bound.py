#!/usr/bin/python3
"""The bound behind docs/landmarks.md's "Surface points" section: how much a landmark gains, held out, when it
may be (a) another vertex, chosen by a robust reprojection error on the voting half instead of by votes, or
(b) a point at fixed barycentric coordinates on one template face near the voted vertex, fitted on the voting
half. Independent of the C++ fit (numpy only): every objective below is evaluated on the same barycentric grid;
"truncated 20 px" is what `shapekit landmarks` ships, and its rows must equal the CLI's surface_* errors.

    scripts/landmark_surface_bound.py MESH_DIR A_DIR B_DIR [--scale 1] [--rings 2] [--grid 12]

A_DIR / B_DIR: the `--out` folders of `shapekit landmarks --split a` / `--split b` on MESH_DIR (their
landmarks.json gives the voted vertices and the rejected cars). The last row ("fitted on the held-out half")
fits on the very cars it is measured on: not a result, the best one fixed point per keypoint in that search
region can do with that objective.
"""
import argparse
import csv
import json
import os

import numpy as np

from apollo_convention import split_part, to_camera

HERE = os.path.dirname(os.path.abspath(__file__))
APOLLO = os.path.join(os.environ.get("SHAPEKIT_SHARED_DIR", os.path.join(HERE, "..", "..", "shared")),
                      "data", "apollocar3d")


def read_obj(path, scale):
    V, F = [], []
    for line in open(path):
        if line.startswith("v "):
            V.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("f "):
            F.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.array(V) * scale, np.array(F)


def load(meshdir, scale):
    names = {int(r["id"]): r["name"] for r in csv.DictReader(open(os.path.join(APOLLO, "car_models.csv")))}
    K = json.load(open(os.path.join(APOLLO, "camera_intrinsic.json")))
    data = json.load(open(os.path.join(APOLLO, "keypoints_vote.json")))
    meshes, F = {}, None
    for i, n in names.items():
        p = os.path.join(meshdir, f"{n}.obj")
        p = p if os.path.exists(p) else os.path.join(meshdir, f"{i}.obj")
        meshes[i], F = read_obj(p, scale)
    cars = []
    for a in data["annotations"]:
        p = a["pose"]
        cam = to_camera(np.asarray(p), meshes[a["category_id"]])
        if (cam[:, 2] <= 1e-3).any():
            continue  # select_drawable_cars: behind the camera
        kp = np.array(a["keypoints"], dtype=float).reshape(66, 3)
        cars.append(dict(id=a["id"], part=split_part(a["image_id"]), cam=cam, kp=kp[:, :2], lab=kp[:, 2] > 0,
                         bb=max(a["bbox"][2], a["bbox"][3])))
    return F, K, cars


def errors(cars, K, k, ids, w):
    """(cars labelling k, candidates) pixel errors of the points sum_c w[:, c] V[ids[:, c]]."""
    sel = [c for c in cars if c["lab"][k]]
    pt = np.einsum("nmjd,mj->nmd", np.stack([c["cam"] for c in sel])[:, ids], w)
    uv = np.stack([K["fx"] * pt[..., 0] / pt[..., 2] + K["cx"], K["fy"] * pt[..., 1] / pt[..., 2] + K["cy"]], -1)
    return np.linalg.norm(uv - np.stack([c["kp"][k] for c in sel])[:, None, :], axis=-1), \
        np.array([c["bb"] for c in sel])


OBJECTIVES = {
    "mean": lambda E, bb: E.mean(0),
    "median": lambda E, bb: np.median(E, 0),
    "truncated 10 px": lambda E, bb: np.minimum(E, 10).mean(0),
    "truncated 20 px": lambda E, bb: np.minimum(E, 20).mean(0),
    "truncated 5 % bbox": lambda E, bb: np.minimum(E / bb[:, None], 0.05).mean(0),
    "Huber 10 px": lambda E, bb: np.where(E <= 10, 0.5 * E ** 2, 10 * (E - 5)).mean(0),
}


def pooled_median(cars, K, table):
    e = [errors(cars, K, k, np.array([ids]), np.array([w], float))[0][:, 0]
         for k, (ids, w) in enumerate(table) if any(c["lab"][k] for c in cars)]
    e = np.concatenate(e)
    return np.median(e), np.mean(e)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("meshes")
    ap.add_argument("a_dir")
    ap.add_argument("b_dir")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--rings", type=int, default=2)
    ap.add_argument("--grid", type=int, default=12)
    args = ap.parse_args()
    F, K, cars = load(args.meshes, args.scale)
    n, s = int(F.max()) + 1, args.grid
    G = np.array([(i, j, s - i - j) for i in range(s + 1) for j in range(s + 1 - i)], float) / s
    vf = [[] for _ in range(n)]
    nbr = [set() for _ in range(n)]
    for f, (a, b, c) in enumerate(F):
        for v in (a, b, c):
            vf[v].append(f)
        nbr[a] |= {b, c}; nbr[b] |= {a, c}; nbr[c] |= {a, b}
    every = np.arange(n)
    results = {}
    for split, vote_part, out in (("a", 0, args.a_dir), ("b", 1, args.b_dir)):
        d = json.load(open(os.path.join(out, "landmarks.json")))
        rejected = {r["annotation_id"] for r in d["rejected"]["cars"]}
        vote = [c for c in cars if c["part"] == vote_part and c["id"] not in rejected]
        held = [c for c in cars if c["part"] != vote_part]
        voted = [k["vertex"] for k in d["keypoints"]]
        tables = {"voted vertex (most votes)": [((v,) * 3, (1, 0, 0)) for v in voted]}
        for name in OBJECTIVES:
            tables[f"vertex, {name}"] = []
            tables[f"surface point, {name}"] = []
        tables["surface point, truncated 20 px, fitted on the held-out half"] = []
        for k in range(66):
            Ev, bb = errors(vote, K, k, np.c_[every, every, every], np.tile([1.0, 0, 0], (n, 1)))
            ring = {voted[k]}
            for _ in range(args.rings):
                ring |= set().union(*[nbr[x] for x in ring])
            faces = sorted({f for v in ring for f in vf[v]})
            ids, w = np.repeat(F[faces], len(G), 0), np.tile(G, (len(faces), 1))
            Es, bbs = errors(vote, K, k, ids, w)
            for name, obj in OBJECTIVES.items():
                v = int(np.argmin(obj(Ev, bb)))
                tables[f"vertex, {name}"].append(((v,) * 3, (1, 0, 0)))
                i = int(np.argmin(obj(Es, bbs)))
                tables[f"surface point, {name}"].append((ids[i], w[i]))
            if any(c["lab"][k] for c in held):
                Eh, bbh = errors(held, K, k, ids, w)
                i = int(np.argmin(OBJECTIVES["truncated 20 px"](Eh, bbh)))
                tables["surface point, truncated 20 px, fitted on the held-out half"].append((ids[i], w[i]))
            else:
                tables["surface point, truncated 20 px, fitted on the held-out half"].append(((voted[k],) * 3, (1, 0, 0)))
        for name, t in tables.items():
            results.setdefault(name, {})[split] = pooled_median(held, K, t) + pooled_median(vote, K, t)
    print("| landmark | held-out median a → b / b → a px | held-out mean px | in-sample median px |")
    print("|---|---|---|---|")
    for name, r in results.items():
        print(f"| {name} | {r['a'][0]:.2f} / {r['b'][0]:.2f} | {r['a'][1]:.2f} / {r['b'][1]:.2f} | "
              f"{r['a'][2]:.2f} / {r['b'][2]:.2f} |")


if __name__ == "__main__":
    main()
