"""PamPlant against an independent scipy Radau solve of the plant of docs/paper-reading.md .

The first tests check the Radau reference itself against closed-form solutions; the rest drive the
packed PamPlant.fmu with fmpy, holding p_cmd over each communication step (DESIGN.md's order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

import plant_reference as ref
from conftest import aggressive_input
from plant_reference import PlantParams, Trajectory

#: Duration of the aggressive profile runs [s]: two periods of its slow component, with reversals.
DURATION = 2.0
#: Bound on |y_fmu - y_radau| without and with the 30 ms pressure lag [m]: the exact step reaches ~5e-9 m against
#: Radau at rtol 1e-11 (docs/paper-reading.md, "Plant"); the bound leaves a factor 4.
Y_BOUND = 2e-8
Y_BOUND_LAG = 1e-8
#: The holding pressures are to be reproduced to 0.01 Pa, the precision they are printed with.
P_HOLD_BOUND = 0.01
#: Agreement of the Radau reference with closed-form solutions [m]: rtol 1e-11 of a 5 cm motion,
#: with room for the error the steps accumulate.
ANALYTIC_BOUND = 1e-12

#: The plant's cases, the paper's two masses at the paper's step and a step ten times longer: (name, parameters, communication step). M = m0 + load = 1 or 3.5 kg.
CASES = [
    ("M=1 kg, h=1e-4", PlantParams(), 1e-4),
    ("M=3.5 kg, h=1e-4", PlantParams(load=2.5), 1e-4),
    ("M=1 kg, h=1e-3", PlantParams(), 1e-3),
    ("M=3.5 kg, h=1e-3", PlantParams(load=2.5), 1e-3),
]
LAG_CASES = [
    ("M=1 kg, tau_p=0.03, h=1e-4", PlantParams(tau_p=0.03), 1e-4),
    ("M=1 kg, tau_p=0.03, h=1e-3", PlantParams(tau_p=0.03), 1e-3),
]
#: The ends of the step range the plant must handle, 1e-5 to 1e-2 s (docs/paper-reading.md), with the run's
#: duration: at 1e-5 s the first 0.1 s, which holds two velocity reversals, keeps the solve short.
STEP_LIMIT_CASES = [
    ("M=1 kg, h=1e-2", PlantParams(), 1e-2, DURATION),
    ("M=1 kg, h=1e-5, first 0.1 s", PlantParams(), 1e-5, 0.1),
]

#: Every optional effect at once: lag, saturation at both ends (the profile spans 10..350 kPa) and
#: an external force F_ext = 20 N sin(6 pi t); 1 s keeps the solve short.
EFFECTS_CASE = ("M=1 kg, tau_p=0.02, p in [20, 300] kPa, F_ext, h=1e-3",
                PlantParams(tau_p=0.02, p_min=20e3, p_max=300e3), 1e-3, 1.0)


def external_force(h: float, duration: float) -> np.ndarray:
    """F_ext of EFFECTS_CASE at the communication points [N]."""
    return 20.0 * np.sin(6.0 * np.pi * np.arange(round(duration / h)) * h)


def profile(h: float, duration: float = DURATION) -> np.ndarray:
    """The aggressive input sampled at the communication points k h, k = 0 .. N - 1."""
    return aggressive_input(h, duration)


def parameter_values(params: PlantParams) -> dict[str, float]:
    """The PamPlant start values that make the FMU the plant of params (those not at default)."""
    default = PlantParams()
    return {name: getattr(params, name) for name in default.__dataclass_fields__
            if getattr(params, name) != getattr(default, name)}


@pytest.fixture(scope="session")
def radau(radau_references) -> dict[str, Trajectory]:
    """Radau reference trajectories of every case (the slow part), solved in parallel."""
    cases = [(*case, DURATION, None) for case in CASES + LAG_CASES]
    cases += [(*case, None) for case in STEP_LIMIT_CASES]
    name, params, h, duration = EFFECTS_CASE
    cases.append((name, params, h, duration, external_force(h, duration)))
    solves = {name: radau_references.prefetch(params, h, duration, f_ext)
              for name, params, h, duration, f_ext in cases}
    return {name: solve.result() for name, solve in solves.items()}


# --- the reference against closed-form solutions ------------------------------------------------


@dataclass(frozen=True)
class Overdamped:
    """Closed form of m y'' + b y' + k (y - y_eq) = 0 from (y0, v0), for b^2 > 4 m k:
    y = y_eq + c_slow e^{s_slow t} + c_fast e^{s_fast t}."""

    m: float
    b: float
    k: float
    y_eq: float
    y0: float
    v0: float

    @property
    def s_fast(self) -> float:
        return (-self.b - math.sqrt(self.b * self.b - 4.0 * self.m * self.k)) / (2.0 * self.m)

    @property
    def s_slow(self) -> float:
        # s_slow s_fast = k/m: free of the cancellation in -b + sqrt(...)
        return self.k / (self.m * self.s_fast)

    @property
    def c_slow(self) -> float:
        return (self.v0 - self.s_fast * (self.y0 - self.y_eq)) / (self.s_slow - self.s_fast)

    @property
    def c_fast(self) -> float:
        return self.y0 - self.y_eq - self.c_slow

    def y(self, t: float) -> float:
        return (self.y_eq + self.c_slow * math.exp(self.s_slow * t)
                + self.c_fast * math.exp(self.s_fast * t))

    def v(self, t: float) -> float:
        return (self.s_slow * self.c_slow * math.exp(self.s_slow * t)
                + self.s_fast * self.c_fast * math.exp(self.s_fast * t))

    def reversal_time(self) -> float:
        """The t > 0 with v(t) = 0: e^{(s_slow - s_fast) t} = -s_fast c_fast / (s_slow c_slow)."""
        ratio = -(self.s_fast * self.c_fast) / (self.s_slow * self.c_slow)
        return math.log(ratio) / (self.s_slow - self.s_fast)


def on_low_branch(params: PlantParams, p: float, inflation: bool, y0: float, v0: float
                  ) -> Overdamped:
    """The plant at a constant pressure p < p0 on one damping branch, from (y0, v0)."""
    b0, b1 = params.damping(inflation)
    k = params.K20 + params.K21 * p
    y_eq = (params.F0 + params.F1 * p - params.M * params.g) / k
    return Overdamped(params.M, b0 + b1 * p, k, y_eq, y0, v0)


def test_reference_matches_constant_pressure_step():
    """From rest at y = 0, a constant 150 kPa lifts the overdamped plant monotonically (v > 0)."""
    params, p, h, n = PlantParams(), 150e3, 0.01, 100
    exact = on_low_branch(params, p, True, 0.0, 0.0)
    traj = ref.simulate(params, np.full(n, p), h)
    assert traj.events == 0
    assert np.max(np.abs(traj.y - np.array([exact.y(t) for t in traj.t]))) < ANALYTIC_BOUND


def test_reference_matches_closed_form_velocity_reversal():
    """150 kPa for 0.3 s, then 60 kPa: the velocity reverses at a closed-form time, after which the
    deflation damping applies. The reference must find that time and switch there."""
    params, h, n = PlantParams(), 0.01, 100
    p_up, p_down, t_switch = 150e3, 60e3, 0.3
    rising = on_low_branch(params, p_up, True, 0.0, 0.0)
    braking = on_low_branch(params, p_down, True, rising.y(t_switch), rising.v(t_switch))
    t_rev = braking.reversal_time()
    falling = on_low_branch(params, p_down, False, braking.y(t_rev), 0.0)

    def exact(t: float) -> float:
        if t <= t_switch:
            return rising.y(t)
        if t <= t_switch + t_rev:
            return braking.y(t - t_switch)
        return falling.y(t - t_switch - t_rev)

    u = np.where(np.arange(n) * h < t_switch - h / 2, p_up, p_down)
    traj = ref.simulate(params, u, h)
    assert 0.0 < t_rev < 0.05
    assert traj.events == 1
    assert np.max(np.abs(traj.y - np.array([exact(t) for t in traj.t]))) < ANALYTIC_BOUND


def test_reference_pressure_lag_is_exponential():
    """With tau_p the pressure is p_cmd + (p_k - p_cmd) e^{-t/tau_p} over each held step."""
    params, h = PlantParams(tau_p=0.03), 1e-3
    u = profile(h)[:200]
    traj = ref.simulate(params, u, h)
    expected = u + (traj.p[:-1] - u) * math.exp(-h / params.tau_p)
    # rtol 1e-11 of ~2e5 Pa, with margin for the steps inside the interval.
    assert np.max(np.abs(traj.p[1:] - expected)) < 1e-5


def test_holding_pressure_formula_gives_the_paper_reading_values():
    """docs/paper-reading.md's p_hold(y) = (K20 y - F0 + M g) / (F1 - K21 y), values printed to 0.01 Pa."""
    assert ref.holding_pressure(PlantParams(), 0.0) == pytest.approx(30304.29, abs=0.005)
    assert ref.holding_pressure(PlantParams(), 0.025) == pytest.approx(177023.05, abs=0.005)


# --- the FMU driven by fmpy ---------------------------------------------------------------------


class Plant:
    """One PamPlant instance in an FMU2Slave loop: p_cmd set at t, held over [t, t + h)."""

    def __init__(self, unzipdir: Path, name: str, values: dict[str, float]):
        md = read_model_description(str(unzipdir))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate()
        self.values = values
        self.outputs = [self.vr["y"], self.vr["v"], self.vr["p"]]

    def initialize(self, p_cmd0: float, f_ext0: float = 0.0) -> np.ndarray:
        """Setup, start values, Initialization Mode; the outputs (y, v, p) at t = 0."""
        self.slave.setupExperiment(startTime=0.0)
        self.slave.setReal([self.vr[n] for n in self.values], list(self.values.values()))
        self.slave.enterInitializationMode()
        self.slave.setReal([self.vr["p_cmd"], self.vr["F_ext"]], [p_cmd0, f_ext0])
        self.slave.exitInitializationMode()
        return np.array(self.slave.getReal(self.outputs))

    def run(self, u: np.ndarray, h: float, k0: int = 0,
            f_ext: np.ndarray | None = None) -> np.ndarray:
        """Outputs (y, v, p) after each step k0 .. k0 + len(u) - 1, communication points k h."""
        out = np.empty((len(u), 3))
        inputs = [self.vr["p_cmd"], self.vr["F_ext"]]
        f_ext = np.zeros(len(u)) if f_ext is None else f_ext
        for i, value in enumerate(u):
            self.slave.setReal(inputs, [float(value), float(f_ext[i])])
            self.slave.doStep(currentCommunicationPoint=(k0 + i) * h, communicationStepSize=h)
            out[i] = self.slave.getReal(self.outputs)
        return out

    def free(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


def run_plant(unzipdir: Path, params: PlantParams, u: np.ndarray, h: float,
              name: str = "plant", f_ext: np.ndarray | None = None) -> np.ndarray:
    """(y, v, p) at t_0 .. t_N from a fresh instance."""
    plant = Plant(unzipdir, name, parameter_values(params))
    try:
        start = plant.initialize(float(u[0]), 0.0 if f_ext is None else float(f_ext[0]))
        return np.vstack([start, plant.run(u, h, f_ext=f_ext)])
    finally:
        plant.free()


def simulate_plant(path: Path, params: PlantParams, u: np.ndarray, h: float) -> np.ndarray:
    """fmpy's simulate_fmu with p_cmd (and F_ext = 0) as input signals sampled at k h."""
    t = np.arange(len(u) + 1) * h
    signal = np.zeros(len(t), dtype=[("time", np.float64), ("p_cmd", np.float64),
                                     ("F_ext", np.float64)])
    signal["time"] = t
    signal["p_cmd"] = np.append(u, u[-1])
    return simulate_fmu(str(path), start_time=0.0, stop_time=t[-1], output_interval=h,
                        input=signal, output=["y", "v", "p"],
                        start_values=parameter_values(params), fmi_type="CoSimulation")


@pytest.mark.parametrize("name, params, h", CASES, ids=[c[0] for c in CASES])
def test_plant_matches_radau(name, params, h, radau, fmu_path, report):
    """simulate_fmu with p_cmd as an input signal, sampled at the communication points."""
    result = simulate_plant(fmu_path("PamPlant"), params, profile(h), h)
    expected = radau[name]
    assert np.array_equal(result["time"], expected.t)
    error = np.max(np.abs(result["y"] - expected.y))
    report(f"PamPlant |y - y_radau| max, {name}", f"{error:.3e} m (bound {Y_BOUND:.0e})")
    assert error < Y_BOUND


@pytest.mark.parametrize("name, params, h", LAG_CASES, ids=[c[0] for c in LAG_CASES])
def test_plant_with_pressure_lag_matches_radau(name, params, h, radau, unzipped_fmu, report):
    """The 30 ms valve lag, in an FMU2Slave loop; the pressure follows the exact exponential."""
    out = run_plant(unzipped_fmu("PamPlant"), params, profile(h), h)
    expected = radau[name]
    error = np.max(np.abs(out[:, 0] - expected.y))
    p_error = np.max(np.abs(out[:, 2] - expected.p))
    report(f"PamPlant |y - y_radau| max, {name}", f"{error:.3e} m (bound {Y_BOUND_LAG:.0e})")
    report(f"PamPlant |p - p_radau| max, {name}", f"{p_error:.3e} Pa")
    assert error < Y_BOUND_LAG
    # The lag is linear and integrated exactly by both; the bound is rtol 1e-11 of 3.5e5 Pa, x10.
    assert p_error < 5e-5


@pytest.mark.parametrize("name, params, h, duration", STEP_LIMIT_CASES,
                         ids=[c[0] for c in STEP_LIMIT_CASES])
def test_plant_matches_radau_at_the_step_limits(name, params, h, duration, radau, unzipped_fmu,
                                                report):
    out = run_plant(unzipped_fmu("PamPlant"), params, profile(h, duration), h)
    expected = radau[name]
    assert expected.events > 0
    error = np.max(np.abs(out[:, 0] - expected.y))
    report(f"PamPlant |y - y_radau| max, {name}", f"{error:.3e} m (bound {Y_BOUND:.0e})")
    assert error < Y_BOUND


def test_plant_with_every_optional_effect_matches_radau(radau, unzipped_fmu, report):
    name, params, h, duration = EFFECTS_CASE
    u = profile(h, duration)
    assert u.min() < params.p_min and u.max() > params.p_max
    out = run_plant(unzipped_fmu("PamPlant"), params, u, h,
                    f_ext=external_force(h, duration))
    expected = radau[name]
    error = np.max(np.abs(out[:, 0] - expected.y))
    report(f"PamPlant |y - y_radau| max, {name}", f"{error:.3e} m (bound {Y_BOUND_LAG:.0e})")
    assert error < Y_BOUND_LAG


def test_simulate_fmu_equals_slave_loop(unzipped_fmu, fmu_path, report):
    """Two masters with the same co-simulation order give the same trajectory. fmpy's steps are
    (k+1) h - k h, which differ from h by rounding (an ulp of t), so the two agree to rounding:
    a master that applied p_cmd one step late would differ by ~1e-6 m."""
    h, params = 1e-3, PlantParams(load=2.5)
    u = profile(h)
    result = simulate_plant(fmu_path("PamPlant"), params, u, h)
    out = run_plant(unzipped_fmu("PamPlant"), params, u, h)
    difference = np.max(np.abs(result["y"] - out[:, 0]))
    report("PamPlant |y_simulate_fmu - y_FMU2Slave| max, M=3.5 kg, h=1e-3", f"{difference:.1e} m")
    assert difference < 1e-14


@pytest.mark.parametrize("y_start, expected", [(0.0, 30304.29), (0.025, 177023.05)])
def test_holding_pressure_in_initialization_mode(y_start, expected, unzipped_fmu, report):
    """With tau_p > 0 the plant starts at rest at y_start with the holding pressure, and its
    outputs already show it in Initialization Mode (M = 1 kg)."""
    plant = Plant(unzipped_fmu("PamPlant"), "hold", {"y_start": y_start, "tau_p": 0.03})
    try:
        plant.slave.setupExperiment(startTime=0.0)
        plant.slave.setReal([plant.vr["y_start"], plant.vr["tau_p"]], [y_start, 0.03])
        plant.slave.enterInitializationMode()
        y, v, p = plant.slave.getReal(plant.outputs)
        plant.slave.exitInitializationMode()
        y_after, v_after, p_after = plant.slave.getReal(plant.outputs)
    finally:
        plant.free()
    formula = ref.holding_pressure(PlantParams(y_start=y_start), y_start)
    report(f"PamPlant holding pressure at y = {y_start * 1e3:g} mm", f"{p:.4f} Pa "
           f"(formula {formula:.4f}, paper reading {expected})")
    assert abs(p - formula) < P_HOLD_BOUND
    assert abs(p - expected) < P_HOLD_BOUND
    assert (y, v) == (y_start, 0.0)
    assert (y_after, v_after, p_after) == (y, v, p)


def test_two_instances_are_independent(unzipped_fmu):
    """Two instances (loads 0 and 2.5 kg, one lagged) stepped in alternation in one process equal
    each run alone, bit for bit: no state is shared."""
    unzipdir, h = unzipped_fmu("PamPlant"), 1e-3
    u = profile(h)[:1000]
    params_a, params_b = PlantParams(), PlantParams(load=2.5, tau_p=0.02)
    alone_a = run_plant(unzipdir, params_a, u, h, "alone_a")
    alone_b = run_plant(unzipdir, params_b, u, h, "alone_b")
    a = Plant(unzipdir, "a", parameter_values(params_a))
    b = Plant(unzipdir, "b", parameter_values(params_b))
    try:
        rows_a, rows_b = [a.initialize(u[0])], [b.initialize(u[0])]
        for k, value in enumerate(u):
            rows_a.append(a.run(np.array([value]), h, k)[0])
            rows_b.append(b.run(np.array([value]), h, k)[0])
    finally:
        a.free()
        b.free()
    assert np.array_equal(np.array(rows_a), alone_a)
    assert np.array_equal(np.array(rows_b), alone_b)
    assert np.max(np.abs(alone_a[:, 0] - alone_b[:, 0])) > 1e-3


def test_reset_then_same_run_gives_same_result(unzipped_fmu):
    """fmi2Reset returns the instance to its instantiated state: the second run is identical."""
    h, params = 1e-3, PlantParams(load=2.5, tau_p=0.03)
    u = profile(h)[:800]
    plant = Plant(unzipped_fmu("PamPlant"), "reset", parameter_values(params))
    try:
        first = np.vstack([plant.initialize(u[0]), plant.run(u, h)])
        plant.slave.reset()
        second = np.vstack([plant.initialize(u[0]), plant.run(u, h)])
    finally:
        plant.free()
    assert np.array_equal(first, second)


def test_fmu_state_round_trips_reproduce_trajectory(unzipped_fmu):
    """A state taken at t = 1 s, restored with fmi2SetFMUstate, or serialized and deserialized into
    this instance or into a fresh one with default parameters, reproduces the trajectory after it
    exactly: the state holds everything, parameters included."""
    unzipdir, h = unzipped_fmu("PamPlant"), 1e-3
    params = PlantParams(load=2.5, tau_p=0.03)
    u = profile(h)
    half = len(u) // 2
    plant = Plant(unzipdir, "original", parameter_values(params))
    other = Plant(unzipdir, "restored", {})
    try:
        plant.initialize(u[0])
        plant.run(u[:half], h)
        state = plant.slave.getFMUstate()
        blob = plant.slave.serializeFMUstate(state)
        original = plant.run(u[half:], h, half)
        plant.slave.setFMUstate(state)
        restored = plant.run(u[half:], h, half)
        plant.slave.freeFMUstate(state)
        state = plant.slave.deSerializeFMUstate(blob)
        plant.slave.setFMUstate(state)
        deserialized = plant.run(u[half:], h, half)
        plant.slave.freeFMUstate(state)
        other.initialize(u[0])
        state = other.slave.deSerializeFMUstate(blob)
        other.slave.setFMUstate(state)
        other.slave.freeFMUstate(state)
        elsewhere = other.run(u[half:], h, half)
    finally:
        plant.free()
        other.free()
    assert np.array_equal(restored, original)
    assert np.array_equal(deserialized, original)
    assert np.array_equal(elsewhere, original)
