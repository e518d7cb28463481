"""What the workflow tests (test_workflow.py, test_workflow_slurm.py) share: a small procedural input, the
workflow's configuration for it, the reference `shapekit build` with the same options, and the bundle's
content to compare. Not a test itself (CTest runs only test_*.py)."""
import hashlib
import json
import os
import shutil
import subprocess

from python_test_support import skip

CLI = os.environ.get("SHAPEKIT_CLI", "")
SNAKEFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "workflow", "Snakefile")
# A short schedule: the test is about the workflow, not the conversion's quality.
OPTIONS = {"schedule": "32:4e-4:20", "views": 6, "eval": "quick", "clusters": 2, "restarts": 4}


def require_tools():
    """The CLI and Debian's snakemake, or a skip naming what is missing."""
    if not CLI or not os.access(CLI, os.X_OK):
        skip("SHAPEKIT_CLI is not set to the built shapekit (run through CTest)")
    snakemake = shutil.which("snakemake")
    if not snakemake:
        skip("snakemake not found (Debian package snakemake; scripts/install-deps.sh installs it)")
    return snakemake


def run(args, **kw):
    r = subprocess.run(args, capture_output=True, text=True, **kw)
    return r.returncode, r.stdout + r.stderr


def synth(folder, cars):
    status, out = run([CLI, "synth", "--out", folder, "--cars", str(cars), "--instances", "8"])
    assert status == 0, out


def inputs(folder):
    return {"cad": os.path.join(folder, "car_models_json"), "models": os.path.join(folder, "car_models.csv"),
            "annotations": os.path.join(folder, "keypoints_vote.json"),
            "intrinsics": os.path.join(folder, "camera_intrinsic.json")}


def reference_build(folder, out):
    """`shapekit build` on one machine with the workflow's options."""
    i = inputs(folder)
    args = [CLI, "build", "--cad", i["cad"], "--models", i["models"], "--annotations", i["annotations"],
            "--intrinsics", i["intrinsics"], "--out", out, "--quiet"]
    for key, value in OPTIONS.items():
        args += ["--" + key, str(value)]
    status, text = run(args)
    assert status == 0, text


def write_config(path, folder, root, **overrides):
    """The workflow's configuration (JSON is YAML) for input `folder`, outputs under `root`."""
    config = {**inputs(folder), "out": os.path.join(root, "bundle"), "work": os.path.join(root, "work"),
              "report": os.path.join(root, "report"), "shapekit": CLI, "options": dict(OPTIONS),
              "allow_failures": False}
    config.update(overrides)
    with open(path, "w") as f:
        json.dump(config, f, indent=1)
    return config


def bundle_content(bundle):
    """SHA-256 of each of the bundle's arrays and meshes, and of the clustering and PCA records: what must
    equal `shapekit build`'s byte for byte (manifest.json and landmarks.json also hold paths and times)."""
    out = {}
    for root, _, files in os.walk(bundle):
        rel_root = os.path.relpath(root, bundle)
        if rel_root.split(os.sep)[0] == "steps":
            continue
        for f in files:
            rel = os.path.normpath(os.path.join(rel_root, f))
            if f.endswith((".obj", ".npy")) or rel in ("clusters.json", "basis.json", "keypoints.json"):
                with open(os.path.join(root, f), "rb") as fh:
                    out[rel] = hashlib.sha256(fh.read()).hexdigest()
    return out


def manifest(bundle):
    with open(os.path.join(bundle, "manifest.json")) as f:
        return json.load(f)


def landmark_table(bundle):
    """landmarks.json without the fields that name where its inputs were."""
    with open(os.path.join(bundle, "landmarks.json")) as f:
        record = json.load(f)
    for key in ("meshes", "annotations"):
        record["settings"].pop(key)
    return record
