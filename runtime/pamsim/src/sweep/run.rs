//! Running the closed loops of a sweep on all cores, and the metrics of each run.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use fmi_cosim::error::Error;
use fmi_cosim::loader::Fmu;
use fmi_cosim::master::{Instances, System};
use fmi_cosim::record::Recorder;
use fmi_cosim::scenario::{Value, split_reference};

use super::{Plan, Sweep};

/// Metrics of a completed run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Max of `|reference - signal|` \[m\].
    pub max_error: f64,
    /// RMS of `reference - signal` \[m\].
    pub rms_error: f64,
    /// Total variation of the command over the metric window [command unit, Pa].
    pub command_tv: f64,
    /// `command_tv` per second of the window [Pa/s].
    pub command_tv_rate: f64,
    /// Largest TV rate over consecutive chatter windows of the metric window [Pa/s].
    pub command_tv_peak: f64,
    /// `command_tv_peak > chatter_tv_rate`.
    pub chattered: bool,
}

/// What one plan gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Sample number.
    pub sample: usize,
    /// Controller name (FMU file stem).
    pub controller: String,
    /// Applied parameter values.
    pub values: Vec<Value>,
    /// Draws of the sample rejected before these values ([`Plan::rejections`]).
    pub rejections: usize,
    /// Metrics, or the error message of a failed run.
    pub outcome: Result<Metrics, String>,
}

/// A finished sweep.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Rows in plan order: sample by sample, controllers in file order.
    pub rows: Vec<Row>,
    /// Wall-clock time of all runs.
    pub elapsed: Duration,
    /// Worker threads used.
    pub threads: usize,
}

impl Sweep {
    /// The system of one plan: the controller's scenario with the values applied, recording
    /// only the command, at every step.
    fn system<'f>(&self, plan: &Plan, fmus: &'f [(PathBuf, Fmu)]) -> Result<System<'f>, Error> {
        let mut s = self.scenario_of(plan.controller);
        for (p, value) in self.parameters.iter().zip(&plan.values) {
            if let Some((cname, vname)) = split_reference(&p.name)
                && let Some(c) = s.components.iter_mut().find(|c| c.name == cname)
            {
                c.parameters.insert(vname.to_owned(), value.clone());
            }
        }
        s.record = vec![self.command.clone()];
        s.record_every = 1;
        let origin = PathBuf::from(format!(
            "{} sample {} controller {}",
            self.path.display(),
            plan.sample,
            self.controllers[plan.controller].display()
        ));
        System::build(&s, &origin, fmus)
    }

    /// Checks the first sample's system of every controller, so that a wrong name or type in
    /// the sweep stops it before it starts instead of failing every sample.
    pub fn check(&self, plans: &[Plan], fmus: &[(PathBuf, Fmu)]) -> Result<(), Error> {
        for plan in plans.iter().take(self.controllers.len()) {
            self.system(plan, fmus)?;
        }
        Ok(())
    }

    /// Runs every plan on `threads` workers; `on_done` is called from a worker after each
    /// run. Each worker keeps one set of FMU instances per controller and reuses it.
    pub fn run(
        &self,
        fmus: &[(PathBuf, Fmu)],
        plans: &[Plan],
        threads: usize,
        on_done: &(dyn Fn() + Sync),
    ) -> Result<Outcome, Error> {
        self.check(plans, fmus)?;
        let threads = threads.clamp(1, plans.len().max(1));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("pamsim-sweep-{i}"))
            .build()
            .map_err(|e| Error::io("<thread pool>", std::io::Error::other(e.to_string())))?;
        let names = self.controller_names();
        let next = AtomicUsize::new(0);
        let began = Instant::now();
        let per_worker: Vec<Vec<(usize, Row)>> = pool.broadcast(|_| {
            let mut kept: Vec<Instances> = (0..self.controllers.len())
                .map(|_| Instances::default())
                .collect();
            let mut rows = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(plan) = plans.get(i) else {
                    break;
                };
                let outcome = self
                    .run_plan(plan, fmus, &mut kept[plan.controller])
                    .map_err(|e| e.to_string());
                rows.push((
                    i,
                    Row {
                        sample: plan.sample,
                        controller: names[plan.controller].clone(),
                        values: plan.values.clone(),
                        rejections: plan.rejections,
                        outcome,
                    },
                ));
                on_done();
            }
            rows
        });
        let elapsed = began.elapsed();
        let mut indexed: Vec<(usize, Row)> = per_worker.into_iter().flatten().collect();
        indexed.sort_by_key(|(i, _)| *i);
        Ok(Outcome {
            rows: indexed.into_iter().map(|(_, r)| r).collect(),
            elapsed,
            threads,
        })
    }

    fn run_plan<'f>(
        &self,
        plan: &Plan,
        fmus: &'f [(PathBuf, Fmu)],
        kept: &mut Instances<'f>,
    ) -> Result<Metrics, Error> {
        let system = self.system(plan, fmus)?;
        let first = system.metric_first_step(self.metric).unwrap_or(0);
        let h = self.scenario.step;
        let window = self.chatter_window_steps();
        let mut tv = TotalVariation::new(first, window);
        let summary = system.run_reusing(kept, &mut tv)?;
        let m = &summary.metrics[self.metric];
        let span = system.steps().saturating_sub(first) as f64 * h;
        let rate = if span > 0.0 { tv.total / span } else { 0.0 };
        // A metric window shorter than one chatter window is judged as a whole.
        let peak = tv.peak.map_or(rate, |p| p / (window as f64 * h));
        Ok(Metrics {
            max_error: m.max,
            rms_error: m.rms,
            command_tv: tv.total,
            command_tv_rate: rate,
            command_tv_peak: peak,
            chattered: peak > self.chatter_tv_rate,
        })
    }

    /// Communication steps per chatter window (at least one).
    pub fn chatter_window_steps(&self) -> u64 {
        ((self.chatter_window / self.scenario.step).round() as u64).max(1)
    }
}

/// Accumulates `|u_n - u_(n-1)|` over the recorded rows `n > first` of a run that records one
/// value at every communication point: in total, and per consecutive window of `window` steps
/// from `first` on, keeping the largest window sum.
#[derive(Debug)]
struct TotalVariation {
    first: u64,
    window: u64,
    row: u64,
    last: f64,
    total: f64,
    in_window: u64,
    window_sum: f64,
    peak: Option<f64>,
}

impl TotalVariation {
    fn new(first: u64, window: u64) -> Self {
        Self {
            first,
            window: window.max(1),
            row: 0,
            last: 0.0,
            total: 0.0,
            in_window: 0,
            window_sum: 0.0,
            peak: None,
        }
    }
}

impl Recorder for TotalVariation {
    fn begin(&mut self, _labels: &[String]) -> std::io::Result<()> {
        *self = Self::new(self.first, self.window);
        Ok(())
    }

    fn row(&mut self, _time: f64, values: &[f64]) -> std::io::Result<()> {
        let u = values.first().copied().unwrap_or(0.0);
        if self.row > self.first {
            let d = (u - self.last).abs();
            self.total += d;
            self.window_sum += d;
            self.in_window += 1;
            if self.in_window == self.window {
                self.peak = Some(
                    self.peak
                        .map_or(self.window_sum, |p| p.max(self.window_sum)),
                );
                self.window_sum = 0.0;
                self.in_window = 0;
            }
        }
        self.last = u;
        self.row += 1;
        Ok(())
    }

    fn end(&mut self) -> std::io::Result<()> {
        Ok(())
    }

    fn path(&self) -> &Path {
        Path::new("total variation")
    }
}
