//! `pamsim compare`: PID, TS and NDOTS on the paper's closed loop, at loads 0 and 2.5 kg, under
//! the three test conditions of the project's reading of the paper:
//!
//! - **a**: the plant equals the controller's model (the controller is told the load);
//! - **b**: plant `F0 x1.15`, `F1 x0.90`, every K and B `x1.15`; the controller keeps the
//!   nominal model and is not told the load;
//! - **c**: b plus a 30 ms pressure lag (`tau_p = 0.03`) and saturation to 0..700 kPa;
//! - **d**: c seen through PamSensor (its encoder defaults): the controller's `y` and `v` are the
//!   sensor's `y_meas` and `v_est` of the plant's `y`, as on the paper's rig.
//!
//! Beside the main table ([`MAIN`]) two more sections run: the paper's own design (its printed
//! gains, and Theorem 1 as printed) in conditions a-c ([`PAPER_DESIGN`]) and the scheduling of
//! the subsystem switch ([`SCHEDULING`]). Each loop runs 20 s at h = 1e-4 s; the metrics are max
//! and RMS of `|y_ref - y|` (the plant's true `y`) from 0.5 s on and over the whole run. The loops
//! are independent and run on all cores, each worker owning its FMU instances; the FMUs
//! themselves are loaded once.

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
/// Loads \[kg\] of the paper's two experiments.
pub const LOADS: [f64; 2] = [0.0, 2.5];
/// Simulated time \[s\].
pub const STOP: f64 = 20.0;
/// Communication step \[s\], the paper's sampling time.
pub const STEP: f64 = 1e-4;
/// Metrics exclude the start-up transient before this time \[s\].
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

/// The sensor of condition d.
pub const SENSOR_FILE: &str = "PamSensor.fmu";
/// FMU files the comparison needs.
pub const FMU_FILES: [&str; 6] = [
    "PamReference.fmu",
    "PamPlant.fmu",
    "PidController.fmu",
    "TsController.fmu",
    "NdotsController.fmu",
    SENSOR_FILE,
];

/// The maximum absolute tracking errors \[mm\] the paper reports from its experiment, by load
/// \[kg\]: PID, TS, NDOTS (the paper gives no TS figure with the load).
pub const PAPER_MAX_MM: [(f64, [Option<f64>; 3]); 2] = [
    (0.0, [Some(0.83), Some(1.18), Some(0.74)]),
    (2.5, [Some(7.4), None, Some(1.88)]),
];

/// A column of a table: a controller FMU with integer parameters beyond the condition's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    /// Display name, unique over all sections.
    pub name: &'static str,
    /// FMU file.
    pub file: &'static str,
    /// Parameters set on the controller (`gain_source`, `lmi_problem`, `schedule`).
    pub parameters: &'static [(&'static str, i64)],
}

impl Column {
    /// A controller of [`CONTROLLERS`] with its defaults.
    const fn plain(controller: (&'static str, &'static str)) -> Column {
        Column {
            name: controller.0,
            file: controller.1,
            parameters: &[],
        }
    }

    /// Whether the column schedules on the measured pressure, which needs `plant.p` wired.
    fn needs_pressure(&self) -> bool {
        self.parameters.contains(&("schedule", 2))
    }
}

/// A table of the comparison: columns, and the conditions that are its rows (at both loads).
#[derive(Debug, Clone, Copy)]
pub struct Section {
    /// Heading.
    pub title: &'static str,
    /// Controllers compared.
    pub columns: &'static [Column],
    /// Conditions run.
    pub conditions: &'static [Condition],
}

/// The main table: PID, TS and NDOTS with their defaults in every condition.
pub const MAIN: Section = Section {
    title: "PID, TS and NDOTS (our reading of the paper)",
    columns: &[
        Column::plain(CONTROLLERS[0]),
        Column::plain(CONTROLLERS[1]),
        Column::plain(CONTROLLERS[2]),
    ],
    conditions: &Condition::ALL,
};

/// The paper's design as printed: the gains of Tables II and III (`gain_source = 1`) and
/// Theorem 1's feasibility problem (`lmi_problem = 1`), in the conditions of the plant alone.
pub const PAPER_DESIGN: Section = Section {
    title: "The paper's design: printed gains (Tables II, III) and Theorem 1 as printed",
    columns: &[
        Column {
            name: "TS printed",
            file: CONTROLLERS[1].1,
            parameters: &[("gain_source", 1)],
        },
        Column {
            name: "NDOTS printed",
            file: CONTROLLERS[2].1,
            parameters: &[("gain_source", 1)],
        },
        Column {
            name: "TS Thm 1",
            file: CONTROLLERS[1].1,
            parameters: &[("lmi_problem", 1)],
        },
        Column {
            name: "NDOTS Thm 1",
            file: CONTROLLERS[2].1,
            parameters: &[("lmi_problem", 1)],
        },
    ],
    conditions: &Condition::PLANT,
};

/// The subsystem switch scheduled on the reference (`schedule = 0`), the measured state (1) or
/// the plant's measured pressure (2), in the conditions where plant and model differ.
pub const SCHEDULING: Section = Section {
    title: "Scheduling of the subsystem switch: reference, measured state, measured pressure",
    columns: &[
        Column {
            name: "TS ref",
            file: CONTROLLERS[1].1,
            parameters: &[("schedule", 0)],
        },
        Column {
            name: "TS state",
            file: CONTROLLERS[1].1,
            parameters: &[("schedule", 1)],
        },
        Column {
            name: "TS p",
            file: CONTROLLERS[1].1,
            parameters: &[("schedule", 2)],
        },
        Column {
            name: "NDOTS ref",
            file: CONTROLLERS[2].1,
            parameters: &[("schedule", 0)],
        },
        Column {
            name: "NDOTS state",
            file: CONTROLLERS[2].1,
            parameters: &[("schedule", 1)],
        },
        Column {
            name: "NDOTS p",
            file: CONTROLLERS[2].1,
            parameters: &[("schedule", 2)],
        },
    ],
    conditions: &[Condition::B, Condition::C, Condition::D],
};

/// Every section, in the order of the output.
pub const SECTIONS: [Section; 3] = [MAIN, PAPER_DESIGN, SCHEDULING];

/// A test condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Plant equals the controller's model.
    A,
    /// Plant coefficients off, load not told to the controller.
    B,
    /// B plus pressure lag and saturation.
    C,
    /// C seen through PamSensor.
    D,
}

impl Condition {
    /// All four, in order.
    pub const ALL: [Condition; 4] = [Condition::A, Condition::B, Condition::C, Condition::D];

    /// The conditions of the plant and the controller alone (a-c): the SSP parameter sets.
    pub const PLANT: [Condition; 3] = [Condition::A, Condition::B, Condition::C];

    /// `a`, `b` or `c`.
    pub fn letter(self) -> &'static str {
        match self {
            Condition::A => "a",
            Condition::B => "b",
            Condition::C => "c",
            Condition::D => "d",
        }
    }

    /// One-line description.
    pub fn description(self) -> &'static str {
        match self {
            Condition::A => "plant = model",
            Condition::B => "plant off, load not told",
            Condition::C => "b + 30 ms lag, 0..700 kPa",
            Condition::D => "c through PamSensor",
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
        if matches!(self, Condition::C | Condition::D) {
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

/// The conditions a, b and c ([`Condition::PLANT`]) at both loads as parameter sets of a scenario with the components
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
    for condition in Condition::PLANT {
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
    /// Plant load \[kg\].
    pub load: f64,
    /// Column name ([`Column::name`]).
    pub controller: &'static str,
    /// Max of `|y_ref - y|` from 0.5 s on \[m\].
    pub max: f64,
    /// RMS of `y_ref - y` from 0.5 s on \[m\].
    pub rms: f64,
    /// Max of `|y_ref - y|` over the whole run, from t = 0 \[m\].
    pub max_all: f64,
    /// RMS of `y_ref - y` over the whole run \[m\].
    pub rms_all: f64,
    /// Recorded times, every 1 ms \[s\].
    pub time: Vec<f64>,
    /// Reference position \[m\].
    pub y_ref: Vec<f64>,
    /// Plant position \[m\].
    pub y: Vec<f64>,
}

/// Outcome of a whole comparison.
#[derive(Debug)]
pub struct Comparison {
    /// The results, section by section ([`SECTIONS`]), then by condition, load, column.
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
        metrics: vec![
            Metric {
                name: "tracking".into(),
                reference: "reference.y_ref".into(),
                signal: "plant.y".into(),
                from: Some(METRIC_FROM),
            },
            Metric {
                name: "tracking_whole_run".into(),
                reference: "reference.y_ref".into(),
                signal: "plant.y".into(),
                from: None,
            },
        ],
    }
}

/// The scenario of one loop of `column` in `condition`: [`scenario`] with the column's
/// parameters, the plant's `p` wired to the controller for a pressure scheduling, and in
/// condition d PamSensor between the plant's `y` and the controller's `y` and `v`.
pub fn loop_scenario(
    dir: &Path,
    condition: Condition,
    column: &Column,
    plant_parameters: BTreeMap<String, Value>,
    mut controller_parameters: BTreeMap<String, Value>,
) -> Scenario {
    for (name, value) in column.parameters {
        controller_parameters.insert((*name).to_owned(), Value::Integer(*value));
    }
    let mut s = scenario(dir, column.file, plant_parameters, controller_parameters);
    let wire = |from: &str, to: &str| Connection {
        from: from.to_owned(),
        to: to.to_owned(),
    };
    if column.needs_pressure() {
        s.connections.push(wire("plant.p", "controller.p"));
    }
    if condition == Condition::D {
        s.components.push(Component {
            name: "sensor".to_owned(),
            fmu: dir.join(SENSOR_FILE),
            ..Component::default()
        });
        s.connections
            .retain(|c| c.to != "controller.y" && c.to != "controller.v");
        s.connections.extend([
            wire("plant.y", "sensor.y"),
            wire("sensor.y_meas", "controller.y"),
            wire("sensor.v_est", "controller.v"),
        ]);
    }
    s
}

/// Runs the loops of every section ([`SECTIONS`]) with FMUs from `dir` on `jobs` threads;
/// `progress(done, total)` is called from the calling thread about ten times a second and once
/// at the end.
pub fn run(
    dir: &Path,
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Comparison, Error> {
    run_sections(dir, &SECTIONS, jobs, progress)
}

/// [`run`] for the loops of `sections` only.
pub fn run_sections(
    dir: &Path,
    sections: &[Section],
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
    let plans = plans(dir, sections, fmus.as_slice())?;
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
                        let (m, all) = (&summary.metrics[0], &summary.metrics[1]);
                        LoopResult {
                            condition: *condition,
                            load: *load,
                            controller,
                            max: m.max,
                            rms: m.rms,
                            max_all: all.max,
                            rms_all: all.rms,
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

/// The systems of every section, condition by condition, load by load, column by column.
fn plans<'f>(
    dir: &Path,
    sections: &[Section],
    source: &'f [(PathBuf, Fmu)],
) -> Result<Vec<Plan<'f>>, Error> {
    let plant = source.fmu(&dir.join("PamPlant.fmu"))?;
    let mut plans = Vec::new();
    for section in sections {
        for &condition in section.conditions {
            for load in LOADS {
                for column in section.columns {
                    let controller = source.fmu(&dir.join(column.file))?;
                    let told = condition.controller_parameters(controller, load);
                    let plant_parameters = condition.plant_parameters(plant, load)?;
                    let s = loop_scenario(dir, condition, column, plant_parameters, told);
                    let origin = PathBuf::from(format!(
                        "compare {} {load} kg {}",
                        condition.letter(),
                        column.name
                    ));
                    let system = System::build(&s, &origin, source)?;
                    plans.push((condition, load, column.name, system));
                }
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

/// The four metrics of a loop in mm: max and RMS after [`METRIC_FROM`], then from t = 0.
fn metrics_mm(r: &LoopResult) -> [f64; 4] {
    [r.max, r.rms, r.max_all, r.rms_all].map(|v| v * 1e3)
}

/// The paper's ordering of the maximum errors at `load`: column names from the smallest error
/// to the largest, from [`PAPER_MAX_MM`].
pub fn paper_ordering(load: f64) -> Vec<&'static str> {
    let mut named: Vec<(&'static str, f64)> = PAPER_MAX_MM
        .iter()
        .filter(|(l, _)| *l == load)
        .flat_map(|(_, maxima)| {
            CONTROLLERS
                .iter()
                .zip(maxima)
                .filter_map(|((name, _), m)| m.map(|m| (*name, m)))
        })
        .collect();
    named.sort_by(|a, b| a.1.total_cmp(&b.1));
    named.into_iter().map(|(n, _)| n).collect()
}

/// Whether our maximum errors in `condition` at `load` keep the paper's ordering there, after
/// [`METRIC_FROM`] (`whole = false`) or over the whole run; `None` when a loop is missing.
pub fn ordering_holds(loops: &[LoopResult], c: Condition, load: f64, whole: bool) -> Option<bool> {
    let maxima: Option<Vec<f64>> = paper_ordering(load)
        .iter()
        .map(|n| find(loops, c, load, n).map(|r| if whole { r.max_all } else { r.max }))
        .collect();
    maxima.map(|m| m.windows(2).all(|w| w[0] < w[1]))
}

/// One line per condition: which of the paper's orderings hold in our main table.
pub fn orderings(loops: &[LoopResult]) -> Vec<String> {
    let word = |h: Option<bool>| match h {
        Some(true) => "holds",
        Some(false) => "fails",
        None => "-",
    };
    MAIN.conditions
        .iter()
        .map(|&c| {
            let parts: Vec<String> = LOADS
                .iter()
                .map(|&load| {
                    format!(
                        "{load} kg {}: {} after {METRIC_FROM} s, {} from t = 0",
                        paper_ordering(load).join(" < "),
                        word(ordering_holds(loops, c, load, false)),
                        word(ordering_holds(loops, c, load, true))
                    )
                })
                .collect();
            format!("{} {}: {}", c.letter(), c.description(), parts.join("; "))
        })
        .collect()
}

/// The paper's reported maximum error \[mm\] of a column at `load`, for the main table's columns.
fn paper_max(name: &str, load: f64) -> Option<f64> {
    let k = CONTROLLERS.iter().position(|(n, _)| *n == name)?;
    PAPER_MAX_MM
        .iter()
        .find(|(l, _)| *l == load)
        .and_then(|(_, m)| m[k])
}

/// The tables in the style of the paper, section by section: max and RMS error in mm after
/// 0.5 s and over the whole run, with the paper's own figures and orderings beside the main one.
pub fn table(loops: &[LoopResult]) -> String {
    let mut s = String::new();
    for section in SECTIONS {
        let _ = writeln!(s, "{}", section.title);
        let _ = writeln!(
            s,
            "Tracking error |y_ref - y| in mm: max / RMS after {METRIC_FROM} s, then from t = 0 \
             ({STOP} s at h = {STEP:e} s)"
        );
        let _ = write!(s, "{:<33}{:>7}", "condition", "load");
        for column in section.columns {
            let _ = write!(
                s,
                " | {:>13} {:>6} {:>6} {:>6}",
                column.name, "RMS", "max0", "RMS0"
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "{}", "-".repeat(40 + section.columns.len() * 37));
        for &c in section.conditions {
            for load in LOADS {
                let _ = write!(
                    s,
                    "{:<33}{:>7}",
                    format!("{} {}", c.letter(), c.description()),
                    format!("{load} kg")
                );
                for column in section.columns {
                    match find(loops, c, load, column.name) {
                        Some(r) => {
                            let [a, b, d, e] = metrics_mm(r);
                            let _ = write!(s, " | {a:>13.3} {b:>6.3} {d:>6.3} {e:>6.3}");
                        }
                        None => {
                            let _ = write!(s, " | {:>13} {:>6} {:>6} {:>6}", "-", "-", "-", "-");
                        }
                    }
                }
                let _ = writeln!(s);
            }
        }
        if section.title == MAIN.title {
            for load in LOADS {
                let _ = write!(
                    s,
                    "{:<33}{:>7}",
                    "paper's experiment (max)",
                    format!("{load} kg")
                );
                for column in section.columns {
                    let shown =
                        paper_max(column.name, load).map_or("-".to_owned(), |m| format!("{m:.2}"));
                    let _ = write!(s, " | {shown:>13} {:>6} {:>6} {:>6}", "", "", "");
                }
                let _ = writeln!(s);
            }
            let _ = writeln!(
                s,
                "The paper's orderings of the maximum error in our loops:"
            );
            for line in orderings(loops) {
                let _ = writeln!(s, "  {line}");
            }
        }
        let _ = writeln!(s);
    }
    s
}

/// The same tables as Markdown, for `results/compare.md`.
pub fn markdown(loops: &[LoopResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Tracking error |y_ref - y| of the plant in mm, {STOP} s at h = {STEP:e} s: max and RMS \
         after {METRIC_FROM} s, and over the whole run (t >= 0). Written by `pamsim compare`.\n"
    );
    for section in SECTIONS {
        let _ = writeln!(s, "### {}\n", section.title);
        let _ = write!(s, "| condition | load |");
        for column in section.columns {
            let n = column.name;
            let _ = write!(s, " {n} max | {n} RMS | {n} max t>=0 | {n} RMS t>=0 |");
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "|---|---|{}", "---:|".repeat(4 * section.columns.len()));
        for &c in section.conditions {
            for load in LOADS {
                let _ = write!(s, "| {} {} | {load} kg |", c.letter(), c.description());
                for column in section.columns {
                    match find(loops, c, load, column.name) {
                        Some(r) => {
                            let [a, b, d, e] = metrics_mm(r);
                            let _ = write!(s, " {a:.3} | {b:.3} | {d:.3} | {e:.3} |");
                        }
                        None => {
                            let _ = write!(s, " - | - | - | - |");
                        }
                    }
                }
                let _ = writeln!(s);
            }
        }
        if section.title == MAIN.title {
            let _ = writeln!(
                s,
                "\nThe maximum errors the paper reports from its experiment, in mm:\n"
            );
            let _ = write!(s, "| load |");
            for (name, _) in CONTROLLERS {
                let _ = write!(s, " {name} max |");
            }
            let _ = writeln!(s, "\n|---|{}", "---:|".repeat(CONTROLLERS.len()));
            for load in LOADS {
                let _ = write!(s, "| {load} kg |");
                for (name, _) in CONTROLLERS {
                    let shown = paper_max(name, load).map_or("-".to_owned(), |m| format!("{m:.2}"));
                    let _ = write!(s, " {shown} |");
                }
                let _ = writeln!(s);
            }
            let _ = writeln!(
                s,
                "\nThe paper's orderings of the maximum error in our loops:\n"
            );
            for line in orderings(loops) {
                let _ = writeln!(s, "- {line}");
            }
        }
        let _ = writeln!(s);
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
