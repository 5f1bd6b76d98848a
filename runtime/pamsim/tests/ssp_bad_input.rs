//! Malformed SSPs drawn from a seeded ChaCha8 generator (the same cases on every run), made from
//! a valid `paper.ssp` that `pamsim ssp` writes: not a zip, truncated, no `SystemStructure.ssd`,
//! XML errors in the SSD or an `.ssv` (control characters among them), a connection to an unknown connector, a missing resource,
//! a parameter of the wrong type, a path that leaves the archive. Each must give a clean error
//! whose message is one line naming the archive (and, where the problem is inside, the file
//! inside it), never a panic; a sample also goes through `pamsim run`, which must exit with 2
//! and one line, and leave no CSV and no temporary files. Features pamsim does not support are
//! refused with the element named.
//!
//! Each test prints its number of cases per category (`cargo test -- --nocapture`).

#![forbid(unsafe_code)]

mod common;

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng as _, SeedableRng};

use fmi_cosim::ssp;

use common::{fmu_dir, workspace, write_zip};

/// Exit code of the command for bad input.
const BAD_INPUT: i32 = 2;
/// Cases per category.
const CASES: usize = 24;
/// Every this many cases also goes through the command.
const COMMAND_EVERY: usize = 6;

/// The entries of a valid `paper.ssp`, written once per test binary.
fn valid_entries() -> &'static Vec<(String, Vec<u8>)> {
    static ENTRIES: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    ENTRIES.get_or_init(|| {
        fmu_dir();
        let dir =
            Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ssp-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let archive = dir.join("paper.ssp");
        let scenario = workspace().join("examples/paper.toml");
        let out = common::pamsim(&[
            "ssp".as_ref(),
            scenario.as_os_str(),
            "--out".as_ref(),
            archive.as_os_str(),
        ]);
        assert_eq!(out.code, 0, "{}", out.stderr);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&archive).unwrap()).unwrap();
        let entries = (0..zip.len())
            .map(|i| {
                let mut file = zip.by_index(i).unwrap();
                let mut bytes = Vec::new();
                std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
                (file.name().to_owned(), bytes)
            })
            .collect();
        std::fs::remove_dir_all(&dir).unwrap();
        entries
    })
}

fn zip_bytes(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.ssp");
    let refs: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    write_zip(&path, &refs);
    std::fs::read(&path).unwrap()
}

struct Draw(ChaCha8Rng);

impl Draw {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }

    fn word(&mut self) -> String {
        (0..1 + self.below(8))
            .map(|_| (b'a' + self.below(26) as u8) as char)
            .collect::<String>()
            + "_x"
    }
}

/// One malformed SSP: its bytes and what its one-line error must contain (besides the archive's
/// path).
struct Case {
    category: &'static str,
    bytes: Vec<u8>,
    expect: Option<String>,
}

fn text_of(entries: &[(String, Vec<u8>)], name: &str) -> String {
    String::from_utf8(entries.iter().find(|(n, _)| n == name).unwrap().1.clone()).unwrap()
}

fn with_text(entries: &[(String, Vec<u8>)], name: &str, text: String) -> Vec<(String, Vec<u8>)> {
    entries
        .iter()
        .map(|(n, d)| {
            if n == name {
                (n.clone(), text.clone().into_bytes())
            } else {
                (n.clone(), d.clone())
            }
        })
        .collect()
}

/// Every `attr="value"` span of `text`, as (start of the value, end of the value).
fn attribute_values(text: &str, attr: &str) -> Vec<(usize, usize)> {
    let key = format!("{attr}=\"");
    text.match_indices(&key)
        .map(|(at, _)| {
            let start = at + key.len();
            (start, start + text[start..].find('"').unwrap())
        })
        .collect()
}

fn replace_span(text: &str, (start, end): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..start], &text[end..])
}

const SSD: &str = "SystemStructure.ssd";
const SSV: &str = "resources/parameters.ssv";

fn draw_case(category: &'static str, d: &mut Draw) -> Case {
    let valid = valid_entries();
    let ssd = text_of(valid, SSD);
    let case = |bytes, expect: Option<&str>| Case {
        category,
        bytes,
        expect: expect.map(str::to_owned),
    };
    match category {
        "not a zip" => {
            let mut bytes: Vec<u8> = (0..d.below(2000)).map(|_| d.0.next_u64() as u8).collect();
            if bytes.first() == Some(&b'P') {
                bytes[0] = b'Q';
            }
            case(bytes, Some("not an SSP archive"))
        }
        "truncated" => {
            let bytes = zip_bytes(valid);
            let len = d.below(bytes.len());
            // A cut can leave the end record of an embedded FMU last, so the message varies.
            case(bytes[..len].to_vec(), None)
        }
        "no SystemStructure.ssd" => {
            let rest: Vec<_> = valid
                .iter()
                .filter(|(n, _)| n != SSD && d.below(3) > 0)
                .cloned()
                .collect();
            case(
                zip_bytes(&rest),
                Some("no SystemStructure.ssd in the package"),
            )
        }
        "XML error" => {
            let (file, text) = if d.below(2) == 0 {
                (SSD, ssd)
            } else {
                (SSV, text_of(valid, SSV))
            };
            let body = text.find("?>").unwrap() + 2;
            let mut at = body + d.below(text.len() - body);
            while !text.is_char_boundary(at) {
                at += 1;
            }
            let broken = format!(
                "{}{}{}",
                &text[..at],
                // A control character (not allowed anywhere in XML 1.0) ends up quoted in the parser's message, which must still
                // come out as one printable line.
                d.pick(&["&", "<", "&amp", "</", "\u{3}", "\u{1b}[2J"]),
                &text[at..]
            );
            case(
                zip_bytes(&with_text(valid, file, broken)),
                Some(&format!("{file}: not well-formed XML")),
            )
        }
        "unknown connector" => {
            let attr = d.pick(&[
                "startElement",
                "startConnector",
                "endElement",
                "endConnector",
            ]);
            let spans = attribute_values(&ssd, attr);
            let span = spans[d.below(spans.len())];
            let broken = replace_span(&ssd, span, &d.word());
            case(
                zip_bytes(&with_text(valid, SSD, broken)),
                Some("SystemStructure.ssd: connection "),
            )
        }
        "missing resource" => {
            let fmus: Vec<&str> = valid
                .iter()
                .map(|(n, _)| n.as_str())
                .filter(|n| n.ends_with(".fmu"))
                .collect();
            let gone = d.pick(&[fmus[0], fmus[1], fmus[2], SSV]);
            if d.below(2) == 0 {
                let rest: Vec<_> = valid.iter().filter(|(n, _)| n != gone).cloned().collect();
                case(
                    zip_bytes(&rest),
                    Some(&format!("SystemStructure.ssd: no {gone} in the package")),
                )
            } else {
                let spans = attribute_values(&ssd, "source");
                let other = format!("resources/{}.fmu", d.word());
                let broken = replace_span(&ssd, spans[d.below(spans.len())], &other);
                case(
                    zip_bytes(&with_text(valid, SSD, broken)),
                    Some(&format!("no {other} in the package")),
                )
            }
        }
        "wrong parameter type" => {
            let ssv = text_of(valid, SSV);
            let (element, value) =
                d.pick(&[("Integer", "3"), ("Boolean", "true"), ("String", "heavy")]);
            let broken = ssv.replacen(
                "<ssv:Real value=\"0.0\"/>",
                &format!("<ssv:{element} value=\"{value}\"/>"),
                1,
            );
            assert_ne!(broken, ssv, "the set holds plant.load = 0.0");
            let expect = format!(
                "{SSV}: parameter \"plant.load\" is an ssv:{element}, but plant.load is of type Real"
            );
            case(zip_bytes(&with_text(valid, SSV, broken)), Some(&expect))
        }
        "path leaves the archive" => {
            let outside = d.pick(&[
                "../PamPlant.fmu",
                "/tmp/PamPlant.fmu",
                "resources/../../x.fmu",
                "file:///tmp/x.fmu",
                "../p.ssv",
            ]);
            match d.below(3) {
                0 => {
                    let mut entries = valid.clone();
                    entries.push((format!("../{}", d.word()), b"x".to_vec()));
                    case(zip_bytes(&entries), Some("leaves the package"))
                }
                _ => {
                    let spans = attribute_values(&ssd, "source");
                    let broken = replace_span(&ssd, spans[d.below(spans.len())], outside);
                    let expect =
                        format!("SystemStructure.ssd: the path \"{outside}\" leaves the package");
                    case(zip_bytes(&with_text(valid, SSD, broken)), Some(&expect))
                }
            }
        }
        other => unreachable!("{other}"),
    }
}

const CATEGORIES: [&str; 8] = [
    "not a zip",
    "truncated",
    "no SystemStructure.ssd",
    "XML error",
    "unknown connector",
    "missing resource",
    "wrong parameter type",
    "path leaves the archive",
];

/// The library contract: a one-line error naming the archive, containing `expect`.
fn library_refuses(path: &Path, case: &Case) -> Result<(), String> {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        ssp::open(path, ssp::Options::default())
    }));
    let message = match outcome {
        Err(_) => return Err("panicked".into()),
        Ok(Ok(_)) => return Err("accepted".into()),
        Ok(Err(e)) => e.to_string(),
    };
    if message.chars().any(char::is_control) {
        return Err(format!("not one printable line: {message:?}"));
    }
    if !message.starts_with(&path.display().to_string()) {
        return Err(format!("does not name the archive first: {message}"));
    }
    match &case.expect {
        Some(part) if !message.contains(part.as_str()) => {
            Err(format!("expected {part:?} in: {message}"))
        }
        _ => Ok(()),
    }
}

/// The command contract: exit 2, one line `error: ARCHIVE...`, no CSV, no temporary files.
fn command_refuses(dir: &Path, path: &Path) -> Result<(), String> {
    let tmp = tempfile::tempdir().unwrap();
    let csv = dir.join("out.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_pamsim"))
        .arg("run")
        .arg(path)
        .arg("--out")
        .arg(&csv)
        .env("TMPDIR", tmp.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    if out.status.code() != Some(BAD_INPUT)
        || lines.len() != 1
        || !lines[0].starts_with(&format!("error: {}", path.display()))
        || csv.exists()
        || !left.is_empty()
        || !common::leftovers(dir).is_empty()
    {
        return Err(format!(
            "exit {:?}, {} temporary file(s) left, csv {}: {stderr}",
            out.status.code(),
            left.len(),
            csv.exists()
        ));
    }
    Ok(())
}

#[test]
fn malformed_ssps_get_one_line_naming_the_file_and_no_output() {
    let mut d = Draw(ChaCha8Rng::seed_from_u64(13));
    let dir = tempfile::tempdir().unwrap();
    let mut tally: BTreeMap<&str, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut commands = 0;
    for n in 0..CASES {
        for category in CATEGORIES {
            let case = draw_case(category, &mut d);
            let path = dir.path().join(format!("case{n}.ssp"));
            std::fs::write(&path, &case.bytes).unwrap();
            if let Err(why) = library_refuses(&path, &case) {
                failures.push(format!("{category} #{n}: {why}"));
            }
            if n % COMMAND_EVERY == 0 {
                commands += 1;
                if let Err(why) = command_refuses(dir.path(), &path) {
                    failures.push(format!("{category} #{n} (command): {why}"));
                }
            }
            *tally.entry(case.category).or_default() += 1;
            std::fs::remove_file(&path).unwrap();
        }
    }
    println!(
        "malformed SSPs: {} cases, {commands} through the command",
        tally.values().sum::<usize>()
    );
    for (category, count) in &tally {
        println!("  {category}: {count}");
    }
    assert!(
        failures.is_empty(),
        "{} failure(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The hand-written nested system with its FMUs, as a folder.
fn nested(dir: &Path) -> PathBuf {
    let folder = dir.join("nested");
    std::fs::create_dir_all(folder.join("resources")).unwrap();
    let src = workspace().join("tests/ssp/nested");
    std::fs::copy(
        src.join("SystemStructure.ssd"),
        folder.join("SystemStructure.ssd"),
    )
    .unwrap();
    for file in ["rig.ssv", "names.ssm"] {
        std::fs::copy(
            src.join("resources").join(file),
            folder.join("resources").join(file),
        )
        .unwrap();
    }
    for fmu in ["PamReference.fmu", "NdotsController.fmu", "PamPlant.fmu"] {
        std::fs::copy(fmu_dir().join(fmu), folder.join("resources").join(fmu)).unwrap();
    }
    folder
}

#[test]
fn what_pamsim_cannot_honour_is_refused_with_the_element_named() {
    let dir = tempfile::tempdir().unwrap();
    let folder = nested(dir.path());
    let ssd_path = folder.join("SystemStructure.ssd");
    let original = std::fs::read_to_string(&ssd_path).unwrap();
    assert!(
        ssp::open(&folder, ssp::Options::default()).is_ok(),
        "the unchanged system opens"
    );
    let cases: [(&str, &str, &str); 8] = [
        (
            r#"<ssc:LinearTransformation factor="1" offset="0"/>"#,
            r#"<ssc:LinearTransformation factor="1000" offset="0"/>"#,
            "connection controller.p_cmd -> plant.p_cmd: a ssc:LinearTransformation other than the identity",
        ),
        (
            r#"<ssc:Unit name="metre"><ssc:BaseUnit m="1"/></ssc:Unit>"#,
            r#"<ssc:Unit name="metre"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>"#,
            "a unit conversion from m to metre",
        ),
        (
            r#"source="./resources/PamPlant.fmu" implementation="CoSimulation""#,
            r#"source="./resources/PamPlant.fmu" implementation="ModelExchange""#,
            "implementation=\"ModelExchange\"",
        ),
        (
            r#"type="application/x-fmu-sharedlibrary" source="resources/NdotsController.fmu""#,
            r#"type="application/x-ssp-definition" source="resources/NdotsController.fmu""#,
            "of type application/x-ssp-definition",
        ),
        (
            "<ssd:Annotations>\n      <ssc:Annotation",
            "<ssd:SignalDictionaries/><ssd:Annotations>\n      <ssc:Annotation",
            "<ssd:SignalDictionaries> (signal dictionaries)",
        ),
        (
            r#"<ssv:Parameter name="K10"><ssv:Real value="17845"/></ssv:Parameter>"#,
            r#"<ssv:Parameter name="K10"><ssv:Enumeration value="high"/></ssv:Parameter>"#,
            "parameter \"K10\": an <ssv:Enumeration> value",
        ),
        (
            r#"version="1.0" name="bench""#,
            r#"version="3.0" name="bench""#,
            "version \"3.0\" of <ssd:SystemStructureDescription>",
        ),
        (
            r#"<ssd:Connection startElement="rig" startConnector="position" endConnector="position"/>"#,
            r#"<ssd:Connection startElement="rig" startConnector="position" endConnector="position"/>
      <ssd:Connection startElement="rig" startConnector="position" endElement="reference" endConnector="y_ref"/>"#,
            "joins two sources",
        ),
    ];
    for (from, to, expect) in cases {
        assert!(original.contains(from), "{from}");
        std::fs::write(&ssd_path, original.replacen(from, to, 1)).unwrap();
        let message = ssp::open(&folder, ssp::Options::default())
            .unwrap_err()
            .to_string();
        assert!(!message.contains('\n'), "{message}");
        assert!(
            message.starts_with(&format!("{}: SystemStructure.ssd: ", folder.display())),
            "{message}"
        );
        assert!(
            message.contains(expect),
            "expected {expect:?} in: {message}"
        );
    }
}

/// SSP's packaging allows compression methods 0 (store) and 8 (deflate) only, and no
/// encryption, for every entry; and each entry is held to the bounds of an FMU archive on one
/// entry (its size, its ratio). Each such package is refused when it is opened, with the entry
/// and the rule named, whether the SSD refers to the entry or not: a PPMd entry (98) would make
/// the zip crate take up to 256 MiB before a byte is read, and a bomb or an entry whose header
/// declares too few bytes would be inflated into memory. Through `pamsim run` each exits with 2
/// and one line, leaving nothing behind.
#[test]
fn zip_methods_ssp_does_not_allow_encryption_bombs_and_lying_sizes_are_refused() {
    let entries = valid_entries();
    let bytes = zip_bytes(entries);
    let index_of = |name: &str| entries.iter().position(|(n, _)| n == name).unwrap();
    let ssd = index_of("SystemStructure.ssd");
    let fmu = entries
        .iter()
        .position(|(n, _)| n.ends_with(".fmu"))
        .unwrap();
    let fmu_name = entries[fmu].0.rsplit('/').next().unwrap().to_owned();
    let patched = |index: usize, at: (usize, usize), value: &[u8]| {
        let mut b = bytes.clone();
        common::patch_entry(&mut b, index, at, value);
        b
    };
    let mut cases = Vec::new();
    for (index, name) in [(ssd, "SystemStructure.ssd"), (fmu, fmu_name.as_str())] {
        for method in [9u16, 12, 14, 93, 98] {
            cases.push(Case {
                category: "compression method",
                bytes: patched(index, common::METHOD, &method.to_le_bytes()),
                expect: Some(format!(
                    "{name}\" is compressed with {}: SSP allows only methods 0 (store) and 8 \
                     (deflate)",
                    zip::CompressionMethod::name_from_u16(method)
                )),
            });
        }
        let mut encrypted = bytes.clone();
        common::mark_encrypted(&mut encrypted, index);
        cases.push(Case {
            category: "encryption",
            bytes: encrypted,
            expect: Some(format!("{name}\" is encrypted, which SSP does not allow")),
        });
    }
    // 16 MiB of zeros deflate about 1000 times, past the ratio an FMU archive is held to.
    let mut bomb = entries.clone();
    bomb.push(("extra/org.example/zeros.bin".into(), vec![0; 16 << 20]));
    cases.push(Case {
        category: "bomb",
        bytes: zip_bytes(&bomb),
        expect: Some(format!("more than {} times", fmi_cosim::archive::MAX_RATIO)),
    });
    // One byte past the most an FMU archive may hold once extracted.
    let past = fmi_cosim::archive::MAX_TOTAL_SIZE + 1;
    let mut huge = bytes.clone();
    common::declare_size(&mut huge, fmu, u32::try_from(past).unwrap());
    cases.push(Case {
        category: "declared size",
        bytes: huge,
        expect: Some(format!(
            "{fmu_name}\" declares {past} bytes, more than {}",
            fmi_cosim::archive::MAX_TOTAL_SIZE
        )),
    });
    let mut lying = bytes.clone();
    common::declare_size(&mut lying, ssd, 100);
    cases.push(Case {
        category: "declared size",
        bytes: lying,
        expect: Some("SystemStructure.ssd\" inflates past the 100 bytes it declares".into()),
    });
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (n, case) in cases.iter().enumerate() {
        let path = dir.path().join(format!("case{n}.ssp"));
        std::fs::write(&path, &case.bytes).unwrap();
        if let Err(why) = library_refuses(&path, case) {
            failures.push(format!("{} #{n}: {why}", case.category));
        }
        if let Err(why) = command_refuses(dir.path(), &path) {
            failures.push(format!("{} #{n} (command): {why}", case.category));
        }
        std::fs::remove_file(&path).unwrap();
    }
    assert!(
        failures.is_empty(),
        "{} failure(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
    println!(
        "{} refused packages, each through the command too",
        cases.len()
    );
}
