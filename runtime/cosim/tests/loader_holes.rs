//! The loader against hostile archives and FMUs: zip bombs and archives that lie about their
//! sizes, symbolic links and other non-regular entries, names that leave the extraction folder,
//! libraries whose constructors must not run before the archive is checked, and an FMU that logs
//! with a status a logger may not receive.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::io::Write as _;
use std::path::Path;
use std::time::Instant;

use fmi_cosim::archive::{
    MAX_ENTRIES, MAX_RATIO, MAX_TOTAL_SIZE, RATIO_EXEMPT_SIZE, extract, extract_platforms,
};
use fmi_cosim::loader::Fmu;
use fmi_cosim::logging::{FmuLogger, take_last_message};
use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::NoRecorder;
use fmi_cosim::scenario::Scenario;

use common::{
    DECAY_XML, DECAY3_XML, METHOD, decay_library, decay_library_with, decay3_library_with,
    declare_size, mark_encrypted, patch_entry, records, write_zip,
};

/// `refused` names the inflation ratio, and nothing was written into `dest`.
fn assert_refused_as_a_bomb(refused: &impl std::fmt::Display, dest: &Path) {
    assert!(
        refused
            .to_string()
            .contains(&format!("more than {MAX_RATIO} times")),
        "{refused}"
    );
    assert_eq!(contents(dest), (0, 0), "nothing written");
}

/// Bytes and entries under `dir`.
fn contents(dir: &Path) -> (u64, usize) {
    let mut total = (0, 0);
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let meta = std::fs::symlink_metadata(entry.path()).unwrap();
        total.1 += 1;
        if meta.is_dir() {
            let (bytes, entries) = contents(&entry.path());
            total = (total.0 + bytes, total.1 + entries);
        } else {
            total.0 += meta.len();
        }
    }
    total
}

/// A deflated archive with `entries`, each `(name, bytes)`.
fn zip_with(path: &Path, entries: &[(&str, Vec<u8>)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, data) in entries {
        zip.start_file(*name, options).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
}

/// The one-line message of loading `path`, which must fail.
fn refusal(path: &Path) -> String {
    let message = Fmu::load(path)
        .expect_err("the loader refuses the archive")
        .to_string();
    assert!(!message.contains('\n'), "one line: {message}");
    message
}

/// A library of the Decay FMU as bytes.
fn decay_so() -> Vec<u8> {
    std::fs::read(decay_library()).unwrap()
}

#[test]
fn a_zip_bomb_is_refused_before_a_byte_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let bomb = dir.path().join("bomb.fmu");
    // 64 MiB of zeros deflate to about 64 KiB: a ratio near 1000, five times MAX_RATIO.
    let zeros = vec![0u8; 64 << 20];
    zip_with(
        &bomb,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("resources/zeros", zeros),
        ],
    );
    let dest = tempfile::tempdir().unwrap();
    let began = Instant::now();
    let refused = extract(&bomb, dest.path()).expect_err("a bomb is refused");
    let took = began.elapsed();
    assert_refused_as_a_bomb(&refused, dest.path());
    eprintln!(
        "64 MiB bomb of {} bytes refused in {took:?}",
        std::fs::metadata(&bomb).unwrap().len()
    );
    assert!(refusal(&bomb).contains("refused: entry \"resources/zeros\" inflates"));
}

#[test]
fn an_archive_that_understates_a_size_writes_at_most_that_size_plus_one_byte() {
    let dir = tempfile::tempdir().unwrap();
    let liar = dir.path().join("liar.fmu");
    // 16 MiB of zeros that declare 1000 bytes: the ratio looks honest, the inflation is not.
    zip_with(&liar, &[("resources/zeros", vec![0u8; 16 << 20])]);
    let mut bytes = std::fs::read(&liar).unwrap();
    declare_size(&mut bytes, 0, 1000);
    std::fs::write(&liar, &bytes).unwrap();
    let dest = tempfile::tempdir().unwrap();
    let refused = extract(&liar, dest.path()).expect_err("the lie is found");
    let (written, _) = contents(dest.path());
    assert!(
        written <= 1001,
        "wrote {written} bytes for an entry that declares 1000"
    );
    eprintln!("understated entry refused after {written} bytes: {refused}");
}

#[test]
fn declared_sizes_past_the_total_limit_are_refused_before_a_byte_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.fmu");
    zip_with(
        &big,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("resources/big", vec![7u8; 4096]),
        ],
    );
    let mut bytes = std::fs::read(&big).unwrap();
    // 3.75 GiB declared, more than MAX_TOTAL_SIZE (1 GiB).
    declare_size(&mut bytes, 1, 0xF000_0000);
    std::fs::write(&big, &bytes).unwrap();
    let dest = tempfile::tempdir().unwrap();
    let refused = extract(&big, dest.path()).expect_err("too large");
    assert!(
        refused
            .to_string()
            .contains(&format!("more than {MAX_TOTAL_SIZE} bytes")),
        "{refused}"
    );
    assert_eq!(contents(dest.path()), (0, 0));
}

#[test]
fn more_entries_than_the_limit_are_refused_before_a_byte_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let many = dir.path().join("many.fmu");
    let names: Vec<String> = (0..=MAX_ENTRIES)
        .map(|i| format!("resources/{i}"))
        .collect();
    let entries: Vec<(&str, &[u8])> = names.iter().map(|n| (n.as_str(), &b""[..])).collect();
    write_zip(&many, &entries);
    let dest = tempfile::tempdir().unwrap();
    let refused = extract(&many, dest.path()).expect_err("too many entries");
    assert!(
        refused
            .to_string()
            .contains(&format!("more than the {MAX_ENTRIES} allowed")),
        "{refused}"
    );
    assert_eq!(contents(dest.path()), (0, 0));
}

#[test]
fn small_files_that_compress_far_are_accepted() {
    // A file of blanks within RATIO_EXEMPT_SIZE is no bomb: documentation pages compress so.
    let dir = tempfile::tempdir().unwrap();
    let fine = dir.path().join("fine.fmu");
    let blanks = vec![b' '; RATIO_EXEMPT_SIZE as usize];
    zip_with(
        &fine,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("documentation/blank.txt", blanks),
        ],
    );
    let dest = tempfile::tempdir().unwrap();
    extract(&fine, dest.path()).expect("accepted");
    assert_eq!(
        contents(dest.path()).0,
        RATIO_EXEMPT_SIZE + DECAY_XML.len() as u64
    );
}

#[test]
fn symbolic_links_and_special_files_are_refused_before_a_byte_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let linked = dir.path().join("linked.fmu");
    {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&linked).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        zip.start_file("modelDescription.xml", options).unwrap();
        zip.write_all(DECAY_XML.as_bytes()).unwrap();
        zip.add_symlink(
            "binaries/linux64/Decay.so",
            "/usr/lib/x86_64-linux-gnu/libm.so.6",
            options,
        )
        .unwrap();
        zip.finish().unwrap();
    }
    let dest = tempfile::tempdir().unwrap();
    let refused = extract(&linked, dest.path()).expect_err("a link is refused");
    assert!(
        refused
            .to_string()
            .contains("is not a regular file or folder"),
        "{refused}"
    );
    assert_eq!(contents(dest.path()), (0, 0));
    assert!(refusal(&linked).contains("refused: entry \"binaries/linux64/Decay.so\""));

    // A FIFO: the unix mode in the high half of the external attributes (offset 38).
    let fifo = dir.path().join("fifo.fmu");
    zip_with(
        &fifo,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("resources/pipe", Vec::new()),
        ],
    );
    let mut bytes = std::fs::read(&fifo).unwrap();
    let central = records(&bytes, b"PK\x01\x02")[1];
    bytes[central + 38..central + 42].copy_from_slice(&((0o010_644u32) << 16).to_le_bytes());
    std::fs::write(&fifo, &bytes).unwrap();
    let refused = extract(&fifo, dest.path()).expect_err("a FIFO is refused");
    assert!(
        refused
            .to_string()
            .contains("\"resources/pipe\" is not a regular file"),
        "{refused}"
    );
    assert_eq!(contents(dest.path()), (0, 0));
}

#[test]
fn names_that_leave_the_extraction_folder_are_refused_before_a_byte_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let outside = dir.path().join("evil");
    for name in [
        "../evil",
        "a/../../evil",
        "/tmp/evil-fmi-cosim",
        "resources/../../evil",
        "..\\evil",
        "C:/evil",
        "resources/./../x",
    ] {
        let path = dir.path().join("escape.fmu");
        zip_with(
            &path,
            &[
                ("modelDescription.xml", DECAY_XML.into()),
                (name, b"pwned".to_vec()),
            ],
        );
        let dest = dir.path().join("dest");
        std::fs::create_dir_all(&dest).unwrap();
        let refused = extract(&path, &dest).expect_err(name);
        assert!(
            refused.to_string().contains("leaves the extraction folder"),
            "{name}: {refused}"
        );
        assert_eq!(contents(&dest), (0, 0), "{name}: nothing written");
        assert!(
            !outside.exists() && !Path::new("/tmp/evil-fmi-cosim").exists(),
            "{name}"
        );
        std::fs::remove_dir_all(&dest).unwrap();
    }
}

#[test]
fn no_library_runs_before_the_archive_and_its_elf_headers_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let marker = dir.path().join("constructor-ran");
    let lib = decay_library_with(
        "DecayMarked",
        &[format!("-DMARKER=\"{}\"", marker.display())],
    );
    let so = std::fs::read(lib).unwrap();
    let fmu = |name: &str, library: &[u8], last: (&str, Vec<u8>)| {
        let path = dir.path().join(name);
        zip_with(
            &path,
            &[
                ("modelDescription.xml", DECAY_XML.into()),
                ("binaries/linux64/Decay.so", library.to_vec()),
                last,
            ],
        );
        path
    };
    // A bad entry after the library.
    let late = fmu("late.fmu", &so, ("../late", b"x".to_vec()));
    assert!(refusal(&late).contains("leaves the extraction folder"));
    assert!(
        !marker.exists(),
        "the library was opened before the archive was checked"
    );
    // ELF headers that are not those of a shared object for this machine.
    let mut arm = so.clone();
    arm[0x12..0x14].copy_from_slice(&40u16.to_le_bytes());
    let arm = fmu("arm.fmu", &arm, ("resources/x", Vec::new()));
    assert!(refusal(&arm).contains("ELF machine 40, not this machine's"));
    let mut exec = so.clone();
    exec[0x10..0x12].copy_from_slice(&2u16.to_le_bytes());
    let exec = fmu("exec.fmu", &exec, ("resources/x", Vec::new()));
    assert!(refusal(&exec).contains("ELF type 2, not a shared object"));
    let elf32 = fmu(
        "elf32.fmu",
        b"\x7fELF\x01\x01\x01\0\0\0\0\0\0\0\0\0\x03\0\x03\0",
        ("resources/x", Vec::new()),
    );
    assert!(refusal(&elf32).contains("not a 64-bit little-endian ELF file"));
    assert!(!marker.exists(), "a library with bad headers was opened");
    // The same library in a sound archive is opened, and its constructor runs: the marker works.
    let good = fmu("good.fmu", &so, ("resources/x", Vec::new()));
    Fmu::load(&good).expect("a sound archive loads");
    assert!(marker.exists(), "the constructor of a loaded library runs");
}

#[test]
fn no_fmi3_library_runs_before_the_archive_and_its_elf_headers_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let marker = dir.path().join("constructor-ran");
    let lib = decay3_library_with(
        "Decay3Marked",
        &[format!("-DMARKER=\"{}\"", marker.display())],
    );
    let so = std::fs::read(lib).unwrap();
    let fmu = |name: &str, library: &[u8], last: (&str, Vec<u8>)| {
        let path = dir.path().join(name);
        zip_with(
            &path,
            &[
                ("modelDescription.xml", DECAY3_XML.into()),
                ("binaries/x86_64-linux/Decay3.so", library.to_vec()),
                last,
            ],
        );
        path
    };
    let late = fmu("late.fmu", &so, ("../late", b"x".to_vec()));
    assert!(refusal(&late).contains("leaves the extraction folder"));
    let mut exec = so.clone();
    exec[0x10..0x12].copy_from_slice(&2u16.to_le_bytes());
    let exec = fmu("exec.fmu", &exec, ("resources/x", Vec::new()));
    assert!(refusal(&exec).contains("ELF type 2, not a shared object"));
    assert!(
        !marker.exists(),
        "an FMI 3.0 library was opened before its checks"
    );
    let good = fmu("good.fmu", &so, ("resources/x", Vec::new()));
    Fmu::load(&good).expect("a sound archive loads");
    assert!(marker.exists(), "the constructor of a loaded library runs");
}

/// One instance of Decay logging on, 0.1 s at 0.01 s.
const LOGGING: &str = r#"
stop = 0.1
step = 0.01

[[component]]
name = "a"
fmu = "Decay.fmu"
logging = true
"#;

#[test]
fn an_fmu_logging_with_fmi2pending_or_an_unknown_status_does_not_abort_the_host() {
    // The message is kept whatever is shown; nothing is shown.
    let _ = FmuLogger::new(log::LevelFilter::Off, Vec::new()).install();
    for status in [5, 99, -1] {
        let dir = tempfile::tempdir().unwrap();
        let lib = decay_library_with(
            &format!("DecayStatus{}", status + 1),
            &[format!("-DLOG_STATUS={status}")],
        );
        write_zip(
            &dir.path().join("Decay.fmu"),
            &[
                ("modelDescription.xml", DECAY_XML.as_bytes()),
                ("binaries/linux64/Decay.so", &std::fs::read(lib).unwrap()),
            ],
        );
        let origin = dir.path().join("logging.toml");
        let scenario = Scenario::parse(LOGGING, &origin, dir.path()).unwrap();
        let fmus = load_fmus(&scenario).unwrap();
        let system = System::build(&scenario, &origin, fmus.as_slice()).unwrap();
        // Through the `fmi` crate's logger this call aborted the process.
        let summary = system.run(&mut NoRecorder).expect("the run completes");
        assert_eq!(summary.steps, 10);
        let kept = take_last_message("a").expect("the message is kept as a warning");
        assert!(
            kept.starts_with(&format!("first step logged with status {status}")),
            "{kept}"
        );
        let note = if status == 5 {
            "(logged with status fmi2Pending)"
        } else {
            "(logged with a status outside fmi2Status)"
        };
        assert!(kept.ends_with(note), "{kept}");
    }
}

#[test]
fn compression_methods_fmi_does_not_allow_and_encryption_are_refused_before_a_byte_is_written() {
    // FMI's "FMU Distribution" allows methods 0 (store) and 8 (deflate) only, and no encryption.
    // The zip crate reads these others; PPMd (98) takes up to 256 MiB of memory per entry, as
    // its header says, before a byte is read. The binary's method field is rewritten in its
    // local header and its central directory record; so are the flags, for encryption.
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.fmu");
    write_zip(
        &good,
        &[
            ("modelDescription.xml", DECAY_XML.as_bytes()),
            ("binaries/linux64/Decay.so", &decay_so()),
        ],
    );
    let bytes = std::fs::read(&good).unwrap();
    let patched = |name: &str, at: (usize, usize), value: u16| {
        let mut b = bytes.clone();
        patch_entry(&mut b, 1, at, &value.to_le_bytes());
        let path = dir.path().join(name);
        std::fs::write(&path, b).unwrap();
        path
    };
    for method in [9u16, 12, 14, 93, 98] {
        let path = patched(&format!("method{method}.fmu"), METHOD, method);
        let message = refusal(&path);
        assert!(
            message.contains("Decay.so\" is compressed with ")
                && message.contains("FMI allows only methods 0 (store) and 8 (deflate)"),
            "method {method}: {message}"
        );
        let dest = tempfile::tempdir().unwrap();
        extract(&path, dest.path()).expect_err("refused");
        assert_eq!(
            contents(dest.path()),
            (0, 0),
            "method {method}: nothing written"
        );
    }
    let mut b = bytes.clone();
    mark_encrypted(&mut b, 1);
    let path = dir.path().join("encrypted.fmu");
    std::fs::write(&path, b).unwrap();
    let message = refusal(&path);
    assert!(
        message.contains("Decay.so\" is encrypted, which FMI does not allow"),
        "{message}"
    );
    let dest = tempfile::tempdir().unwrap();
    extract(&path, dest.path()).expect_err("refused");
    assert_eq!(contents(dest.path()), (0, 0), "encrypted: nothing written");
}

#[test]
fn a_good_archive_still_extracts_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Decay.fmu");
    let so = decay_so();
    zip_with(
        &path,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("binaries/linux64/Decay.so", so.clone()),
        ],
    );
    let dest = tempfile::tempdir().unwrap();
    extract(&path, dest.path()).unwrap();
    assert_eq!(
        std::fs::read(dest.path().join("binaries/linux64/Decay.so")).unwrap(),
        so
    );
    assert_eq!(
        contents(dest.path()),
        ((so.len() + DECAY_XML.len()) as u64, 4)
    );
}

/// An FMU for several platforms is checked whole, but of its binaries only the host's are
/// written: the other platforms' folders are there, empty, and the loaded FMU still lists every
/// platform. A bomb among the other platforms' binaries is refused before a byte is written.
#[test]
fn only_the_host_platforms_binaries_are_extracted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Decay.fmu");
    let so = decay_so();
    let others = ["win64", "x86_64-windows"];
    let dlls = others.map(|p| format!("binaries/{p}/Decay.dll"));
    let mut entries = vec![
        ("modelDescription.xml", DECAY_XML.as_bytes().to_vec()),
        ("binaries/linux64/Decay.so", so.clone()),
        ("resources/data.txt", b"kept".to_vec()),
    ];
    entries.extend(dlls.iter().map(|name| (name.as_str(), vec![7u8; 4096])));
    zip_with(&path, &entries);
    let dest = tempfile::tempdir().unwrap();
    extract_platforms(&path, dest.path(), &["linux64", "x86_64-linux"]).unwrap();
    assert_eq!(
        std::fs::read(dest.path().join("binaries/linux64/Decay.so")).unwrap(),
        so
    );
    assert_eq!(
        std::fs::read(dest.path().join("resources/data.txt")).unwrap(),
        b"kept"
    );
    for p in others {
        let folder = dest.path().join("binaries").join(p);
        assert!(folder.is_dir(), "binaries/{p} is made");
        assert_eq!(contents(&folder), (0, 0), "binaries/{p} is empty");
    }
    let fmu = Fmu::load(&path).expect("the host's binary loads");
    assert_eq!(fmu.platforms(), ["linux64", "win64", "x86_64-windows"]);

    let bomb = dir.path().join("bomb.fmu");
    zip_with(
        &bomb,
        &[
            ("modelDescription.xml", DECAY_XML.into()),
            ("binaries/linux64/Decay.so", so),
            ("binaries/win64/Decay.dll", vec![0u8; 64 << 20]),
        ],
    );
    let dest = tempfile::tempdir().unwrap();
    let refused =
        extract_platforms(&bomb, dest.path(), &["linux64"]).expect_err("a bomb is refused");
    assert_refused_as_a_bomb(&refused, dest.path());
}

#[test]
fn an_unpacked_folder_with_a_link_is_refused_before_a_byte_is_copied() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("unpacked");
    std::fs::create_dir_all(fmu.join("binaries/linux64")).unwrap();
    std::fs::write(fmu.join("modelDescription.xml"), DECAY_XML).unwrap();
    std::fs::write(fmu.join("binaries/linux64/Decay.so"), decay_so()).unwrap();
    std::os::unix::fs::symlink("/etc/hostname", fmu.join("binaries/linux64/zz-link")).unwrap();
    let dest = tempfile::tempdir().unwrap();
    let refused =
        fmi_cosim::archive::copy_folder(&fmu, dest.path()).expect_err("a link is refused");
    assert!(
        refused
            .to_string()
            .contains("\"binaries/linux64/zz-link\" is not a regular file"),
        "{refused}"
    );
    assert_eq!(contents(dest.path()), (0, 0), "nothing copied");
    assert!(refusal(&fmu).contains("refused: "));
}
