#!/usr/bin/env bash
# The Stanford bunny as an area light against a quad light of the same area, radiance and so
# power, over the same floor and the same diffuse box, path traced: the seconds of each render
# (as raydiant reports them: the render, not the loading of the scene and the building of the
# bunny's BVH), alternated over ROUNDS rounds (default 5), and the bunny's time over the quad's
# per round.
# An emissive mesh's light sampling should cost about what a quad's does (issue 13's target:
# within 1.5x). BASELINE=path/to/another/raydiant times that binary too, in the same rounds.
# About a minute on 2 cores.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo build --release -q --manifest-path "$root/Cargo.toml"
common='
[render]
resolution = [256, 256]
spp = 64
integrator = "path"
max_depth = 4

[material.white]
type = "diffuse"
color = 0.7

[material.glow]
type = "diffuse"
color = 0.5
emission = 20

[[plane]]
point = [0, 0, 0]
normal = [0, 1, 0]
material = "white"

[[box]]
min = [0.12, 0, -0.05]
max = [0.2, 0.08, 0.05]
material = "white"
'
# the lamp hangs above the camera's view, so that what differs between the two is the light's
# sampling and the shadow feelers to it, not what the camera sees
camera='[camera]
position = [0, 0.2, 0.5]
look_at = [0, 0, 0]
fov = 45
'
# the bunny's area is 0.0571 (69,451 triangles): a quad of side 0.239 has it
printf '%s%s[[mesh]]\nfile = "%s"\nmaterial = "glow"\nname = "lamp"\ntransform = [{ translate = [0, 0.4, 0] }]\n\n[[area_light]]\nobject = "lamp"\n' \
  "$camera" "$common" "$root/scenes/meshes/bunny.ply" > "$out/bunny.toml"
printf '%s%s[[quad]]\ncorner = [-0.1195, 0.5, -0.1195]\nedge_u = [0.239, 0, 0]\nedge_v = [0, 0, 0.239]\nmaterial = "glow"\nname = "lamp"\n\n[[area_light]]\nobject = "lamp"\n' \
  "$camera" "$common" > "$out/quad.toml"
time_of() {
  "$1" render "$out/$2.toml" -o "$out/$2.exr" 2>&1 | sed -n 's/.* spp, \([0-9.]*\) s,.*/\1/p'
}
for r in $(seq "${ROUNDS:-5}"); do
  for bin in "$root/target/release/raydiant" ${BASELINE:+"$BASELINE"}; do
    b=$(time_of "$bin" bunny)
    q=$(time_of "$bin" quad)
    echo "round $r, $bin: bunny $b s, quad $q s, ratio $(echo "scale=3; $b / $q" | bc)"
  done
done
