//! The project's FMUs through pamsim: the default scenario runs, and the trajectory equals the
//! fmpy closed loop of the test suite (`tests/closed_loop.py`, `run_closed_loop`) within
//! 1e-12 m for every controller. The FMUs are packed once per test binary with the packager;
//! the Python side needs the suite's venv (`bash tests/setup.sh`).

#![forbid(unsafe_code)]

mod common;

use std::path::{Path, PathBuf};

use common::{fmu_dir, pamsim, read_csv, run_python, workspace};

/// Equality bound between the two masters [m]: both give the same FMUs the same values in the
/// same order, so only rounding in the last bits of a position of about 1e-2 m may differ.
const SAME_TRAJECTORY: f64 = 1e-12;

/// The paper scenario of `examples/` with another controller, plant parameters and recording
/// of every step.
fn scenario(dir: &Path, controller: &str, plant: &str) -> PathBuf {
    let text = std::fs::read_to_string(workspace().join("examples/paper.toml")).unwrap();
    let fmus = fmu_dir().display().to_string();
    let text = text
        .replace("../target/fmu", &fmus)
        .replace("NdotsController.fmu", controller)
        .replace(
            "parameters = { load = 0.0 }",
            &format!("parameters = {{ {plant} }}"),
        )
        .replace("record_every = 10", "record_every = 1")
        .replace(
            r#"record = ["reference.y_ref", "plant.y", "plant.v", "plant.p", "controller.p_cmd"]"#,
            r#"record = ["plant.y", "controller.p_cmd"]"#,
        );
    let path = dir.join("loop.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn read_f64(path: &Path) -> Vec<f64> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// `y` and `p_cmd` of the fmpy loop for the controller file and plant parameters (a Python
/// dict literal).
fn fmpy_loop(dir: &Path, controller: &str, plant: &str) -> (Vec<f64>, Vec<f64>) {
    let (y, p) = (dir.join("y.bin"), dir.join("p_cmd.bin"));
    let script = format!(
        "import sys\n\
         sys.path.insert(0, {tests:?})\n\
         from closed_loop import run_closed_loop\n\
         r = run_closed_loop({ctrl:?}, plant_params={plant}, t_end=20.0, h=1e-4)\n\
         r['y'].astype('<f8').tofile({y:?})\n\
         r['p_cmd'].astype('<f8').tofile({p:?})\n",
        tests = workspace().join("tests").display().to_string(),
        ctrl = fmu_dir().join(controller).display().to_string(),
        y = y.display().to_string(),
        p = p.display().to_string(),
    );
    run_python(&script);
    (read_f64(&y), read_f64(&p))
}

/// Runs both masters and compares the trajectories point by point.
fn same_as_fmpy(controller: &str, plant_toml: &str, plant_py: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), controller, plant_toml);
    let csv = dir.path().join("pamsim.csv");
    let out = pamsim(&[
        "run".as_ref(),
        s.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, ["time", "plant.y", "controller.p_cmd"]);
    let (y, p_cmd) = fmpy_loop(dir.path(), controller, plant_py);
    assert_eq!(rows.len(), 200_001);
    assert_eq!(y.len(), rows.len());
    let dy = rows
        .iter()
        .zip(&y)
        .map(|(r, y)| (r[1] - y).abs())
        .fold(0.0, f64::max);
    let dp = rows
        .iter()
        .zip(&p_cmd)
        .map(|(r, p)| (r[2] - p).abs())
        .fold(0.0, f64::max);
    println!(
        "{controller} {plant_toml}: max |y_pamsim - y_fmpy| = {dy:e} m, max |p_cmd difference| = {dp:e} Pa"
    );
    assert!(dy <= SAME_TRAJECTORY, "{controller}: y differs by {dy:e} m");
    let y_max = rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        y_max > 0.02,
        "{controller}: the loop tracks the 25 mm stroke (max y = {y_max})"
    );
}

#[test]
fn pid_equals_the_fmpy_loop() {
    same_as_fmpy("PidController.fmu", "load = 0.0", "{'load': 0.0}");
}

#[test]
fn ts_equals_the_fmpy_loop() {
    same_as_fmpy("TsController.fmu", "load = 0.0", "{'load': 0.0}");
}

#[test]
fn ndots_equals_the_fmpy_loop() {
    same_as_fmpy("NdotsController.fmu", "load = 0.0", "{'load': 0.0}");
}

#[test]
fn ndots_with_load_lag_and_saturation_equals_the_fmpy_loop() {
    same_as_fmpy(
        "NdotsController.fmu",
        "load = 2.5, tau_p = 0.03, p_min = 0.0, p_max = 700e3",
        "{'load': 2.5, 'tau_p': 0.03, 'p_min': 0.0, 'p_max': 700e3}",
    );
}

#[test]
fn the_default_scenario_runs_and_matches_the_example_file() {
    let example = std::fs::read_to_string(workspace().join("examples/paper.toml")).unwrap();
    assert_eq!(
        example,
        pamsim::compare::BUILT_IN.replace("fmu = \"", "fmu = \"../target/fmu/"),
        "examples/paper.toml is the built-in scenario with paths from examples/"
    );
    let out = pamsim(&["run".as_ref(), "--fmu-dir".as_ref(), fmu_dir().as_os_str()]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(
        out.stdout
            .starts_with("<built-in scenario>: 200000 steps of 0.0001 s"),
        "{}",
        out.stdout
    );
    assert!(
        out.stdout
            .contains("exchange order: reference, plant, controller"),
        "{}",
        out.stdout
    );
    let max_line = out
        .stdout
        .lines()
        .find(|l| l.contains("tracking error: max |error| = "))
        .unwrap();
    let max: f64 = max_line
        .split("max |error| = ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    // NDOTS in condition a (plant = model): 0.50 mm, a quarter above the 0.403 mm measured (the
    // README's table), so a worse controller fails and rounding does not.
    assert!(max <= 0.50e-3, "NDOTS tracking error {max} m");
}

#[test]
fn every_example_scenario_fits_the_packed_fmus() {
    let fmus = fmu_dir();
    let mut checked = 0;
    for entry in std::fs::read_dir(workspace().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            // Sweep files name the scenario they vary; `pamsim sweep`'s tests check them.
            if text
                .parse::<toml::Table>()
                .unwrap()
                .contains_key("scenario")
            {
                continue;
            }
            let text = text.replace("../target/fmu", &fmus.display().to_string());
            let scenario = fmi_cosim::scenario::Scenario::parse(&text, &path, fmus).unwrap();
            let loaded = fmi_cosim::master::load_fmus(&scenario).unwrap();
            let system = fmi_cosim::master::System::build(&scenario, &path, loaded.as_slice());
            assert!(
                system.is_ok(),
                "{}: {}",
                path.display(),
                system.err().map(|e| e.to_string()).unwrap_or_default()
            );
            checked += 1;
        }
    }
    assert!(checked >= 3, "examples/ holds the scenario files");
}

#[test]
fn compare_prints_the_table_and_draws_the_figures() {
    let out_dir = tempfile::tempdir().unwrap();
    let out = pamsim(&[
        "compare".as_ref(),
        "--fmu-dir".as_ref(),
        fmu_dir().as_os_str(),
        "--out-dir".as_ref(),
        out_dir.path().as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let sections = pamsim::compare::SECTIONS;
    let loops: usize = sections
        .iter()
        .map(|s| s.conditions.len() * s.columns.len() * 2)
        .sum();
    assert!(
        out.stderr
            .contains(&format!("{loops}/{loops} closed loops")),
        "progress shown: {}",
        out.stderr
    );
    let rows: Vec<&str> = out.stdout.lines().filter(|l| l.contains(" kg |")).collect();
    let table_rows: usize = sections.iter().map(|s| s.conditions.len() * 2).sum();
    assert_eq!(
        rows.len(),
        table_rows + 2,
        "each section's conditions x loads 0, 2.5 kg, and the paper's two rows:\n{}",
        out.stdout
    );
    let main: Vec<char> = rows[..8].iter().filter_map(|r| r.chars().next()).collect();
    assert_eq!(
        main,
        ['a', 'a', 'b', 'b', 'c', 'c', 'd', 'd'],
        "{}",
        out.stdout
    );
    assert!(rows[8].starts_with("paper's experiment") && rows[8].contains("0.74"));
    assert!(
        out.stdout.contains("0 kg NDOTS < PID < TS: "),
        "{}",
        out.stdout
    );
    for stem in ["a", "b", "c", "d"]
        .iter()
        .flat_map(|c| [format!("tracking_{c}"), format!("error_{c}")])
    {
        let png = std::fs::read(out_dir.path().join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
        let svg = std::fs::read_to_string(out_dir.path().join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polyline"),
            "{stem}.svg draws lines"
        );
    }
    // The NDOTS entry of condition a at 0 kg is the default scenario's loop: same numbers.
    let run = pamsim(&["run".as_ref(), "--fmu-dir".as_ref(), fmu_dir().as_os_str()]);
    let line = run
        .stdout
        .lines()
        .find(|l| l.contains("tracking error: max |error| = "))
        .unwrap();
    let value = |key: &str| -> f64 {
        line.split(key)
            .nth(1)
            .and_then(|s| s.split([',', ' ']).next())
            .and_then(|s| s.parse().ok())
            .unwrap()
    };
    let (max, rms) = (value("max |error| = "), value("RMS = "));
    let ndots: Vec<&str> = rows[0]
        .rsplit('|')
        .next()
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(
        ndots[..2],
        [format!("{:.3}", max * 1e3), format!("{:.3}", rms * 1e3)]
    );
}
