#!/usr/bin/env bash
# Do two builds render the same bytes? Builds REV (default HEAD~1) in a worktree beside this one
# and the working tree, renders every example scene with both (at 160x120 and 4 spp, EXR and
# PNG, so a few seconds each) and says, per scene, "same" or how many pixels differ and by how
# much at most. For changes that must change no picture (refactors, a new front end's seam).
#   bash bench/same_bytes.sh [REV]
# The dragon is rendered only when ../shared/data is there. Exits 1 if any image differs.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
rev="${1:-HEAD~1}"
work="$(mktemp -d)"
trap 'git -C "$root" worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git -C "$root" worktree add -q --detach "$work/base" "$rev"
echo "building $rev and the working tree..."
CARGO_TARGET_DIR="$work/base-target" cargo build --release -q --manifest-path "$work/base/Cargo.toml"
cargo build --release -q --manifest-path "$root/Cargo.toml"
old="$work/base-target/release/raydiant"
new="$root/target/release/raydiant"
status=0
for scene in "$root"/scenes/*.toml; do
  name="$(basename "$scene" .toml)"
  if [ "$name" = dragon ] && [ ! -d "$root/../shared/data" ]; then continue; fi
  for ext in exr png; do
    for side in old new; do
      bin="${!side}"
      "$bin" render "$scene" --resolution 160x120 --spp 4 --quiet -o "$work/$name-$side.$ext"
    done
  done
  if cmp -s "$work/$name-old.exr" "$work/$name-new.exr" && cmp -s "$work/$name-old.png" "$work/$name-new.png"; then
    echo "$name: same"
  else
    echo "$name: DIFFERENT: $("$new" compare "$work/$name-new.exr" "$work/$name-old.exr" | grep rmse)"
    status=1
  fi
done
exit $status
