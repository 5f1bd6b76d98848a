#!/usr/bin/env bash
# Bounded coverage-guided fuzzing (libFuzzer, `cargo +nightly fuzz`) of every target of
# tests/fuzz, as many at once as there are cores: each runs FUZZ_SECONDS (default 20) from the
# committed seeds in tests/fuzz/corpus plus what earlier runs found (tests/fuzz/run, not
# committed). Installs cargo-fuzz when missing; without a nightly toolchain it says so and exits
# 0, fuzzing nothing.
#   bash tests/fuzz.sh [TARGET...]      FUZZ_SECONDS=600 bash tests/fuzz.sh fmu_plant
#   FUZZ_RUNS=10000000 bash tests/fuzz.sh scenario     stops each target after that many
#                                       executions instead (and after FUZZ_SECONDS if also set)
#   bash tests/fuzz.sh --build-only     builds the targets, runs none (the test command builds them
#                                       beside the fmpy suite)
#   FUZZ_TIMEOUT=300 ...                libFuzzer's -timeout, wall seconds per input (default 10):
#                                       raise it for a long run beside other work (README)
# Needs the packed FMUs (target/fmu); packs them when they are missing.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
DIR=tests/fuzz
# A target stops after FUZZ_RUNS executions when that is set, else after 20 s; FUZZ_SECONDS sets
# the time either way (0: no limit).
if [ -n "${FUZZ_RUNS:-}" ]; then
    SECONDS_PER_TARGET="${FUZZ_SECONDS:-0}"
    LIMITS=(-runs="$FUZZ_RUNS" -max_total_time="$SECONDS_PER_TARGET")
    LIMIT_TEXT="to $FUZZ_RUNS executions"
else
    SECONDS_PER_TARGET="${FUZZ_SECONDS:-20}"
    LIMITS=(-max_total_time="$SECONDS_PER_TARGET")
    LIMIT_TEXT="for $SECONDS_PER_TARGET s"
fi
# Wall seconds one input may take before libFuzzer calls it a hang.
TIMEOUT="${FUZZ_TIMEOUT:-10}"
if ! [[ "$TIMEOUT" =~ ^[1-9][0-9]*$ ]]; then
    echo "fuzz: FUZZ_TIMEOUT=$TIMEOUT is not a whole number of seconds" >&2
    exit 2
fi
[ "$SECONDS_PER_TARGET" = 0 ] || [ -z "${FUZZ_RUNS:-}" ] || LIMIT_TEXT="$LIMIT_TEXT or $SECONDS_PER_TARGET s"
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

# The targets unpack archives and FMUs at every input, into TMPDIR. Unless TMPDIR is set, a
# tmpfs with 1 GiB free (/dev/shm) takes them: on a file system mounted with `discard`, every
# file removed waits for the disk (the ssp target replayed its corpus in 0.42 s on such a root,
# 0.28 s on /dev/shm).
if [ -z "${TMPDIR:-}" ] && [ "$(stat -f -c %T /dev/shm 2>/dev/null)" = tmpfs ] &&
    [ "$(df -Pk /dev/shm 2>/dev/null | awk 'NR == 2 { print $4 }')" -ge $((1 << 20)) ] 2>/dev/null; then
    export TMPDIR=/dev/shm
fi

# No sanitizer: the code under test is safe Rust apart from the FMI boundaries, and the FMU
# targets check those boundaries' contracts themselves; debug assertions catch overflow. Which
# crates get comparison hooks is set in tests/fuzz/Cargo.toml (all but the SDP solver and the
# code that instantiates it), so cargo-fuzz adds none itself.
FLAGS=(--fuzz-dir "$DIR" --sanitizer none --debug-assertions --no-trace-compares)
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
        "${LIMITS[@]}" -timeout="$TIMEOUT" -rss_limit_mb=2048 -print_final_stats=1 \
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
    echo "fuzz: ${batch[*]} $LIMIT_TEXT"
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
