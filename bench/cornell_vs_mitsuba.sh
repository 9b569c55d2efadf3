#!/usr/bin/env bash
# Issue 5's speed and noise comparison, in one command: Mitsuba 3 renders Bitterli's Cornell box
# (scene_v3.xml, 256x256, 64 spp, 2 threads, max depth 65) with llvm_ad_rgb and scalar_rgb (its
# render time, median of 3), raydiant renders scenes/cornell-box.toml the same way (whole process,
# hyperfine, mean of 3); then both images against Mitsuba's 4096-spp reference (RMSE leaving out
# pixels where the reference exceeds 2, the light's edge).
# The machine drifts by several percent from one minute to the next, so llvm_ad_rgb and raydiant
# take turns, ROUNDS times (default 3): each round's ratio is printed, and the median of them.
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
mitsuba() { # variant -> render seconds
  python3 "$bench/mitsuba_scene.py" "$scene" --variant "$1" --spp 64 --res 256x256 --threads 2 \
    --repeat 3 --out "$out/mitsuba-$1.exr" | sed -n "s/^RESULT mitsuba\.$1\.t2\.render_s=\([0-9.]*\) s$/\1/p"
}
raydiant() { # -> mean process seconds
  hyperfine -N -w 1 -r 3 --export-json "$out/h.json" \
    "$rd render $root/scenes/cornell-box.toml --resolution 256x256 --spp 64 --threads 2 --quiet -o $out/raydiant.exr" \
    >/dev/null 2>&1
  python3 -c "import json; print(f\"{json.load(open('$out/h.json'))['results'][0]['mean']:.4f}\")"
}
ratios=()
for r in $(seq "${ROUNDS:-3}"); do
  m="$(mitsuba llvm_ad_rgb)"
  t="$(raydiant)"
  ratio="$(python3 -c "print(f'{$m / $t:.3f}')")"
  echo "round $r: mitsuba llvm_ad_rgb render $m s, raydiant process $t s: raydiant ${ratio}x as fast"
  ratios+=("$ratio")
  times+=("$t")
done
s="$(mitsuba scalar_rgb)"
med() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "RESULT raydiant.t2.process_s=$(med "${times[@]}") s (median of rounds)"
echo "RESULT raydiant_vs_llvm=$(med "${ratios[@]}") x as fast (median of rounds)"
echo "RESULT mitsuba.scalar_rgb.t2.render_s=$s s: raydiant $(python3 -c "print(f'{$s / $(med "${times[@]}"):.2f}')")x as fast"
for img in mitsuba-llvm_ad_rgb raydiant; do
  echo "== $img vs the 4096-spp reference"
  "$rd" compare "$out/$img.exr" "$ref" --exclude-above 2
done
