//! pamsim against an FMU that is not ours: `Decay`, written in C in `tests/data/decay.c`
//! (x' = -k x + u with forward Euler, y = 3 u), compiled at test time.

#![forbid(unsafe_code)]

mod common;

use common::{decay_fmu, pamsim, read_csv};

/// Runs `pamsim run` on the Decay scenario `text` with `--out`, which must succeed; returns its
/// stdout and the recorded CSV (header, rows).
fn run_decay(text: &str) -> (String, Vec<String>, Vec<Vec<f64>>) {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let scenario = dir.path().join("scenario.toml");
    std::fs::write(&scenario, text).unwrap();
    let csv = dir.path().join("out.csv");
    let out = pamsim(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let (header, rows) = read_csv(&csv);
    (out.stdout, header, rows)
}

/// Scenario with a single instance: known answer x_n = x0 (1 - k h)^n.
const SINGLE: &str = r#"
stop = 1.0
step = 0.01
record = ["a.x", "a.n", "a.low"]

[[component]]
name = "a"
fmu = "Decay.fmu"
parameters = { k = 3.0, x0 = 2 }

[[metric]]
name = "x against zero"
reference = "a.x"
signal = "a.u"
from = 0.5
"#;

#[test]
fn single_instance_matches_the_euler_recurrence_and_the_exponential() {
    let (stdout, header, rows) = run_decay(SINGLE);
    assert_eq!(header, ["time", "a.x", "a.n", "a.low"]);
    assert_eq!(rows.len(), 101, "t = 0, 0.01, ..., 1 inclusive");
    let (k, x0, h) = (3.0_f64, 2.0_f64, 0.01_f64);
    let mut x = x0;
    for (n, row) in rows.iter().enumerate() {
        let t = n as f64 * h;
        assert_eq!(row[0], t, "time is n h, not an accumulated sum");
        // Same operations as the C code, so the values are bitwise equal.
        assert_eq!(row[1], x, "x at step {n}");
        assert_eq!(row[2], n as f64, "step counter");
        assert_eq!(row[3], f64::from(u8::from(x < 0.5)), "Boolean output");
        // Forward Euler on x' = -k x: 0 <= e^{-kh} - (1 - kh) <= (kh)^2 / 2 per step, so the
        // global error is at most n (kh)^2 / 2 times x0.
        let exact = x0 * (-k * t).exp();
        assert!((x - exact).abs() <= x0 * n as f64 * (k * h).powi(2) / 2.0 + 1e-15);
        x += h * (-k * x + 0.0);
    }
    // The metric covers t = 0.5 .. 1.0 (51 points): max |x - 0| is x at 0.5.
    assert!(stdout.contains("over 51 points"), "stdout: {}", stdout);
    let x_half = rows[50][1];
    assert!(
        stdout.contains(&format!("max |error| = {x_half:e}")),
        "stdout: {}",
        stdout
    );
}

#[test]
fn every_kth_point_is_recorded_from_the_first_and_the_last_point_too() {
    // 100 steps, every 3rd point: n = 0, 3, ..., 99, then the last point n = 100 (not a
    // multiple of 3); each row holds the Euler recurrence's x of its own point, the metric
    // still sees every point.
    let every = 3;
    let text = SINGLE.replace(
        "step = 0.01\n",
        &format!("step = 0.01\nrecord_every = {every}\n"),
    );
    let (stdout, _, rows) = run_decay(&text);
    let points: Vec<usize> = (0..=100).step_by(every).chain([100]).collect();
    assert_eq!(rows.len(), points.len(), "35 rows");
    let (k, h) = (3.0_f64, 0.01_f64);
    let mut x = 2.0_f64;
    let mut row = rows.iter();
    for n in 0..=100 {
        if points.contains(&n) {
            let r = row.next().unwrap();
            assert_eq!(r[0], n as f64 * h, "row of point {n}");
            assert_eq!(r[1], x, "x at point {n}");
        }
        x += h * (-k * x + 0.0);
    }
    assert!(stdout.contains("over 51 points"), "stdout: {}", stdout);
}

/// Two instances in a chain and a third with direct feedthrough listed first: the master must
/// order it after its source.
const CHAIN: &str = r#"
stop = 0.5
step = 0.05
record = ["g.y", "b.x", "a.x", "b.u"]

[[component]]
name = "g"
fmu = "Decay.fmu"

[[component]]
name = "a"
fmu = "Decay.fmu"
parameters = { k = 2.0 }

[[component]]
name = "b"
fmu = "Decay.fmu"
parameters = { k = 5.0, x0 = 0.0 }

[[connection]]
from = "a.x"
to = "b.u"

[[connection]]
from = "b.x"
to = "g.u"
"#;

#[test]
fn connections_follow_the_graph_and_hold_inputs_over_the_step() {
    let (stdout, _, rows) = run_decay(CHAIN);
    assert!(
        stdout.contains("exchange order: a, b, g"),
        "stdout: {}",
        stdout
    );
    let h = 0.05;
    let (mut a, mut b) = (1.0_f64, 0.0_f64);
    for row in &rows {
        assert_eq!(row[3], a, "a.x");
        assert_eq!(row[4], a, "b.u holds a.x of the same time");
        assert_eq!(row[2], b, "b.x");
        assert_eq!(
            row[1],
            3.0 * b,
            "g.y = 3 g.u sees b.x of the same time (feedthrough)"
        );
        let u = a;
        a += h * (-2.0 * a);
        b += h * (-5.0 * b + u);
    }
    assert_eq!(rows.len(), 11);
}

/// A loop of components that is no loop of variables: `a.x -> b.u` and `b.x -> a.u`. In
/// decay.c's model description `x` depends on no input and `y` on `u`, so the master reads both
/// states, sets both inputs and then reads `y`, which shows the input of the same point.
const STATE_LOOP: &str = r#"
stop = 0.5
step = 0.05
record = ["a.x", "b.x", "a.y", "b.y"]

[[component]]
name = "a"
fmu = "Decay.fmu"
parameters = { k = 2.0 }

[[component]]
name = "b"
fmu = "Decay.fmu"
parameters = { k = 5.0, x0 = 0.0 }

[[connection]]
from = "a.x"
to = "b.u"

[[connection]]
from = "b.x"
to = "a.u"
"#;

/// Reference: decay.c's forward-Euler recursion of the coupled pair, `x_a' = -2 x_a + x_b`,
/// `x_b' = -5 x_b + x_a`, done with the same operations (bitwise equal), and `y = 3 u` of the
/// same point. A master that ordered whole components would refuse this loop as algebraic.
#[test]
fn a_loop_through_states_is_ordered_by_variable_and_reads_y_after_its_input() {
    let (stdout, _, rows) = run_decay(STATE_LOOP);
    assert!(
        stdout.contains(
            "exchange plan: a: read x; b: read x; a: set u; a: read [y]; b: set u; b: read [y]"
        ),
        "stdout: {}",
        stdout
    );
    assert_eq!(rows.len(), 11);
    let h = 0.05;
    let (mut a, mut b) = (1.0_f64, 0.0_f64);
    for row in &rows {
        assert_eq!((row[1], row[2]), (a, b), "states at t = {}", row[0]);
        assert_eq!(
            row[3],
            3.0 * b,
            "a.y = 3 a.u with a.u = b.x of the same time"
        );
        assert_eq!(
            row[4],
            3.0 * a,
            "b.y = 3 b.u with b.u = a.x of the same time"
        );
        (a, b) = (a + h * (-2.0 * a + b), b + h * (-5.0 * b + a));
    }
}

#[test]
fn an_unpacked_folder_runs_like_the_archive() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("Decay.fmu");
    std::fs::create_dir_all(folder.join("binaries/linux64")).unwrap();
    std::fs::write(folder.join("modelDescription.xml"), common::DECAY_XML).unwrap();
    std::fs::copy(
        common::decay_library(),
        folder.join("binaries/linux64/Decay.so"),
    )
    .unwrap();
    let scenario = dir.path().join("single.toml");
    std::fs::write(&scenario, SINGLE).unwrap();
    let out = pamsim(&["run".as_ref(), scenario.as_os_str()]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(out.stdout.contains("100 steps"), "stdout: {}", out.stdout);
}

#[test]
fn info_shows_variables_units_and_capabilities() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = decay_fmu(dir.path());
    let out = pamsim(&["info".as_ref(), fmu.as_os_str()]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let line = |name: &str| {
        out.stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no line for {name} in\n{}", out.stdout))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    assert_eq!(
        line("k")[..7],
        ["k", "1", "Real", "parameter", "fixed", "1/s", "2"]
    );
    assert_eq!(
        line("u")[..7],
        ["u", "4", "Real", "input", "continuous", "-", "0"]
    );
    assert_eq!(
        line("n")[..7],
        ["n", "5", "Integer", "output", "discrete", "-", "0"]
    );
    assert_eq!(
        line("canHandleVariableCommunicationStepSize"),
        ["canHandleVariableCommunicationStepSize", "yes"]
    );
    assert_eq!(line("canGetAndSetFMUstate"), ["canGetAndSetFMUstate", "no"]);
    assert_eq!(line("direct"), ["direct", "feedthrough", "yes"]);
}

#[test]
fn an_fmu_error_stops_the_run_with_its_message_and_keeps_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let scenario = dir.path().join("fail.toml");
    std::fs::write(&scenario, SINGLE.replace("x0 = 2", "x0 = 2, fail_at = 0.5")).unwrap();
    let csv = dir.path().join("fail.csv");
    let out = pamsim(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    let error = "error: a: fmi2DoStep returned fmi2Error at t = 0.5 s: fail_at = 0.5 s reached";
    assert_eq!(out.code, 1);
    // The FMU's own log line, with its instance name, then the error.
    let lines: Vec<&str> = out.stderr.lines().collect();
    assert_eq!(lines, ["[error a] fail_at = 0.5 s reached", error]);
    let (_, rows) = read_csv(&csv);
    assert_eq!(
        rows.len(),
        51,
        "t = 0 .. 0.5 recorded before the failing step"
    );
    assert_eq!(rows.last().unwrap()[0], 0.5);

    // Filtering the log hides the FMU's line; the error still carries its message.
    let quiet = pamsim(&[
        "--log".as_ref(),
        "off".as_ref(),
        "run".as_ref(),
        scenario.as_os_str(),
    ]);
    assert_eq!(quiet.code, 1);
    assert_eq!(quiet.stderr.trim(), error);
    let other = pamsim(&[
        "--log-instance".as_ref(),
        "b".as_ref(),
        "run".as_ref(),
        scenario.as_os_str(),
    ]);
    assert_eq!(
        other.stderr.trim(),
        error,
        "messages of instance a filtered out"
    );
}

#[test]
fn two_fmus_with_the_same_symbols_keep_their_own_code() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let xml = common::DECAY_XML
        .replace("modelIdentifier=\"Decay\"", "modelIdentifier=\"Decay5\"")
        .replace("modelName=\"Decay\"", "modelName=\"Decay5\"");
    let lib = std::fs::read(common::decay5_library()).unwrap();
    common::decay_fmu_with(
        dir.path(),
        "Decay5.fmu",
        &xml,
        "binaries/linux64/Decay5.so",
        &lib,
    );
    let scenario = dir.path().join("two.toml");
    std::fs::write(
        &scenario,
        r#"
stop = 0.01
step = 0.01
record = ["a.y", "b.y"]
[[component]]
name = "a"
fmu = "Decay.fmu"
parameters = { u = 1.0 }
[[component]]
name = "b"
fmu = "Decay5.fmu"
parameters = { u = 1.0 }
"#,
    )
    .unwrap();
    let csv = dir.path().join("two.csv");
    let out = pamsim(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let (_, rows) = read_csv(&csv);
    // Each library calls its own exported decay_output_gain: opened RTLD_LOCAL, one handle each.
    assert_eq!(rows[0][1..], [3.0, 5.0]);
}

#[test]
fn an_initialization_error_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let scenario = dir.path().join("init.toml");
    std::fs::write(&scenario, SINGLE.replace("k = 3.0", "k = -1.0")).unwrap();
    let csv = dir.path().join("init.csv");
    let out = pamsim(&[
        "--log".as_ref(),
        "off".as_ref(),
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(out.code, 1);
    assert_eq!(
        out.stderr.trim(),
        "error: a: fmi2ExitInitializationMode returned fmi2Error at t = 0 s: k = -1 must not be negative"
    );
    assert!(!csv.exists(), "nothing was recorded, so no file");
    assert!(common::leftovers(dir.path()).is_empty());
}
