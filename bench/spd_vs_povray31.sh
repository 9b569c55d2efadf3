#!/usr/bin/env bash
# Every Standard Procedural Database scene in ../shared/data/classic/spd rendered by raydiant (NFF,
# the Whitted integrator), beside POV-Ray 3.1's render from the SPD's web page: the share of
# pixels within 16/255 of it (the lighting models differ in detail: NFF leaves light intensity
# and ambient to the renderer), the render time, and a contact sheet (raydiant left, POV-Ray 3.1
# right, half size) written to OUT (default docs/spd.png).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
spd="${SPD:-$root/../shared/data/classic/spd}"
out="${OUT:-$root/docs/spd.png}"
cargo build --release -q --manifest-path "$root/Cargo.toml"
cargo build --release -q --manifest-path "$root/Cargo.toml" --example png_diff
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
pairs=()
for f in "$spd"/*.nff; do
  n="$(basename "$f" .nff)"
  t=$("$root/target/release/raydiant" render "$f" -o "$tmp/$n.png" 2>&1 | sed -n 's/.* spp, \([0-9.]*\) s,.*/\1/p')
  echo "$n: $("$root/target/release/examples/png_diff" "$tmp/$n.png" "$spd/reference-povray31/$n.png" 16), $t s"
  pairs+=("$tmp/$n.png" "$spd/reference-povray31/$n.png")
done
python3 "$root/bench/side_by_side.py" "$out" "${pairs[@]}"
echo "contact sheet: $out"
