#!/usr/bin/env bash
# raydiant against POV-Ray 3.7 on the shapes of scenes/povray/ (torus, sor, isosurface, blob, csg,
# height_field): each scene in both formats, point lights, no antialiasing, the Whitted integrator.
#   1. the pictures at 512x512: the share of pixels within 8/255 (examples/png_diff.rs);
#   2. the speed at 1024x1024, whole process, both sides on THREADS threads, alternated over
#      ROUNDS rounds: each side's median and range, and the median of the per-round ratios.
# Needs povray (apt-get install povray). Env: ROUNDS (default 5), THREADS (default 2),
# SCENES (default "torus sor isosurface blob csg height_field").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release -q --manifest-path "$root/Cargo.toml"
cargo build --release -q --manifest-path "$root/Cargo.toml" --example png_diff
bin="$root/target/release/raydiant"
diff="$root/target/release/examples/png_diff"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
ROUNDS="${ROUNDS:-5}"
THREADS="${THREADS:-2}"
SCENES="${SCENES:-torus sor isosurface blob csg height_field}"
cd "$root/scenes/povray"
pov() { povray +I"$1.pov" +O"$2" +FN +W"$3" +H"$3" -D -P -V -A +WT"$THREADS" >/dev/null 2>&1; }
rd() { "$bin" render "$1.toml" -o "$2" --resolution "$3x$3" --threads "$THREADS" -q; }
secs() { local t0 t1; t0=$(date +%s.%N); "$@"; t1=$(date +%s.%N); awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.3f", b - a}'; }
stats() { sort -g | awk '{a[NR]=$1} END {m = (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2; printf "median %.3f, range %.3f-%.3f", m, a[1], a[NR]}'; }
for s in $SCENES; do
  pov "$s" "$out/pov.png" 512
  rd "$s" "$out/rd.png" 512
  echo "$s: $("$diff" "$out/rd.png" "$out/pov.png" 8)"
  p=(); r=(); q=()
  for ((i = 0; i < ROUNDS; i++)); do
    a=$(secs pov "$s" "$out/pov1k.png" 1024)
    b=$(secs rd "$s" "$out/rd1k.png" 1024)
    p+=("$a"); r+=("$b"); q+=("$(awk -v a="$a" -v b="$b" 'BEGIN {printf "%.3f", a / b}')")
  done
  echo "$s at 1024x1024, $THREADS thread(s), $ROUNDS rounds: POV-Ray $(printf '%s\n' "${p[@]}" | stats) s; raydiant $(printf '%s\n' "${r[@]}" | stats) s; POV-Ray's time over raydiant's $(printf '%s\n' "${q[@]}" | stats)"
done
