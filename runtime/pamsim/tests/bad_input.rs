//! One test per kind of bad input: each gives a one-line error naming the file and
//! the problem, a non-zero exit code, no panic and no output file.

#![forbid(unsafe_code)]

mod common;

use std::path::{Path, PathBuf};

use common::{DECAY_XML, decay_fmu, decay_fmu_with, decay_library, leftovers, pamsim};

/// Exit code for bad input.
const BAD_INPUT: i32 = 2;

/// A scenario with two Decay instances `a` and `b` and the given connection lines.
fn scenario(dir: &Path, fmu: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"
stop = 0.1
step = 0.01

[[component]]
name = "a"
fmu = "{fmu}"

[[component]]
name = "b"
fmu = "{fmu}"
{extra}
"#
    );
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `pamsim run SCENARIO --out DIR/out.csv` and checks the common contract; returns the
/// error line.
fn run_fails(dir: &Path, scenario: &Path) -> String {
    let csv = dir.join("out.csv");
    let out = pamsim(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(
        out.code, BAD_INPUT,
        "stdout: {}\nstderr: {}",
        out.stdout, out.stderr
    );
    assert!(!out.stderr.contains("panicked"), "{}", out.stderr);
    let lines: Vec<&str> = out.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {}", out.stderr);
    assert!(!csv.exists(), "no output file on bad input");
    assert!(
        leftovers(dir).is_empty(),
        "no temporary files left: {:?}",
        leftovers(dir)
    );
    lines[0].to_owned()
}

#[test]
fn missing_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "Nowhere.fmu", "");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: no such file or folder",
            dir.path().join("Nowhere.fmu").display()
        )
    );
    let info = pamsim(&["info", "/no/such/Thing.fmu"]);
    assert_eq!(info.code, BAD_INPUT);
    assert_eq!(
        info.stderr.trim(),
        "error: /no/such/Thing.fmu: no such file or folder"
    );
}

#[test]
fn corrupt_fmu() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("Decay.fmu"),
        b"this is not a zip archive at all",
    )
    .unwrap();
    let s = scenario(dir.path(), "Decay.fmu", "");
    let line = run_fails(dir.path(), &s);
    let fmu = dir.path().join("Decay.fmu");
    assert!(
        line.starts_with(&format!(
            "error: {}: not an FMU archive (not a readable zip file: ",
            fmu.display()
        )),
        "{line}"
    );
    // A zip that lacks the model description.
    common::write_zip(&fmu, &[("readme.txt", b"hello")]);
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: no modelDescription.xml at the top level",
            fmu.display()
        )
    );
    // A model description that is not XML.
    common::write_zip(
        &fmu,
        &[("modelDescription.xml", b"<fmiModelDescription fmiVersion=")],
    );
    let line = run_fails(dir.path(), &s);
    assert!(
        line.starts_with(&format!(
            "error: {}: invalid modelDescription.xml: ",
            fmu.display()
        )),
        "{line}"
    );
}

#[test]
fn model_description_neither_fmi_2_nor_3() {
    let dir = tempfile::tempdir().unwrap();
    let lib = std::fs::read(decay_library()).unwrap();
    let xml = DECAY_XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    let fmu = decay_fmu_with(
        dir.path(),
        "Decay.fmu",
        &xml,
        "binaries/linux64/Decay.so",
        &lib,
    );
    let s = scenario(dir.path(), "Decay.fmu", "");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: fmiVersion is \"1.0\", not FMI 2.0 or 3.0",
            fmu.display()
        )
    );
}

/// A Model Exchange FMU whose binary lacks the Model Exchange functions (Decay's binary is
/// co-simulation only).
#[test]
fn model_exchange_fmu_without_its_functions() {
    let dir = tempfile::tempdir().unwrap();
    let lib = std::fs::read(decay_library()).unwrap();
    let xml = DECAY_XML.replace(
        "<CoSimulation modelIdentifier=\"Decay\" canHandleVariableCommunicationStepSize=\"true\"/>",
        "<ModelExchange modelIdentifier=\"Decay\"/>",
    );
    assert_ne!(xml, DECAY_XML);
    let fmu = decay_fmu_with(
        dir.path(),
        "Decay.fmu",
        &xml,
        "binaries/linux64/Decay.so",
        &lib,
    );
    let s = scenario(dir.path(), "Decay.fmu", "");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: the binary does not export fmi2EnterEventMode",
            fmu.display()
        )
    );
}

#[test]
fn model_identifier_that_is_no_c_name() {
    let dir = tempfile::tempdir().unwrap();
    let xml = DECAY_XML.replace(
        "modelIdentifier=\"Decay\"",
        "modelIdentifier=\"../../Decay\"",
    );
    let fmu = decay_fmu_with(
        dir.path(),
        "Decay.fmu",
        &xml,
        "binaries/linux64/Decay.so",
        b"",
    );
    let s = scenario(dir.path(), "Decay.fmu", "");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: invalid modelDescription.xml: modelIdentifier \"../../Decay\" is not a C identifier",
            fmu.display()
        )
    );
}

#[test]
fn binary_for_another_platform() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = decay_fmu_with(
        dir.path(),
        "Decay.fmu",
        DECAY_XML,
        "binaries/win64/Decay.dll",
        b"MZ not for linux",
    );
    let s = scenario(dir.path(), "Decay.fmu", "");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: no binary for this platform: expected binaries/linux64/Decay.so, the FMU has binaries/win64",
            fmu.display()
        )
    );
    // A file in the right place that is no library for this machine.
    decay_fmu_with(
        dir.path(),
        "Decay.fmu",
        DECAY_XML,
        "binaries/linux64/Decay.so",
        b"MZ a Windows DLL renamed",
    );
    let line = run_fails(dir.path(), &s);
    assert!(
        line.starts_with(&format!(
            "error: {}: cannot load binaries/linux64/Decay.so: ",
            fmu.display()
        )),
        "{line}"
    );
}

#[test]
fn unknown_variable_in_a_connection() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"a.xx\"\nto = \"b.u\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: 'a.xx': Decay.fmu has no variable 'xx'",
            s.display()
        )
    );
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"c.x\"\nto = \"b.u\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!("error: {}: 'c.x': no component named 'c'", s.display())
    );
}

#[test]
fn type_mismatch_in_a_connection() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"a.n\"\nto = \"b.u\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: connection a.n -> b.u: type mismatch, Integer output to Real input",
            s.display()
        )
    );
}

#[test]
fn causality_mismatch_in_a_connection() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"a.u\"\nto = \"b.u\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: connection a.u -> b.u: a.u has causality input, expected output",
            s.display()
        )
    );
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"a.x\"\nto = \"b.k\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: connection a.x -> b.k: b.k has causality parameter, expected input",
            s.display()
        )
    );
}

#[test]
fn malformed_scenario() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let path = dir.path().join("scenario.toml");
    std::fs::write(&path, "stop = 1.0\nstep = = 0.1\n").unwrap();
    let line = run_fails(dir.path(), &path);
    assert!(
        line.starts_with(&format!(
            "error: {}: malformed scenario: line 2, column ",
            path.display()
        )),
        "{line}"
    );
    std::fs::write(
        &path,
        "step = 0.1\n[[component]]\nname = \"a\"\nfmu = \"Decay.fmu\"\n",
    )
    .unwrap();
    let line = run_fails(dir.path(), &path);
    assert!(line.ends_with("missing field `stop`"), "{line}");
    std::fs::write(
        &path,
        "stop = 1.0\nstep = 0.1\nstpe = 3\n[[component]]\nname = \"a\"\nfmu = \"Decay.fmu\"\n",
    )
    .unwrap();
    let line = run_fails(dir.path(), &path);
    assert!(
        line.contains("malformed scenario: line 3, column 1: unknown field `stpe`"),
        "{line}"
    );
    let s = scenario(dir.path(), "Decay.fmu", "parameters = { k = \"fast\" }");
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: parameter b.k: a Real variable cannot take the value String(\"fast\")",
            s.display()
        )
    );
}

#[test]
fn non_positive_step() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    for step in ["0.0", "-0.01"] {
        let path = dir.path().join("scenario.toml");
        std::fs::write(
            &path,
            format!(
                "stop = 1.0\nstep = {step}\n[[component]]\nname = \"a\"\nfmu = \"Decay.fmu\"\n"
            ),
        )
        .unwrap();
        let line = run_fails(dir.path(), &path);
        let shown: f64 = step.parse().unwrap();
        assert_eq!(
            line,
            format!(
                "error: {}: step must be positive and finite, got {shown}",
                path.display()
            )
        );
    }
}

#[test]
fn algebraic_loop() {
    let dir = tempfile::tempdir().unwrap();
    decay_fmu(dir.path());
    let s = scenario(
        dir.path(),
        "Decay.fmu",
        "[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n[[connection]]\nfrom = \"b.y\"\nto = \"a.u\"\n",
    );
    let line = run_fails(dir.path(), &s);
    assert_eq!(
        line,
        format!(
            "error: {}: algebraic loop through direct feedthrough: a, b",
            s.display()
        )
    );
}

#[test]
fn a_path_with_control_characters_gives_one_line() {
    let dir = tempfile::tempdir().unwrap();
    for (name, shown) in [
        ("a\nb.fmu", "a\\nb.fmu"),
        ("x\r\ny.fmu", "x\\r\\ny.fmu"),
        ("clear\u{1b}[2J.fmu", "clear\\u{1b}[2J.fmu"),
        ("tab\tbell\u{7}.fmu", "tab\\tbell\\u{7}.fmu"),
    ] {
        let path = dir.path().join(name);
        for command in ["info", "run"] {
            let out = pamsim(&[command.as_ref(), path.as_os_str()]);
            assert_eq!(out.code, 2, "{command} {name:?}: {}", out.stderr);
            assert_eq!(
                out.stderr.lines().count(),
                1,
                "{command} {name:?}: {:?}",
                out.stderr
            );
            assert!(
                !out.stderr
                    .trim_end_matches('\n')
                    .contains(['\n', '\r', '\u{1b}', '\u{7}']),
                "{:?}",
                out.stderr
            );
            assert!(
                out.stderr
                    .starts_with(&format!("error: {}/{shown}: ", dir.path().display())),
                "{command} {name:?}: {:?}",
                out.stderr
            );
        }
    }
}

/// Runs pamsim with `args` and returns its one-line error, checked free of control characters.
fn fails_on_one_clean_line(args: &[&std::ffi::OsStr]) -> String {
    let out = pamsim(args);
    assert_eq!(
        out.code, BAD_INPUT,
        "stdout: {}\nstderr: {}",
        out.stdout, out.stderr
    );
    let lines: Vec<&str> = out.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {:?}", out.stderr);
    assert!(
        !lines[0].chars().any(char::is_control),
        "a control character in {:?}",
        lines[0]
    );
    lines[0].to_owned()
}

#[test]
fn a_nul_in_a_bad_file_does_not_reach_the_message() {
    // Found by the fuzzing of the sweep and model-description readers: the parsers quote the
    // offending text, NUL bytes included, and the message carried them to the terminal.
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(&sweep, "scenario = \"paper.toml\"\nm!\0\0\0and } 1\n").unwrap();
    let line = fails_on_one_clean_line(&["sweep".as_ref(), sweep.as_os_str()]);
    assert!(
        line.contains("malformed scenario") && line.contains("\\u{0}"),
        "{line}"
    );
    let folder = dir.path().join("fmu");
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(
        folder.join("modelDescription.xml"),
        "<?xml version=\"1.0\"?>\n<a b\0=\"1\"/>",
    )
    .unwrap();
    let line = fails_on_one_clean_line(&["info".as_ref(), folder.as_os_str()]);
    assert!(line.contains("invalid modelDescription.xml"), "{line}");
}
