//! Extraction of an FMU archive (or copy of an unpacked FMU folder) within bounds.
//!
//! Every entry is checked before the first byte is written: its name must stay inside the
//! extraction folder (no absolute path or drive letter, no `..`, no NUL), it must be a regular
//! file or a folder (no symbolic link, device, FIFO or socket), stored or deflated and not
//! encrypted (the only ZIP methods FMI allows), and the archive must hold at
//! most [`MAX_ENTRIES`] entries declaring at most [`MAX_TOTAL_SIZE`] bytes in all, none larger
//! than [`MAX_RATIO`] times its compressed size. While writing, an entry that inflates past the
//! size it declared is cut at that size plus one byte and refused, so an archive that lies about
//! its sizes writes at most [`MAX_TOTAL_SIZE`] + [`MAX_ENTRIES`] bytes before it is refused.
//! The SSP reader holds every entry of an `.ssp` archive to the same methods and to the bounds on
//! one entry (SSP's packaging states the same ZIP rules as FMI).
//!
//! The loader extracts an FMU with [`extract_platforms`]: every entry is checked as above, but
//! of the files under `binaries/` only those of the host's platform folders are written (the
//! other platforms' folders are made, empty, so the FMU's platforms can still be listed). An FMU
//! built for several platforms then costs one binary to extract, not all of them; the entries
//! not written are never inflated, so they cannot write past their declared sizes either.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Component, Path, PathBuf};

use crate::error::FmuProblem;
use crate::loader::one_line;

/// Most entries (files and folders) an FMU may hold; the project's FMUs hold 3 each.
pub const MAX_ENTRIES: usize = 10_000;
/// Most bytes an FMU may hold once extracted, in all: 1 GiB, over 500 times the largest FMU of
/// the project (NdotsController, 1.9 MB extracted: its binary carries an SDP solver and LAPACK).
pub const MAX_TOTAL_SIZE: u64 = 1 << 30;
/// Largest ratio of extracted to compressed size of one entry. The project's entries deflate
/// by at most 7.7 (binaries and model descriptions alike); a run of zeros, the stuff of zip
/// bombs, by about 1000.
pub const MAX_RATIO: u64 = 200;
/// Entries up to this size are not held to [`MAX_RATIO`]: a small file of blanks compresses
/// far, and cannot make a bomb within [`MAX_ENTRIES`] and [`MAX_TOTAL_SIZE`].
pub const RATIO_EXEMPT_SIZE: u64 = 1 << 20;

/// The buffer an archive is read through and an entry written through. With the default 8 KiB
/// of `std::io::copy`, extracting NdotsController (1.9 MB) took about 450 reads and 400 writes.
const IO_BUFFER: usize = 256 * 1024;

/// Unix file type bits of a mode, and the two types an FMU may hold.
const S_IFMT: u32 = 0o170_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;

/// One checked entry: where it goes and how many bytes it may write.
struct Planned {
    index: usize,
    name: String,
    target: PathBuf,
    folder: bool,
    size: u64,
    /// A binary of another platform: only its folder is made.
    skipped: bool,
}

/// Extracts the zip archive at `path` into `dest` after checking every entry (see the module).
pub fn extract(path: &Path, dest: &Path) -> Result<(), FmuProblem> {
    extract_filtered(path, dest, None)
}

/// Like [`extract`], but of the files under `binaries/<folder>/` writes only those whose
/// `<folder>` is one of `platforms` (the other folders are made, empty).
pub fn extract_platforms(path: &Path, dest: &Path, platforms: &[&str]) -> Result<(), FmuProblem> {
    extract_filtered(path, dest, Some(platforms))
}

fn extract_filtered(
    path: &Path,
    dest: &Path,
    platforms: Option<&[&str]>,
) -> Result<(), FmuProblem> {
    let file = std::fs::File::open(path).map_err(|e| FmuProblem::Io(e.to_string()))?;
    let mut archive = zip::ZipArchive::new(BufReader::with_capacity(IO_BUFFER, file))
        .map_err(|e| FmuProblem::NotZip(one_line(&e.to_string())))?;
    let plan = plan(&mut archive, dest, platforms)?;
    for entry in &plan {
        write_entry(&mut archive, entry)?;
    }
    Ok(())
}

/// Whether the file at `relative` is a binary of a platform folder not in `platforms`:
/// `binaries/<folder>/...` with `<folder>` not listed.
fn other_platform(relative: &Path, platforms: &[&str]) -> bool {
    let mut parts = relative.components();
    match (parts.next(), parts.next(), parts.next()) {
        (Some(Component::Normal(top)), Some(Component::Normal(folder)), Some(_)) => {
            top == "binaries" && !platforms.iter().any(|p| folder == *p)
        }
        _ => false,
    }
}

/// Checks every entry of `archive` and says where each goes, and whether it is written
/// (`platforms`: see [`extract_platforms`]); writes nothing.
fn plan<R: Read + std::io::Seek>(
    archive: &mut zip::ZipArchive<R>,
    dest: &Path,
    platforms: Option<&[&str]>,
) -> Result<Vec<Planned>, FmuProblem> {
    entry_count(archive.len()).map_err(refused)?;
    let mut sizes = Sizes::default();
    let mut plan = Vec::with_capacity(archive.len());
    for index in 0..archive.len() {
        let entry = archive
            .by_index_raw(index)
            .map_err(|e| FmuProblem::NotZip(one_line(&e.to_string())))?;
        let name = entry.name().to_owned();
        let kind = entry.unix_mode().map_or(0, |mode| mode & S_IFMT);
        if entry.is_symlink() || (kind != 0 && kind != S_IFREG && kind != S_IFDIR) {
            return Err(refused(format!(
                "entry \"{}\" is not a regular file or folder",
                escaped(&name)
            )));
        }
        zip_rules(&entry, "FMI").map_err(refused)?;
        let Some(relative) = entry
            .enclosed_name()
            .filter(|p| relative_name(&name) && inside(p))
        else {
            return Err(refused(format!(
                "entry \"{}\" leaves the extraction folder",
                escaped(&name)
            )));
        };
        let size = entry.size();
        sizes.admit(&entry).map_err(refused)?;
        let folder = entry.is_dir();
        let skipped = !folder && platforms.is_some_and(|p| other_platform(&relative, p));
        plan.push(Planned {
            index,
            name,
            target: dest.join(relative),
            folder,
            size,
            skipped,
        });
    }
    Ok(plan)
}

/// Whether an archive of `entries` entries stays within [`MAX_ENTRIES`].
pub(crate) fn entry_count(entries: usize) -> Result<(), String> {
    if entries > MAX_ENTRIES {
        return Err(format!(
            "{entries} entries, more than the {MAX_ENTRIES} allowed"
        ));
    }
    Ok(())
}

/// The ZIP rules that FMI's "FMU Distribution" and SSP's packaging share, named by `standard`
/// in the message: method 0 (store) or 8 (deflate), no encryption. The zip crate reads more
/// methods (the `fmi` crate turns them on), and PPMd, say, takes as much memory as an entry's
/// header asks for, up to 256 MiB, before a byte is read.
pub(crate) fn zip_rules<R: Read>(
    entry: &zip::read::ZipFile<'_, R>,
    standard: &str,
) -> Result<(), String> {
    let method = entry.compression();
    if !matches!(
        method,
        zip::CompressionMethod::Stored | zip::CompressionMethod::Deflated
    ) {
        return Err(format!(
            "entry \"{}\" is compressed with {method}: {standard} allows only methods 0 (store) \
             and 8 (deflate)",
            escaped(entry.name())
        ));
    }
    if entry.encrypted() {
        return Err(format!(
            "entry \"{}\" is encrypted, which {standard} does not allow",
            escaped(entry.name())
        ));
    }
    Ok(())
}

/// The declared sizes of an archive's entries so far, held to [`MAX_TOTAL_SIZE`] in all and
/// [`MAX_RATIO`] each.
#[derive(Debug, Default)]
pub(crate) struct Sizes {
    total: u64,
}

impl Sizes {
    /// Adds `entry`, or says which bound it breaks.
    pub(crate) fn admit<R: Read>(
        &mut self,
        entry: &zip::read::ZipFile<'_, R>,
    ) -> Result<(), String> {
        self.total = self.total.saturating_add(entry.size());
        if self.total > MAX_TOTAL_SIZE {
            return Err(format!("more than {MAX_TOTAL_SIZE} bytes once extracted"));
        }
        one_entry(entry)
    }
}

/// Whether one entry keeps to [`MAX_TOTAL_SIZE`] and to [`MAX_RATIO`] times its compressed size.
pub(crate) fn one_entry<R: Read>(entry: &zip::read::ZipFile<'_, R>) -> Result<(), String> {
    let size = entry.size();
    if size > MAX_TOTAL_SIZE {
        return Err(format!(
            "entry \"{}\" declares {size} bytes, more than {MAX_TOTAL_SIZE}",
            escaped(entry.name())
        ));
    }
    if size > RATIO_EXEMPT_SIZE && size / entry.compressed_size().max(1) > MAX_RATIO {
        return Err(format!(
            "entry \"{}\" inflates {} bytes to {size}, more than {MAX_RATIO} times",
            escaped(entry.name()),
            entry.compressed_size()
        ));
    }
    Ok(())
}

/// Writes one checked entry, at most its declared size.
fn write_entry<R: Read + std::io::Seek>(
    archive: &mut zip::ZipArchive<R>,
    entry: &Planned,
) -> Result<(), FmuProblem> {
    let io = |e: std::io::Error| {
        FmuProblem::Io(format!("cannot extract \"{}\": {e}", escaped(&entry.name)))
    };
    if entry.folder {
        return std::fs::create_dir_all(&entry.target).map_err(io);
    }
    if let Some(parent) = entry.target.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    if entry.skipped {
        return Ok(());
    }
    let mut file = archive
        .by_index(entry.index)
        .map_err(|e| FmuProblem::NotZip(one_line(&e.to_string())))?;
    // `create_new`: a second entry of the same name is refused, and nothing is followed.
    let out = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&entry.target)
        .map_err(io)?;
    // Copied through a large buffer: a binary of a few MB in a few dozen reads and writes.
    let limit = read_limit(entry.size);
    let buffer = usize::try_from(limit).map_or(IO_BUFFER, |n| n.min(IO_BUFFER));
    let mut out = BufWriter::with_capacity(buffer, out);
    let copied = std::io::copy(&mut (&mut file).take(limit), &mut out)
        .map_err(|e| FmuProblem::NotZip(one_line(&e.to_string())))?;
    out.flush().map_err(io)?;
    if copied > entry.size {
        return Err(refused(past_size(file.name(), entry.size)));
    }
    Ok(())
}

/// How many bytes of an entry declaring `size` to read: one more, the one that tells its header
/// lies (see [`past_size`]).
pub(crate) fn read_limit(size: u64) -> u64 {
    size.saturating_add(1)
}

/// Why an entry that gave more than [`read_limit`]`(size) - 1` bytes is refused.
pub(crate) fn past_size(name: &str, size: u64) -> String {
    format!(
        "entry \"{}\" inflates past the {size} bytes it declares",
        escaped(name)
    )
}

/// Whether an entry name is relative and never steps up: no leading `/` or `\\`, no drive
/// letter, no `..` between separators (either `/` or `\\`). The zip crate's own check turns
/// `/etc/x` into `etc/x` and accepts `a/../b`; an FMU needs neither.
fn relative_name(name: &str) -> bool {
    let bytes = name.as_bytes();
    let absolute =
        bytes.first().is_some_and(|b| *b == b'/' || *b == b'\\') || bytes.get(1) == Some(&b':');
    !absolute && !name.split(['/', '\\']).any(|part| part == "..")
}

/// Whether a relative path stays below its folder: only normal components, at least one.
fn inside(path: &Path) -> bool {
    path.components().next().is_some()
        && path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// Copies an unpacked FMU folder `from` into `to` under the same rules as an archive: regular
/// files and folders only (a symbolic link is refused, not followed), within [`MAX_ENTRIES`] and
/// [`MAX_TOTAL_SIZE`], all checked before the first file is copied.
pub fn copy_folder(from: &Path, to: &Path) -> Result<(), FmuProblem> {
    let io = |e: std::io::Error| FmuProblem::Io(format!("cannot copy the folder: {e}"));
    let mut entries = Vec::new();
    let mut total = 0;
    scan(from, Path::new(""), &mut entries, &mut total)?;
    for (relative, folder) in &entries {
        let target = to.join(relative);
        if *folder {
            std::fs::create_dir_all(&target).map_err(io)?;
        } else {
            std::fs::copy(from.join(relative), &target).map_err(io)?;
        }
    }
    Ok(())
}

/// Lists the entries below `from.join(relative)` (path, is a folder), parents first, refusing
/// what [`copy_folder`] refuses.
fn scan(
    from: &Path,
    relative: &Path,
    entries: &mut Vec<(PathBuf, bool)>,
    total: &mut u64,
) -> Result<(), FmuProblem> {
    let io = |e: std::io::Error| FmuProblem::Io(format!("cannot copy the folder: {e}"));
    for entry in std::fs::read_dir(from.join(relative)).map_err(io)? {
        let entry = entry.map_err(io)?;
        let kind = entry.file_type().map_err(io)?;
        let name = relative.join(entry.file_name());
        if entries.len() >= MAX_ENTRIES {
            return Err(refused(format!("more than {MAX_ENTRIES} entries")));
        }
        if kind.is_dir() {
            entries.push((name.clone(), true));
            scan(from, &name, entries, total)?;
        } else if kind.is_file() {
            *total = total.saturating_add(entry.metadata().map_err(io)?.len());
            if *total > MAX_TOTAL_SIZE {
                return Err(refused(format!("more than {MAX_TOTAL_SIZE} bytes")));
            }
            entries.push((name, false));
        } else {
            let shown = crate::error::shown(&name);
            return Err(refused(format!(
                "\"{shown}\" is not a regular file or folder"
            )));
        }
    }
    Ok(())
}

fn refused(reason: String) -> FmuProblem {
    FmuProblem::Refused(reason)
}

/// An entry name for a one-line message.
fn escaped(name: &str) -> String {
    crate::error::shown(Path::new(name))
}
