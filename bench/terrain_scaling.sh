#!/usr/bin/env bash
# A fractal height field of 257^2 samples against one of 4097^2 (the same ridged multifractal,
# the same view): the build (the whole process at 8x8 pixels, most of it making the field) and
# the render (the time raydiant reports for 1024x1024 at 4 spp), alternated over ROUNDS rounds.
# Env: ROUNDS (default 5), THREADS (default 2).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cargo build --release -q --manifest-path "$root/Cargo.toml"
bin="$root/target/release/raydiant"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
ROUNDS="${ROUNDS:-5}"
THREADS="${THREADS:-2}"
for r in 257 4097; do
  cat > "$out/hf$r.toml" <<TOML
[camera]
position = [0.0, 3.0, -7.6]
look_at = [0, 1.4, 4]
fov = 50

[render]
max_depth = 1

[[heightfield]]
min = [-8, 0, -8]
max = [8, 2.4, 8]
noise = "ridged"
resolution = $r
octaves = 9
h = 0.95
frequency = 3.0
seed = 7

[[point_light]]
position = [5, 10, -5]
intensity = 100
TOML
done
secs() { local t0 t1; t0=$(date +%s.%N); "$@"; t1=$(date +%s.%N); awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.3f", b - a}'; }
stats() { sort -g | awk '{a[NR]=$1} END {m = (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2; printf "median %.3f, range %.3f-%.3f", m, a[1], a[NR]}'; }
rtime() { "$bin" render "$out/hf$1.toml" -o "$out/o.png" --resolution 1024x1024 --spp 4 --threads "$THREADS" 2>&1 | sed -n 's/.* spp, \([0-9.]*\) s,.*/\1/p'; }
b1=(); b2=(); r1=(); r2=(); q=()
for ((i = 0; i < ROUNDS; i++)); do
  b1+=("$(secs "$bin" render "$out/hf257.toml" -o "$out/o.png" --resolution 8x8 --threads "$THREADS" -q)")
  b2+=("$(secs "$bin" render "$out/hf4097.toml" -o "$out/o.png" --resolution 8x8 --threads "$THREADS" -q)")
  a=$(rtime 257); c=$(rtime 4097)
  r1+=("$a"); r2+=("$c"); q+=("$(awk -v a="$a" -v b="$c" 'BEGIN {printf "%.3f", b / a}')")
done
echo "build (whole process at 8x8), $THREADS thread(s): 257^2 $(printf '%s\n' "${b1[@]}" | stats) s; 4097^2 $(printf '%s\n' "${b2[@]}" | stats) s"
echo "render 1024x1024 4 spp: 257^2 $(printf '%s\n' "${r1[@]}" | stats) s; 4097^2 $(printf '%s\n' "${r2[@]}" | stats) s; 4097^2 over 257^2 $(printf '%s\n' "${q[@]}" | stats)"
