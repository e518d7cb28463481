#!/usr/bin/env python3
"""Screenshots of each view of a report's viewer.html, for docs/inspect.md.

Usage: scripts/viewer_screenshots.py REPORT OUTDIR

Opens REPORT/viewer.html in headless Chromium (tests/chromium_cdp.py) at 1280x720 and writes
OUTDIR/inspect_{overview,clusters,modes,landmarks,conversions}.png: the overview, cluster 0's mean and
members, cluster 0's first mode at +2 sigma, the best-voted paired landmark selected, the first car in
Conversions. Fails on any console error.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import chromium_cdp  # noqa: E402


def main():
    report, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    b = chromium_cdp.Browser(1280, 720)
    try:
        b.navigate("file://" + os.path.join(os.path.abspath(report), "viewer.html"))
        b.wait_for("window.SK && SK.state.ready && SK.state.overviewDrawn")
        b.screenshot(os.path.join(out, "inspect_overview.png"))
        b.evaluate("SK.setView('clusters')")
        b.wait_for("SK.data['cluster/0'] !== undefined")
        b.screenshot(os.path.join(out, "inspect_clusters.png"))
        b.evaluate("SK.setView('modes')")
        b.wait_for("!!document.getElementById('mode0')")
        b.evaluate("(function(){var s=document.getElementById('mode0'); s.value=2; "
                   "s.dispatchEvent(new Event('input'));})()")
        b.screenshot(os.path.join(out, "inspect_modes.png"))
        b.evaluate("SK.setView('landmarks')")
        b.wait_for("typeof SK.landmarkScreen === 'function'")
        # The visible paired landmark with the most votes.
        j = b.evaluate("(function(){var k=SK.index.keypoints, best=null;"
                       "for (var j=0;j<k.landmark.length;++j){var paired=k.flip_pairs.some(function(p){return p.indexOf(j)>=0;});"
                       "if(paired&&SK.landmarkScreen(j)&&(best===null||k.votes[j]>k.votes[best]))best=j;}return best;})()")
        if j is not None:
            p = b.evaluate("SK.landmarkScreen(%d)" % j)
            b.click(p["x"], p["y"])
        b.screenshot(os.path.join(out, "inspect_landmarks.png"))
        b.evaluate("SK.openCar(0)")
        b.wait_for("SK.state.carLoaded")
        b.screenshot(os.path.join(out, "inspect_conversions.png"))
        if b.errors:
            sys.exit("console errors:\n" + "\n".join(b.errors))
    finally:
        b.close()


if __name__ == "__main__":
    main()
