#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 1200: 20 minutes), one after another, on one
# core, and prints each run's closing statistics. Crashes land in artifacts/TARGET/.
#   bash fuzz/run-all.sh [SECONDS] [TARGET...]
set -uo pipefail
cd "$(dirname "$0")"
secs=${1:-1200}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scene pbrt nff gltf mitsuba serialized ply obj hdr exr pfm)
# seeds beyond corpus/TARGET (where a run writes what it finds): the project's own files
seeds() {
    case $1 in
        scene)
            # the example scenes, but for the dragon (read from ../shared: seconds to load under
            # the sanitizer, a timeout) and the 400 bunnies
            local d
            d="$(mktemp -d)"
            for f in ../scenes/*.toml; do
                case "$f" in *dragon.toml | *instances.toml) ;; *) cp "$f" "$d/" ;; esac
            done
            echo "$d"
            ;;
        pbrt) echo ../crates/raydiant/tests/data/pbrt ;;
        nff) echo ../crates/raydiant/tests/data/nff ;;
        mitsuba) echo ../crates/raydiant/tests/data/mitsuba ../crates/raydiant/tests/data/mitsuba/suite ;;
        gltf)
            # the test models, and one glTF file of each feature the tests write
            echo ../crates/raydiant/tests/data/gltf ../crates/raydiant/tests/data/gltf/*/
            ;;
        ply | obj) echo ../crates/raydiant/tests/data/mesh ;;
        serialized)
            local d
            d="$(mktemp -d)"
            cp ../crates/raydiant/tests/data/mitsuba/suite/*.serialized "$d/"
            echo "$d"
            ;;
        exr | pfm) echo ../crates/raydiant/tests/data ;;
        hdr) echo ../scenes ;;
    esac
}
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    echo "== $t: $secs s"
    # (no leak check: at exit LeakSanitizer counts the scratch buffers rayon's worker threads keep
    # for as long as the process lives, e.g. the Whitted integrator's ray-tree stack, and writes
    # an empty "crash"; libFuzzer's -detect_leaks=0 covers each input, ASAN_OPTIONS the exit)
    # shellcheck disable=SC2046
    ASAN_OPTIONS=detect_leaks=0 cargo +nightly fuzz run "$t" "corpus/$t" $(seeds "$t") -- -max_total_time="$secs" -rss_limit_mb=4096 \
        -detect_leaks=0 -timeout=10 -print_final_stats=1 -artifact_prefix="artifacts/$t/" 2>&1 |
        grep -E "^(stat::|==|#[0-9]+ *DONE|SUMMARY|thread|panicked|ERROR|artifact_prefix|Test unit written)" | grep -v "^stat::peak" 
    echo "corpus: $(ls "corpus/$t" | wc -l) files"
done
