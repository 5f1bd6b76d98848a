//! The master algorithm: a fixed-step co-simulation of FMU instances wired by a scenario.
//!
//! Every component is a [`Component`] (an FMI 2.0 or FMI 3.0 co-simulation instance, or any
//! other kind that implements the trait), so one scenario may mix versions. At each
//! communication point `t_n = start + n h` (computed from `n`, never accumulated, so the points
//! do not drift over long runs):
//! 1. the values are exchanged in an order derived from the connections and each output's
//!    dependencies in `<ModelStructure>`, variable by variable rather than component by
//!    component. Each component has up to three actions: read the values that depend on none
//!    of its connected inputs (the plant's `y`, `v`, the reference), set its connected inputs
//!    from the values they come from, read the values that depend on those inputs (the
//!    controller's `p_cmd`, the plant's `p` where it depends on `p_cmd`). An input is set
//!    after the read of every value it comes from; a cycle of such dependencies is an
//!    algebraic loop, refused when the system is built. A value read only for the record or
//!    a metric is read with its group. An FMI 3.0 component read after its inputs were set
//!    does it in Event Mode, between [`Component::begin_exchange`] and
//!    [`Component::end_exchange`] (FMI 3.0 forbids a get after a set in Step Mode); inputs are
//!    held over `[t_n, t_n + h)`, and a recorded input shows the value set;
//! 2. the point is recorded and the metrics updated;
//! 3. every instance steps from `t_n` to `t_n + h` (`fmi2DoStep`, `fmi3DoStep`).
//!
//! The exchange is compiled when the system is built into a flat list of calls, each on a range
//! of value references and a range of one array of values per type (the run's store), with the
//! copies from the values read to the inputs they feed as pairs of positions in that array. The
//! store and the recorded row are allocated when a run starts, so a master step allocates
//! nothing.

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fmi::fmi2::schema::Causality;

use crate::component::{Called, Component, Unit};
use crate::error::{Error, FmuProblem, ScenarioProblem};
use crate::instance::Interface;
use crate::loader::{Fmu, VarType, Variable};
use crate::logging;
use crate::me::{Counts, Tolerances};
use crate::record::Recorder;
use crate::scenario::{Scenario, Value, split_reference};

/// Fraction of a step within which `stop - start` counts as a whole number of steps.
const WHOLE_STEP_TOLERANCE: f64 = 1e-6;
/// Most communication steps in a run: 2^53, where `start + n step` stops being exact.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

/// Wire type of a transferred value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wire {
    Real,
    Integer,
    Boolean,
}

impl Wire {
    fn of(kind: VarType) -> Option<Wire> {
        match kind {
            VarType::Real => Some(Wire::Real),
            VarType::Integer | VarType::Enumeration => Some(Wire::Integer),
            VarType::Boolean => Some(Wire::Boolean),
            VarType::String | VarType::Other(_) => None,
        }
    }
}

impl Wire {
    /// Every wire type, in the order of [`Wire::index`].
    const ALL: [Wire; 3] = [Wire::Real, Wire::Integer, Wire::Boolean];

    /// Position of this type in per-type arrays.
    const fn index(self) -> usize {
        self as usize
    }
}

/// Value references of one group of transfers of one component, by type. The values live in a
/// run's [`Store`], where [`Layout`] gives each group its range.
#[derive(Debug, Clone, Default)]
struct Buffers {
    real_vr: Vec<u32>,
    int_vr: Vec<u32>,
    bool_vr: Vec<u32>,
}

impl Buffers {
    /// The value references of type `wire`.
    fn vrs(&self, wire: Wire) -> &[u32] {
        match wire {
            Wire::Real => &self.real_vr,
            Wire::Integer => &self.int_vr,
            Wire::Boolean => &self.bool_vr,
        }
    }

    /// Adds `vr` (once) and returns its slot.
    fn slot(&mut self, wire: Wire, vr: u32) -> usize {
        let vrs = match wire {
            Wire::Real => &mut self.real_vr,
            Wire::Integer => &mut self.int_vr,
            Wire::Boolean => &mut self.bool_vr,
        };
        vrs.iter().position(|&v| v == vr).unwrap_or_else(|| {
            vrs.push(vr);
            vrs.len() - 1
        })
    }

    fn is_empty(&self) -> bool {
        self.real_vr.is_empty() && self.int_vr.is_empty() && self.bool_vr.is_empty()
    }
}

/// Which buffer of which component holds a value.
#[derive(Debug, Clone, Copy)]
struct Slot {
    comp: usize,
    source: Source,
    /// For reads: [`BEFORE`] or [`AFTER`] the component's inputs are set; for inputs, the
    /// group: [`EARLY`] or [`LATE`].
    phase: usize,
    wire: Wire,
    index: usize,
}

/// The reads of a component that depend on none of its connected inputs.
const BEFORE: usize = 0;
/// The reads of a component that depend on a connected input: after the inputs are set.
const AFTER: usize = 1;
/// The connected inputs of a component that some output depends on: set before [`AFTER`].
const EARLY: usize = 0;
/// The connected inputs no output depends on: set after every read of the component.
const LATE: usize = 1;

/// One action of the exchange at a communication point, on one component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Action {
    /// Read the values of the [`BEFORE`] group.
    ReadBefore,
    /// Set the [`EARLY`] inputs.
    SetEarly,
    /// Read the values of the [`AFTER`] group.
    ReadAfter,
    /// Set the [`LATE`] inputs.
    SetLate,
}

impl Action {
    /// The input group an action sets.
    fn inputs(self) -> Option<usize> {
        match self {
            Action::SetEarly => Some(EARLY),
            Action::SetLate => Some(LATE),
            Action::ReadBefore | Action::ReadAfter => None,
        }
    }
}

/// Where the values of one group of inputs come from (same order as its buffers).
#[derive(Debug, Clone, Default)]
struct Sources {
    real: Vec<Slot>,
    int: Vec<Slot>,
    boolean: Vec<Slot>,
}

impl Sources {
    fn iter(&self) -> impl Iterator<Item = &Slot> {
        self.real.iter().chain(&self.int).chain(&self.boolean)
    }
}

/// The buffers a [`Slot`] points into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    /// Read at every communication point (connections, metrics).
    Reads,
    /// Read only at recorded points.
    Recorded,
    /// A connected input: the value the master set.
    Inputs,
}

/// Where a value lives in a run's [`Store`].
#[derive(Debug, Clone, Copy)]
struct Flat {
    wire: Wire,
    pos: usize,
}

/// The values a run exchanges: one array per type, in which every group of every component
/// holds the range [`Layout`] gives it. Allocated once per run; the loop only indexes it.
#[derive(Debug)]
struct Store {
    real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<bool>,
}

impl Store {
    fn new(len: [usize; 3]) -> Store {
        Store {
            real: vec![0.0; len[Wire::Real.index()]],
            int: vec![0; len[Wire::Integer.index()]],
            boolean: vec![false; len[Wire::Boolean.index()]],
        }
    }

    #[inline]
    fn value(&self, at: Flat) -> f64 {
        match at.wire {
            Wire::Real => self.real[at.pos],
            Wire::Integer => f64::from(self.int[at.pos]),
            Wire::Boolean => f64::from(u8::from(self.boolean[at.pos])),
        }
    }
}

/// Where each group's values start in a [`Store`], per component, group ([`BEFORE`] and
/// [`AFTER`] for reads, [`EARLY`] and [`LATE`] for inputs) and type ([`Wire::index`]). A group
/// of reads holds the values read at every point, then those read only for the record, so
/// that a recorded point reads both with one call.
#[derive(Debug, Clone, Default)]
struct Layout {
    reads: Vec<[[usize; 3]; 2]>,
    inputs: Vec<[[usize; 3]; 2]>,
    len: [usize; 3],
}

impl Layout {
    fn of(comps: &[Comp]) -> Layout {
        let mut layout = Layout::default();
        for c in comps {
            let mut reads = [[0; 3]; 2];
            let mut inputs = [[0; 3]; 2];
            for group in 0..2 {
                for wire in Wire::ALL {
                    let w = wire.index();
                    reads[group][w] = layout.len[w];
                    layout.len[w] +=
                        c.reads[group].vrs(wire).len() + c.recorded[group].vrs(wire).len();
                    inputs[group][w] = layout.len[w];
                    layout.len[w] += c.inputs[group].vrs(wire).len();
                }
            }
            layout.reads.push(reads);
            layout.inputs.push(inputs);
        }
        layout
    }

    /// Where the value of `slot` lives.
    fn flat(&self, comps: &[Comp], slot: &Slot) -> Flat {
        let (w, group) = (slot.wire.index(), slot.phase);
        let pos = match slot.source {
            Source::Reads => self.reads[slot.comp][group][w] + slot.index,
            Source::Recorded => {
                self.reads[slot.comp][group][w]
                    + comps[slot.comp].reads[group].vrs(slot.wire).len()
                    + slot.index
            }
            Source::Inputs => self.inputs[slot.comp][group][w] + slot.index,
        };
        Flat {
            wire: slot.wire,
            pos,
        }
    }
}

/// One FMI call of the exchange at a communication point, on component `comp`, with the value
/// references `vrs..` of [`Program::vrs`] and the values from `at` in the [`Store`].
#[derive(Debug, Clone, Copy)]
enum Op {
    /// Reads `every` values at every point, `all` (those and the ones for the record) at a
    /// recorded point.
    Get {
        comp: usize,
        wire: Wire,
        vrs: usize,
        every: usize,
        all: usize,
        at: usize,
    },
    /// Copies the values of [`Program::copies`] `copies.0..copies.1` (from, to) within the
    /// store, then sets the `n` inputs.
    Set {
        comp: usize,
        wire: Wire,
        vrs: usize,
        n: usize,
        at: usize,
        copies: (usize, usize),
    },
    /// [`Component::begin_exchange`], at every point (`always`) or at recorded ones.
    Begin { comp: usize, always: bool },
    /// [`Component::end_exchange`], likewise.
    End { comp: usize, always: bool },
}

/// The exchange of [`plan`] as the loop runs it: a flat list of calls, each on ranges of the
/// value references here and of a run's [`Store`], with the copies from reads to inputs.
#[derive(Debug, Clone, Default)]
struct Program {
    ops: Vec<Op>,
    vrs: Vec<u32>,
    copies: Vec<(usize, usize)>,
}

impl Program {
    fn compile(comps: &[Comp], plan: &[(usize, Action)], layout: &Layout) -> Program {
        let mut p = Program::default();
        for &(ci, action) in plan {
            let c = &comps[ci];
            // The Event Mode frame of an FMI 3.0 component read after its inputs are set.
            let frame = if !c.event_mode() {
                None
            } else if !c.reads[AFTER].is_empty() {
                Some(true)
            } else if !c.recorded[AFTER].is_empty() {
                Some(false)
            } else {
                None
            };
            match action {
                Action::ReadBefore | Action::ReadAfter => {
                    let group = if action == Action::ReadBefore {
                        BEFORE
                    } else {
                        AFTER
                    };
                    for wire in Wire::ALL {
                        let (every, recorded) =
                            (c.reads[group].vrs(wire), c.recorded[group].vrs(wire));
                        if every.is_empty() && recorded.is_empty() {
                            continue;
                        }
                        p.ops.push(Op::Get {
                            comp: ci,
                            wire,
                            vrs: p.vrs.len(),
                            every: every.len(),
                            all: every.len() + recorded.len(),
                            at: layout.reads[ci][group][wire.index()],
                        });
                        p.vrs.extend(every.iter().chain(recorded));
                    }
                    if action == Action::ReadAfter
                        && let Some(always) = frame
                    {
                        p.ops.push(Op::End { comp: ci, always });
                    }
                }
                Action::SetEarly | Action::SetLate => {
                    let group = if action == Action::SetEarly {
                        if let Some(always) = frame {
                            p.ops.push(Op::Begin { comp: ci, always });
                        }
                        EARLY
                    } else {
                        LATE
                    };
                    let sources = &c.input_src[group];
                    for wire in Wire::ALL {
                        let vrs = c.inputs[group].vrs(wire);
                        if vrs.is_empty() {
                            continue;
                        }
                        let at = layout.inputs[ci][group][wire.index()];
                        let from = match wire {
                            Wire::Real => &sources.real,
                            Wire::Integer => &sources.int,
                            Wire::Boolean => &sources.boolean,
                        };
                        let first = p.copies.len();
                        p.copies.extend(
                            from.iter()
                                .enumerate()
                                .map(|(k, s)| (layout.flat(comps, s).pos, at + k)),
                        );
                        p.ops.push(Op::Set {
                            comp: ci,
                            wire,
                            vrs: p.vrs.len(),
                            n: vrs.len(),
                            at,
                            copies: (first, p.copies.len()),
                        });
                        p.vrs.extend(vrs);
                    }
                }
            }
        }
        p
    }
}

/// A start value to set before initialization.
#[derive(Debug, Clone)]
enum Param {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
    String(u32, CString),
}

#[derive(Debug, Clone)]
struct Comp<'f> {
    name: String,
    fmu: &'f Fmu,
    logging: bool,
    interface: Interface,
    /// The connected inputs (value references).
    fed: Vec<u32>,
    /// The integration settings of a Model Exchange component.
    tolerances: Option<Tolerances>,
    params: Vec<(String, Param)>,
    /// Inputs to set, with the slot each one comes from (same order as the input buffers).
    inputs: [Buffers; 2],
    input_src: [Sources; 2],
    /// Values read at every communication point, [`BEFORE`] and [`AFTER`] the inputs are set.
    reads: [Buffers; 2],
    /// Values read only when a row is recorded, before and after.
    recorded: [Buffers; 2],
}

impl Comp<'_> {
    /// Whether this component can be read after its inputs were set at a communication point:
    /// always but for FMI 3.0 co-simulation without Event Mode.
    fn can_read_after_set(&self) -> bool {
        self.interface == Interface::ModelExchange
            || self.fmu.fmi_version() == crate::loader::FmiVersion::Fmi2
            || self.fmu.has_event_mode()
    }

    /// The group `var` is read in: [`AFTER`] when it is an output that depends on a connected
    /// input, or a variable of another causality (whose dependencies are not declared) of a
    /// component with [`EARLY`] inputs; else [`BEFORE`].
    fn phase_of(&self, var: &Variable) -> usize {
        let after = if var.causality == Causality::Output {
            self.fed
                .iter()
                .any(|&input| self.fmu.depends_on(var.vr, input))
        } else {
            self.fed.iter().any(|&input| self.fmu.feeds_through(input))
        };
        if after { AFTER } else { BEFORE }
    }

    /// The group a value read for the record or a metric goes in: its own, or before the inputs
    /// are set where the component cannot be read after (FMI 3.0 without Event Mode; it then
    /// shows the value before this point's inputs).
    fn record_phase_of(&self, var: &Variable) -> usize {
        if self.can_read_after_set() {
            self.phase_of(var)
        } else {
            BEFORE
        }
    }

    /// Whether an FMI 3.0 co-simulation instance of this component is made with
    /// `eventModeUsed`: it has values read after its inputs are set.
    fn event_mode(&self) -> bool {
        self.interface == Interface::CoSimulation
            && self.fmu.fmi_version() == crate::loader::FmiVersion::Fmi3
            && (!self.reads[AFTER].is_empty() || !self.recorded[AFTER].is_empty())
    }
}

/// A tracking-error metric, resolved: its values by [`Slot`] while the system is built, then
/// by [`Flat`] position.
#[derive(Debug, Clone)]
struct MetricPlan<At = Flat> {
    name: String,
    reference: At,
    signal: At,
    first_step: u64,
}

/// Result of one tracking-error metric.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricResult {
    /// Name from the scenario.
    pub name: String,
    /// Maximum of `|reference - signal|`.
    pub max: f64,
    /// Root mean square of `reference - signal`.
    pub rms: f64,
    /// Number of communication points included.
    pub samples: u64,
}

/// What a completed run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Communication steps done.
    pub steps: u64,
    /// Metric results in scenario order.
    pub metrics: Vec<MetricResult>,
    /// Wall-clock time of initialization and stepping.
    pub elapsed: Duration,
    /// What the integration of each Model Exchange component counted (instance name, counts),
    /// in scenario order.
    pub model_exchange: Vec<(String, Counts)>,
}

/// A scenario resolved against loaded FMUs, ready to run any number of times.
#[derive(Debug, Clone)]
pub struct System<'f> {
    origin: PathBuf,
    comps: Vec<Comp<'f>>,
    /// The exchange at a communication point: (component, action), in order.
    plan: Vec<(usize, Action)>,
    start: f64,
    stop: f64,
    step: f64,
    steps: u64,
    record_every: u64,
    labels: Vec<String>,
    probes: Vec<Flat>,
    metrics: Vec<MetricPlan>,
    /// The exchange as the loop runs it, and the sizes of a run's [`Store`].
    program: Program,
    store: [usize; 3],
}

/// A system's run as plain FMI 2.0 co-simulation calls ([`System::plain_fmi2`]). A master
/// that makes them: instantiates every instance (not visible, logging off), sets its start
/// values, calls `fmi2SetupExperiment` (no tolerance, the stop time defined) and
/// `fmi2EnterInitializationMode`, then `fmi2ExitInitializationMode` on each in order; at each
/// communication point `start + n step` for `n` in `0..=steps` makes the exchange's calls in
/// order, then (but after the last point) `fmi2DoStep` on each instance in order. A point is
/// recorded when `n` is a multiple of `record_every` or the last. The values exchanged live in
/// one array of `slots` Reals.
#[derive(Debug, Clone, PartialEq)]
pub struct PlainRun {
    /// Start time \[s\].
    pub start: f64,
    /// Stop time \[s\].
    pub stop: f64,
    /// Communication step \[s\].
    pub step: f64,
    /// Communication steps.
    pub steps: u64,
    /// Every how many points one is recorded.
    pub record_every: u64,
    /// The instances, in the order of their steps.
    pub instances: Vec<PlainInstance>,
    /// Length of the array of exchanged values.
    pub slots: usize,
    /// The exchange at a communication point, in order.
    pub calls: Vec<PlainCall>,
}

/// One instance of a [`PlainRun`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlainInstance {
    /// Instance name.
    pub name: String,
    /// The co-simulation library of this platform.
    pub library: PathBuf,
    /// The GUID.
    pub token: String,
    /// `fmuResourceLocation`, a `file:` URI.
    pub resources: String,
    /// (value reference, value) set before initialization.
    pub start_values: Vec<(u32, f64)>,
}

/// One call of a [`PlainRun`]'s exchange.
#[derive(Debug, Clone, PartialEq)]
pub enum PlainCall {
    /// `fmi2GetReal` into the array from `at`: of the first `every` of `vrs` at every point,
    /// of all of them at a recorded point; no call when that is none.
    Get {
        /// Index in [`PlainRun::instances`].
        instance: usize,
        /// First position in the array.
        at: usize,
        /// Value references: those read at every point, then those read for the record.
        vrs: Vec<u32>,
        /// How many of `vrs` are read at every point.
        every: usize,
    },
    /// The copies (from, to) within the array, then `fmi2SetReal` of `vrs` from `at`.
    Set {
        /// Index in [`PlainRun::instances`].
        instance: usize,
        /// First position in the array.
        at: usize,
        /// Value references.
        vrs: Vec<u32>,
        /// Positions (from, to) copied before the set.
        copies: Vec<(usize, usize)>,
    },
}

/// Where [`System::build`] finds the FMU of a component path.
pub trait FmuSource<'f> {
    /// The loaded FMU for `path`.
    fn fmu(&self, path: &Path) -> Result<&'f Fmu, Error>;
}

impl<'f> FmuSource<'f> for &'f [(PathBuf, Fmu)] {
    fn fmu(&self, path: &Path) -> Result<&'f Fmu, Error> {
        self.iter()
            .find(|(p, _)| p == path)
            .map(|(_, f)| f)
            .ok_or_else(|| Error::fmu(path, FmuProblem::NotFound))
    }
}

/// Loads each distinct FMU of a scenario once, in component order.
pub fn load_fmus(scenario: &Scenario) -> Result<Vec<(PathBuf, Fmu)>, Error> {
    let mut fmus: Vec<(PathBuf, Fmu)> = Vec::new();
    for c in &scenario.components {
        if !fmus.iter().any(|(p, _)| *p == c.fmu) {
            fmus.push((c.fmu.clone(), Fmu::load(&c.fmu)?));
        }
    }
    Ok(fmus)
}

impl<'f> System<'f> {
    /// Checks a scenario against its FMUs (names, types, causalities, times) and prepares all
    /// buffers. `origin` names the scenario in errors.
    pub fn build(
        scenario: &Scenario,
        origin: &Path,
        fmus: impl FmuSource<'f>,
    ) -> Result<System<'f>, Error> {
        let bad = |problem| Error::scenario(origin, problem);
        let (start, stop, step) = (scenario.start, scenario.stop, scenario.step);
        let steps = whole_steps(start, stop, step).map_err(bad)?;
        if scenario.record_every == 0 {
            return Err(bad(ScenarioProblem::ZeroRecordEvery));
        }
        let mut comps = Vec::with_capacity(scenario.components.len());
        for c in &scenario.components {
            let comp = component(c, &comps, &fmus, origin)?;
            comps.push(comp);
        }
        connect(&mut comps, scenario, origin)?;
        let metrics = metric_plans(&mut comps, scenario, origin)?;
        let (labels, probes) = probes(&mut comps, scenario, origin)?;
        let plan = plan(&comps).map_err(bad)?;
        let layout = Layout::of(&comps);
        let program = Program::compile(&comps, &plan, &layout);
        let probes = probes.iter().map(|s| layout.flat(&comps, s)).collect();
        let metrics = metrics
            .into_iter()
            .map(|m| MetricPlan {
                reference: layout.flat(&comps, &m.reference),
                signal: layout.flat(&comps, &m.signal),
                name: m.name,
                first_step: m.first_step,
            })
            .collect();
        Ok(System {
            origin: origin.to_owned(),
            comps,
            plan,
            start,
            stop,
            step,
            steps,
            record_every: scenario.record_every,
            labels,
            probes,
            metrics,
            program,
            store: layout.len,
        })
    }

    /// Column names of a recorded row (without the leading `time`).
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Number of communication steps of a run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The get, set and step calls [`System::run`] makes at a communication step that is not
    /// recorded, read off the system's structure: per component, one `get` per variable type it
    /// is read in, one `set` per type of its inputs, one `doStep`. Calls a component makes on
    /// its own (the Event Mode calls of an FMI 3.0 controller, a Model Exchange integrator's)
    /// are not counted.
    pub fn calls_per_step(&self) -> u64 {
        let groups = |b: &Buffers| {
            [&b.real_vr, &b.int_vr, &b.bool_vr]
                .into_iter()
                .filter(|v| !v.is_empty())
                .count() as u64
        };
        self.comps
            .iter()
            .map(|c| c.reads.iter().chain(&c.inputs).map(groups).sum::<u64>() + 1)
            .sum()
    }

    /// Number of rows a complete run records.
    pub fn recorded_rows(&self) -> u64 {
        self.steps / self.record_every
            + 1
            + u64::from(!self.steps.is_multiple_of(self.record_every))
    }

    /// The run as the plain FMI 2.0 calls it makes, for a master outside this library to make
    /// the same ones (the benchmark's loop in C, which shows what the FMUs cost when the master
    /// costs next to nothing). `None` unless every component is an FMI 2.0 co-simulation
    /// instance whose start values and exchanged values are all Reals.
    pub fn plain_fmi2(&self) -> Option<PlainRun> {
        let mut instances = Vec::with_capacity(self.comps.len());
        for c in &self.comps {
            if c.interface != Interface::CoSimulation {
                return None;
            }
            let (library, resources) = c.fmu.fmi2_library()?;
            let start_values = c
                .params
                .iter()
                .map(|(_, p)| match p {
                    Param::Real(vr, x) => Some((*vr, *x)),
                    _ => None,
                })
                .collect::<Option<Vec<_>>>()?;
            instances.push(PlainInstance {
                name: c.name.clone(),
                library,
                token: c.fmu.instantiation_token().to_owned(),
                resources,
                start_values,
            });
        }
        let p = &self.program;
        let calls = p
            .ops
            .iter()
            .map(|op| match *op {
                Op::Get {
                    comp,
                    wire: Wire::Real,
                    vrs,
                    every,
                    all,
                    at,
                } => Some(PlainCall::Get {
                    instance: comp,
                    at,
                    vrs: p.vrs[vrs..vrs + all].to_vec(),
                    every,
                }),
                Op::Set {
                    comp,
                    wire: Wire::Real,
                    vrs,
                    n,
                    at,
                    copies,
                } => Some(PlainCall::Set {
                    instance: comp,
                    at,
                    vrs: p.vrs[vrs..vrs + n].to_vec(),
                    copies: p.copies[copies.0..copies.1].to_vec(),
                }),
                _ => None,
            })
            .collect::<Option<Vec<_>>>()?;
        Some(PlainRun {
            start: self.start,
            stop: self.stop,
            step: self.step,
            steps: self.steps,
            record_every: self.record_every,
            instances,
            slots: self.store[Wire::Real.index()],
            calls,
        })
    }

    /// Component instance names in the order the exchange first reads or sets them.
    pub fn exchange_order(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::with_capacity(self.comps.len());
        for &(ci, _) in &self.plan {
            let name = self.comps[ci].name.as_str();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        names
    }

    /// The exchange at a communication point, one action per entry: `plant: read y, v`,
    /// `plant: set p_cmd`, `plant: read p`, with what is read only for the record in brackets.
    pub fn exchange_plan(&self) -> Vec<String> {
        let names = |comp: &Comp, b: &Buffers| -> Vec<String> {
            let vrs = b.real_vr.iter().chain(&b.int_vr).chain(&b.bool_vr);
            vrs.filter_map(|&vr| {
                comp.fmu
                    .variables()
                    .iter()
                    .find(|v| v.vr == vr && Wire::of(v.kind).is_some())
                    .map(|v| v.name.clone())
            })
            .collect()
        };
        self.plan
            .iter()
            .map(|&(ci, action)| {
                let comp = &self.comps[ci];
                let (verb, every, recorded) = match action {
                    Action::ReadBefore => (
                        "read",
                        names(comp, &comp.reads[BEFORE]),
                        names(comp, &comp.recorded[BEFORE]),
                    ),
                    Action::SetEarly => ("set", names(comp, &comp.inputs[EARLY]), Vec::new()),
                    Action::SetLate => ("set", names(comp, &comp.inputs[LATE]), Vec::new()),
                    Action::ReadAfter => (
                        "read",
                        names(comp, &comp.reads[AFTER]),
                        names(comp, &comp.recorded[AFTER]),
                    ),
                };
                let mut what = every.join(", ");
                if !recorded.is_empty() {
                    if !what.is_empty() {
                        what.push(' ');
                    }
                    what.push_str(&format!("[{}]", recorded.join(", ")));
                }
                format!("{}: {verb} {what}", comp.name)
            })
            .collect()
    }

    /// First communication step `n` (of `t_n = start + n h`) that the metric at `index`
    /// (scenario order) counts.
    pub fn metric_first_step(&self, index: usize) -> Option<u64> {
        self.metrics.get(index).map(|m| m.first_step)
    }

    /// The scenario this system was built from.
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// Runs the system from `start` to `stop`, sending every recorded row to `recorder`.
    /// On an FMU error the run stops; rows recorded until then have been delivered.
    pub fn run(&self, recorder: &mut dyn Recorder) -> Result<RunSummary, Error> {
        self.run_reusing(&mut Instances::default(), recorder)
    }

    /// Runs as [`System::run`] with FMU instances kept in `kept` between runs, so that a
    /// worker running many samples instantiates once: a later run of a system with the same
    /// components (names and FMUs, parameters may differ) resets them with `fmi2Reset` and
    /// initializes them again. A failed run frees them; the next run instantiates afresh.
    pub fn run_reusing(
        &self,
        kept: &mut Instances<'f>,
        recorder: &mut dyn Recorder,
    ) -> Result<RunSummary, Error> {
        let began = Instant::now();
        logging::clear_messages();
        let mut live = self.prepare(kept)?;
        let mut store = Store::new(self.store);
        recorder
            .begin(&self.labels)
            .map_err(|e| Error::io(recorder.path(), e))?;
        let mut row = vec![0.0; self.labels.len()];
        let mut acc: Vec<(f64, f64, u64)> = vec![(0.0, 0.0, 0); self.metrics.len()];
        // Points left before the next recorded one: every `record_every`-th from the first,
        // counted down rather than divided at every point.
        let mut until_row = 0;
        for n in 0..=self.steps {
            let t = self.start + n as f64 * self.step;
            let recorded_step = until_row == 0 || n == self.steps;
            until_row = if until_row == 0 {
                self.record_every - 1
            } else {
                until_row - 1
            };
            self.exchange(&mut live, &mut store, t, recorded_step)?;
            if recorded_step {
                for (value, &probe) in row.iter_mut().zip(&self.probes) {
                    *value = store.value(probe);
                }
                recorder
                    .row(t, &row)
                    .map_err(|e| Error::io(recorder.path(), e))?;
            }
            for (plan, (max, sum_sq, count)) in self.metrics.iter().zip(acc.iter_mut()) {
                if n >= plan.first_step {
                    let e = store.value(plan.reference) - store.value(plan.signal);
                    *max = max.max(e.abs());
                    *sum_sq += e * e;
                    *count += 1;
                }
            }
            if n == self.steps {
                break;
            }
            for (live, comp) in live.iter_mut().zip(&self.comps) {
                check(live.instance.step(t, self.step), &comp.name, t)?;
            }
        }
        recorder.end().map_err(|e| Error::io(recorder.path(), e))?;
        let t_end = self.start + self.steps as f64 * self.step;
        for (live, comp) in live.iter_mut().zip(&self.comps) {
            check(live.instance.terminate(), &comp.name, t_end)?;
        }
        let model_exchange = live
            .iter()
            .filter_map(|l| Some((l.instance.name().to_owned(), l.instance.counts()?)))
            .collect();
        kept.live = live;
        kept.fmus.clear();
        kept.fmus.extend(self.comps.iter().map(|c| c.fmu));
        let metrics = self
            .metrics
            .iter()
            .zip(acc)
            .map(|(plan, (max, sum_sq, count))| MetricResult {
                name: plan.name.clone(),
                max,
                rms: if count > 0 {
                    (sum_sq / count as f64).sqrt()
                } else {
                    f64::NAN
                },
                samples: count,
            })
            .collect();
        Ok(RunSummary {
            steps: self.steps,
            metrics,
            elapsed: began.elapsed(),
            model_exchange,
        })
    }

    /// Instances ready for a run, initialized: those in `kept` after a reset when they
    /// belong to the same components, else new ones.
    fn prepare(&self, kept: &mut Instances<'f>) -> Result<Vec<Live>, Error> {
        let fits = kept.fmus.len() == self.comps.len()
            && kept.live.len() == self.comps.len()
            && self
                .comps
                .iter()
                .zip(&kept.fmus)
                .zip(&kept.live)
                .all(|((c, f), l)| {
                    std::ptr::eq(c.fmu, *f)
                        && l.instance.name() == c.name
                        && l.instance.counts().is_some()
                            == (c.interface == Interface::ModelExchange)
                });
        let reused = std::mem::take(&mut kept.live);
        kept.fmus.clear();
        let mut instances = Vec::with_capacity(self.comps.len());
        if fits {
            for (mut live, comp) in reused.into_iter().zip(&self.comps) {
                check(live.instance.reset(), &comp.name, self.start)?;
                instances.push(live.instance);
            }
        } else {
            drop(reused);
            for comp in &self.comps {
                instances.push(match comp.tolerances {
                    Some(tolerances) if comp.interface == Interface::ModelExchange => Unit::Other(
                        crate::me::instantiate(comp.fmu, &comp.name, comp.logging, tolerances)?,
                    ),
                    _ => comp
                        .fmu
                        .instantiate(&comp.name, comp.logging, comp.event_mode())?,
                });
            }
        }
        self.initialize(instances)
    }

    /// Sets every component's start values and initializes it.
    fn initialize(&self, instances: Vec<Unit>) -> Result<Vec<Live>, Error> {
        let mut live = Vec::with_capacity(self.comps.len());
        for (mut instance, comp) in instances.into_iter().zip(&self.comps) {
            for (name, param) in &comp.params {
                let status = match param {
                    Param::Real(vr, x) => instance.set_real(&[*vr], &[*x]),
                    Param::Integer(vr, i) => instance.set_integer(&[*vr], &[*i]),
                    Param::Boolean(vr, b) => instance.set_boolean(&[*vr], &[*b]),
                    Param::String(vr, s) => instance.set_string(&[*vr], std::slice::from_ref(s)),
                };
                check(status, &comp.name, self.start).map_err(|e| match e {
                    Error::Simulation {
                        instance,
                        call,
                        status,
                        time,
                        message,
                    } => Error::Simulation {
                        instance,
                        call,
                        status,
                        time,
                        message: format!("parameter {name}: {message}"),
                    },
                    other => other,
                })?;
            }
            check(
                instance.enter_initialization(None, self.start, Some(self.stop)),
                &comp.name,
                self.start,
            )?;
            live.push(Live { instance });
        }
        for (live, comp) in live.iter_mut().zip(&self.comps) {
            check(live.instance.exit_initialization(), &comp.name, self.start)?;
        }
        Ok(live)
    }

    /// Step 1 of the master algorithm at communication point `t`, with the values in `store`;
    /// `recorded`: this point is recorded.
    #[inline]
    fn exchange(
        &self,
        live: &mut [Live],
        store: &mut Store,
        t: f64,
        recorded: bool,
    ) -> Result<(), Error> {
        let p = &self.program;
        for op in &p.ops {
            match *op {
                Op::Get {
                    comp,
                    wire,
                    vrs,
                    every,
                    all,
                    at,
                } => {
                    let n = if recorded { all } else { every };
                    if n == 0 {
                        continue;
                    }
                    let vrs = &p.vrs[vrs..vrs + n];
                    let instance = &mut live[comp].instance;
                    let called = match wire {
                        Wire::Real => instance.get_real(vrs, &mut store.real[at..at + n]),
                        Wire::Integer => instance.get_integer(vrs, &mut store.int[at..at + n]),
                        Wire::Boolean => instance.get_boolean(vrs, &mut store.boolean[at..at + n]),
                    };
                    check(called, &self.comps[comp].name, t)?;
                }
                Op::Set {
                    comp,
                    wire,
                    vrs,
                    n,
                    at,
                    copies,
                } => {
                    let copies = &p.copies[copies.0..copies.1];
                    let vrs = &p.vrs[vrs..vrs + n];
                    let instance = &mut live[comp].instance;
                    // Connections join variables of one type: a copy stays in one array.
                    let called = match wire {
                        Wire::Real => {
                            copy(&mut store.real, copies);
                            instance.set_real(vrs, &store.real[at..at + n])
                        }
                        Wire::Integer => {
                            copy(&mut store.int, copies);
                            instance.set_integer(vrs, &store.int[at..at + n])
                        }
                        Wire::Boolean => {
                            copy(&mut store.boolean, copies);
                            instance.set_boolean(vrs, &store.boolean[at..at + n])
                        }
                    };
                    check(called, &self.comps[comp].name, t)?;
                }
                Op::Begin { comp, always } => {
                    if always || recorded {
                        let called = live[comp].instance.begin_exchange(t);
                        check(called, &self.comps[comp].name, t)?;
                    }
                }
                Op::End { comp, always } => {
                    if always || recorded {
                        let called = live[comp].instance.end_exchange(t);
                        check(called, &self.comps[comp].name, t)?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Copies `values[from]` to `values[to]` for each pair.
#[inline]
fn copy<T: Copy>(values: &mut [T], pairs: &[(usize, usize)]) {
    for &(from, to) in pairs {
        values[to] = values[from];
    }
}

/// FMU instances kept between runs by [`System::run_reusing`], with the FMUs they came from.
#[derive(Debug, Default)]
pub struct Instances<'f> {
    live: Vec<Live>,
    fmus: Vec<&'f Fmu>,
}

impl Instances<'_> {
    /// Number of instances kept (0 before the first run and after a failed one).
    pub fn len(&self) -> usize {
        self.live.len()
    }

    /// Whether no instance is kept.
    pub fn is_empty(&self) -> bool {
        self.live.is_empty()
    }
}

/// The run-time state of one component.
#[derive(Debug)]
struct Live {
    instance: Unit,
}

/// Turns the result of a component call into the run's; OK and Warning continue, anything else
/// stops the run with what the FMU logged. Inlined, with the failure out of line: it follows
/// every FMI call of a step.
#[inline]
fn check(called: Called, instance: &str, time: f64) -> Result<(), Error> {
    match called {
        Ok(()) => Ok(()),
        Err(failed) => Err(failure(failed, instance, time)),
    }
}

#[cold]
#[inline(never)]
fn failure(failed: crate::component::Failed, instance: &str, time: f64) -> Error {
    let message = logging::take_last_message(instance)
        .map(|m| crate::loader::one_line(&m))
        .unwrap_or_else(|| "the FMU logged no message (try --log debug)".to_owned());
    Error::Simulation {
        instance: instance.to_owned(),
        call: failed.call,
        status: failed.status.to_owned(),
        time,
        message,
    }
}

/// The group and slot of a connected input.
fn input_position(comp: &Comp, wire: Wire, vr: u32) -> Option<(usize, usize)> {
    [EARLY, LATE]
        .into_iter()
        .find_map(|g| position(&comp.inputs[g], wire, vr).map(|i| (g, i)))
}

fn position(b: &Buffers, wire: Wire, vr: u32) -> Option<usize> {
    match wire {
        Wire::Real => b.real_vr.iter().position(|&v| v == vr),
        Wire::Integer => b.int_vr.iter().position(|&v| v == vr),
        Wire::Boolean => b.bool_vr.iter().position(|&v| v == vr),
    }
}

/// The exchange at a communication point: every component's actions in an order where each
/// input is set after the read it comes from, a component's [`AFTER`] reads after its
/// [`EARLY`] inputs and its [`LATE`] inputs after all its reads. Among the actions that may go
/// next, reads before the inputs come first, then the earliest component in scenario order.
/// Actions with nothing to do are left out. A cycle is an algebraic loop: refused, naming the
/// components whose inputs it leaves unset.
fn plan(comps: &[Comp]) -> Result<Vec<(usize, Action)>, ScenarioProblem> {
    let n = comps.len();
    // Candidates in priority order: every ReadBefore, then per component the other three.
    let mut nodes: Vec<(usize, Action)> = (0..n).map(|c| (c, Action::ReadBefore)).collect();
    for c in 0..n {
        nodes.extend([Action::SetEarly, Action::ReadAfter, Action::SetLate].map(|a| (c, a)));
    }
    let index = |node: (usize, Action)| {
        nodes
            .iter()
            .position(|&m| m == node)
            .expect("every node is listed")
    };
    let mut done = vec![false; nodes.len()];
    let fed_from_reads = |done: &[bool], c: usize, group: usize| {
        comps[c].input_src[group].iter().all(|src| {
            let read = if src.phase == AFTER {
                Action::ReadAfter
            } else {
                Action::ReadBefore
            };
            done[index((src.comp, read))]
        })
    };
    let mut order = Vec::with_capacity(nodes.len());
    while order.len() < nodes.len() {
        let ready = (0..nodes.len()).find(|&k| {
            !done[k]
                && match nodes[k] {
                    (_, Action::ReadBefore) => true,
                    (c, Action::SetEarly) => {
                        done[index((c, Action::ReadBefore))] && fed_from_reads(&done, c, EARLY)
                    }
                    (c, Action::ReadAfter) => done[index((c, Action::SetEarly))],
                    (c, Action::SetLate) => {
                        done[index((c, Action::ReadAfter))] && fed_from_reads(&done, c, LATE)
                    }
                }
        });
        match ready {
            Some(k) => {
                done[k] = true;
                order.push(nodes[k]);
            }
            None => {
                let cycle: Vec<&str> = (0..n)
                    .filter(|&c| !done[index((c, Action::SetLate))])
                    .map(|c| comps[c].name.as_str())
                    .collect();
                return Err(ScenarioProblem::AlgebraicLoop(cycle.join(", ")));
            }
        }
    }
    order.retain(|&(c, action)| {
        let comp = &comps[c];
        match action {
            Action::ReadBefore => {
                !(comp.reads[BEFORE].is_empty() && comp.recorded[BEFORE].is_empty())
            }
            Action::ReadAfter => !(comp.reads[AFTER].is_empty() && comp.recorded[AFTER].is_empty()),
            Action::SetEarly | Action::SetLate => {
                action.inputs().is_some_and(|g| !comp.inputs[g].is_empty())
            }
        }
    });
    Ok(order)
}

/// The number of communication steps from `start` to `stop`, which must be a whole number of
/// positive finite steps `step`.
fn whole_steps(start: f64, stop: f64, step: f64) -> Result<u64, ScenarioProblem> {
    if !(step.is_finite() && step > 0.0) {
        return Err(ScenarioProblem::NonPositiveStep(step));
    }
    if !(start.is_finite() && stop.is_finite() && stop > start) {
        return Err(ScenarioProblem::BadInterval { start, stop });
    }
    let span = stop - start;
    let whole = (span / step).round();
    // Written so that NaN (an infinite step count) fails too; beyond 2^53 steps t = start + n h
    // is no longer exact, and such a run would not end anyway.
    if !((span / step - whole).abs() <= WHOLE_STEP_TOLERANCE && (1.0..=MAX_STEPS).contains(&whole))
    {
        return Err(ScenarioProblem::NotWholeSteps { span, step });
    }
    Ok(whole as u64)
}

/// The component `c` of a scenario checked against its FMU and the components before it.
fn component<'f>(
    c: &crate::scenario::Component,
    comps: &[Comp<'f>],
    fmus: &impl FmuSource<'f>,
    origin: &Path,
) -> Result<Comp<'f>, Error> {
    let bad = |problem| Error::scenario(origin, problem);
    let valid = !c.name.is_empty()
        && c.name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        && !comps.iter().any(|k: &Comp| k.name == c.name);
    if !valid {
        return Err(bad(ScenarioProblem::BadComponentName(c.name.clone())));
    }
    let fmu = fmus.fmu(&c.fmu)?;
    let (interface, tolerances) = interface(c, fmu).map_err(|reason| {
        bad(ScenarioProblem::Interface {
            component: c.name.clone(),
            reason,
        })
    })?;
    let once = match interface {
        Interface::CoSimulation => fmu.once_per_process(),
        Interface::ModelExchange => fmu.once_per_process_me(),
    };
    if once && comps.iter().any(|k: &Comp| std::ptr::eq(k.fmu, fmu)) {
        return Err(bad(ScenarioProblem::OncePerProcess(fmu.file_name())));
    }
    let mut params = Vec::with_capacity(c.parameters.len());
    for (name, value) in &c.parameters {
        params.push((name.clone(), parameter(c, fmu, name, value, origin)?));
    }
    Ok(Comp {
        name: c.name.clone(),
        fmu,
        logging: c.logging,
        interface,
        fed: Vec::new(),
        tolerances,
        params,
        inputs: Default::default(),
        input_src: Default::default(),
        reads: Default::default(),
        recorded: Default::default(),
    })
}

/// The interface component `c` uses, and its integration settings for Model Exchange; or why
/// the scenario's choice does not fit the FMU.
fn interface(
    c: &crate::scenario::Component,
    fmu: &Fmu,
) -> Result<(Interface, Option<Tolerances>), String> {
    let interface = c.interface.unwrap_or_else(|| fmu.default_interface());
    if !fmu.has_interface(interface) {
        return Err(format!(
            "{} has no {} interface",
            fmu.file_name(),
            crate::error::interface_name(interface)
        ));
    }
    if interface == Interface::CoSimulation {
        let given = [("rtol", c.rtol), ("atol", c.atol), ("max_step", c.max_step)];
        if let Some((key, _)) = given.iter().find(|(_, v)| v.is_some()) {
            return Err(format!(
                "{key} applies to Model Exchange only (interface = \"me\")"
            ));
        }
        return Ok((interface, None));
    }
    let rtol = c
        .rtol
        .or_else(|| fmu.default_tolerance())
        .unwrap_or(crate::me::DEFAULT_RTOL);
    let tolerances = Tolerances {
        rtol,
        atol: c.atol.unwrap_or(rtol),
        max_step: c.max_step,
    };
    match tolerances.problem() {
        Some(problem) => Err(problem),
        None => Ok((interface, Some(tolerances))),
    }
}

/// The start value `value` of variable `name` of component `c`, checked against its FMU.
fn parameter(
    c: &crate::scenario::Component,
    fmu: &Fmu,
    name: &String,
    value: &Value,
    origin: &Path,
) -> Result<Param, Error> {
    let bad = |problem| Error::scenario(origin, problem);
    let reference = format!("{}.{}", c.name, name);
    let var = fmu.variable(name).ok_or_else(|| {
        bad(ScenarioProblem::UnknownVariable {
            reference: reference.clone(),
            fmu: fmu.file_name(),
            variable: name.clone(),
        })
    })?;
    let param_error = |reason: String| {
        bad(ScenarioProblem::BadParameter {
            reference: reference.clone(),
            reason,
        })
    };
    if !matches!(var.causality, Causality::Parameter | Causality::Input) {
        return Err(param_error(format!(
            "has causality {}, only parameters and inputs can be set",
            var.causality
        )));
    }
    let param = match (var.kind, value) {
        (VarType::Real, Value::Float(x)) => Param::Real(var.vr, *x),
        // An integer literal is exact as f64 below 2^53, which covers any literal
        // meant as a physical value.
        (VarType::Real, Value::Integer(i)) => Param::Real(var.vr, *i as f64),
        (VarType::Integer | VarType::Enumeration, Value::Integer(i)) => {
            let i = i32::try_from(*i)
                .map_err(|_| param_error(format!("{i} does not fit an fmi2Integer")))?;
            Param::Integer(var.vr, i)
        }
        (VarType::Boolean, Value::Bool(b)) => Param::Boolean(var.vr, *b),
        (VarType::String, Value::String(s)) => Param::String(
            var.vr,
            CString::new(s.as_str()).map_err(|_| param_error("the string contains NUL".into()))?,
        ),
        (kind, value) => {
            return Err(param_error(format!(
                "a {} variable cannot take the value {value:?}",
                kind.name()
            )));
        }
    };
    Ok(param)
}

/// Resolves `instance.variable` to (component index, variable, wire).
fn resolve<'f>(
    comps: &[Comp<'f>],
    reference: &str,
    origin: &Path,
) -> Result<(usize, &'f Variable, Wire), Error> {
    let bad = |problem| Error::scenario(origin, problem);
    let (cname, vname) = split_reference(reference)
        .ok_or_else(|| bad(ScenarioProblem::BadReference(reference.to_owned())))?;
    let ci = comps.iter().position(|c| c.name == cname).ok_or_else(|| {
        bad(ScenarioProblem::UnknownComponent {
            reference: reference.to_owned(),
            component: cname.to_owned(),
        })
    })?;
    let var = comps[ci].fmu.variable(vname).ok_or_else(|| {
        bad(ScenarioProblem::UnknownVariable {
            reference: reference.to_owned(),
            fmu: comps[ci].fmu.file_name(),
            variable: vname.to_owned(),
        })
    })?;
    let wire = Wire::of(var.kind).ok_or_else(|| {
        bad(ScenarioProblem::UnsupportedType {
            reference: reference.to_owned(),
            kind: var.kind.name(),
        })
    })?;
    Ok::<_, Error>((ci, var, wire))
}

/// Wires the connections of `scenario`: which inputs are fed, and the read each comes from.
fn connect(comps: &mut [Comp], scenario: &Scenario, origin: &Path) -> Result<(), Error> {
    let bad = |problem| Error::scenario(origin, problem);
    let mut wires = Vec::with_capacity(scenario.connections.len());
    for conn in &scenario.connections {
        let (si, svar, swire) = resolve(comps, &conn.from, origin)?;
        let (di, dvar, dwire) = resolve(comps, &conn.to, origin)?;
        let causality_error = |reference: &str, causality: &Causality, expected| {
            bad(ScenarioProblem::Causality {
                from: conn.from.clone(),
                to: conn.to.clone(),
                reference: reference.to_owned(),
                causality: causality.to_string(),
                expected,
            })
        };
        if svar.causality != Causality::Output {
            return Err(causality_error(&conn.from, &svar.causality, "output"));
        }
        if dvar.causality != Causality::Input {
            return Err(causality_error(&conn.to, &dvar.causality, "input"));
        }
        if svar.kind != dvar.kind {
            return Err(bad(ScenarioProblem::TypeMismatch {
                from: conn.from.clone(),
                from_type: svar.kind.name(),
                to: conn.to.clone(),
                to_type: dvar.kind.name(),
            }));
        }
        if comps[di].fed.contains(&dvar.vr) {
            return Err(bad(ScenarioProblem::InputConnectedTwice(conn.to.clone())));
        }
        comps[di].fed.push(dvar.vr);
        wires.push((si, svar, swire, di, dvar, dwire));
    }
    // The groups of the sources follow from every connected input, so they come second.
    for (si, svar, swire, di, dvar, dwire) in wires {
        let phase = comps[si].phase_of(svar);
        if phase == AFTER && !comps[si].can_read_after_set() {
            return Err(Error::fmu(
                comps[si].fmu.path(),
                FmuProblem::FeedthroughWithoutEventMode,
            ));
        }
        let index = comps[si].reads[phase].slot(swire, svar.vr);
        let src = Slot {
            comp: si,
            source: Source::Reads,
            phase,
            wire: swire,
            index,
        };
        let dst = &mut comps[di];
        let group = if dst.fmu.feeds_through(dvar.vr) {
            EARLY
        } else {
            LATE
        };
        dst.inputs[group].slot(dwire, dvar.vr);
        let sources = &mut dst.input_src[group];
        match dwire {
            Wire::Real => sources.real.push(src),
            Wire::Integer => sources.int.push(src),
            Wire::Boolean => sources.boolean.push(src),
        }
    }
    Ok(())
}

/// The metrics of `scenario`, their signals read at every step.
fn metric_plans(
    comps: &mut [Comp],
    scenario: &Scenario,
    origin: &Path,
) -> Result<Vec<MetricPlan<Slot>>, Error> {
    let bad = |problem| Error::scenario(origin, problem);
    let (start, stop, step) = (scenario.start, scenario.stop, scenario.step);
    let mut metrics = Vec::with_capacity(scenario.metrics.len());
    for m in &scenario.metrics {
        let from = m.from.unwrap_or(start);
        if !(from.is_finite() && from >= start - step * WHOLE_STEP_TOLERANCE && from <= stop) {
            return Err(bad(ScenarioProblem::MetricFrom {
                name: m.name.clone(),
                from,
            }));
        }
        let mut every_step_slot = |reference: &str| {
            let (ci, var, wire) = resolve(comps, reference, origin)?;
            if var.causality == Causality::Input
                && let Some((group, index)) = input_position(&comps[ci], wire, var.vr)
            {
                return Ok(Slot {
                    comp: ci,
                    source: Source::Inputs,
                    phase: group,
                    wire,
                    index,
                });
            }
            let phase = comps[ci].record_phase_of(var);
            let index = comps[ci].reads[phase].slot(wire, var.vr);
            Ok::<_, Error>(Slot {
                comp: ci,
                source: Source::Reads,
                phase,
                wire,
                index,
            })
        };
        let reference = every_step_slot(&m.reference)?;
        let signal = every_step_slot(&m.signal)?;
        metrics.push(MetricPlan {
            name: m.name.clone(),
            reference,
            signal,
            first_step: ((from - start) / step - WHOLE_STEP_TOLERANCE)
                .ceil()
                .max(0.0) as u64,
        });
    }
    Ok(metrics)
}

/// The recorded columns of `scenario` (default: every output) and where each value comes from.
fn probes(
    comps: &mut [Comp],
    scenario: &Scenario,
    origin: &Path,
) -> Result<(Vec<String>, Vec<Slot>), Error> {
    let labels: Vec<String> = if scenario.record.is_empty() {
        comps
            .iter()
            .flat_map(|c| {
                c.fmu
                    .variables()
                    .iter()
                    .filter(|v| v.causality == Causality::Output && Wire::of(v.kind).is_some())
                    .map(move |v| format!("{}.{}", c.name, v.name))
            })
            .collect()
    } else {
        scenario.record.clone()
    };
    let mut probes = Vec::with_capacity(labels.len());
    for label in &labels {
        let (ci, var, wire) = resolve(comps, label, origin)?;
        // A connected input shows the value set, held over the coming step; a value read every
        // step anyway is recorded from that read; anything else is read at recorded points.
        let comp = &mut comps[ci];
        let set = if var.causality == Causality::Input {
            input_position(comp, wire, var.vr).map(|(g, i)| (Source::Inputs, g, i))
        } else {
            [BEFORE, AFTER].into_iter().find_map(|phase| {
                position(&comp.reads[phase], wire, var.vr).map(|i| (Source::Reads, phase, i))
            })
        };
        let (source, phase, index) = set.unwrap_or_else(|| {
            let phase = comp.record_phase_of(var);
            (
                Source::Recorded,
                phase,
                comp.recorded[phase].slot(wire, var.vr),
            )
        });
        let slot = Slot {
            comp: ci,
            source,
            phase,
            wire,
            index,
        };
        probes.push(slot);
    }
    Ok((labels, probes))
}
