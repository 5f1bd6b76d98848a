//! Where recorded rows go: a CSV file, memory, or nowhere.

use std::collections::VecDeque;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};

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
/// Values (times and recorded values) in a batch of rows handed to the writer thread.
const BATCH_VALUES: usize = 8192;
/// Batches that exist: one filled by the run, the others queued or being written.
const BATCHES: usize = 3;

/// Writes rows as CSV in the layout of fmpy's `write_csv` (quoted names, `time` first), with
/// every value in the shortest form that reads back to the same `f64` (`zmij`, a shortest
/// round-trip formatter: `1e-7` rather than `0.0000001`; `NaN`, `inf` and `-inf` as Rust and
/// numpy spell them).
///
/// The formatting and the writing happen on a thread of the recorder's own: a row costs the run
/// a copy of its values into a batch, and a full batch is handed over while the next one fills
/// (three batches of `BATCH_VALUES` values, allocated when the recorder is created, so that
/// recording allocates nothing per row). A failed write stops the writer, and the run's next
/// handover, or [`Recorder::end`], returns the error.
///
/// The file is written under a temporary name beside the destination and renamed by
/// [`CsvRecorder::finish`], so a run that never started leaves no file behind, and a run
/// stopped by an FMU error still keeps what it recorded.
#[derive(Debug)]
pub struct CsvRecorder {
    dest: PathBuf,
    pipe: Pipe<NamedTempFile>,
    /// The file, once the writer has finished.
    file: Option<NamedTempFile>,
    begun: bool,
}

impl CsvRecorder {
    /// Prepares to write `dest`.
    pub fn create(dest: &Path) -> Result<Self, Error> {
        let file = part_file(dest, ".csv.part").map_err(|e| Error::io(dest, e))?;
        Ok(Self {
            dest: dest.to_owned(),
            pipe: Pipe::start(file).map_err(|e| Error::io(dest, e))?,
            file: None,
            begun: false,
        })
    }

    /// Waits for the writer, flushes and moves the file to its destination; a run that failed
    /// before its first row (during initialization) leaves no file.
    pub fn finish(mut self) -> Result<(), Error> {
        if !self.begun {
            return Ok(());
        }
        let dest = self.dest.clone();
        let file = match self.file.take() {
            Some(file) => file,
            None => self.pipe.stop().map_err(|e| Error::io(&dest, e))?,
        };
        file.persist(&dest).map_err(|e| Error::io(&dest, e.error))?;
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn begin(&mut self, labels: &[String]) -> std::io::Result<()> {
        self.begun = true;
        let mut header = Vec::with_capacity(8 + labels.iter().map(|l| l.len() + 3).sum::<usize>());
        header.extend_from_slice(b"\"time\"");
        for label in labels {
            header.extend_from_slice(b",\"");
            header.extend_from_slice(label.as_bytes());
            header.push(b'"');
        }
        header.push(b'\n');
        self.pipe.begin(header, 1 + labels.len())
    }

    #[inline]
    fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        self.pipe.row(time, values)
    }

    fn end(&mut self) -> std::io::Result<()> {
        self.file = Some(self.pipe.stop()?);
        Ok(())
    }

    fn path(&self) -> &Path {
        &self.dest
    }
}

/// What the run and the writer thread share.
#[derive(Debug)]
struct Shared {
    queue: Mutex<Queue>,
    changed: Condvar,
}

#[derive(Debug)]
struct Queue {
    /// The header and the number of values in a row (with the time), once the run has begun.
    header: Option<(Vec<u8>, usize)>,
    /// Batches to write, in order.
    full: VecDeque<Vec<f64>>,
    /// Batches written, for the run to fill again.
    empty: Vec<Vec<f64>>,
    /// No more batches will come.
    closed: bool,
    /// The writer stopped on an error.
    failed: bool,
    /// The writer thread runs (set once it has started, before it waits for work).
    started: bool,
}

/// Rows on their way to a writer `W` on a thread of their own: the run fills a batch, the
/// thread formats and writes the ones handed over.
#[derive(Debug)]
struct Pipe<W: Write + Send + 'static> {
    shared: Arc<Shared>,
    batch: Vec<f64>,
    width: usize,
    writer: Option<std::thread::JoinHandle<std::io::Result<W>>>,
    /// Why the writer stopped, once it has failed: the error every later call returns.
    failure: Option<(std::io::ErrorKind, String)>,
}

impl<W: Write + Send + 'static> Pipe<W> {
    fn start(out: W) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue {
                header: None,
                full: VecDeque::with_capacity(BATCHES),
                empty: (1..BATCHES)
                    .map(|_| Vec::with_capacity(BATCH_VALUES))
                    .collect(),
                closed: false,
                failed: false,
                started: false,
            }),
            changed: Condvar::new(),
        });
        let theirs = Arc::clone(&shared);
        let pending = Vec::with_capacity(CHUNK + ROW_RESERVE);
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || write_batches(out, &theirs, pending))?;
        // Whatever the thread allocates to start happens before this returns, not during a run.
        let mut queue = lock(&shared);
        while !queue.started {
            queue = wait(&shared, queue);
        }
        drop(queue);
        Ok(Pipe {
            shared,
            batch: Vec::with_capacity(BATCH_VALUES),
            width: 1,
            writer: Some(writer),
            failure: None,
        })
    }

    fn begin(&mut self, header: Vec<u8>, width: usize) -> std::io::Result<()> {
        self.width = width;
        lock(&self.shared).header = Some((header, width));
        self.shared.changed.notify_all();
        Ok(())
    }

    #[inline]
    fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        if self.batch.len() + self.width > self.batch.capacity() && !self.batch.is_empty() {
            self.hand_over()?;
        }
        self.batch.push(time);
        self.batch.extend_from_slice(values);
        Ok(())
    }

    /// Queues the full batch and takes an empty one, waiting for the writer if it has none.
    #[cold]
    fn hand_over(&mut self) -> std::io::Result<()> {
        let mut queue = lock(&self.shared);
        while queue.empty.is_empty() && !queue.failed {
            queue = wait(&self.shared, queue);
        }
        let Some(next) = queue.empty.pop().filter(|_| !queue.failed) else {
            drop(queue);
            return Err(self.stop().err().unwrap_or_else(|| self.gone()));
        };
        queue
            .full
            .push_back(std::mem::replace(&mut self.batch, next));
        drop(queue);
        self.shared.changed.notify_all();
        Ok(())
    }

    /// Hands over what is left, waits for the writer and returns its output.
    fn stop(&mut self) -> std::io::Result<W> {
        let Some(writer) = self.writer.take() else {
            return Err(self.gone());
        };
        {
            let mut queue = lock(&self.shared);
            if !self.batch.is_empty() {
                queue.full.push_back(std::mem::take(&mut self.batch));
            }
            queue.closed = true;
        }
        self.shared.changed.notify_all();
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(std::io::Error::other("the CSV writer panicked")));
        if let Err(e) = &written {
            self.failure = Some((e.kind(), e.to_string()));
        }
        written
    }

    /// The error of a call after the writer stopped: its failure, or that it has finished.
    fn gone(&self) -> std::io::Error {
        match &self.failure {
            Some((kind, message)) => std::io::Error::new(*kind, message.clone()),
            None => std::io::Error::other("the CSV writer has finished"),
        }
    }
}

impl<W: Write + Send + 'static> Drop for Pipe<W> {
    fn drop(&mut self) {
        // A recorder dropped without `end` or `finish`: stop the writer; its output is dropped.
        let _ = self.stop();
    }
}

/// Waits for the other side to change the queue.
fn wait<'a>(
    shared: &'a Shared,
    queue: std::sync::MutexGuard<'a, Queue>,
) -> std::sync::MutexGuard<'a, Queue> {
    shared
        .changed
        .wait(queue)
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The queue; the lock is held only around queue operations, which do not panic, so a poisoned
/// lock still holds a consistent queue.
fn lock(shared: &Shared) -> std::sync::MutexGuard<'_, Queue> {
    shared
        .queue
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The writer thread: formats and writes every batch handed over until the run closes the
/// queue, then flushes and returns `out`. On a failed write it marks the queue failed.
fn write_batches<W: Write>(
    mut out: W,
    shared: &Shared,
    mut pending: Vec<u8>,
) -> std::io::Result<W> {
    lock(shared).started = true;
    shared.changed.notify_all();
    let result = (|| {
        let mut width = 1;
        let mut digits = zmij::Buffer::new();
        loop {
            let batch = {
                let mut queue = lock(shared);
                loop {
                    if let Some((header, w)) = queue.header.take() {
                        pending.extend_from_slice(&header);
                        width = w;
                    }
                    if let Some(batch) = queue.full.pop_front() {
                        break Some(batch);
                    }
                    if queue.closed {
                        break None;
                    }
                    queue = wait(shared, queue);
                }
            };
            let Some(mut batch) = batch else {
                break;
            };
            for row in batch.chunks(width) {
                let (time, values) = row.split_first().unwrap_or((&0.0, &[]));
                pending.extend_from_slice(digits.format(*time).as_bytes());
                for &v in values {
                    pending.push(b',');
                    pending.extend_from_slice(digits.format(v).as_bytes());
                }
                pending.push(b'\n');
                if pending.len() >= CHUNK {
                    out.write_all(&pending)?;
                    pending.clear();
                }
            }
            batch.clear();
            lock(shared).empty.push(batch);
            shared.changed.notify_all();
        }
        out.write_all(&pending)?;
        out.flush()
    })();
    match result {
        Ok(()) => Ok(out),
        Err(e) => {
            lock(shared).failed = true;
            shared.changed.notify_all();
            Err(e)
        }
    }
}

/// Keeps rows in memory, column by column; space for a complete run is reserved up front.
#[derive(Debug, Default, Clone)]
pub struct MemoryRecorder {
    /// Column names (without `time`).
    pub labels: Vec<String>,
    /// Recorded times \[s\].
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

    /// A writer that keeps what it is given, in a buffer shared with the test, and fails once it
    /// holds `limit` bytes.
    #[derive(Debug)]
    struct Sink {
        bytes: Arc<Mutex<Vec<u8>>>,
        limit: usize,
    }

    impl Write for Sink {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let mut bytes = self.bytes.lock().unwrap();
            if bytes.len() + buf.len() > self.limit {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "no space left (test)",
                ));
            }
            bytes.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn sink(limit: usize) -> (Pipe<Sink>, Arc<Mutex<Vec<u8>>>) {
        let bytes = Arc::new(Mutex::new(Vec::new()));
        let out = Sink {
            bytes: Arc::clone(&bytes),
            limit,
        };
        (Pipe::start(out).unwrap(), bytes)
    }

    /// Rows over many batches reach the writer complete and in order, each value exactly.
    #[test]
    fn rows_of_many_batches_arrive_in_order() {
        let (mut pipe, bytes) = sink(usize::MAX);
        pipe.begin(b"\"time\",\"a\",\"b\"\n".to_vec(), 3).unwrap();
        let rows = 10 * BATCH_VALUES / 3 + 7;
        for n in 0..rows {
            let x = n as f64;
            pipe.row(x * 1e-4, &[x.sin(), -x / 3.0]).unwrap();
        }
        pipe.stop().unwrap();
        let text = String::from_utf8(bytes.lock().unwrap().clone()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("\"time\",\"a\",\"b\""));
        for n in 0..rows {
            let x = n as f64;
            let row: Vec<f64> = lines
                .next()
                .unwrap_or_else(|| panic!("row {n} missing"))
                .split(',')
                .map(|f| f.parse().unwrap())
                .collect();
            let want = [x * 1e-4, x.sin(), -x / 3.0];
            assert_eq!(row.len(), 3, "row {n}");
            for (got, want) in row.iter().zip(want) {
                assert_eq!(got.to_bits(), want.to_bits(), "row {n}");
            }
        }
        assert_eq!(lines.next(), None);
    }

    /// A write that fails stops the writer, and the run hears of it with the writer's own error:
    /// at a later handover, or at the end, and again at any call after.
    #[test]
    fn a_failed_write_reaches_the_run_with_its_error() {
        let (mut pipe, bytes) = sink(100_000);
        pipe.begin(b"\"time\",\"a\"\n".to_vec(), 2).unwrap();
        let mut failed = None;
        for n in 0..1_000_000 {
            if let Err(e) = pipe.row(n as f64, &[0.1 * n as f64]) {
                failed = Some(e);
                break;
            }
        }
        let e = failed.expect("the run never heard of the failed write");
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull, "{e}");
        assert!(e.to_string().contains("no space left (test)"), "{e}");
        let again = pipe.stop().unwrap_err();
        assert!(
            again.to_string().contains("no space left (test)"),
            "{again}"
        );
        assert!(bytes.lock().unwrap().len() <= 100_000);
        // The same at the end of a short run that never hands a batch over.
        let (mut pipe, _) = sink(10);
        pipe.begin(b"\"time\"\n".to_vec(), 1).unwrap();
        pipe.row(0.0, &[]).unwrap();
        let e = pipe.stop().unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull, "{e}");
    }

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
