#!/usr/bin/env bash
# The win64 binaries under Wine, a step of the test command:
#   1. every FMU packed with its linux64 and win64 binaries (the packager refuses a DLL that imports
#      anything but Windows system DLLs, as it refuses a .so that needs more than the C runtime);
#   2. pamsim.exe and the conformance suites `misuse` and `panic` cross-built the same way
#      (`fmu-pack --win64-cargo`, see fmu/pack/src/win64.rs);
#   3. under Wine, on the win64 binaries of the packed FMUs: those two suites, and the closed loop
#      of each controller through pamsim.exe against the Linux pamsim (tests/wine_loops.py).
# Needs `bash tests/setup.sh --windows` (the toolchain and wine64) and the venv. Arguments go to the
# conformance test executables (a test name filter, for example).
#   bash tests/wine.sh
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

WINE=/usr/lib/wine/wine64
if [ ! -x "$WINE" ]; then
    echo "wine.sh: $WINE is missing (bash tests/setup.sh --windows)" >&2
    exit 2
fi

# The Linux pamsim and the packed FMUs with both binaries, unless the test command built and
# packed them already (PAM_BUILT=1).
if [ "${PAM_BUILT:-0}" != 1 ]; then
    cargo build --release --workspace
    target/release/fmu-pack --platforms linux64,win64
fi

# executables CARGO-ARGS...: the win64 cargo with JSON messages; prints each executable it built.
executables() {
    target/release/fmu-pack --win64-cargo "$@" --message-format=json-render-diagnostics | python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable"):
        print(m["executable"])'
}
# The panic suite loads the panicking test FMU's DLL from beside its own executable.
target/release/fmu-pack --win64-cargo build --lib -p panicking-fmu
mapfile -t suites < <(executables test --no-run -p fmu-conformance --test misuse --test panic)
# pamsim.exe comes from the win64 pack's own cargo run (one feature set, LAPACK built once).
pamsim_exe="$(target/release/fmu-pack --win64-pamsim)"
[ "${#suites[@]}" = 2 ] && [ -n "$pamsim_exe" ] || { echo "wine.sh: the win64 build gave no executables" >&2; exit 1; }

# A Wine prefix of its own, created on first use; no Mono or Gecko installer.
export WINEPREFIX="$REPO/target/win64/wine" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="

failed=0
for exe in "${suites[@]}"; do
    echo "wine.sh: $(basename "$exe") under Wine"
    "$WINE" "$exe" "$@" || failed=1
done
echo "wine.sh: closed loops, pamsim.exe under Wine against the Linux pamsim"
"$REPO/.venv/bin/python" tests/wine_loops.py --linux target/release/pamsim --windows "$pamsim_exe" --wine "$WINE" ||
    failed=1
exit "$failed"
