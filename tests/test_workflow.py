"""workflow/Snakefile run locally (`snakemake --cores 2`) on a procedural set with a short schedule.

- killed with SIGKILL after the first models finished, then rerun: no finished model is redone, and the
  bundle equals `shapekit build`'s with the same options byte for byte (meshes, arrays, clustering, PCA and
  keypoint records, the landmark table), the manifest lists the same cars, meshes and figures; a third run
  has nothing to do;
- a model whose CAD file is broken is recorded as failed with its error while the others go on
  (allow_failures builds the bundle from them); a rerun retries that model alone; once the file is fixed, the
  bundle equals the reference;
- a conversion past its per-model timeout is killed and recorded as failed with that reason, and without
  allow_failures the workflow stops with the manifest listing it.
Exit 77 (skip) without the CLI or snakemake.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import workflow_support as ws  # noqa: E402

SNAKEMAKE = ws.require_tools()
CARS = 5


def snakemake(config, *args, cwd):
    return ws.run([SNAKEMAKE, "-s", ws.SNAKEFILE, "--configfile", config, "--cores", "2", *args], cwd=cwd)


def mtimes(work, stamp=False):
    """Model → modification time of its shard's manifest (its job's last run), or with stamp=True of its
    conversion's stamp (written once, when the conversion finished; a job rerun that finds it reuses it)."""
    cars = os.path.join(work, "cars")
    out = {}
    for n in sorted(os.listdir(cars)) if os.path.isdir(cars) else []:
        f = os.path.join(cars, n, "steps", "convert", n + ".json") if stamp else os.path.join(cars, n, "manifest.json")
        if os.path.exists(f):
            out[n] = os.stat(f).st_mtime_ns
    return out


def without_times(record):
    """A record without its timings ("seconds", "cpu_seconds", at any depth) and input paths ("input")."""
    if isinstance(record, dict):
        return {k: without_times(v) for k, v in record.items() if k not in ("seconds", "cpu_seconds", "input")}
    if isinstance(record, list):
        return [without_times(v) for v in record]
    return record


def car_rows(bundle):
    """The manifest's per-car content that does not depend on where or when it ran."""
    cars = ws.manifest(bundle)["cars"]
    return {c["name"]: without_times({k: v for k, v in c.items() if k != "cad"}) for c in cars}


class Workflow(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="shapekit-workflow-")
        cls.input = os.path.join(cls.tmp, "input")
        ws.synth(cls.input, CARS)
        cls.reference = os.path.join(cls.tmp, "reference")
        ws.reference_build(cls.input, cls.reference)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def assert_same_as_reference(self, bundle):
        self.assertEqual(ws.bundle_content(bundle), ws.bundle_content(self.reference))
        self.assertEqual(ws.landmark_table(bundle), ws.landmark_table(self.reference))
        self.assertEqual(car_rows(bundle), car_rows(self.reference))
        m = ws.manifest(bundle)
        self.assertTrue(m["complete"])
        self.assertTrue(m["runtime"]["loadable"])

    def test_killed_then_rerun_equals_build(self):
        root = os.path.join(self.tmp, "kill")
        os.makedirs(root)
        config = os.path.join(root, "config.yaml")
        c = ws.write_config(config, self.input, root)
        # One job at a time, killed (with every child) once two models are converted. A model whose job was
        # killed after its conversion's stamp (in its evaluation, or before Snakemake noted the job done) is
        # rerun, and its build reuses the conversion: its stamp stays as it was.
        p = subprocess.Popen([SNAKEMAKE, "-s", ws.SNAKEFILE, "--configfile", config, "--cores", "1"], cwd=root,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.time() + 120
        while len(mtimes(c["work"])) < 2 and p.poll() is None and time.time() < deadline:
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        finished = mtimes(c["work"], stamp=True)
        self.assertGreaterEqual(len(finished), 2)
        self.assertLess(len(finished), CARS, "the run finished before it was killed")

        status, out = snakemake(config, "--unlock", cwd=root)
        self.assertEqual(status, 0, out)
        status, out = snakemake(config, "--rerun-incomplete", cwd=root)
        self.assertEqual(status, 0, out)
        after = mtimes(c["work"], stamp=True)
        self.assertEqual(len(after), CARS)
        for name, t in finished.items():
            self.assertEqual(after[name], t, name + " was converted again")
        self.assert_same_as_reference(c["out"])
        self.assertTrue(os.path.exists(os.path.join(c["report"], "index.html")))

        status, out = snakemake(config, cwd=root)
        self.assertEqual(status, 0, out)
        self.assertIn("Nothing to be done", out)

    def test_failed_model_contained_retried_fixed(self):
        root = os.path.join(self.tmp, "fail")
        inp = os.path.join(root, "input")
        shutil.copytree(self.input, inp)
        config = os.path.join(root, "config.yaml")
        c = ws.write_config(config, inp, root, allow_failures=True, report="")
        names = sorted(f[:-5] for f in os.listdir(c["cad"]))
        broken = os.path.join(c["cad"], names[1] + ".json")
        with open(broken, "rb") as f:
            good = f.read()
        with open(broken, "w") as f:
            f.write('{"vertices": [[0, 0, 0]], "faces": [[1, 2')

        status, out = snakemake(config, cwd=root)
        self.assertEqual(status, 0, out)
        m = ws.manifest(c["out"])
        self.assertTrue(m["complete"])
        failed = [x for x in m["cars"] if x["status"] == "failed"]
        self.assertEqual([x["name"] for x in failed], [names[1]])
        self.assertIn("conversion failed", failed[0]["error"])
        self.assertIn(names[1] + ".json", failed[0]["error"])
        self.assertEqual(m["run"]["failed"], 1)
        self.assertEqual(sum(len(cl["members"]) for cl in m["clusters"]), CARS - 1)

        before = mtimes(c["work"])
        status, out = snakemake(config, cwd=root)
        self.assertEqual(status, 0, out)
        after = mtimes(c["work"])
        self.assertEqual([n for n in names if after[n] != before[n]], [names[1]], "only the failed model reruns")

        with open(broken, "wb") as f:
            f.write(good)
        status, out = snakemake(config, cwd=root)
        self.assertEqual(status, 0, out)
        self.assertEqual({n for n in names if mtimes(c["work"])[n] != after[n]}, {names[1]})
        self.assert_same_as_reference(c["out"])

    def test_timeout_recorded(self):
        root = os.path.join(self.tmp, "timeout")
        os.makedirs(root)
        config = os.path.join(root, "config.yaml")
        resources = {"convert": {"threads": 1, "mem_mb": 500, "runtime": 5, "timeout_s": 0.2},
                     "gather": {"threads": 1, "mem_mb": 500, "runtime": 5},
                     "report": {"threads": 1, "mem_mb": 500, "runtime": 5}}
        c = ws.write_config(config, self.input, root, resources=resources, report="")
        status, out = snakemake(config, cwd=root)
        self.assertNotEqual(status, 0, "the workflow went on although every model failed: " + out)
        m = ws.manifest(c["out"])
        self.assertFalse(m["complete"])
        self.assertEqual(len(m["cars"]), CARS)
        for car in m["cars"]:
            self.assertEqual(car["status"], "failed")
            self.assertIn("ran past its timeout of 0.2 s", car["error"])
        self.assertFalse(os.path.exists(os.path.join(c["out"], "clusters.json")))


if __name__ == "__main__":
    unittest.main()
