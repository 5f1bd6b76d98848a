//! Helpers shared by the integration tests of fmi-cosim and pamsim: a C FMU built at test time,
//! FMU archives assembled from parts, the packed FMUs of the workspace.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Source and model description of the test FMU `Decay` (x' = -k x + u, forward Euler).
pub const DECAY_C: &str = include_str!("../data/decay.c");
/// Model description of `Decay`.
pub const DECAY_XML: &str = include_str!("../data/decay.xml");

/// Compiles `decay.c` into a shared library once per test binary.
pub fn decay_library() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| compile_decay("Decay", 3.0))
}

/// `decay.c` compiled with output gain 5 as `Decay5.so`: the same exported names as `Decay`.
pub fn decay5_library() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| compile_decay("Decay5", 5.0))
}

fn compile_decay(identifier: &str, gain: f64) -> PathBuf {
    decay_library_with(identifier, &[format!("-DGAIN={gain:?}")])
}

/// `decay.c` compiled with the extra compiler arguments `defines` (`-DLOG_STATUS=5`,
/// `-DMARKER="..."`) into `<identifier>.so`, in a folder of its own.
pub fn decay_library_with(identifier: &str, defines: &[String]) -> PathBuf {
    compile_library(DECAY_C, identifier, defines)
}

/// Source of the FMI 3.0 test FMU `Decay3` (the model of `Decay`, with Event Mode).
pub const DECAY3_C: &str = include_str!("../data/decay3.c");
/// Model description of `Decay3`.
pub const DECAY3_XML: &str = include_str!("../data/decay3.xml");

/// `decay3.c` compiled with `defines` (`-DLOG_STATUS=7`, `-DOMIT_DO_STEP`) into
/// `<identifier>.so`, in a folder of its own.
pub fn decay3_library_with(identifier: &str, defines: &[String]) -> PathBuf {
    compile_library(DECAY3_C, identifier, defines)
}

/// `Decay3.fmu` in `dir` (FMI 3.0: `binaries/x86_64-linux/Decay3.so`), compiled with `defines`.
pub fn decay3_fmu_with(dir: &Path, defines: &[String]) -> PathBuf {
    let tag: String = defines
        .iter()
        .flat_map(|d| d.chars())
        .filter(char::is_ascii_alphanumeric)
        .collect();
    let lib = decay3_library_with(&format!("Decay3{tag}"), defines);
    decay_fmu_with(
        dir,
        "Decay3.fmu",
        DECAY3_XML,
        "binaries/x86_64-linux/Decay3.so",
        &std::fs::read(lib).unwrap(),
    )
}

/// Source of the Model Exchange test FMU `Ball` (a bouncing ball with a timed kick).
pub const BALL_C: &str = include_str!("../data/ball.c");
/// Model description of `Ball`.
pub const BALL_XML: &str = include_str!("../data/ball.xml");

/// A `Ball.fmu` in `dir` named `name`, with the model description `xml` and `ball.c` compiled
/// with `defines`.
pub fn ball_fmu_with(dir: &Path, name: &str, xml: &str, defines: &[String]) -> PathBuf {
    let tag: String = defines
        .iter()
        .flat_map(|d| d.chars())
        .filter(char::is_ascii_alphanumeric)
        .collect();
    // Tests run in parallel threads: each compiles into a folder of its own.
    static BUILDS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let build = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let lib = compile_library(BALL_C, &format!("Ball{tag}_{build}"), defines);
    decay_fmu_with(
        dir,
        name,
        xml,
        "binaries/linux64/Ball.so",
        &std::fs::read(lib).unwrap(),
    )
}

/// `source` (a C file) compiled with `defines` into `<identifier>.so`, in a folder of its own.
fn compile_library(source: &str, identifier: &str, defines: &[String]) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{identifier}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("source.c");
    std::fs::write(&src, source).unwrap();
    let lib = dir.join(format!("{identifier}.so"));
    let target = format!("{}-unknown-linux-gnu", std::env::consts::ARCH);
    let compiler = cc::Build::new()
        .target(&target)
        .host(&target)
        .opt_level(2)
        .debug(false)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .get_compiler();
    let status = compiler
        .to_command()
        .args([
            "-shared",
            "-fPIC",
            "-fvisibility=hidden",
            "-Wall",
            "-Werror",
        ])
        .args(defines)
        .arg("-o")
        .arg(&lib)
        .arg(&src)
        .status()
        .expect("the C compiler starts");
    assert!(status.success(), "{identifier}: the C source compiles");
    lib
}

/// Writes a zip archive with the given entries.
pub fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default();
    for (name, data) in entries {
        zip.start_file(*name, options).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
}

/// Offsets of the records with signature `sig` (`PK\x03\x04` local, `PK\x01\x02` central) in a
/// zip archive's bytes.
pub fn records(bytes: &[u8], sig: &[u8; 4]) -> Vec<usize> {
    bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| w == sig)
        .map(|(i, _)| i)
        .collect()
}

/// Offsets of the general-purpose flags (bit 0: encrypted) in a local header and in a central
/// directory record.
pub const FLAGS: (usize, usize) = (6, 8);
/// Offsets of the compression method in a local header and in a central directory record.
pub const METHOD: (usize, usize) = (8, 10);
/// Offsets of the uncompressed size in a local header and in a central directory record.
pub const SIZE: (usize, usize) = (22, 24);

/// Writes `value` at the offsets `at` (local header, central directory record) of the zip
/// entry `index`.
pub fn patch_entry(bytes: &mut [u8], index: usize, at: (usize, usize), value: &[u8]) {
    let local = records(bytes, b"PK\x03\x04")[index] + at.0;
    let central = records(bytes, b"PK\x01\x02")[index] + at.1;
    bytes[local..local + value.len()].copy_from_slice(value);
    bytes[central..central + value.len()].copy_from_slice(value);
}

/// Writes `value` as the declared uncompressed size of entry `index`, in both its headers.
pub fn declare_size(bytes: &mut [u8], index: usize, value: u32) {
    patch_entry(bytes, index, SIZE, &value.to_le_bytes());
}

/// Sets the encryption flag of entry `index`, in both its headers, keeping its other flags.
pub fn mark_encrypted(bytes: &mut [u8], index: usize) {
    let central = records(bytes, b"PK\x01\x02")[index] + FLAGS.1;
    let flags = u16::from_le_bytes([bytes[central], bytes[central + 1]]);
    patch_entry(bytes, index, FLAGS, &(flags | 1).to_le_bytes());
}

/// `Decay.fmu` in `dir` with the model description `xml` and the library at `binary_path`
/// inside the archive (normally `binaries/linux64/Decay.so`).
pub fn decay_fmu_with(
    dir: &Path,
    name: &str,
    xml: &str,
    binary_path: &str,
    binary: &[u8],
) -> PathBuf {
    let path = dir.join(name);
    write_zip(
        &path,
        &[
            ("modelDescription.xml", xml.as_bytes()),
            (binary_path, binary),
        ],
    );
    path
}

/// A correct `Decay.fmu` in `dir`.
pub fn decay_fmu(dir: &Path) -> PathBuf {
    let lib = std::fs::read(decay_library()).unwrap();
    decay_fmu_with(
        dir,
        "Decay.fmu",
        DECAY_XML,
        "binaries/linux64/Decay.so",
        &lib,
    )
}

/// Reads a pamsim CSV: header names (unquoted) and rows.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_owned())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Files in `dir` whose names start with `.fmi-cosim-` (temporary output left behind).
pub fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".fmi-cosim-"))
        .collect()
}

/// The workspace root.
pub fn workspace() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("runtime/<crate>/ is inside the workspace")
}

/// Runs `cargo run --release -p fmu-pack` once and returns `target/fmu`.
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args(["run", "--release", "-p", "fmu-pack"])
            .current_dir(workspace())
            .status()
            .expect("cargo starts");
        assert!(status.success(), "the packager builds every FMU");
        workspace().join("target/fmu")
    })
}

/// `target/fmu3`, the FMI 3.0 FMUs, packed by the same run as [`fmu_dir`].
pub fn fmu3_dir() -> PathBuf {
    fmu_dir().with_file_name("fmu3")
}

/// Runs `script` with the test suite's venv Python (made by `bash tests/setup.sh`), which must
/// succeed.
pub fn run_python(script: &str) {
    let python = workspace().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `bash tests/setup.sh`",
        python.display()
    );
    let out = Command::new(&python)
        .arg("-c")
        .arg(script)
        .output()
        .expect("python starts");
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}
