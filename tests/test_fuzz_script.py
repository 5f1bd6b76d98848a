"""How tests/fuzz.sh shares one target among several libFuzzer processes.

The script runs in a copy of the repository's layout where `cargo` and `rustc` are stand-ins and
each fuzzer is a shell script that records its arguments and behaves as libFuzzer does at its end:
with `-runs=N` it prints `#N DONE ...`, on SIGTERM it prints libFuzzer's "run interrupted" line
and exits 72, and a failure exits 70. So these tests need neither nightly nor a build, and check
the script's own logic: the shares of FUZZ_RUNS, the logs, the corpus folder every process is
given, and that the first process to fail stops the others.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

from conftest import REPO

HOST = "x86_64-unknown-linux-gnu"

CARGO = """#!/bin/bash
case "$*" in
  "+nightly --version" | "+nightly fuzz --version") echo stand-in ;;
  "+nightly fuzz build"*) ;;
  "+nightly fuzz run"*)
    # cargo fuzz run FLAGS... TARGET DIRS... -- ARGS: the fuzzer gets ARGS then DIRS.
    shift 3; before=(); while [ "$1" != -- ]; do before+=("$1"); shift; done; shift
    dirs=(); target=""
    for a in "${before[@]}"; do
      case "$a" in --fuzz-dir|--sanitizer) skip=1 ;; -*) ;; *) if [ -n "${skip:-}" ]; then skip=""
        elif [ -z "$target" ]; then target="$a"; else dirs+=("$a"); fi ;; esac
    done
    exec "tests/fuzz/target/%s/release/$target" "$@" "${dirs[@]}" ;;
  *) echo "stand-in cargo: unexpected $*" >&2; exit 9 ;;
esac
""" % HOST

RUSTC = f"""#!/bin/bash
echo "host: {HOST}"
"""

# A fuzzer that ends as libFuzzer does once its -runs are done. Its arguments go to <log>.args.
FINISHES = """#!/bin/bash
for a; do case "$a" in -runs=*) runs="${a#-runs=}" ;; esac; done
printf '%s\\n' "$@" > "$ARGS_DIR/$$.args"
echo "#$runs DONE cov: 5 ft: 6 corp: 1/1b exec/s: 1 rss: 1Mb"
"""

# A fuzzer that fails when it is given one execution, once the other one is running (so that the
# stop reaches a fuzzer, as it would a libFuzzer past its start), and otherwise runs until stopped.
FAILS_WITH_ONE_RUN = """#!/bin/bash
for a; do case "$a" in -runs=*) runs="${a#-runs=}" ;; esac; done
if [ "$runs" = 1 ]; then
  while [ ! -e "$ARGS_DIR/running" ]; do sleep 0.01; done
  echo "==1== ERROR: libFuzzer: deadly signal"; exit 70
fi
trap 'kill "$s"; echo "==2== libFuzzer: run interrupted; exiting"; exit 72' TERM
sleep 600 & s=$!
touch "$ARGS_DIR/running"
wait
"""


@pytest.fixture
def layout(tmp_path: Path) -> Path:
    """A repository layout with the real tests/fuzz.sh, stand-in tools and no fuzzer yet."""
    (tmp_path / "tests").mkdir()
    shutil.copy(REPO / "tests" / "fuzz.sh", tmp_path / "tests" / "fuzz.sh")
    (tmp_path / "target" / "fmu").mkdir(parents=True)
    (tmp_path / "target" / "fmu" / "PamPlant.fmu").touch()
    (tmp_path / "tests" / "fuzz" / "target" / HOST / "release").mkdir(parents=True)
    (tmp_path / "args").mkdir()
    stub = tmp_path / "stub"
    stub.mkdir()
    for name, text in (("cargo", CARGO), ("rustc", RUSTC)):
        (stub / name).write_text(text)
        (stub / name).chmod(0o755)
    return tmp_path


def add_fuzzer(layout: Path, name: str, text: str) -> None:
    path = layout / "tests" / "fuzz" / "target" / HOST / "release" / name
    path.write_text(text)
    path.chmod(0o755)


def run_script(layout: Path, *targets: str, **env: str) -> subprocess.CompletedProcess[str]:
    full = {
        **os.environ,
        "PATH": f"{layout / 'stub'}:{os.environ['PATH']}",
        "ARGS_DIR": str(layout / "args"),
        "TMPDIR": str(layout),
        **env,
    }
    for key in ("FUZZ_RUNS", "FUZZ_SECONDS", "FUZZ_WORKERS", "FUZZ_TIMEOUT", "OMP_NUM_THREADS",
                "OMP_THREAD_LIMIT"):
        if key not in env:
            full.pop(key, None)
    # In a session of its own, so that a script that hangs is stopped with every fuzzer it started.
    with subprocess.Popen(
        ["bash", str(layout / "tests" / "fuzz.sh"), *targets],
        cwd=layout,
        env=full,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    ) as script:
        try:
            # Far above the script's own time here (well under a second), far below the 600 s
            # of a stand-in fuzzer that is never stopped.
            out, err = script.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            os.killpg(script.pid, signal.SIGKILL)
            script.communicate()
            raise
    return subprocess.CompletedProcess(script.args, script.returncode, out, err)


def recorded_args(layout: Path) -> list[list[str]]:
    return [p.read_text().split("\n")[:-1] for p in sorted((layout / "args").glob("*.args"))]


def test_runs_are_shared_out_and_add_up(layout: Path) -> None:
    add_fuzzer(layout, "ok", FINISHES)
    done = run_script(layout, "ok", FUZZ_RUNS="7", FUZZ_WORKERS="3")
    assert done.returncode == 0, done.stdout + done.stderr
    # 7 over 3 processes: the first takes the remainder, 3 + 2 + 2.
    assert "fuzz: ok: 7 runs in all" in done.stdout
    logs = {p.name: p.read_text() for p in (layout / "tests" / "fuzz" / "run").glob("ok*.log")}
    assert sorted(logs) == ["ok-w2.log", "ok-w3.log", "ok.log"]
    assert logs["ok.log"].startswith("#3 DONE")
    assert logs["ok-w2.log"].startswith("#2 DONE") and logs["ok-w3.log"].startswith("#2 DONE")
    args = recorded_args(layout)
    assert len(args) == 3
    for a in args:
        # Every process works on the one corpus folder of the target, then its seeds.
        assert a[-2:] == ["tests/fuzz/run/ok", "tests/fuzz/corpus/ok"]
        assert "-artifact_prefix=tests/fuzz/artifacts/ok/" in a
        assert "-timeout=10" in a
    assert sorted(int(x[len("-runs=") :]) for a in args for x in a if x.startswith("-runs=")) == [2, 2, 3]


@pytest.mark.parametrize("openmp", [{}, {"OMP_NUM_THREADS": "1", "OMP_THREAD_LIMIT": "1"}],
                         ids=["plain", "openmp-limited"])
def test_a_target_alone_gets_every_core(layout: Path, openmp: dict[str, str]) -> None:
    # OpenMP's limits, which nproc obeys, say nothing of processes; a dask cluster started in the
    # same Python process sets OMP_NUM_THREADS=1 in its environment.
    add_fuzzer(layout, "ok", FINISHES)
    cores = len(os.sched_getaffinity(0))
    done = run_script(layout, "ok", FUZZ_RUNS="1000", **openmp)
    assert done.returncode == 0, done.stdout + done.stderr
    assert len(recorded_args(layout)) == cores
    if cores > 1:
        assert f"{cores} processes per target" in done.stdout
        assert "fuzz: ok: 1000 runs in all" in done.stdout


def test_as_many_targets_as_cores_get_one_process_each(layout: Path) -> None:
    cores = len(os.sched_getaffinity(0))
    names = [f"t{k}" for k in range(cores)]
    for name in names:
        add_fuzzer(layout, name, FINISHES)
    done = run_script(layout, *names, FUZZ_RUNS="5")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "processes per target" not in done.stdout
    assert len(recorded_args(layout)) == cores
    assert not list((layout / "tests" / "fuzz" / "run").glob("*-w2.log"))


def test_the_first_failure_stops_the_other_processes(layout: Path) -> None:
    add_fuzzer(layout, "bad", FAILS_WITH_ONE_RUN)
    # 3 over 2 processes: the first gets 2 and runs until stopped, the second gets 1 and fails.
    done = run_script(layout, "bad", FUZZ_RUNS="3", FUZZ_WORKERS="2")
    assert done.returncode == 1
    assert "fuzz: bad FAILED in tests/fuzz/run/bad-w2.log" in done.stdout
    assert "deadly signal" in done.stdout
    assert "fuzz: failed: bad" in done.stdout
    log = (layout / "tests" / "fuzz" / "run" / "bad.log").read_text()
    assert "run interrupted" in log


@pytest.mark.parametrize("value", ["0", "two", "-1", "1.5"])
def test_a_worker_count_that_is_not_a_whole_number_is_refused(layout: Path, value: str) -> None:
    add_fuzzer(layout, "ok", FINISHES)
    done = run_script(layout, "ok", FUZZ_WORKERS=value)
    assert done.returncode == 2
    assert f"FUZZ_WORKERS={value} is not a whole number of processes" in done.stderr
    assert not recorded_args(layout)
