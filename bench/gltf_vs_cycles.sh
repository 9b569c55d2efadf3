#!/usr/bin/env bash
# Every glTF sample model in ../shared/data/gltf rendered by raydiant (path tracer) and by
# Blender 3.4's Cycles (CPU, through ../shared/bench/blender_cycles.py), with the same camera
# (raydiant's choice, read back from `raydiant convert`: the model's first camera, or the
# default framing of its bounds), the same light (a constant white sky of radiance 1) and the
# same samples per pixel. For each model: the mean RGB of both and their ratio, the RMSE of
# both images box-filtered to 32x32 as a share of the mean, and both render times (raydiant's
# own timing of its render, after the model is read and its BVH built; Cycles' render after
# the import, which includes Cycles' scene sync and BVH build), the median of ROUNDS renders
# of each, alternating, with their ratio. Writes the table to
# $OUT/gltf_vs_cycles.txt and the images side by side (raydiant left, Cycles right) to
# docs/gltf-cycles.png.
#
#   bash bench/gltf_vs_cycles.sh            # RES=256 SPP=64 THREADS=2 MODELS="all"
#   MODELS="Box Duck" SPP=16 bash bench/gltf_vs_cycles.sh
#
# Needs Blender (apt-get install blender python3-numpy; ../shared/bench/setup.sh does it).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
data=${DATA:-$here/../shared/data/gltf}
bench=${BENCH:-$here/../shared/bench}
out=${OUT:-/tmp/gltf_vs_cycles}
res=${RES:-256}
spp=${SPP:-64}
threads=${THREADS:-2}
rounds=${ROUNDS:-1}
mkdir -p "$out"
command -v blender >/dev/null || { echo "blender is not installed (apt-get install blender python3-numpy)"; exit 1; }
cargo build --release -q --manifest-path "$here/Cargo.toml" -p raydiant-cli
rd="$here/target/release/raydiant"
# Run in Blender before blender_cycles.py, as a handler called just before the render: Blender's
# cameras clip at 0.1 and 100 scene units (a model a few centimetres across, as
# MetalRoughSpheresNoTextures, would not be seen), so the clip planes are moved out of the way;
# and a primitive without a material gets glTF's default material (white, metallic 1, roughness
# 1), where Blender's importer leaves it with Blender's own default (a grey diffuse)
noclip='
import bpy
from bpy.app.handlers import persistent
@persistent
def prepare(scene, *args):
    default = None
    for o in scene.objects:
        if o.type == "CAMERA":
            o.data.clip_start, o.data.clip_end = 1e-5, 1e6
        if o.type == "MESH" and not any(s.material for s in o.material_slots):
            if default is None:
                default = bpy.data.materials.new("gltf_default")
                default.use_nodes = True
                p = default.node_tree.nodes["Principled BSDF"]
                p.inputs["Base Color"].default_value = (1, 1, 1, 1)
                p.inputs["Metallic"].default_value = 1.0
                p.inputs["Roughness"].default_value = 1.0
            o.data.materials.clear()
            o.data.materials.append(default)
bpy.app.handlers.render_pre.append(prepare)
'
models=${MODELS:-$(ls "$data" | grep -v '\.md$')}
models=${models/NormalTangentMirrorTest-computed-tangents/}
table="$out/gltf_vs_cycles.txt"
printf "%-28s %-26s %-26s %-20s %11s %8s %8s %7s\n" model "raydiant mean" "cycles mean" "ratio" "rmse32/mean" "rd s" "cycles s" "speed" | tee "$table"
pngs=()
# a variant of NormalTangentMirrorTest without its TANGENT attributes, so that the tangents
# raydiant computes from the uv (and the bitangent's side from their orientation) are compared
# with the ones Blender computes (MikkTSpace)
variant="$out/variants/NormalTangentMirrorTest-computed-tangents"
if [ -z "${MODELS:-}" ] || [[ " $MODELS " == *" NormalTangentMirrorTest-computed-tangents "* ]]; then
  rm -rf "$variant"; mkdir -p "$variant/glTF"
  cp "$data/NormalTangentMirrorTest/glTF/"* "$variant/glTF/"
  python3 - "$variant/glTF/NormalTangentMirrorTest.gltf" <<'EOF2'
import json, sys
d = json.load(open(sys.argv[1]))
for m in d["meshes"]:
    for p in m["primitives"]:
        p["attributes"].pop("TANGENT", None)
json.dump(d, open(sys.argv[1], "w"))
EOF2
  models="$models NormalTangentMirrorTest-computed-tangents"
fi
# Blender 3.4's importer does not read EXT_mesh_gpu_instancing (it places one instance): Cycles
# is given SimpleInstancing with its instances written out as nodes, raydiant the file itself
flatten_instances() {
  python3 - "$1" "$2" <<'EOF2'
import json, os, shutil, struct, sys
src, dst = sys.argv[1], sys.argv[2]
d = json.load(open(src))
folder = os.path.dirname(src)
bufs = [open(os.path.join(folder, b["uri"]), "rb").read() for b in d["buffers"]]
for b in d["buffers"]:
    shutil.copy(os.path.join(folder, b["uri"]), os.path.dirname(dst))
def read(i, n):
    a = d["accessors"][i]; v = d["bufferViews"][a["bufferView"]]
    off = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    data = bufs[v["buffer"]]
    return [list(struct.unpack_from("<%df" % n, data, off + 4 * n * k)) for k in range(a["count"])]
for node in list(d["nodes"]):
    ext = node.get("extensions", {}).pop("EXT_mesh_gpu_instancing", None)
    if not ext:
        continue
    at = ext["attributes"]
    t = read(at["TRANSLATION"], 3) if "TRANSLATION" in at else None
    r = read(at["ROTATION"], 4) if "ROTATION" in at else None
    s = read(at["SCALE"], 3) if "SCALE" in at else None
    count = len(t or r or s)
    kids = []
    for k in range(count):
        n = {"mesh": node["mesh"]}
        if t: n["translation"] = t[k]
        if r: n["rotation"] = r[k]
        if s: n["scale"] = s[k]
        d["nodes"].append(n); kids.append(len(d["nodes"]) - 1)
    del node["mesh"]
    node["children"] = node.get("children", []) + kids
d["extensionsUsed"] = [e for e in d.get("extensionsUsed", []) if e != "EXT_mesh_gpu_instancing"]
json.dump(d, open(dst, "w"))
EOF2
}
for m in $models; do
  d="$data/$m"
  [ -d "$d" ] || d="$out/variants/$m"
  f=$(ls "$d"/glTF-Binary/*.glb 2>/dev/null | head -1 || true)
  [ -n "$f" ] || f=$(ls "$d"/glTF/*.gltf | head -1)
  w="$out/$m"; rm -rf "$w"; mkdir -p "$w"
  # the camera raydiant chose, as the converted scene writes it
  "$rd" convert "$f" -o "$w/scene.toml" >/dev/null 2>"$w/convert.log"
  read -r from at fov < <(python3 - "$w/scene.toml" <<'EOF'
import sys, tomllib
c = tomllib.load(open(sys.argv[1], "rb"))["camera"]
print(",".join(map(str, c["position"])), ",".join(map(str, c["look_at"])), c["fov"])
EOF
)
  rd_times=(); cy_times=()
  for round in $(seq "$rounds"); do
  "$rd" render "$f" --sky 1,1,1 --resolution ${res}x${res} --spp "$spp" --threads "$threads" -o "$w/raydiant.exr" 2>"$w/raydiant.log"
  rd_times+=("$(grep -o '[0-9.]* s,' "$w/raydiant.log" | head -1 | tr -d ' s,')")
  cf="$f"
  if [ "$m" = SimpleInstancing ]; then
    mkdir -p "$w/flat"; cf="$w/flat/SimpleInstancing.gltf"
    [ -f "$cf" ] || flatten_instances "$d/glTF/SimpleInstancing.gltf" "$cf"
  fi
  blender -b --factory-startup --python-expr "$noclip" -P "$bench/blender_cycles.py" -- "$cf" --lookfrom "$from" --lookat "$at" --fov "$fov" \
    --res ${res}x${res} --spp "$spp" --threads "$threads" --sky 1,1,1 --out "$w/cycles.exr" >"$w/cycles.log" 2>&1
  cy_times+=("$(grep -o 'cycles.render_s=[0-9.]*' "$w/cycles.log" | cut -d= -f2)")
  done
  median() { printf "%s\n" "$@" | sort -g | awk '{v[NR]=$1} END{print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
  rd_s=$(median "${rd_times[@]}"); cy_s=$(median "${cy_times[@]}")
  "$rd" render "$f" --sky 1,1,1 --resolution ${res}x${res} --spp "$spp" --threads "$threads" -o "$w/raydiant.png" -q 2>/dev/null
  # Cycles' EXR as a PNG through the sRGB curve (the "Standard" view), as raydiant writes one
  blender -b --factory-startup --python-expr "
import bpy
sc = bpy.context.scene
sc.view_settings.view_transform = 'Standard'
sc.render.image_settings.file_format = 'PNG'
sc.render.image_settings.color_mode = 'RGB'
im = bpy.data.images.load('$w/cycles.exr')
im.save_render('$w/cycles.png', scene=sc)
" >/dev/null 2>&1
  c_all=$("$rd" compare "$w/raydiant.exr" "$w/cycles.exr")
  c_32=$("$rd" compare "$w/raydiant.exr" "$w/cycles.exr" --box-to 32)
  mean=$(echo "$c_all" | awk '$1=="mean" && $2!="ratio"{printf "%.4f %.4f %.4f", $2, $3, $4}')
  ref=$(echo "$c_all" | awk '/^ref mean/{printf "%.4f %.4f %.4f", $3, $4, $5}')
  ratio=$(echo "$c_all" | awk '/^mean ratio/{printf "%.3f %.3f %.3f", $3, $4, $5}')
  rel=$(echo "$c_32" | awk '/^ref mean/{m=($3+$4+$5)/3} /^rmse/{r=$2} END{printf "%.4f", r/m}')
  speed=$(awk -v a="$rd_s" -v b="$cy_s" 'BEGIN{printf "%.2fx", b/a}')
  printf "%-28s %-26s %-26s %-20s %11s %8s %8s %7s\n" "$m" "$mean" "$ref" "$ratio" "$rel" "$rd_s" "$cy_s" "$speed" | tee -a "$table"
  pngs+=("$w/raydiant.png" "$w/cycles.png")
done
# raydiant's speed over Cycles' across the models: median and range
awk 'NR > 1 && $NF ~ /x$/ {sub("x", "", $NF); print $NF}' "$table" | sort -g |
  awk '{v[NR] = $1} END {m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
       printf "raydiant / Cycles speed over %d models: median %.2fx, range %.2fx - %.2fx\n", NR, m, v[1], v[NR]}' | tee -a "$table"
python3 "$here/bench/side_by_side.py" "$here/docs/gltf-cycles.png" "${pngs[@]}"
echo "table: $table; images: docs/gltf-cycles.png"
