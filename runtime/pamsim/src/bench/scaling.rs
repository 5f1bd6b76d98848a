//! The parallel scaling of `pamsim sweep`, for `pamsim bench`: the closed loops of a sweep file
//! run on one thread, on `n` threads, and as `n` one-thread sweeps at once, plus the per-sample
//! setup.
//!
//! - **efficiency** = t(1 thread) / (n t(n threads)): what the sweep's `n` workers give over
//!   one; the target is at least [`EFFICIENCY_MIN`];
//! - **the machine's own efficiency** = t(1 thread) / t(n copies): `n` one-thread sweeps of every
//!   plan, started together, which share nothing but the loaded FMU libraries and the machine
//!   (caches, memory, the clock of busy cores). A sweep's workers share no more than that, so
//!   this is as far as its efficiency can go on this machine;
//! - **setup share** = t(the plans run for one step) / t(1 thread): per sample the instances'
//!   reset (their instantiation for a worker's first sample), the drawn parameters, the
//!   initialization and any LMI synthesis, against the whole sample; the target is under
//!   [`SETUP_SHARE_MAX`].
//!
//! Every run must give the rows of the one-thread run, bit for bit: the timings compare the same
//! work.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fmi_cosim::loader::Fmu;

use super::{BenchError, Timing, ratio};
use crate::sweep::{Outcome, Plan, Row, Sweep};

/// Least parallel efficiency of a sweep from 1 to `n` threads.
pub const EFFICIENCY_MIN: f64 = 0.95;
/// Largest share of a sample's time spent on its setup.
pub const SETUP_SHARE_MAX: f64 = 0.05;

/// What to scale.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The sweep file (`examples/sweep.toml` by default).
    pub file: PathBuf,
    /// Samples to run, instead of the file's.
    pub samples: usize,
    /// Threads of the parallel run, and one-thread copies run at once (at least 2).
    pub threads: usize,
    /// Model time of each loop \[s\] instead of the file's, or `None`.
    pub stop: Option<f64>,
}

/// What the scaling runs measured.
#[derive(Debug, Clone)]
pub struct Scaling {
    /// The sweep file.
    pub file: PathBuf,
    /// Closed loops of each run (samples x controllers).
    pub loops: usize,
    /// Samples of each run.
    pub samples: usize,
    /// Model time of each loop \[s\].
    pub model_time: f64,
    /// Threads of the parallel run, and copies run at once.
    pub threads: usize,
    /// Every loop on one thread.
    pub one: Timing,
    /// Every loop on [`Scaling::threads`] threads.
    pub many: Timing,
    /// [`Scaling::threads`] one-thread runs of every loop, started together.
    pub copies: Timing,
    /// Every loop run for one step, on one thread: the setup.
    pub setup: Timing,
}

/// t(1 thread) / (`threads` t(`threads` threads)).
pub fn efficiency(one: Duration, many: Duration, threads: usize) -> f64 {
    ratio(one, many) / threads as f64
}

impl Scaling {
    /// The sweep's parallel efficiency, from the medians.
    pub fn efficiency(&self) -> f64 {
        efficiency(self.one.median(), self.many.median(), self.threads)
    }

    /// What the machine gives `threads` independent one-thread runs: t(1) / t(copies).
    pub fn machine_efficiency(&self) -> f64 {
        ratio(self.one.median(), self.copies.median())
    }

    /// The one-step runs' share of the one-thread run's time.
    pub fn setup_share(&self) -> f64 {
        ratio(self.setup.median(), self.one.median())
    }
}

/// The loaded sweep, its plans and the timings so far; the benchmark runs one [`Runner::round`]
/// per round of its other measurements, so that all share the machine's load.
pub struct Runner {
    sweep: Sweep,
    one_step: Sweep,
    fmus: Vec<(PathBuf, Fmu)>,
    plans: Vec<Plan>,
    reference: Option<Vec<Row>>,
    scaling: Scaling,
}

impl Runner {
    /// Reads the sweep file, loads its FMUs and makes its plans (the draws, with any redraws).
    pub fn new(options: &SweepOptions) -> Result<Runner, BenchError> {
        let failed = |source| BenchError::Sweep {
            file: options.file.clone(),
            source: Box::new(source),
        };
        let mut sweep = Sweep::from_file(&options.file).map_err(failed)?;
        sweep.samples = options.samples;
        if let Some(stop) = options.stop {
            sweep.scenario.stop = sweep.scenario.start + stop;
        }
        let fmus = sweep.load_fmus().map_err(failed)?;
        let plans = sweep.plans(&fmus).map_err(failed)?;
        let mut one_step = sweep.clone();
        let s = &mut one_step.scenario;
        s.stop = s.start + s.step;
        // A metric from a later time has no window in one step: it measures from the start.
        for m in &mut s.metrics {
            m.from = None;
        }
        let scaling = Scaling {
            file: options.file.clone(),
            loops: plans.len(),
            samples: sweep.samples,
            model_time: sweep.scenario.stop - sweep.scenario.start,
            threads: options.threads,
            one: Timing::default(),
            many: Timing::default(),
            copies: Timing::default(),
            setup: Timing::default(),
        };
        Ok(Runner {
            sweep,
            one_step,
            fmus,
            plans,
            reference: None,
            scaling,
        })
    }

    /// One run of each kind, checked against the first one-thread run; the times are kept when
    /// the round is `counted`.
    pub fn round(&mut self, counted: bool) -> Result<(), BenchError> {
        let n = self.scaling.threads;
        let (setup, _) = timed(|| run(&self.one_step, &self.fmus, &self.plans, 1))?;
        let (one, rows) = timed(|| run(&self.sweep, &self.fmus, &self.plans, 1))?;
        let reference = self.reference.get_or_insert(rows.clone());
        same_rows(reference, &rows, "1 thread", &self.scaling.file)?;
        let (many, rows) = timed(|| run(&self.sweep, &self.fmus, &self.plans, n))?;
        same_rows(reference, &rows, "the threads", &self.scaling.file)?;
        let (copies, all) = timed(|| {
            std::thread::scope(|scope| {
                let handles: Vec<_> = (0..n)
                    .map(|_| scope.spawn(|| run(&self.sweep, &self.fmus, &self.plans, 1)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                    .collect::<Result<Vec<_>, _>>()
            })
        })?;
        for rows in &all {
            same_rows(reference, rows, "a copy", &self.scaling.file)?;
        }
        if counted {
            let s = &mut self.scaling;
            s.setup.runs.push(setup);
            s.one.runs.push(one);
            s.many.runs.push(many);
            s.copies.runs.push(copies);
        }
        Ok(())
    }

    /// The timings of the counted rounds.
    pub fn finish(self) -> Scaling {
        self.scaling
    }
}

fn run(
    sweep: &Sweep,
    fmus: &[(PathBuf, Fmu)],
    plans: &[Plan],
    threads: usize,
) -> Result<Vec<Row>, BenchError> {
    let Outcome { rows, .. } = sweep.run(fmus, plans, threads, &|| {})?;
    Ok(rows)
}

fn timed<T>(f: impl FnOnce() -> Result<T, BenchError>) -> Result<(Duration, T), BenchError> {
    let began = Instant::now();
    let out = f()?;
    Ok((began.elapsed(), out))
}

/// `rows` are `reference`, bit for bit (their Debug texts: a NaN metric equals a NaN).
fn same_rows(
    reference: &[Row],
    rows: &[Row],
    run: &'static str,
    file: &Path,
) -> Result<(), BenchError> {
    let what = if reference.len() != rows.len() {
        format!("{} rows against {}", rows.len(), reference.len())
    } else {
        match reference
            .iter()
            .zip(rows)
            .find(|(a, b)| format!("{a:?}") != format!("{b:?}"))
        {
            Some((a, _)) => format!("sample {} of {}", a.sample, a.controller),
            None => return Ok(()),
        }
    };
    Err(BenchError::SweepDiffers {
        file: file.to_owned(),
        run,
        what,
    })
}
