#!/usr/bin/env bash
# Adaptive sampling against uniform sampling at equal rendering time: the RMSE of each against a
# reference of many samples, on the Cornell box and materials.toml. Each round renders the
# uniform image at SPP samples, then the adaptive one (up to 16 x SPP samples a pixel, stopped by
# --time-limit at the uniform render's own rendering time), with the same seed; the rounds
# alternate the two, and the script prints each round and the median and range of the ratio
# RMSE(uniform) / RMSE(adaptive) (above 1: adaptive is better). A second figure runs the adaptive
# render to its end (up to 4 x SPP) and scales its RMSE to the uniform render's time by
# RMSE ~ 1 / sqrt(time), which a time limit's last partial round and a sample count that is not a
# power of two (a Sobol pattern's best prefixes) do not blur; it flatters the longer render
# somewhat, since Sobol samples converge faster than 1 / sqrt(samples) where the light is smooth.
#
#   bash bench/adaptive.sh            # ROUNDS=5, THRESHOLDS="0.05 0.1", references cached in $OUT
#
# Adaptive sampling reconstructs by importance (each sample counts for its own pixel), where the
# two scenes splat through a tent and a Gaussian filter: the uniform side keeps the scene's own
# reconstruction, which is what a user without --adaptive gets.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p raydiant-cli
R=target/release/raydiant
OUT=${OUT:-/tmp/raydiant-adaptive}
ROUNDS=${ROUNDS:-5}
mkdir -p "$OUT"

rmse() { "$R" compare "$1" "$2" | awk '/^rmse/ {print $2}'; }

bench() {
    local name=$1 scene=$2 res=$3 refspp=$4 spp=$5 thr=$6
    local ref="$OUT/$name-ref-$res-$refspp.exr"
    if [ ! -f "$ref" ]; then
        echo "$name: reference at $refspp spp ..."
        "$R" render "$scene" --resolution "$res" --spp "$refspp" --seed 1000 -q -o "$ref"
    fi
    local ratios=() effs=()
    for round in $(seq 1 "$ROUNDS"); do
        local t
        t=$("$R" render "$scene" --resolution "$res" --spp "$spp" --seed "$round" \
            -o "$OUT/$name-uniform.exr" 2>&1 | awk -F', ' '/spp,/ {sub(/ s$/, "", $3); print $3}')
        "$R" render "$scene" --resolution "$res" --spp $((spp * 16)) --seed "$round" \
            --adaptive "$thr" --time-limit "${t}s" -o "$OUT/$name-adaptive.exr" 2> "$OUT/stop.txt" || true
        local made
        made=$(grep -o 'after samples 0\.\.[0-9]*' "$OUT/stop.txt" | sed 's/.*\.\.//' || echo $((spp * 16)))
        local u a
        u=$(rmse "$OUT/$name-uniform.exr" "$ref")
        a=$(rmse "$OUT/$name-adaptive.exr" "$ref")
        local ratio
        ratio=$(awk -v u="$u" -v a="$a" 'BEGIN {printf "%.3f", u / a}')
        ratios+=("$ratio")
        # and by efficiency: the adaptive render run to its own end (up to 4 x SPP), its RMSE
        # scaled to the uniform render's time (RMSE goes as 1 / sqrt(time))
        local ta ae eff
        ta=$("$R" render "$scene" --resolution "$res" --spp $((spp * 4)) --seed "$round" \
            --adaptive "$thr" -o "$OUT/$name-adaptive-full.exr" 2>&1 | awk -F', ' '/spp,/ {sub(/ s$/, "", $3); print $3}')
        ae=$(rmse "$OUT/$name-adaptive-full.exr" "$ref")
        eff=$(awk -v u="$u" -v tu="$t" -v a="$ae" -v ta="$ta" 'BEGIN {printf "%.3f", (u * sqrt(tu)) / (a * sqrt(ta))}')
        effs+=("$eff")
        echo "$name round $round: ${t} s; uniform $spp spp RMSE $u; adaptive (threshold $thr, up to ${made:-?} passes) RMSE $a; ratio $ratio; run to its end: ${ta} s, RMSE $ae, at equal time $eff"
    done
    printf '%s\n' "${effs[@]}" | sort -n | awk -v n="$name" '{v[NR] = $1}
        END {printf "%s: by efficiency, RMSE(uniform) / RMSE(adaptive) at equal time median %s, range %s-%s\n", n, v[int((NR + 1) / 2)], v[1], v[NR]}'
    printf '%s\n' "${ratios[@]}" | sort -n | awk -v n="$name" '{v[NR] = $1}
        END {printf "%s: RMSE(uniform) / RMSE(adaptive) median %s, range %s-%s over %d rounds\n", n, v[int((NR + 1) / 2)], v[1], v[NR], NR}'
}

for thr in ${THRESHOLDS:-0.05 0.1}; do
    bench cornell scenes/cornell-box.toml 128x128 8192 64 "$thr"
    bench materials scenes/materials.toml 200x100 4096 64 "$thr"
done
