"""shapekit inspect's WebGL viewer (viewer.html), driven in headless Chromium over the DevTools protocol.

Builds a tiny synthetic bundle (shapekit synth + build with a very short schedule), writes the report and
opens viewer.html from disk (file://, no server). Every view must draw (a WebGL canvas that is not blank, the
overview's points) with no console error, exception or failed load; real mouse events then move a mode slider
(the page's blend must match the C++ blend of the Python module), click a landmark (its name, partner and
top-T vote table appear) and click a car in the overview (it opens in Conversions). The static pictures must be
framed around their meshes. Bad input: a missing car mesh and a one-member cluster are stated on the page and
on stderr, an inconsistent bundle is refused with the reason. Exit 77 (skip) without the CLI or chromium.

SHAPEKIT_VIEWER_SCREENSHOTS=DIR saves a screenshot of each view there (docs/inspect.md's pictures).
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chromium_cdp  # noqa: E402

import numpy as np  # noqa: E402

CLI = os.environ.get("SHAPEKIT_CLI", "")
SHOTS = os.environ.get("SHAPEKIT_VIEWER_SCREENSHOTS", "")


def run(*args):
    r = subprocess.run([CLI, *args], capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def build_args(inp, clusters):
    return ["build", "--cad", os.path.join(inp, "car_models_json"), "--models", os.path.join(inp, "car_models.csv"),
            "--annotations", os.path.join(inp, "keypoints_vote.json"),
            "--intrinsics", os.path.join(inp, "camera_intrinsic.json"), "--schedule", "32:4e-4:20", "--views", "6",
            "--eval", "quick", "--clusters", str(clusters), "--restarts", "4", "--quiet"]


def png_rgb(path):
    """Pixels of an 8-bit RGB or RGBA PNG as rows of bytes (stdlib only: zlib and the five row filters)."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and color in (2, 6), path
            bpp = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw, stride, rows, prev = zlib.decompress(idat), width * bpp, [], bytearray(width * bpp)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return width, height, bpp, rows


def border_touched(path):
    """Whether any pixel on the picture's outermost ring differs from the white background."""
    w, h, bpp, rows = png_rgb(path)
    white = b"\xff" * 3

    def px(x, y):
        return rows[y][x * bpp:x * bpp + 3]
    ring = [(x, 0) for x in range(w)] + [(x, h - 1) for x in range(w)] + \
           [(0, y) for y in range(h)] + [(w - 1, y) for y in range(h)]
    return any(px(x, y) != white for x, y in ring)


class Viewer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="shapekit-viewer-")
        cls.input = os.path.join(cls.tmp, "input")
        cls.bundle = os.path.join(cls.tmp, "bundle")
        status, out, err = run("synth", "--out", cls.input, "--cars", "5", "--instances", "8")
        assert status == 0, out + err
        status, out, err = run(*build_args(cls.input, 2), "--out", cls.bundle)
        assert status == 0, out + err
        cls.report = os.path.join(cls.tmp, "report")
        status, out, err = run("inspect", cls.bundle, "--out", cls.report)
        assert status == 0, out + err
        with open(os.path.join(cls.bundle, "manifest.json")) as f:
            cls.manifest = json.load(f)
        with open(os.path.join(cls.bundle, "keypoints.json")) as f:
            cls.keypoints = json.load(f)
        cls.browser = chromium_cdp.Browser(1280, 800)

    @classmethod
    def tearDownClass(cls):
        cls.browser.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def open(self, report=None):
        b = self.browser
        b.errors.clear()
        b.navigate("file://" + os.path.join(report or self.report, "viewer.html"))
        b.wait_for("window.SK && SK.state.ready")
        return b

    def click_tab(self, view):
        r = self.browser.evaluate("(function(){var r=document.querySelector('#tabs button[data-view=%s]')"
                                  ".getBoundingClientRect();return [r.left+r.width/2,r.top+r.height/2];})()" % view)
        self.browser.click(*r)
        self.assertEqual(self.browser.evaluate("SK.state.view"), view)

    def assert_canvas_drawn(self):
        stats = self.browser.evaluate("SK.canvasStats()")
        # A car fills a good part of the picture; a blank canvas has no pixel off the background.
        self.assertGreater(stats["drawn"], 0.05 * stats["width"] * stats["height"], stats)

    def shot(self, name):
        if SHOTS:
            os.makedirs(SHOTS, exist_ok=True)
            self.browser.screenshot(os.path.join(SHOTS, "inspect_%s.png" % name))

    def test_every_view_draws_without_errors(self):
        b = self.open()
        cars = len(self.manifest["cars"])
        self.assertEqual(b.evaluate("SK.state.overviewDrawn"), cars)
        self.shot("overview")
        for view in ("clusters", "modes", "landmarks", "conversions"):
            self.click_tab(view)
            if view == "conversions":
                b.wait_for("SK.state.carLoaded")
            else:
                b.wait_for("SK.data['cluster/0'] !== undefined")
            self.assert_canvas_drawn()
            if view != "modes" and view != "landmarks":
                self.shot(view)
        # The only problems of this bundle: a cluster of one car, where K-means made one.
        self.assertTrue(all("has one member" in p for p in b.evaluate("SK.problems")), b.evaluate("SK.problems"))
        self.assertEqual(b.errors, [])

    def test_mode_slider_blends_as_the_cpp_runtime(self):
        try:
            import shapekit
        except ImportError as e:
            self.skipTest("the shapekit module is not importable (%s): no C++ blend to compare with" % e)
        b = self.open()
        # The first cluster that has a mode.
        k = next(c["index"] for c in self.manifest["clusters"] if c["components"] > 0)
        b.evaluate("SK.state.cluster = %d" % k)
        self.click_tab("modes")
        b.wait_for("!!document.getElementById('mode0') && typeof SK.modePositions === 'function'")
        before = np.array(b.evaluate("SK.modePositions()"))
        r = b.evaluate("(function(){var r=document.getElementById('mode0').getBoundingClientRect();"
                       "return [r.left, r.top + r.height / 2, r.width];})()")
        b.click(r[0] + 0.85 * r[2], r[1])  # a real click on the slider's track, at +2.1σ or so
        b.wait_for("SK.state.modes.blends >= 1")
        s = b.evaluate("SK.state.modes.sigma")
        self.assertGreater(s[0], 1.5)
        self.assertTrue(all(v == 0 for v in s[1:]))
        self.assertEqual(b.evaluate("document.querySelector('output').textContent"), "%.2f\u03c3" % s[0])
        after = np.array(b.evaluate("SK.modePositions()"))

        basis = shapekit.ShapeBasis(self.bundle)
        sigma = np.sqrt(self.manifest["clusters"][k]["variance"][0])
        probs = np.zeros(basis.num_clusters)
        probs[k] = 1
        coeffs = np.zeros(basis.num_components)
        coeffs[basis.component_offsets[k]] = s[0] * sigma
        cpp = basis.blend(probs, coeffs).reshape(-1)
        mean = basis.blend(probs, np.zeros(basis.num_components)).reshape(-1)
        self.assertLess(np.abs(before - mean).max(), 1e-5)  # float32 files
        self.assertGreater(np.abs(after - mean).max(), 1e-3)  # the shape moved
        self.assertLess(np.abs(after - cpp).max(), 1e-5)
        self.shot("modes")
        self.assertEqual(b.errors, [])

    def test_click_on_a_landmark_shows_its_votes_and_partner(self):
        b = self.open()
        self.click_tab("landmarks")
        b.wait_for("typeof SK.landmarkScreen === 'function'")
        hit = None
        for j in range(len(self.keypoints["landmarks"])):
            p = b.evaluate("SK.landmarkScreen(%d)" % j)
            partner = [q[1 - q.index(j)] for q in self.keypoints["flip_pairs"] if j in q]
            if p and partner:
                hit = j, p, partner[0]
                break
        self.assertIsNotNone(hit, "no paired landmark is visible from the default camera")
        j, p, partner = hit
        self.assertIsNone(b.evaluate("SK.state.landmark.selected"))
        b.click(p["x"], p["y"])
        self.assertEqual(b.evaluate("SK.state.landmark.selected"), j)
        self.assertEqual(b.evaluate("SK.state.landmark.partner"), partner)
        info = b.evaluate("document.getElementById('landmark-info').textContent")
        self.assertIn(self.keypoints["names"][j], info)
        self.assertIn(self.keypoints["names"][partner], info)
        top = np.load(os.path.join(self.bundle, "kpts_mapping", "kpts_mapping.npy"))[j]
        top = top[top[:, 0] >= 0]
        rows = b.evaluate("Array.prototype.map.call(document.querySelectorAll('#top-table tr'), function (r) {"
                          "return Array.prototype.map.call(r.cells, function (c) { return c.textContent; }); })")
        self.assertEqual(rows[0], ["rank", "vertex", "votes"])
        self.assertEqual([[int(v), int(n)] for _, v, n in rows[1:]], top.tolist())
        self.assert_canvas_drawn()
        self.shot("landmarks")
        self.assertEqual(b.errors, [])

    def test_click_in_the_overview_opens_the_car(self):
        b = self.open()
        car = 3
        p = b.evaluate("SK.overviewPoint(%d)" % car)
        b.click(p["x"], p["y"])
        self.assertEqual(b.evaluate("SK.state.view"), "conversions")
        self.assertEqual(b.evaluate("SK.state.car"), car)
        b.wait_for("SK.state.carLoaded")
        self.assertIn(self.manifest["cars"][car]["name"], b.evaluate("document.getElementById('panel').textContent"))
        self.assert_canvas_drawn()
        self.assertEqual(b.errors, [])

    def test_static_pictures_are_framed_around_their_mesh(self):
        img = os.path.join(self.report, "img")
        pictures = sorted(os.listdir(img))
        self.assertTrue(any("_mode" in f for f in pictures) and any("_sil" in f for f in pictures))
        touched = [f for f in pictures if border_touched(os.path.join(img, f))]
        self.assertEqual(touched, [])

    def test_a_missing_mesh_is_stated_and_drawn_around(self):
        bundle = os.path.join(self.tmp, "missing-mesh")
        shutil.copytree(self.bundle, bundle)
        car = self.manifest["cars"][2]
        os.remove(os.path.join(bundle, car["mesh"]))
        report = os.path.join(self.tmp, "missing-mesh-report")
        status, out, err = run("inspect", bundle, "--out", report)
        self.assertEqual(status, 0, out + err)
        self.assertIn("warning: car %s: its converted mesh" % car["name"], err)
        with open(os.path.join(report, "index.html")) as f:
            self.assertIn("car %s: its converted mesh" % car["name"], f.read())
        self.assertFalse(os.path.exists(os.path.join(report, "data", "car_2.js")))
        b = self.open(report)
        self.assertIn(car["name"], b.evaluate("document.getElementById('problems').textContent"))
        b.evaluate("SK.openCar(2)")
        self.assertIn("missing", b.evaluate("document.getElementById('panel').textContent"))
        self.click_tab("clusters")
        b.wait_for("SK.data['cluster/0'] !== undefined")
        self.assert_canvas_drawn()
        self.assertEqual(b.errors, [])

    def test_a_one_member_cluster_is_stated(self):
        # The build again with more clusters than pairs of cars: the conversions are reused. Without
        # shrinkage a one-member cluster has no component of its own (with it, it borrows the set's).
        bundle = os.path.join(self.tmp, "singleton")
        shutil.copytree(self.bundle, bundle)
        status, out, err = run(*build_args(self.input, 4), "--shrinkage", "0", "--out", bundle)
        self.assertEqual(status, 0, out + err)
        report = os.path.join(self.tmp, "singleton-report")
        status, out, err = run("inspect", bundle, "--out", report)
        self.assertEqual(status, 0, out + err)
        self.assertIn("has one member", err)
        with open(os.path.join(bundle, "manifest.json")) as f:
            single = [c["index"] for c in json.load(f)["clusters"] if c["size"] == 1]
        self.assertGreater(len(single), 0)
        b = self.open(report)
        for k in single:
            self.assertIn("cluster %d has one member" % k, b.evaluate("document.getElementById('problems').textContent"))
        b.evaluate("SK.state.cluster = %d; SK.setView('modes')" % single[0])
        b.wait_for("SK.data['cluster/%d'] !== undefined" % single[0])
        self.assertIn("no PCA component", b.evaluate("document.getElementById('panel').textContent"))
        self.assert_canvas_drawn()
        self.assertEqual(b.errors, [])

    def test_without_three_js_inspect_stops_and_no_viewer_skips_it(self):
        report = os.path.join(self.tmp, "no-three")
        r = subprocess.run([CLI, "inspect", self.bundle, "--out", report], capture_output=True, text=True,
                           env=dict(os.environ, SHAPEKIT_THREE_DIR=os.path.join(self.tmp, "nothing")))
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("three.min.js", r.stderr)
        self.assertIn("libjs-three", r.stderr)
        self.assertFalse(os.path.exists(report))
        status, out, err = run("inspect", self.bundle, "--out", report, "--no-viewer")
        self.assertEqual(status, 0, out + err)
        self.assertFalse(os.path.exists(os.path.join(report, "viewer.html")))
        with open(os.path.join(report, "index.html")) as f:
            self.assertNotIn("viewer.html", f.read())

    def test_an_inconsistent_bundle_is_refused(self):
        bundle = os.path.join(self.tmp, "inconsistent")
        shutil.copytree(self.bundle, bundle)
        manifest = dict(self.manifest)
        manifest["clusters"] = [json.loads(json.dumps(c)) for c in self.manifest["clusters"]]
        manifest["clusters"][0]["components"] += 1
        with open(os.path.join(bundle, "manifest.json"), "w") as f:
            json.dump(manifest, f)
        status, out, err = run("inspect", bundle, "--out", os.path.join(self.tmp, "r-inconsistent"))
        self.assertEqual(status, 1, out + err)
        self.assertIn("manifest.json", err)
        self.assertIn("components", err)
        self.assertIn("inconsistent", err)

        # A member that is no car of the manifest; a size other than the member count.
        for edit, reason in ((lambda c: c["members"].__setitem__(0, "no-such-car"), "no-such-car"),
                             (lambda c: c.update(size=c["size"] + 1), "size")):
            manifest["clusters"] = [json.loads(json.dumps(c)) for c in self.manifest["clusters"]]
            edit(manifest["clusters"][0])
            with open(os.path.join(bundle, "manifest.json"), "w") as f:
                json.dump(manifest, f)
            status, out, err = run("inspect", bundle, "--out", os.path.join(self.tmp, "r-inconsistent"))
            self.assertEqual(status, 1, out + err)
            self.assertIn(reason, err)
            self.assertIn("inconsistent", err)

        with open(os.path.join(bundle, "manifest.json"), "w") as f:
            json.dump(self.manifest, f)
        os.remove(os.path.join(bundle, "pca_components", "new_merge_1_components.npy"))
        status, out, err = run("inspect", bundle, "--out", os.path.join(self.tmp, "r-no-basis"))
        self.assertEqual(status, 1, out + err)
        self.assertIn("new_merge_1_components.npy", err)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "r-no-basis", "viewer.html")))


if __name__ == "__main__":
    if not CLI or not os.path.exists(CLI):
        print("SHAPEKIT_CLI not set or missing; skipping")
        sys.exit(77)
    if not chromium_cdp.CHROMIUM:
        print("chromium not installed; skipping")
        sys.exit(77)
    result = unittest.main(exit=False).result
    sys.exit(0 if result.wasSuccessful() else 1)
