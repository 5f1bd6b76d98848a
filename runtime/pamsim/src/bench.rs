//! `pamsim bench`: what the paper's closed loop (PamReference + controller + PamPlant, 20 s at
//! h = 1e-4 s) costs three ways, measured in one run so that the ratios share the machine's load:
//!
//! - **direct**: `pam-model` and `pam-control` called in-process with no FMI boundary, the
//!   floor for this math. It computes the same trajectory as the FMUs, so the comparison is
//!   honest: the final `y` and the tracking error must agree within [`AGREEMENT`];
//! - **pamsim**: the packed FMUs through [`System::run`], the FMI 2.0 ones and, beside them, the
//!   FMI 3.0 ones (`target/fmu3`, the same binaries through the FMI 3.0 API, the controllers
//!   exchanging in Event Mode), which must end on the same bits;
//! - **fmpy**: the `FMU2Slave` loop of the test suite (`tests/bench_fmpy.py`), NDOTS only.
//!
//! Each run is split into its setup (direct: the controller design; pamsim and fmpy: a run of one
//! step, which instantiates, initializes and synthesises) and its stepping, the rest. The ratios
//! of the targets are taken on the stepping, the cost per communication step that long runs and
//! sweeps pay. Every figure is the median of `repeat` runs; the in-process kinds alternate round
//! by round after a warm-up round, and fmpy runs last in its own process.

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
use fmi_cosim::loader::Fmu;
use fmi_cosim::master::System;
use fmi_cosim::record::{CsvRecorder, MemoryRecorder};
use fmi_cosim::scenario::{Scenario, Value};

/// Model time of a full benchmark run [s] (200 000 steps).
pub const STOP: f64 = compare::STOP;
/// Model time of `--quick` [s]: the tracking metric (from 0.5 s on) then covers 5 001 points.
pub const QUICK_STOP: f64 = 1.0;
/// Direct and FMU runs must end within this distance [m]: both do the same arithmetic in the same
/// order, so only rounding in the last bits of a position of about 1e-2 m may differ.
pub const AGREEMENT: f64 = 1e-12;
/// The Model Exchange plant ends within this distance [m] of the co-simulation one: pamsim's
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
/// PidController's default bias: the nominal holding pressure at y = 0 [Pa]
/// (docs/paper-reading.md, Controllers).
const PID_BIAS: f64 = (1.0 * 9.81 + 202.32) / 0.007;
/// Speed targets of the benchmark: pamsim at most 1.5 times the in-process loop, fmpy at least
/// 50 times slower than pamsim, 20 s recorded to CSV in under 0.1 s, the LMI synthesis under 50 ms.
const PAMSIM_OVER_DIRECT_MAX: f64 = 1.5;
const FMPY_OVER_PAMSIM_MIN: f64 = 50.0;
const CSV_RUN_MAX: Duration = Duration::from_millis(100);
/// The FMI 3.0 loop's stepping at most 10 % slower than the FMI 2.0 loop's.
const FMI3_OVER_FMI2_MAX: f64 = 1.10;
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
        "{controller} loop: {what} differs between direct ({direct:e}) and {master} ({other:e}), \
         |difference| = {:e} > {AGREEMENT:e}", (direct - other).abs()
    )]
    Disagree {
        /// Controller display name.
        controller: &'static str,
        /// The quantity compared.
        what: &'static str,
        /// `pamsim` or `fmpy`.
        master: &'static str,
        /// Direct value [m].
        direct: f64,
        /// The master's value [m].
        other: f64,
    },
    /// The pamsim run recorded no `plant.y`.
    #[error("{controller} loop: pamsim recorded no plant.y")]
    NoRecording {
        /// Controller display name.
        controller: &'static str,
    },
    /// The Python interpreter could not be started.
    #[error("fmpy benchmark: cannot run {}: {source} (run bash tests/setup.sh, or pass --no-fmpy)", python.display())]
    FmpyStart {
        /// The interpreter.
        python: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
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
            BenchError::Disagree { .. } | BenchError::NoRecording { .. } => 1,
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
    /// Model time of each closed loop [s], a whole number of steps.
    pub stop: f64,
    /// Runs of each measurement (at least 1).
    pub repeat: usize,
    /// The fmpy side, or `None` to skip it.
    pub fmpy: Option<FmpyRunner>,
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
    /// Final plant position [m].
    pub y_final: f64,
    /// Max of `|y_ref - y|` from 0.5 s on [m] (not measured by fmpy: NaN).
    pub max_error: f64,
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
}

/// Everything one benchmark run measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// Model time of each loop [s].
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
    /// The plant alone over the NDOTS loop's command sequence, no FMI.
    pub plant: Timing,
    /// LMI synthesis of the four subsystems (the default design).
    pub synthesis: Timing,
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
    let rows = usize::try_from(system.recorded_rows()).unwrap_or(0);
    let mut rec = MemoryRecorder::with_rows(rows);
    let began = Instant::now();
    let summary = system.run(&mut rec)?;
    let elapsed = began.elapsed();
    let y = rec
        .column("plant.y")
        .and_then(|c| c.last().copied())
        .ok_or(BenchError::NoRecording { controller })?;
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
    // Also refuses NaN on either side.
    if (direct - other).abs() <= AGREEMENT {
        Ok(())
    } else {
        Err(BenchError::Disagree {
            controller,
            what,
            master,
            direct,
            other,
        })
    }
}

/// The result `tests/bench_fmpy.py` prints.
#[derive(Debug, Deserialize)]
struct FmpyOutput {
    steps: u64,
    total: Vec<f64>,
    setup: Vec<f64>,
    y_final: f64,
}

fn run_fmpy(
    runner: &FmpyRunner,
    options: &Options,
    steps: u64,
    repeat: usize,
) -> Result<Way, BenchError> {
    let output = std::process::Command::new(&runner.python)
        .arg(&runner.script)
        .arg("--fmu-dir")
        .arg(&options.fmu_dir)
        .arg("--stop")
        .arg(options.stop.to_string())
        .arg("--repeat")
        .arg(repeat.to_string())
        .output()
        .map_err(|source| BenchError::FmpyStart {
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
    Ok(Way {
        whole: timing(&out.total)?,
        setup: timing(&out.setup)?,
        y_final: out.y_final,
        max_error: f64::NAN,
    })
}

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
    let scratch = tempfile::tempdir().map_err(|e| Error::io(std::env::temp_dir(), e))?;
    let csv_path = scratch.path().join("bench.csv");

    let design_error = |controller| move |source| BenchError::Design { controller, source };
    let mut commands = Vec::with_capacity(usize::try_from(steps).unwrap_or(0));
    run_direct(ndots, steps, Some(&mut commands)).map_err(design_error("NDOTS"))?;

    let mut results: Vec<LoopBench> = loops
        .iter()
        .map(|l| LoopBench {
            controller: l.controller,
            direct: Way::default(),
            pamsim: Way::default(),
            pamsim3: loops3.as_ref().map(|_| Way::default()),
            fmpy: None,
            pamsim_me: None,
        })
        .collect();
    let mut csv = Timing::default();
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
        if let Some(me) = &me_loop {
            time_model_exchange(me, &mut results, counted)?;
        }
        let (elapsed, plant_elapsed, synthesis_elapsed) =
            time_others(&csv_system, &csv_path, &commands)?;
        if counted {
            csv.runs.push(elapsed);
            plant.runs.push(plant_elapsed);
            synthesis.runs.push(synthesis_elapsed);
        }
    }

    if let Some(runner) = &options.fmpy {
        progress(&format!("bench: fmpy, {repeat} runs of each kind"));
        let way = run_fmpy(runner, options, steps, repeat)?;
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
        plant,
        synthesis,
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

/// The five speed targets, judged on `report` when it ran the full 20 s loops.
pub fn targets(report: &Report) -> Vec<Target> {
    let full = report.stop == STOP;
    let judged = |met: bool| full.then_some(met);
    let ndots = report.loops.iter().find(|l| l.controller == "NDOTS");
    let mut out = Vec::new();
    if let Some(l) = ndots {
        let r = ratio(l.pamsim.stepping(), l.direct.stepping());
        out.push(Target {
            name: "NDOTS stepping, pamsim / direct".into(),
            measured: format!("{r:.2}"),
            bound: format!("<= {PAMSIM_OVER_DIRECT_MAX}"),
            met: judged(r <= PAMSIM_OVER_DIRECT_MAX),
        });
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
    let s = report.synthesis.median();
    out.push(Target {
        name: "LMI synthesis, 4 subsystems".into(),
        measured: format!("{:.1} ms", s.as_secs_f64() * 1e3),
        bound: format!("< {} ms", SYNTHESIS_MAX.as_millis()),
        met: judged(s < SYNTHESIS_MAX),
    });
    out
}

fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// The report as Markdown tables: times, ratios, targets.
pub fn table(report: &Report) -> String {
    let steps = report.steps as f64;
    let per_step = |d: Duration| format!("{:.3} µs", d.as_secs_f64() * 1e6 / steps);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Closed loops of {} s at h = {STEP:e} s ({} steps), medians of {} run(s); setup = the \
         controller design (direct) or a run of one step (instantiation, initialization, LMI \
         synthesis); stepping = whole - setup.\n",
        report.stop, report.steps, report.repeat
    );
    let _ = writeln!(
        s,
        "| loop | way | whole run | setup | stepping | per step |"
    );
    let _ = writeln!(s, "| --- | --- | ---: | ---: | ---: | ---: |");
    for l in report.loops.iter().rev() {
        let ways = [
            ("direct", Some(&l.direct)),
            ("pamsim", Some(&l.pamsim)),
            ("pamsim FMI 3.0", l.pamsim3.as_ref()),
            ("fmpy", l.fmpy.as_ref()),
            ("pamsim, plant as Model Exchange", l.pamsim_me.as_ref()),
        ];
        for (name, way) in ways {
            if let Some(w) = way {
                let _ = writeln!(
                    s,
                    "| {} | {name} | {} | {} | {} | {} |",
                    l.controller,
                    ms(w.whole.median()),
                    ms(w.setup.median()),
                    ms(w.stepping()),
                    per_step(w.stepping())
                );
            }
        }
    }
    let csv = report.csv.median();
    let _ = writeln!(
        s,
        "| NDOTS, CSV every {}th step ({} rows) | pamsim | {} | | | {} |",
        compare::RECORD_EVERY,
        report.csv_rows,
        ms(csv),
        per_step(csv)
    );
    let plant = report.plant.median();
    let _ = writeln!(
        s,
        "| plant alone (NDOTS commands) | direct | {} | | {} | {:.1} ns |",
        ms(plant),
        ms(plant),
        plant.as_secs_f64() * 1e9 / steps
    );
    let _ = writeln!(
        s,
        "| LMI synthesis, 4 subsystems | direct | {} | | | |",
        ms(report.synthesis.median())
    );

    ratios(&mut s, report);
    target_table(&mut s, report);
    agreement(&mut s, report);
    s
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
