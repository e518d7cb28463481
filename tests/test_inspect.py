"""shapekit inspect: the report renders in headless Chromium with all its pictures.

Builds a tiny synthetic bundle (shapekit synth + build with a very short schedule), writes the report, and
opens it in Debian's chromium: the page's own load check (data-images-total / data-images-broken on <body>)
must count every <img> as loaded, and a screenshot must show content. Removing one picture must make the
same check report it broken. Exit 77 (skip) without the CLI or chromium.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

CLI = os.environ.get("SHAPEKIT_CLI", "")
CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)


def run(*args):
    r = subprocess.run([CLI, *args], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def chromium(tmp, *args):
    profile = tempfile.mkdtemp(dir=tmp, prefix="chromium-profile-")
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", "--user-data-dir=" + profile,
           "--virtual-time-budget=10000", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def body_counts(dom):
    m = re.search(r"<body[^>]*>", dom)
    assert m, "no <body> in the dumped DOM"
    total = re.search(r'data-images-total="(\d+)"', m.group(0))
    broken = re.search(r'data-images-broken="(\d+)"', m.group(0))
    assert total and broken, "the page's load check did not run: " + m.group(0)
    return int(total.group(1)), int(broken.group(1))


class InspectReport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="shapekit-inspect-")
        inp = os.path.join(cls.tmp, "input")
        cls.bundle = os.path.join(cls.tmp, "bundle")
        cls.report = os.path.join(cls.tmp, "report")
        status, out = run("synth", "--out", inp, "--cars", "6", "--instances", "8")
        assert status == 0, out
        cls.build_args = ["build", "--cad", os.path.join(inp, "car_models_json"),
                          "--models", os.path.join(inp, "car_models.csv"),
                          "--annotations", os.path.join(inp, "keypoints_vote.json"),
                          "--intrinsics", os.path.join(inp, "camera_intrinsic.json"),
                          "--schedule", "32:4e-4:20", "--views", "6", "--eval", "quick", "--clusters", "2",
                          "--restarts", "4", "--quiet"]
        status, out = run(*cls.build_args, "--out", cls.bundle)
        assert status == 0, out
        status, out = run("inspect", cls.bundle, "--out", cls.report)
        assert status == 0, out
        cls.inspect_output = out

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def index(self):
        with open(os.path.join(self.report, "index.html"), encoding="utf-8") as f:
            return f.read()

    def test_report_files(self):
        html = self.index()
        sources = re.findall(r'<img src="([^"]+)"', html)
        self.assertGreater(len(sources), 30)
        for src in sources:
            path = os.path.join(self.report, src)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", src)
        # Every section the report promises.
        for text in ("Clusters", "Cluster 0", "Modes", "Landmarks on the mean shape", "Members", "Cars",
                     "Landmark reprojection error", "Silhouettes", "IoU"):
            self.assertIn(text, html)
        self.assertIn("%d pictures" % len(sources), self.inspect_output)
        # No temporaries of the atomic writes are left behind.
        for root, _, files in os.walk(self.report):
            for name in files:
                self.assertNotIn(".tmp.", name)

    def test_renders_in_chromium_with_all_images(self):
        url = "file://" + os.path.join(self.report, "index.html")
        dom = chromium(self.tmp, "--dump-dom", url)
        self.assertEqual(dom.returncode, 0, dom.stderr[-2000:])
        total, broken = body_counts(dom.stdout)
        self.assertEqual(total, len(re.findall(r"<img ", self.index())))
        self.assertEqual(broken, 0)
        self.assertIn("shapekit report", dom.stdout)

        shot = os.path.join(self.tmp, "shot.png")
        r = chromium(self.tmp, "--screenshot=" + shot, "--window-size=1280,2400", url)
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        with open(shot, "rb") as f:
            data = f.read()
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        # A page of pictures and tables compresses far worse than a blank one (a blank 1280×2400 PNG is a few KB).
        self.assertGreater(len(data), 60000)

    def test_chromium_check_sees_a_missing_picture(self):
        broken_report = os.path.join(self.tmp, "broken-report")
        shutil.copytree(self.report, broken_report)
        os.remove(os.path.join(broken_report, "img", "cluster0_mean.png"))
        dom = chromium(self.tmp, "--dump-dom", "file://" + os.path.join(broken_report, "index.html"))
        total, broken = body_counts(dom.stdout)
        self.assertEqual(broken, 1)
        self.assertIn("1 picture(s) failed to load", dom.stdout)

    def test_refuses_an_incomplete_bundle(self):
        shard = os.path.join(self.tmp, "shard")
        status, out = run(*self.build_args, "--out", shard, "--shard", "0/2")
        self.assertEqual(status, 0, out)
        status, out = run("inspect", shard, "--out", os.path.join(self.tmp, "r2"))
        self.assertEqual(status, 1)
        self.assertIn("incomplete", out)
        status, out = run("inspect", os.path.join(self.tmp, "nothing"), "--out", os.path.join(self.tmp, "r3"))
        self.assertEqual(status, 1)
        self.assertIn("no manifest", out)


if __name__ == "__main__":
    if not CLI or not os.path.exists(CLI):
        print("SHAPEKIT_CLI not set or missing; skipping")
        sys.exit(77)
    if not CHROMIUM:
        print("chromium not installed; skipping")
        sys.exit(77)
    result = unittest.main(exit=False).result
    sys.exit(0 if result.wasSuccessful() else 1)
