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
#   FUZZ_WORKERS=2 ...                  fuzzer processes per target, on its one corpus folder
#                                       (default: the cores shared out among the targets given,
#                                       so a target given alone gets them all)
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
if [ -n "${FUZZ_WORKERS:-}" ] && ! [[ "$FUZZ_WORKERS" =~ ^[1-9][0-9]*$ ]]; then
    echo "fuzz: FUZZ_WORKERS=$FUZZ_WORKERS is not a whole number of processes" >&2
    exit 2
fi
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
# Where cargo-fuzz puts the fuzzers it built.
HOST="$(rustc +nightly -vV | sed -n 's/^host: //p')"
# What every fuzzer process gets besides its limits, dictionary and folders.
FUZZER_ARGS=(-timeout="$TIMEOUT" -rss_limit_mb=2048 -print_final_stats=1)

if [ $# -gt 0 ]; then targets=("$@"); else mapfile -t targets < <(cargo +nightly fuzz list --fuzz-dir "$DIR"); fi
# One libFuzzer process per core. With fewer targets than cores, each target gets several
# (workers) on its one corpus folder: libFuzzer reloads the folder from time to time, so the
# workers share what they find and their executions add up, FUZZ_RUNS being shared out.
# (nproc also obeys OpenMP's thread limits, which say nothing of processes: dask's workers, for
# one, set OMP_NUM_THREADS=1 in the process that starts them.)
jobs="$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc 2>/dev/null || echo 1)"
if [ ${#targets[@]} -lt "$jobs" ]; then workers=$((jobs / ${#targets[@]})); else workers=1; fi
workers="${FUZZ_WORKERS:-$workers}"
per_batch=$((jobs / workers))
[ "$per_batch" -ge 1 ] || per_batch=1
[ "$workers" = 1 ] || LIMIT_TEXT="$LIMIT_TEXT, $workers processes per target"

# final_line LOG: the last status line of a finished libFuzzer log, as "N runs, cov: ...":
# executions, coverage (cov: edges, ft: features), corpus.
final_line() {
    sed -n 's/^#\([0-9]*\)[[:space:]]*DONE[[:space:]]*/\1 runs, /p' "$1"
}

# fuzz_one TARGET: runs it for the set time; prints its executions and coverage, or the end of
# its log when it failed.
fuzz_one() {
    local t="$1" dict=() log="$DIR/run/$1.log"
    mkdir -p "$DIR/run/$t"
    case "$t" in
        fmu_* | fmu3_*) ;;
        *) dict=("-dict=$DIR/dict/$t.dict") ;;
    esac
    if [ "$workers" -gt 1 ]; then
        fuzz_workers "$t" "${dict[@]}"
        return
    fi
    if cargo +nightly fuzz run "${FLAGS[@]}" "$t" "$DIR/run/$t" "$DIR/corpus/$t" -- \
        "${LIMITS[@]}" "${FUZZER_ARGS[@]}" "${dict[@]}" >"$log" 2>&1; then
        final_line "$log" | sed "s/^/fuzz: $t: /"
    else
        echo "fuzz: $t FAILED; the input is in $DIR/artifacts/$t, the log ends:"
        tail -40 "$log"
        return 1
    fi
}

# fuzz_workers TARGET [DICT]: the target's built fuzzer run as `workers` processes at once, the
# first with the log TARGET.log, the k-th with TARGET-wk.log, each with its share of FUZZ_RUNS;
# the first that fails stops the others. Prints each one's last status line and the executions
# of all, or the end of the failed one's log.
fuzz_workers() {
    local t="$1" bin="$DIR/target/$HOST/release/$1" limits=("${LIMITS[@]}") k log pid
    shift
    local -a pids=() logs=() left=()
    if [ ! -x "$bin" ]; then
        echo "fuzz: $t FAILED: no fuzzer at $bin after the build"
        return 1
    fi
    mkdir -p "$DIR/artifacts/$t"
    for ((k = 1; k <= workers; k++)); do
        log="$DIR/run/$t.log"
        if [ "$k" -gt 1 ]; then log="$DIR/run/$t-w$k.log"; fi
        if [ -n "${FUZZ_RUNS:-}" ]; then
            # The first process takes the remainder, so the shares add up to FUZZ_RUNS.
            local runs=$((FUZZ_RUNS / workers))
            if [ "$k" = 1 ]; then runs=$((runs + FUZZ_RUNS % workers)); fi
            limits=(-runs="$runs" -max_total_time="$SECONDS_PER_TARGET")
        fi
        "$bin" -artifact_prefix="$DIR/artifacts/$t/" "${limits[@]}" "${FUZZER_ARGS[@]}" "$@" \
            "$DIR/run/$t" "$DIR/corpus/$t" >"$log" 2>&1 &
        pids+=($!)
        logs+=("$log")
    done
    left=("${pids[@]}")
    local failed_log=""
    while [ ${#left[@]} -gt 0 ]; do
        pid=""
        if ! wait -n -p pid "${left[@]}" && [ -n "$pid" ] && [ -z "$failed_log" ]; then
            for k in "${!pids[@]}"; do
                if [ "${pids[$k]}" = "$pid" ]; then failed_log="${logs[$k]}"; fi
            done
            # On SIGTERM libFuzzer prints its statistics and exits.
            kill -TERM "${left[@]}" 2>/dev/null || true
        fi
        # No process left to wait for (cannot happen: each is waited for once).
        [ -n "$pid" ] || break
        local rest=()
        for k in "${left[@]}"; do
            if [ "$k" != "$pid" ]; then rest+=("$k"); fi
        done
        left=("${rest[@]}")
    done
    if [ -n "$failed_log" ]; then
        echo "fuzz: $t FAILED in $failed_log; the input is in $DIR/artifacts/$t, the log ends:"
        tail -40 "$failed_log"
        return 1
    fi
    local total=0 line
    for k in "${!logs[@]}"; do
        line="$(final_line "${logs[$k]}")"
        [ -n "$line" ] || continue
        total=$((total + ${line%% *}))
        echo "fuzz: $t, process $((k + 1)) of $workers: $line"
    done
    echo "fuzz: $t: $total runs in all"
}

mkdir -p "$DIR/run"
failed=()
for ((i = 0; i < ${#targets[@]}; i += per_batch)); do
    batch=("${targets[@]:i:per_batch}")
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
