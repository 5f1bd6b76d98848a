#!/usr/bin/env bash
# Bounded coverage-guided fuzzing (libFuzzer, `cargo +nightly fuzz`) of every target of
# tests/fuzz, as many at once as there are cores: each runs FUZZ_SECONDS (default 20) from the
# committed seeds in tests/fuzz/corpus plus what earlier runs found (tests/fuzz/run, not
# committed). Installs cargo-fuzz when missing; without a nightly toolchain it says so and exits
# 0, fuzzing nothing.
#   bash tests/fuzz.sh [TARGET...]      FUZZ_SECONDS=600 bash tests/fuzz.sh fmu_plant
#   bash tests/fuzz.sh --build-only     builds the targets, runs none (the test command builds them
#                                       beside the fmpy suite)
# Needs the packed FMUs (target/fmu); packs them when they are missing.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
DIR=tests/fuzz
SECONDS_PER_TARGET="${FUZZ_SECONDS:-20}"
build_only=0
if [ "${1:-}" = --build-only ]; then
    build_only=1
    shift
fi

if ! cargo +nightly --version >/dev/null 2>&1; then
    echo "fuzz: SKIPPED, no nightly toolchain (rustup toolchain install nightly): no target was fuzzed"
    exit 0
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    echo "fuzz: installing cargo-fuzz"
    cargo install --locked cargo-fuzz
fi

# No sanitizer: the code under test is safe Rust apart from the FMI boundaries, and the FMU
# targets check those boundaries' contracts themselves; debug assertions catch overflow.
FLAGS=(--fuzz-dir "$DIR" --sanitizer none --debug-assertions)
build_start=$SECONDS
cargo +nightly fuzz build "${FLAGS[@]}"
echo "fuzz: build took $((SECONDS - build_start)) s"
[ "$build_only" = 0 ] || exit 0
[ -f target/fmu/PamPlant.fmu ] || cargo run --release -p fmu-pack

if [ $# -gt 0 ]; then targets=("$@"); else mapfile -t targets < <(cargo +nightly fuzz list --fuzz-dir "$DIR"); fi
# One libFuzzer process per core: each target runs on one.
jobs="$(nproc 2>/dev/null || echo 1)"

# fuzz_one TARGET: runs it for the set time; prints its executions and coverage, or the end of
# its log when it failed.
fuzz_one() {
    local t="$1" dict=() log="$DIR/run/$1.log"
    mkdir -p "$DIR/run/$t"
    case "$t" in
        fmu_* | fmu3_*) ;;
        *) dict=("-dict=$DIR/dict/$t.dict") ;;
    esac
    if cargo +nightly fuzz run "${FLAGS[@]}" "$t" "$DIR/run/$t" "$DIR/corpus/$t" -- \
        -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        "${dict[@]}" >"$log" 2>&1; then
        # The last status line: executions, coverage (cov: edges, ft: features), corpus.
        sed -n 's/^#\([0-9]*\)[[:space:]]*DONE[[:space:]]*/\1 runs, /p' "$log" | sed "s/^/fuzz: $t: /"
    else
        echo "fuzz: $t FAILED; the input is in $DIR/artifacts/$t, the log ends:"
        tail -40 "$log"
        return 1
    fi
}

mkdir -p "$DIR/run"
failed=()
for ((i = 0; i < ${#targets[@]}; i += jobs)); do
    batch=("${targets[@]:i:jobs}")
    echo "fuzz: ${batch[*]} for ${SECONDS_PER_TARGET} s"
    pids=()
    for t in "${batch[@]}"; do
        fuzz_one "$t" >"$DIR/run/$t.summary" 2>&1 &
        pids+=($!)
    done
    for k in "${!batch[@]}"; do
        wait "${pids[$k]}" || failed+=("${batch[$k]}")
        cat "$DIR/run/${batch[$k]}.summary"
    done
done
if [ ${#failed[@]} -gt 0 ]; then
    echo "fuzz: failed: ${failed[*]}"
    exit 1
fi
echo "fuzz: ${#targets[@]} targets, no failure"
