#!/bin/bash
# Public vehicle test meshes: convert and evaluate them with the current converter, one at a time, and
# tabulate the per-object figures. The meshes stay out of the repository (their sources and licences are
# listed below and in $MESHES/README.md); docs/conversion.md ("Public meshes") reports the figures.
#
#   scripts/public_meshes.sh [MESHES_DIR] [OUT_DIR] [extra shapekit deform options...]
#
# MESHES_DIR (default /work/testmeshes) holds raw/ as README.md describes; derived/ is made from it (one
# repaired glTF, see below). Every file is read as published, through shapekit's own readers (glTF and FBX
# through assimp, with every node transform applied). Each is converted with the frame options of its row
# (`shapekit deform --threads 1`, default schedule, one at a time) and timed with /usr/bin/time, then all are
# evaluated (`shapekit eval`, 100 views, flipped faces against the default template). OUT_DIR/table.md is
# the per-object table; OUT_DIR/eval.json and OUT_DIR/meshes/<name>.json hold the full records;
# OUT_DIR/pictures/<name>.png each object's 4 worst views (`eval --view-pictures`).
set -euo pipefail
MESHES=${1:-/work/testmeshes}
OUT=${2:-/tmp/public_meshes}
shift $(( $# > 2 ? 2 : $# )) || true
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CLI=${SHAPEKIT:-$ROOT/build/bin/shapekit}

# Where each raw file comes from (public GitHub repositories; `git show COMMIT:PATH` from a clone):
#   o3dv_car.glb                 kovacsv/Online3DViewer      website/assets/models/car.glb            MIT
#   CesiumMilkTruck/*            bmwcarit/ramses-composer    resources/meshes/CesiumMilkTruck/        CC-BY 4.0 (Cesium)
#   ToyCar/*                     bmwcarit/ramses-composer    resources/meshes/ToyCar/                 CC0 (Khronos sample)
#   quaternius/*.fbx             beep2bleep/FreeAssetsByKenneyNLandQuaternius @ dea756b,
#                                "FreeModels by Quaternius[Patreon]/Vehicles/<pack>/FBX/<name>.fbx"   CC0 (Quaternius)
#   other/hanweizhe_motorcycle.glb, other/hanweizhe_bicycle.glb
#                                hanweizhe95/3d_models @ 0c9c069  motorcycle.glb, bicycle.glb      no licence stated:
#                                measured here only, never redistributed
# The ramses-composer copy of Cesium's milk truck is a test asset with altered node transforms (the root
# rotated by an arbitrary quaternion, the rear axle scaled by (2, 0, 1.5)); derived/cesium_milk_truck.gltf
# puts back the transforms of three.js's copy of the same Khronos model
# (mrdoob/three.js examples/models/gltf/CesiumMilkTruck/glTF-Embedded): truck +y up, both axles unscaled.
mkdir -p "$MESHES/derived" "$OUT/cad"
truck=$MESHES/derived/cesium_milk_truck.gltf
[ -f "$truck" ] || /usr/bin/python3 - "$MESHES/raw/CesiumMilkTruck/CesiumMilkTruck.gltf" "$truck" <<'EOF'
import json, sys
doc = json.load(open(sys.argv[1]))
nodes = {n.get("name"): n for n in doc["nodes"]}
nodes["Yup2Zup"]["rotation"] = [0.7071067811865476, 0, 0, 0.7071067811865476]  # +90 deg about x
nodes["Node.001"].pop("scale", None)
doc["buffers"][0]["uri"] = "../raw/CesiumMilkTruck/" + doc["buffers"][0]["uri"]
doc.pop("images", None), doc.pop("textures", None)
for m in doc.get("materials", []):
    m.get("pbrMetallicRoughness", {}).pop("baseColorTexture", None)
json.dump(doc, open(sys.argv[2], "w"), indent=1)
EOF

# name, file under MESHES, kind, frame options. glTF is +y up by its specification; the FBX files' axes and
# centimetres are read off their bounding boxes (wheels at the low end of the up axis; --front names the
# length axis, its sign not checked: the symmetric conversion and the 100 evaluation views do not depend on
# it). The aircraft need --front: a wingspan at least as long as the fuselage would be taken for the length.
Q=raw/quaternius
ROWS=(
  "o3dv_car|raw/o3dv_car.glb|low-poly car|--up +y"
  "cesium_milk_truck|derived/cesium_milk_truck.gltf|box truck|--up +y"
  "toy_car|raw/ToyCar/ToyCar.gltf|toy car on a cloth|--up +y"
  "q_normal_car|$Q/NormalCar1.fbx|car (hatchback)|--up +z --front +y --unit cm"
  "q_sports_car|$Q/SportsCar.fbx|sports car|--up +z --front +y --unit cm"
  "q_suv|$Q/SUV.fbx|SUV|--up +z --front +y --unit cm"
  "q_taxi|$Q/Taxi.fbx|taxi (low poly)|--up +y --front +z --unit cm"
  "q_ambulance|$Q/Ambulance.fbx|ambulance (van)|--up +y --front +z --unit cm"
  "q_bus|$Q/Bus.fbx|bus|--up +y --front +x --unit cm"
  "q_school_bus|$Q/SchoolBus.fbx|school bus|--up +y --front +x --unit cm"
  "q_bicycle|$Q/Bicycle.fbx|bicycle|--up +y --front +z --unit cm"
  "q_airliner|$Q/Commercial_Airplane.fbx|airliner|--up +y --front +x --unit cm"
  "q_jet|$Q/Military_Airplane.fbx|military jet|--up +y --front +z --unit cm"
  "q_private_plane|$Q/Private_plane.fbx|private plane|--up +y --front +z --unit cm"
  "h_motorcycle|raw/other/hanweizhe_motorcycle.glb|motorcycle|--up +y"
  "h_bicycle|raw/other/hanweizhe_bicycle.glb|bicycle|--up +y"
)
: > "$OUT/rows.tsv"
for row in "${ROWS[@]}"; do
  IFS='|' read -r name file kind opts <<<"$row"
  src=$MESHES/$file
  ext=${src##*.}
  ln -sf "$src" "$OUT/cad/$name.$ext"
  # shellcheck disable=SC2086  # opts is a list of options
  if ! /usr/bin/time -f "%U %S %e %M" -o "$OUT/$name.time" \
      "$CLI" deform --cad "$OUT/cad/$name.$ext" --out "$OUT/meshes" --threads 1 $opts "$@" 2>&1 |
      tee "$OUT/$name.deform.log"; then
    echo "$name: shapekit deform failed (the table lists it as failed)" >&2
  fi
  "$CLI" info --json --no-interior "$src" >"$OUT/$name.info.json"
  printf '%s\t%s\t%s\t%s\t%s\n' "$name" "$file" "$kind" "$opts" "$(tail -n 1 "$OUT/$name.time")" >>"$OUT/rows.tsv"
done
"$CLI" template --out "$OUT/template.obj"
"$CLI" eval --cad "$OUT/cad" --meshes "$OUT/meshes" --template "$OUT/template.obj" --threads 1 \
  --json "$OUT/eval.json" --view-pictures "$OUT/pictures" | tee "$OUT/eval.txt"

# The table: Chamfer relative to the model's length (the longest side of its bounding box, times the frame's
# scale: metres), CPU = user + system seconds of the whole `shapekit deform` process.
/usr/bin/python3 - "$OUT" <<'EOF' | tee "$OUT/table.md"
import json, sys
out = sys.argv[1]
ev = {c["name"]: c for c in json.load(open(f"{out}/eval.json"))["cars"]}
print("| object | kind | faces | frame options | length m | IoU | worst view | Chamfer m | Chamfer / length | self-int. | flipped | CPU s | wall s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for line in open(f"{out}/rows.tsv"):
    name, file, kind, opts, t = line.rstrip("\n").split("\t")
    info = json.load(open(f"{out}/{name}.info.json"))
    faces = info["faces"]
    user, sys_, wall, rss = t.split()
    r = ev.get(name, {}).get("result")
    if r is None:
        print(f"| {name} | {kind} | {int(faces):,} | `{opts}` | – | failed | | | | | | | |")
        continue
    scale = json.load(open(f"{out}/meshes/{name}.json"))["preparation"]["frame"]["scale"]
    length = scale * max(hi - lo for lo, hi in zip(info["bbox_min"], info["bbox_max"]))
    print(f"| {name} | {kind} | {int(faces):,} | `{opts}` | {length:.2f} | {r['iou']:.4f} | {r['iou_min']:.4f} | "
          f"{r['chamfer']:.4f} | {r['chamfer'] / length:.4f} | {r['self_intersections']} | {r['flipped_faces']} | "
          f"{float(user) + float(sys_):.1f} | {float(wall):.0f} |")
EOF
