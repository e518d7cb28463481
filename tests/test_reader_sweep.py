"""scripts/reader_sweep.sh on a small folder of good, bad and flat files, with the real CLI, then with stand-in
CLIs that crash, hang or print a two-line error: the summary counts each kind and the script fails on
them. Exit 77 (skip) without the CLI, bash or timeout.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import python_test_support as support  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "reader_sweep.sh")
CLI = os.environ.get("SHAPEKIT_CLI", os.path.join(ROOT, "build", "bin", "shapekit"))
if not os.access(CLI, os.X_OK) or not shutil.which("bash") or not shutil.which("timeout"):
    support.skip(f"the CLI ({CLI}), bash or timeout is missing")

TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def sweep(folder, out, *extra, cli=CLI, seconds=300):
    env = dict(os.environ, SHAPEKIT=cli, SWEEP_SECONDS=str(seconds))
    return subprocess.run(["bash", SCRIPT, folder, out, *extra], env=env, capture_output=True, text=True, timeout=600)


class ReaderSweep(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="sweep-")
        self.cad = os.path.join(self.dir, "cad")
        os.makedirs(os.path.join(self.cad, "sub"))
        with open(os.path.join(self.cad, "tetra.obj"), "w") as f:
            f.write(TETRA)
        with open(os.path.join(self.cad, "sub", "flat.obj"), "w") as f:
            f.write("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        with open(os.path.join(self.cad, "broken.ply"), "w") as f:
            f.write("ply\nformat ascii 1.0\nelement vertex 3\n")
        with open(os.path.join(self.cad, "notes.txt"), "w") as f:  # not a mesh file: left out
            f.write("read me\n")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def rows(self, tsv):
        with open(tsv) as f:
            return [line.rstrip("\n").split("\t") for line in f]

    def test_real_cli_reads_refuses_and_converts(self):
        tsv = os.path.join(self.dir, "sweep.tsv")
        r = sweep(self.cad, tsv, "--deform")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("info: 3 files, 2 read, 1 refused (0 not one line naming the file), 0 crashed, 0 timed out",
                      r.stdout)
        self.assertIn("deform: 2 files, 1 read, 1 refused (0 not one line naming the file), 0 crashed, 0 timed out",
                      r.stdout)
        rows = {(row[0], row[1]): row for row in self.rows(tsv)}
        self.assertEqual(rows[("broken.ply", "info")][2], "1")
        self.assertEqual(rows[("broken.ply", "info")][5], "1")  # the error names the file
        self.assertIn("the model is flat", rows[("sub/flat.obj", "deform")][6])
        self.assertEqual(rows[("tetra.obj", "deform")][2], "0")

    def stand_in(self, body):
        path = os.path.join(self.dir, "fake-shapekit")
        with open(path, "w") as f:
            f.write("#!/bin/bash\n" + body)
        os.chmod(path, 0o755)
        return path

    def test_crashes_hangs_and_bad_errors_fail_the_sweep(self):
        # For each file, the stand-in behaves by the file's name: a segfault, a hang, a two-line error.
        fake = self.stand_in(
            'f="${@: -1}"\n'
            'case "$f" in\n'
            '  *tetra.obj) kill -SEGV $$ ;;\n'
            '  *flat.obj) sleep 30 ;;\n'
            '  *broken.ply) echo "error: $f is bad" >&2; echo "second line" >&2; exit 1 ;;\n'
            'esac\n')
        tsv = os.path.join(self.dir, "fake.tsv")
        r = sweep(self.cad, tsv, cli=fake, seconds=2)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("info: 3 files, 0 read, 1 refused (1 not one line naming the file), 1 crashed, 1 timed out",
                      r.stdout)


if __name__ == "__main__":
    unittest.main()
