#!/usr/bin/env bash
# The path tracer on a mesh-heavy scene against Mitsuba 3's llvm_ad_rgb, in one command: the
# Stanford dragon (871k triangles) in Bitterli's Cornell box, bench/scenes/cornell-dragon.toml
# for raydiant and bench/scenes/cornell-dragon.xml for Mitsuba, 256x256, 64 spp, 2 threads, max
# depth 65. ROUNDS (default 5) alternate the two: Mitsuba's render time (median of 3, its load
# and JIT apart) against raydiant's render time as it reports it (its load and BVH build apart),
# each round's ratio printed, then the median and range; raydiant's whole process is printed too.
# Then both images against a Mitsuba reference of REF_SPP (default 1024) samples, cached in
# /tmp/raydiant-dragon-cornell (RMSE leaving out pixels where the reference exceeds 2).
# Needs the peers (bash ../shared/bench/setup.sh) and ../shared from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
toml="$root/bench/scenes/cornell-dragon.toml"
xml="$root/bench/scenes/cornell-dragon.xml"
rd="$root/target/release/raydiant"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cache=/tmp/raydiant-dragon-cornell
mkdir -p "$cache"
cargo build --release -q --manifest-path "$root/Cargo.toml"
ref="$cache/ref-${REF_SPP:-1024}.exr"
if [ ! -f "$ref" ]; then
  python3 "$bench/mitsuba_scene.py" "$xml" --variant llvm_ad_rgb --spp "${REF_SPP:-1024}" \
    --res 256x256 --threads 2 --repeat 1 --out "$ref" >/dev/null
fi
ratios=()
for r in $(seq "${ROUNDS:-5}"); do
  m="$(python3 "$bench/mitsuba_scene.py" "$xml" --variant llvm_ad_rgb --spp 64 --res 256x256 \
    --threads 2 --repeat 3 --out "$out/mitsuba.exr" |
    sed -n 's/^RESULT mitsuba\.llvm_ad_rgb\.t2\.render_s=\([0-9.]*\) s$/\1/p')"
  /usr/bin/time -f "%e" -o "$out/time" "$rd" render "$toml" --resolution 256x256 --spp 64 \
    --threads 2 -o "$out/raydiant.exr" 2>"$out/log"
  t="$(sed -n 's/.* spp, \([0-9.]*\) s, .*/\1/p' "$out/log")"
  ratio="$(python3 -c "print(f'{$m / $t:.3f}')")"
  echo "round $r: mitsuba llvm_ad_rgb render $m s, raydiant render $t s (process $(cat "$out/time") s): raydiant ${ratio}x as fast"
  ratios+=("$ratio")
done
printf '%s\n' "${ratios[@]}" | sort -g |
  awk '{a[NR]=$1} END {print "RESULT raydiant_vs_llvm=" a[int((NR+1)/2)] " x as fast (median; range " a[1] "-" a[NR] ")"}'
for img in mitsuba raydiant; do
  echo "== $img vs the ${REF_SPP:-1024}-spp reference"
  "$rd" compare "$out/$img.exr" "$ref" --exclude-above 2
done
