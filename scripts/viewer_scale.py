#!/usr/bin/env python3
"""How the viewer copes with a large bundle: a copy of a report whose index lists N cars (docs/inspect.md).

Usage: scripts/viewer_scale.py REPORT [--cars 3500] [--out DIR]

Copies REPORT (written by `shapekit inspect`), replicates its cars in data/index.js to N (names suffixed,
overview coordinates jittered deterministically, each copy's data file a copy of the original car's), opens
viewer.html in headless Chromium and prints: index.js size, the time from navigation to the overview drawn,
and the time to open the last car in Conversions (one lazy data file), with any console error.
"""
import argparse
import json
import os
import random
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import chromium_cdp  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("report")
    ap.add_argument("--cars", type=int, default=3500)
    ap.add_argument("--out", default="")
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="viewer-scale-")
    if os.path.exists(out):
        shutil.rmtree(out)
    shutil.copytree(a.report, out)
    path = os.path.join(out, "data", "index.js")
    with open(path) as f:
        text = f.read()
    prefix = 'SK.receive("index", '
    index = json.loads(text[len(prefix):text.rindex(")")])
    cars, base = index["cars"], len(index["cars"]["name"])
    rng = random.Random(1)
    grown = {k: [] for k in cars}
    for i in range(a.cars):
        src = i % base
        for k in cars:
            if k == "xy":
                continue
            grown[k].append(cars[k][src] if k != "name" else "%s-%05d" % (cars["name"][src], i))
        x, y = cars["xy"][2 * src], cars["xy"][2 * src + 1]
        grown["xy"] += [None, None] if x is None else [x + rng.gauss(0, 0.3), y + rng.gauss(0, 0.3)]
        if i >= base and cars["file"][src]:
            shutil.copy(os.path.join(out, "data", "car_%d.js" % src), os.path.join(out, "data", "car_%d.js" % i))
            with open(os.path.join(out, "data", "car_%d.js" % i), "r+") as f:
                s = f.read().replace('"car/%d"' % src, '"car/%d"' % i, 1)
                f.seek(0)
                f.write(s)
                f.truncate()
    grown["xy"] = grown.pop("xy")
    index["cars"] = grown
    for c in index["clusters"]:
        c["members"] = [i for i in range(a.cars) if grown["cluster"][i] == c["index"]]
    with open(path, "w") as f:
        f.write(prefix + json.dumps(index) + ");\n")

    b = chromium_cdp.Browser(1280, 800)
    try:
        t0 = time.monotonic()
        b.navigate("file://" + os.path.join(os.path.abspath(out), "viewer.html"))
        b.wait_for("window.SK && SK.state.ready && SK.state.overviewDrawn", timeout=120)
        t1 = time.monotonic()
        last = max(i for i in range(a.cars) if grown["file"][i])
        b.evaluate("SK.openCar(%d)" % last)
        b.wait_for("SK.state.carLoaded", timeout=120)
        t2 = time.monotonic()
        print("cars %d, index.js %.0f kB, overview drawn %.2f s after navigation (%d points), last car opened in "
              "%.2f s, console errors %d" % (a.cars, os.path.getsize(path) / 1024, t1 - t0,
                                             b.evaluate("SK.state.overviewDrawn"), t2 - t1, len(b.errors)))
        for e in b.errors:
            print("  " + e)
    finally:
        b.close()
    if not a.out:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
