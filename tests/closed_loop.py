"""The paper's closed loop written the way a user scripts it with fmpy's ``FMU2Slave`` or ``FMU3Slave``.

    PamReference --(y_ref, v_ref, a_ref)--> controller --(p_cmd)--> PamPlant
    PamPlant -----------------(y, v)------> controller

At each communication point ``t = i h``: set the controller's inputs from the reference and plant
outputs at t, read ``p_cmd``, set it on the plant (held over the step), then ``doStep(t, h)`` on
all three. The controller is chosen by its file alone: every controller FMU has the same five
inputs and the output ``p_cmd``.

Each FMU may be FMI 2.0 or FMI 3.0 (``target/fmu`` or ``target/fmu3``), in any mix. FMI 3.0 forbids
a get after a set in Step Mode, so an FMI 3.0 controller, whose command depends on the inputs set
at the same point, is instantiated with ``eventModeUsed`` and exchanges in Event Mode:
``enterEventMode``, set, get, ``updateDiscreteStates``, ``enterStepMode``. The values exchanged,
and their order, are those of the FMI 2.0 loop.

Other parts import this module (the runtime's equality test, the benchmarks)::

    from closed_loop import run_closed_loop
    r = run_closed_loop("target/fmu/NdotsController.fmu", plant_params={"load": 2.5})
    print(r["y"].max(), tracking_metrics(r))
"""

from __future__ import annotations

import pathlib
import shutil
from collections.abc import Collection, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Union

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

PathLike = Union[str, pathlib.Path]

#: The controller FMUs: one interface, swapped by file name.
CONTROLLERS = ("PidController", "TsController", "NdotsController")
#: Loads of the paper's experiments [kg].
LOADS = (0.0, 2.5)
#: Controller inputs, in the order they are set.
CONTROLLER_INPUTS = ("y_ref", "v_ref", "a_ref", "y", "v")
#: Recorded controller outputs besides p_cmd, when the controller has them.
OPTIONAL_CONTROLLER_OUTPUTS = ("d_hat", "subsystem")

#: Plant coefficient factors of condition b (docs/paper-reading.md, "Test conditions").
CONDITION_B_FACTORS = {
    "F0": 1.15,
    "F1": 0.90,
    "K10": 1.15,
    "K11": 1.15,
    "K20": 1.15,
    "K21": 1.15,
    "B10": 1.15,
    "B11": 1.15,
    "B20": 1.15,
    "B21": 1.15,
}
#: Condition c adds a 30 ms pressure lag and 0..700 kPa saturation to condition b.
CONDITION_C_EXTRA = {"tau_p": 0.03, "p_min": 0.0, "p_max": 700e3}


class _Component:
    """One FMU instance, FMI 2.0 or 3.0, with its variables looked up by name.

    ``event_mode``: an FMI 3.0 instance exchanges in Event Mode (see the module's docstring).
    """

    def __init__(self, fmu_path: PathLike, instance_name: str, event_mode: bool = False):
        self.path = pathlib.Path(fmu_path)
        self.md = read_model_description(str(self.path))
        self.unzipdir = extract(str(self.path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        self.event_mode = event_mode and self.fmi3
        slave_type = FMU3Slave if self.fmi3 else FMU2Slave
        self.slave = slave_type(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )

    def get_reals(self, vrs: list[int]) -> list[float]:
        return self.slave.getFloat64(vrs) if self.fmi3 else self.slave.getReal(vrs)

    def set_reals(self, vrs: list[int], values: list[float]) -> None:
        if self.fmi3:
            self.slave.setFloat64(vrs, values)
        else:
            self.slave.setReal(vrs, values)

    def get_integers(self, vrs: list[int]) -> list[int]:
        return self.slave.getInt32(vrs) if self.fmi3 else self.slave.getInteger(vrs)

    def begin_exchange(self) -> None:
        """Before the inputs of a communication point are set."""
        if self.event_mode:
            self.slave.enterEventMode()

    def end_exchange(self) -> None:
        """After the outputs that depend on them were read: back to Step Mode."""
        if self.event_mode:
            self.slave.updateDiscreteStates()
            self.slave.enterStepMode()

    def vr(self, name: str) -> int:
        if name not in self.vars:
            raise KeyError(f"{self.path.name} has no variable {name!r}")
        return self.vars[name].valueReference

    def set_parameters(self, values: Mapping[str, float]) -> None:
        for name, value in values.items():
            var = self.vars.get(name)
            if var is None:
                raise KeyError(f"{self.path.name} has no parameter {name!r}")
            if var.type == "Integer":
                self.slave.setInteger([var.valueReference], [int(value)])
            elif var.type == "Int32":
                self.slave.setInt32([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.slave.setBoolean([var.valueReference], [bool(value)])
            else:
                self.set_reals([var.valueReference], [float(value)])

    def start(self, params: Mapping[str, float], t_end: float) -> None:
        """Instantiates, sets the parameters and enters Initialization Mode."""
        if self.fmi3:
            self.slave.instantiate(eventModeUsed=self.event_mode)
            self.set_parameters(params)
            self.slave.enterInitializationMode(startTime=0.0, stopTime=t_end)
        else:
            self.slave.instantiate()
            self.slave.setupExperiment(startTime=0.0, stopTime=t_end)
            self.set_parameters(params)
            self.slave.enterInitializationMode()

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()
        self.end_exchange()

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def start_values(fmu_path: PathLike) -> dict[str, float]:
    """Start values of the parameters of an FMU, by name."""
    md = read_model_description(str(fmu_path))
    return {
        v.name: float(v.start)
        for v in md.modelVariables
        if v.causality == "parameter" and v.start is not None and v.type in ("Real", "Integer", "Float64", "Int32")
    }


def condition_plant_params(plant_fmu: PathLike, condition: str, load: float = 0.0) -> dict[str, float]:
    """Plant parameters of test condition a, b or c (docs/paper-reading.md) at a load [kg].

    a: the plant equals the controller's model; b: coefficients off by CONDITION_B_FACTORS;
    c: b plus CONDITION_C_EXTRA. The factors apply to the plant FMU's own start values.
    """
    if condition not in ("a", "b", "c"):
        raise ValueError(f"unknown condition {condition!r} (a, b or c)")
    params: dict[str, float] = {"load": load}
    if condition in ("b", "c"):
        defaults = start_values(plant_fmu)
        params.update({name: defaults[name] * factor for name, factor in CONDITION_B_FACTORS.items()})
    if condition == "c":
        params.update(CONDITION_C_EXTRA)
    return params


def run_closed_loop(
    controller_fmu: PathLike,
    plant_params: Mapping[str, float] | None = None,
    controller_params: Mapping[str, float] | None = None,
    t_end: float = 20.0,
    h: float = 1e-4,
    fmu_dir: PathLike | None = None,
    reference_params: Mapping[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """Runs the closed loop and returns the trajectories sampled at ``t = i h``, i = 0..N.

    ``controller_fmu`` is the controller's file; PamPlant.fmu and PamReference.fmu are taken from
    ``fmu_dir`` (default: the controller's folder). The result holds ``t``, ``y_ref``, ``v_ref``,
    ``a_ref``, ``y``, ``v``, ``p`` (plant pressure), ``p_cmd`` and, when the controller has them,
    ``d_hat`` and ``subsystem``. The command at index i is the one held over [t_i, t_i + h).
    """
    controller_fmu = pathlib.Path(controller_fmu)
    folder = pathlib.Path(fmu_dir) if fmu_dir is not None else controller_fmu.parent
    n_steps = int(round(t_end / h))
    if n_steps <= 0 or abs(n_steps * h - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end} is not a positive multiple of h = {h}")

    ref = _Component(folder / "PamReference.fmu", "reference")
    plant = _Component(folder / "PamPlant.fmu", "plant")
    ctrl = _Component(controller_fmu, "controller", event_mode=True)
    components = (ref, plant, ctrl)
    try:
        ref.start(reference_params or {}, t_end)
        plant.start(plant_params or {}, t_end)
        ctrl.start(controller_params or {}, t_end)

        ref_out = [ref.vr(n) for n in ("y_ref", "v_ref", "a_ref")]
        plant_out = [plant.vr(n) for n in ("y", "v", "p")]
        ctrl_in = [ctrl.vr(n) for n in CONTROLLER_INPUTS]
        ctrl_p_cmd = [ctrl.vr("p_cmd")]
        extra_real = [n for n in OPTIONAL_CONTROLLER_OUTPUTS if n in ctrl.vars and ctrl.vars[n].type in ("Real", "Float64")]
        extra_int = [n for n in OPTIONAL_CONTROLLER_OUTPUTS if n in ctrl.vars and ctrl.vars[n].type in ("Integer", "Int32")]
        extra_real_vr = [ctrl.vr(n) for n in extra_real]
        extra_int_vr = [ctrl.vr(n) for n in extra_int]
        plant_p_cmd = [plant.vr("p_cmd")]

        n = n_steps + 1
        rec = {name: np.empty(n) for name in ("y_ref", "v_ref", "a_ref", "y", "v", "p", "p_cmd", *extra_real)}
        rec.update({name: np.empty(n, dtype=np.int64) for name in extra_int})

        def exchange(i: int) -> None:
            """Outputs at t_i to the controller, its command to the plant; records sample i."""
            y_ref, v_ref, a_ref = ref.get_reals(ref_out)
            y, v, p = plant.get_reals(plant_out)
            ctrl.begin_exchange()
            ctrl.set_reals(ctrl_in, [y_ref, v_ref, a_ref, y, v])
            (p_cmd,) = ctrl.get_reals(ctrl_p_cmd)
            plant.set_reals(plant_p_cmd, [p_cmd])
            rec["y_ref"][i], rec["v_ref"][i], rec["a_ref"][i] = y_ref, v_ref, a_ref
            rec["y"][i], rec["v"][i], rec["p"][i], rec["p_cmd"][i] = y, v, p, p_cmd
            if extra_real_vr:
                for name, value in zip(extra_real, ctrl.get_reals(extra_real_vr)):
                    rec[name][i] = value
            if extra_int_vr:
                for name, value in zip(extra_int, ctrl.get_integers(extra_int_vr)):
                    rec[name][i] = value
            ctrl.end_exchange()

        for c in components:
            c.exit_initialization()
        for i in range(n_steps):
            exchange(i)
            t = i * h
            for c in components:
                c.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        exchange(n_steps)
        rec["t"] = np.arange(n) * h
        return rec
    finally:
        for c in components:
            try:
                c.close()
            except Exception:  # noqa: BLE001 - closing after a failed call must not hide its error
                pass


def tracking_metrics(result: Mapping[str, np.ndarray], t_from: float = 0.5) -> dict[str, float]:
    """Max and RMS of the tracking error ``y_ref - y`` for ``t >= t_from`` [m]."""
    mask = result["t"] >= t_from - 1e-12
    e = result["y_ref"][mask] - result["y"][mask]
    return {"max": float(np.max(np.abs(e))), "rms": float(np.sqrt(np.mean(e * e)))}


#: One run of the paper's study: controller, condition, load [kg] and the controller's parameters.
Configuration = tuple[str, str, float, tuple[tuple[str, float], ...]]


def study_configurations() -> list[Configuration]:
    """Every run of the paper's study: each controller in conditions a, b and c at each load, and
    NDOTS with the exact inversion in condition a."""
    runs = []
    for condition in ("a", "b", "c"):
        for load in LOADS:
            for controller in CONTROLLERS:
                # In condition a the plant equals the controller's model, so the controller is told
                # the load; in b and c it is not (docs/paper-reading.md).
                told = (("load", load),) if condition == "a" else ()
                runs.append((controller, condition, load, told))
    runs.append(("NdotsController", "a", 0.0, (("inversion", 1),)))
    return runs


def run_configuration(fmu_dir: PathLike, config: Configuration,
                      plant_fmu: PathLike) -> dict[str, np.ndarray]:
    """The closed loop of one configuration through the FMUs of ``fmu_dir``; the condition's plant
    parameters are taken from ``plant_fmu``'s start values, so that two folders' runs get the same."""
    controller, condition, load, controller_params = config
    return run_closed_loop(
        pathlib.Path(fmu_dir) / f"{controller}.fmu",
        plant_params=condition_plant_params(plant_fmu, condition, load),
        controller_params=dict(controller_params),
    )


def _run_job(job: tuple[pathlib.Path, Configuration, pathlib.Path]) -> dict[str, np.ndarray]:
    return run_configuration(*job)


@dataclass(frozen=True)
class Difference:
    """How a run through other FMUs differs from the reference run of the same configuration."""

    #: Largest |other - reference| over every recorded signal and sample.
    worst: float
    #: Samples per signal.
    samples: int
    #: Whether every signal holds the same float64 bit patterns (so -0.0 differs from 0.0).
    same_bits: bool


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def difference(reference: Mapping[str, np.ndarray], other: Mapping[str, np.ndarray]) -> Difference:
    """Largest difference and bit equality of two runs that recorded the same signals."""
    if reference.keys() != other.keys():
        raise ValueError(f"the runs recorded other signals: {sorted(reference)} / {sorted(other)}")
    worst = max(float(np.max(np.abs(reference[n] - other[n]))) for n in reference)
    bits = all(_same_bits(reference[n], other[n]) for n in reference)
    return Difference(worst, len(reference["t"]), bits)


@dataclass(frozen=True)
class Study:
    """The paper's study through fmpy: tracking metrics of every configuration through the FMUs of
    one folder, and how the runs of some configurations through other folders differ, keyed by
    (the folder's label, the configuration)."""

    metrics: dict[Configuration, dict[str, float]]
    differences: dict[tuple[str, Configuration], Difference]


def run_study(fmu_dir: PathLike, configs: list[Configuration],
              others: Mapping[str, tuple[PathLike, Collection[Configuration]]] | None = None,
              workers: int = 2) -> Study:
    """Runs every configuration through ``fmu_dir`` and, for each label of ``others``, its
    configurations again through its folder: ``workers`` loops at a time in one process pool,
    each loop once. Every run takes the plant parameters from ``fmu_dir``'s PamPlant."""
    fmu_dir = pathlib.Path(fmu_dir)
    others = others or {}
    plant = fmu_dir / "PamPlant.fmu"
    metrics: dict[Configuration, dict[str, float]] = {}
    differences: dict[tuple[str, Configuration], Difference] = {}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {}
        for config in configs:
            futures[None, config] = pool.submit(_run_job, (fmu_dir, config, plant))
            for label, (folder, compared) in others.items():
                if config in compared:
                    futures[label, config] = pool.submit(_run_job, (pathlib.Path(folder), config, plant))
        # In submission order, so that at most a few trajectories are held at a time.
        for config in configs:
            reference = futures.pop((None, config)).result()
            metrics[config] = tracking_metrics(reference)
            for label, (_, compared) in others.items():
                if config in compared:
                    differences[label, config] = difference(reference, futures.pop((label, config)).result())
    return Study(metrics, differences)
