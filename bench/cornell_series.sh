#!/usr/bin/env bash
# Issue 5's agreement series: scenes/cornell-box.toml at 1024x1024 and 16, 64, 256 spp against
# Bitterli's reference/TungstenRender.exr (mean RGB and RMSE, the light left out where the
# reference exceeds 2). RMSE should fall as 1/sqrt(spp): x0.5 per 4x the samples.
# Needs ../shared from the project root. About 4 minutes on 2 cores.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
ref="$root/../shared/data/pbrt-v4/bitterli/cornell-box/reference/TungstenRender.exr"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo build --release -q --manifest-path "$root/Cargo.toml"
for spp in ${SPP:-16 64 256}; do
  "$root/target/release/raydiant" render "$root/scenes/cornell-box.toml" --resolution 1024x1024 \
    --spp "$spp" --quiet -o "$out/cb-$spp.exr"
  echo "== $spp spp"
  "$root/target/release/raydiant" compare "$out/cb-$spp.exr" "$ref" --exclude-above 2
done
