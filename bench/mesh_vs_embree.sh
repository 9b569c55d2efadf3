#!/usr/bin/env bash
# raydiant's BVH against Embree 4 (embreex), single thread, on the bunny and the dragon, in one
# command: Embree times its build and 1M primary + 1M incoherent closest-hit rays and dumps the
# ray sets; raydiant traces exactly those rays (one at a time, as streams, and camera rays as packets) and reports
# agreement with Embree's hits. ROUNDS (default 1) alternate the two; with more than one, the
# ratios of every round are summarised at the end as median and range (bench/ratios.py).
# Needs the peers (bash ../shared/bench/setup.sh) and ../shared from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
meshes="$root/../shared/data/meshes"
list="${MESHES:-bunny,dragon_vrip}"
cargo build --release -q --manifest-path "$root/Cargo.toml"
rays="$(mktemp -d)"
trap 'rm -rf "$rays"' EXIT
log="$rays/log"
for r in $(seq "${ROUNDS:-1}"); do
  echo "=== round $r" | tee -a "$log"
  python3 "$bench/embree_rays.py" --meshes "$list" --threads 1 --repeat 3 --dump "$rays" | grep RESULT | tee -a "$log"
  for m in $(echo "$list" | tr , " "); do
    "$root/target/release/raydiant" bench mesh "$meshes/$m.ply" --threads 1 --repeat 3 --rays "$rays" --json | tee -a "$log"
  done
done
if [ "${ROUNDS:-1}" -gt 1 ]; then
  python3 "$root/bench/ratios.py" "$log"
fi
