"""PamPlant and PamReference as Model Exchange FMUs (target/fmu and target/fmu3), integrated by
fmpy's simulate_fmu with its CVode solver.

fmpy hands an input signal to a Model Exchange FMU only where its root function runs and after each
step, so inside a CVode step the FMU would see the input of the last such call: a hold at the
solver's own step points, which no reference can reproduce. The plant tests therefore pass the
input as a function of time: the FMU instance given to simulate_fmu sets p_cmd = u(t) at every
fmi2SetTime / fmi3SetTime, which fmpy calls before every evaluation, and the Radau reference
(plant_reference.simulate_continuous) integrates the same u(t), restarting at every velocity
reversal and p0 crossing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from fmpy.validation import validate_fmu

import plant_reference as ref
from conftest import REPO, fmu_file, restore_fmpy_logger
from plant_reference import PlantParams, Trajectory
from test_fmi3 import fmu3_file
from test_plant import DURATION, parameter_values

#: CVode's relative tolerance; fmpy sets each absolute tolerance to it times the state's nominal.
RTOL = 1e-10
#: Bound on |y_fmu - y_radau| [m]: the required agreement. CVode at rtol 1e-10 with the nominals
#: 0.01 m, 0.1 m/s and 1e5 Pa reaches ~3e-10 m; Radau's own error is ~1e-13 m.
Y_BOUND = 1e-7
#: Samples compared, every H seconds (CVode's output interval).
H = 1e-2
CASES = [
    ("M=1 kg", PlantParams()),
    ("M=3.5 kg", PlantParams(load=2.5)),
    ("M=1 kg, tau_p=0.03", PlantParams(tau_p=0.03)),
    ("M=3.5 kg, tau_p=0.03", PlantParams(load=2.5, tau_p=0.03)),
]
VERSIONS = ("2.0", "3.0")


def aggressive(t: float) -> float:
    """The aggressive profile of the plant tests as a function of time [Pa]."""
    return float(ref.aggressive_profile(np.asarray(t)))


def plant_path(version: str) -> Path:
    return fmu_file("PamPlant") if version == "2.0" else fmu3_file("PamPlant")


@pytest.fixture(scope="session")
def radau_me() -> dict[str, Trajectory]:
    """The Radau reference of every case under the continuous input, solved once, in parallel."""
    with ProcessPoolExecutor(max_workers=2) as pool:
        futures = {name: pool.submit(ref.simulate_continuous, params, aggressive, H,
                                     round(DURATION / H))
                   for name, params in CASES}
        return {name: future.result() for name, future in futures.items()}


def driven_instance(path: Path, inputs: Callable[[float], dict[str, float]]):
    """A Model Exchange instance of fmpy's own class for the FMU's version whose setTime also sets
    the inputs to their values at that time, and a list that counts its fmi*EnterEventMode calls."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmi3 = md.fmiVersion.startswith("3.")
    base = FMU3Model if fmi3 else FMU2Model
    events: list[int] = []

    def set_time(self, time):
        base.setTime(self, time)
        values = inputs(time)
        refs = [vr[name] for name in values]
        (self.setFloat64 if fmi3 else self.setReal)(refs, list(values.values()))

    def enter_event_mode(self):
        events.append(1)
        return base.enterEventMode(self)

    # fmpy loads the fmi2 or fmi3 functions by the class name's prefix.
    cls = type(("FMU3" if fmi3 else "FMU2") + "DrivenModel", (base,),
               {"setTime": set_time, "enterEventMode": enter_event_mode})
    fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)),
              modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    fmu.instantiate()
    return fmu, events


def simulate_me(path: Path, params: PlantParams):
    """fmpy's Model Exchange run of the plant over the profile: the result and the events."""
    fmu, events = driven_instance(path, lambda t: {"p_cmd": aggressive(t)})
    try:
        result = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                              relative_tolerance=RTOL, stop_time=DURATION, output_interval=H,
                              fmu_instance=fmu, record_events=False, output=["y", "v", "p"],
                              start_values={**parameter_values(params), "p_cmd": aggressive(0.0)})
    finally:
        fmu.freeInstance()
    return result, events


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name, params", CASES, ids=[c[0] for c in CASES])
def test_cvode_matches_radau_and_stops_at_every_switch(version, name, params, radau_me, report):
    """CVode at rtol 1e-10 within 1e-7 m of Radau; one event per switch of the reference solution
    (velocity reversals and p0 crossings), none more."""
    result, events = simulate_me(plant_path(version), params)
    reference = radau_me[name]
    assert np.allclose(result["time"], reference.t, rtol=0.0, atol=1e-12)
    error = float(np.max(np.abs(result["y"] - reference.y)))
    report(f"PamPlant ME FMI {version} {name}: max |y - y_Radau|, events (reference switches)",
           f"{error:.1e} m, {len(events)} ({reference.events})")
    assert error < Y_BOUND
    assert len(events) == reference.events


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("identifier", ["PamPlant", "PamReference"])
def test_model_exchange_descriptions_validate(version, identifier):
    path = fmu_file(identifier) if version == "2.0" else fmu3_file(identifier)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path), validate=True)
    assert md.modelExchange.modelIdentifier == identifier
    states, indicators = (3, 3) if identifier == "PamPlant" else (0, 0)
    assert (md.numberOfContinuousStates, md.numberOfEventIndicators) == (states, indicators)
    if identifier == "PamPlant":
        by_state = {d.variable.derivative.name: d.variable.name for d in md.derivatives}
        assert by_state == {"y": "v", "v": "a", "p_lag": "p_lag_rate"}


@pytest.mark.parametrize("version", VERSIONS)
def test_reference_outputs_equal_the_analytic_formula(version, report):
    """PamReference in Model Exchange: y_ref, v_ref and a_ref at every output time are
    offset - amplitude cos(2 pi freq t) and its derivatives, parameters away from their defaults."""
    path = fmu_file("PamReference") if version == "2.0" else fmu3_file("PamReference")
    offset, amplitude, freq = 0.02, 0.01, 0.5
    result = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=4.0, output_interval=1e-3,
                          record_events=False, output=["y_ref", "v_ref", "a_ref"],
                          start_values={"offset": offset, "amplitude": amplitude, "freq": freq})
    t = result["time"]
    w = 2.0 * math.pi * freq
    expected = np.column_stack([offset - amplitude * np.cos(w * t), amplitude * w * np.sin(w * t),
                                amplitude * w * w * np.cos(w * t)])
    got = np.column_stack([result["y_ref"], result["v_ref"], result["a_ref"]])
    # Rounding only, as in co-simulation: 1e-13 of each output's scale.
    scale = amplitude * np.array([1.0, w, w * w])
    error = np.max(np.abs(got - expected) / scale, axis=0)
    report(f"PamReference ME FMI {version} |output - formula| / scale max (y, v, a)",
           ", ".join(f"{e:.1e}" for e in error))
    assert len(t) == 4001
    assert np.all(error < 1e-13)


@pytest.mark.parametrize("version", VERSIONS)
def test_pressure_rate_rule_without_lag_is_refused_in_model_exchange(version):
    """damping_rule = 1 needs dp/dt, the input's derivative when tau_p = 0: refused, with a message,
    when initialization ends; with a lag it runs."""
    messages: list[str] = []
    path = plant_path(version)
    with pytest.raises(Exception):
        simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=0.1,
                     start_values={"damping_rule": 1}, debug_logging=True,
                     logger=lambda *args: messages.append(str(args[-1])))
    restore_fmpy_logger()  # the logger above died with the call
    if version == "2.0":  # fmpy hands FMI 3.0 messages to its own printer, not to `logger`
        assert any("needs tau_p > 0" in m for m in messages), messages
    result = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=0.1,
                          start_values={"damping_rule": 1, "tau_p": 0.03})
    assert np.all(np.isfinite(result["y"]))


def test_kept_descriptions_declare_model_exchange_only_for_plant_and_reference():
    for folder in ("modelDescription", "modelDescription/fmi3"):
        for xml in sorted((REPO / folder).glob("*.xml")):
            has = "<ModelExchange " in xml.read_text()
            assert has == (xml.stem in ("PamPlant", "PamReference")), xml
