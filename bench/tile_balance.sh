#!/usr/bin/env bash
# How evenly --tile I/N divides the work: each example scene cut into N tiles, each rendered
# alone on one thread; the slowest tile's time over the mean (the farm's wall time is the
# slowest part's). Usage: bash bench/tile_balance.sh [N] [RESOLUTION] [SPP] [SCENE...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
n="${1:-8}"; res="${2:-192x144}"; spp="${3:-16}"; shift $(( $# < 3 ? $# : 3 ))
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(cornell-box materials whitted caustic glossy depth-of-field bunny csg shapes)
bin="$root/target/release/raydiant"
(cd "$root" && cargo build --release -q -p raydiant-cli)
tmp="$(mktemp -d)"
printf "| scene | tiles | mean s | slowest / mean |\n| --- | --- | --- | --- |\n"
for s in "${scenes[@]}"; do
    for i in $(seq 0 $((n - 1))); do
        "$bin" render "$root/scenes/$s.toml" --resolution "$res" --spp "$spp" --threads 1 \
            --tile "$i/$n" -o "$tmp/t$i.exr" 2>&1 | grep -o ', [0-9.]* s,' | tr -d ', s'
    done | awk -v s="$s" -v n="$n" '{ t += $1; if ($1 > m) m = $1 } END { printf "| %s | %d | %.3f | %.2f |\n", s, n, t / NR, m / (t / NR) }'
done
rm -rf "$tmp"
