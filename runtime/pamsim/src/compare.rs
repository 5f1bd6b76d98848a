//! `pamsim compare`: PID, TS and NDOTS on the paper's closed loop, at loads 0 and 2.5 kg, under
//! the three test conditions of the project's reading of the paper:
//!
//! - **a**: the plant equals the controller's model (the controller is told the load);
//! - **b**: plant `F0 x1.15`, `F1 x0.90`, every K and B `x1.15`; the controller keeps the
//!   nominal model and is not told the load;
//! - **c**: b plus a 30 ms pressure lag (`tau_p = 0.03`) and saturation to 0..700 kPa.
//!
//! Each of the 18 loops runs 20 s at h = 1e-4 s; the metrics are max and RMS of
//! `|y_ref - y|` from 0.5 s on. The loops are independent and run on all cores, each worker
//! owning its FMU instances; the FMUs themselves are loaded once.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use fmi_cosim::error::{Error, ScenarioProblem};
use fmi_cosim::loader::Fmu;
use fmi_cosim::master::{FmuSource, System};
use fmi_cosim::record::MemoryRecorder;
use fmi_cosim::scenario::{Component, Connection, Metric, Scenario, Value};

/// The paper's closed loop (PamReference, NdotsController, PamPlant for 20 s at 1e-4 s), with
/// FMU paths relative to the FMU folder. `examples/paper.toml` is the same scenario with paths
/// relative to `examples/`.
pub const BUILT_IN: &str = include_str!("paper.toml");

/// Controllers compared: display name and FMU file.
pub const CONTROLLERS: [(&str, &str); 3] = [
    ("PID", "PidController.fmu"),
    ("TS", "TsController.fmu"),
    ("NDOTS", "NdotsController.fmu"),
];
/// Loads [kg] of the paper's two experiments.
pub const LOADS: [f64; 2] = [0.0, 2.5];
/// Simulated time [s].
pub const STOP: f64 = 20.0;
/// Communication step [s], the paper's sampling time.
pub const STEP: f64 = 1e-4;
/// Metrics exclude the start-up transient before this time [s].
pub const METRIC_FROM: f64 = 0.5;
/// Rows are kept for the figures every this many steps (1 ms).
pub const RECORD_EVERY: u64 = 10;
/// The folder under `target/` where `fmu-pack` writes the FMUs of each FMI version `pamsim`
/// picks with `--fmi`: `target/fmu` for FMI 2.0 (the default), `target/fmu3` for FMI 3.0.
pub const PACKED_FOLDERS: [(u8, &str); 2] = [(2, "fmu"), (3, "fmu3")];

/// The folder of [`PACKED_FOLDERS`] for FMI version `fmi` (2 or 3; anything else is 2).
pub fn packed_folder(fmi: u8) -> &'static str {
    PACKED_FOLDERS
        .iter()
        .find(|(v, _)| *v == fmi)
        .unwrap_or(&PACKED_FOLDERS[0])
        .1
}

/// FMU files the comparison needs.
pub const FMU_FILES: [&str; 5] = [
    "PamReference.fmu",
    "PamPlant.fmu",
    "PidController.fmu",
    "TsController.fmu",
    "NdotsController.fmu",
];

/// A test condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Plant equals the controller's model.
    A,
    /// Plant coefficients off, load not told to the controller.
    B,
    /// B plus pressure lag and saturation.
    C,
}

impl Condition {
    /// All three, in order.
    pub const ALL: [Condition; 3] = [Condition::A, Condition::B, Condition::C];

    /// `a`, `b` or `c`.
    pub fn letter(self) -> &'static str {
        match self {
            Condition::A => "a",
            Condition::B => "b",
            Condition::C => "c",
        }
    }

    /// One-line description.
    pub fn description(self) -> &'static str {
        match self {
            Condition::A => "plant = model",
            Condition::B => "plant off, load not told",
            Condition::C => "b + 30 ms lag, 0..700 kPa",
        }
    }

    /// Plant parameters for this condition, scaled from the plant FMU's own start values.
    pub fn plant_parameters(
        self,
        plant: &Fmu,
        load: f64,
    ) -> Result<BTreeMap<String, Value>, Error> {
        let mut p = BTreeMap::new();
        p.insert("load".to_owned(), Value::Float(load));
        if self == Condition::A {
            return Ok(p);
        }
        let factors = [
            ("F0", 1.15),
            ("F1", 0.90),
            ("K10", 1.15),
            ("K11", 1.15),
            ("K20", 1.15),
            ("K21", 1.15),
            ("B10", 1.15),
            ("B11", 1.15),
            ("B20", 1.15),
            ("B21", 1.15),
        ];
        for (name, factor) in factors {
            let nominal = plant
                .variable(name)
                .and_then(|v| v.start.as_deref())
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| {
                    Error::scenario(
                        plant.path(),
                        ScenarioProblem::BadParameter {
                            reference: format!("plant.{name}"),
                            reason: "the plant FMU declares no numeric start value to scale".into(),
                        },
                    )
                })?;
            p.insert(name.to_owned(), Value::Float(nominal * factor));
        }
        if self == Condition::C {
            p.insert("tau_p".to_owned(), Value::Float(0.03));
            p.insert("p_min".to_owned(), Value::Float(0.0));
            p.insert("p_max".to_owned(), Value::Float(700e3));
        }
        Ok(p)
    }

    /// Controller parameters for this condition: in condition a the controller is told the load,
    /// if it has a `load` parameter; otherwise it keeps its nominal model.
    pub fn controller_parameters(self, controller: &Fmu, load: f64) -> BTreeMap<String, Value> {
        let mut told = BTreeMap::new();
        if self == Condition::A && controller.variable("load").is_some() {
            told.insert("load".to_owned(), Value::Float(load));
        }
        told
    }
}

/// The conditions a, b and c at both loads as parameter sets of a scenario with the components
/// `plant` and `controller` (as [`scenario`] names them), for `pamsim ssp --conditions`.
pub fn parameter_sets<'f>(
    scenario: &Scenario,
    origin: &Path,
    fmus: impl FmuSource<'f>,
) -> Result<Vec<fmi_cosim::ssp::ParameterSet>, Error> {
    let fmu_of = |name: &str| {
        let component = scenario
            .components
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                Error::scenario(
                    origin,
                    ScenarioProblem::UnknownComponent {
                        reference: format!(
                            "{name} (the conditions need the components plant and controller)"
                        ),
                        component: name.to_owned(),
                    },
                )
            })?;
        fmus.fmu(&component.fmu)
    };
    let (plant, controller) = (fmu_of("plant")?, fmu_of("controller")?);
    let mut sets = Vec::new();
    for condition in Condition::ALL {
        for load in LOADS {
            let values = BTreeMap::from([
                ("plant".to_owned(), condition.plant_parameters(plant, load)?),
                (
                    "controller".to_owned(),
                    condition.controller_parameters(controller, load),
                ),
            ]);
            sets.push(fmi_cosim::ssp::ParameterSet {
                name: format!("condition_{}_{load}kg", condition.letter()),
                description: format!(
                    "condition {} at {load} kg: {}",
                    condition.letter(),
                    condition.description()
                ),
                values,
            });
        }
    }
    Ok(sets)
}

/// One closed loop of the comparison and what it gave.
#[derive(Debug, Clone)]
pub struct LoopResult {
    /// Test condition.
    pub condition: Condition,
    /// Plant load [kg].
    pub load: f64,
    /// Controller display name.
    pub controller: &'static str,
    /// Max of `|y_ref - y|` from 0.5 s on [m].
    pub max: f64,
    /// RMS of `y_ref - y` from 0.5 s on [m].
    pub rms: f64,
    /// Recorded times, every 1 ms [s].
    pub time: Vec<f64>,
    /// Reference position [m].
    pub y_ref: Vec<f64>,
    /// Plant position [m].
    pub y: Vec<f64>,
}

/// Outcome of a whole comparison.
#[derive(Debug)]
pub struct Comparison {
    /// 18 results, ordered by condition, load, controller.
    pub loops: Vec<LoopResult>,
    /// Wall-clock time of all loops.
    pub elapsed: Duration,
    /// Worker threads used.
    pub jobs: usize,
}

/// The scenario of one loop, with FMUs taken from `dir`.
pub fn scenario(
    dir: &Path,
    controller_file: &str,
    plant_parameters: BTreeMap<String, Value>,
    controller_parameters: BTreeMap<String, Value>,
) -> Scenario {
    let component = |name: &str, file: &str, parameters| Component {
        name: name.to_owned(),
        fmu: dir.join(file),
        logging: false,
        parameters,
        ..Component::default()
    };
    let wire = |from: &str, to: &str| Connection {
        from: from.to_owned(),
        to: to.to_owned(),
    };
    Scenario {
        start: 0.0,
        stop: STOP,
        step: STEP,
        record_every: RECORD_EVERY,
        record: vec!["reference.y_ref".into(), "plant.y".into()],
        components: vec![
            component("reference", "PamReference.fmu", BTreeMap::new()),
            component("controller", controller_file, controller_parameters),
            component("plant", "PamPlant.fmu", plant_parameters),
        ],
        connections: vec![
            wire("reference.y_ref", "controller.y_ref"),
            wire("reference.v_ref", "controller.v_ref"),
            wire("reference.a_ref", "controller.a_ref"),
            wire("plant.y", "controller.y"),
            wire("plant.v", "controller.v"),
            wire("controller.p_cmd", "plant.p_cmd"),
        ],
        metrics: vec![Metric {
            name: "tracking".into(),
            reference: "reference.y_ref".into(),
            signal: "plant.y".into(),
            from: Some(METRIC_FROM),
        }],
    }
}

/// Runs the 18 loops with FMUs from `dir` on `jobs` threads; `progress(done, total)` is called
/// from the calling thread about ten times a second and once at the end.
pub fn run(
    dir: &Path,
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Comparison, Error> {
    let fmus: Vec<(PathBuf, Fmu)> = FMU_FILES
        .iter()
        .map(|f| {
            let path = dir.join(f);
            Fmu::load(&path).map(|fmu| (path, fmu))
        })
        .collect::<Result<_, _>>()?;
    let plans = plans(dir, fmus.as_slice())?;
    let total = plans.len();
    let jobs = jobs.clamp(1, total);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<LoopResult, Error>>>> =
        Mutex::new((0..total).map(|_| None).collect());
    let began = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((condition, load, controller, system)) = plans.get(i) else {
                        break;
                    };
                    let rows = usize::try_from(system.recorded_rows()).unwrap_or(0);
                    let mut rec = MemoryRecorder::with_rows(rows);
                    let outcome = system.run(&mut rec).map(|summary| {
                        let m = &summary.metrics[0];
                        LoopResult {
                            condition: *condition,
                            load: *load,
                            controller,
                            max: m.max,
                            rms: m.rms,
                            y_ref: rec.column("reference.y_ref").unwrap_or_default().to_vec(),
                            y: rec.column("plant.y").unwrap_or_default().to_vec(),
                            time: std::mem::take(&mut rec.time),
                        }
                    });
                    if let Ok(mut slots) = results.lock() {
                        slots[i] = Some(outcome);
                    }
                    done.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
        while done.load(Ordering::Relaxed) < total {
            progress(done.load(Ordering::Relaxed), total);
            std::thread::sleep(Duration::from_millis(100));
        }
    });
    progress(total, total);
    let elapsed = began.elapsed();
    let slots = results.into_inner().unwrap_or_default();
    let mut loops = Vec::with_capacity(total);
    for slot in slots.into_iter().flatten() {
        loops.push(slot?);
    }
    Ok(Comparison {
        loops,
        elapsed,
        jobs,
    })
}

/// One closed loop to run, with its condition, load and controller name.
type Plan<'f> = (Condition, f64, &'static str, System<'f>);

/// The 18 systems, condition by condition, load by load, controller by controller.
fn plans<'f>(dir: &Path, source: &'f [(PathBuf, Fmu)]) -> Result<Vec<Plan<'f>>, Error> {
    let plant = source.fmu(&dir.join("PamPlant.fmu"))?;
    let mut plans = Vec::new();
    for condition in Condition::ALL {
        for load in LOADS {
            for (controller, file) in CONTROLLERS {
                let told = condition.controller_parameters(source.fmu(&dir.join(file))?, load);
                let s = scenario(dir, file, condition.plant_parameters(plant, load)?, told);
                let origin = PathBuf::from(format!(
                    "compare {} {load} kg {controller}",
                    condition.letter()
                ));
                let system = System::build(&s, &origin, source)?;
                plans.push((condition, load, controller, system));
            }
        }
    }
    Ok(plans)
}

fn find<'a>(
    loops: &'a [LoopResult],
    c: Condition,
    load: f64,
    ctrl: &str,
) -> Option<&'a LoopResult> {
    loops
        .iter()
        .find(|r| r.condition == c && r.load == load && r.controller == ctrl)
}

/// The table in the style of the paper: max and RMS error in mm per controller.
pub fn table(loops: &[LoopResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Tracking error |y_ref - y| in mm (max / RMS after {METRIC_FROM} s, {STOP} s at h = {STEP:e} s)"
    );
    let _ = write!(s, "{:<33}{:>7}", "condition", "load");
    for (name, _) in CONTROLLERS {
        let _ = write!(s, " | {:>7} {:>7}", format!("{name} max"), "RMS");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{}", "-".repeat(40 + CONTROLLERS.len() * 18));
    for c in Condition::ALL {
        for load in LOADS {
            let _ = write!(
                s,
                "{:<33}{:>7}",
                format!("{} {}", c.letter(), c.description()),
                format!("{load} kg")
            );
            for (name, _) in CONTROLLERS {
                match find(loops, c, load, name) {
                    Some(r) => {
                        let _ = write!(s, " | {:>7.3} {:>7.3}", r.max * 1e3, r.rms * 1e3);
                    }
                    None => {
                        let _ = write!(s, " | {:>7} {:>7}", "-", "-");
                    }
                }
            }
            let _ = writeln!(s);
        }
    }
    s
}

/// The same table as Markdown, for the README.
pub fn markdown(loops: &[LoopResult]) -> String {
    let mut s = String::new();
    let _ = write!(s, "| condition | load |");
    for (name, _) in CONTROLLERS {
        let _ = write!(s, " {name} max | {name} RMS |");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|---|{}", "---:|".repeat(2 * CONTROLLERS.len()));
    for c in Condition::ALL {
        for load in LOADS {
            let _ = write!(s, "| {} {} | {load} kg |", c.letter(), c.description());
            for (name, _) in CONTROLLERS {
                match find(loops, c, load, name) {
                    Some(r) => {
                        let _ = write!(s, " {:.3} | {:.3} |", r.max * 1e3, r.rms * 1e3);
                    }
                    None => {
                        let _ = write!(s, " - | - |");
                    }
                }
            }
            let _ = writeln!(s);
        }
    }
    s
}

/// Draws, per condition, the tracking figure (like the paper's Figs 4 and 6) and the error
/// figure (Figs 5 and 7), one panel per load, into `out_dir` as PNG and SVG. Returns the files.
pub fn figures(loops: &[LoopResult], out_dir: &Path) -> Result<Vec<PathBuf>, Error> {
    use crate::plot::{COLORS, Panel, Series, draw};
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let mut written = Vec::new();
    for c in Condition::ALL {
        let mut tracking = Vec::new();
        let mut errors = Vec::new();
        for load in LOADS {
            let Some(first) = CONTROLLERS
                .iter()
                .find_map(|(n, _)| find(loops, c, load, n))
            else {
                continue;
            };
            let mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<_>>();
            let mut t_series = vec![Series {
                label: "reference".into(),
                time: &first.time,
                values: mm(&first.y_ref),
                color: COLORS[0],
                dashed: true,
            }];
            let mut e_series = Vec::new();
            for (k, (name, _)) in CONTROLLERS.iter().enumerate() {
                if let Some(r) = find(loops, c, load, name) {
                    t_series.push(Series {
                        label: (*name).to_owned(),
                        time: &r.time,
                        values: mm(&r.y),
                        color: COLORS[k + 1],
                        dashed: false,
                    });
                    e_series.push(Series {
                        label: format!("{name} (max {:.2} mm)", r.max * 1e3),
                        time: &r.time,
                        values: r
                            .y_ref
                            .iter()
                            .zip(&r.y)
                            .map(|(a, b)| (a - b) * 1e3)
                            .collect(),
                        color: COLORS[k + 1],
                        dashed: false,
                    });
                }
            }
            let title = if load == 0.0 {
                "without load".to_owned()
            } else {
                format!("with a {load} kg load")
            };
            tracking.push(Panel {
                title: format!("Trajectory tracking, {title}"),
                y_label: "y [mm]".into(),
                series: t_series,
            });
            errors.push(Panel {
                title: format!("Tracking error y_ref - y, {title}"),
                y_label: "error [mm]".into(),
                series: e_series,
            });
        }
        let heading = format!("condition {}: {}", c.letter(), c.description());
        for (kind, panels) in [("tracking", tracking), ("error", errors)] {
            let stem = out_dir.join(format!("{kind}_{}", c.letter()));
            draw(&stem, &heading, &panels)?;
            written.push(stem.with_extension("png"));
            written.push(stem.with_extension("svg"));
        }
    }
    Ok(written)
}
