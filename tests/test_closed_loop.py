"""The paper's closed loop in fmpy: PID, TS and NDOTS against PamPlant, conditions a, b and c.

20 s (five periods of the reference) at h = 1e-4 s, command held over each step, metrics after
the first 0.5 s (docs/paper-reading.md, "Test conditions"). The bounds come from an
independent reference simulation of the same equations (docs/paper-reading.md quotes it: condition a TS and
NDOTS ~0.40 mm, condition b NDOTS ~0.48 mm, PID ~0.95 mm, TS ~3.8-4.1 mm). A result much better
than that reference is as suspect as a worse one, so the T-S results also have lower bounds at
75 % of the reference values.

Every configuration runs once per session, two at a time (conftest's `study`).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from closed_loop import CONTROLLER_INPUTS, CONTROLLERS, LOADS

MM = 1e-3
#: docs/paper-reading.md: holding pressure of the nominal plant at y = 0, M = 1 kg.
NOMINAL_HOLDING_PRESSURE = 30_304.29
#: docs/paper-reading.md: at M = 1 kg the deflation subsystem gets about H = (3.87e7 Pa/m, 2.50e3 Pa s/m).
PAPER_DEFLATION_GAIN = (3.87e7, 2.50e3)


class Instance:
    """One controller instance with debug logging on and its log messages collected."""

    def __init__(self, fmu_dir: Path, identifier: str):
        path = fmu_dir / f"{identifier}.fmu"
        self.md = read_model_description(str(path))
        self.unzipdir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=identifier,
            instanceName=identifier,
        )
        self.slave.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.slave.setupExperiment(startTime=0.0)

    def _log(self, _env, _name, status, _category, message):
        self.messages.append((status, message.decode()))

    def real(self, name: str) -> float:
        return self.slave.getReal([self.vr[name]])[0]

    def close(self) -> None:
        self.slave.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


@pytest.fixture(scope="session")
def metrics(study, report) -> dict:
    """Max and RMS tracking error [m] of every configuration, keyed by its tuple."""
    table = study.metrics
    for (controller, condition, load, params), m in table.items():
        extra = "".join(f", {k} = {v}" for k, v in params if k != "load")
        report(
            f"closed loop {condition}, load {load} kg, {controller}{extra}",
            f"max {m['max'] / MM:.4f} mm, RMS {m['rms'] / MM:.4f} mm",
        )
    return table


def get(metrics: dict, controller: str, condition: str, load: float = 0.0, **params) -> dict[str, float]:
    told = (("load", load),) if condition == "a" else ()
    key = (controller, condition, load, tuple(params.items()) or told)
    return metrics[key]


def test_controllers_share_one_interface(fmu_dir: Path):
    """A user swaps controllers by file name only: same five inputs, same output p_cmd."""
    for controller in CONTROLLERS:
        md = read_model_description(str(fmu_dir / f"{controller}.fmu"))
        by_name = {v.name: v for v in md.modelVariables}
        for name in CONTROLLER_INPUTS:
            assert by_name[name].causality == "input", (controller, name)
        assert by_name["p_cmd"].causality == "output"
        assert by_name["p_cmd"].unit == "Pa"
    ndots = {v.name for v in read_model_description(str(fmu_dir / "NdotsController.fmu")).modelVariables}
    assert {"d_hat", "subsystem", "c1", "c2", "inversion"} <= ndots


def test_condition_a_plant_equals_model(metrics):
    """Reference simulation: TS and NDOTS <= 0.50 mm and within 0.01 mm; NDOTS exact inversion <= 0.005 mm; PID 0.72-0.80 mm."""
    ts = get(metrics, "TsController", "a")["max"]
    ndots = get(metrics, "NdotsController", "a")["max"]
    assert 0.30 * MM <= ts <= 0.50 * MM
    assert 0.30 * MM <= ndots <= 0.50 * MM
    assert abs(ts - ndots) <= 0.01 * MM
    assert get(metrics, "NdotsController", "a", inversion=1)["max"] <= 0.005 * MM
    assert 0.72 * MM <= get(metrics, "PidController", "a")["max"] <= 0.80 * MM


@pytest.mark.parametrize("load", LOADS)
def test_condition_b_model_error(metrics, load):
    """Reference simulation: NDOTS <= 0.60 mm, RMS <= 0.23 mm; PID 0.90-1.00 mm; the paper's ranking."""
    ndots = get(metrics, "NdotsController", "b", load)
    pid = get(metrics, "PidController", "b", load)["max"]
    ts = get(metrics, "TsController", "b", load)["max"]
    assert 0.36 * MM <= ndots["max"] <= 0.60 * MM
    assert ndots["rms"] <= 0.23 * MM
    assert 0.90 * MM <= pid <= 1.00 * MM
    if load == 0.0:
        assert ndots["max"] < pid < ts
        assert ts >= 3 * pid
    else:
        assert ndots["max"] <= 0.6 * pid
        assert ndots["max"] <= 0.2 * ts


@pytest.mark.parametrize("load", LOADS)
def test_condition_c_valve_lag_and_saturation(metrics, load):
    """Reference simulation: with a 30 ms pressure lag and 0..700 kPa, NDOTS <= 0.70 mm and <= 0.7 x PID."""
    ndots = get(metrics, "NdotsController", "c", load)["max"]
    pid = get(metrics, "PidController", "c", load)["max"]
    assert ndots <= 0.70 * MM
    assert ndots <= 0.7 * pid


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_command_is_valid_in_initialization_mode(fmu_dir: Path, controller: str):
    """At rest at the reference's start (all inputs 0) the command is defined already in
    initialization mode and the same after it: the PID's bias (the holding pressure), and for
    TS and NDOTS eq 18's feedforward (M g - F0) / (sum_k w_k f_k) of subsystem 2 (v_ref = 0 is
    inflation), recomputed here from the FMU's memberships and f range."""
    inst = Instance(fmu_dir, controller)
    try:
        inst.slave.enterInitializationMode()
        in_init = inst.real("p_cmd")
        if controller == "PidController":
            expected = NOMINAL_HOLDING_PRESSURE
        else:
            lo, hi = inst.real("f_lo2"), inst.real("f_hi2")
            w = [inst.real(f"w{k}") for k in (1, 2, 3)]
            blend = w[0] * lo + w[1] * (lo + hi) / 2 + w[2] * hi
            expected = (1.0 * 9.81 + 202.32) / blend
            assert blend == pytest.approx(0.007, rel=0.05), "f(0, 0) = F1 / M lies inside the range"
        assert in_init == pytest.approx(expected, rel=1e-12, abs=0.01)
        inst.slave.exitInitializationMode()
        assert inst.real("p_cmd") == in_init
    finally:
        inst.close()


def test_gains_follow_the_parameters_in_force(fmu_dir: Path, report):
    """Gains are synthesised when initialization ends, from the parameters set then: the default
    model gives the deflation gain of docs/paper-reading.md; a believed load of 2.5 kg gives other gains."""
    gains = {}
    for load in LOADS:
        inst = Instance(fmu_dir, "NdotsController")
        try:
            inst.slave.enterInitializationMode()
            inst.slave.setReal([inst.vr["load"]], [load])
            inst.slave.exitInitializationMode()
            gains[load] = (inst.real("H4_1"), inst.real("H4_2"))
            assert all(inst.real(f"decay{i}") >= 20.0 for i in range(1, 5))
            logged = [m for _, m in inst.messages if "subsystem 4: H = " in m]
            assert len(logged) == 1, inst.messages
        finally:
            inst.close()
    report("NdotsController H4 at load 0 / 2.5 kg", f"{gains[0.0]} / {gains[2.5]}")
    assert gains[0.0][0] == pytest.approx(PAPER_DEFLATION_GAIN[0], rel=0.005)
    assert gains[0.0][1] == pytest.approx(PAPER_DEFLATION_GAIN[1], rel=0.005)
    # The velocity gain grows with the mass (Rust tests: 2.5e3 at 1 kg, 8.8e3 at 3.5 kg).
    assert gains[2.5][1] > 3 * gains[0.0][1]


def test_impossible_design_is_an_error_with_the_reason(fmu_dir: Path):
    """A reference that does not move leaves no f range: fmi2ExitInitializationMode fails with
    fmi2Error and a message naming the subsystem and the range."""
    inst = Instance(fmu_dir, "TsController")
    try:
        inst.slave.enterInitializationMode()
        inst.slave.setReal([inst.vr["ref_amplitude"]], [0.0])
        with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
            inst.slave.exitInitializationMode()
        errors = [m for status, m in inst.messages if status == 3]
        assert any("f range" in m and "subsystem" in m for m in errors), inst.messages
    finally:
        inst.close()


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_restored_state_reproduces_the_commands(fmu_dir: Path, controller: str):
    """A state saved mid-run (serialized and read back) reproduces the later commands bit for bit:
    the observer's and the integral's state and the synthesised gains are all in the state."""
    inst = Instance(fmu_dir, controller)
    names = ("y_ref", "v_ref", "a_ref", "y", "v")
    inputs = [inst.vr[n] for n in names]
    outputs = [inst.vr["p_cmd"]] + ([inst.vr["d_hat"]] if "d_hat" in inst.vr else [])
    h = 1e-4

    def run(first: int, count: int) -> list[list[float]]:
        """Commands for a deterministic input sequence that leaves the reference by a few mm."""
        out = []
        for i in range(first, first + count):
            t = i * h
            y_ref = 0.0125 - 0.0125 * math.cos(math.pi * t / 2)
            v_ref = 0.0125 * math.pi / 2 * math.sin(math.pi * t / 2)
            a_ref = 0.0125 * (math.pi / 2) ** 2 * math.cos(math.pi * t / 2)
            inst.slave.setReal(inputs, [y_ref, v_ref, a_ref, y_ref - 2e-3 * math.sin(7 * t), v_ref - 1e-3])
            out.append(inst.slave.getReal(outputs))
            inst.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return out

    try:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        run(0, 300)
        blob = inst.slave.serializeFMUstate(inst.slave.getFMUstate())
        first = run(300, 300)
        inst.slave.setFMUstate(inst.slave.deSerializeFMUstate(blob))
        second = run(300, 300)
        assert first == second
        assert len({tuple(o) for o in first}) > 1, "the commands change along the run"
    finally:
        inst.close()


def test_observer_integrates_with_the_given_steps(fmu_dir: Path):
    """NDOTS against a plant stepped by forward Euler with a constant disturbance d: eqs 25-27 by
    forward Euler then give d - d_hat(n) = d prod_k (1 - c2 h_k) exactly, for whatever steps h_k
    the master takes (docs/paper-reading.md: the observer uses the actual step). The reference is held in
    deflation (v_ref < 0), so subsystem 4's a and b (eqs 23-24) describe the plant."""
    inst = Instance(fmu_dir, "NdotsController")
    K0, B0, K1, B1, F0, F1, M, g = 77548.0, 15424.0, -0.206, 0.0040, -202.32, 0.007, 1.0, 9.81
    c2, d = 30.0, 0.8
    names = ("y_ref", "v_ref", "a_ref", "y", "v")
    inputs = [inst.vr[n] for n in names]
    outputs = [inst.vr[n] for n in ("p_cmd", "d_hat")]
    try:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        x1, x2, t, tilde = 0.012, -0.003, 0.0, d
        for n in range(400):
            # Steps below 2 M / B20 = 1.3e-4 s, where the explicit plant step is stable.
            h = (1e-4, 5e-5, 2e-5, 1.2e-4)[n % 4]
            inst.slave.setReal(inputs, [0.0125, -0.01, 0.0, x1, x2])
            u, d_hat = inst.slave.getReal(outputs)
            assert d - d_hat == pytest.approx(tilde, abs=1e-9), n
            inst.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            x2_dot = -(K0 * x1 + B0 * x2) / M + F0 / M - g + (F1 - B1 * x2 - K1 * x1) / M * u + d
            x1, x2, t = x1 + h * x2, x2 + h * x2_dot, t + h
            tilde *= 1.0 - c2 * h
        assert tilde < 0.5 * d, "the estimate converged part of the way"
    finally:
        inst.close()
