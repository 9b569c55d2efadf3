#!/usr/bin/env bash
# Shadow feelers (any hit before a finite length) against Embree 4's occluded query, one thread,
# on the bunny and the dragon: embree_rays.py dumps its incoherent ray sets, embree_occluded.py
# gives each ray a length (about half are blocked) and times rtcOccluded1 over them, then
# `raydiant bench mesh --rays` times Mesh::occluded over the same rays and lengths and reports
# how often it answers as Embree did. ROUNDS (default 5) alternate the two; the ratio of each
# round is printed, then the median and range.
# Needs the peers (bash ../shared/bench/setup.sh) and ../shared from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
meshes="$root/../shared/data/meshes"
list="${MESHES:-bunny,dragon_vrip}"
cargo build --release -q --manifest-path "$root/Cargo.toml"
rays="$(mktemp -d)"
trap 'rm -rf "$rays"' EXIT
python3 "$bench/embree_rays.py" --meshes "$list" --threads 1 --repeat 1 --dump "$rays" >/dev/null
for m in $(echo "$list" | tr , " "); do
  ratios=()
  singles=()
  for r in $(seq "${ROUNDS:-5}"); do
    e="$(python3 "$root/bench/embree_occluded.py" --dump "$rays" --meshes "$m" --repeat 3 |
      sed -n 's/^RESULT embree\..*\.occluded_mrays_s=\([0-9.]*\) .*/\1/p')"
    j="$("$root/target/release/raydiant" bench mesh "$meshes/$m.ply" --threads 1 --repeat 3 --rays "$rays" --json)"
    o="$(python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d['occluded_mrays_s'], d['occluded_fraction'], d['occluded_agreement'], d['occluded_single_mrays_s'])" "$j")"
    set -- $o
    ratio="$(python3 -c "print(f'{$1 / $e:.3f}')")"
    single="$(python3 -c "print(f'{$4 / $e:.3f}')")"
    echo "$m round $r: embree occluded $e Mrays/s, raydiant $1 Mrays/s as streams, $4 one at a time ($2 blocked, agreement $3): ${ratio}x, ${single}x"
    ratios+=("$ratio")
    singles+=("$single")
  done
  printf '%s\n' "${ratios[@]}" | sort -g | awk -v m="$m" '{a[NR]=$1} END {print "RESULT " m ".occluded_vs_embree=" a[int((NR+1)/2)] " x (streams; median; range " a[1] "-" a[NR] ")"}'
  printf '%s\n' "${singles[@]}" | sort -g | awk -v m="$m" '{a[NR]=$1} END {print "RESULT " m ".occluded_single_vs_embree=" a[int((NR+1)/2)] " x (one ray at a time; median; range " a[1] "-" a[NR] ")"}'
done
