#!/usr/bin/env bash
# raydiant's BVH against Embree 4 (embreex), single thread, on the bunny and the dragon, in one
# command: Embree times its build and 1M primary + 1M incoherent closest-hit rays and dumps the
# ray sets; raydiant traces exactly those rays and reports agreement with Embree's hits.
# Needs the peers (bash ../shared/bench/setup.sh) and ../shared from the project root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bench="$root/../shared/bench"
meshes="$root/../shared/data/meshes"
cargo build --release -q --manifest-path "$root/Cargo.toml"
rays="$(mktemp -d)"
trap 'rm -rf "$rays"' EXIT
python3 "$bench/embree_rays.py" --meshes "${MESHES:-bunny,dragon_vrip}" --threads 1 --repeat 3 --dump "$rays" | grep RESULT
for m in $(echo "${MESHES:-bunny,dragon_vrip}" | tr , " "); do
  "$root/target/release/raydiant" bench mesh "$meshes/$m.ply" --threads 1 --repeat 3 --rays "$rays" --json
done
