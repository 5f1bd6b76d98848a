//! The `pamsim` command: compare the paper's controllers, run any FMI 2.0 or 3.0 co-simulation
//! scenario, or describe an FMU.

#![forbid(unsafe_code)]

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use log::LevelFilter;

use fmi_cosim::error::{Error, FmuProblem};
use fmi_cosim::info;
use fmi_cosim::logging::FmuLogger;
use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::{CsvRecorder, NoRecorder};
use fmi_cosim::scenario::Scenario;
use fmi_cosim::ssp;
use pamsim::compare::BUILT_IN;
use pamsim::{bench, compare, sweep};

/// Prints a line to stdout; a closed pipe (`pamsim compare | head`) is not an error.
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Prints to stdout without a newline, as [`say!`].
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

const MAIN_EXAMPLES: &str = "\
Examples:
  pamsim compare                       # the paper's controller comparison (table + figures)
  pamsim run examples/paper.toml --out run.csv
  pamsim run target/ssp/paper.ssp      # an SSP 1.0 system (pamsim ssp writes them)
  pamsim info target/fmu/PamPlant.fmu
  pamsim sweep examples/sweep.toml     # Monte Carlo over loads and coefficient errors
  pamsim --log info run                # show what the FMUs log";

const COMPARE_EXAMPLES: &str = "\
Runs PID, TS and NDOTS at loads 0 and 2.5 kg under conditions a (plant = model: the controller
is told the load), b (plant coefficients off: F0 x1.15, F1 x0.90, K and B x1.15; the controller
keeps the nominal model and is not told the load), c (b plus a 30 ms pressure lag and
0..700 kPa) and d (c with the controller's y and v from PamSensor), beside the paper's reported
maximum errors and orderings; then the paper's design (printed gains, Theorem 1) in a-c and the
three schedulings of the subsystem switch in b-d: 84 closed loops of 20 s at h = 1e-4 s, in
parallel on all cores. Prints max and RMS of |y_ref - y| in mm after 0.5 s and from t = 0 and
writes results/tracking_{a,b,c,d} and results/error_{a,b,c,d} (.png and .svg) plus
results/compare.md.

Examples:
  pamsim compare
  pamsim compare --fmi 3               # the FMI 3.0 FMUs of target/fmu3
  pamsim compare --fmu-dir target/fmu --out-dir results --jobs 2";

const RUN_EXAMPLES: &str = "\
Scenario format (TOML; relative FMU paths are taken from the scenario's folder):
  start = 0.0                # s (default 0)
  stop = 20.0                # s
  step = 1e-4                # s, fixed communication step > 0, whole steps to stop
  record_every = 10          # record every 10th communication point (default 1)
  record = [\"plant.y\", \"controller.p_cmd\"]   # default: every output

  [[component]]              # one per FMU instance
  name = \"plant\"             # letters, digits, '_'
  fmu = \"../target/fmu/PamPlant.fmu\"          # .fmu archive or unpacked folder
  logging = false            # loggingOn of fmi2Instantiate
  parameters = { load = 2.5, damping_rule = 0 }

  [[connection]]             # output -> input of the same type
  from = \"controller.p_cmd\"
  to = \"plant.p_cmd\"

  [[metric]]                 # max and RMS of |reference - signal| for t >= from
  name = \"tracking\"
  reference = \"reference.y_ref\"
  signal = \"plant.y\"
  from = 0.5

At each t = start + n*step, outputs go to the inputs that need them in connection-graph order
(reference and plant to the controller, then the controller's p_cmd to the plant), then every
FMU does fmi2DoStep(t, step). Without SCENARIO, runs the built-in paper loop (NDOTS, 20 s).

SCENARIO may also be an SSP 1.0 system: a .ssp archive, an unpacked folder with
SystemStructure.ssd, or a lone .ssd; SYSTEM.ssp#VARIANT.ssd selects another SSD of the archive.
Nested systems are flattened (instance names join the element path with '_'); the step comes
from OMSimulator's oms:FixedStepMaster annotation or --step, the stop time from
ssd:DefaultExperiment or --stop.

Examples:
  pamsim run
  pamsim run examples/paper.toml --out run.csv
  pamsim run target/ssp/paper.ssp#condition_b_2.5kg.ssd --out b.csv
  pamsim run omsimulator_export.ssp --step 1e-4
  pamsim --log debug --log-instance plant run examples/pid.toml";

const BENCH_EXAMPLES: &str = "\
Runs PamReference + controller + PamPlant (20 s at h = 1e-4 s, 200 000 steps) for PID, TS and
NDOTS three ways: direct (pam-model and pam-control in-process, no FMI), pamsim (the packed FMUs)
and, for NDOTS, fmpy (tests/bench_fmpy.py: the FMU2Slave loop of the test suite). Direct and
pamsim must end within 1e-12 m of each other, fmpy too. Also times the built-in scenario recording
every 10th step to CSV, the plant alone and the LMI synthesis, and the master's own overhead: two
instances of the C test FMU Decay (runtime/cosim/tests/data/decay.c, compiled with cc on PATH at
run time; the row is skipped, saying why, without the checkout or cc) through pamsim and fmpy,
and the same two with a feedback (b.y -> a.u) as Decay (FMI 2.0) and Decay3 (FMI 3.0, decay3.c,
b in Event Mode), whose difference is what FMI 3.0 costs this master per step. pamsim's FMI 2.0
calls of each loop are also made by a bare master in C (carried in pamsim, compiled with cc at run
time) that does nothing else: its time over direct is the least any master allows with these FMUs.
Prints medians, ns per step and per FMI call (get, set, doStep), ratios and PASS or MISS per
target: pamsim/direct <= 1.3 for each controller, fmpy/pamsim >= 50 (both on the stepping,
setup excluded), 20 s with CSV < 0.1 s, synthesis < 50 ms. --instructions adds instructions per step of NDOTS through
pamsim, FMI 2.0 and 3.0 (perf stat, else valgrind --tool=callgrind: a 2 s run minus a 1 s run, /
steps; callgrind's split into FMU boundary, model math, master and the fmi crate, and the misses
of its simulated first-level instruction cache). The
sweep's scaling runs examples/sweep.toml (--sweep FILE), cut to --sweep-samples, on 1 thread, on
every core and as one 1-thread copy per core at once (the machine's own efficiency), and every
loop for one step (the setup): parallel efficiency >= 95 %, setup < 5 % of a sample; every run
must give the 1-thread run's rows. Exits 0 whatever the speed, 1 if the ways disagree.

Examples:
  pamsim bench
  pamsim bench --repeat 7 --instructions
  pamsim bench --quick --no-fmpy       # 1 s loops, 1 run: do the ways agree?
  pamsim bench --sweep-samples 40      # the sweep scaling on 120 loops";

const SWEEP_EXAMPLES: &str = "\
Sweep file format (TOML; relative paths are taken from the sweep file's folder):
  scenario = \"paper.toml\"           # the closed loop
  samples = 1000                    # parameter draws; every controller runs every draw
  seed = 2026                       # ChaCha8 seed: the same file gives the same draws
  controllers = [\"../target/fmu/PidController.fmu\", \"../target/fmu/NdotsController.fmu\"]
  controller = \"controller\"         # the component whose FMU is swapped (default)
  command = \"controller.p_cmd\"      # the command whose total variation is measured (default)
  chatter_tv_rate = 1e6             # Pa/s: a peak TV rate above this counts as chattered
  chatter_window = 0.1              # s: windows of the peak TV rate (default)
  stop = 20.0                       # s, overrides the scenario's stop (optional)
  invalid = \"redraw\"                # a draw an FMU refuses: \"fail\" (default) or drawn again
  max_redraws = 1000                # invalid draws in a row before the sweep gives up (default)
  [parameters]                      # \"component.variable\" = distribution
  \"plant.load\" = { uniform = [0.0, 5.0] }
  \"plant.F0\" = { uniform = [0.8, 1.2], relative = true }   # nominal x U(0.8, 1.2)
  \"plant.K10\" = { normal = [1.0, 0.1], relative = true, group = \"K\" }   # one draw for
  \"plant.K20\" = { normal = [1.0, 0.1], relative = true, group = \"K\" }   # the group K
  \"plant.damping_rule\" = { list = [0, 1] }

With invalid = \"redraw\" each draw is first tried on the components with drawn parameters other
than the swapped controller (each alone, initialised and stepped once) and drawn again while one
refuses it; the rejected draws are counted per sample.

Writes one CSV row per sample and controller (the sample's rejected draws, drawn values, max and
RMS error [m], the command's total variation [Pa], its mean and peak rate [Pa/s] over the
metric's window, chattered, failed, message), prints the summary per controller (rejected draws,
failures; median, 95th percentile, worst), and writes <out-dir>/sweep_summary.md, <out-dir>/sweep_max_error and
<out-dir>/sweep_error_<x> (.png, .svg). A failed run is recorded with its message and the sweep
goes on; `pamsim --log off sweep ...` keeps the FMUs' own messages off the terminal.

Examples:
  pamsim --log off sweep examples/sweep.toml     # 1000 samples x PID, TS, NDOTS
  pamsim sweep examples/sweep.toml --samples 20 --threads 1 --out /tmp/s.csv --no-figures
  pamsim sweep examples/sweep.toml --draws-only --out draws.csv   # the table Dask runs";

const SSP_EXAMPLES: &str = "\
Writes SYSTEM.ssp (SSP 1.0): SystemStructure.ssd with the components, their input and output
connectors and the connections; the FMUs under resources/; the scenario's parameters as
resources/parameters.ssv, bound by the root system with names component.variable; the start and
stop time in ssd:DefaultExperiment, the step in OMSimulator's oms:FixedStepMaster annotation,
what to record and the metrics in a pamsim annotation. With --conditions, also one parameter
set resources/condition_<a|b|c>_<load>kg.ssv per condition of `pamsim compare` and load, each
with a variant SSD condition_<a|b|c>_<load>kg.ssd that binds it after parameters.ssv.

Examples:
  pamsim ssp examples/paper.toml --out target/ssp/paper.ssp --conditions
  pamsim run target/ssp/paper.ssp
  pamsim run target/ssp/paper.ssp#condition_c_2.5kg.ssd";

const INFO_EXAMPLES: &str = "\
Examples:
  pamsim info target/fmu/PamPlant.fmu
  pamsim info path/to/unpacked_fmu/";

/// FMI 2.0 and 3.0 co-simulation runtime: compare the PAM controllers, run scenarios, inspect FMUs.
#[derive(Debug, Parser)]
#[command(name = "pamsim", version, after_help = MAIN_EXAMPLES)]
struct Cli {
    /// Show messages at this level and above: off, error, warn, info, debug, trace.
    #[arg(long, global = true, default_value = "warn", value_name = "LEVEL")]
    log: LevelFilter,
    /// Show FMU messages of this instance only (repeatable).
    #[arg(long = "log-instance", global = true, value_name = "NAME")]
    log_instance: Vec<String>,
    #[command(subcommand)]
    command: Command,
}

/// The options of `pamsim bench`.
#[derive(Debug, clap::Args)]
struct BenchArgs {
    /// Runs of each measurement; the table shows medians (default 3, 1 with --quick).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    repeat: Option<u16>,
    /// Loops of 1 s instead of 20 s: checks that the ways agree, times nothing reliable.
    #[arg(long)]
    quick: bool,
    /// Skip the fmpy side (no Python venv).
    #[arg(long)]
    no_fmpy: bool,
    /// Python with fmpy (default: .venv/bin/python of the workspace).
    #[arg(long, value_name = "FILE")]
    python: Option<PathBuf>,
    /// Folder with the five FMUs (default: target/fmu, built on demand inside the workspace).
    #[arg(long, value_name = "DIR")]
    fmu_dir: Option<PathBuf>,
    /// Folder with the five FMI 3.0 FMUs timed beside them (default: target/fmu3).
    #[arg(long, value_name = "DIR")]
    fmu3_dir: Option<PathBuf>,
    /// Also count instructions per step of NDOTS through pamsim (perf stat, else callgrind, split
    /// by where they run: some seconds more).
    #[arg(long)]
    instructions: bool,
    /// Do not time the sweep's parallel scaling.
    #[arg(long)]
    no_sweep: bool,
    /// The sweep file whose scaling is timed (default: examples/sweep.toml of the workspace).
    #[arg(long, value_name = "FILE", conflicts_with = "no_sweep")]
    sweep: Option<PathBuf>,
    /// Samples of each scaling run, instead of the sweep file's.
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    sweep_samples: u32,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Compare PID, TS and NDOTS (conditions a, b, c; loads 0 and 2.5 kg): table and figures.
    #[command(after_help = COMPARE_EXAMPLES)]
    Compare {
        /// Folder with the five FMUs (default: target/fmu, or target/fmu3 with --fmi 3, built on
        /// demand inside the workspace).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
        /// FMI version of the packed FMUs to compare when --fmu-dir is not given: 2 or 3.
        #[arg(long, default_value_t = 2, value_name = "VERSION",
              value_parser = clap::value_parser!(u8).range(2..=3))]
        fmi: u8,
        /// Folder for the figures and the Markdown table.
        #[arg(long, default_value = "results", value_name = "DIR")]
        out_dir: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Print the table only.
        #[arg(long)]
        no_figures: bool,
    },
    /// Run a scenario (default: the built-in paper loop) and print its metrics.
    #[command(after_help = RUN_EXAMPLES)]
    Run {
        /// Scenario file (TOML).
        scenario: Option<PathBuf>,
        /// Write the recorded rows to this CSV file.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Folder with the FMUs for the built-in scenario (default: target/fmu).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
        /// Communication step [s], instead of the scenario's or the SSP's.
        #[arg(long, value_name = "SECONDS")]
        step: Option<f64>,
        /// Stop time [s], instead of the scenario's or the SSP's.
        #[arg(long, value_name = "SECONDS")]
        stop: Option<f64>,
    },
    /// Write a scenario as an SSP 1.0 archive that other SSP tools open as it is.
    #[command(after_help = SSP_EXAMPLES)]
    Ssp {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The .ssp archive to write.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Add the conditions a, b and c of `pamsim compare` at loads 0 and 2.5 kg as parameter
        /// sets (needs components named plant and controller).
        #[arg(long)]
        conditions: bool,
    },
    /// Time the closed loop direct (no FMI), through pamsim and through fmpy, against targets.
    #[command(after_help = BENCH_EXAMPLES)]
    Bench(BenchArgs),
    /// Monte Carlo sweep of a scenario over drawn parameters and controllers, on all cores.
    #[command(after_help = SWEEP_EXAMPLES)]
    Sweep {
        /// Sweep file (TOML).
        sweep: PathBuf,
        /// Number of samples (default: the file's `samples`).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        samples: Option<u32>,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
        threads: Option<u16>,
        /// CSV file of the rows (default: <out-dir>/sweep.csv), or of the draws with
        /// --draws-only (default: <out-dir>/sweep_draws.csv).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Folder for the CSV, the Markdown summary and the figures.
        #[arg(long, default_value = "results", value_name = "DIR")]
        out_dir: PathBuf,
        /// Write the drawn parameter table (sample, controller, values) and run nothing.
        #[arg(long)]
        draws_only: bool,
        /// Write no figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// Show an FMU's model description: variables, causality, unit, start; capabilities.
    #[command(after_help = INFO_EXAMPLES)]
    Info {
        /// The .fmu archive or unpacked FMU folder.
        fmu: PathBuf,
    },
}

/// Exit code of an internal error (a panic), as Rust's default.
const INTERNAL_ERROR: u8 = 101;

fn main() -> ExitCode {
    // Panics are reported below as one line; the loader also contains the panics of the model
    // description parser, which must stay silent.
    std::panic::set_hook(Box::new(|_| {}));
    let cli = Cli::parse();
    // Installing fails only if a logger exists already, which then keeps printing.
    let _ = FmuLogger::new(cli.log, cli.log_instance.clone())
        .program("pamsim")
        .install();
    // The benchmark has errors of its own kind, with their own exit codes.
    let command = match cli.command {
        Command::Bench(args) => {
            return bench_command(args);
        }
        command => command,
    };
    let outcome = std::panic::catch_unwind(|| execute(command));
    finish(outcome, |e| e.exit_code())
}

fn execute(command: Command) -> Result<(), Error> {
    match command {
        Command::Info { fmu } => {
            let fmu = fmi_cosim::loader::Fmu::load(&fmu)?;
            say_raw!("{}", info::describe(&fmu));
            Ok(())
        }
        Command::Run {
            scenario,
            out,
            fmu_dir,
            step,
            stop,
        } => run(scenario, out, fmu_dir, ssp::Options { step, stop }),
        Command::Ssp {
            scenario,
            out,
            conditions,
        } => write_ssp(&scenario, &out, conditions),
        Command::Compare {
            fmu_dir,
            fmi,
            out_dir,
            jobs,
            no_figures,
        } => run_compare(fmu_dir, fmi, &out_dir, jobs, no_figures),
        Command::Sweep {
            sweep,
            samples,
            threads,
            out,
            out_dir,
            draws_only,
            no_figures,
        } => run_sweep(
            &sweep, samples, threads, out, &out_dir, draws_only, no_figures,
        ),
        Command::Bench(_) => unreachable!("handled by bench_command"),
    }
}

/// `pamsim bench`, with panics contained as in [`main`].
fn bench_command(args: BenchArgs) -> ExitCode {
    let BenchArgs {
        repeat,
        quick,
        no_fmpy,
        python,
        fmu_dir,
        fmu3_dir,
        instructions,
        no_sweep,
        sweep,
        sweep_samples,
    } = args;
    let outcome = std::panic::catch_unwind(|| {
        let fmu_dir = fmu_folder(fmu_dir, &compare::FMU_FILES, compare::packed_folder(2))?;
        let fmu3_dir = fmu_folder(fmu3_dir, &compare::FMU_FILES, compare::packed_folder(3))?;
        let root = bench::workspace_root();
        let fmpy = (!no_fmpy).then(|| bench::FmpyRunner {
            python: python
                .or_else(|| root.as_ref().map(|r| r.join(".venv/bin/python")))
                .unwrap_or_else(|| PathBuf::from("python3")),
            script: root
                .as_ref()
                .map_or_else(|| PathBuf::from("tests"), |r| r.join("tests"))
                .join("bench_fmpy.py"),
        });
        let options = bench::Options {
            fmu_dir,
            fmu3_dir: Some(fmu3_dir),
            stop: if quick {
                bench::QUICK_STOP
            } else {
                bench::STOP
            },
            repeat: repeat.map_or(if quick { 1 } else { 3 }, usize::from),
            fmpy,
            // The C test FMUs of the checkout, compiled at run time (see bench::build_c_fmu).
            decay_dir: Some(
                root.as_deref()
                    .unwrap_or(Path::new("."))
                    .join("runtime/cosim/tests/data"),
            ),
            // This very executable, run as a user runs it.
            pamsim: std::env::current_exe().ok(),
            sweep: sweep_scaling(
                no_sweep,
                sweep.or_else(|| root.as_ref().map(|r| r.join("examples/sweep.toml"))),
                sweep_samples,
                quick.then_some(bench::QUICK_STOP),
            ),
        };
        let mut report = bench::run(&options, &mut |line| {
            let _ = writeln!(std::io::stderr(), "{line}");
        })?;
        if instructions {
            let _ = writeln!(std::io::stderr(), "bench: counting instructions");
            report.instructions = Some(match std::env::current_exe() {
                Ok(exe) => {
                    let mut ways = vec![("NDOTS, FMI 2.0", options.fmu_dir.as_path())];
                    if let Some(dir) = &options.fmu3_dir {
                        ways.push(("NDOTS, FMI 3.0", dir.as_path()));
                    }
                    bench::instructions_per_step(&exe, &ways)
                }
                Err(e) => format!("unavailable (no path to pamsim: {e})"),
            });
        }
        say_raw!("{}", bench::table(&report));
        Ok::<(), bench::BenchError>(())
    });
    finish(outcome, |e| e.exit_code())
}

/// What the benchmark's sweep scaling runs, or why it runs nothing: on every core of the
/// machine, `file` cut to `samples`.
fn sweep_scaling(
    no_sweep: bool,
    file: Option<PathBuf>,
    samples: u32,
    stop: Option<f64>,
) -> Result<bench::SweepOptions, String> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    match file {
        _ if no_sweep => Err("--no-sweep".to_owned()),
        _ if threads < 2 => Err("one core, nothing to scale to".to_owned()),
        None => Err("no sweep file (outside the workspace: --sweep FILE)".to_owned()),
        Some(file) => Ok(bench::SweepOptions {
            file,
            samples: samples as usize,
            threads,
            stop,
        }),
    }
}

fn run(
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    fmu_dir: Option<PathBuf>,
    options: ssp::Options,
) -> Result<(), Error> {
    let mut opened = None;
    let (mut scenario, origin) = match scenario {
        Some(path) if ssp::is_ssp(&path) => {
            let ssp::Opened { scenario, fmus, .. } = ssp::open(&path, options)?;
            opened = Some(fmus);
            (scenario, path)
        }
        Some(path) => (Scenario::from_file(&path)?, path),
        None => {
            let dir = fmu_folder(
                fmu_dir,
                &["PamReference.fmu", "PamPlant.fmu", "NdotsController.fmu"],
                compare::packed_folder(2),
            )?;
            let origin = PathBuf::from("<built-in scenario>");
            (Scenario::parse(BUILT_IN, &origin, &dir)?, origin)
        }
    };
    scenario.step = options.step.unwrap_or(scenario.step);
    scenario.stop = options.stop.unwrap_or(scenario.stop);
    let fmus = match opened {
        Some(fmus) => fmus,
        None => load_fmus(&scenario)?,
    };
    let system = System::build(&scenario, &origin, fmus.as_slice())?;
    let result = match &out {
        Some(path) => {
            let mut csv = CsvRecorder::create(path)?;
            let result = system.run(&mut csv);
            // Rows recorded before a failure are kept.
            csv.finish()?;
            result
        }
        None => system.run(&mut NoRecorder),
    };
    let summary = result?;
    say!(
        "{}: {} steps of {} s in {:.3} s (exchange order: {})",
        origin.display(),
        summary.steps,
        scenario.step,
        summary.elapsed.as_secs_f64(),
        system.exchange_order().join(", ")
    );
    say!("  exchange plan: {}", system.exchange_plan().join("; "));
    for m in &summary.metrics {
        say!(
            "  {}: max |error| = {:e}, RMS = {:e} over {} points",
            m.name,
            m.max,
            m.rms,
            m.samples
        );
    }
    for (name, c) in &summary.model_exchange {
        say!(
            "  {name} (Model Exchange): {} state events, {} time events, {} step events, {} input events ({} with a switch), {} integrator steps, {} derivative evaluations",
            c.state_events,
            c.time_events,
            c.step_events,
            c.input_events,
            c.input_switches,
            c.steps,
            c.derivatives
        );
    }
    if let Some(path) = out {
        say!(
            "  wrote {} ({} rows)",
            path.display(),
            system.recorded_rows()
        );
    }
    Ok(())
}

/// `pamsim ssp`: checks the scenario against its FMUs, then writes the archive.
fn write_ssp(path: &Path, out: &Path, conditions: bool) -> Result<(), Error> {
    let scenario = Scenario::from_file(path)?;
    let fmus = load_fmus(&scenario)?;
    System::build(&scenario, path, fmus.as_slice())?;
    let sets = if conditions {
        compare::parameter_sets(&scenario, path, fmus.as_slice())?
    } else {
        Vec::new()
    };
    let name = path
        .file_stem()
        .map_or_else(|| "system".to_owned(), |s| s.to_string_lossy().into_owned());
    let written = ssp::write(&scenario, &fmus, &name, &sets, out)?;
    say!(
        "wrote {} ({} files: {})",
        written.path.display(),
        written.entries.len(),
        written.entries.join(", ")
    );
    Ok(())
}

fn run_compare(
    fmu_dir: Option<PathBuf>,
    fmi: u8,
    out_dir: &Path,
    jobs: Option<usize>,
    no_figures: bool,
) -> Result<(), Error> {
    let dir = fmu_folder(fmu_dir, &compare::FMU_FILES, compare::packed_folder(fmi))?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let tty = std::io::stderr().is_terminal();
    let mut last = usize::MAX;
    let mut progress = |done: usize, total: usize| {
        if done == last {
            return;
        }
        last = done;
        let bar: String = (0..total)
            .map(|i| if i < done { '#' } else { '.' })
            .collect();
        let mut err = std::io::stderr().lock();
        let _ = if tty {
            write!(err, "\rcompare [{bar}] {done}/{total} closed loops")
        } else {
            writeln!(err, "compare: {done}/{total} closed loops")
        };
        if tty && done == total {
            let _ = writeln!(err);
        }
    };
    let comparison = compare::run(&dir, jobs, &mut progress)?;
    say!("{}", compare::table(&comparison.loops));
    say!(
        "{} closed loops of {} steps in {:.2} s on {} thread(s)",
        comparison.loops.len(),
        (compare::STOP / compare::STEP).round(),
        comparison.elapsed.as_secs_f64(),
        comparison.jobs
    );
    if !no_figures {
        let files = compare::figures(&comparison.loops, out_dir)?;
        let md = out_dir.join("compare.md");
        std::fs::write(&md, compare::markdown(&comparison.loops)).map_err(|e| Error::io(&md, e))?;
        say!("wrote {} figures and {}", files.len(), md.display());
    }
    Ok(())
}

fn run_sweep(
    path: &Path,
    samples: Option<u32>,
    threads: Option<u16>,
    out: Option<PathBuf>,
    out_dir: &Path,
    draws_only: bool,
    no_figures: bool,
) -> Result<(), Error> {
    let mut sweep = sweep::Sweep::from_file(path)?;
    if let Some(n) = samples {
        sweep.samples = n as usize;
    }
    // Inside the workspace the project's own FMUs are packed first when missing, as for
    // `compare`; a sweep over other FMUs finds its files through the sweep file alone.
    let _ = fmu_folder(None, &compare::FMU_FILES, compare::packed_folder(2));
    let fmus = sweep.load_fmus()?;
    let plans = sweep.plans(&fmus)?;
    if draws_only {
        let out = out.unwrap_or_else(|| out_dir.join("sweep_draws.csv"));
        sweep.check(&plans, &fmus)?;
        sweep::write_draws(&out, &sweep, &plans)?;
        say!("wrote {} ({} draws)", out.display(), plans.len());
        return Ok(());
    }
    let threads = threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let bar = progress_bar(plans.len());
    let outcome = sweep.run(&fmus, &plans, threads, &|| bar.inc(1));
    bar.finish_and_clear();
    let outcome = outcome?;
    let names = sweep.controller_names();
    let summaries = sweep::summarize(&names, &outcome.rows);
    let seconds = outcome.elapsed.as_secs_f64();
    say!(
        "{}: {} samples x {} controller(s), {} s at h = {} s, seed {}",
        path.display(),
        sweep.samples,
        names.len(),
        sweep.scenario.stop - sweep.scenario.start,
        sweep.scenario.step,
        sweep.seed
    );
    say_raw!("{}", sweep::table(&summaries));
    say!(
        "{} closed loops in {seconds:.1} s on {} thread(s): {:.2} loops/s",
        outcome.rows.len(),
        outcome.threads,
        outcome.rows.len() as f64 / seconds
    );
    let csv = out.unwrap_or_else(|| out_dir.join("sweep.csv"));
    sweep::write_rows(&csv, &sweep, &outcome.rows)?;
    let md = out_dir.join("sweep_summary.md");
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    std::fs::write(&md, sweep::markdown(&summaries)).map_err(|e| Error::io(&md, e))?;
    say!("wrote {} and {}", csv.display(), md.display());
    if !no_figures {
        let files = sweep::figures(&sweep, &fmus, &outcome.rows, out_dir)?;
        say!("wrote {} figures into {}", files.len(), out_dir.display());
    }
    let failed: usize = summaries.iter().map(|s| s.failed).sum();
    if let Some(first) = outcome.rows.iter().find_map(|r| r.outcome.as_ref().err()) {
        let _ = writeln!(
            std::io::stderr(),
            "sweep: {failed} run(s) failed (the message column of {} says why); the first: {first}",
            csv.display()
        );
    }
    Ok(())
}

/// The progress bar of a sweep of `len` closed loops.
fn progress_bar(len: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "sweep [{bar:30}] {pos}/{len} closed loops, {rate}, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.1}/s", state.per_sec());
            },
        )
        .progress_chars("#>."),
    );
    bar
}

/// The folder holding `needed`: `explicit`, else `$PAMSIM_FMU_DIR`, else `target/<packed>`
/// (`packed` one of [`compare::PACKED_FOLDERS`]) of the current folder or of the workspace the
/// executable was built in. Inside a workspace whose
/// FMUs are not packed yet, runs the packager first.
fn fmu_folder(explicit: Option<PathBuf>, needed: &[&str], packed: &str) -> Result<PathBuf, Error> {
    let complete = |dir: &Path| needed.iter().all(|f| dir.join(f).exists());
    if let Some(dir) = explicit.or_else(|| std::env::var_os("PAMSIM_FMU_DIR").map(PathBuf::from)) {
        return Ok(dir);
    }
    let workspace = std::env::current_dir().ok().and_then(|cwd| {
        cwd.ancestors()
            .find(|d| d.join("fmu/pack/Cargo.toml").is_file())
            .map(Path::to_path_buf)
    });
    let candidates: Vec<PathBuf> = [
        Some(Path::new("target").join(packed)),
        workspace.as_ref().map(|w| w.join("target").join(packed)),
        std::env::current_exe()
            .ok()
            .and_then(|exe| exe.parent().and_then(Path::parent).map(|t| t.join(packed))),
    ]
    .into_iter()
    .flatten()
    .collect();
    if let Some(found) = candidates.iter().find(|d| complete(d)) {
        return Ok(found.clone());
    }
    if let Some(root) = workspace {
        let _ = writeln!(
            std::io::stderr(),
            "pamsim: packing the FMUs first (cargo run --release -p fmu-pack)"
        );
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = std::process::Command::new(cargo)
            .args(["run", "--release", "-p", "fmu-pack"])
            .current_dir(&root)
            // Its report goes to stderr: stdout carries the table only.
            .stdout(std::io::stderr())
            .status();
        let dir = root.join("target").join(packed);
        if status.is_ok_and(|s| s.success()) && complete(&dir) {
            return Ok(dir);
        }
    }
    let dir = candidates
        .into_iter()
        .next()
        .unwrap_or_else(|| Path::new("target").join(packed));
    let missing = needed
        .iter()
        .find(|f| !dir.join(f).exists())
        .copied()
        .unwrap_or("");
    Err(Error::fmu(dir.join(missing), FmuProblem::NotFound))
}

/// The exit of a command run under `catch_unwind`: success, its error's one line and code, or an
/// internal error for a panic.
fn finish<E: std::fmt::Display>(
    outcome: std::thread::Result<Result<(), E>>,
    code: impl Fn(&E) -> i32,
) -> ExitCode {
    match outcome {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::from(u8::try_from(code(&e)).unwrap_or(1))
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            let _ = writeln!(std::io::stderr(), "error: internal error: {what}");
            ExitCode::from(INTERNAL_ERROR)
        }
    }
}
