//! Where recorded rows go: a CSV file, memory, or nowhere.

use std::io::Write;
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

use crate::error::Error;

/// A temporary file beside `dest` (in its folder, which must exist), to be renamed to `dest` when
/// complete. It gets the permissions of a file the user creates (read-write for all, less the
/// umask), not the owner-only mode of a temporary file, since it becomes the user's output.
pub(crate) fn part_file(dest: &Path, suffix: &str) -> std::io::Result<NamedTempFile> {
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".fmi-cosim-").suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir)
}

/// Receives the recorded communication points of a run.
pub trait Recorder {
    /// Called once before the first row with the column names (without `time`).
    fn begin(&mut self, labels: &[String]) -> std::io::Result<()>;
    /// One recorded communication point; `values` follow the labels.
    fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()>;
    /// Called after the last row of a complete run.
    fn end(&mut self) -> std::io::Result<()>;
    /// The file written, for error messages.
    fn path(&self) -> &Path;
}

/// Discards every row (a run for its metrics only).
#[derive(Debug, Default)]
pub struct NoRecorder;

impl Recorder for NoRecorder {
    fn begin(&mut self, _labels: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _time: f64, _values: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
    fn end(&mut self) -> std::io::Result<()> {
        Ok(())
    }
    fn path(&self) -> &Path {
        Path::new("-")
    }
}

/// Bytes collected before one write to the file.
const CHUNK: usize = 1 << 16;
/// Room kept beyond [`CHUNK`] so that a typical row never makes the buffer grow.
const ROW_RESERVE: usize = 4096;

/// Writes rows as CSV in the layout of fmpy's `write_csv` (quoted names, `time` first), with
/// every value in the shortest form that reads back to the same `f64` (`zmij`, a shortest
/// round-trip formatter: `1e-7` rather than `0.0000001`; `NaN`, `inf` and `-inf` as Rust and
/// numpy spell them).
///
/// The file is written under a temporary name beside the destination and renamed by
/// [`CsvRecorder::finish`], so a run that never started leaves no file behind, and a run
/// stopped by an FMU error still keeps what it recorded.
#[derive(Debug)]
pub struct CsvRecorder {
    dest: PathBuf,
    file: NamedTempFile,
    /// Rows not yet written; sent to the file whenever it holds [`CHUNK`] bytes or more.
    pending: Vec<u8>,
    begun: bool,
}

impl CsvRecorder {
    /// Prepares to write `dest`.
    pub fn create(dest: &Path) -> Result<Self, Error> {
        let file = part_file(dest, ".csv.part").map_err(|e| Error::io(dest, e))?;
        Ok(Self {
            dest: dest.to_owned(),
            file,
            pending: Vec::with_capacity(CHUNK + ROW_RESERVE),
            begun: false,
        })
    }

    /// Flushes and moves the file to its destination; a run that failed before its first row
    /// (during initialization) leaves no file.
    pub fn finish(self) -> Result<(), Error> {
        if !self.begun {
            return Ok(());
        }
        let dest = self.dest;
        let mut file = self.file;
        file.write_all(&self.pending)
            .map_err(|e| Error::io(&dest, e))?;
        file.persist(&dest).map_err(|e| Error::io(&dest, e.error))?;
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn begin(&mut self, labels: &[String]) -> std::io::Result<()> {
        self.begun = true;
        self.pending.extend_from_slice(b"\"time\"");
        for label in labels {
            self.pending.extend_from_slice(b",\"");
            self.pending.extend_from_slice(label.as_bytes());
            self.pending.push(b'"');
        }
        self.pending.push(b'\n');
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        let mut digits = zmij::Buffer::new();
        self.pending
            .extend_from_slice(digits.format(time).as_bytes());
        for &v in values {
            self.pending.push(b',');
            self.pending.extend_from_slice(digits.format(v).as_bytes());
        }
        self.pending.push(b'\n');
        if self.pending.len() >= CHUNK {
            self.file.write_all(&self.pending)?;
            self.pending.clear();
        }
        Ok(())
    }

    fn end(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.pending)?;
        self.pending.clear();
        self.file.flush()
    }

    fn path(&self) -> &Path {
        &self.dest
    }
}

/// Keeps rows in memory, column by column; space for a complete run is reserved up front.
#[derive(Debug, Default, Clone)]
pub struct MemoryRecorder {
    /// Column names (without `time`).
    pub labels: Vec<String>,
    /// Recorded times [s].
    pub time: Vec<f64>,
    /// One vector per label.
    pub columns: Vec<Vec<f64>>,
    capacity: usize,
}

impl MemoryRecorder {
    /// A recorder with room for `rows` rows.
    pub fn with_rows(rows: usize) -> Self {
        Self {
            capacity: rows,
            ..Self::default()
        }
    }

    /// The column of `label`.
    pub fn column(&self, label: &str) -> Option<&[f64]> {
        let i = self.labels.iter().position(|l| l == label)?;
        Some(&self.columns[i])
    }
}

impl Recorder for MemoryRecorder {
    fn begin(&mut self, labels: &[String]) -> std::io::Result<()> {
        self.labels = labels.to_vec();
        self.time = Vec::with_capacity(self.capacity);
        self.columns = labels
            .iter()
            .map(|_| Vec::with_capacity(self.capacity))
            .collect();
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        self.time.push(time);
        for (column, v) in self.columns.iter_mut().zip(values) {
            column.push(*v);
        }
        Ok(())
    }

    fn end(&mut self) -> std::io::Result<()> {
        Ok(())
    }

    fn path(&self) -> &Path {
        Path::new("memory")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value written reads back to the same bits with Rust's own parser, and the file has
    /// the header and row layout that fmpy's `write_csv` writes.
    #[test]
    fn csv_round_trips_every_value() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-7,
            -2.5e-300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            std::f64::consts::PI,
            0.012_5,
            123_456_789.123_456_79,
        ];
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("values.csv");
        let mut csv = CsvRecorder::create(&dest).unwrap();
        let labels: Vec<String> = (0..values.len()).map(|i| format!("c{i}")).collect();
        csv.begin(&labels).unwrap();
        csv.row(0.000_1, &values).unwrap();
        csv.row(1.0, &[f64::NAN; 13]).unwrap();
        csv.end().unwrap();
        csv.finish().unwrap();
        let text = std::fs::read_to_string(&dest).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("\"time\",\"c0\",\"c1\""));
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|f| f.parse().unwrap())
            .collect();
        assert_eq!(row[0].to_bits(), 0.000_1f64.to_bits());
        for (read, written) in row[1..].iter().zip(values) {
            assert_eq!(
                read.to_bits(),
                written.to_bits(),
                "{written:e} came back as {read:e}"
            );
        }
        assert!(lines.next().unwrap().split(',').skip(1).all(|f| f == "NaN"));
        assert_eq!(lines.next(), None);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // Others may read the result unless the umask forbids it (the tests run with the
            // usual 022 or 002): a temporary file's 0600 must not carry over.
            let mode = std::fs::metadata(&dest).unwrap().permissions().mode();
            assert_eq!(mode & 0o644, 0o644, "mode {mode:o}");
        }
    }
}
