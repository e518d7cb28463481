#!/usr/bin/env bash
# The main job on the embedded default input: installs dependencies, builds, generates the procedural CAD
# set (`shapekit synth`), builds the shape bundle from it (`shapekit build`) and writes the HTML report
# (`shapekit inspect`). Everything lands in demo/ (override with DEMO_DIR=...). A rerun resumes.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
out="${DEMO_DIR:-demo}"
sk=build/bin/shapekit
"$sk" synth --out "$out/input"
"$sk" build --cad "$out/input/car_models_json" --models "$out/input/car_models.csv" \
  --annotations "$out/input/keypoints_vote.json" --intrinsics "$out/input/camera_intrinsic.json" \
  --out "$out/bundle"
"$sk" inspect "$out/bundle" --out "$out/report"
echo "bundle: $out/bundle   report: $out/report/index.html"
