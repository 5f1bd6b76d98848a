//! pamsim on the FMI 3.0 FMUs (`target/fmu3`) against pamsim on the FMI 2.0 FMUs
//! (`target/fmu`), bit for bit (`f64::to_bits`, no tolerance): the loops of `pamsim compare`
//! (PID, TS and NDOTS; conditions a, b and c; loads 0 and 2.5 kg; 20 s at 1e-4 s) and the same
//! loops with the versions mixed (FMI 3.0 plant and reference with an FMI 2.0 controller, and
//! the other way round). Both archives carry the same binary, which exports both APIs, and the
//! master exchanges the same values in the same order with either version, so the reference is
//! the FMI 2.0 run itself and any difference is a bug of the import. `pamsim compare --fmi 3`
//! prints the same table as `--fmi 2`, and `pamsim info` names the version.

#![forbid(unsafe_code)]

mod common;

use std::path::{Path, PathBuf};

use fmi_cosim::loader::Fmu;
use fmi_cosim::master::System;
use fmi_cosim::record::MemoryRecorder;
use fmi_cosim::scenario::Scenario;
use pamsim::compare::{self, CONTROLLERS, Condition, FMU_FILES, LOADS};

use common::{fmu_dir, fmu3_dir, pamsim};

/// Signals compared at every communication point.
const SIGNALS: [&str; 7] = [
    "reference.y_ref",
    "reference.v_ref",
    "plant.y",
    "plant.v",
    "plant.p",
    "plant.p_cmd",
    "controller.p_cmd",
];

/// Which version each component of a loop is taken from.
#[derive(Debug, Clone, Copy)]
struct Mix {
    reference: u8,
    plant: u8,
    controller: u8,
}

fn dir(version: u8) -> PathBuf {
    if version == 3 {
        fmu3_dir()
    } else {
        fmu_dir().to_path_buf()
    }
}

/// Every FMU of both versions, loaded once.
fn load_all() -> Vec<(PathBuf, Fmu)> {
    [2, 3]
        .into_iter()
        .flat_map(|v| FMU_FILES.iter().map(move |f| dir(v).join(f)))
        .map(|path| {
            let fmu = Fmu::load(&path).unwrap_or_else(|e| panic!("{e}"));
            (path, fmu)
        })
        .collect()
}

/// The loop of `pamsim compare` for `condition`, `load` and `controller_file`, with each
/// component from the version `mix` says, recording [`SIGNALS`] at every point.
fn loop_scenario(
    fmus: &[(PathBuf, Fmu)],
    condition: Condition,
    load: f64,
    controller_file: &str,
    mix: Mix,
) -> Scenario {
    let find = |path: PathBuf| &fmus.iter().find(|(p, _)| *p == path).unwrap().1;
    let plant = find(dir(mix.plant).join("PamPlant.fmu"));
    let controller = find(dir(mix.controller).join(controller_file));
    let mut s = compare::scenario(
        &dir(2),
        controller_file,
        condition.plant_parameters(plant, load).unwrap(),
        condition.controller_parameters(controller, load),
    );
    for c in &mut s.components {
        let version = match c.name.as_str() {
            "reference" => mix.reference,
            "plant" => mix.plant,
            _ => mix.controller,
        };
        c.fmu = dir(version).join(c.fmu.file_name().unwrap());
    }
    s.record = SIGNALS.iter().map(|s| (*s).to_owned()).collect();
    s.record_every = 1;
    s
}

/// The recorded columns of one run and its metric.
fn run(fmus: &[(PathBuf, Fmu)], scenario: &Scenario) -> (Vec<Vec<f64>>, f64, f64) {
    let system = System::build(scenario, Path::new("<fmi3 test>"), fmus).unwrap();
    let mut rec = MemoryRecorder::with_rows(usize::try_from(system.recorded_rows()).unwrap());
    let summary = system.run(&mut rec).unwrap_or_else(|e| panic!("{e}"));
    let columns = SIGNALS
        .iter()
        .map(|s| rec.column(s).unwrap().to_vec())
        .collect();
    let m = &summary.metrics[0];
    (columns, m.max, m.rms)
}

/// The largest |a - b| over all columns, and whether every value is equal bit for bit.
fn difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, bool) {
    let mut max = 0.0f64;
    let mut same = true;
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.len(), y.len());
        for (u, v) in x.iter().zip(y) {
            max = max.max((u - v).abs());
            same &= u.to_bits() == v.to_bits();
        }
    }
    (max, same)
}

#[test]
fn fmi3_and_mixed_loops_equal_the_fmi2_loops_bit_for_bit() {
    let fmus = load_all();
    let mixes = [
        (
            "FMI 3.0",
            Mix {
                reference: 3,
                plant: 3,
                controller: 3,
            },
        ),
        (
            "FMI 3.0 plant, FMI 2.0 controller",
            Mix {
                reference: 3,
                plant: 3,
                controller: 2,
            },
        ),
        (
            "FMI 2.0 plant, FMI 3.0 controller",
            Mix {
                reference: 2,
                plant: 2,
                controller: 3,
            },
        ),
    ];
    let fmi2 = Mix {
        reference: 2,
        plant: 2,
        controller: 2,
    };
    let mut loops = 0;
    // Conditions a-c: the three components whose version this test mixes (d adds a fourth, the
    // sensor, which this helper's scenario does not carry).
    for condition in Condition::PLANT {
        for load in LOADS {
            for (name, file) in CONTROLLERS {
                let reference = run(&fmus, &loop_scenario(&fmus, condition, load, file, fmi2));
                for (what, mix) in mixes {
                    let other = run(&fmus, &loop_scenario(&fmus, condition, load, file, mix));
                    let (max, same) = difference(&reference.0, &other.0);
                    assert!(
                        same && max == 0.0,
                        "{name}, condition {}, {load} kg, {what}: max difference {max:e}",
                        condition.letter()
                    );
                    assert_eq!(reference.1.to_bits(), other.1.to_bits());
                    assert_eq!(reference.2.to_bits(), other.2.to_bits());
                    loops += 1;
                }
            }
        }
    }
    assert_eq!(
        loops,
        Condition::PLANT.len() * LOADS.len() * CONTROLLERS.len() * mixes.len()
    );
    println!("{loops} loops: max difference 0, every value equal bit for bit");
}

#[test]
fn compare_with_fmi_3_prints_the_table_of_fmi_2() {
    let _ = fmu_dir();
    let table = |fmi: &str| {
        let out = pamsim(&["compare", "--fmi", fmi, "--no-figures", "--jobs", "2"]);
        assert_eq!(out.code, 0, "stderr: {}", out.stderr);
        // The last line gives the elapsed time.
        let lines: Vec<&str> = out.stdout.lines().collect();
        lines[..lines.len() - 1].join("\n")
    };
    let (two, three) = (table("2"), table("3"));
    assert!(two.contains("NDOTS"), "{two}");
    assert_eq!(two, three);
    let out = pamsim(&["compare", "--fmi", "4", "--no-figures"]);
    assert_eq!(out.code, 2, "{}", out.stderr);
}

#[test]
fn info_names_the_fmi_version_and_the_instantiation_token() {
    let md =
        std::fs::read_to_string(common::workspace().join("modelDescription/fmi3/PamPlant.xml"))
            .unwrap();
    let token = md
        .split("instantiationToken=\"")
        .nth(1)
        .and_then(|rest| rest.split('"').next())
        .unwrap();
    let out = pamsim(&["info".as_ref(), fmu3_dir().join("PamPlant.fmu").as_os_str()]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(
        out.stdout.contains("FMI version       3.0"),
        "{}",
        out.stdout
    );
    assert!(
        out.stdout.contains(&format!("instantiation token {token}")),
        "{}",
        out.stdout
    );
    assert!(out.stdout.contains("hasEventMode"), "{}", out.stdout);
    let out = pamsim(&["info".as_ref(), fmu_dir().join("PamPlant.fmu").as_os_str()]);
    assert!(
        out.stdout.contains("FMI version       2.0"),
        "{}",
        out.stdout
    );
}

#[test]
fn an_ssp_of_fmi3_components_runs_like_its_scenario_and_like_fmi2() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::workspace().join("examples/paper.toml")).unwrap();
    let with = |folder: &Path| {
        text.replace("../target/fmu", &folder.display().to_string())
            .replace("stop = 20.0", "stop = 2.0")
    };
    let csv = |name: &str, source: &Path| {
        let out_path = dir.path().join(name);
        let out = pamsim(&[
            "run".as_ref(),
            source.as_os_str(),
            "--out".as_ref(),
            out_path.as_os_str(),
        ]);
        assert_eq!(out.code, 0, "{}", out.stderr);
        std::fs::read(out_path).unwrap()
    };
    let toml3 = dir.path().join("fmi3.toml");
    std::fs::write(&toml3, with(&fmu3_dir())).unwrap();
    assert!(
        std::fs::read_to_string(&toml3)
            .unwrap()
            .contains("stop = 2.0")
    );
    let toml2 = dir.path().join("fmi2.toml");
    std::fs::write(&toml2, with(fmu_dir())).unwrap();
    let ssp = dir.path().join("fmi3.ssp");
    let out = pamsim(&[
        "ssp".as_ref(),
        toml3.as_os_str(),
        "--out".as_ref(),
        ssp.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let from_ssp = csv("ssp.csv", &ssp);
    let from_toml = csv("toml3.csv", &toml3);
    assert!(
        from_ssp == from_toml,
        "the SSP of FMI 3.0 FMUs runs as its scenario"
    );
    assert!(
        from_toml == csv("toml2.csv", &toml2),
        "the FMI 3.0 run writes the FMI 2.0 run's CSV"
    );
}
