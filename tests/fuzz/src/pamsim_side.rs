//! The pamsim side, and the only module that calls pamsim, so that a move of these functions to
//! another crate changes this file only. Calls: `Scenario::parse`, `System::build` (with the FMUs
//! loaded once), `Sweep::parse`, `Sweep::draws`, `Sweep::plans`,
//! `Sweep::check`, `Fmu::load` (folder and archive), `ssp::open` (folder and archive),
//! `Error::exit_code`.
//!
//! Invariants: an error is one line without control characters, with the exit code of bad input
//! (2); what parses and builds is consistent (whole steps, rows within steps, one plan per
//! sample and controller); a refused FMU leaves nothing in the temporary folder, and neither
//! does an accepted one once dropped.

use std::path::{Path, PathBuf};

use fmi_cosim::Error;
use fmi_cosim::loader::Fmu;
use fmi_cosim::master::System;
use fmi_cosim::scenario::Scenario;
use fmi_cosim::ssp;
use pamsim::sweep::Sweep;

/// The FMU files the fixture links to, in the fixture's folder under these names.
const FMUS: [&str; 5] = ["PamReference.fmu", "PamPlant.fmu", "PidController.fmu", "TsController.fmu", "NdotsController.fmu"];

/// A sweep's draws are computed only up to this many values: beyond, the work grows with what
/// the file asks for, which is not a defect.
const MAX_DRAWS: usize = 4096;

/// The folder the scenario and sweep texts are read from (links to the packed FMUs and a
/// scenario file), the FMUs loaded once, and a private temporary folder.
pub struct Fixture {
    /// Where relative paths of fuzzed texts point.
    pub base: PathBuf,
    fmus: Vec<(PathBuf, Fmu)>,
    tmp: PathBuf,
    _dir: tempfile::TempDir,
}

/// The packed FMUs: `FUZZ_FMU_DIR`, else the repository's `target/fmu`.
fn fmu_dir() -> PathBuf {
    std::env::var_os("FUZZ_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"))
}

/// The scenario every sweep seed refers to: the paper's loop with the fixture's FMUs.
pub const SCENARIO: &str = include_str!("../corpus/scenario/paper.toml");

impl Fixture {
    /// Builds the fixture; `TMPDIR` is pointed to a private folder, so that whatever a load
    /// leaves behind is seen. Call it before any other thread exists.
    pub fn new() -> Self {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let base = dir.path().join("base");
        let tmp = dir.path().join("tmp");
        std::fs::create_dir_all(&base).expect("fixture folder");
        std::fs::create_dir_all(&tmp).expect("private temporary folder");
        let packed = fmu_dir();
        for name in FMUS {
            let from = packed.join(name);
            assert!(from.is_file(), "{} is missing: run `cargo run --release -p fmu-pack`", from.display());
            std::os::unix::fs::symlink(&from, base.join(name)).expect("link to a packed FMU");
        }
        std::fs::write(base.join("paper.toml"), SCENARIO).expect("fixture scenario");
        // An unpacked SSP: the FMUs in resources/ (copies: the package reader takes regular
        // files only), the documents written per input.
        let resources = base.join(SSP_FOLDER).join("resources");
        std::fs::create_dir_all(&resources).expect("SSP folder");
        for name in FMUS {
            std::fs::copy(packed.join(name), resources.join(name)).expect("FMU copy in the SSP folder");
        }
        let fmus = FMUS
            .iter()
            .map(|name| {
                let path = base.join(name);
                let fmu = Fmu::load(&path).unwrap_or_else(|e| panic!("{e}"));
                (path, fmu)
            })
            .collect();
        // SAFETY: called from the fuzz target's first input, before libFuzzer or the code under
        // test start any thread, so nothing reads the environment concurrently.
        unsafe { std::env::set_var("TMPDIR", &tmp) };
        Fixture { base, fmus, tmp, _dir: dir }
    }

    fn assert_tmp_empty(&self, what: &str) {
        let left: Vec<_> = std::fs::read_dir(&self.tmp).expect("private temporary folder").flatten().map(|e| e.path()).collect();
        assert!(left.is_empty(), "{what} left {left:?} behind");
    }

    /// A scenario text: parse, then build the system against the loaded FMUs.
    pub fn scenario(&self, text: &str) {
        let origin = self.base.join("fuzz.toml");
        let scenario = match Scenario::parse(text, &origin, &self.base) {
            Ok(s) => s,
            Err(e) => return bad_input(&e),
        };
        let fmus: &[(PathBuf, Fmu)] = &self.fmus;
        match System::build(&scenario, &origin, fmus) {
            Ok(system) => {
                assert!(system.steps() >= 1, "a built system has a step");
                assert!(system.recorded_rows() >= 1 && system.recorded_rows() <= system.steps() + 1);
                let t = scenario.start + system.steps() as f64 * scenario.step;
                assert!((t - scenario.stop).abs() <= 1e-9 * scenario.stop.abs().max(scenario.step), "whole steps to stop");
            }
            Err(e) => bad_input(&e),
        }
    }

    /// A sweep text: parse (which reads the scenario it names), draw, plan and check.
    pub fn sweep(&self, text: &str) {
        let origin = self.base.join("fuzz-sweep.toml");
        let sweep = match Sweep::parse(text, &origin, &self.base) {
            Ok(s) => s,
            Err(e) => return bad_input(&e),
        };
        if sweep.samples.saturating_mul(sweep.parameters.len().max(1)) > MAX_DRAWS {
            return;
        }
        match sweep.draws() {
            Ok(draws) => assert_eq!(draws.len(), sweep.samples),
            Err(e) => return bad_input(&e),
        }
        let plans = match sweep.plans(&self.fmus) {
            Ok(p) => p,
            Err(e) => return bad_input(&e),
        };
        assert_eq!(plans.len(), sweep.samples * sweep.controllers.len(), "one plan per sample and controller");
        assert!(plans.iter().all(|p| p.values.len() == sweep.parameters.len()));
        if let Err(e) = sweep.check(&plans, &self.fmus) {
            bad_input(&e);
        }
    }

    /// A model description in an otherwise empty FMU folder.
    pub fn model_description(&self, xml: &[u8]) {
        let folder = self.base.join("md");
        std::fs::create_dir_all(&folder).expect("model description folder");
        std::fs::write(folder.join("modelDescription.xml"), xml).expect("model description");
        match Fmu::load(&folder) {
            Ok(fmu) => drop(fmu),
            Err(e) => bad_input(&e),
        }
        self.assert_tmp_empty("loading a model description");
    }

    /// A `.fmu` archive.
    pub fn archive(&self, bytes: &[u8]) {
        let file = self.base.join("fuzz.fmu");
        std::fs::write(&file, bytes).expect("archive file");
        match Fmu::load(&file) {
            Ok(fmu) => drop(fmu),
            Err(e) => bad_input(&e),
        }
        self.assert_tmp_empty("loading an archive");
    }
}

impl Fixture {
    /// An SSP: an archive when the bytes start as a zip does, else an unpacked SSP folder whose
    /// documents are the bytes split at NUL ([`SSP_DOCUMENTS`] in order). Opened, then built.
    pub fn ssp(&self, bytes: &[u8]) {
        let folder = self.base.join(SSP_FOLDER);
        let path = if bytes.starts_with(b"PK") {
            let file = self.base.join("fuzz.ssp");
            std::fs::write(&file, bytes).expect("SSP archive");
            file
        } else {
            let mut parts = bytes.split(|&b| b == 0);
            for name in SSP_DOCUMENTS {
                let text = parts.next().unwrap_or_default();
                std::fs::write(folder.join(name), text).expect("SSP document");
            }
            folder.clone()
        };
        match ssp::open(&path, ssp::Options::default()) {
            Ok(opened) => {
                let origin = path.join(&opened.ssd);
                match System::build(&opened.scenario, &origin, &opened.fmus[..]) {
                    Ok(system) => assert!(system.steps() >= 1, "a built system has a step"),
                    Err(e) => bad_input(&e),
                }
            }
            Err(e) => bad_input(&e),
        }
        self.assert_tmp_empty("opening an SSP");
        let mut listed: Vec<_> = std::fs::read_dir(folder.join("resources"))
            .expect("SSP resources")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        listed.sort();
        let mut expected: Vec<String> = FMUS.iter().map(|s| s.to_string()).collect();
        expected.extend(SSP_DOCUMENTS.iter().filter_map(|d| d.strip_prefix("resources/")).map(str::to_owned));
        expected.sort();
        assert_eq!(listed, expected, "opening an SSP wrote into its package");
    }
}

/// The unpacked SSP of the fixture, a folder of `base`.
const SSP_FOLDER: &str = "ssp";
/// The documents of the unpacked SSP a fuzzed input writes, in the order of its NUL-separated
/// parts; the seeds name these files.
pub const SSP_DOCUMENTS: [&str; 4] =
    ["SystemStructure.ssd", "resources/parameters.ssv", "resources/rig.ssv", "resources/names.ssm"];

impl Default for Fixture {
    fn default() -> Self {
        Self::new()
    }
}

/// What pamsim promises for bad input: a one-line message and exit code 2.
fn bad_input(e: &Error) {
    let text = e.to_string();
    assert!(!text.chars().any(char::is_control), "not one line: {text:?}");
    assert!(!text.is_empty());
    assert_eq!(e.exit_code(), 2, "bad input is exit code 2: {text}");
}

/// Installs a panic hook that lets through the panics of the `fmi` crate's schema parser, which
/// `Fmu::load` contains on purpose (a file the parser gives up on is a bad file), and aborts on
/// every other, as libFuzzer's own hook does.
pub fn tolerate_schema_panics() {
    let abort = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let file = info.location().map(|l| l.file()).unwrap_or("");
        if !(file.contains("/fmi-schema-") || file.contains("/fmi-0.")) {
            abort(info);
        }
    }));
}
