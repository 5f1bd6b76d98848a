//! pamsim against an FMI 3.0 FMU that is not ours: `Decay3`, written in C in
//! `runtime/cosim/tests/data/decay3.c` (x' = -k x + u with forward Euler, y = 3 u with direct
//! feedthrough, so it has Event Mode), compiled at test time. It refuses calls out of the order
//! of the FMI 3.0 state machine, so a run that completes followed it. Also the bad FMI 3.0
//! inputs: each gives one line on stderr and a non-zero exit, never a crash.

#![forbid(unsafe_code)]

mod common;

use std::path::Path;

use common::{
    DECAY3_XML, decay_fmu, decay_fmu_with, decay3_fmu_with, decay3_library_with, pamsim, read_csv,
};

/// A single instance: known answer x_n = x0 (1 - k h)^n.
const SINGLE: &str = r#"
stop = 1.0
step = 0.01
record = ["a.x", "a.n", "a.low"]

[[component]]
name = "a"
fmu = "Decay3.fmu"
parameters = { k = 3.0, x0 = 2 }
"#;

/// `pamsim run` of `scenario` (written to `dir`) with `--out`; the CSV or the failure.
#[allow(clippy::type_complexity)]
fn run(dir: &Path, scenario: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), (i32, String)> {
    let path = dir.join("s.toml");
    std::fs::write(&path, scenario).unwrap();
    let csv = dir.join("out.csv");
    let out = pamsim(&[
        "run".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    if out.code == 0 {
        Ok(read_csv(&csv))
    } else {
        Err((out.code, out.stderr))
    }
}

#[test]
fn a_c_fmi3_fmu_matches_the_euler_recurrence_and_the_exponential() {
    let dir = tempfile::tempdir().unwrap();
    decay3_fmu_with(dir.path(), &[]);
    let (header, rows) = run(dir.path(), SINGLE).unwrap();
    assert_eq!(header, ["time", "a.x", "a.n", "a.low"]);
    assert_eq!(rows.len(), 101, "t = 0, 0.01, ..., 1 inclusive");
    let (k, x0, h) = (3.0_f64, 2.0_f64, 0.01_f64);
    let mut x = x0;
    for (n, row) in rows.iter().enumerate() {
        let t = n as f64 * h;
        assert_eq!(row[0], t);
        // Same operations as the C code, so the values are bitwise equal.
        assert_eq!(row[1], x, "x at step {n}");
        assert_eq!(row[2], n as f64, "step counter (Int32)");
        assert_eq!(row[3], f64::from(u8::from(x < 0.5)), "Boolean output");
        // Forward Euler on x' = -k x: 0 <= e^{-kh} - (1 - kh) <= (kh)^2 / 2 per step, so the
        // global error is at most n (kh)^2 / 2 times x0.
        let exact = x0 * (-k * t).exp();
        assert!((x - exact).abs() <= x0 * n as f64 * (k * h).powi(2) / 2.0 + 1e-15);
        x += h * (-k * x + 0.0);
    }
}

/// A chain `a -> b` and `g` with direct feedthrough listed first, the versions of `a`, `b`
/// and `g` given: `g.y = 3 b.x` at every point, read in Event Mode when `g` is FMI 3.0.
fn chain(a: &str, b: &str, g: &str) -> String {
    format!(
        r#"
stop = 0.5
step = 0.05
record = ["g.y", "b.x", "a.x", "b.u", "g.u"]

[[component]]
name = "g"
fmu = "{g}"
[[component]]
name = "a"
fmu = "{a}"
[[component]]
name = "b"
fmu = "{b}"
parameters = {{ k = 5.0 }}

[[connection]]
from = "b.x"
to = "g.u"
[[connection]]
from = "a.x"
to = "b.u"
"#
    )
}

#[test]
fn fmi3_feedthrough_is_read_in_event_mode_and_mixed_chains_equal_the_fmi2_chain() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    decay3_fmu_with(dir.path(), &[]);
    let (two, three) = ("Decay.fmu", "Decay3.fmu");
    let (header, reference) = run(dir.path(), &chain(two, two, two)).unwrap();
    for (n, row) in reference.iter().enumerate() {
        assert_eq!(row[1], 3.0 * row[2], "g.y = 3 b.x at point {n}");
        assert_eq!(row[5], row[2], "g.u is b.x of the same point");
        assert_eq!(row[4], row[3], "b.u is a.x of the same point");
    }
    for mix in [
        (three, three, three),
        (two, three, three),
        (three, two, two),
        (two, two, three),
    ] {
        let (h, rows) = run(dir.path(), &chain(mix.0, mix.1, mix.2)).unwrap();
        assert_eq!(h, header);
        let same = rows
            .iter()
            .flatten()
            .zip(reference.iter().flatten())
            .all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(
            same && rows.len() == reference.len(),
            "{mix:?} differs from FMI 2.0"
        );
    }
}

/// `pamsim --log off run` of [`SINGLE`] on `Decay3.fmu` in `dir` (the FMU's own log lines
/// hidden; the error carries its message); exit code and stderr, which must be one line.
fn fails(dir: &Path) -> (i32, String) {
    let path = dir.join("s.toml");
    std::fs::write(&path, SINGLE).unwrap();
    let out = pamsim(&[
        "--log".as_ref(),
        "off".as_ref(),
        "run".as_ref(),
        path.as_os_str(),
    ]);
    assert_ne!(out.code, 0, "the run fails");
    assert_eq!(out.stderr.lines().count(), 1, "one line: {}", out.stderr);
    (out.code, out.stderr)
}

#[test]
fn bad_fmi3_input_gives_one_line_and_a_non_zero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("Decay3.fmu");
    let lib = std::fs::read(decay3_library_with("Decay3Plain", &[])).unwrap();
    let so = "binaries/x86_64-linux/Decay3.so";

    // A wrong instantiation token: the FMU refuses it and says why.
    let wrong = DECAY3_XML.replace("000000000003}", "000000000004}");
    decay_fmu_with(dir.path(), "Decay3.fmu", &wrong, so, &lib);
    let (code, line) = fails(dir.path());
    assert_eq!(code, 2);
    assert_eq!(
        line.trim_end(),
        format!(
            "error: {}: fmi3InstantiateCoSimulation of instance 'a' failed: wrong instantiation \
             token, expected {{6f1b2c2e-decay-4d0c-9a7e-000000000003}}",
            fmu.display()
        )
    );

    // A binary without fmi3DoStep.
    decay3_fmu_with(dir.path(), &["-DOMIT_DO_STEP".into()]);
    let (code, line) = fails(dir.path());
    assert_eq!(code, 2);
    assert_eq!(
        line.trim_end(),
        format!(
            "error: {}: the binary does not export fmi3DoStep",
            fmu.display()
        )
    );

    // The binary in FMI 2.0's platform folder only.
    decay_fmu_with(
        dir.path(),
        "Decay3.fmu",
        DECAY3_XML,
        "binaries/linux64/Decay3.so",
        &lib,
    );
    let (code, line) = fails(dir.path());
    assert_eq!(code, 2);
    assert_eq!(
        line.trim_end(),
        format!(
            "error: {}: no binary for this platform: expected binaries/x86_64-linux/Decay3.so, \
             the FMU has binaries/linux64",
            fmu.display()
        )
    );

    // A status outside fmi3Status returned by fmi3DoStep stops the run.
    decay3_fmu_with(dir.path(), &["-DRETURN_STATUS=7".into()]);
    let (code, line) = fails(dir.path());
    assert_eq!(code, 1);
    assert!(
        line.starts_with("error: a: fmi3DoStep returned a status outside fmi3Status at t = 0 s"),
        "{line}"
    );

    // A message logged with a status outside fmi3Status is shown, not fatal.
    decay3_fmu_with(dir.path(), &["-DLOG_STATUS=7".into()]);
    let path = dir.path().join("s.toml");
    let out = pamsim(&[
        "--log".as_ref(),
        "warn".as_ref(),
        "run".as_ref(),
        path.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(
        out.stderr.contains(
            "first step logged with an odd status (logged with a status outside fmi3Status)"
        ),
        "{}",
        out.stderr
    );
}
