"""Every packed FMU passes fmpy's validation and reads back; the public interface of PamPlant,
PamReference, PamSensor and the controllers' design parameters is as the README names it;
PamReference outputs the analytic trajectory."""

from __future__ import annotations

import math
import os
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import FMU3_DIR, MODEL_EXCHANGE, REPO, fmu_file, packed_fmus, workspace_fmus
from plant_reference import PlantParams

#: The workspace's FMU crates and whatever else the packager wrote.
IDENTIFIERS = sorted(set(workspace_fmus()) | {path.stem for path in packed_fmus()})

#: PamPlant's variables, as the README lists them: name -> (causality, type, unit or None).
PLANT_INTERFACE = {
    "p_cmd": ("input", "Real", "Pa"),
    "F_ext": ("input", "Real", "N"),
    "y": ("output", "Real", "m"),
    "v": ("output", "Real", "m/s"),
    "p": ("output", "Real", "Pa"),
    "subsystem": ("output", "Integer", None),
    "damping_rule": ("parameter", "Integer", None),
    **{name: ("parameter", "Real", None) for name in PlantParams.__dataclass_fields__},
}
REFERENCE_INTERFACE = {
    "y_ref": ("output", "Real", "m"),
    "v_ref": ("output", "Real", "m/s"),
    "a_ref": ("output", "Real", "m/s2"),
    "offset": ("parameter", "Real", "m"),
    "amplitude": ("parameter", "Real", "m"),
    "freq": ("parameter", "Real", "Hz"),
}
SENSOR_INTERFACE = {
    "y": ("input", "Real", "m"),
    "y_meas": ("output", "Real", "m"),
    "v_est": ("output", "Real", "m/s"),
    "resolution": ("parameter", "Real", "m"),
    "noise_sd": ("parameter", "Real", "m"),
    "seed": ("parameter", "Integer", None),
    "delay": ("parameter", "Real", "s"),
    "cutoff": ("parameter", "Real", "Hz"),
    "order": ("parameter", "Integer", None),
}
#: What TsController and NdotsController add for the paper's own design and the scheduling.
DESIGN_INTERFACE = {
    "gain_source": ("parameter", "Integer", None),
    "lmi_problem": ("parameter", "Integer", None),
    "schedule": ("parameter", "Integer", None),
    "p": ("input", "Real", "Pa"),
    **{f"paper_P{i}_eig": ("calculatedParameter", "Real", None) for i in range(1, 5)},
}
#: PamReference defaults: the paper's trajectory (eq 51).
REFERENCE_DEFAULTS = {"offset": 0.0125, "amplitude": 0.0125, "freq": 0.25}
#: The platforms the packager was asked for (`--platforms`; the test command exports the list it
#: packs), or None: then linux64, the packager's default, and whatever else the FMU carries.
PLATFORMS = os.environ.get("PAM_FMU_PLATFORMS")
#: File name suffix of an FMI 2.0 binary per platform folder.
BINARY_SUFFIX = {"linux64": ".so", "win64": ".dll"}


def unit_of(variable) -> str | None:
    if variable.unit is not None:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def test_every_workspace_fmu_is_packed(fmu_dir):
    """The packager writes one .fmu per FMU crate ([package.metadata.fmu] model-identifier)."""
    missing = [i for i in workspace_fmus() if not (fmu_dir / f"{i}.fmu").is_file()]
    assert not missing, f"not packed: {missing}"


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_fmpy_validation_finds_no_problem(identifier):
    problems = validate_fmu(str(fmu_file(identifier)))
    assert problems == []


def binary_platform(data: bytes) -> str | None:
    """linux64 for an x86-64 ELF shared object, win64 for an x86-64 PE DLL (the headers' machine and
    file type fields, ELF gABI and the PE format specification), None for anything else."""
    def u16(at: int) -> int:
        return int.from_bytes(data[at:at + 2], "little")

    if data[:5] == b"\x7fELF\x02" and u16(16) == 3 and u16(18) == 62:  # ELFCLASS64, ET_DYN, EM_X86_64
        return "linux64"
    if data[:2] == b"MZ":
        pe = int.from_bytes(data[0x3C:0x40], "little")
        # IMAGE_FILE_MACHINE_AMD64, IMAGE_FILE_DLL
        if data[pe:pe + 4] == b"PE\0\0" and u16(pe + 4) == 0x8664 and u16(pe + 22) & 0x2000:
            return "win64"
    return None


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_binaries_are_those_asked_for_each_built_for_its_platform(identifier):
    """binaries/<platform>/<modelIdentifier>.so|.dll for each platform asked for and nothing else,
    each an x86-64 library of its system; fmpy finds the same platforms."""
    path = fmu_file(identifier)
    with zipfile.ZipFile(path) as archive:
        binaries = {name: archive.read(name) for name in archive.namelist() if name.startswith("binaries/")}
    folders = {name.split("/")[1] for name in binaries}
    if PLATFORMS is None:
        assert "linux64" in folders
    else:
        assert folders == set(PLATFORMS.split(","))
    assert folders <= set(BINARY_SUFFIX), folders
    assert set(binaries) == {f"binaries/{f}/{identifier}{BINARY_SUFFIX[f]}" for f in folders}
    for name, data in binaries.items():
        assert binary_platform(data) == name.split("/")[1], name
    assert sorted(fmpy.supported_platforms(str(path))) == sorted(folders)


#: The ZIP rules of FMI's "FMU Distribution" (2.0 and 3.0 alike) beside the methods (0 store,
#: 8 deflate): general purpose bit 3 (sizes after the data) only on deflated entries, "version
#: needed to extract" at most 2.0, no encryption (bit 0).
DATA_DESCRIPTOR, ENCRYPTED, MAX_VERSION_NEEDED = 1 << 3, 1 << 0, 20


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_the_archive_keeps_to_the_fmi_zip_rules_with_its_binaries_stored(identifier, fmi):
    """Every entry follows the standard's ZIP rules; the binaries are stored, so that a master
    unpacking the FMU copies them rather than inflates them, and the text is deflated."""
    path = fmu_file(identifier) if fmi == "2.0" else FMU3_DIR / f"{identifier}.fmu"
    if not path.is_file():
        pytest.skip(f"{path} is not packed")
    with zipfile.ZipFile(path) as archive:
        entries = archive.infolist()
    assert entries
    for e in entries:
        binary = e.filename.startswith("binaries/")
        assert e.compress_type == (zipfile.ZIP_STORED if binary else zipfile.ZIP_DEFLATED), e.filename
        assert e.compress_type == zipfile.ZIP_DEFLATED or not e.flag_bits & DATA_DESCRIPTOR, e.filename
        assert e.extract_version <= MAX_VERSION_NEEDED, e.filename
        assert not e.flag_bits & ENCRYPTED, e.filename


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_model_description_reads_and_is_co_simulation(identifier, capsys):
    path = fmu_file(identifier)
    md = read_model_description(str(path), validate=True)
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None
    assert md.coSimulation.modelIdentifier == identifier
    # The plant and the reference are Model Exchange FMUs too; the others, sampled-data laws, are not.
    if identifier in MODEL_EXCHANGE:
        assert md.modelExchange.modelIdentifier == identifier
    else:
        assert md.modelExchange is None
    fmpy.dump(str(path))
    assert identifier in capsys.readouterr().out


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_packed_model_description_equals_the_one_in_git(identifier):
    """modelDescription/<id>.xml is the interface contract: what is packed, byte for byte."""
    with zipfile.ZipFile(fmu_file(identifier)) as archive:
        packed = archive.read("modelDescription.xml")
    assert packed == (REPO / "modelDescription" / f"{identifier}.xml").read_bytes()


@pytest.mark.parametrize("identifier, interface", [("PamPlant", PLANT_INTERFACE),
                                                   ("PamReference", REFERENCE_INTERFACE),
                                                   ("PamSensor", SENSOR_INTERFACE),
                                                   ("TsController", DESIGN_INTERFACE),
                                                   ("NdotsController", DESIGN_INTERFACE)])
def test_public_interface(identifier, interface):
    """Names, causality, type and unit of every variable the README lists (more may exist)."""
    md = read_model_description(str(fmu_file(identifier)))
    variables = {v.name: v for v in md.modelVariables}
    for name, (causality, kind, unit) in interface.items():
        assert name in variables, f"{identifier} lacks {name}"
        v = variables[name]
        assert (v.causality, v.type) == (causality, kind), name
        if unit is not None:
            assert unit_of(v) == unit, name


def test_plant_start_values_are_table_one():
    """The FMU's parameter defaults are Table I as docs/paper-reading.md reads it, as the Radau reference's are."""
    md = read_model_description(str(fmu_file("PamPlant")))
    variables = {v.name: v for v in md.modelVariables}
    for name, default in PlantParams().__dict__.items():
        assert float(variables[name].start) == default, name
    assert int(variables["damping_rule"].start) == 0
    assert float(variables["F_ext"].start) == 0.0


def test_reference_outputs_equal_the_analytic_formula(unzipped_fmu, report):
    """y_ref = offset - amplitude cos(2 pi freq t), v_ref and a_ref its derivatives, at every
    communication point, with parameters away from their defaults."""
    unzipdir = unzipped_fmu("PamReference")
    md = read_model_description(str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    variables = {v.name: v for v in md.modelVariables}
    for name, default in REFERENCE_DEFAULTS.items():
        assert float(variables[name].start) == default, name
    offset, amplitude, freq, h, n = 0.02, 0.01, 0.5, 1e-3, 4000
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="reference")
    outputs = [vr["y_ref"], vr["v_ref"], vr["a_ref"]]
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.setReal([vr["offset"], vr["amplitude"], vr["freq"]], [offset, amplitude, freq])
        slave.enterInitializationMode()
        rows = [slave.getReal(outputs)]
        slave.exitInitializationMode()
        times = [0.0]
        for k in range(n):
            slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(slave.getReal(outputs))
            times.append(k * h + h)
        slave.terminate()
    finally:
        slave.freeInstance()
    got, t = np.array(rows), np.array(times)
    w = 2.0 * math.pi * freq
    expected = np.column_stack([offset - amplitude * np.cos(w * t),
                                amplitude * w * np.sin(w * t),
                                amplitude * w * w * np.cos(w * t)])
    # Rounding only: the phase w t (up to 4 pi here) carries a few ulp, ~1e-15 rad, and the
    # master's and the FMU's time may differ by an ulp; 1e-13 of each output's scale covers both.
    scale = amplitude * np.array([1.0, w, w * w])
    error = np.max(np.abs(got - expected) / scale, axis=0)
    report("PamReference |output - formula| / scale max (y, v, a)",
           ", ".join(f"{e:.1e}" for e in error))
    assert np.all(error < 1e-13)
