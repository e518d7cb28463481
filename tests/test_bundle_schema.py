"""The bundle's self-description: a small synthetic build (4 cars, quick schedule) must satisfy the JSON
Schemas in data/schema/ (manifest.json, keypoints.json, clusters.json), `shapekit validate` must pass it and
GSNet's release, and must name each deliberately broken copy's problem in a line of its own. Also: the
derived flip pairs agree with the synthetic set's names (left <-> right), the robust vote rejects an
annotation turned upside down, a table transferred with --landmarks-from (its surface points copied exactly, or
none when the source has none), and one selected from 3D keypoints
with --keypoints3d (recomputed here in numpy). Exit 77 (skip) without numpy/jsonschema or the CLI."""
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

try:
    import jsonschema
    import numpy as np
except ImportError as e:
    print(f"skip: {e}")
    sys.exit(77)

CLI = os.environ.get("SHAPEKIT_CLI", "")
if not CLI:
    print("skip: SHAPEKIT_CLI not set")
    sys.exit(77)
SHARED = pathlib.Path(os.environ.get("SHAPEKIT_SHARED_DIR", pathlib.Path(__file__).parent / ".." / ".." / "shared"))
SCHEMA_DIR = pathlib.Path(__file__).resolve().parent.parent / "data" / "schema"


def run(*args, check=True):
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"shapekit {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def validate_schemas(bundle):
    schemas = {p.name: json.loads(p.read_text()) for p in SCHEMA_DIR.glob("*.schema.json")}
    store = {s["$id"]: s for s in schemas.values()}
    files = [("manifest.json", "manifest.schema.json"), ("keypoints.json", "keypoints.schema.json"),
             ("clusters.json", "clusters.schema.json")]
    if (bundle / "kpts_mapping" / "surface_points.json").exists():
        files.append(("kpts_mapping/surface_points.json", "surface_points.schema.json"))
    for name, schema in files:
        jsonschema.Draft202012Validator.check_schema(schemas[schema])
        v = jsonschema.Draft202012Validator(schemas[schema],
                                            resolver=jsonschema.RefResolver.from_schema(schemas[schema], store=store))
        errors = [f"{name}: {'/'.join(map(str, e.absolute_path))}: {e.message}" for e in v.iter_errors(
            json.loads((bundle / name).read_text()))]
        assert not errors, "\n".join(errors[:10])


def broken(bundle, tmp, name, edit):
    copy = tmp / name
    shutil.copytree(bundle, copy)
    edit(copy)
    r = run("validate", copy, check=False)
    assert r.returncode == 1, f"{name}: validate accepted a broken bundle:\n{r.stdout}"
    return r.stdout.splitlines()


def read_obj(path):
    v, f = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            f.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return np.array(v), np.array(f)


def check_keypoints3d(bundle, points):
    """The --keypoints3d table recomputed here: each point mapped by its car's recorded frame, its nearest
    vertex a vote; ranked by votes, then mean distance, then vertex id; confidence exp(-d / spacing)."""
    manifest = json.loads((bundle / "manifest.json").read_text())
    table = np.load(bundle / "kpts_mapping" / "kpts_mapping.npy")
    kp = json.loads((bundle / "keypoints.json").read_text())
    assert kp["source"] == "keypoints3d" and kp["names_source"] == "keypoints3d" and kp["names"] == points["names"]
    cars = {c["name"]: c for c in manifest["cars"]}
    meshes, pts = [], []
    for name in sorted(cars):
        V, F = read_obj(bundle / cars[name]["mesh"])
        fr = cars[name]["conversion"]["preparation"]["frame"]
        P = np.array([p if p is not None else [np.nan] * 3 for p in points["models"][name]], dtype=float)
        meshes.append(V)
        pts.append(fr["scale"] * P @ np.array(fr["rotation"]).T + np.array(fr["translation"]))
    edges = {tuple(sorted((int(a), int(b)))) for f in F for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    e = np.array(sorted(edges))
    spacing = np.mean([np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).mean() for V in meshes])
    top = table.shape[1]
    for k in range(66):
        votes, dist = {}, {}
        for V, P in zip(meshes, pts):
            if np.isnan(P[k]).any():
                continue
            d = np.linalg.norm(V - P[k], axis=1)
            v = int(np.argmin(d))
            votes[v] = votes.get(v, 0) + 1
            dist.setdefault(v, []).append(d[v])
        ranked = sorted(votes, key=lambda v: (-votes[v], np.mean(dist[v]), v))[:top]
        expect = [[v, votes[v]] for v in ranked] + [[-1, 0]] * (top - len(ranked))
        assert table[k].tolist() == expect, (k, table[k].tolist(), expect)
        lm = ranked[0]
        d = np.mean([np.linalg.norm(V[lm] - P[k]) for V, P in zip(meshes, pts) if not np.isnan(P[k]).any()])
        assert abs(kp["confidence"][k] - np.exp(-d / spacing)) < 1e-9, (k, kp["confidence"][k], d, spacing)
    assert abs(kp["details"]["spacing_mm"] - 1000 * spacing) < 1e-6
    # Exact points on exactly symmetric meshes: every right/left pair is found.
    names = kp["names"]
    swap = lambda s: s.replace("right", "\0").replace("left", "right").replace("\0", "left")
    wrong = [(names[a], names[b]) for a, b in kp["flip_pairs"] if swap(names[a]) != names[b]]
    assert len(kp["flip_pairs"]) == 33 and not wrong, (len(kp["flip_pairs"]), wrong)


def main():
    gsnet = SHARED / "reference" / "gsnet-release"
    with tempfile.TemporaryDirectory(prefix="shapekit-schema-") as t:
        tmp = pathlib.Path(t)
        inp, bundle = tmp / "input", tmp / "bundle"
        run("synth", "--out", inp, "--cars", 4, "--instances", 6)
        run("build", "--cad", inp / "car_models_json", "--models", inp / "car_models.csv",
            "--annotations", inp / "keypoints_vote.json", "--intrinsics", inp / "camera_intrinsic.json",
            "--out", bundle, "--schedule", "quick", "--eval", "quick", "--clusters", 2, "--quiet",
            "--symmetry-min-mirror-iou", 0.9)
        validate_schemas(bundle)
        r = run("validate", bundle)
        assert ": ok (" in r.stdout, r.stdout

        # The mirror map in the bundle: an involution, the manifest's copy equal.
        mirror = np.load(bundle / "mirror.npy")
        assert mirror.dtype == np.int64 and mirror.shape == (1352,)
        assert (mirror[mirror] == np.arange(1352)).all()
        manifest = json.loads((bundle / "manifest.json").read_text())
        assert manifest["template"]["mirror"]["map"] == mirror.tolist()
        # build's symmetry floor reaches every conversion's parameters; the synthetic cars are symmetric.
        assert all(c["conversion"]["parameters"]["symmetry_min_cad_mirror_iou"] == 0.9 and
                   not c["conversion"]["symmetry_dropped"] for c in manifest["cars"]), manifest["cars"][0]["conversion"]

        # Flip pairs derived from the data agree with the synthetic names (right_X <-> left_X).
        kp = json.loads((bundle / "keypoints.json").read_text())
        names = kp["names"]
        swap = lambda s: s.replace("right", "\0").replace("left", "right").replace("\0", "left")
        wrong = [(names[a], names[b]) for a, b in kp["flip_pairs"] if swap(names[a]) != names[b]]
        assert kp["pairs_method"] == "mirror_map"
        # 4 cars on the quick schedule (few, noisy votes): a pair named wrong may only join keypoints that
        # lie closer together than two vertex spacings of the template (the rear window's top corner and the
        # C-pillar's top, 0.11 m apart on these cars), at most two such pairs; the two mirror tips, 0.36 m
        # apart with votes on both sides of the plane, pair with themselves (docs/landmarks.md).
        truth = json.loads((inp / "keypoints3d.json").read_text())
        def mirror_gap(a, b):  # mean over the cars of |mirror(a) - b|, from synth's exact keypoints
            gaps = [math.dist((-P[a][0], P[a][1], P[a][2]), P[b]) for P in truth["models"].values()]
            return sum(gaps) / len(gaps)
        assert truth["names"] == names
        far = [(names[a], names[b], mirror_gap(a, b)) for a, b in kp["flip_pairs"]
               if swap(names[a]) != names[b] and mirror_gap(a, b) > 0.15]
        on_plane = [names[k] for k in range(66) if kp["partner"][k] == k]
        assert not far and len(wrong) <= 2 and len(on_plane) <= 2 and len(kp["flip_pairs"]) >= 32, \
            (len(kp["flip_pairs"]), wrong, far, on_plane)

        # The runtime returns names, pairs, confidence and the mirror map (Python bindings, where built).
        try:
            import shapekit
        except ImportError as e:
            print(f"note: bindings not importable ({e}), runtime check skipped")
        else:
            basis = shapekit.ShapeBasis(str(bundle))
            assert list(basis.keypoint_names) == names
            sb = shapekit.ShapeBasis(str(bundle), landmarks="surface_point")
            assert sb.landmark_kind == "surface_point" and np.allclose(
                np.asarray(sb.landmark_map).sum(axis=1), 1)
            assert [list(p) for p in basis.flip_pairs] == kp["flip_pairs"]
            assert np.allclose(np.asarray(basis.landmark_confidence), kp["confidence"])
            assert (np.asarray(basis.mirror_map) == mirror).all()
            g = shapekit.ShapeBasis(str(gsnet), scale=1 / 0.35) if (gsnet / "kpts_mapping").exists() else None
            if g is not None:
                assert len(g.keypoint_names) == 66 and g.keypoint_names[0] == "top_left_c_left_front_car_light"
                assert len(g.flip_pairs) == 0 and len(np.asarray(g.mirror_map)) == 0

        # Broken copies: each problem named on a line of its own, naming the file.
        def bad_mirror(b):
            m = np.load(b / "mirror.npy")
            m[0], m[1] = m[1], m[0]
            np.save(b / "mirror.npy", m)
        lines = broken(bundle, tmp, "mirror", bad_mirror)
        assert any(l.startswith("mirror.npy:") and "involution" in l for l in lines), lines

        lines = broken(bundle, tmp, "basis", lambda b: (b / "pca_components" / "new_merge_1_components.npy").unlink())
        assert any("new_merge_1_components.npy: missing" in l for l in lines), lines

        def bad_keypoints(b):
            k = json.loads((b / "keypoints.json").read_text())
            k["landmarks"][5] = (k["landmarks"][5] + 1) % 1352
            k["confidence"][7] = 1.5
            (b / "keypoints.json").write_text(json.dumps(k))
        lines = broken(bundle, tmp, "keypoints", bad_keypoints)
        assert any("keypoints.json: keypoint 5's landmark" in l for l in lines), lines
        assert any("keypoints.json: confidence of keypoint 7" in l for l in lines), lines

        # Surface points: written by the vote, listed in the manifest, each on its face; a broken copy is named.
        sp = json.loads((bundle / "kpts_mapping" / "surface_points.json").read_text())
        _, faces = read_obj(bundle / "merge_mean_car_shape" / "merge_mean_car_model_0.obj")
        table = np.load(bundle / "kpts_mapping" / "kpts_mapping.npy")
        assert sp["landmark_vertices"] == table[:, 0, 0].tolist()
        assert "kpts_mapping/surface_points.json" in manifest["files"], sorted(manifest["files"])
        for k, q in enumerate(sp["points"]):
            assert q["vertices"] == faces[q["face"]].tolist() and abs(sum(q["weights"]) - 1) < 1e-12, (k, q)
        def bad_surface(b):
            s = json.loads((b / "kpts_mapping" / "surface_points.json").read_text())
            s["points"][2]["weights"] = [0.5, 0.5, 0.5]
            s["points"][3]["face"] = (s["points"][3]["face"] + 1) % len(faces)
            (b / "kpts_mapping" / "surface_points.json").write_text(json.dumps(s))
        lines = broken(bundle, tmp, "surface", bad_surface)
        assert any("surface_points.json: keypoint 2's point has weights" in l for l in lines), lines
        assert any("surface_points.json: keypoint 3's point is not on face" in l for l in lines), lines

        def bad_manifest(b):
            m = json.loads((b / "manifest.json").read_text())
            m["clusters"][0]["components"] += 1
            (b / "manifest.json").write_text(json.dumps(m))
        lines = broken(bundle, tmp, "manifest", bad_manifest)
        assert any(l.startswith("manifest.json: cluster 0 lists") for l in lines), lines

        def bad_mean(b):
            p = b / "merge_mean_car_shape" / "merge_mean_car_model_0.obj"
            p.write_text(p.read_text().replace("v ", "v 1", 1))
        lines = broken(bundle, tmp, "mean", bad_mean)
        assert any("merge_mean_car_model_0.obj: SHA-256 differs" in l for l in lines), lines

        # Robust voting: one annotation turned upside down (roll + pi) is rejected, and says why.
        ann = json.loads((inp / "keypoints_vote.json").read_text())
        ann["annotations"][0]["pose"][0] += np.pi
        (inp / "flipped.json").write_text(json.dumps(ann))
        r = run("landmarks", "--meshes", bundle / "converted", "--annotations", inp / "flipped.json",
                "--models", inp / "car_models.csv", "--intrinsics", inp / "camera_intrinsic.json",
                "--out", tmp / "lm")
        assert "rejected 1 car(s): implausible tilt" in r.stdout, r.stdout
        rej = json.loads((tmp / "lm" / "landmarks.json").read_text())["rejected"]
        assert rej["counts"]["implausible tilt"] == 1
        assert rej["cars"][0]["annotation_id"] == ann["annotations"][0]["id"]

        # Landmarks for a set without annotations: another synthetic set takes the first bundle's table.
        inp2, bundle2 = tmp / "input2", tmp / "bundle2"
        run("synth", "--out", inp2, "--cars", 4, "--instances", 1, "--seed", 5)
        build2 = ["build", "--cad", inp2 / "car_models_json", "--models", inp2 / "car_models.csv", "--out", bundle2,
                  "--schedule", "quick", "--eval", "quick", "--clusters", 2, "--quiet"]
        run(*build2, "--landmarks-from", bundle)
        validate_schemas(bundle2)
        assert ": ok (" in run("validate", bundle2).stdout
        kp2 = json.loads((bundle2 / "keypoints.json").read_text())
        assert kp2["source"] == "transfer" and kp2["landmarks"] == kp["landmarks"] and kp2["names"] == kp["names"]
        assert (np.load(bundle2 / "kpts_mapping" / "kpts_mapping.npy") ==
                np.load(bundle / "kpts_mapping" / "kpts_mapping.npy")).all()
        d = kp2["details"]
        for k in range(66):
            assert 0 <= d["agreement"][k] <= 1
            assert abs(kp2["confidence"][k] - d["source_confidence"][k] * d["agreement"][k]) < 1e-12
        assert np.median(d["agreement"]) > 0.3, d["agreement"]  # two sets of similar cars agree
        man2 = json.loads((bundle2 / "manifest.json").read_text())
        assert man2["inputs"]["annotations"] is None and man2["inputs"]["landmarks_from"]
        # The surface points carry over exactly (faces and weights mean the same point on the shared
        # topology), listed and hashed as a voted bundle lists them, their source recorded.
        sp_file = "kpts_mapping/surface_points.json"
        assert (bundle2 / sp_file).read_bytes() == (bundle / sp_file).read_bytes()
        carried = man2["landmarks_transfer"]["surface_points"]
        assert pathlib.Path(carried["from"]) == (bundle / sp_file).resolve(), carried
        assert carried["sha256"] == man2["files"][sp_file] == manifest["files"][sp_file], carried
        try:
            import shapekit
        except ImportError as e:
            print(f"note: bindings not importable ({e}), transferred surface points not loaded")
        else:
            s1 = shapekit.ShapeBasis(str(bundle), landmarks="surface_point")
            s2 = shapekit.ShapeBasis(str(bundle2), landmarks="surface_point")
            assert s2.landmark_kind == "surface_point"
            assert (np.asarray(s2.landmark_map) == np.asarray(s1.landmark_map)).all()

        # Landmarks from 3D keypoints: the second set's exact keypoints (synth's keypoints3d.json, each car's
        # in its CAD frame), one unknown; the conversions come from bundle2 (--from-shards), so this is fast.
        k3 = json.loads((inp2 / "keypoints3d.json").read_text())
        first = sorted(k3["models"])[0]
        k3["models"][first][4] = None
        (inp2 / "k3.json").write_text(json.dumps(k3))
        bundle3 = tmp / "bundle3"
        build3 = ["build", "--cad", inp2 / "car_models_json", "--models", inp2 / "car_models.csv", "--out", bundle3,
                  "--schedule", "quick", "--eval", "quick", "--clusters", 2, "--quiet", "--from-shards", bundle2]
        run(*build3, "--keypoints3d", inp2 / "k3.json")
        validate_schemas(bundle3)
        assert ": ok (" in run("validate", bundle3).stdout
        check_keypoints3d(bundle3, k3)
        man3 = json.loads((bundle3 / "manifest.json").read_text())
        assert man3["inputs"]["keypoints3d"]["path"].endswith("k3.json") and man3["landmarks"] is None
        # A source without surface points (bundle3's table came from 3D keypoints): none written, said so.
        bundle4 = tmp / "bundle4"
        r = run("build", "--cad", inp2 / "car_models_json", "--models", inp2 / "car_models.csv", "--out", bundle4,
                "--schedule", "quick", "--eval", "quick", "--clusters", 2, "--from-shards", bundle2,
                "--landmarks-from", bundle3)
        assert f"surface points: {bundle3 / sp_file} absent, none written" in r.stdout + r.stderr, r.stdout
        assert not (bundle4 / sp_file).exists()
        man4 = json.loads((bundle4 / "manifest.json").read_text())
        assert man4["landmarks_transfer"]["surface_points"] is None and sp_file not in man4["files"]
        validate_schemas(bundle4)
        assert ": ok (" in run("validate", bundle4).stdout
        # A source whose surface points do not match its own table stops the build, naming the file.
        badsrc = tmp / "badsrc"
        shutil.copytree(bundle, badsrc)
        s = json.loads((badsrc / sp_file).read_text())
        s["landmark_vertices"][0] = (s["landmark_vertices"][0] + 1) % 1352
        (badsrc / sp_file).write_text(json.dumps(s))
        r = run("build", "--cad", inp2 / "car_models_json", "--models", inp2 / "car_models.csv", "--out",
                tmp / "bundle5", "--schedule", "quick", "--eval", "quick", "--clusters", 2, "--quiet",
                "--from-shards", bundle2, "--landmarks-from", badsrc, check=False)
        assert r.returncode == 1 and f"'{badsrc / sp_file}': its points or landmark_vertices do not match" in r.stderr, \
            r.stdout + r.stderr
        assert man3["landmarks_keypoints3d"]["keypoints"][4]["models_with_point"] == 3
        # One landmark source only, and a bad file stops the build before any work, naming the file.
        r = run(*build3, "--keypoints3d", inp2 / "k3.json", "--annotations", inp / "keypoints_vote.json", check=False)
        assert r.returncode == 1 and "--keypoints3d and --annotations/--intrinsics cannot be combined" in r.stderr, r.stderr
        k3["models"][first] = k3["models"][first][:65]
        (inp2 / "bad.json").write_text(json.dumps(k3))
        r = run(*build3, "--keypoints3d", inp2 / "bad.json", check=False)
        assert r.returncode == 1 and f"'{inp2 / 'bad.json'}': model '{first}': 65 points" in r.stderr, r.stderr

        if (gsnet / "kpts_mapping" / "kpts_mapping.npy").exists():
            # GSNet's release is on SoftRas's sphere: other faces, so its vertex ids mean other points here.
            r = run(*build2, "--landmarks-from", gsnet, check=False)
            assert r.returncode != 0 and "template faces" in r.stdout + r.stderr, r.stdout + r.stderr

    if (gsnet / "kpts_mapping" / "kpts_mapping.npy").exists():
        r = run("validate", gsnet)
        assert ": ok (4 clusters, 28 components, 1352 vertices, no manifest)" in r.stdout, r.stdout
    else:
        print(f"note: {gsnet} absent, GSNet's release not validated")
    print("ok")


if __name__ == "__main__":
    main()
