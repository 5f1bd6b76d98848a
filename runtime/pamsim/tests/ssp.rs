//! SSP 1.0: what `pamsim ssp` writes runs as the scenario it came from, bit for bit; SSP files
//! pamsim did not write (an OMSimulator export, a hand-written nested system with `.ssv` and
//! `.ssm` files) run as the flat TOML scenario they describe, bit for bit. References: the CSV
//! of `pamsim run` on the TOML scenario, and the loops of `pamsim compare`.

#![forbid(unsafe_code)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fmi_cosim::loader::Fmu;
use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::NoRecorder;
use fmi_cosim::scenario::{Scenario, Value};
use fmi_cosim::ssp;
use pamsim::compare::{self, Condition};

use common::{fmu_dir, pamsim, workspace};

/// FMUs of the paper's NDOTS loop.
const LOOP_FMUS: [&str; 3] = ["PamReference.fmu", "NdotsController.fmu", "PamPlant.fmu"];

/// Runs `pamsim run ARGS --out DIR/NAME.csv`, which must succeed, and returns the CSV text and
/// stderr.
fn run_csv(dir: &Path, name: &str, args: &[&str]) -> (String, String) {
    let csv = dir.join(format!("{name}.csv"));
    let mut all: Vec<&str> = vec!["run"];
    all.extend_from_slice(args);
    let csv_arg = csv.to_str().unwrap().to_owned();
    all.extend_from_slice(&["--out", &csv_arg]);
    let out = pamsim(&all);
    assert_eq!(out.code, 0, "pamsim {all:?}: {}", out.stderr);
    (std::fs::read_to_string(&csv).unwrap(), out.stderr)
}

/// A folder holding the hand-written SSP files under `tests/ssp/NAME` and the loop's FMUs in
/// `resources/`.
fn assemble(dir: &Path, name: &str) -> PathBuf {
    let folder = dir.join(name);
    copy_tree(&workspace().join("tests/ssp").join(name), &folder);
    std::fs::create_dir_all(folder.join("resources")).unwrap();
    for fmu in LOOP_FMUS {
        std::fs::copy(fmu_dir().join(fmu), folder.join("resources").join(fmu)).unwrap();
    }
    folder
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &to.join(entry.file_name()));
        } else {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// Zips the folder `from` into the archive `to`.
fn zip_folder(from: &Path, to: &Path) {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let name = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                out.push((name, std::fs::read(&path).unwrap()));
            }
        }
    }
    let mut entries = Vec::new();
    walk(from, from, &mut entries);
    let refs: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    common::write_zip(to, &refs);
}

/// Unpacks an archive into a new folder.
fn unzip(archive: &Path, to: &Path) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(archive).unwrap()).unwrap();
    zip.extract(to).unwrap();
}

/// The NDOTS loop as a TOML scenario with the given instance names, plant parameters, stop
/// time and no record list (every output).
fn loop_toml(dir: &Path, names: [&str; 3], plant: &str, controller: &str, stop: f64) -> PathBuf {
    let [r, c, p] = names;
    let fmu = |f: &str| fmu_dir().join(f).display().to_string();
    let wire = |from: &str, to: &str| format!("[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n");
    let mut text = format!(
        "stop = {stop:?}\nstep = 1e-4\n\n[[component]]\nname = \"{r}\"\nfmu = \"{}\"\n\n\
         [[component]]\nname = \"{c}\"\nfmu = \"{}\"\nparameters = {{ {controller} }}\n\n\
         [[component]]\nname = \"{p}\"\nfmu = \"{}\"\nparameters = {{ {plant} }}\n\n",
        fmu(LOOP_FMUS[0]),
        fmu(LOOP_FMUS[1]),
        fmu(LOOP_FMUS[2])
    );
    for (from, to) in [
        (format!("{r}.y_ref"), format!("{c}.y_ref")),
        (format!("{r}.v_ref"), format!("{c}.v_ref")),
        (format!("{r}.a_ref"), format!("{c}.a_ref")),
        (format!("{p}.y"), format!("{c}.y")),
        (format!("{p}.v"), format!("{c}.v")),
        (format!("{c}.p_cmd"), format!("{p}.p_cmd")),
    ] {
        text.push_str(&wire(&from, &to));
    }
    let path = dir.join("expected.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_written_ssp_runs_as_its_scenario_bit_for_bit_archived_or_unpacked() {
    fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let scenario = workspace().join("examples/paper.toml");
    let archive = dir.path().join("paper.ssp");
    let again = dir.path().join("again.ssp");
    for out in [&archive, &again] {
        let written = pamsim(&[
            "ssp".as_ref(),
            scenario.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(written.code, 0, "{}", written.stderr);
    }
    assert!(
        std::fs::read(&archive).unwrap() == std::fs::read(&again).unwrap(),
        "the same scenario gives the same archive"
    );
    let (expected, _) = run_csv(dir.path(), "toml", &[scenario.to_str().unwrap()]);
    let (from_archive, _) = run_csv(dir.path(), "archive", &[archive.to_str().unwrap()]);
    let unpacked = dir.path().join("unpacked");
    unzip(&archive, &unpacked);
    let (from_folder, _) = run_csv(dir.path(), "folder", &[unpacked.to_str().unwrap()]);
    let lone_ssd = unpacked.join("SystemStructure.ssd");
    let (from_ssd, _) = run_csv(dir.path(), "ssd", &[lone_ssd.to_str().unwrap()]);
    assert!(
        expected.lines().count() > 20_000,
        "20 s recorded every 10th step"
    );
    assert!(
        from_archive == expected,
        "the archive runs as the TOML scenario"
    );
    assert!(
        from_folder == expected,
        "the unpacked folder runs as the TOML scenario"
    );
    assert!(
        from_ssd == expected,
        "the lone SSD runs as the TOML scenario"
    );
}

#[test]
fn each_condition_variant_runs_the_loop_of_pamsim_compare() {
    let fmus_dir = fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("paper.ssp");
    let scenario = workspace().join("examples/paper.toml");
    let written = pamsim(&[
        "ssp".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        archive.as_os_str(),
        "--conditions".as_ref(),
    ]);
    assert_eq!(written.code, 0, "{}", written.stderr);
    let plant = Fmu::load(fmus_dir.join("PamPlant.fmu")).unwrap();
    let controller = Fmu::load(fmus_dir.join("NdotsController.fmu")).unwrap();
    let mut variants = 0;
    for condition in Condition::PLANT {
        for load in compare::LOADS {
            let variant = PathBuf::from(format!(
                "{}#condition_{}_{load}kg.ssd",
                archive.display(),
                condition.letter()
            ));
            let opened = ssp::open(&variant, ssp::Options::default()).unwrap();
            let from_ssp = System::build(&opened.scenario, &variant, opened.fmus.as_slice())
                .unwrap()
                .run(&mut NoRecorder)
                .unwrap();
            let reference = compare::scenario(
                fmus_dir,
                "NdotsController.fmu",
                condition.plant_parameters(&plant, load).unwrap(),
                condition.controller_parameters(&controller, load),
            );
            let fmus = load_fmus(&reference).unwrap();
            let expected = System::build(&reference, Path::new("compare"), fmus.as_slice())
                .unwrap()
                .run(&mut NoRecorder)
                .unwrap();
            let (a, b) = (&from_ssp.metrics[0], &expected.metrics[0]);
            assert_eq!(
                (a.max, a.rms, a.samples),
                (b.max, b.rms, b.samples),
                "{}",
                variant.display()
            );
            variants += 1;
        }
    }
    assert_eq!(variants, 6);
}

#[test]
fn the_omsimulator_export_runs_with_a_step_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let folder = assemble(dir.path(), "omsimulator-ndots-loop");
    let archive = dir.path().join("oms.ssp");
    zip_folder(&folder, &archive);
    // Its DefaultExperiment has no step and OMSimulator keeps its own elsewhere.
    let no_step = pamsim(&["run".as_ref(), archive.as_os_str()]);
    assert_eq!(no_step.code, 2, "{}", no_step.stderr);
    assert_eq!(
        no_step.stderr.trim(),
        format!(
            "error: {}: SystemStructure.ssd: no communication step (no <oms:FixedStepMaster stepSize> \
             annotation): give --step",
            archive.display()
        )
    );
    let toml = loop_toml(
        dir.path(),
        ["reference", "controller", "plant"],
        "load = 2.5, K10 = 20521.75",
        "",
        1.0,
    );
    let (expected, _) = run_csv(dir.path(), "toml", &[toml.to_str().unwrap()]);
    let (from_archive, _) = run_csv(
        dir.path(),
        "archive",
        &[archive.to_str().unwrap(), "--step", "1e-4"],
    );
    let (from_folder, _) = run_csv(
        dir.path(),
        "folder",
        &[folder.to_str().unwrap(), "--step", "1e-4"],
    );
    assert_eq!(
        expected.lines().count(),
        10_002,
        "1 s at 1e-4 s: header and 10 001 points"
    );
    assert!(
        from_archive == expected,
        "the OMSimulator export runs as the TOML scenario"
    );
    assert!(from_folder == expected);
}

#[test]
fn a_nested_system_with_ssv_ssm_and_system_connectors_flattens_to_its_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let folder = assemble(dir.path(), "nested");
    let opened = ssp::open(&folder, ssp::Options::default()).unwrap();
    let s: &Scenario = &opened.scenario;
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["reference", "rig_controller", "rig_plant"]);
    // Root bindings win over the subsystem's and the component's, a later binding over an
    // earlier one; the mapping renames and transforms (2500 g x 0.001 -> 2.5 kg, 7 -> 1).
    let plant: BTreeMap<String, Value> = [
        ("load", Value::Float(2500.0 * 0.001)),
        ("K10", Value::Float(20521.75)),
        ("B10", Value::Float(1777.9)),
        ("B11", Value::Float(0.07705)),
        ("damping_rule", Value::Integer(1)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect();
    assert_eq!(s.components[2].parameters, plant);
    assert_eq!(
        s.components[1].parameters,
        BTreeMap::from([("load".to_owned(), Value::Float(2.5))])
    );
    let wires: Vec<(&str, &str)> = s
        .connections
        .iter()
        .map(|c| (c.from.as_str(), c.to.as_str()))
        .collect();
    assert_eq!(
        wires,
        [
            ("reference.y_ref", "rig_controller.y_ref"),
            ("reference.v_ref", "rig_controller.v_ref"),
            ("reference.a_ref", "rig_controller.a_ref"),
            ("rig_plant.y", "rig_controller.y"),
            ("rig_plant.v", "rig_controller.v"),
            ("rig_controller.p_cmd", "rig_plant.p_cmd"),
        ]
    );
    assert_eq!((s.start, s.stop, s.step), (0.0, 1.0, 1e-4));

    let toml = loop_toml(
        dir.path(),
        ["reference", "rig_controller", "rig_plant"],
        "load = 2.5, K10 = 20521.75, B10 = 1777.9, B11 = 0.07705, damping_rule = 1",
        "load = 2.5",
        1.0,
    );
    let (expected, _) = run_csv(dir.path(), "toml", &[toml.to_str().unwrap()]);
    let archive = dir.path().join("nested.ssp");
    zip_folder(&folder, &archive);
    let (from_ssp, stderr) = run_csv(dir.path(), "ssp", &[archive.to_str().unwrap()]);
    assert!(
        from_ssp == expected,
        "the nested system runs as its flat scenario"
    );
    assert!(
        stderr.contains(
            "resources/rig.ssv: parameter \"rig.plant.unknown_thing\" matches no variable"
        ),
        "an unmatched parameter is ignored with a warning: {stderr}"
    );
}
