//! Statistics of a sweep and its tables: CSV of the draws and rows, text and Markdown summaries.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use fmi_cosim::error::Error;
use fmi_cosim::scenario::Value;

use super::{Metrics, Plan, Row, Sweep};

/// Quantile reported next to the median.
pub const HIGH_QUANTILE: f64 = 0.95;

/// Median, high quantile and worst case of one metric over the completed runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Median.
    pub median: f64,
    /// [`HIGH_QUANTILE`] quantile.
    pub p95: f64,
    /// Largest value.
    pub worst: f64,
}

/// Summary of one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Controller name.
    pub controller: String,
    /// Rows of this controller.
    pub runs: usize,
    /// Failed runs.
    pub failed: usize,
    /// Rejected draws over the samples of these runs (each sample counted once per controller).
    pub rejections: usize,
    /// Completed runs that chattered.
    pub chattered: usize,
    /// Max error \[m\].
    pub max_error: Stats,
    /// RMS error \[m\].
    pub rms_error: Stats,
    /// Command TV rate [Pa/s].
    pub command_tv_rate: Stats,
    /// Peak command TV rate [Pa/s].
    pub command_tv_peak: Stats,
}

/// A value as a CSV field: numbers in the shortest form that reads back to the same value.
fn field(value: &Value) -> String {
    match value {
        Value::Float(x) => format!("{x}"),
        Value::Integer(i) => format!("{i}"),
        Value::Bool(b) => format!("{b}"),
        Value::String(s) => quote(s),
    }
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

fn write_file(path: &Path, text: &str) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let mut f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    f.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
}

/// The drawn parameter table: `sample,controller,rejections,<parameters>`, one line per plan.
pub fn draws_csv(sweep: &Sweep, plans: &[Plan]) -> String {
    let names = sweep.controller_names();
    let mut s = String::from("sample,controller,rejections");
    for p in sweep.parameter_names() {
        let _ = write!(s, ",{p}");
    }
    s.push('\n');
    for plan in plans {
        let _ = write!(
            s,
            "{},{},{}",
            plan.sample, names[plan.controller], plan.rejections
        );
        for v in &plan.values {
            let _ = write!(s, ",{}", field(v));
        }
        s.push('\n');
    }
    s
}

/// The result table: `sample,controller,rejections,<parameters>,max_error,rms_error,
/// command_tv,command_tv_rate,command_tv_peak,chattered,failed,message` (SI units; 0/1 flags; a
/// failed row has empty metrics; `rejections` counts the sample's rejected draws).
pub fn rows_csv(parameter_names: &[&str], rows: &[Row]) -> String {
    let mut s = String::from("sample,controller,rejections");
    for p in parameter_names {
        let _ = write!(s, ",{p}");
    }
    s.push_str(
        ",max_error,rms_error,command_tv,command_tv_rate,command_tv_peak,chattered,failed,message\n",
    );
    for r in rows {
        let _ = write!(s, "{},{},{}", r.sample, r.controller, r.rejections);
        for v in &r.values {
            let _ = write!(s, ",{}", field(v));
        }
        match &r.outcome {
            Ok(m) => {
                let _ = writeln!(
                    s,
                    ",{},{},{},{},{},{},0,",
                    m.max_error,
                    m.rms_error,
                    m.command_tv,
                    m.command_tv_rate,
                    m.command_tv_peak,
                    u8::from(m.chattered)
                );
            }
            Err(message) => {
                let _ = writeln!(s, ",,,,,,0,1,{}", quote(message));
            }
        }
    }
    s
}

/// Writes [`draws_csv`] to `path`.
pub fn write_draws(path: &Path, sweep: &Sweep, plans: &[Plan]) -> Result<(), Error> {
    write_file(path, &draws_csv(sweep, plans))
}

/// Writes [`rows_csv`] to `path`.
pub fn write_rows(path: &Path, sweep: &Sweep, rows: &[Row]) -> Result<(), Error> {
    write_file(path, &rows_csv(&sweep.parameter_names(), rows))
}

/// The `q` quantile of ascending `sorted` values, interpolated linearly between order
/// statistics (Hyndman and Fan's type 7, numpy's default): `x[h] + (h - floor h)(x[h+1] - x[h])`
/// with `h = (n - 1) q`. NaN for no values.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

fn stats(mut values: Vec<f64>) -> Stats {
    values.sort_by(f64::total_cmp);
    Stats {
        median: quantile(&values, 0.5),
        p95: quantile(&values, HIGH_QUANTILE),
        worst: values.last().copied().unwrap_or(f64::NAN),
    }
}

/// Per controller, in the order given: counts, and median, 95th percentile and worst case
/// of each metric over the completed runs.
pub fn summarize(controllers: &[String], rows: &[Row]) -> Vec<Summary> {
    controllers
        .iter()
        .map(|name| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.controller == *name).collect();
            let done: Vec<&Metrics> = mine
                .iter()
                .filter_map(|r| r.outcome.as_ref().ok())
                .collect();
            Summary {
                controller: name.clone(),
                runs: mine.len(),
                failed: mine.len() - done.len(),
                rejections: mine.iter().map(|r| r.rejections).sum(),
                chattered: done.iter().filter(|m| m.chattered).count(),
                max_error: stats(done.iter().map(|m| m.max_error).collect()),
                rms_error: stats(done.iter().map(|m| m.rms_error).collect()),
                command_tv_rate: stats(done.iter().map(|m| m.command_tv_rate).collect()),
                command_tv_peak: stats(done.iter().map(|m| m.command_tv_peak).collect()),
            }
        })
        .collect()
}

/// The summary as a text table, errors in mm and the peak TV rate of the command in MPa/s.
pub fn table(summaries: &[Summary]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<18}{:>6}{:>9}{:>7}{:>10} | {:>26} | {:>26} | {:>14}",
        "", "", "", "", "", "max error [mm]", "RMS error [mm]", "peak TV [MPa/s]"
    );
    let _ = writeln!(
        s,
        "{:<18}{:>6}{:>9}{:>7}{:>10} | {:>8}{:>9}{:>9} | {:>8}{:>9}{:>9} | {:>8}{:>7}",
        "controller",
        "runs",
        "rejected",
        "failed",
        "chattered",
        "median",
        "p95",
        "worst",
        "median",
        "p95",
        "worst",
        "median",
        "worst"
    );
    let _ = writeln!(s, "{}", "-".repeat(130));
    for m in summaries {
        let e = display_figures(m);
        let _ = writeln!(
            s,
            "{:<18}{:>6}{:>9}{:>7}{:>10} | {:>8.3}{:>9.3}{:>9.3} | {:>8.3}{:>9.3}{:>9.3} | {:>8.3}{:>7.3}",
            m.controller,
            m.runs,
            m.rejections,
            m.failed,
            m.chattered,
            e[0],
            e[1],
            e[2],
            e[3],
            e[4],
            e[5],
            e[6],
            e[7],
        );
    }
    s
}

/// The figures of a summary row in display units: max and RMS error median, p95, worst \[mm\],
/// then peak TV median and worst [MPa/s].
fn display_figures(m: &Summary) -> [f64; 8] {
    [
        m.max_error.median * 1e3,
        m.max_error.p95 * 1e3,
        m.max_error.worst * 1e3,
        m.rms_error.median * 1e3,
        m.rms_error.p95 * 1e3,
        m.rms_error.worst * 1e3,
        m.command_tv_peak.median * 1e-6,
        m.command_tv_peak.worst * 1e-6,
    ]
}

/// The summary as a Markdown table, for the README.
pub fn markdown(summaries: &[Summary]) -> String {
    let mut s = String::from(
        "| controller | runs | rejected draws | failed | chattered | max error median [mm] | p95 | \
         worst | RMS median [mm] | p95 | worst | peak TV median [MPa/s] | worst |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for m in summaries {
        let e = display_figures(m);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            m.controller,
            m.runs,
            m.rejections,
            m.failed,
            m.chattered,
            e[0],
            e[1],
            e[2],
            e[3],
            e[4],
            e[5],
            e[6],
            e[7],
        );
    }
    s
}
