#!/usr/bin/env bash
# The project's test command: installs what is missing, builds, packs the FMUs with their linux64
# and win64 binaries, checks the formatting, lints, and runs the Rust tests, the fmpy suite, a
# memcheck, the win64 binaries under Wine and, with a nightly toolchain, a bounded fuzzing run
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

# The memcheck runs on one core (valgrind runs one thread at a time), so it runs beside the steps
# after it: its lines come prefixed with "valgrind| ", and it is waited for before the summary.
# background_step NAME COMMAND...: starts it; finish_background: waits and records it like step.
bg_name="" bg_pid="" bg_status=""
background_step() {
    bg_name="$1"; shift
    bg_status="$(mktemp)"
    echo
    echo "==> $bg_name [$(clock)], beside the next steps, lines prefixed '$bg_name| ': $*"
    (
        start=$SECONDS
        "$@" 2>&1 | sed -u "s/^/$bg_name| /"
        echo "${PIPESTATUS[0]} $((SECONDS - start))" >"$bg_status"
    ) &
    bg_pid=$!
}
finish_background() {
    [ -n "$bg_pid" ] || return 0
    wait "$bg_pid"
    local code=1 took=0
    read -r code took <"$bg_status" || true
    rm -f "$bg_status"
    echo
    echo "==> $bg_name [$(clock)]: finished, exit code $code"
    if [ "$code" = 0 ]; then results+=(PASS); else results+=(FAIL); failed=$((failed + 1)); fi
    names+=("$bg_name") seconds+=("$took")
    bg_pid=""
}
# On an interrupt, the background step goes too, with everything it started.
kill_tree() {
    local child
    for child in $(pgrep -P "$1"); do kill_tree "$child"; done
    kill "$1" 2>/dev/null
}
trap '[ -z "$bg_pid" ] || kill_tree "$bg_pid"; exit 130' INT TERM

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
    step cargo-test cargo test --release --workspace --no-fail-fast
    if passed pack; then
        # The build and the pack steps are done: the scripts below do not build or pack again.
        export PAM_BUILT=1
        background_step valgrind bash tests/valgrind.sh
        step pytest run_pytest "$@"
        step wine bash tests/wine.sh
        if cargo +nightly --version >/dev/null 2>&1; then
            step fuzz bash tests/fuzz.sh
        else
            echo
            echo "==> fuzz: not run: no nightly toolchain (rustup toolchain install nightly)"
            names+=(fuzz) results+=(n/a) seconds+=(0)
        fi
        finish_background
    else
        skip pytest pack
        skip valgrind pack
        skip wine pack
        skip fuzz pack
    fi
else
    for s in build pack fmt clippy cargo-test pytest valgrind wine fuzz; do skip "$s" setup; done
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
