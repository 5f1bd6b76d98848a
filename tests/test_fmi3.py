"""The FMI 3.0 FMUs, target/fmu3/<modelIdentifier>.fmu: fmpy reads and validates each one, runs
each alone, and the paper's closed loop through fmpy's FMU3Slave equals the FMI 2.0 loop bit for
bit (same binary, same model; the reference is the FMI 2.0 FMU of target/fmu).
"""

from __future__ import annotations

import zipfile
from xml.etree import ElementTree
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from closed_loop import CONTROLLERS
from conftest import (
    FMU3_DIR,
    MIXED_CONFIGURATION,
    MIXED_SIDES,
    MODEL_EXCHANGE,
    PACKAGER,
    REPO,
    fmu_file,
    workspace_fmus,
)

IDENTIFIERS = workspace_fmus()
#: FMI 2.0 type names and their FMI 3.0 names, for the variables both descriptions declare.
TYPES_2_TO_3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def fmu3_file(identifier: str) -> Path:
    """Path of target/fmu3/<identifier>.fmu; fails the calling test when it is not there."""
    path = FMU3_DIR / f"{identifier}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: build the FMUs with `{PACKAGER}`", pytrace=False)
    return path


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_fmpy_validation_finds_no_problem(identifier, report):
    problems = validate_fmu(str(fmu3_file(identifier)))
    assert problems == []
    report(f"FMI 3.0 {identifier}: fmpy.validation problems", str(len(problems)))


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_model_description_is_fmi3_co_simulation_with_true_flags(identifier):
    path = fmu3_file(identifier)
    md = read_model_description(str(path), validate=True, validate_model_structure=True)
    assert md.fmiVersion == "3.0"
    assert md.scheduledExecution is None
    assert md.coSimulation.modelIdentifier == identifier
    # The plant and the reference are Model Exchange FMUs too; the others, sampled-data laws, are not.
    if identifier in MODEL_EXCHANGE:
        assert md.modelExchange.modelIdentifier == identifier
    else:
        assert md.modelExchange is None
    with zipfile.ZipFile(path) as archive:
        assert f"binaries/x86_64-linux/{identifier}.so" in archive.namelist()
        xml = archive.read("modelDescription.xml")
    assert xml == (REPO / "modelDescription" / "fmi3" / f"{identifier}.xml").read_bytes()
    # What the binary does, by the standard's attribute names: any step size, FMU states got, set
    # and serialized, Event Mode (for outputs that depend on inputs); nothing else.
    flags = ElementTree.fromstring(xml).find("CoSimulation").attrib
    true = {"canHandleVariableCommunicationStepSize", "canGetAndSetFMUState", "canSerializeFMUState", "hasEventMode"}
    assert {name for name, value in flags.items() if value == "true"} == true
    assert flags["maxOutputDerivativeOrder"] == "0"


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_variables_are_those_of_the_fmi2_description(identifier):
    """Same names, value references, causalities, units and starts; FMI 3.0 types; plus `time`."""
    md2 = read_model_description(str(fmu_file(identifier)))
    md3 = read_model_description(str(fmu3_file(identifier)))
    by_name = {v.name: v for v in md3.modelVariables}
    (time,) = [v for v in md3.modelVariables if v.causality == "independent"]
    assert time.name == "time" and time.type == "Float64" and time.unit == "s"
    assert len(md3.modelVariables) == len(md2.modelVariables) + 1
    for v2 in md2.modelVariables:
        v3 = by_name[v2.name]
        assert v3.type == TYPES_2_TO_3[v2.type], v2.name
        assert (v3.valueReference, v3.causality, v3.variability, v3.initial, v3.unit, v3.start) == (
            v2.valueReference, v2.causality, v2.variability, v2.initial, v2.unit, v2.start
        ), v2.name
    outputs2 = {u.variable.name: sorted(d.name for d in u.dependencies or []) for u in md2.outputs}
    outputs3 = {u.variable.name: sorted(d.name for d in u.dependencies or []) for u in md3.outputs}
    assert outputs3 == outputs2


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_simulate_fmu_runs_each_alone_as_the_fmi2_fmu_does(identifier):
    """fmpy.simulate_fmu on the FMI 3.0 FMU gives the FMI 2.0 FMU's result, bit for bit."""
    results = [
        fmpy.simulate_fmu(str(path), stop_time=0.5, step_size=1e-3, output_interval=1e-3)
        for path in (fmu_file(identifier), fmu3_file(identifier))
    ]
    names = results[0].dtype.names
    assert names == results[1].dtype.names
    for name in names:
        assert np.all(np.isfinite(results[1][name].astype(float))), name
        assert np.array_equal(results[0][name], results[1][name]), name


@pytest.fixture(scope="session")
def loop_differences(study, report) -> dict:
    """Per (controller, condition): how the study's FMI 3.0 run differs from its FMI 2.0 run."""
    for identifier in ("PamPlant", "PamReference", *CONTROLLERS):
        fmu_file(identifier)
        fmu3_file(identifier)
    results = {(config[0], config[1]): d for (label, config), d in study.differences.items() if label == "fmi3"}
    for (controller, condition), d in results.items():
        report(f"FMI 3.0 vs FMI 2.0 closed loop {condition}, {controller}", f"max |difference| {d.worst:g} over {d.samples} samples")
    return results


@pytest.mark.parametrize("condition", ("a", "b", "c"))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fmu3slave_closed_loop_equals_the_fmi2_loop_bit_for_bit(loop_differences, controller, condition):
    """20 s at h = 1e-4 s, load 0: every signal of every sample equal (difference 0)."""
    d = loop_differences[(controller, condition)]
    assert d.samples == 200_001
    assert d.worst == 0.0
    assert d.same_bits, "a signal differs in its bits (a signed zero)"


@pytest.mark.parametrize("fmi3_side", MIXED_SIDES)
def test_a_mixed_loop_equals_both(study, report, fmi3_side):
    """FMI 3.0 plant and reference with an FMI 2.0 controller, and the other way round: the FMI
    2.0 loop, bit for bit (conftest's study runs them)."""
    for identifier in ("PamPlant", "PamReference", MIXED_CONFIGURATION[0]):
        fmu_file(identifier)
        fmu3_file(identifier)
    d = study.differences[f"mixed {fmi3_side}", MIXED_CONFIGURATION]
    what = "plant and reference" if fmi3_side == "plant" else "NDOTS"
    condition = MIXED_CONFIGURATION[1]
    report(f"mixed loop (FMI 3.0 {what}, the rest FMI 2.0), condition {condition}", f"max |difference| {d.worst:g}")
    assert d.samples == 200_001
    assert d.worst == 0.0
    assert d.same_bits
