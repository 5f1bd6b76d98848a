//! Model Exchange FMUs driven as co-simulation components: the importer integrates the FMU's
//! continuous states between communication points, and the rest of a scenario sees inputs set,
//! `step(t, h)` and outputs got, exactly as for a co-simulation FMU.
//!
//! # The integrator
//!
//! The states are integrated by the Dormand-Prince 5(4) method (`DOPRI5`) of the
//! `differential-equations` crate, driven one step at a time through its
//! `OrdinaryNumericalMethod::step` and `Interpolation::interpolate`. It was chosen over
//! `diffsol` and `ode_solvers` because it gives both things an FMI importer needs from outside
//! the solver: a step-by-step API (so `fmi2CompletedIntegratorStep` follows every accepted step
//! and event indicators are checked at its end) and a dense output of the step just taken (so a
//! sign change of an event indicator is located inside the step on the interpolant, without
//! recomputing the step). With default features it pulls in no linear algebra crate. `diffsol`
//! (BDF and SDIRK with root finding) needs the right-hand side as a closure that cannot fail and
//! brings `nalgebra` or `faer`; `ode_solvers` has DOPRI5 but only a whole-interval `integrate`
//! with a stop callback, on `nalgebra` vectors. The plants here are not stiff at the tolerances
//! used, so an explicit method is the right tool. States are fixed-size arrays up to four states
//! (a `Vec` beyond), and the solver is built once per component, so steps and events allocate
//! nothing.
//!
//! # One communication step (FMI 2.0, section 3.2.3)
//!
//! `fmi2SetReal` of an input whose value changed at a communication point is an event: the
//! component enters Event Mode before it sets the value (inputs are held over the step, so a
//! change is a discontinuity). `step(t, h)` then
//! 1. finishes a pending event: `fmi2NewDiscreteStates` until `newDiscreteStatesNeeded` is false,
//!    `fmi2EnterContinuousTimeMode`, re-reads the states if `valuesOfContinuousStatesChanged`
//!    and the nominals if `nominalsOfContinuousStatesChanged`, and takes `nextEventTime`;
//! 2. integrates to `t + h`, or to the next time event if it comes first. After each accepted
//!    step the FMU gets the new time and states, its event indicators are compared with those at
//!    the start of the step (an event is a change between `z > 0` and `z <= 0`), and
//!    `fmi2CompletedIntegratorStep` is called (unless `completedIntegratorStepNotNeeded`). A
//!    sign change is located by bisection on the step's interpolant to [`EVENT_TIME_TOLERANCE`];
//!    the FMU is set to the located time and state, and enters Event Mode there (a state event);
//!    `enterEventMode` from `fmi2CompletedIntegratorStep` is a step event, `nextEventTime`
//!    reached a time event. Each event is handled as in 1 and the integration restarts there.
//!
//! Every communication step restarts the integrator (the input is discontinuous there); the
//! step size of the last accepted step is kept as the first guess of the next one.

use std::cell::{Cell, RefCell};

use crate::component::{Called, Component, Failed};
use crate::error::Error;
use crate::instance::EventInfo;
use crate::loader::{FmiVersion, Fmu};
use differential_equations::interpolate::Interpolation;
use differential_equations::methods::ExplicitRungeKutta;
use differential_equations::ode::{ODE, OrdinaryNumericalMethod};
use differential_equations::status::Status;
use differential_equations::tolerance::Tolerance;
use differential_equations::traits::State;

/// Width \[s\] of the bracket a state event is located to. Far below the communication steps and
/// the solver tolerances used; a located event moves a state by at most the jump of its
/// derivative times this.
pub const EVENT_TIME_TOLERANCE: f64 = 1e-12;
/// Most `fmi2NewDiscreteStates` calls of one event iteration before the run stops: an FMU that
/// keeps asking for more is in an endless event loop.
const MAX_EVENT_ITERATIONS: usize = 1000;
/// Most integrator steps (accepted or rejected) within one communication step.
const MAX_STEPS_PER_INTERVAL: usize = 1_000_000;
/// Default relative tolerance when neither the scenario nor the FMU's default experiment gives
/// one.
pub const DEFAULT_RTOL: f64 = 1e-6;

/// Integration settings of one Model Exchange component (scenario keys `rtol`, `atol`,
/// `max_step`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance of the integrator's error estimate.
    pub rtol: f64,
    /// Absolute tolerance, scaled for each state by its nominal value.
    pub atol: f64,
    /// Largest integrator step \[s\] (`None`: only the communication step bounds it).
    pub max_step: Option<f64>,
}

impl Tolerances {
    /// The problem with these settings, if any: tolerances must be finite and positive, and
    /// `max_step` too.
    pub fn problem(&self) -> Option<String> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.rtol) {
            return Some(format!(
                "rtol must be positive and finite, got {}",
                self.rtol
            ));
        }
        if !positive(self.atol) {
            return Some(format!(
                "atol must be positive and finite, got {}",
                self.atol
            ));
        }
        match self.max_step {
            Some(h) if !positive(h) => {
                Some(format!("max_step must be positive and finite, got {h}"))
            }
            _ => None,
        }
    }
}

/// What the integration of one component counted over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// State events: an event indicator changed sign inside an integrator step.
    pub state_events: u64,
    /// Time events: `nextEventTime` reached.
    pub time_events: u64,
    /// Step events: `fmi2CompletedIntegratorStep` asked for Event Mode.
    pub step_events: u64,
    /// Events for an input that changed at a communication point.
    pub input_events: u64,
    /// Input events across which an event indicator changed sign (a switch of the model caused
    /// by the jump of an input).
    pub input_switches: u64,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Right-hand side evaluations (`fmi2GetDerivatives`).
    pub derivatives: u64,
}

/// Where an [`MeComponent`] is in the FMI 2.0 Model Exchange state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Instantiated or Initialization Mode: values are passed through.
    Setup,
    /// Event Mode, waiting for the event iteration (after initialization or an input change).
    Event,
    /// Continuous-Time Mode.
    Continuous,
}

/// The Model Exchange calls the integrator and the event iteration make, implemented by an FMI
/// 2.0 [`crate::instance::Instance`] and an FMI 3.0 [`crate::instance3::Instance3`] made for Model Exchange: [`MeComponent`] is
/// written once for both. The two standards' state machines agree on what is called in which
/// mode here (FMI 2.0 section 3.2.3, FMI 3.0 section 3.2): after `ExitInitializationMode` the
/// FMU is in Event Mode; the event iteration (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`)
/// ends with `EnterContinuousTimeMode`; `EnterEventMode` leaves Continuous-Time Mode. The
/// associated names are the standard's, for the messages of failures the importer finds itself.
pub trait MeCalls: Component {
    /// The event iteration's function (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`).
    const UPDATE_DISCRETE_STATES: &'static str;
    /// `fmi2GetContinuousStates`, `fmi3GetContinuousStates`.
    const GET_CONTINUOUS_STATES: &'static str;
    /// `fmi2GetDerivatives`, `fmi3GetContinuousStateDerivatives`.
    const GET_DERIVATIVES: &'static str;
    /// `fmi2CompletedIntegratorStep`, `fmi3CompletedIntegratorStep`.
    const COMPLETED_INTEGRATOR_STEP: &'static str;
    /// Enters Event Mode from Continuous-Time Mode.
    fn enter_event_mode(&mut self) -> Called;
    /// One call of the event iteration; fills `info`.
    fn update_discrete_states(&mut self, info: &mut EventInfo) -> Called;
    /// Enters Continuous-Time Mode from Event Mode.
    fn enter_continuous_time_mode(&mut self) -> Called;
    /// `CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`: whether the FMU asks
    /// for Event Mode (a step event) and whether it asks to terminate.
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), Failed>;
    /// `SetTime`.
    fn set_time(&mut self, time: f64) -> Called;
    /// `SetContinuousStates` with `x.len()` states.
    fn set_continuous_states(&mut self, x: &[f64]) -> Called;
    /// `GetContinuousStates` into `x`.
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Called;
    /// The state derivatives into `dx`.
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Called;
    /// `GetEventIndicators` into `z`.
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Called;
    /// `GetNominalsOfContinuousStates` into `nominals`.
    fn get_nominals(&mut self, nominals: &mut [f64]) -> Called;
    /// In Initialization Mode: fails when the FMU counts other than `nx` states and `nz` event
    /// indicators (FMI 3.0 tells them by function; FMI 2.0 only in the model description).
    fn check_numbers(&mut self, nx: usize, nz: usize) -> Called {
        let _ = (nx, nz);
        Ok(())
    }
}

/// A Model Exchange component of `fmu` (FMI 2.0 or 3.0) named `name`, integrated with
/// `tolerances`.
pub fn instantiate(
    fmu: &Fmu,
    name: &str,
    logging_on: bool,
    tolerances: Tolerances,
) -> Result<Box<dyn Component>, Error> {
    Ok(match fmu.fmi_version() {
        FmiVersion::Fmi2 => Box::new(MeComponent::new(
            fmu.instantiate_me(name, logging_on)?,
            fmu,
            name,
            tolerances,
        )),
        FmiVersion::Fmi3 => Box::new(MeComponent::new(
            fmu.instantiate_me3(name, logging_on)?,
            fmu,
            name,
            tolerances,
        )),
    })
}

/// A Model Exchange instance with its integrator: a component that steps like co-simulation.
#[derive(Debug)]
pub struct MeComponent<I: MeCalls> {
    instance: I,
    name: String,
    nx: usize,
    completed_step_needed: bool,
    tolerances: Tolerances,
    mode: Mode,
    time: f64,
    x: Vec<f64>,
    nominals: Vec<f64>,
    z: Vec<f64>,
    z_trial: Vec<f64>,
    next_event: Option<f64>,
    held_real: Vec<f64>,
    held_int: Vec<i32>,
    held_bool: Vec<bool>,
    z_before: Vec<f64>,
    last_step: f64,
    counts: Counts,
    solver: Solver,
}

/// Why the integration stopped inside a step.
enum Stop {
    /// Reached the end of the interval.
    End,
    /// A state or step event at the FMU's current time.
    Event,
}

/// The FMU as the solver's right-hand side. The solver calls it through `&self`; the FMU calls
/// need the instance mutably, hence the cells. A failed call or a non-finite derivative is kept
/// in `failure` and the derivative set to NaN, which the solver rejects; the driver checks
/// `failure` after every solver step.
struct Rhs<'a, I> {
    instance: RefCell<&'a mut I>,
    nx: usize,
    failure: RefCell<Option<Failure>>,
    evaluations: Cell<u64>,
}

#[derive(Debug)]
enum Failure {
    Call(Failed),
    NonFinite { index: usize, value: f64, t: f64 },
}

/// A state vector of the solver: a fixed-size array for the small state counts (no heap on
/// the hot path), a `Vec` beyond.
trait Vector: State<f64> + AsRef<[f64]> + AsMut<[f64]> {}
impl<Y: State<f64> + AsRef<[f64]> + AsMut<[f64]>> Vector for Y {}

impl<Y: Vector, I: MeCalls> ODE<f64, Y> for Rhs<'_, I> {
    fn diff(&self, t: f64, y: &Y, dydt: &mut Y) {
        self.evaluations.set(self.evaluations.get() + 1);
        let dydt = dydt.as_mut();
        if self.failure.borrow().is_some() {
            dydt.fill(f64::NAN);
            return;
        }
        if self.nx == 0 {
            // The dummy state of an FMU without states (see `Integrator`).
            dydt.fill(0.0);
            return;
        }
        let mut instance = self.instance.borrow_mut();
        let called = instance
            .set_time(t)
            .and_then(|()| instance.set_continuous_states(y.as_ref()))
            .and_then(|()| instance.get_derivatives(dydt));
        if let Err(failed) = called {
            *self.failure.borrow_mut() = Some(Failure::Call(failed));
            dydt.fill(f64::NAN);
            return;
        }
        if let Some((index, &value)) = dydt.iter().enumerate().find(|(_, d)| !d.is_finite()) {
            *self.failure.borrow_mut() = Some(Failure::NonFinite { index, value, t });
            dydt.fill(f64::NAN);
        }
    }
}

type Dopri5<Y> = ExplicitRungeKutta<
    differential_equations::methods::Ordinary,
    differential_equations::methods::DormandPrince,
    f64,
    Y,
    5,
    7,
    7,
>;

/// The solver and its start vector for one state count. An FMU without states gets one
/// constant dummy state, so that its time events and time-dependent event indicators are
/// stepped like any other.
#[derive(Clone)]
struct Integrator<Y: Vector> {
    solver: Dopri5<Y>,
    y0: Y,
}

impl<Y: Vector> Integrator<Y> {
    fn new(y0: Y, tolerances: &Tolerances) -> Box<Self> {
        let mut solver: Dopri5<Y> = ExplicitRungeKutta::dopri5()
            .rtol(tolerances.rtol)
            .atol(tolerances.atol)
            // The solver counts steps over all restarts; the driver bounds them per interval.
            .max_steps(usize::MAX);
        if let Some(h_max) = tolerances.max_step {
            solver = solver.h_max(h_max);
        }
        Box::new(Integrator { solver, y0 })
    }
}

/// [`Integrator`] for the state count of the FMU.
#[derive(Clone)]
enum Solver {
    S1(Box<Integrator<[f64; 1]>>),
    S2(Box<Integrator<[f64; 2]>>),
    S3(Box<Integrator<[f64; 3]>>),
    S4(Box<Integrator<[f64; 4]>>),
    Any(Box<Integrator<Vec<f64>>>),
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("DOPRI5")
    }
}

/// Evaluates `$body` with `$s` bound to the [`Integrator`] of whatever state count.
macro_rules! with_integrator {
    ($solver:expr, $s:ident => $body:expr) => {
        match $solver {
            Solver::S1($s) => $body,
            Solver::S2($s) => $body,
            Solver::S3($s) => $body,
            Solver::S4($s) => $body,
            Solver::Any($s) => $body,
        }
    };
}

impl Solver {
    fn new(nx: usize, tolerances: &Tolerances) -> Solver {
        match nx {
            0 | 1 => Solver::S1(Integrator::new([0.0; 1], tolerances)),
            2 => Solver::S2(Integrator::new([0.0; 2], tolerances)),
            3 => Solver::S3(Integrator::new([0.0; 3], tolerances)),
            4 => Solver::S4(Integrator::new([0.0; 4], tolerances)),
            _ => Solver::Any(Integrator::new(vec![0.0; nx], tolerances)),
        }
    }

    /// Sets the absolute tolerance of each state to `atol` times its nominal.
    fn set_nominals(&mut self, atol: f64, nominals: &[f64]) {
        let scaled = if nominals.is_empty() {
            vec![atol]
        } else {
            nominals.iter().map(|n| atol * n).collect()
        };
        with_integrator!(self, s => s.solver.atol = Tolerance::Vector(scaled))
    }
}

impl<I: MeCalls> MeComponent<I> {
    /// The component of `instance`, an instance of `fmu` named `name`, to be integrated with
    /// `tolerances`.
    fn new(instance: I, fmu: &Fmu, name: &str, tolerances: Tolerances) -> MeComponent<I> {
        let (nx, nz) = (fmu.number_of_states(), fmu.number_of_event_indicators());
        MeComponent {
            instance,
            name: name.to_owned(),
            nx,
            completed_step_needed: !fmu.completed_integrator_step_not_needed(),
            tolerances,
            mode: Mode::Setup,
            time: 0.0,
            x: vec![0.0; nx],
            nominals: vec![1.0; nx],
            z: vec![0.0; nz],
            z_trial: vec![0.0; nz],
            z_before: vec![0.0; nz],
            next_event: None,
            held_real: Vec::new(),
            held_int: Vec::new(),
            held_bool: Vec::new(),
            last_step: 0.0,
            counts: Counts::default(),
            solver: Solver::new(nx, &tolerances),
        }
    }

    /// Enters Event Mode before inputs are set at a communication point, when the values differ
    /// from those held (compared bit for bit, so that a NaN held twice is no change).
    fn input_change<T: Copy>(
        mode: &mut Mode,
        instance: &mut I,
        held: &mut Vec<T>,
        values: &[T],
        same: impl Fn(&T, &T) -> bool,
    ) -> Called {
        if *mode == Mode::Setup
            || (held.len() == values.len() && held.iter().zip(values).all(|(a, b)| same(a, b)))
        {
            return Ok(());
        }
        if *mode == Mode::Continuous {
            instance.enter_event_mode()?;
            *mode = Mode::Event;
        }
        held.clear();
        held.extend_from_slice(values);
        Ok(())
    }

    /// The event iteration at `t` from Event Mode, then Continuous-Time Mode; `initial` after
    /// initialization, when states and nominals are read whatever the FMU reports.
    fn event_update(&mut self, t: f64, initial: bool) -> Called {
        let mut info = EventInfo::default();
        let mut calls = 0;
        loop {
            self.instance.update_discrete_states(&mut info)?;
            if info.terminate_simulation {
                return Err(self.fail(
                    I::UPDATE_DISCRETE_STATES,
                    "terminateSimulation",
                    format!("the FMU asked to terminate the simulation at t = {t} s"),
                ));
            }
            if !info.new_discrete_states_needed {
                break;
            }
            calls += 1;
            if calls >= MAX_EVENT_ITERATIONS {
                return Err(self.fail(
                    I::UPDATE_DISCRETE_STATES,
                    "newDiscreteStatesNeeded without end",
                    format!(
                        "the event iteration at t = {t} s did not end after {MAX_EVENT_ITERATIONS} calls"
                    ),
                ));
            }
        }
        self.instance.enter_continuous_time_mode()?;
        self.mode = Mode::Continuous;
        if initial || info.values_changed {
            self.instance.get_continuous_states(&mut self.x)?;
            if let Some((i, x)) = self.x.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                let note = format!("state {i} = {x} at t = {t} s");
                return Err(self.fail(I::GET_CONTINUOUS_STATES, "a non-finite state", note));
            }
        }
        if initial || info.nominals_changed {
            self.instance.get_nominals(&mut self.nominals)?;
            for n in &mut self.nominals {
                // FMI 2.0 makes nominals positive; another value is taken as 1.
                if !(n.is_finite() && *n > 0.0) {
                    *n = 1.0;
                }
            }
            self.solver
                .set_nominals(self.tolerances.atol, &self.nominals);
        }
        self.next_event = info.next_event_time;
        self.instance.get_event_indicators(&mut self.z)
    }

    /// Integrates from the component's time to `t_stop`, or to the first state or step event
    /// before it. On return the FMU and the component hold the time and states reached.
    fn integrate(&mut self, t_stop: f64) -> Result<Stop, Failed> {
        let t0 = self.time;
        // A rest of the interval below the resolution of t (a time event a few ulp before the
        // communication point) is no integration step: the time moves, the states do not.
        if t_stop - t0 <= 4.0 * f64::EPSILON * t0.abs().max(1.0) {
            self.time = t_stop;
            self.instance.set_time(t_stop)?;
            if self.nx > 0 {
                self.instance.set_continuous_states(&self.x)?;
            }
            return Ok(Stop::End);
        }
        let nx = self.nx;
        let rhs = Rhs {
            instance: RefCell::new(&mut self.instance),
            nx,
            failure: RefCell::new(None),
            evaluations: Cell::new(0),
        };
        let mut reached = Reached {
            time: t0,
            event: None,
            steps: 0,
            last_step: self.last_step,
        };
        let outcome = with_integrator!(&mut self.solver, s => drive(
            s,
            &rhs,
            t0,
            t_stop,
            &mut self.x,
            &mut self.z,
            &mut self.z_trial,
            self.completed_step_needed,
            &mut reached,
        ));
        self.counts.derivatives += rhs.evaluations.get();
        let failure = rhs.failure.take();
        self.counts.steps += reached.steps;
        self.last_step = reached.last_step;
        self.time = reached.time;
        match failure {
            Some(Failure::Call(failed)) => return Err(failed),
            Some(Failure::NonFinite { index, value, t }) => {
                return Err(self.fail(
                    I::GET_DERIVATIVES,
                    "a non-finite derivative",
                    format!("derivative {index} = {value} at t = {t} s"),
                ));
            }
            None => {}
        }
        match outcome {
            Ok(()) => {}
            Err(DriveError::Fmi(failed)) => return Err(failed),
            Err(DriveError::Solver(note)) => {
                return Err(self.fail("the DOPRI5 integrator", "a failed step", note));
            }
            Err(DriveError::Terminate(t)) => {
                return Err(self.fail(
                    I::COMPLETED_INTEGRATOR_STEP,
                    "terminateSimulation",
                    format!("the FMU asked to terminate the simulation at t = {t} s"),
                ));
            }
        }
        match reached.event {
            Some(EventKind::State) => self.counts.state_events += 1,
            Some(EventKind::Step) => self.counts.step_events += 1,
            None => return Ok(Stop::End),
        }
        self.instance.enter_event_mode()?;
        self.mode = Mode::Event;
        Ok(Stop::Event)
    }

    /// A failure the importer found itself: `note` is kept as the instance's last message, for
    /// the master's report.
    fn fail(&self, call: &'static str, status: &'static str, note: String) -> Failed {
        crate::logging::remember(&self.name, &note);
        Failed { call, status }
    }
}

impl<I: MeCalls> Component for MeComponent<I> {
    fn name(&self) -> &str {
        &self.name
    }

    /// `fmi2SetReal`; at a communication point a changed value is an input event.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Called {
        let same = |a: &f64, b: &f64| a.to_bits() == b.to_bits();
        Self::input_change(
            &mut self.mode,
            &mut self.instance,
            &mut self.held_real,
            values,
            same,
        )?;
        self.instance.set_real(vrs, values)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Called {
        Self::input_change(
            &mut self.mode,
            &mut self.instance,
            &mut self.held_int,
            values,
            i32::eq,
        )?;
        self.instance.set_integer(vrs, values)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Called {
        Self::input_change(
            &mut self.mode,
            &mut self.instance,
            &mut self.held_bool,
            values,
            bool::eq,
        )?;
        self.instance.set_boolean(vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[std::ffi::CString]) -> Called {
        self.instance.set_string(vrs, values)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Called {
        self.instance.get_real(vrs, values)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Called {
        self.instance.get_integer(vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Called {
        self.instance.get_boolean(vrs, values)
    }

    /// `fmi2SetupExperiment` and `fmi2EnterInitializationMode` (FMI 3.0:
    /// `fmi3EnterInitializationMode`, then the FMU's numbers of states and event indicators
    /// checked against the model description's); the start time is the component's time.
    fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Called {
        self.time = start;
        self.instance.enter_initialization(tolerance, start, stop)?;
        self.instance.check_numbers(self.nx, self.z.len())
    }

    /// `fmi2ExitInitializationMode`, then the event iteration the FMU is left in (FMI 2.0: the
    /// FMU is in Event Mode after initialization) and Continuous-Time Mode.
    fn exit_initialization(&mut self) -> Called {
        self.instance.exit_initialization()?;
        self.mode = Mode::Event;
        self.event_update(self.time, true)
    }

    /// Integrates from the communication point `t` to `t + h` (module documentation).
    fn step(&mut self, t: f64, h: f64) -> Called {
        // The master's communication point is the time (as co-simulation FMUs adopt it).
        self.time = t;
        if self.mode == Mode::Event {
            self.counts.input_events += 1;
            self.z_before.copy_from_slice(&self.z);
            self.event_update(t, false)?;
            if crossed(&self.z_before, &self.z) {
                self.counts.input_switches += 1;
            }
        }
        let t_end = t + h;
        while self.time < t_end {
            let time_event = self.next_event.filter(|&te| te <= t_end);
            let t_stop = time_event.map_or(t_end, |te| te.max(self.time));
            match self.integrate(t_stop)? {
                Stop::Event => self.event_update(self.time, false)?,
                Stop::End if time_event.is_some() => {
                    self.counts.time_events += 1;
                    self.instance.enter_event_mode()?;
                    self.mode = Mode::Event;
                    self.event_update(self.time, false)?;
                }
                Stop::End => {}
            }
        }
        Ok(())
    }

    fn terminate(&mut self) -> Called {
        self.instance.terminate()
    }

    /// `fmi2Reset`: back to Instantiated, the counts cleared.
    fn reset(&mut self) -> Called {
        self.mode = Mode::Setup;
        self.counts = Counts::default();
        self.next_event = None;
        self.last_step = 0.0;
        // A fresh solver: the next run repeats this one bit for bit.
        self.solver = Solver::new(self.nx, &self.tolerances);
        self.held_real.clear();
        self.held_int.clear();
        self.held_bool.clear();
        self.instance.reset()
    }

    fn counts(&self) -> Option<Counts> {
        Some(self.counts)
    }
}

enum EventKind {
    State,
    Step,
}

/// Where [`drive`] stopped.
struct Reached {
    time: f64,
    event: Option<EventKind>,
    steps: u64,
    last_step: f64,
}

enum DriveError {
    Fmi(Failed),
    Solver(String),
    Terminate(f64),
}

/// Steps the integrator from `t0` to `t_stop` on `rhs`, from the states `x` (on return: those
/// at the time reached), checking the event indicators `z` (those at `t0` on entry, those at
/// the time reached on return) after every accepted step. `reached` tells where it stopped.
#[allow(clippy::too_many_arguments)]
fn drive<Y: Vector, I: MeCalls>(
    integrator: &mut Integrator<Y>,
    rhs: &Rhs<I>,
    t0: f64,
    t_stop: f64,
    x: &mut [f64],
    z: &mut [f64],
    z_trial: &mut [f64],
    completed_step_needed: bool,
    reached: &mut Reached,
) -> Result<(), DriveError> {
    let solver_error = |e: differential_equations::error::Error<f64, Y>, t| {
        DriveError::Solver(format!("at t = {t} s: {e:?}"))
    };
    let Integrator { solver, y0 } = integrator;
    let nx = x.len();
    y0.as_mut()[..nx].copy_from_slice(x);
    if reached.last_step > 0.0 {
        // The last accepted step size is the first guess of the next interval.
        solver.h0 = reached.last_step.min(t_stop - t0);
    }
    solver
        .init(rhs, t0, t_stop, y0)
        .map_err(|e| solver_error(e, t0))?;
    for _ in 0..MAX_STEPS_PER_INTERVAL {
        let t = solver.t();
        reached.time = t;
        if t + solver.h() > t_stop {
            solver.set_h(t_stop - t);
        }
        let result = solver.step(rhs);
        if rhs.failure.borrow().is_some() {
            return Ok(());
        }
        result.map_err(|e| solver_error(e, t))?;
        if matches!(solver.status(), Status::RejectedStep) {
            continue;
        }
        reached.steps += 1;
        let (t_prev, mut t_new) = (solver.t_prev(), solver.t());
        reached.last_step = t_new - t_prev;
        // The last step ends on t_stop exactly, not a rounding of it away.
        if (t_stop - t_new).abs() <= 4.0 * f64::EPSILON * t_stop.abs().max(1.0) {
            t_new = t_stop;
        }
        let mut instance = rhs.instance.borrow_mut();
        let y_new = &solver.y().as_ref()[..nx];
        evaluate(&mut **instance, t_new, y_new, z_trial)?;
        if crossed(z, z_trial) {
            // Bisection on the interpolant: `lo` keeps the domains of `z`, `hi` has a change.
            let (mut lo, mut hi) = (t_prev, t_new);
            x.copy_from_slice(y_new);
            while hi - lo > EVENT_TIME_TOLERANCE {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let y_mid = solver.interpolate(mid).map_err(|e| solver_error(e, mid))?;
                evaluate(&mut **instance, mid, &y_mid.as_ref()[..nx], z_trial)?;
                if crossed(z, z_trial) {
                    hi = mid;
                    x.copy_from_slice(&y_mid.as_ref()[..nx]);
                } else {
                    lo = mid;
                }
            }
            evaluate(&mut **instance, hi, x, z)?;
            if completed_step_needed {
                completed(&mut **instance, hi)?;
            }
            reached.time = hi;
            reached.event = Some(EventKind::State);
            return Ok(());
        }
        x.copy_from_slice(y_new);
        z.copy_from_slice(z_trial);
        reached.time = t_new;
        let step_event = completed_step_needed && completed(&mut **instance, t_new)?;
        if step_event {
            reached.event = Some(EventKind::Step);
            return Ok(());
        }
        if t_new >= t_stop {
            return Ok(());
        }
    }
    Err(DriveError::Solver(format!(
        "more than {MAX_STEPS_PER_INTERVAL} integrator steps in one communication step, at t = {} s",
        solver.t()
    )))
}

/// Whether some indicator changed between `z > 0` and `z <= 0` from `before` to `after`.
fn crossed(before: &[f64], after: &[f64]) -> bool {
    before
        .iter()
        .zip(after)
        .any(|(a, b)| (*a > 0.0) != (*b > 0.0))
}

/// Sets time `t` and states `y` in the FMU and reads its event indicators into `z`.
fn evaluate<I: MeCalls>(
    instance: &mut I,
    t: f64,
    y: &[f64],
    z: &mut [f64],
) -> Result<(), DriveError> {
    instance.set_time(t).map_err(DriveError::Fmi)?;
    if !y.is_empty() {
        instance.set_continuous_states(y).map_err(DriveError::Fmi)?;
    }
    if !z.is_empty() {
        instance.get_event_indicators(z).map_err(DriveError::Fmi)?;
    }
    Ok(())
}

/// `fmi2CompletedIntegratorStep` at `t`: whether the FMU asks for Event Mode.
fn completed<I: MeCalls>(instance: &mut I, t: f64) -> Result<bool, DriveError> {
    match instance.completed_integrator_step() {
        Ok((_, true)) => Err(DriveError::Terminate(t)),
        Ok((enter, false)) => Ok(enter),
        Err(failed) => Err(DriveError::Fmi(failed)),
    }
}
