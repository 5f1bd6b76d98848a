//! The files of an SSP: a zip archive, an unpacked folder, or the folder of a lone `.ssd`; and
//! the resolution of the relative URIs that point into it.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use super::SspProblem;
use crate::archive;

/// Where the files of an SSP are.
pub(super) enum Package {
    /// A `.ssp` zip archive.
    Archive(zip::ZipArchive<File>),
    /// An unpacked SSP, or the folder of a lone `.ssd`.
    Folder(PathBuf),
}

impl Package {
    /// Opens `path`; for a lone `.ssd` also returns its file name, the SSD to read.
    pub(super) fn open(path: &Path) -> Result<(Package, Option<String>), SspProblem> {
        let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => SspProblem::NotFound,
            _ => SspProblem::Io(e.to_string()),
        })?;
        if meta.is_dir() {
            return Ok((Package::Folder(path.to_owned()), None));
        }
        // Opening a FIFO blocks until someone writes to it, and a device is no archive.
        if !meta.is_file() {
            return Err(SspProblem::Io("not a regular file or folder".into()));
        }
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ssd"))
        {
            let folder = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
                _ => PathBuf::from("."),
            };
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            return Ok((Package::Folder(folder), name));
        }
        let file = File::open(path).map_err(|e| SspProblem::Io(e.to_string()))?;
        let mut archive =
            zip::ZipArchive::new(file).map_err(|e| SspProblem::NotZip(one_line(&e.to_string())))?;
        // An entry that would unpack outside the folder makes the archive unsafe to unpack with
        // any tool, whether or not the SSD refers to it.
        if let Some(bad) = archive.file_names().find(|n| !inside(n)) {
            return Err(SspProblem::LeavesPackage {
                file: String::new(),
                path: bad.to_owned(),
            });
        }
        Self::check_entries(&mut archive)?;
        Ok((Package::Archive(archive), None))
    }

    /// Every entry of `archive`, referred to or not, under SSP's packaging rules (method 0 or 8,
    /// no encryption) and the bounds of an FMU archive on its entry count and on one entry (size
    /// and ratio), before a byte of any of them is inflated. Their total is not bounded: the
    /// reader inflates only the entries the SSD refers to, one at a time, and each FMU among them
    /// is extracted under the loader's own bound on its total.
    fn check_entries(archive: &mut zip::ZipArchive<File>) -> Result<(), SspProblem> {
        archive::entry_count(archive.len()).map_err(SspProblem::Refused)?;
        for index in 0..archive.len() {
            let entry = archive
                .by_index_raw(index)
                .map_err(|e| SspProblem::NotZip(one_line(&e.to_string())))?;
            archive::zip_rules(&entry, "SSP").map_err(SspProblem::Refused)?;
            archive::one_entry(&entry).map_err(SspProblem::Refused)?;
        }
        Ok(())
    }

    /// The bytes of `entry` (a resolved path); `referrer` names the file that asked for it.
    pub(super) fn read(&mut self, entry: &str, referrer: &str) -> Result<Vec<u8>, SspProblem> {
        let missing = || SspProblem::Missing {
            file: referrer.to_owned(),
            entry: entry.to_owned(),
        };
        match self {
            Package::Archive(archive) => {
                let mut file = archive.by_name(entry).map_err(|_| missing())?;
                if file.is_dir() {
                    return Err(missing());
                }
                let size = file.size();
                let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0).min(1 << 26));
                (&mut file)
                    .take(archive::read_limit(size))
                    .read_to_end(&mut bytes)
                    .map_err(|e| {
                        SspProblem::Io(format!("{entry}: {}", one_line(&e.to_string())))
                    })?;
                if bytes.len() as u64 > size {
                    return Err(SspProblem::Refused(archive::past_size(entry, size)));
                }
                Ok(bytes)
            }
            Package::Folder(folder) => {
                let path = Self::in_folder(folder, entry, referrer)?;
                if !path.is_file() {
                    return Err(missing());
                }
                std::fs::read(&path).map_err(|e| SspProblem::Io(format!("{entry}: {e}")))
            }
        }
    }

    /// The text of `entry`, which must be UTF-8.
    pub(super) fn text(&mut self, entry: &str, referrer: &str) -> Result<String, SspProblem> {
        String::from_utf8(self.read(entry, referrer)?).map_err(|_| SspProblem::Xml {
            file: entry.to_owned(),
            message: "not valid UTF-8".into(),
        })
    }

    /// A path on disk holding `entry`: the file itself in a folder, else a copy in the new
    /// folder `scratch` under the entry's own file name (which messages about it quote).
    pub(super) fn file(
        &mut self,
        entry: &str,
        referrer: &str,
        scratch: &Path,
    ) -> Result<PathBuf, SspProblem> {
        if let Package::Folder(folder) = self {
            let path = Self::in_folder(folder, entry, referrer)?;
            if !path.exists() {
                return Err(SspProblem::Missing {
                    file: referrer.to_owned(),
                    entry: entry.to_owned(),
                });
            }
            return Ok(path);
        }
        let bytes = self.read(entry, referrer)?;
        std::fs::create_dir_all(scratch)
            .map_err(|e| SspProblem::Io(format!("cannot create a temporary folder: {e}")))?;
        let name = entry.rsplit('/').next().unwrap_or(entry);
        let path = scratch.join(name);
        std::fs::write(&path, bytes).map_err(|e| SspProblem::Io(format!("{entry}: {e}")))?;
        Ok(path)
    }

    /// `folder/entry`, refused when a symbolic link takes it out of the folder.
    fn in_folder(folder: &Path, entry: &str, referrer: &str) -> Result<PathBuf, SspProblem> {
        let path = folder.join(entry);
        let escapes = match (folder.canonicalize(), path.canonicalize()) {
            (Ok(root), Ok(real)) => !real.starts_with(root),
            _ => false,
        };
        if escapes {
            return Err(SspProblem::LeavesPackage {
                file: referrer.to_owned(),
                path: entry.to_owned(),
            });
        }
        Ok(path)
    }
}

/// Whether a zip entry name stays inside the folder it is unpacked into.
fn inside(name: &str) -> bool {
    !name.starts_with('/')
        && !name.starts_with('\\')
        && !name.contains('\0')
        && name
            .split(['/', '\\'])
            .all(|part| part != ".." && !part.contains(':'))
}

/// Resolves a relative URI reference (RFC 3986) against the folder `base` of the file `file`
/// that holds it (`""` for the top level), to a path inside the package. Only relative
/// references without query or fragment are accepted; `..` may not climb above the top.
pub(super) fn resolve(base: &str, uri: &str, file: &str) -> Result<String, SspProblem> {
    let leaves = || SspProblem::LeavesPackage {
        file: file.to_owned(),
        path: uri.to_owned(),
    };
    if uri.is_empty() {
        return Err(SspProblem::Malformed {
            file: file.to_owned(),
            message: "an empty source URI".into(),
        });
    }
    if uri.contains(['?', '#']) {
        return Err(SspProblem::Unsupported {
            file: file.to_owned(),
            what: format!(
                "the source \"{uri}\" with a query or fragment (a reference into another SSD or SSP)"
            ),
        });
    }
    let scheme = uri
        .find(':')
        .is_some_and(|colon| !uri[..colon].contains('/'));
    if scheme || uri.starts_with('/') || uri.starts_with('\\') {
        return Err(leaves());
    }
    let decoded = percent_decode(uri).ok_or_else(|| SspProblem::Malformed {
        file: file.to_owned(),
        message: format!("the URI \"{uri}\" has a bad percent escape"),
    })?;
    let mut parts: Vec<&str> = base.split('/').filter(|p| !p.is_empty()).collect();
    for part in decoded.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                if parts.pop().is_none() {
                    return Err(leaves());
                }
            }
            p if p.contains(['\\', '\0']) => return Err(leaves()),
            p => parts.push(p),
        }
    }
    if parts.is_empty() {
        return Err(leaves());
    }
    Ok(parts.join("/"))
}

/// The folder part of a package path (`""` at the top level).
pub(super) fn folder_of(entry: &str) -> &str {
    entry.rfind('/').map_or("", |i| &entry[..i])
}

fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Collapses a multi-line message into one line.
pub(super) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_uris_resolve_inside_the_package() {
        assert_eq!(
            resolve("", "resources/PamPlant.fmu", "x").unwrap(),
            "resources/PamPlant.fmu"
        );
        assert_eq!(
            resolve("", "./resources//a%20b.ssv", "x").unwrap(),
            "resources/a b.ssv"
        );
        assert_eq!(
            resolve("resources", "../resources/p.ssv", "x").unwrap(),
            "resources/p.ssv"
        );
        assert_eq!(resolve("sub", "p.ssm", "x").unwrap(), "sub/p.ssm");
    }

    #[test]
    fn uris_that_leave_the_package_are_refused() {
        for uri in [
            "../x.fmu",
            "resources/../../x.fmu",
            "/etc/passwd",
            "file:///tmp/x.fmu",
            "http://h/x.fmu",
            ".",
            "a\\..\\..\\b",
        ] {
            let problem = resolve("", uri, "SystemStructure.ssd").unwrap_err();
            assert!(
                matches!(problem, SspProblem::LeavesPackage { .. }),
                "{uri}: {problem:?}"
            );
        }
        assert!(matches!(
            resolve("", "x.ssp#a.ssd", "f"),
            Err(SspProblem::Unsupported { .. })
        ));
        assert!(matches!(
            resolve("", "a%zz", "f"),
            Err(SspProblem::Malformed { .. })
        ));
    }

    #[test]
    fn zip_entries_outside_the_folder_are_detected() {
        assert!(inside("resources/PamPlant.fmu"));
        assert!(!inside("../evil"));
        assert!(!inside("/abs"));
        assert!(!inside("a\\..\\..\\b"));
        assert!(!inside("C:/x"));
    }
}
