//! `cargo run --release -p fmu-pack [-- [--platforms linux64,win64] <modelIdentifier>...]`: builds
//! the FMU crates of the workspace (those with `[package.metadata.fmu] model-identifier`) in release
//! mode and writes `target/fmu/<modelIdentifier>.fmu` (FMI 2.0) and `target/fmu3/<modelIdentifier>.fmu`
//! (FMI 3.0) for each, with `modelDescription.xml` (the copy kept in `modelDescription/` or
//! `modelDescription/fmi3/`), a binary per platform (linux64 / `x86_64-linux` by default, win64 /
//! `x86_64-windows` cross-built by [`win64`]; one binary exports both APIs) and
//! `documentation/index.html` (the variable table read from the model description, and the crate's
//! `documentation.html`).
//!
//! A binary that needs a shared library beyond the C runtime (Linux) or the Windows system DLLs is
//! refused: an FMU must load on a machine that has none of the build's libraries.
//!
//! Without `--platforms`, the list in `$PAM_FMU_PLATFORMS`, else linux64 only.
//!
//! `fmu-pack --win64-cargo SUBCOMMAND [ARGS]` runs the win64 toolchain's cargo (for the test
//! executables run under Wine). `fmu-pack --win64-pamsim` builds what the win64 pack builds (the
//! FMU DLLs and pamsim.exe, in one cargo run) and prints the path of pamsim.exe.

#![forbid(unsafe_code)]

mod fmi3;

use std::error::Error;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod win64;

/// Shared libraries every Linux machine has; an FMU binary may need these and nothing else.
const C_RUNTIME: &[&str] = &[
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "libpthread.so.0",
    "libdl.so.2",
    "ld-linux-x86-64.so.2",
];

type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// The platforms to pack when `--platforms` is not given (default: linux64), so that every run of
/// the packer inside the test command packs what the test command asks for.
const PLATFORMS_VAR: &str = "PAM_FMU_PLATFORMS";

/// One FMU crate of the workspace.
struct FmuCrate {
    package: String,
    lib_name: String,
    model_identifier: String,
    dir: PathBuf,
}

struct Workspace {
    root: PathBuf,
    target: PathBuf,
    fmus: Vec<FmuCrate>,
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn workspace() -> Result<Workspace> {
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .output()?;
    if !out.status.success() {
        return Err(format!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let text = |v: &serde_json::Value| v.as_str().map(str::to_owned);
    let mut fmus = Vec::new();
    for pkg in meta["packages"]
        .as_array()
        .ok_or("cargo metadata: no packages")?
    {
        let Some(id) = text(&pkg["metadata"]["fmu"]["model-identifier"]) else {
            continue;
        };
        let lib = pkg["targets"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|t| {
                t["kind"]
                    .as_array()
                    .is_some_and(|k| k.iter().any(|k| k == "cdylib"))
            })
            .and_then(|t| text(&t["name"]))
            .ok_or_else(|| format!("package for {id} has no cdylib target"))?;
        let manifest = PathBuf::from(text(&pkg["manifest_path"]).ok_or("no manifest path")?);
        fmus.push(FmuCrate {
            package: text(&pkg["name"]).ok_or("package without a name")?,
            lib_name: lib.replace('-', "_"),
            model_identifier: id,
            dir: manifest
                .parent()
                .ok_or("manifest has no folder")?
                .to_owned(),
        });
    }
    fmus.sort_by(|a, b| a.model_identifier.cmp(&b.model_identifier));
    Ok(Workspace {
        root: PathBuf::from(text(&meta["workspace_root"]).ok_or("no workspace root")?),
        target: PathBuf::from(text(&meta["target_directory"]).ok_or("no target directory")?),
        fmus,
    })
}

/// Refuses a binary that needs a shared library beyond the C runtime.
fn check_needed(so: &Path, data: &[u8]) -> Result<()> {
    use object::read::elf::{Dyn, ElfFile64, FileHeader};
    let elf = ElfFile64::<object::Endianness>::parse(data)?;
    let endian = elf.endian();
    let header = elf.elf_header();
    let sections = header.sections(endian, data)?;
    let Some((dynamic, strtab)) = sections.dynamic(endian, data)? else {
        return Err(format!("{}: no dynamic section", so.display()).into());
    };
    let strings = sections.strings(endian, data, strtab)?;
    for entry in dynamic {
        if entry.tag32(endian) == Some(object::elf::DT_NEEDED) {
            let name = String::from_utf8_lossy(entry.string(endian, strings)?).into_owned();
            if !C_RUNTIME.contains(&name.as_str()) {
                return Err(format!(
                    "{} needs {name}, which a machine without the build's libraries lacks; link it statically",
                    so.display()
                )
                .into());
            }
        }
    }
    Ok(())
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: the variables of the model description and the crate's equations.
fn documentation(xml: &str, equations: &str) -> Result<String> {
    let doc = roxmltree::Document::parse(xml)?;
    let root = doc.root_element();
    let name = root.attribute("modelName").unwrap_or("?");
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #999;padding:2px 6px;text-align:left}}</style></head><body>\n\
         <h1>{0}</h1>\n<p>{1}</p>\n{2}\n<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>causality</th>\
         <th>variability</th><th>type</th><th>unit</th><th>start</th><th>min</th><th>max</th>\
         <th>description</th></tr>\n",
        escape(name),
        escape(root.attribute("description").unwrap_or("")),
        equations
    );
    let variables = root
        .children()
        .find(|n| n.has_tag_name("ModelVariables"))
        .ok_or("no ModelVariables")?;
    for var in variables.children().filter(|n| n.is_element()) {
        // FMI 2.0 nests the type element in a ScalarVariable; in FMI 3.0 the variable is the type element.
        let ty = if var.has_tag_name("ScalarVariable") {
            var.children()
                .find(|n| n.is_element())
                .ok_or("ScalarVariable without a type element")?
        } else {
            var
        };
        let attr = |n: roxmltree::Node, a: &str| escape(n.attribute(a).unwrap_or(""));
        html.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td></tr>\n",
            attr(var, "name"),
            attr(var, "causality"),
            attr(var, "variability"),
            ty.tag_name().name(),
            attr(ty, "unit"),
            attr(ty, "start"),
            attr(ty, "min"),
            attr(ty, "max"),
            attr(var, "description"),
        ));
    }
    html.push_str("</table>\n</body></html>\n");
    Ok(html)
}

/// A platform that the packer builds a binary for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    /// `linux64,win64`: comma-separated FMI 2.0 folder names.
    fn parse_list(list: &str) -> Result<Vec<Platform>> {
        list.split(',')
            .map(|name| match name.trim() {
                "linux64" => Ok(Platform::Linux64),
                win64::FOLDER => Ok(Platform::Win64),
                _ => Err(format!(
                    "unknown platform '{name}' (known: linux64, {})",
                    win64::FOLDER
                )
                .into()),
            })
            .collect()
    }

    /// The folder under `binaries/` (FMI 2.0 section 2.3, FMI 3.0 section 2.5.1.4) and the
    /// library's extension.
    fn folder(self, version: Fmi) -> (&'static str, &'static str) {
        match (self, version) {
            (Platform::Linux64, Fmi::V2) => ("linux64", "so"),
            (Platform::Linux64, Fmi::V3) => (fmi3::LINUX, "so"),
            (Platform::Win64, Fmi::V2) => (win64::FOLDER, "dll"),
            (Platform::Win64, Fmi::V3) => (fmi3::WINDOWS, "dll"),
        }
    }

    /// The checked bytes of an FMU crate's binary for this platform.
    fn binary(self, ws: &Workspace, fmu: &FmuCrate) -> Result<Vec<u8>> {
        let path = match self {
            Platform::Linux64 => ws
                .target
                .join("release")
                .join(format!("lib{}.so", fmu.lib_name)),
            Platform::Win64 => win64::library(ws, &fmu.lib_name),
        };
        let bytes = fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        match self {
            Platform::Linux64 => check_needed(&path, &bytes)?,
            Platform::Win64 => win64::check_imports(&path, &bytes)?,
        }
        Ok(bytes)
    }
}

/// The FMI version of an archive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fmi {
    V2,
    V3,
}

impl Fmi {
    /// Where the model description is kept and where the archive goes, below the workspace root
    /// and the target folder.
    fn folders(self) -> (&'static str, &'static str) {
        match self {
            Fmi::V2 => ("modelDescription", "fmu"),
            Fmi::V3 => (fmi3::DESCRIPTIONS, "fmu3"),
        }
    }
}

/// Writes the archive of `fmu` for `version` with the binaries of `platforms`; returns its path.
fn pack(
    ws: &Workspace,
    fmu: &FmuCrate,
    platforms: &[(Platform, Vec<u8>)],
    version: Fmi,
) -> Result<PathBuf> {
    let id = &fmu.model_identifier;
    let (descriptions, out) = version.folders();
    let xml_path = ws.root.join(descriptions).join(format!("{id}.xml"));
    let xml = fs::read_to_string(&xml_path).map_err(|e| format!("{}: {e}", xml_path.display()))?;
    let binaries: Vec<(String, &[u8])> = platforms
        .iter()
        .map(|(p, bytes)| {
            let (folder, ext) = p.folder(version);
            (format!("binaries/{folder}/{id}.{ext}"), bytes.as_slice())
        })
        .collect();
    let eq_path = fmu.dir.join("documentation.html");
    let equations =
        fs::read_to_string(&eq_path).map_err(|e| format!("{}: {e}", eq_path.display()))?;
    let html =
        documentation(&xml, &equations).map_err(|e| format!("{}: {e}", xml_path.display()))?;

    let out_dir = ws.target.join(out);
    fs::create_dir_all(&out_dir)?;
    let dest = out_dir.join(format!("{id}.fmu"));
    let partial = out_dir.join(format!(".{id}.fmu.partial"));
    {
        let mut zip = zip::ZipWriter::new(fs::File::create(&partial)?);
        // The binaries are stored, the text deflated (the two methods FMI allows). Every master
        // unpacks the binary at every load, and a binary only halves when deflated: inflating
        // the built-in scenario's three binaries took 6 ms of the 16 ms of a 0.6 s `pamsim run`,
        // and storing NdotsController's costs 1 MB of archive. The XML and HTML shrink 5-7 times
        // and take no time to inflate.
        let method = |m| zip::write::SimpleFileOptions::default().compression_method(m);
        let (deflated, stored) = (
            method(zip::CompressionMethod::Deflated),
            method(zip::CompressionMethod::Stored),
        );
        let entries = [("modelDescription.xml".to_owned(), xml.as_bytes(), deflated)]
            .into_iter()
            .chain(
                binaries
                    .iter()
                    .map(|(name, bytes)| (name.clone(), *bytes, stored)),
            )
            .chain([(
                "documentation/index.html".to_owned(),
                html.as_bytes(),
                deflated,
            )]);
        for (name, bytes, options) in entries {
            zip.start_file(name, options)?;
            zip.write_all(bytes)?;
        }
        zip.finish()?.sync_all()?;
    }
    fs::rename(&partial, &dest)?;
    Ok(dest)
}

fn run() -> Result<ExitCode> {
    let ws = workspace()?;
    let mut args = std::env::args().skip(1);
    let mut wanted = Vec::new();
    let mut platforms = match std::env::var(PLATFORMS_VAR) {
        Ok(list) => Platform::parse_list(&list).map_err(|e| format!("{PLATFORMS_VAR}: {e}"))?,
        Err(_) => vec![Platform::Linux64],
    };
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--platforms" => {
                platforms = Platform::parse_list(
                    &args
                        .next()
                        .ok_or("--platforms needs a list, such as linux64,win64")?,
                )?;
            }
            "--win64-pamsim" => {
                let every: Vec<&str> = ws.fmus.iter().map(|f| f.package.as_str()).collect();
                win64::build(&ws, &every)?;
                println!("{}", win64::pamsim_exe(&ws).display());
                return Ok(ExitCode::SUCCESS);
            }
            "--win64-cargo" => {
                let sub = args
                    .next()
                    .ok_or("--win64-cargo needs a cargo subcommand")?;
                let status = win64::cargo(&ws, &sub)?.args(args).status()?;
                return Ok(ExitCode::from(
                    u8::try_from(status.code().unwrap_or(1)).unwrap_or(1),
                ));
            }
            _ => wanted.push(arg),
        }
    }
    let selected: Vec<&FmuCrate> = ws
        .fmus
        .iter()
        .filter(|f| wanted.is_empty() || wanted.contains(&f.model_identifier))
        .collect();
    if let Some(unknown) = wanted
        .iter()
        .find(|w| !ws.fmus.iter().any(|f| &f.model_identifier == *w))
    {
        return Err(format!("no FMU crate has model identifier {unknown}").into());
    }
    // The whole workspace, not `-p` per FMU crate: cargo resolves dependency features per
    // selection, and a narrower selection would rebuild the dependency tree (LAPACK included)
    // with other features than `cargo build --workspace` uses.
    if platforms.contains(&Platform::Linux64) {
        let mut build = cargo();
        build.args(["build", "--release", "--workspace", "--lib"]);
        if !build.status()?.success() {
            return Err("cargo build of the FMU crates failed".into());
        }
    }
    if platforms.contains(&Platform::Win64) {
        win64::build(
            &ws,
            &selected
                .iter()
                .map(|f| f.package.as_str())
                .collect::<Vec<_>>(),
        )?;
    }
    for f in selected {
        let binaries = platforms
            .iter()
            .map(|&p| Ok((p, p.binary(&ws, f)?)))
            .collect::<Result<Vec<(Platform, Vec<u8>)>>>()?;
        for version in [Fmi::V2, Fmi::V3] {
            let dest = pack(&ws, f, &binaries, version)?;
            let size = fs::metadata(&dest)?.len();
            println!("{} ({} KiB)", dest.display(), size.div_ceil(1024));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("fmu-pack: {e}");
            ExitCode::FAILURE
        }
    }
}
