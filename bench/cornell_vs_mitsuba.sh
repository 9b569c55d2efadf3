#!/usr/bin/env bash
# Issue 5's speed and noise comparison, in one command: Mitsuba 3 renders Bitterli's Cornell box
# (scene_v3.xml, 256x256, 64 spp, 2 threads, max depth 65) with llvm_ad_rgb and scalar_rgb (its
# render time, median of 3), raydiant renders scenes/cornell-box.toml the same way (whole process,
# hyperfine, mean of 5); then both images against Mitsuba's 4096-spp reference (RMSE leaving out
# pixels where the reference exceeds 2, the light's edge).
# Needs the peers (bash ../shared/bench/setup.sh) and ../shared from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
scene="$root/../shared/data/mitsuba3/bitterli-cornell-box/scene_v3.xml"
ref="$bench/ref/bitterli_cornell_256_4096spp.exr"
rd="$root/target/release/raydiant"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo build --release -q --manifest-path "$root/Cargo.toml"
for v in llvm_ad_rgb scalar_rgb; do
  python3 "$bench/mitsuba_scene.py" "$scene" --variant "$v" --spp 64 --res 256x256 --threads 2 \
    --repeat 3 --out "$out/mitsuba-$v.exr" | grep RESULT
done
hyperfine -N -w 1 -r 5 --export-json "$out/h.json" \
  "$rd render $root/scenes/cornell-box.toml --resolution 256x256 --spp 64 --threads 2 --quiet -o $out/raydiant.exr" \
  | grep -E "Time|Range"
python3 -c "import json; r=json.load(open('$out/h.json'))['results'][0]; print(f'RESULT raydiant.t2.process_s={r[\"mean\"]:.4f} s')"
for img in mitsuba-llvm_ad_rgb raydiant; do
  echo "== $img vs the 4096-spp reference"
  "$rd" compare "$out/$img.exr" "$ref" --exclude-above 2
done
