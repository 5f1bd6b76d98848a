#!/usr/bin/env bash
# Memcheck of the FMUs as a foreign importer loads them: the conformance suites' closed loops,
# panic containment and API misuse tests run under valgrind, and any memory error or definite leak
# fails the run. A separate CI step (a few minutes on 2 cores):
#   bash tests/valgrind.sh
# Needs valgrind (apt-get install -y valgrind). Extra arguments go to every test binary, for
# example a test name filter.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

if ! command -v valgrind >/dev/null; then
    echo "valgrind.sh: valgrind is not installed (apt-get install -y valgrind)" >&2
    exit 2
fi

# Built and packed first, unless the test command did it already (PAM_BUILT=1).
if [ "${PAM_BUILT:-0}" != 1 ]; then
    cargo build --release --workspace
    cargo run --release -p fmu-pack
fi

# The test executables of fmu-conformance, by target name.
declare -A exe
while IFS=' ' read -r name path; do
    exe[$name]=$path
# (--workspace, so that dependency features resolve as in the other steps and nothing is rebuilt.)
done < <(cargo test --release --workspace --no-run --message-format=json 2>/dev/null | python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if (m.get("reason") == "compiler-artifact" and m.get("executable")
            and "test" in m["target"]["kind"] and "fmu-conformance" in m["package_id"]):
        print(m["target"]["name"], m["executable"])
')

# Two allocations are process-lifetime globals of an FMU's own copy of std, lost when the importer
# unloads the library (dlclose), once per loaded binary, never per instance (the lifetime test
# shows no growth over 10 000 cycles): the stdout buffer that Clarabel's default print target
# creates during the LMI synthesis, and the symbolization cache of a panic backtrace. The first is
# suppressed by name; the second is avoided by not asking for backtraces. glibc's dlopen, when it
# widens the scope of an object already loaded, keeps the old scope array on purpose (another
# thread may still be reading it): that block is suppressed by name too.
export RUST_BACKTRACE=0
supp="$(mktemp)"
trap 'rm -f "$supp"' EXIT
cat >"$supp" <<'SUPP'
{
   fmu-std-stdout-buffer-of-clarabel-print-target
   Memcheck:Leak
   match-leak-kinds: definite
   fun:malloc
   ...
   fun:_RNvNtNtCs*_3std2io5stdio6stdout
   fun:*clarabel*PrintTarget*default*
}
{
   glibc-dlopen-keeps-old-scope-arrays
   Memcheck:Leak
   match-leak-kinds: definite
   fun:malloc
   fun:malloc
   fun:resize_scopes
}
SUPP

failed=0
# memcheck NAME TEST-ARGS...: one test binary under valgrind; a definite leak or any error fails.
memcheck() {
    local name="$1"; shift
    local start=$SECONDS
    echo "==> valgrind $name $*"
    # Without --track-origins, which slows memcheck: an uninitialised value is still reported;
    # rerun with VALGRIND_EXTRA=--track-origins=yes to see where it came from.
    # shellcheck disable=SC2086
    if valgrind --quiet --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite \
        --show-leak-kinds=definite --keep-debuginfo=yes --suppressions="$supp" ${VALGRIND_EXTRA:-} \
        "${exe[$name]}" --test-threads=2 "$@"; then
        echo "==> valgrind $name: clean ($((SECONDS - start)) s)"
    else
        echo "==> valgrind $name: FAILED ($((SECONDS - start)) s)"
        failed=$((failed + 1))
    fi
}

# A closed loop of every controller, twice, after fmi2Reset and from a second
# copy of the binaries.
memcheck concurrency the_same_loop_twice_in_one_process_is_bitwise_identical "$@"
memcheck panic "$@"
# The whole misuse suite.
memcheck misuse "$@"
FMU_CONFORMANCE_SEQUENCES=10 memcheck random_calls "$@"
# The FMI 3.0 suite, except the 10 000 cycles (the lifetime of FMI 2.0 above covers the same
# instance code; under valgrind they would take most of an hour) and the eight threads (eight
# copies of one closed loop, which the concurrency loop above memchecks once; memcheck runs one
# thread at a time, so seven more copies add minutes and no other code).
FMU_CONFORMANCE_SEQUENCES=10 memcheck fmi3 --skip ten_thousand_cycles --skip eight_threads "$@"
# The Model Exchange suite, FMI 2.0 and 3.0, except its 10 000 cycles and eight threads (as for
# fmi3 above).
FMU_CONFORMANCE_SEQUENCES=10 memcheck model_exchange --skip ten_thousand --skip eight_threads "$@"

[ "$failed" -eq 0 ]
