"""The fmpy side of ``pamsim bench``: times the ``FMU2Slave`` closed loop of the test suite.

Runs ``closed_loop.run_closed_loop`` (PamReference + NdotsController + PamPlant, the loop the
fmpy suite checks against pamsim) ``--repeat`` times for ``--stop`` seconds of model time, and as
often for a single step, whose time is the fixed cost of a run (unzipping, loading, instantiating,
the LMI synthesis). Prints TOML on stdout, times in seconds::

    steps = 200000
    total = [4.91, 4.87, 4.95]
    setup = [0.061, 0.058, 0.060]
    y_final = 0.0001234
    calls_per_step = 7

``calls_per_step`` is counted, not typed: the FMI calls (get, set, doStep) of a two-step run
minus those of a one-step run. With ``--loop-dir`` (an unpacked FMU with a real input ``u`` and
output ``x``, the C test FMU ``Decay``) it also times two instances of it, ``a.x -> b.u``, the
master's own overhead per step, printed as ``loop_total``, ``loop_setup``, ``loop_x_final``
(b.x at the end) and ``loop_calls_per_step``.

    .venv/bin/python tests/bench_fmpy.py --fmu-dir target/fmu --stop 20 --repeat 3
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from collections.abc import Callable

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from closed_loop import run_closed_loop  # noqa: E402

#: Communication step [s], the paper's sampling time.
STEP = 1e-4


def timed_run(controller: pathlib.Path, fmu_dir: pathlib.Path, stop: float) -> tuple[float, float]:
    """Seconds of one closed loop of ``stop`` seconds, and its final plant position [m]."""
    began = time.perf_counter()
    result = run_closed_loop(controller, t_end=stop, h=STEP, fmu_dir=fmu_dir)
    return time.perf_counter() - began, float(result["y"][-1])


#: The FMU2Slave methods a master calls at every step.
STEP_CALLS = ("getReal", "setReal", "getInteger", "setInteger", "getBoolean", "setBoolean", "doStep")


def calls_per_step(run: Callable[[float], object]) -> int:
    """FMI calls ``run(stop)`` makes per step: a two-step run minus a one-step run."""
    count = [0]
    originals = {name: getattr(FMU2Slave, name) for name in STEP_CALLS}

    def counted(method):
        def wrapper(self, *args, **kwargs):
            count[0] += 1
            return method(self, *args, **kwargs)

        return wrapper

    try:
        for name, method in originals.items():
            setattr(FMU2Slave, name, counted(method))
        totals = []
        for steps in (1, 2):
            count[0] = 0
            run(steps * STEP)
            totals.append(count[0])
    finally:
        for name, method in originals.items():
            setattr(FMU2Slave, name, method)
    return totals[1] - totals[0]


def decay_loop(folder: pathlib.Path, stop: float) -> float:
    """Two instances of the FMU in ``folder``, ``a.x -> b.u``, for ``stop`` seconds; b.x at the end.

    The exchange of ``System::run`` in pamsim: read a.x, set b.u, step both; b.x is read at the
    end only (pamsim records it at the last point)."""
    md = read_model_description(str(folder))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    x, u = [vr["x"]], [vr["u"]]
    slaves = [
        FMU2Slave(
            guid=md.guid,
            unzipDirectory=str(folder),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        for name in ("a", "b")
    ]
    a, b = slaves
    for s in slaves:
        s.instantiate()
        s.setupExperiment(startTime=0.0, stopTime=stop)
        s.enterInitializationMode()
        s.exitInitializationMode()
    n = round(stop / STEP)
    for i in range(n + 1):
        b.setReal(u, a.getReal(x))
        if i == n:
            break
        t = i * STEP
        a.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        b.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
    (xb,) = b.getReal(x)
    for s in slaves:
        s.terminate()
        s.freeInstance()
    return float(xb)


def timed(run: Callable[[float], float], stop: float) -> tuple[float, float]:
    """Seconds of ``run(stop)`` and what it returned."""
    began = time.perf_counter()
    result = run(stop)
    return time.perf_counter() - began, result


def toml_list(values: list[float]) -> str:
    return f"[{', '.join(repr(v) for v in values)}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=pathlib.Path, required=True, help="folder with the packed FMUs")
    parser.add_argument("--stop", type=float, default=20.0, help="model time of a run [s]")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each kind")
    parser.add_argument("--loop-dir", type=pathlib.Path, help="unpacked Decay FMU: also time the two-FMU loop")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    controller = args.fmu_dir / "NdotsController.fmu"
    steps = round(args.stop / STEP)
    total, setup, y_final = [], [], None
    # Interleaved, so that the machine's load changes hit both kinds alike.
    for _ in range(args.repeat):
        seconds, y_final = timed_run(controller, args.fmu_dir, args.stop)
        total.append(seconds)
        setup.append(timed_run(controller, args.fmu_dir, STEP)[0])
    print(f"steps = {steps}")
    print(f"total = {toml_list(total)}")
    print(f"setup = {toml_list(setup)}")
    print(f"y_final = {y_final!r}")
    print(f"calls_per_step = {calls_per_step(lambda stop: timed_run(controller, args.fmu_dir, stop))}")
    if args.loop_dir is not None:
        loop = lambda stop: decay_loop(args.loop_dir, stop)  # noqa: E731
        loop_total, loop_setup, x_final = [], [], None
        for _ in range(args.repeat):
            seconds, x_final = timed(loop, args.stop)
            loop_total.append(seconds)
            loop_setup.append(timed(loop, STEP)[0])
        print(f"loop_total = {toml_list(loop_total)}")
        print(f"loop_setup = {toml_list(loop_setup)}")
        print(f"loop_x_final = {x_final!r}")
        print(f"loop_calls_per_step = {calls_per_step(loop)}")


if __name__ == "__main__":
    main()
