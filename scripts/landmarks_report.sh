#!/usr/bin/env bash
# The held-out landmark table of docs/landmarks.md: vote on one half of the annotated images (split a or b,
# SplitMix64(image id) & 1), measure the reprojection error on the other half, for both vote directions with
# and without the visibility test, next to GSNet's own kpts_mapping.npy on GSNet's meshes on the same cars.
#
#   scripts/landmarks_report.sh [BUILD_DIR] [CONVERTED_MESH_DIR]
#
# BUILD_DIR defaults to build; CONVERTED_MESH_DIR (optional, meshes in metres named <name>.obj or <id>.obj)
# adds rows for our own converted meshes (the reference stays GSNet's table on GSNet's meshes). Rows marked
# "surface points" measure the same run's landmarks refined to surface points (landmarks/surface_points.h)
# in place of the vertices, on the same held-out cars.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
converted="${2:-}"
cli="$build/bin/shapekit"
shared="${SHAPEKIT_SHARED_DIR:-$here/../shared}"
apollo="$shared/data/apollocar3d"
gsnet="$shared/reference/gsnet-release"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

row() {  # label meshes scale split [extra args...]; SURFACE=1 adds the surface points' row
  local label="$1" meshes="$2" scale="$3" split="$4"
  shift 4
  "$cli" landmarks --meshes "$meshes" --scale "$scale" --annotations "$apollo/keypoints_vote.json" \
    --models "$apollo/car_models.csv" --intrinsics "$apollo/camera_intrinsic.json" --out "$work/out" \
    --split "$split" --reference "$gsnet/kpts_mapping/kpts_mapping.npy" --reference-meshes "$gsnet/car_deform_result" \
    --reference-scale 2.857142857142857 "$@" >/dev/null 2>&1
  /usr/bin/python3 - "$work/out/landmarks.json" "$label" "$split" "${SURFACE:-0}" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
r = d["error"]["reference"]
measured = "b" if sys.argv[3] == "a" else "a"
rows = [(sys.argv[2], d["error"]["held_out"])]
if sys.argv[4] == "1":
    rows.append((sys.argv[2] + ", surface points", d["error"]["surface_held_out"]))
for label, e in rows:
    print(f"| {label} | {sys.argv[3]} → {measured} | {e['cars']} | {e['count']} | {e['median_px']:.2f} | {e['mean_px']:.2f} | "
          f"{100 * e['within_5pct']:.1f} % | {r['median_px']:.2f} | {r['mean_px']:.2f} | {100 * r['within_5pct']:.1f} % | "
          f"{len(d['shared_vertices'])} |")
PY
}

echo "| ours: meshes, direction, visibility | vote → measured | cars | pairs | median px | mean px | ≤ 5 % bbox | GSNet table median px | mean px | ≤ 5 % bbox | shared-vertex groups |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for split in a b; do
  for direction in keypoint vertex; do
    SURFACE=$([[ $direction == keypoint ]] && echo 1 || echo 0) \
      row "GSNet meshes, $direction, z-buffer" "$gsnet/car_deform_result" 2.857142857142857 "$split" --direction "$direction"
    row "GSNet meshes, $direction, all vertices" "$gsnet/car_deform_result" 2.857142857142857 "$split" \
      --direction "$direction" --no-visibility
  done
  if [[ -n "$converted" ]]; then
    SURFACE=1 row "converted meshes, keypoint, z-buffer" "$converted" 1 "$split"
  fi
done
