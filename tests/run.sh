#!/usr/bin/env bash
# The project's test command: installs what is missing, builds, packs the FMUs with their linux64
# and win64 binaries, checks the formatting, lints, builds the API docs (warnings fail), and runs
# the Rust tests, the fmpy suite, a memcheck, the win64 binaries under Wine and, with a nightly
# toolchain, a bounded fuzzing run
# (without one the fuzz step says so: n/a). Every step runs (a step whose input failed is
# skipped); the exit code is non-zero if any step failed, and a summary closes the output.
#   bash tests/run.sh [extra pytest arguments]
set -uo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

# The platforms every packed FMU carries; the fmpy suite checks that each has exactly these.
export PAM_FMU_PLATFORMS=linux64,win64

names=() results=() seconds=()
failed=0

# The time since the test command started, m:ss, shown in every step's heading.
clock() { printf '%d:%02d' $((SECONDS / 60)) $((SECONDS % 60)); }

# step NAME COMMAND...: runs the command, records PASS/FAIL and its duration.
step() {
    local name="$1"; shift
    echo
    echo "==> $name [$(clock)]: $*"
    local start=$SECONDS
    if "$@"; then
        results+=(PASS)
    else
        results+=(FAIL)
        failed=$((failed + 1))
    fi
    names+=("$name")
    seconds+=($((SECONDS - start)))
}

# The memcheck runs on one core (valgrind runs one thread at a time) and the fuzz crate's nightly
# build mostly on one too, while most of the fmpy suite is one Python process: so both run beside
# the steps after them, at a lower priority than those, their lines prefixed with their names.
# Each is waited for before the step that needs it, or before the summary.
# background_step NAME COMMAND...: starts it; finish_background NAME: waits and records it like step.
declare -A bg_pid=() bg_status=()
background_step() {
    local name="$1"; shift
    bg_status[$name]="$(mktemp)"
    echo
    echo "==> $name [$(clock)], beside the next steps, lines prefixed '$name| ': $*"
    (
        start=$SECONDS
        nice -n 5 "$@" 2>&1 | sed -u "s/^/$name| /"
        echo "${PIPESTATUS[0]} $((SECONDS - start))" >"${bg_status[$name]}"
    ) &
    bg_pid[$name]=$!
}
finish_background() {
    local name="$1"
    [ -n "${bg_pid[$name]:-}" ] || return 0
    wait "${bg_pid[$name]}"
    local code=1 took=0
    read -r code took <"${bg_status[$name]}" || true
    rm -f "${bg_status[$name]}"
    echo
    echo "==> $name [$(clock)]: finished, exit code $code"
    if [ "$code" = 0 ]; then results+=(PASS); else results+=(FAIL); failed=$((failed + 1)); fi
    names+=("$name") seconds+=("$took")
    unset "bg_pid[$name]"
    [ "$code" = 0 ]
}
# On an interrupt, the background step goes too, with everything it started.
kill_tree() {
    local child
    for child in $(pgrep -P "$1"); do kill_tree "$child"; done
    kill "$1" 2>/dev/null
}
trap 'for p in "${bg_pid[@]}"; do kill_tree "$p"; done; exit 130' INT TERM

skip() {
    echo
    echo "==> $1: skipped ($2 failed)"
    names+=("$1") results+=(SKIP) seconds+=(0)
}

passed() {
    local i
    for i in "${!names[@]}"; do
        [ "${names[$i]}" = "$1" ] && [ "${results[$i]}" = PASS ] && return 0
    done
    return 1
}

# The whole fmpy suite in one Python process, as a user runs it. pytest's own exit code: 5 (no
# test collected) is a failure like any other non-zero code.
run_pytest() {
    "$REPO/.venv/bin/python" -m pytest -p no:cacheprovider -ra --durations=5 "$REPO/tests" "$@"
}

step setup bash tests/setup.sh --windows
if passed setup; then
    step build cargo build --release --workspace
    if passed build; then
        step pack cargo run --release -p fmu-pack -- --platforms "$PAM_FMU_PLATFORMS"
    else
        skip pack build
    fi
    step fmt cargo fmt --all --check
    step clippy cargo clippy --release --workspace --all-targets -- -D warnings
    step doc env RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps
    step cargo-test cargo test --release --workspace --no-fail-fast
    if passed pack; then
        # The build and the pack steps are done: the scripts below do not build or pack again.
        export PAM_BUILT=1
        background_step valgrind bash tests/valgrind.sh
        nightly=0
        cargo +nightly --version >/dev/null 2>&1 && nightly=1
        [ "$nightly" = 1 ] && background_step fuzz-build bash tests/fuzz.sh --build-only
        step pytest run_pytest "$@"
        step wine bash tests/wine.sh
        if [ "$nightly" = 1 ]; then
            if finish_background fuzz-build; then
                step fuzz bash tests/fuzz.sh
            else
                skip fuzz fuzz-build
            fi
        else
            echo
            echo "==> fuzz: not run: no nightly toolchain (rustup toolchain install nightly)"
            names+=(fuzz) results+=(n/a) seconds+=(0)
        fi
        finish_background valgrind
    else
        skip pytest pack
        skip valgrind pack
        skip wine pack
        skip fuzz pack
    fi
else
    for s in build pack fmt clippy doc cargo-test pytest valgrind wine fuzz; do skip "$s" setup; done
fi

echo
echo "==> summary"
for i in "${!names[@]}"; do
    printf '  %-11s %-4s %5ss\n' "${names[$i]}" "${results[$i]}" "${seconds[$i]}"
done
ran=0
for r in "${results[@]}"; do [ "$r" = SKIP ] || ran=$((ran + 1)); done
echo "steps: $((ran - failed)) passed, $failed failed, $(( ${#names[@]} - ran )) skipped"
[ "$failed" -eq 0 ] && [ "$ran" -eq "${#names[@]}" ]
