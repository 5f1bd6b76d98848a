"""Shared fixtures of the fmpy suite: where the packed FMUs are, and a report of measured figures.

The FMUs are the packager's output, target/fmu/<modelIdentifier>.fmu. A test that needs one fails
(it does not skip) when it is missing, and says how to build it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from ctypes import byref
from pathlib import Path

import pytest
from fmpy import extract

import closed_loop
import numpy as np
import plant_reference
from fmpy.fmi1 import printLogMessage
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

REPO = Path(__file__).resolve().parent.parent
FMU_DIR = REPO / "target" / "fmu"
FMU3_DIR = REPO / "target" / "fmu3"
PACKAGER = "cargo run --release -p fmu-pack"

_MEASUREMENTS = pytest.StashKey[list[tuple[str, str]]]()


#: The FMUs that also offer Model Exchange (the README's list); every other one, a sampled-data law
#: or a sampled device, is co-simulation only.
MODEL_EXCHANGE = ("PamPlant", "PamReference")


# fmpy formats every FMI 2.0 log message in one native proxy per process (fmpy/logging), which
# forwards to the logger of the last callbacks it was added to. simulate_fmu(logger=...) adds it to
# callbacks of its own that are freed when the call returns, so a later message from any FMU on
# fmpy's default callbacks would jump into freed memory: the segmentation fault that a long pytest
# process met inside fmi2ExitInitializationMode of an NdotsController refusing its c2, the first
# message logged after test_me's logged simulate_fmu. These live as long as the process.
_PRINTER = fmi2CallbackLoggerTYPE(printLogMessage)
_PRINTER_CALLBACKS = fmi2CallbackFunctions()


def restore_fmpy_logger() -> None:
    """Points fmpy's log proxy at fmpy's own printer again, kept alive for the whole process; call
    it after every simulate_fmu(..., logger=...)."""
    _PRINTER_CALLBACKS.logger = _PRINTER  # the proxy replaces it by itself on each call
    addLoggerProxy(byref(_PRINTER_CALLBACKS))


@pytest.fixture(autouse=True)
def _fmpy_logger_kept_alive():
    """After every test, fmpy's log proxy points at a printer that outlives the test."""
    yield
    restore_fmpy_logger()


def workspace_fmus() -> list[str]:
    """Model identifiers of the FMU crates: [package.metadata.fmu] in fmu/*/Cargo.toml."""
    identifiers = []
    for manifest in sorted((REPO / "fmu").glob("*/Cargo.toml")):
        package = tomllib.loads(manifest.read_text())["package"]
        identifier = package.get("metadata", {}).get("fmu", {}).get("model-identifier")
        if identifier:
            identifiers.append(identifier)
    return identifiers


def packed_fmus() -> list[Path]:
    """The .fmu files the packager wrote (empty before it ran)."""
    return sorted(FMU_DIR.glob("*.fmu"))


def fmu_file(identifier: str) -> Path:
    """Path of target/fmu/<identifier>.fmu; fails the calling test when it is not there."""
    path = FMU_DIR / f"{identifier}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: build the FMUs with `{PACKAGER}` "
                    f"(tests/run.sh does it)", pytrace=False)
    return path


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    """target/fmu, holding at least one packed FMU."""
    if not packed_fmus():
        pytest.fail(f"no .fmu in {FMU_DIR}: build the FMUs with `{PACKAGER}` "
                    f"(tests/run.sh does it)", pytrace=False)
    return FMU_DIR


@pytest.fixture(scope="session")
def fmu_path(fmu_dir: Path) -> Callable[[str], Path]:
    """fmu_path("PamPlant") is the packed PamPlant.fmu (the test fails if it is missing)."""
    return fmu_file


@pytest.fixture(scope="session")
def unzipped_fmu(fmu_path: Callable[[str], Path],
                 tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """unzipped_fmu("PamPlant") is a directory with the FMU extracted, once per session.

    Instances made with fmpy's FMU2Slave from one such directory share one loaded library, as
    they would in any master; each instance must still keep its own state.
    """
    cache: dict[str, Path] = {}

    def get(identifier: str) -> Path:
        if identifier not in cache:
            target = tmp_path_factory.mktemp(identifier)
            cache[identifier] = Path(extract(str(fmu_path(identifier)), unzipdir=str(target)))
        return cache[identifier]

    return get


def fmi3_compared(configs: list[closed_loop.Configuration]) -> list[closed_loop.Configuration]:
    """The configurations of the study that the FMI 3.0 FMUs run too: each controller in each
    condition at load 0."""
    return [c for c in configs if c[2] == 0.0 and all(name == "load" for name, _ in c[3])]


#: The configuration that the mixed folders run: NDOTS in condition b at load 0.
MIXED_CONFIGURATION: closed_loop.Configuration = ("NdotsController", "b", 0.0, ())
#: The mixed folders, by which side is FMI 3.0: the plant and the reference, or the controller.
MIXED_SIDES = ("plant", "controller")


@pytest.fixture(scope="session")
def study(fmu_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> closed_loop.Study:
    """The paper's study through fmpy, every loop once per session, two at a time (the machine has
    two cores): every configuration through the FMI 2.0 FMUs of target/fmu, as the reference of
    the others; the configurations of fmi3_compared through the FMI 3.0 FMUs of target/fmu3
    (label "fmi3"); and MIXED_CONFIGURATION through folders mixing both standards (labels
    "mixed plant", "mixed controller": which side is FMI 3.0). The runs through FMI 3.0 FMUs are
    left out when those are not all packed (the FMI 3.0 tests then fail on the missing file)."""
    configs = closed_loop.study_configurations()
    identifiers = ("PamPlant", "PamReference", *closed_loop.CONTROLLERS)
    others = {}
    if all((FMU3_DIR / f"{i}.fmu").is_file() for i in identifiers):
        others["fmi3"] = (FMU3_DIR, fmi3_compared(configs))
        for side in MIXED_SIDES:
            folder = tmp_path_factory.mktemp(f"mixed_{side}")
            for identifier in ("PamPlant", "PamReference", MIXED_CONFIGURATION[0]):
                fmi3 = (identifier == MIXED_CONFIGURATION[0]) == (side == "controller")
                source = (FMU3_DIR if fmi3 else fmu_dir) / f"{identifier}.fmu"
                (folder / f"{identifier}.fmu").write_bytes(source.read_bytes())
            others[f"mixed {side}"] = (folder, [MIXED_CONFIGURATION])
    return closed_loop.run_study(fmu_dir, configs, others)


def aggressive_input(h: float, duration: float) -> np.ndarray:
    """plant_reference's aggressive input sampled at the communication points k h, k = 0 .. N - 1,
    N = duration / h."""
    return plant_reference.aggressive_profile(np.arange(round(duration / h)) * h)


class RadauReferences:
    """Radau references of PamPlant (plant_reference.simulate) under the aggressive input held over
    each step, each solved once per session, two at a time in a pool of processes. ``prefetch``
    starts the solves a test will need, ``get`` waits for one (starting it if need be). A case is
    its parameters, step and duration, and an external force at the communication points."""

    def __init__(self, pool: ProcessPoolExecutor):
        self._pool = pool
        self._solves: dict[tuple, Future] = {}

    def prefetch(self, params: plant_reference.PlantParams, h: float, duration: float,
                 f_ext: np.ndarray | None = None) -> Future:
        key = (params, h, duration, None if f_ext is None else tuple(f_ext))
        if key not in self._solves:
            self._solves[key] = self._pool.submit(plant_reference.simulate, params,
                                                  aggressive_input(h, duration), h, f_ext)
        return self._solves[key]

    def get(self, params: plant_reference.PlantParams, h: float, duration: float,
            f_ext: np.ndarray | None = None) -> plant_reference.Trajectory:
        return self.prefetch(params, h, duration, f_ext).result()


@pytest.fixture(scope="session")
def radau_references() -> Iterator[RadauReferences]:
    """The session's Radau references (RadauReferences), shared by every module that compares
    with one, so a case two modules check is solved once."""
    with ProcessPoolExecutor(max_workers=2) as pool:
        yield RadauReferences(pool)


@pytest.fixture(scope="session")
def report(pytestconfig: pytest.Config) -> Callable[[str, str], None]:
    """report(what, figure) records a measured figure; all are printed at the end of the run."""
    measurements = pytestconfig.stash.setdefault(_MEASUREMENTS, [])

    def record(what: str, figure: str) -> None:
        measurements.append((what, figure))

    return record


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter,
                            config: pytest.Config) -> None:
    """Prints the figures the tests measured, so every run shows them (no -s needed)."""
    measurements = config.stash.get(_MEASUREMENTS, [])
    if not measurements:
        return
    terminalreporter.section("measured figures")
    width = max(len(what) for what, _ in measurements)
    for what, figure in measurements:
        terminalreporter.write_line(f"{what:<{width}}  {figure}")
