//! `pamsim bench`: what the paper's closed loop (PamReference + controller + PamPlant, 20 s at
//! h = 1e-4 s) costs three ways, measured in one run so that the ratios share the machine's load:
//!
//! - **direct**: `pam-model` and `pam-control` called in-process with no FMI boundary, the
//!   floor for this math. It computes the same trajectory as the FMUs, so the comparison is
//!   honest: the final `y` and the tracking error must agree within [`AGREEMENT`];
//! - **pamsim**: the packed FMUs through [`System::run`], the FMI 2.0 ones and, beside them, the
//!   FMI 3.0 ones (`target/fmu3`, the same binaries through the FMI 3.0 API, the controllers
//!   exchanging in Event Mode), which must end on the same bits;
//! - **fmpy**: the `FMU2Slave` loop of the test suite (`tests/bench_fmpy.py`), NDOTS only;
//! - **bare C master**: pamsim's FMI 2.0 calls of each loop, in pamsim's order, made by a C
//!   program through the libraries' function pointers and nothing else ([`bare`]). It must end
//!   on pamsim's bits. Its time over direct is what the FMUs cost when the master costs next to
//!   nothing, the least any master allows with these FMUs.
//!
//! Each run is split into its setup (direct: the controller design; pamsim and fmpy: a run of one
//! step, which instantiates, initializes and synthesises) and its stepping, the rest. The ratios
//! of the targets are taken on the stepping, the cost per communication step that long runs and
//! sweeps pay. Every figure is the median of `repeat` runs; the in-process kinds alternate round
//! by round after a warm-up round, and fmpy runs last in its own process.
//!
//! Per step, the table also divides the stepping by the FMI calls (get, set, doStep) the master
//! makes at a step, counted from the system ([`System::calls_per_step`]) and, for fmpy, by the
//! script at run time. The master's own overhead is timed on a loop of two instances of the C
//! test FMU `Decay` (see [`build_c_fmu`]), whose model costs next to nothing, through pamsim
//! and through fmpy. The same two FMUs with a feedback (`b.y -> a.u`, where `b.y` depends on
//! `b.u`), once as `Decay` (FMI 2.0) and once as `Decay3` (FMI 3.0, so `b` exchanges in Event
//! Mode at every step), give what FMI 3.0's Event Mode costs this master when the models cost
//! nothing ([`fmi3_floor`]). `--instructions` counts instructions per step, under callgrind
//! split by where they run ([`instructions_per_step`]).
//!
//! The sweep's parallel scaling ([`scaling`]) runs a sweep file's loops on one thread, on every
//! core and as one one-thread copy per core, one run of each kind per round.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use pam_control::{
    ControlError, DisturbanceObserver, FuzzyDesign, FuzzySubsystem, Inversion, Pid, PidGains,
    ReferenceSample, TsLaw, synthesize_all,
};
use pam_model::{Plant, PlantParams, Reference};
use serde::Deserialize;

use crate::compare::BUILT_IN;
use crate::compare::{self, CONTROLLERS, METRIC_FROM, STEP};
use fmi_cosim::error::Error;
use fmi_cosim::loader::{FmiVersion, Fmu, platform_folder, platform_folder3};
use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::{CsvRecorder, MemoryRecorder, NoRecorder};
use fmi_cosim::scenario::{Scenario, Value};

pub mod bare;
pub mod instructions;
pub mod scaling;
pub use instructions::instructions_per_step;
pub use scaling::{Scaling, SweepOptions};

/// Model time of a full benchmark run \[s\] (200 000 steps).
pub const STOP: f64 = compare::STOP;
/// Model time of `--quick` \[s\]: the tracking metric (from 0.5 s on) then covers 5 001 points.
pub const QUICK_STOP: f64 = 1.0;
/// Direct and FMU runs must end within this distance \[m\]: both do the same arithmetic in the same
/// order, so only rounding in the last bits of a position of about 1e-2 m may differ.
pub const AGREEMENT: f64 = 1e-12;
/// The Model Exchange plant ends within this distance \[m\] of the co-simulation one: pamsim's
/// integrator at [`ME_RTOL`] against the exact integrator (the test suite measures 4e-14 m over
/// 20 s and holds it to 1e-6 m).
pub const ME_AGREEMENT: f64 = 1e-9;
/// Relative tolerance of the Model Exchange plant's integrator (absolute: [`ME_ATOL`] x the
/// nominals), the tolerances of the test that checks it against co-simulation.
pub const ME_RTOL: f64 = 1e-10;
/// Absolute tolerance of the Model Exchange plant's integrator, per unit of nominal.
pub const ME_ATOL: f64 = 1e-12;
/// The decay rate the controller FMUs impose by default [1/s] (docs/paper-reading.md, Controllers: alpha = 20).
const ALPHA: f64 = 20.0;
/// NdotsController's default observer gains (docs/paper-reading.md,
/// Controllers: c1 = -5000 1/s², c2 = 0.003 / h = 30 1/s).
const C1: f64 = -5000.0;
const C2: f64 = 30.0;
/// PidController's default bias: the nominal holding pressure at y = 0 \[Pa\]
/// (docs/paper-reading.md, Controllers).
const PID_BIAS: f64 = (1.0 * 9.81 + 202.32) / 0.007;
/// Speed targets of the benchmark: pamsim's stepping at most 1.3 times the in-process loop's for
/// every controller, fmpy at least 50 times slower than pamsim, 20 s recorded to CSV in under
/// 0.1 s, the LMI synthesis under 50 ms.
const PAMSIM_OVER_DIRECT_MAX: f64 = 1.3;
const FMPY_OVER_PAMSIM_MIN: f64 = 50.0;
const CSV_RUN_MAX: Duration = Duration::from_millis(100);
/// The FMI 3.0 loop's stepping at most 10 % slower than the FMI 2.0 loop's.
const FMI3_OVER_FMI2_MAX: f64 = 1.10;
/// The built-in scenario recording every step to CSV at most 1.5 times the same loop recording
/// nothing; the whole `pamsim run --out` process at most 1.3 times the loop's stepping.
const EVERY_STEP_OVER_UNRECORDED_MAX: f64 = 1.5;
const PROCESS_OVER_STEPPING_MAX: f64 = 1.3;
/// What the every-step CSV run records beyond the built-in scenario's columns: with time, 8.
const EVERY_STEP_EXTRA: [&str; 2] = ["controller.subsystem", "plant.F"];
const SYNTHESIS_MAX: Duration = Duration::from_millis(50);

/// Why the benchmark could not measure.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Loading, building or running an FMU scenario failed.
    #[error(transparent)]
    Runtime(#[from] Error),
    /// The in-process controller could not be designed (its FMU would fail the same way).
    #[error("direct {controller} loop: {source}")]
    Design {
        /// Controller display name.
        controller: &'static str,
        /// The design's reason.
        source: ControlError,
    },
    /// Two ways of running a loop ended apart: the timings would compare different work.
    #[error(
        "{controller} loop: {what} differs between {reference} ({direct:e}) and {master} \
         ({other:e}), |difference| = {:e} > {AGREEMENT:e}", (direct - other).abs()
    )]
    Disagree {
        /// Controller display name.
        controller: &'static str,
        /// The way compared against: `direct`, or `pamsim`.
        reference: &'static str,
        /// The quantity compared.
        what: &'static str,
        /// `pamsim` or `fmpy`.
        master: &'static str,
        /// Direct value \[m\].
        direct: f64,
        /// The master's value \[m\].
        other: f64,
    },
    /// The pamsim run recorded no `column`.
    #[error("{controller} loop: pamsim recorded no {column}")]
    NoRecording {
        /// Controller display name.
        controller: &'static str,
        /// The recorded variable looked for.
        column: &'static str,
    },
    /// The Python interpreter could not be started.
    #[error("fmpy benchmark: cannot run {}: {source} (run bash tests/setup.sh, or pass --no-fmpy)", python.display())]
    FmpyStart {
        /// The interpreter.
        python: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The sweep of the scaling runs could not be read, loaded or planned.
    #[error("sweep scaling, {}: {source} (--no-sweep skips it)", file.display())]
    Sweep {
        /// The sweep file.
        file: PathBuf,
        /// What failed.
        source: Box<Error>,
    },
    /// A sweep run gave other rows than the sweep on one thread.
    #[error("sweep scaling, {}: {run} gave other results than 1 thread ({what})", file.display())]
    SweepDiffers {
        /// The sweep file.
        file: PathBuf,
        /// Which run: on the threads, or a one-thread copy.
        run: &'static str,
        /// The first row that differs, or the row counts.
        what: String,
    },
    /// The fmpy script failed or printed something else than its result.
    #[error("fmpy benchmark {}: {reason}", script.display())]
    Fmpy {
        /// The script.
        script: PathBuf,
        /// Exit status and last line of stderr, or the parse error.
        reason: String,
    },
}

impl BenchError {
    /// Process exit code: 1 when the measured ways disagree or a run failed, 2 for bad input.
    pub fn exit_code(&self) -> i32 {
        match self {
            BenchError::Runtime(e) => e.exit_code(),
            BenchError::Sweep { source, .. } => source.exit_code(),
            BenchError::Disagree { .. }
            | BenchError::NoRecording { .. }
            | BenchError::SweepDiffers { .. } => 1,
            _ => 2,
        }
    }
}

/// How to run the fmpy side.
#[derive(Debug, Clone)]
pub struct FmpyRunner {
    /// Python with fmpy (the test suite's venv).
    pub python: PathBuf,
    /// `tests/bench_fmpy.py`.
    pub script: PathBuf,
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct Options {
    /// Folder with the five packed FMUs.
    pub fmu_dir: PathBuf,
    /// Folder with the five FMI 3.0 FMUs, or `None` to skip the FMI 3.0 loops.
    pub fmu3_dir: Option<PathBuf>,
    /// Model time of each closed loop \[s\], a whole number of steps.
    pub stop: f64,
    /// Runs of each measurement (at least 1).
    pub repeat: usize,
    /// The fmpy side, or `None` to skip it.
    pub fmpy: Option<FmpyRunner>,
    /// Folder with `decay.c`, `decay.xml`, `decay3.c` and `decay3.xml` for the master-overhead
    /// loops (the test suite's `runtime/cosim/tests/data`), or `None` to skip them.
    pub decay_dir: Option<PathBuf>,
    /// The pamsim executable, to time the whole process of `pamsim run --out` on the built-in
    /// scenario, or `None` to skip that.
    pub pamsim: Option<PathBuf>,
    /// The sweep whose parallel scaling is measured, or why it is not.
    pub sweep: Result<SweepOptions, String>,
}

/// Durations of repeated runs of one measurement.
#[derive(Debug, Clone, Default)]
pub struct Timing {
    /// Every run, in order.
    pub runs: Vec<Duration>,
}

impl Timing {
    /// The median run (the upper middle one for an even count).
    pub fn median(&self) -> Duration {
        let mut sorted = self.runs.clone();
        sorted.sort();
        sorted.get(sorted.len() / 2).copied().unwrap_or_default()
    }
}

/// A closed loop run one way: whole runs and their setup.
#[derive(Debug, Clone, Default)]
pub struct Way {
    /// Setup plus stepping.
    pub whole: Timing,
    /// Setup alone.
    pub setup: Timing,
    /// Final plant position \[m\].
    pub y_final: f64,
    /// Max of `|y_ref - y|` from 0.5 s on \[m\] (not measured by fmpy: NaN).
    pub max_error: f64,
    /// FMI calls (get, set, doStep) the master makes per step, where counted.
    pub calls_per_step: Option<u64>,
}

impl Way {
    /// Median whole run minus median setup: the cost of the steps.
    pub fn stepping(&self) -> Duration {
        self.whole.median().saturating_sub(self.setup.median())
    }
}

/// One controller's closed loop, direct and through pamsim (and fmpy for NDOTS).
#[derive(Debug, Clone)]
pub struct LoopBench {
    /// `PID`, `TS` or `NDOTS`.
    pub controller: &'static str,
    /// In-process, no FMI.
    pub direct: Way,
    /// Packed FMUs through pamsim.
    pub pamsim: Way,
    /// The FMI 3.0 FMUs through pamsim, when run.
    pub pamsim3: Option<Way>,
    /// fmpy's `FMU2Slave` loop, when run.
    pub fmpy: Option<Way>,
    /// Through pamsim with PamPlant as Model Exchange under pamsim's integrator (NDOTS, when
    /// the packed PamPlant has that interface).
    pub pamsim_me: Option<Way>,
    /// pamsim's FMI 2.0 calls made by the bare master in C ([`bare`]), or why not run.
    pub bare: Result<Way, String>,
}

/// Everything one benchmark run measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// Model time of each loop \[s\].
    pub stop: f64,
    /// Communication steps of each loop.
    pub steps: u64,
    /// Runs of each measurement.
    pub repeat: usize,
    /// PID, TS and NDOTS loops.
    pub loops: Vec<LoopBench>,
    /// The built-in NDOTS scenario through pamsim, recording every 10th step to CSV.
    pub csv: Timing,
    /// Rows each CSV run wrote.
    pub csv_rows: u64,
    /// The built-in scenario recording every step to CSV, with `EVERY_STEP_EXTRA` columns more.
    pub every_step: Timing,
    /// Rows and columns (with time) of each every-step run.
    pub every_step_shape: (u64, usize),
    /// The same loop recording nothing (no recorded point but the first and the last).
    pub unrecorded: Timing,
    /// The whole process `pamsim run --fmu-dir DIR --out FILE` (the built-in scenario), or why
    /// it was not timed.
    pub process: Result<Timing, String>,
    /// The plant alone over the NDOTS loop's command sequence, no FMI.
    pub plant: Timing,
    /// LMI synthesis of the four subsystems (the default design).
    pub synthesis: Timing,
    /// Two `Decay` FMUs in a loop, the master's own overhead, or why it was not run.
    pub master_loop: Result<MasterLoop, String>,
    /// Two `Decay` FMUs with a feedback, through FMI 2.0 and FMI 3.0, or why not run.
    pub feedback: Result<Feedback, String>,
    /// Instructions per step of the NDOTS loop through pamsim, or why they were not counted;
    /// `None` when not asked for (set by the caller, see [`instructions_per_step`]).
    pub instructions: Option<String>,
    /// The sweep's parallel scaling, or why it was not measured.
    pub sweep: Result<Scaling, String>,
}

/// Two instances of the C test FMU `Decay`, `a.x -> b.u`, over the benchmark's model time:
/// what a master costs per step when the models cost nothing.
#[derive(Debug, Clone)]
pub struct MasterLoop {
    /// Through pamsim; `y_final` is `b.x` at the end.
    pub pamsim: Way,
    /// Through fmpy's `FMU2Slave`, when run.
    pub fmpy: Option<Way>,
    /// pamsim's calls made by the bare C master ([`bare`]), or why not run.
    pub bare: Result<Way, String>,
}

/// Two instances of a C test FMU, `a.x -> b.u` and `b.y -> a.u` (`b.y` = 3 `b.u`, so `b` is
/// read after its input is set, as the controllers are): `Decay` through FMI 2.0 and `Decay3`
/// through FMI 3.0, where `b` exchanges in Event Mode at every step. The same arithmetic, so
/// both end on the same `b.x`.
#[derive(Debug, Clone)]
pub struct Feedback {
    /// `Decay`, FMI 2.0; `y_final` is `b.x` at the end.
    pub fmi2: Way,
    /// `Decay3`, FMI 3.0.
    pub fmi3: Way,
}

/// One communication step of a controller called in-process: the command at the sampled
/// state (what its FMU's `p_cmd` reports) and the advance of its own state over `h`.
trait Controller {
    fn step(&mut self, r: &ReferenceSample, y: f64, v: f64, h: f64) -> f64;
}

struct PidLoop(Pid);

impl Controller for PidLoop {
    fn step(&mut self, r: &ReferenceSample, y: f64, v: f64, h: f64) -> f64 {
        let e = r.y - y;
        let out = self.0.output(e, r.v - v);
        self.0.advance(e, out.saturated, h);
        out.u
    }
}

struct TsLoop(TsLaw);

impl Controller for TsLoop {
    fn step(&mut self, r: &ReferenceSample, y: f64, v: f64, _h: f64) -> f64 {
        self.0.evaluate(r, y, v, 0.0).u
    }
}

struct NdotsLoop {
    law: TsLaw,
    observer: DisturbanceObserver,
}

impl Controller for NdotsLoop {
    fn step(&mut self, r: &ReferenceSample, y: f64, v: f64, h: f64) -> f64 {
        let out = self.law.evaluate(r, y, v, self.observer.estimate(y, v));
        self.observer
            .advance(self.law.model(out.subsystem), y, v, out.u, h);
        out.u
    }
}

fn ts_law() -> Result<TsLaw, ControlError> {
    TsLaw::design(
        &PlantParams::default(),
        &FuzzyDesign::paper(Reference::default()),
        ALPHA,
        Inversion::FuzzyBlend,
    )
}

fn pid() -> Result<PidLoop, ControlError> {
    let p = PlantParams::default();
    Pid::new(PidGains::paper(PID_BIAS, p.p_min, p.p_max)).map(PidLoop)
}

/// The FMU starts its observer at the first state it sees after initialization: the plant's
/// start at rest at y = 0.
fn ndots() -> Result<NdotsLoop, ControlError> {
    Ok(NdotsLoop {
        law: ts_law()?,
        observer: DisturbanceObserver::new(C1, C2, 0.0, 0.0)?,
    })
}

/// Time of the FMUs at communication point `n`: a step `doStep(t, h)` leaves an FMU at `t + h`,
/// with `t = n h` from the master, and the reference is evaluated there.
fn fmu_clock(n: u64) -> f64 {
    match n {
        0 => 0.0,
        n => (n - 1) as f64 * STEP + STEP,
    }
}

/// A direct run: setup and stepping times, final `y`, max tracking error; `commands` receives
/// every command when given.
struct DirectRun {
    setup: Duration,
    whole: Duration,
    y_final: f64,
    max_error: f64,
}

fn run_direct<C: Controller>(
    design: impl FnOnce() -> Result<C, ControlError>,
    steps: u64,
    mut commands: Option<&mut Vec<f64>>,
) -> Result<DirectRun, ControlError> {
    let began = Instant::now();
    let mut controller = design()?;
    let mut plant = Plant::new(PlantParams::default(), 0.0, 0.0);
    let reference = Reference::default();
    let setup = began.elapsed();
    // The metric's first point as the master computes it.
    let first = (METRIC_FROM / STEP - 1e-6).ceil() as u64;
    let mut max_error: f64 = 0.0;
    for n in 0..=steps {
        let (y_ref, v_ref, a_ref) = reference.eval(fmu_clock(n));
        let (y, v) = (plant.y(), plant.v());
        if n >= first {
            max_error = max_error.max((y_ref - y).abs());
        }
        if n == steps {
            break;
        }
        let r = ReferenceSample {
            y: y_ref,
            v: v_ref,
            a: a_ref,
        };
        let u = controller.step(&r, y, v, STEP);
        if let Some(c) = commands.as_deref_mut() {
            c.push(u);
        }
        plant.step(u, 0.0, STEP);
    }
    Ok(DirectRun {
        setup,
        whole: began.elapsed(),
        y_final: plant.y(),
        max_error,
    })
}

/// One pamsim loop: the full system and a one-step system of the same scenario.
struct PamsimLoop<'f> {
    controller: &'static str,
    full: System<'f>,
    one_step: System<'f>,
}

fn pamsim_loops<'f>(
    dir: &Path,
    stop: f64,
    fmus: &'f [(PathBuf, Fmu)],
) -> Result<Vec<PamsimLoop<'f>>, Error> {
    CONTROLLERS
        .iter()
        .map(|&(controller, file)| pamsim_loop(dir, stop, fmus, controller, file, false))
        .collect()
}

/// The loop of `controller` (FMU `file`), the plant as Model Exchange when `model_exchange`.
fn pamsim_loop<'f>(
    dir: &Path,
    stop: f64,
    fmus: &'f [(PathBuf, Fmu)],
    controller: &'static str,
    file: &str,
    model_exchange: bool,
) -> Result<PamsimLoop<'f>, Error> {
    let plant = BTreeMap::from([("load".to_owned(), Value::Float(0.0))]);
    let mut s = compare::scenario(dir, file, plant, BTreeMap::new());
    s.stop = stop;
    // The paper's one metric (after 0.5 s), not compare's whole-run one.
    s.metrics.truncate(1);
    if model_exchange {
        for c in s.components.iter_mut().filter(|c| c.name == "plant") {
            c.interface = Some(fmi_cosim::instance::Interface::ModelExchange);
            c.rtol = Some(ME_RTOL);
            c.atol = Some(ME_ATOL);
        }
    }
    let origin = PathBuf::from(format!("bench {controller}"));
    let full = System::build(&s, &origin, fmus)?;
    // One step, without the metric that starts at 0.5 s.
    s.stop = STEP;
    s.metrics.clear();
    let one_step = System::build(&s, &origin, fmus)?;
    Ok(PamsimLoop {
        controller,
        full,
        one_step,
    })
}

/// Runs `system` into memory: its duration, final `plant.y` and first metric's max.
fn run_pamsim(
    system: &System,
    controller: &'static str,
) -> Result<(Duration, f64, f64), BenchError> {
    run_recording(system, controller, "plant.y")
}

/// Runs `system` into memory: its duration, the final value of `column` and the first
/// metric's max (NaN without metrics).
fn run_recording(
    system: &System,
    controller: &'static str,
    column: &'static str,
) -> Result<(Duration, f64, f64), BenchError> {
    let rows = usize::try_from(system.recorded_rows()).unwrap_or(0);
    let mut rec = MemoryRecorder::with_rows(rows);
    let began = Instant::now();
    let summary = system.run(&mut rec)?;
    let elapsed = began.elapsed();
    let y = rec
        .column(column)
        .and_then(|c| c.last().copied())
        .ok_or(BenchError::NoRecording { controller, column })?;
    let max = summary.metrics.first().map_or(f64::NAN, |m| m.max);
    Ok((elapsed, y, max))
}

fn agree(
    controller: &'static str,
    master: &'static str,
    what: &'static str,
    direct: f64,
    other: f64,
) -> Result<(), BenchError> {
    agree_ways(controller, "direct", master, what, direct, other)
}

/// `reference` and `master` end within [`AGREEMENT`].
fn agree_ways(
    controller: &'static str,
    reference: &'static str,
    master: &'static str,
    what: &'static str,
    direct: f64,
    other: f64,
) -> Result<(), BenchError> {
    // Also refuses NaN on either side.
    if (direct - other).abs() <= AGREEMENT {
        Ok(())
    } else {
        Err(BenchError::Disagree {
            controller,
            reference,
            what,
            master,
            direct,
            other,
        })
    }
}

/// The result `tests/bench_fmpy.py` prints (the `loop_` keys with `--loop-dir`).
#[derive(Debug, Deserialize)]
struct FmpyOutput {
    steps: u64,
    total: Vec<f64>,
    setup: Vec<f64>,
    y_final: f64,
    calls_per_step: u64,
    loop_total: Option<Vec<f64>>,
    loop_setup: Option<Vec<f64>>,
    loop_x_final: Option<f64>,
    loop_calls_per_step: Option<u64>,
}

/// The fmpy NDOTS loop and, with `loop_dir` (the unpacked `Decay` FMU), the two-FMU loop.
fn run_fmpy(
    runner: &FmpyRunner,
    options: &Options,
    steps: u64,
    repeat: usize,
    loop_dir: Option<&Path>,
) -> Result<(Way, Option<Way>), BenchError> {
    let mut command = std::process::Command::new(&runner.python);
    command
        .arg(&runner.script)
        .arg("--fmu-dir")
        .arg(&options.fmu_dir)
        .arg("--stop")
        .arg(options.stop.to_string())
        .arg("--repeat")
        .arg(repeat.to_string());
    if let Some(dir) = loop_dir {
        command.arg("--loop-dir").arg(dir);
    }
    let output = command.output().map_err(|source| BenchError::FmpyStart {
        python: runner.python.clone(),
        source,
    })?;
    let failed = |reason: String| BenchError::Fmpy {
        script: runner.script.clone(),
        reason,
    };
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("");
        return Err(failed(format!("{}: {last}", output.status)));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let out: FmpyOutput =
        toml::from_str(&text).map_err(|e| failed(fmi_cosim::loader::one_line(e.message())))?;
    if out.steps != steps || out.total.is_empty() || out.total.len() != out.setup.len() {
        return Err(failed(format!(
            "expected {steps} steps and {} runs of each kind, got {} steps, {} and {} runs",
            repeat,
            out.steps,
            out.total.len(),
            out.setup.len()
        )));
    }
    let timing = |seconds: &[f64]| -> Result<Timing, BenchError> {
        let runs = seconds
            .iter()
            .map(|&s| Duration::try_from_secs_f64(s).map_err(|e| failed(format!("time {s}: {e}"))))
            .collect::<Result<_, _>>()?;
        Ok(Timing { runs })
    };
    let ndots = Way {
        whole: timing(&out.total)?,
        setup: timing(&out.setup)?,
        y_final: out.y_final,
        max_error: f64::NAN,
        calls_per_step: Some(out.calls_per_step),
    };
    let master_loop = match (loop_dir, out.loop_total, out.loop_setup, out.loop_x_final) {
        (None, ..) => None,
        (Some(_), Some(total), Some(setup), Some(x)) if total.len() == setup.len() => Some(Way {
            whole: timing(&total)?,
            setup: timing(&setup)?,
            y_final: x,
            max_error: f64::NAN,
            calls_per_step: out.loop_calls_per_step,
        }),
        (Some(_), ..) => {
            return Err(failed(
                "no complete loop_total, loop_setup and loop_x_final for --loop-dir".into(),
            ));
        }
    };
    Ok((ndots, master_loop))
}

/// A C test FMU of the checkout: `{stem}.c` and `{stem}.xml`, whose model identifier (the
/// `modelIdentifier` of the XML) names its binary.
#[derive(Debug, Clone, Copy)]
pub struct CFmu {
    /// File stem of the source and the model description.
    pub stem: &'static str,
    /// Model identifier, the binary's name.
    pub identifier: &'static str,
    /// Its FMI version, which names the folder of `binaries` for this machine.
    pub version: FmiVersion,
}

/// The FMI 2.0 test FMU `Decay` (`decay.c`).
pub const DECAY: CFmu = CFmu {
    stem: "decay",
    identifier: "Decay",
    version: FmiVersion::Fmi2,
};
/// The FMI 3.0 test FMU `Decay3` (`decay3.c`), the model of `Decay` with Event Mode.
pub const DECAY3: CFmu = CFmu {
    stem: "decay3",
    identifier: "Decay3",
    version: FmiVersion::Fmi3,
};

/// Builds the C test FMU `c` (as [`DECAY`]) as an unpacked FMU in `into` from its source and
/// model description in `source_dir`, with the C compiler `cc` on PATH; the reason when it
/// cannot.
///
/// The FMU is compiled at run time rather than shipped or built by cargo: it is a test asset
/// of the repository (the one `runtime/cosim/tests` compiles), a binary in the repository would
/// be one more artefact to keep in step with its source, and a build script would make every
/// build of pamsim need a C compiler for one row of the benchmark. A user without the checkout
/// or without `cc` gets the rest of the table and one line saying why the row is missing.
pub fn build_c_fmu(source_dir: &Path, c: CFmu, into: &Path) -> Result<PathBuf, String> {
    let source = source_dir.join(format!("{}.c", c.stem));
    let xml = source_dir.join(format!("{}.xml", c.stem));
    if !source.is_file() || !xml.is_file() {
        return Err(format!(
            "no {stem}.c and {stem}.xml in {}",
            source_dir.display(),
            stem = c.stem
        ));
    }
    let platform = match c.version {
        FmiVersion::Fmi2 => platform_folder(),
        FmiVersion::Fmi3 => platform_folder3(),
    }
    .ok_or("no FMI platform folder for this machine")?;
    let fmu = into.join(c.identifier);
    let binaries = fmu.join("binaries").join(platform);
    std::fs::create_dir_all(&binaries)
        .and_then(|()| std::fs::copy(&xml, fmu.join("modelDescription.xml")))
        .map_err(|e| format!("{}: {e}", fmu.display()))?;
    let library = binaries.join(format!("{}.so", c.identifier));
    cc(
        &source,
        ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-o"],
        &library,
        &[],
    )?;
    Ok(fmu)
}

/// Compiles `source` with `cc` on PATH: `cc FLAGS OUT SOURCE LIBS`; the reason, with the
/// compiler's first line, when it cannot.
pub(crate) fn cc<const N: usize>(
    source: &Path,
    flags: [&str; N],
    out: &Path,
    libs: &[&str],
) -> Result<(), String> {
    let output = std::process::Command::new("cc")
        .args(flags)
        .arg(out)
        .arg(source)
        .args(libs)
        .output()
        .map_err(|e| format!("cannot run cc: {e}"))?;
    if output.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&output.stderr);
    Err(format!(
        "cc {}: {}: {}",
        source.display(),
        output.status,
        stderr.lines().next().unwrap_or("")
    ))
}

/// The master-overhead scenario of the unpacked test FMU `fmu` over `stop`: `a.x -> b.u`, and
/// with `feedback` also `b.y -> a.u`, where `a` decays at [`FEEDBACK_K`] so that the loop
/// decays too.
fn master_loop_scenario(fmu: &Path, stop: f64, feedback: bool) -> Result<Scenario, Error> {
    let steps = (stop / STEP).round() as u64;
    let (a_parameters, back) = if feedback {
        (
            format!("parameters = {{ k = {FEEDBACK_K:?} }}\n"),
            "[[connection]]\nfrom = \"b.y\"\nto = \"a.u\"\n",
        )
    } else {
        (String::new(), "")
    };
    let text = format!(
        "start = 0.0\nstop = {stop:?}\nstep = {STEP:?}\nrecord_every = {every}\n\
         record = [\"{MASTER_LOOP_PROBE}\"]\n\
         [[component]]\nname = \"a\"\nfmu = {path:?}\n{a_parameters}\
         [[component]]\nname = \"b\"\nfmu = {path:?}\n\
         [[connection]]\nfrom = \"a.x\"\nto = \"b.u\"\n{back}",
        every = steps.max(1),
        path = fmu.display().to_string(),
    );
    Scenario::parse(
        &text,
        Path::new(MASTER_LOOP_ORIGIN),
        fmu.parent().unwrap_or(fmu),
    )
}

/// A master-overhead loop built twice: over the benchmark's model time and over one step (its
/// setup).
fn loop_systems<'f>(
    scenario: &Scenario,
    fmus: &'f [(PathBuf, Fmu)],
) -> Result<(System<'f>, System<'f>), Error> {
    let origin = Path::new(MASTER_LOOP_ORIGIN);
    let full = System::build(scenario, origin, fmus)?;
    let mut one = scenario.clone();
    one.stop = STEP;
    Ok((full, System::build(&one, origin, fmus)?))
}

/// Runs `systems` (full, one step) once each into `way`, kept when `counted`.
fn time_master_loop(
    systems: &(System, System),
    name: &'static str,
    way: &mut Way,
    counted: bool,
) -> Result<(), BenchError> {
    let (setup, _, _) = run_recording(&systems.1, name, MASTER_LOOP_PROBE)?;
    let (whole, x, _) = run_recording(&systems.0, name, MASTER_LOOP_PROBE)?;
    if counted {
        way.whole.runs.push(whole);
        way.setup.runs.push(setup);
    }
    way.y_final = x;
    Ok(())
}

/// Column and display name of the master-overhead loop.
const MASTER_LOOP: &str = "two Decay FMUs, a.x -> b.u";
/// Display name of the master-overhead loop with a feedback.
const FEEDBACK_LOOP: &str = "two Decay FMUs, a.x -> b.u, b.y -> a.u";
/// Decay rate of `a` in the feedback loop \[1/s\]: above the 3 of `b.y = 3 b.u`, so that `a.x`
/// decays as `exp(-(FEEDBACK_K - 3) t)`.
const FEEDBACK_K: f64 = 4.0;
const MASTER_LOOP_PROBE: &str = "b.x";
/// Where errors of the master-overhead scenario say they come from.
const MASTER_LOOP_ORIGIN: &str = "<bench master loop>";

/// Runs every measurement; `progress` receives one line per stage.
pub fn run(options: &Options, progress: &mut dyn FnMut(&str)) -> Result<Report, BenchError> {
    let dir = &options.fmu_dir;
    let repeat = options.repeat.max(1);
    let steps = (options.stop / STEP).round() as u64;
    let fmus: Vec<(PathBuf, Fmu)> = compare::FMU_FILES
        .iter()
        .map(|f| {
            let path = dir.join(f);
            Fmu::load(&path).map(|fmu| (path, fmu))
        })
        .collect::<Result<_, _>>()?;
    let loops = pamsim_loops(dir, options.stop, &fmus)?;
    let has_me = fmus.iter().any(|(_, f)| {
        f.model_name() == "PamPlant"
            && f.has_interface(fmi_cosim::instance::Interface::ModelExchange)
    });
    let me_loop = match CONTROLLERS.iter().find(|(c, _)| *c == "NDOTS") {
        Some(&(controller, file)) if has_me => Some(pamsim_loop(
            dir,
            options.stop,
            &fmus,
            controller,
            file,
            true,
        )?),
        _ => None,
    };
    let fmus3: Vec<(PathBuf, Fmu)> = match &options.fmu3_dir {
        Some(dir3) => compare::FMU_FILES
            .iter()
            .map(|f| {
                let path = dir3.join(f);
                Fmu::load(&path).map(|fmu| (path, fmu))
            })
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    let loops3 = match &options.fmu3_dir {
        Some(dir3) => Some(pamsim_loops(dir3, options.stop, &fmus3)?),
        None => None,
    };
    let mut csv_scenario = Scenario::parse(BUILT_IN, Path::new("<built-in scenario>"), dir)?;
    csv_scenario.stop = options.stop;
    let csv_system = System::build(
        &csv_scenario,
        Path::new("<built-in scenario>"),
        fmus.as_slice(),
    )?;
    let mut every = csv_scenario.clone();
    every.record_every = 1;
    every
        .record
        .extend(EVERY_STEP_EXTRA.iter().map(|&r| r.to_owned()));
    let every_system = System::build(&every, Path::new("<built-in scenario>"), fmus.as_slice())?;
    let mut bare = csv_scenario.clone();
    bare.record_every = steps.max(1);
    let bare_system = System::build(&bare, Path::new("<built-in scenario>"), fmus.as_slice())?;
    let scratch = tempfile::tempdir().map_err(|e| Error::io(std::env::temp_dir(), e))?;
    let csv_path = scratch.path().join("bench.csv");
    let recordings = Recordings {
        every: &every_system,
        bare: &bare_system,
        csv_path: &csv_path,
        pamsim: options.pamsim.as_deref(),
        fmu_dir: dir,
        stop: options.stop,
    };
    let bare_exe = bare::build(scratch.path());
    let plant_y = vr_of(&fmus, "PamPlant", "y").map(|vr| ("plant", vr));
    let bare_plans: Vec<_> = loops
        .iter()
        .map(|l| bare_plan(&bare_exe, &l.full, l.controller, plant_y, scratch.path()))
        .collect();
    let build = |c: CFmu| match &options.decay_dir {
        Some(d) => build_c_fmu(d, c, scratch.path()),
        None => Err("not asked for".to_owned()),
    };
    let decay = build(DECAY);
    // The feedback loop runs through both versions or not at all.
    let decays = decay.clone().and_then(|d| Ok((d, build(DECAY3)?)));
    let chain = match &decay {
        Ok(d) => Some(master_loop_scenario(d, options.stop, false)?),
        Err(_) => None,
    };
    let feedbacks = match &decays {
        Ok((d, d3)) => Some((
            master_loop_scenario(d, options.stop, true)?,
            master_loop_scenario(d3, options.stop, true)?,
        )),
        Err(_) => None,
    };
    // Decay for the chain and the FMI 2.0 feedback loop, Decay3 for the FMI 3.0 one.
    let mut loop_fmus = Vec::new();
    if let Some(s) = &chain {
        loop_fmus.extend(load_fmus(s)?);
    }
    if let Some((_, s3)) = &feedbacks {
        loop_fmus.extend(load_fmus(s3)?);
    }
    let chain_systems = match &chain {
        Some(s) => Some(loop_systems(s, &loop_fmus)?),
        None => None,
    };
    let feedback_systems = match &feedbacks {
        Some((s2, s3)) => Some((loop_systems(s2, &loop_fmus)?, loop_systems(s3, &loop_fmus)?)),
        None => None,
    };
    let calls = |s: &(System, System)| Way {
        calls_per_step: Some(s.0.calls_per_step()),
        ..Way::default()
    };
    let mut master_loop = chain_systems.as_ref().map(calls).unwrap_or_default();
    let chain_b_x = vr_of(&loop_fmus, "Decay", "x").map(|vr| ("b", vr));
    let chain_bare_plan = chain_systems
        .as_ref()
        .map(|(full, _)| bare_plan(&bare_exe, full, MASTER_LOOP, chain_b_x, scratch.path()));
    let mut chain_bare = match &chain_bare_plan {
        Some(plan) => bare_way(plan, master_loop.calls_per_step),
        None => Err("the loop was not run".to_owned()),
    };
    let mut feedback = feedback_systems.as_ref().map(|(f2, f3)| Feedback {
        fmi2: calls(f2),
        fmi3: calls(f3),
    });

    let mut sweep = match &options.sweep {
        Ok(o) => Ok(scaling::Runner::new(o)?),
        Err(why) => Err(why.clone()),
    };

    let design_error = |controller| move |source| BenchError::Design { controller, source };
    let mut commands = Vec::with_capacity(usize::try_from(steps).unwrap_or(0));
    run_direct(ndots, steps, Some(&mut commands)).map_err(design_error("NDOTS"))?;

    let mut results: Vec<LoopBench> = loops
        .iter()
        .zip(&bare_plans)
        .map(|(l, plan)| LoopBench {
            controller: l.controller,
            direct: Way::default(),
            pamsim: Way {
                calls_per_step: Some(l.full.calls_per_step()),
                ..Way::default()
            },
            pamsim3: loops3.as_ref().map(|_| Way::default()),
            fmpy: None,
            pamsim_me: None,
            bare: bare_way(plan, Some(l.full.calls_per_step())),
        })
        .collect();
    let mut csv = Timing::default();
    let mut every_step = Timing::default();
    let mut unrecorded = Timing::default();
    let mut process: Result<Timing, String> = match &options.pamsim {
        Some(_) => Ok(Timing::default()),
        None => Err("no pamsim executable given".to_owned()),
    };
    let mut fmpy_master_loop = None;
    let mut plant = Timing::default();
    let mut synthesis = Timing::default();
    // Round 0 warms caches and page tables and is not counted.
    for round in 0..=repeat {
        progress(&if round == 0 {
            "bench: warm-up round".to_owned()
        } else {
            format!("bench: round {round}/{repeat}")
        });
        let counted = round > 0;
        time_loops(&loops, loops3.as_deref(), &mut results, steps, counted)?;
        time_bare(&bare_plans, &mut results, counted)?;
        if let Some(me) = &me_loop {
            time_model_exchange(me, &mut results, counted)?;
        }
        if let Some(systems) = &chain_systems {
            time_master_loop(systems, MASTER_LOOP, &mut master_loop, counted)?;
            if let (Some(Ok(plan)), Ok(way)) = (&chain_bare_plan, &mut chain_bare)
                && let Err(why) = time_bare_way(plan, MASTER_LOOP, &master_loop, way, counted)?
            {
                chain_bare = Err(why);
            }
        }
        if let (Some((f2, f3)), Some(ways)) = (&feedback_systems, &mut feedback) {
            time_master_loop(f2, FEEDBACK_LOOP, &mut ways.fmi2, counted)?;
            time_master_loop(f3, FEEDBACK_LOOP, &mut ways.fmi3, counted)?;
            // The same arithmetic in the same order through either version.
            agree_ways(
                FEEDBACK_LOOP,
                "FMI 2.0",
                "FMI 3.0",
                "final b.x",
                ways.fmi2.y_final,
                ways.fmi3.y_final,
            )?;
        }
        let (elapsed, plant_elapsed, synthesis_elapsed) =
            time_others(&csv_system, &csv_path, &commands)?;
        if counted {
            csv.runs.push(elapsed);
            plant.runs.push(plant_elapsed);
            synthesis.runs.push(synthesis_elapsed);
        }
        let (every, bare) = recordings.time_csv()?;
        if counted {
            every_step.runs.push(every);
            unrecorded.runs.push(bare);
        }
        if let Ok(runs) = &mut process {
            match recordings.time_process() {
                Ok(d) if counted => runs.runs.push(d),
                Ok(_) => {}
                Err(why) => process = Err(why),
            }
        }
        if let Ok(runner) = &mut sweep {
            runner.round(counted)?;
        }
    }

    if let Some(runner) = &options.fmpy {
        progress(&format!("bench: fmpy, {repeat} runs of each kind"));
        let loop_dir = decay.as_deref().ok();
        let (way, fmpy_loop) = run_fmpy(runner, options, steps, repeat, loop_dir)?;
        if let Some(f) = &fmpy_loop {
            // The same arithmetic in the same order: the same final state.
            agree_ways(
                MASTER_LOOP,
                "pamsim",
                "fmpy",
                "final b.x",
                master_loop.y_final,
                f.y_final,
            )?;
        }
        fmpy_master_loop = fmpy_loop;
        if let Some(ndots) = results.iter_mut().find(|l| l.controller == "NDOTS") {
            agree(
                "NDOTS",
                "fmpy",
                "final y [m]",
                ndots.direct.y_final,
                way.y_final,
            )?;
            ndots.fmpy = Some(way);
        }
    }
    Ok(Report {
        stop: options.stop,
        steps,
        repeat,
        loops: results,
        csv,
        csv_rows: csv_system.recorded_rows(),
        every_step,
        // The CSV has a time column before the labels.
        every_step_shape: (
            every_system.recorded_rows(),
            every_system.labels().len() + 1,
        ),
        unrecorded,
        process,
        plant,
        synthesis,
        master_loop: match decay {
            Ok(_) => Ok(MasterLoop {
                pamsim: master_loop,
                fmpy: fmpy_master_loop,
                bare: chain_bare,
            }),
            Err(reason) => Err(reason),
        },
        // Built whenever both FMUs were.
        feedback: feedback.ok_or_else(|| decays.err().unwrap_or_default()),
        instructions: None,
        sweep: sweep.map(scaling::Runner::finish),
    })
}

/// One round of the direct and pamsim loops of every controller (and the FMI 3.0 ones of
/// `loops3`), checked to agree; the times are kept when the round is `counted`.
fn time_loops(
    loops: &[PamsimLoop],
    loops3: Option<&[PamsimLoop]>,
    results: &mut [LoopBench],
    steps: u64,
    counted: bool,
) -> Result<(), BenchError> {
    let design_error = |controller| move |source| BenchError::Design { controller, source };
    for (i, (l, result)) in loops.iter().zip(results.iter_mut()).enumerate() {
        let direct = match l.controller {
            "PID" => run_direct(pid, steps, None),
            "TS" => run_direct(|| ts_law().map(TsLoop), steps, None),
            _ => run_direct(ndots, steps, None),
        }
        .map_err(design_error(l.controller))?;
        let (setup, _, _) = run_pamsim(&l.one_step, l.controller)?;
        let (whole, y, max) = run_pamsim(&l.full, l.controller)?;
        agree(l.controller, "pamsim", "final y [m]", direct.y_final, y)?;
        agree(
            l.controller,
            "pamsim",
            "max tracking error [m]",
            direct.max_error,
            max,
        )?;
        if counted {
            result.direct.whole.runs.push(direct.whole);
            result.direct.setup.runs.push(direct.setup);
            result.pamsim.whole.runs.push(whole);
            result.pamsim.setup.runs.push(setup);
        }
        (result.direct.y_final, result.direct.max_error) = (direct.y_final, direct.max_error);
        (result.pamsim.y_final, result.pamsim.max_error) = (y, max);
        if let (Some(l3), Some(way)) = (loops3.and_then(|l3| l3.get(i)), &mut result.pamsim3) {
            let (setup, _, _) = run_pamsim(&l3.one_step, l3.controller)?;
            let (whole, y3, max3) = run_pamsim(&l3.full, l3.controller)?;
            // The same binaries through the other API: the same bits.
            agree(l.controller, "pamsim FMI 3.0", "final y [m]", y, y3)?;
            agree(
                l.controller,
                "pamsim FMI 3.0",
                "max tracking error [m]",
                max,
                max3,
            )?;
            if counted {
                way.whole.runs.push(whole);
                way.setup.runs.push(setup);
            }
            (way.y_final, way.max_error) = (y3, max3);
        }
    }
    Ok(())
}

/// The bare master's plan for `system` (`name` in file names and messages), which must end on
/// `probe` (instance, value reference) as pamsim does, or why it cannot run through it.
fn bare_plan(
    exe: &Result<PathBuf, String>,
    system: &System,
    name: &str,
    probe: Option<(&str, u32)>,
    scratch: &Path,
) -> Result<BarePlan, String> {
    let exe = exe.clone()?;
    let run = system
        .plain_fmi2()
        .ok_or("the loop is not plain FMI 2.0 co-simulation on Reals")?;
    let (instance, vr) = probe.ok_or("no variable to compare")?;
    let y_slot = bare::slot_of(&run, instance, vr)
        .ok_or_else(|| format!("the loop reads no {instance} value of reference {vr}"))?;
    let plan = scratch.join(format!("bare-{}.txt", name.replace([' ', '>', ','], "_")));
    std::fs::write(&plan, bare::plan_text(&run)).map_err(|e| format!("{}: {e}", plan.display()))?;
    Ok(BarePlan { exe, plan, y_slot })
}

/// The value reference of `variable` of the FMU of model `model` among `fmus`.
fn vr_of(fmus: &[(PathBuf, Fmu)], model: &str, variable: &str) -> Option<u32> {
    fmus.iter()
        .find(|(_, f)| f.model_name() == model)
        .and_then(|(_, f)| f.variable(variable))
        .map(|v| v.vr)
}

/// The bare master's way before its first run: empty with `calls` per step, or why it has no
/// plan.
fn bare_way(plan: &Result<BarePlan, String>, calls: Option<u64>) -> Result<Way, String> {
    match plan {
        Ok(_) => Ok(Way {
            calls_per_step: calls,
            ..Way::default()
        }),
        Err(why) => Err(why.clone()),
    }
}

/// What [`time_bare`] runs for one loop.
struct BarePlan {
    exe: PathBuf,
    plan: PathBuf,
    y_slot: usize,
}

/// One round of the bare master on each loop with a plan ([`time_bare_way`]); a bare master
/// that fails leaves its row saying why.
fn time_bare(
    plans: &[Result<BarePlan, String>],
    results: &mut [LoopBench],
    counted: bool,
) -> Result<(), BenchError> {
    for (plan, result) in plans.iter().zip(results.iter_mut()) {
        let (Ok(plan), Ok(way)) = (plan, &mut result.bare) else {
            continue;
        };
        if let Err(why) = time_bare_way(plan, result.controller, &result.pamsim, way, counted)? {
            result.bare = Err(why);
        }
    }
    Ok(())
}

/// One run of the bare master on `plan` into `way`, checked to end on the final value of
/// `pamsim`, the same loop's pamsim way (the same calls in the same order: the same bits); the
/// time is kept when `counted`. `Ok(Err(why))` when the bare master failed.
fn time_bare_way(
    plan: &BarePlan,
    name: &'static str,
    pamsim: &Way,
    way: &mut Way,
    counted: bool,
) -> Result<Result<(), String>, BenchError> {
    let (elapsed, values) = match bare::run(&plan.exe, &plan.plan) {
        Ok(run) => run,
        Err(why) => return Ok(Err(why)),
    };
    let y = values.get(plan.y_slot).copied().unwrap_or(f64::NAN);
    agree_ways(
        name,
        "pamsim",
        "bare C master",
        "final value",
        pamsim.y_final,
        y,
    )?;
    way.y_final = y;
    if counted {
        way.whole.runs.push(elapsed);
    }
    Ok(Ok(()))
}

/// One round of the NDOTS loop with the plant as Model Exchange, checked against the
/// co-simulation loop's end; the times are kept when the round is `counted`.
fn time_model_exchange(
    me: &PamsimLoop,
    results: &mut [LoopBench],
    counted: bool,
) -> Result<(), BenchError> {
    let Some(result) = results.iter_mut().find(|l| l.controller == me.controller) else {
        return Ok(());
    };
    let (setup, _, _) = run_pamsim(&me.one_step, me.controller)?;
    let (whole, y, max) = run_pamsim(&me.full, me.controller)?;
    if (y - result.pamsim.y_final).abs() > ME_AGREEMENT {
        return Err(BenchError::Disagree {
            controller: me.controller,
            reference: "pamsim",
            what: "final y [m]",
            master: "pamsim, the plant as Model Exchange",
            direct: result.pamsim.y_final,
            other: y,
        });
    }
    let way = result.pamsim_me.get_or_insert_with(Way::default);
    if counted {
        way.whole.runs.push(whole);
        way.setup.runs.push(setup);
    }
    (way.y_final, way.max_error) = (y, max);
    Ok(())
}

/// The recording measurements: the built-in scenario recording every step to CSV and recording
/// nothing, and the whole `pamsim run` process.
struct Recordings<'a, 'f> {
    every: &'a System<'f>,
    bare: &'a System<'f>,
    csv_path: &'a Path,
    pamsim: Option<&'a Path>,
    fmu_dir: &'a Path,
    stop: f64,
}

impl Recordings<'_, '_> {
    /// The every-step CSV run and the run recording nothing.
    fn time_csv(&self) -> Result<(Duration, Duration), BenchError> {
        fresh(self.csv_path);
        let began = Instant::now();
        let mut recorder = CsvRecorder::create(self.csv_path)?;
        let outcome = self.every.run(&mut recorder);
        recorder.finish()?;
        outcome?;
        let every = began.elapsed();
        let began = Instant::now();
        self.bare.run(&mut NoRecorder)?;
        Ok((every, began.elapsed()))
    }

    /// `pamsim run --fmu-dir DIR --stop STOP --out FILE` as a process, from its start to its exit.
    fn time_process(&self) -> Result<Duration, String> {
        let exe = self.pamsim.ok_or("no pamsim executable given")?;
        fresh(self.csv_path);
        let began = Instant::now();
        let out = std::process::Command::new(exe)
            .arg("run")
            .arg("--fmu-dir")
            .arg(self.fmu_dir)
            .arg("--stop")
            .arg(self.stop.to_string())
            .arg("--out")
            .arg(self.csv_path)
            .output()
            .map_err(|e| format!("{}: {e}", exe.display()))?;
        let elapsed = began.elapsed();
        if out.status.success() {
            Ok(elapsed)
        } else {
            Err(format!(
                "pamsim run failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ))
        }
    }
}

/// Removes the file a timed run is about to write, so that the run writes a new file: replacing
/// one makes the file system free the old one's blocks, which is not the writing being timed
/// (replacing the 30 MB of the every-step CSV added about 8 ms to the 55 ms `pamsim run`).
fn fresh(path: &Path) {
    let _ = std::fs::remove_file(path);
}

/// One round of the other measurements: the built-in scenario recorded to CSV, the plant alone
/// on the recorded `commands`, the LMI synthesis.
fn time_others(
    csv_system: &System,
    csv_path: &Path,
    commands: &[f64],
) -> Result<(Duration, Duration, Duration), BenchError> {
    let params = PlantParams::default();
    let fuzzy = FuzzyDesign::paper(Reference::default());
    let design_error = |controller| move |source| BenchError::Design { controller, source };
    fresh(csv_path);
    let began = Instant::now();
    let mut recorder = CsvRecorder::create(csv_path)?;
    let outcome = csv_system.run(&mut recorder);
    recorder.finish()?;
    outcome?;
    let elapsed = began.elapsed();

    let mut p = Plant::new(params, 0.0, 0.0);
    let began = Instant::now();
    for &u in commands {
        p.step(black_box(u), 0.0, STEP);
    }
    black_box(p.y());
    let plant_elapsed = began.elapsed();

    let began = Instant::now();
    let subsystems = FuzzySubsystem::all(black_box(&params), black_box(&fuzzy))
        .map_err(design_error("NDOTS"))?;
    black_box(synthesize_all(&subsystems, ALPHA).map_err(design_error("NDOTS"))?);
    let synthesis_elapsed = began.elapsed();
    Ok((elapsed, plant_elapsed, synthesis_elapsed))
}

/// A speed target and how the run fared.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// What is measured.
    pub name: String,
    /// The measured figure, as printed.
    pub measured: String,
    /// The bound, as printed.
    pub bound: String,
    /// `Some(true)` met, `Some(false)` missed, `None` not judged: not measured, or a run
    /// shorter than the 20 s the targets are stated for.
    pub met: Option<bool>,
}

fn ratio(a: Duration, b: Duration) -> f64 {
    a.as_secs_f64() / b.as_secs_f64()
}

/// The least `pamsim / direct` a loop can reach through this master: the direct loop plus
/// `calls` FMI calls per step, each at `per_call`, what one costs in the `MASTER_LOOP` loop,
/// whose models cost next to nothing. Only FMUs faster than that C FMU, or a master with less to
/// do per call, get below it.
pub fn floor_over_direct(direct_per_step: Duration, calls: u64, per_call: Duration) -> f64 {
    1.0 + calls as f64 * per_call.as_secs_f64() / direct_per_step.as_secs_f64()
}

/// The least `FMI 3.0 / FMI 2.0` a loop can reach through this master: its FMI 2.0 stepping
/// per step plus `premium`, what the `FEEDBACK_LOOP` loop costs more per step through FMI 3.0
/// (its Event Mode at every step, the FMI 3.0 calls) when the models cost nothing. A lower
/// estimate for a loop with more calls per step than that loop's.
pub fn fmi3_floor(fmi2_per_step: Duration, premium: Duration) -> f64 {
    1.0 + premium.as_secs_f64() / fmi2_per_step.as_secs_f64()
}

/// What the feedback loop's stepping costs more per step through FMI 3.0 than through FMI 2.0
/// (none when it costs less).
fn fmi3_premium(f: &Feedback, steps: u64) -> Duration {
    f.fmi3
        .stepping()
        .saturating_sub(f.fmi2.stepping())
        .div_f64(steps as f64)
}

/// What one FMI call of `way` costs on average over its stepping of `steps` steps.
fn per_call(way: &Way, steps: u64) -> Option<Duration> {
    let calls = way.calls_per_step.filter(|&c| c > 0)?;
    Some(way.stepping().div_f64(steps as f64 * calls as f64))
}

/// The speed targets, judged on `report` when it ran the full 20 s loops.
pub fn targets(report: &Report) -> Vec<Target> {
    let full = report.stop == STOP;
    let judged = |met: bool| full.then_some(met);
    let ndots = report.loops.iter().find(|l| l.controller == "NDOTS");
    let mut out = Vec::new();
    for l in &report.loops {
        let r = ratio(l.pamsim.stepping(), l.direct.stepping());
        out.push(Target {
            name: format!("{} stepping, pamsim / direct", l.controller),
            measured: format!("{r:.2}"),
            bound: format!("<= {PAMSIM_OVER_DIRECT_MAX}"),
            met: judged(r <= PAMSIM_OVER_DIRECT_MAX),
        });
    }
    if let Some(l) = ndots {
        let (measured, met) = match &l.fmpy {
            Some(f) => {
                let r = ratio(f.stepping(), l.pamsim.stepping());
                (format!("{r:.0}"), judged(r >= FMPY_OVER_PAMSIM_MIN))
            }
            None => ("not run".into(), None),
        };
        out.push(Target {
            name: "NDOTS stepping, fmpy / pamsim".into(),
            measured,
            bound: format!(">= {FMPY_OVER_PAMSIM_MIN}"),
            met,
        });
        let (measured, met) = match &l.pamsim3 {
            Some(p3) => {
                let r = ratio(p3.stepping(), l.pamsim.stepping());
                (format!("{r:.3}"), judged(r <= FMI3_OVER_FMI2_MAX))
            }
            None => ("not run".into(), None),
        };
        out.push(Target {
            name: "NDOTS stepping, pamsim FMI 3.0 / FMI 2.0".into(),
            measured,
            bound: format!("<= {FMI3_OVER_FMI2_MAX}"),
            met,
        });
    }
    let csv = report.csv.median();
    out.push(Target {
        name: format!(
            "{} s NDOTS through pamsim, CSV every {}th step",
            report.stop,
            compare::RECORD_EVERY
        ),
        measured: format!("{:.3} s", csv.as_secs_f64()),
        bound: format!("< {} s (20 s run)", CSV_RUN_MAX.as_secs_f64()),
        met: judged(csv < CSV_RUN_MAX),
    });
    let (rows, columns) = report.every_step_shape;
    let r = ratio(report.every_step.median(), report.unrecorded.median());
    out.push(Target {
        name: format!("NDOTS, CSV every step ({rows} rows, {columns} columns) / recording nothing"),
        measured: format!("{r:.2}"),
        bound: format!("<= {EVERY_STEP_OVER_UNRECORDED_MAX}"),
        met: judged(r <= EVERY_STEP_OVER_UNRECORDED_MAX),
    });
    let (measured, met) = match (&report.process, ndots) {
        (Ok(p), Some(l)) => {
            let r = ratio(p.median(), l.pamsim.stepping());
            (format!("{r:.2}"), judged(r <= PROCESS_OVER_STEPPING_MAX))
        }
        (Err(why), _) => (format!("not run: {why}"), None),
        (Ok(_), None) => ("not run: no NDOTS loop".to_owned(), None),
    };
    out.push(Target {
        name: "`pamsim run --out`, whole process / NDOTS stepping".into(),
        measured,
        bound: format!("<= {PROCESS_OVER_STEPPING_MAX}"),
        met,
    });
    let s = report.synthesis.median();
    out.push(Target {
        name: "LMI synthesis, 4 subsystems".into(),
        measured: format!("{:.1} ms", s.as_secs_f64() * 1e3),
        bound: format!("< {} ms", SYNTHESIS_MAX.as_millis()),
        met: judged(s < SYNTHESIS_MAX),
    });
    let percent = |x: f64| format!("{:.1} %", x * 1e2);
    let efficiency_bound = format!(">= {}", percent(scaling::EFFICIENCY_MIN));
    let setup_bound = format!("< {}", percent(scaling::SETUP_SHARE_MAX));
    match &report.sweep {
        Ok(sc) => {
            let (e, share) = (sc.efficiency(), sc.setup_share());
            out.push(Target {
                name: format!(
                    "sweep, parallel efficiency 1 -> {} threads (the machine's own: {})",
                    sc.threads,
                    percent(sc.machine_efficiency())
                ),
                measured: percent(e),
                bound: efficiency_bound,
                met: judged(e >= scaling::EFFICIENCY_MIN),
            });
            out.push(Target {
                name: "sweep, per-sample setup / sample".into(),
                measured: percent(share),
                bound: setup_bound,
                met: judged(share < scaling::SETUP_SHARE_MAX),
            });
        }
        Err(why) => {
            for (name, bound) in [
                ("sweep, parallel efficiency", efficiency_bound),
                ("sweep, per-sample setup / sample", setup_bound),
            ] {
                out.push(Target {
                    name: name.into(),
                    measured: format!("not run: {why}"),
                    bound,
                    met: None,
                });
            }
        }
    }
    out
}

fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// The report as Markdown tables: times, ratios, targets.
pub fn table(report: &Report) -> String {
    let steps = report.steps as f64;
    let ns_per_step = |d: Duration| d.as_secs_f64() * 1e9 / steps;
    let per_step = |d: Duration| format!("{:.1} ns", ns_per_step(d));
    // FMI calls per step and the stepping's share of each, where the calls were counted.
    let calls = |w: &Way| match (w.calls_per_step, per_call(w, report.steps)) {
        (Some(c), Some(cost)) => format!("{c} | {:.1} ns", cost.as_secs_f64() * 1e9),
        _ => " | ".to_owned(),
    };
    // One way of one loop: its times, per step and per call.
    let way_row = |s: &mut String, label: &str, name: &str, w: &Way| {
        let _ = writeln!(
            s,
            "| {label} | {name} | {} | {} | {} | {} | {} |",
            ms(w.whole.median()),
            ms(w.setup.median()),
            ms(w.stepping()),
            per_step(w.stepping()),
            calls(w)
        );
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Closed loops of {} s at h = {STEP:e} s ({} steps), medians of {} run(s); setup = the \
         controller design (direct) or a run of one step (instantiation, initialization, LMI \
         synthesis); stepping = whole - setup; per step and per FMI call (get, set, doStep the \
         master calls; not counted for FMI 3.0 Event Mode nor Model Exchange) of the stepping.\n",
        report.stop, report.steps, report.repeat
    );
    let _ = writeln!(
        s,
        "| loop | way | whole run | setup | stepping | per step | FMI calls / step | per FMI call |"
    );
    let _ = writeln!(s, "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for l in report.loops.iter().rev() {
        let ways = [
            ("direct", Some(&l.direct)),
            ("pamsim", Some(&l.pamsim)),
            (
                "bare C master (pamsim's FMI 2.0 calls, nothing else)",
                l.bare.as_ref().ok(),
            ),
            ("pamsim FMI 3.0", l.pamsim3.as_ref()),
            ("fmpy", l.fmpy.as_ref()),
            ("pamsim, plant as Model Exchange", l.pamsim_me.as_ref()),
        ];
        for (name, way) in ways {
            if let Some(w) = way {
                way_row(&mut s, l.controller, name, w);
            }
        }
    }
    let mut skipped = None;
    match &report.master_loop {
        Ok(m) => {
            for (name, way) in [
                ("pamsim", Some(&m.pamsim)),
                ("bare C master", m.bare.as_ref().ok()),
                ("fmpy", m.fmpy.as_ref()),
            ] {
                if let Some(w) = way {
                    way_row(&mut s, &format!("{MASTER_LOOP} (master overhead)"), name, w);
                }
            }
        }
        Err(reason) => skipped = Some(reason),
    }
    if let Ok(f) = &report.feedback {
        for (name, w) in [
            ("pamsim", &f.fmi2),
            ("pamsim FMI 3.0 (Decay3, b in Event Mode)", &f.fmi3),
        ] {
            way_row(&mut s, FEEDBACK_LOOP, name, w);
        }
    }
    let csv = report.csv.median();
    let _ = writeln!(
        s,
        "| NDOTS, CSV every {}th step ({} rows) | pamsim | {} | | | {} | | |",
        compare::RECORD_EVERY,
        report.csv_rows,
        ms(csv),
        per_step(csv)
    );
    let (rows, columns) = report.every_step_shape;
    let every = report.every_step.median();
    let _ = writeln!(
        s,
        "| NDOTS, CSV every step ({rows} rows, {columns} columns) | pamsim | {} | | | {} | | |",
        ms(every),
        per_step(every)
    );
    let bare = report.unrecorded.median();
    let _ = writeln!(
        s,
        "| NDOTS, the same loop recording nothing | pamsim | {} | | | {} | | |",
        ms(bare),
        per_step(bare)
    );
    if let Ok(p) = &report.process {
        let _ = writeln!(
            s,
            "| `pamsim run --fmu-dir DIR --out FILE` (built-in NDOTS scenario), whole process | pamsim | {} | | | | | |",
            ms(p.median())
        );
    }
    let plant = report.plant.median();
    let _ = writeln!(
        s,
        "| plant alone (NDOTS commands) | direct | {} | | {} | {} | | |",
        ms(plant),
        ms(plant),
        per_step(plant)
    );
    let _ = writeln!(
        s,
        "| LMI synthesis, 4 subsystems | direct | {} | | | | | |",
        ms(report.synthesis.median())
    );
    if let Some(reason) = skipped {
        let _ = writeln!(s, "\nNo {MASTER_LOOP} (master overhead): {reason}.");
    }
    if let Ok(MasterLoop {
        bare: Err(reason), ..
    }) = &report.master_loop
    {
        let _ = writeln!(s, "\nNo {MASTER_LOOP} through the bare C master: {reason}.");
    }
    if let Err(reason) = &report.feedback {
        let _ = writeln!(s, "\nNo {FEEDBACK_LOOP} through FMI 2.0 and 3.0: {reason}.");
    }
    for l in &report.loops {
        if let Err(reason) = &l.bare {
            let _ = writeln!(
                s,
                "\nNo {} loop through the bare C master: {reason}.",
                l.controller
            );
        }
    }
    if let Some(i) = &report.instructions {
        let _ = writeln!(s, "\nInstructions per step: {i}");
    }
    if let Ok(sc) = &report.sweep {
        scaling_table(&mut s, sc);
    }

    ratios(&mut s, report);
    target_table(&mut s, report);
    agreement(&mut s, report);
    s
}

/// The sweep's runs: times, loops per second, efficiencies and the setup's share.
fn scaling_table(s: &mut String, sc: &Scaling) {
    let _ = writeln!(
        s,
        "\nSweep scaling, {}: {} samples, {} loops of {} s, medians of {} run(s):\n",
        sc.file.display(),
        sc.samples,
        sc.loops,
        sc.model_time,
        sc.one.runs.len()
    );
    let _ = writeln!(s, "| run | wall time | loops/s | |");
    let _ = writeln!(s, "| --- | ---: | ---: | --- |");
    let n = sc.threads;
    let rows = [
        ("1 thread".to_owned(), sc.one.median(), 1, String::new()),
        (
            format!("{n} threads"),
            sc.many.median(),
            1,
            format!("parallel efficiency {:.1} %", sc.efficiency() * 1e2),
        ),
        (
            format!("{n} one-thread runs at once"),
            sc.copies.median(),
            n,
            format!(
                "the machine's own efficiency {:.1} %",
                sc.machine_efficiency() * 1e2
            ),
        ),
        (
            "every loop for one step (the setup), 1 thread".to_owned(),
            sc.setup.median(),
            1,
            format!("{:.1} % of the 1-thread run", sc.setup_share() * 1e2),
        ),
    ];
    for (run, d, copies, note) in rows {
        let _ = writeln!(
            s,
            "| {run} | {:.2} s | {:.1} | {note} |",
            d.as_secs_f64(),
            (copies * sc.loops) as f64 / d.as_secs_f64()
        );
    }
}

/// The ratios of the ways' times, per controller.
fn ratios(s: &mut String, report: &Report) {
    let _ = writeln!(s, "\n| ratio | whole run | stepping |");
    let _ = writeln!(s, "| --- | ---: | ---: |");
    for l in report.loops.iter().rev() {
        let _ = writeln!(
            s,
            "| {} pamsim / direct | {:.2} | {:.2} |",
            l.controller,
            ratio(l.pamsim.whole.median(), l.direct.whole.median()),
            ratio(l.pamsim.stepping(), l.direct.stepping())
        );
        if let Some(p3) = &l.pamsim3 {
            let _ = writeln!(
                s,
                "| {} pamsim FMI 3.0 / FMI 2.0 | {:.3} | {:.3} |",
                l.controller,
                ratio(p3.whole.median(), l.pamsim.whole.median()),
                ratio(p3.stepping(), l.pamsim.stepping())
            );
        }
        if let Some(f) = &l.fmpy {
            let _ = writeln!(
                s,
                "| {} fmpy / pamsim | {:.0} | {:.0} |",
                l.controller,
                ratio(f.whole.median(), l.pamsim.whole.median()),
                ratio(f.stepping(), l.pamsim.stepping())
            );
        }
        if let Ok(b) = &l.bare {
            let _ = writeln!(
                s,
                "| {} bare C master / direct: the least any master allows with these FMUs | | {:.2} |",
                l.controller,
                ratio(b.stepping(), l.direct.stepping())
            );
        }
        if let Some(me) = &l.pamsim_me {
            let _ = writeln!(
                s,
                "| {} plant as Model Exchange / exact co-simulation plant | {:.1} | {:.1} |",
                l.controller,
                ratio(me.whole.median(), l.pamsim.whole.median()),
                ratio(me.stepping(), l.pamsim.stepping())
            );
        }
    }
    if let Ok(m) = &report.master_loop
        && let Some(cost) = per_call(&m.pamsim, report.steps)
    {
        for l in report.loops.iter().rev() {
            if let Some(calls) = l.pamsim.calls_per_step {
                let direct = l.direct.stepping().div_f64(report.steps as f64);
                let _ = writeln!(
                    s,
                    "| {} least pamsim / direct: direct + {calls} calls per step at the cost of one in the {MASTER_LOOP} loop | | {:.2} |",
                    l.controller,
                    floor_over_direct(direct, calls, cost)
                );
            }
        }
    }
    if let Ok(f) = &report.feedback {
        let _ = writeln!(
            s,
            "| {FEEDBACK_LOOP} pamsim FMI 3.0 / FMI 2.0 | {:.2} | {:.2} |",
            ratio(f.fmi3.whole.median(), f.fmi2.whole.median()),
            ratio(f.fmi3.stepping(), f.fmi2.stepping())
        );
        let premium = fmi3_premium(f, report.steps);
        for l in report.loops.iter().rev().filter(|l| l.pamsim3.is_some()) {
            let fmi2 = l.pamsim.stepping().div_f64(report.steps as f64);
            let _ = writeln!(
                s,
                "| {} least pamsim FMI 3.0 / FMI 2.0: FMI 2.0 + what FMI 3.0 adds per step to the {FEEDBACK_LOOP} loop ({:.1} ns) | | {:.3} |",
                l.controller,
                premium.as_secs_f64() * 1e9,
                fmi3_floor(fmi2, premium)
            );
        }
    }
    if let Ok(MasterLoop {
        pamsim,
        fmpy: Some(f),
        ..
    }) = &report.master_loop
    {
        let _ = writeln!(
            s,
            "| {MASTER_LOOP} fmpy / pamsim | {:.0} | {:.0} |",
            ratio(f.whole.median(), pamsim.whole.median()),
            ratio(f.stepping(), pamsim.stepping())
        );
    }
}

/// The speed targets with PASS or MISS.
fn target_table(s: &mut String, report: &Report) {
    let _ = writeln!(s, "\n| target | measured | bound | |");
    let _ = writeln!(s, "| --- | ---: | ---: | --- |");
    for t in targets(report) {
        let verdict = match t.met {
            Some(true) => "PASS",
            Some(false) => "MISS",
            None => "-",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {verdict} |",
            t.name, t.measured, t.bound
        );
    }
}

/// How closely the ways agree.
fn agreement(s: &mut String, report: &Report) {
    let largest = report
        .loops
        .iter()
        .flat_map(|l| {
            let fmpy = l
                .fmpy
                .as_ref()
                .map(|f| (f.y_final - l.direct.y_final).abs());
            let fmi3 = l.pamsim3.as_ref().map(|p3| {
                (p3.y_final - l.direct.y_final)
                    .abs()
                    .max((p3.max_error - l.direct.max_error).abs())
            });
            [
                (l.pamsim.y_final - l.direct.y_final).abs(),
                (l.pamsim.max_error - l.direct.max_error).abs(),
            ]
            .into_iter()
            .chain(fmpy)
            .chain(fmi3)
        })
        .fold(0.0, f64::max);
    let _ = write!(
        s,
        "\nDirect and pamsim agree on every loop (final y, max tracking error)"
    );
    if report.loops.iter().any(|l| l.pamsim3.is_some()) {
        let _ = write!(s, ", pamsim FMI 3.0 with pamsim FMI 2.0 bit for bit");
    }
    if report.loops.iter().any(|l| l.bare.is_ok()) {
        let _ = write!(s, ", the bare C master with pamsim on the final y");
    }
    if report.loops.iter().any(|l| l.fmpy.is_some()) {
        let _ = write!(s, ", fmpy on the final y of NDOTS");
    }
    let _ = if largest == 0.0 {
        writeln!(s, ": bit for bit (bound {AGREEMENT:e} m).")
    } else {
        writeln!(
            s,
            ": largest difference {largest:e} m (bound {AGREEMENT:e} m)."
        )
    };
    if let Ok(MasterLoop {
        fmpy: Some(f),
        pamsim,
        ..
    }) = &report.master_loop
    {
        let _ = writeln!(
            s,
            "pamsim and fmpy end {MASTER_LOOP} at the same {MASTER_LOOP_PROBE}: difference \
             {:e} (bound {AGREEMENT:e}).",
            (f.y_final - pamsim.y_final).abs()
        );
    }
}

/// The workspace this executable runs in or was built in (the folder holding `fmu/pack`), for
/// the default paths of the fmpy side.
pub fn workspace_root() -> Option<PathBuf> {
    let is_root = |d: &Path| d.join("fmu/pack/Cargo.toml").is_file();
    let from_cwd = std::env::current_dir()
        .ok()
        .and_then(|cwd| cwd.ancestors().find(|d| is_root(d)).map(Path::to_path_buf));
    from_cwd.or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|exe| exe.ancestors().find(|d| is_root(d)).map(Path::to_path_buf))
    })
}
