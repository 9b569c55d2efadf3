#!/usr/bin/env bash
# Times raydiant against POV-Ray 3.7 on the same Whitted-style scene at 512x512, no antialiasing,
# point lights (POV-Ray's CONFIGS=point_noaa), whole process, on 1 and 2 threads, with hyperfine.
# Needs povray and hyperfine (apt-get install povray hyperfine) and ../shared/bench from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
cargo build --release -q --manifest-path "$root/Cargo.toml"
bin="$root/target/release/raydiant"
out="$(mktemp -d)"
cd "$bench"
for t in 1 2; do
  hyperfine -N -w 2 -r "${RUNS:-10}" \
    -n "povray_t$t" "povray +Iscenes/whitted.pov +O$out/pov.png +FN +W512 +H512 -D -P -V -A +WT$t Declare=AREA=0" \
    -n "raydiant_t$t" "$bin render $root/scenes/whitted-povray.toml -o $out/raydiant.png --resolution 512x512 --threads $t -q"
done
rm -rf "$out"
