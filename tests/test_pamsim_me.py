"""pamsim's Model Exchange path on PamPlant against the scipy Radau reference (plant_reference.py).

pamsim integrates PamPlant as Model Exchange (``interface = "me"``) fed by ``Profile``, a small C
co-simulation FMU (runtime/cosim/tests/data/profile.c) whose output is the aggressive profile
u = 30 kPa + 150 kPa (1 - cos pi t) + 20 kPa sin(14 pi t) at each communication point. The master
holds it over each step, exactly as ``plant_reference.simulate`` holds p_cmd[k] over
[k h, (k+1) h): the two solve the same problem. Reference: Radau at rtol 1e-11 (its own error is
~1e-13 m). Bound: 1e-7 m, with pamsim at rtol 1e-10 and atol 1e-12 x the nominals (y: 0.01 m), so
the integrator's local error is ~1e-12 m per step and its global error over 2 s far below the
bound. The number of state events pamsim located equals the number of switches (velocity
reversals and, with a lag, p0 crossings) the reference located.
"""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import plant_reference as ref
from conftest import REPO

PAMSIM = REPO / "target" / "release" / "pamsim"
PROFILE = REPO / "runtime" / "cosim" / "tests" / "data"
#: Duration of each run [s] and communication step [s].
DURATION, STEP = 2.0, 1e-3
#: Bound on max |y - y_Radau| [m] (module docstring).
BOUND = 1e-7


@pytest.fixture(scope="module")
def profile_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Profile.fmu compiled from profile.c."""
    folder = tmp_path_factory.mktemp("profile")
    library = folder / "Profile.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-Wall", "-Werror", "-o", str(library),
                    str(PROFILE / "profile.c"), "-lm"], check=True)
    fmu = folder / "Profile.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(PROFILE / "profile.xml", "modelDescription.xml")
        z.write(library, "binaries/linux64/Profile.so")
    return fmu


def run_me(folder: Path, profile: Path, plant: Path, load: float, tau_p: float) -> tuple[np.ndarray, int, str]:
    """pamsim with PamPlant as Model Exchange under the profile: (rows t, y; state events; stdout)."""
    scenario = folder / f"me_{load}_{tau_p}.toml"
    scenario.write_text(f"""
stop = {DURATION}
step = {STEP}
record = ["plant.y"]

[[component]]
name = "profile"
fmu = "{profile}"
parameters = {{ a0 = 30e3, a1 = 150e3, w1 = {np.pi!r}, a2 = 20e3, w2 = {14.0 * np.pi!r} }}

[[component]]
name = "plant"
fmu = "{plant}"
interface = "me"
rtol = 1e-10
atol = 1e-12
parameters = {{ load = {load}, tau_p = {tau_p} }}

[[connection]]
from = "profile.u"
to = "plant.p_cmd"
""")
    csv = folder / f"me_{load}_{tau_p}.csv"
    done = subprocess.run([str(PAMSIM), "--log", "error", "run", str(scenario), "--out", str(csv)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    events = re.search(r"plant \(Model Exchange\): (\d+) state events", done.stdout)
    assert events, done.stdout
    return rows, int(events.group(1)), done.stdout


#: The cases: (load [kg], tau_p [s]).
CASES = [(load, tau_p) for load in (0.0, 2.5) for tau_p in (0.0, 0.03)]


def case_params(load: float, tau_p: float) -> ref.PlantParams:
    return ref.PlantParams(load=load, tau_p=tau_p)


@pytest.fixture(scope="module")
def references(radau_references):
    """The session's Radau references, with every case of this module started at once."""
    for load, tau_p in CASES:
        radau_references.prefetch(case_params(load, tau_p), STEP, DURATION)
    return radau_references


@pytest.mark.parametrize(("load", "tau_p"), CASES)
def test_pamsim_model_exchange_matches_radau(profile_fmu: Path, fmu_path, tmp_path: Path, references,
                                             report, load: float, tau_p: float) -> None:
    if not PAMSIM.is_file():
        pytest.fail(f"{PAMSIM} is missing: cargo build --release -p pamsim", pytrace=False)
    rows, events, _ = run_me(tmp_path, profile_fmu, fmu_path("PamPlant"), load, tau_p)
    n = round(DURATION / STEP)
    reference = references.get(case_params(load, tau_p), STEP, DURATION)
    assert len(rows) == n + 1
    np.testing.assert_array_equal(rows[:, 0], reference.t)
    error = float(np.max(np.abs(rows[:, 1] - reference.y)))
    mass = 1.0 + load
    report(f"pamsim ME PamPlant vs Radau, M = {mass} kg, tau_p = {tau_p} s",
           f"max |y - y_Radau| {error:.1e} m (bound {BOUND:.0e}), {events} events = {reference.events} switches")
    assert error <= BOUND
    assert events == reference.events
