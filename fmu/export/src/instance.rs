//! One FMU instance: the FMI 2.0 state machine and every call's logic, in safe Rust.
//! `boundary` translates the C arguments and calls these methods.

use std::ffi::{CStr, CString};

use crate::logger::{Level, Log};
use crate::state::{StateError, StateReader, StateWriter};
use crate::variables::{Causality, Type, Values, Variable};
use crate::xml::interface_hash;
use crate::{EventUpdate, Model};

/// The states of the FMI 2.0 and 3.0 state machines (co-simulation and Model Exchange) that an
/// instance can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    Fatal,
    /// Model Exchange's Event Mode, and FMI 3.0's Event Mode of co-simulation.
    EventMode,
    /// Model Exchange's Continuous-Time Mode.
    ContinuousTimeMode,
}

impl Phase {
    const ALL: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::Terminated,
        Phase::Error,
        Phase::Fatal,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    pub(crate) const fn bit(self) -> u8 {
        1 << self as u8
    }

    fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
            Phase::Fatal => "fatal",
            Phase::EventMode => "event mode",
            Phase::ContinuousTimeMode => "continuous-time mode",
        }
    }

    /// After initialization: inputs and tunable parameters settable, outputs from `update_outputs`
    /// (co-simulation) or `evaluate` (Model Exchange).
    pub(crate) fn initialized(self) -> bool {
        matches!(
            self,
            Phase::StepComplete | Phase::EventMode | Phase::ContinuousTimeMode
        )
    }

    fn code(self) -> u8 {
        self as u8
    }

    /// The phase a serialized state names; no state is taken in the fatal state.
    fn from_code(code: u8) -> Option<Phase> {
        Phase::ALL
            .into_iter()
            .find(|p| p.code() == code && *p != Phase::Fatal)
    }
}

/// The interface an instance was made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "co-simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// Where a call is allowed: a set of states, and the one interface it belongs to, if it belongs
/// to one (a Model Exchange function is refused by a co-simulation instance in any state).
#[derive(Clone, Copy, Debug)]
pub struct Mask {
    phases: u8,
    only: Option<Interface>,
}

impl Mask {
    pub(crate) const fn of(phases: &[Phase]) -> Mask {
        let mut m = 0;
        let mut i = 0;
        while i < phases.len() {
            m |= phases[i].bit();
            i += 1;
        }
        Mask {
            phases: m,
            only: None,
        }
    }

    /// The same states, for instances of the interface `interface` only.
    pub(crate) const fn only(self, interface: Interface) -> Mask {
        Mask {
            phases: self.phases,
            only: Some(interface),
        }
    }
}

/// Sets of phases in which an FMI 2.0 call is allowed (co-simulation: section 4.2.4, figure 10;
/// Model Exchange: section 3.2.3). The co-simulation states and the Model Exchange states are
/// disjoint but for the common ones, so one mask serves a function common to both interfaces.
pub(crate) mod allowed {
    use super::Interface::{CoSimulation, ModelExchange};
    use super::Mask;
    use super::Phase::*;

    pub const ANY: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const SETUP: Mask = Mask::of(&[Instantiated]);
    pub const EXIT_INIT: Mask = Mask::of(&[InitializationMode]);
    pub const TERMINATE: Mask = Mask::of(&[StepComplete, EventMode, ContinuousTimeMode]);
    pub const GET: Mask = Mask::of(&[
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const SET: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const DO_STEP: Mask = Mask::of(&[StepComplete]).only(CoSimulation);
    pub const STATUS: Mask = Mask::of(&[StepComplete, Terminated]).only(CoSimulation);
    pub const INPUT_DERIVATIVES: Mask =
        Mask::of(&[Instantiated, InitializationMode, StepComplete]).only(CoSimulation);
    pub const OUTPUT_DERIVATIVES: Mask =
        Mask::of(&[StepComplete, Terminated, Error]).only(CoSimulation);
    pub const DIRECTIONAL: Mask = Mask::of(&[
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const NONE: Mask = Mask::of(&[]);
    pub const ENTER_EVENT: Mask = Mask::of(&[EventMode, ContinuousTimeMode]).only(ModelExchange);
    pub const EVENT: Mask = Mask::of(&[EventMode]).only(ModelExchange);
    pub const CONTINUOUS_TIME: Mask = Mask::of(&[ContinuousTimeMode]).only(ModelExchange);
    pub const SET_TIME: Mask = Mask::of(&[EventMode, ContinuousTimeMode]).only(ModelExchange);
    pub const EVENT_INDICATORS: Mask = Mask::of(&[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ])
    .only(ModelExchange);
    pub const DERIVATIVES: Mask =
        Mask::of(&[EventMode, ContinuousTimeMode, Terminated, Error]).only(ModelExchange);
    pub const NOMINALS: Mask = Mask::of(&[
        Instantiated,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ])
    .only(ModelExchange);
}

/// Why a call failed: a refused call changes nothing; a model failure leaves the instance in the
/// error state.
///
/// Boxed, so that a [`CallResult<()>`] is one pointer and every `?` of a call's path passes it in
/// a register: failures are rare, and their message is formatted anyway.
#[derive(Debug)]
pub(crate) struct Failure(Box<(Kind, String)>);

/// The two kinds of [`Failure`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// The call's arguments or timing: nothing changed.
    Refused,
    /// The model failed: the instance goes to the error state.
    Model,
}

impl Failure {
    /// A refused call, with its message.
    #[cold]
    pub(crate) fn refused(message: String) -> Failure {
        Failure(Box::new((Kind::Refused, message)))
    }

    /// A failure of the model, with its message.
    #[cold]
    pub(crate) fn model(message: String) -> Failure {
        Failure(Box::new((Kind::Model, message)))
    }

    /// The kind and the message.
    pub(crate) fn into_parts(self) -> (Kind, String) {
        *self.0
    }
}

pub(crate) type CallResult<T = ()> = Result<T, Failure>;

fn refuse<T>(message: String) -> CallResult<T> {
    Err(Failure::refused(message))
}

/// Everything an FMU state snapshot holds: the layer's own state, all values, the model.
#[derive(Clone)]
pub(crate) struct Snapshot<M: Model> {
    interface: Interface,
    phase: Phase,
    time: f64,
    stop_time: Option<f64>,
    values: Values,
    model: M,
}

const INSTANCE_MAGIC: u64 = 0x5041_4d46_4d55_3230; // "PAMFMU20"

/// `repr(C)` puts the magic word and the model's description first, at the same offsets for
/// every model, so that a pointer to an instance of another model is recognised and refused.
#[repr(C)]
pub(crate) struct Instance<M: Model> {
    magic: u64,
    info: *const crate::ModelInfo,
    pub(crate) phase: Phase,
    pub(crate) log: Log,
    /// Whose names of states and types the messages use.
    pub(crate) standard: Standard,
    pub(crate) interface: Interface,
    time: f64,
    stop_time: Option<f64>,
    values: Values,
    /// A set or a step happened since the outputs were last computed.
    stale: bool,
    /// The Real outputs and locals: what the model computes at every refresh, so what a refresh
    /// checks for NaN and infinity (inputs and parameters are checked when they are set).
    computed: Box<[u32]>,
    /// The Real calculated parameters: the model computes them in Initialization Mode only, so a
    /// refresh checks them there, at the first refresh after it and after a state is restored.
    calculated: Box<[u32]>,
    /// The calculated parameters may have changed since a refresh last checked them.
    calculated_unchecked: bool,
    /// Per variable, what a set checks, from its declaration.
    access: Box<[Access]>,
    model: M,
    /// FMU states handed out and not yet freed: released with the instance (FMI 2.0, 2.1.5), and
    /// the only pointers accepted as FMU states of this instance.
    states: Vec<*mut Snapshot<M>>,
    /// The model's interface hash, which frames every serialized state: computed once, as it
    /// walks the whole variable table (3 435 bytes for NdotsController, against about 1 800 in
    /// one of its states).
    hash: u64,
}

/// The standard an instance was made through: it names the states and types in messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Standard {
    Fmi2,
    Fmi3,
}

/// What a set checks of one variable: its type, the states in which it may be set, and its
/// range, where a missing bound is the largest finite number, so that NaN and both infinities
/// fail the comparisons.
#[derive(Clone, Copy, Debug)]
struct Access {
    ty: Type,
    /// [`Phase::bit`]s of the states in which [`Variable::settable`] holds.
    settable: u8,
    lo: f64,
    hi: f64,
}

impl Access {
    fn of(var: &Variable) -> Access {
        let settable = Phase::ALL
            .iter()
            .filter(|p| var.settable(p.initialized(), **p == Phase::ContinuousTimeMode))
            .fold(0, |mask, p| mask | p.bit());
        Access {
            ty: var.ty,
            settable,
            lo: var.min.unwrap_or(-f64::MAX),
            hi: var.max.unwrap_or(f64::MAX),
        }
    }
}

/// The value references of the Real variables of `causalities`, in table order.
fn reals_of<M: Model>(causalities: &[Causality]) -> Box<[u32]> {
    M::INFO
        .variables
        .iter()
        .filter(|v| v.ty == Type::Real && causalities.contains(&v.causality))
        .map(|v| v.vr)
        .collect()
}

/// Tolerance on a communication point that should continue the last step: masters that
/// accumulate `t += h` and masters that compute `t = n h` differ by a few ulps.
fn time_tolerance(time: f64, step: f64) -> f64 {
    1e-6 * step + 8.0 * f64::EPSILON * time.abs()
}

impl<M: Model> Instance<M> {
    pub(crate) fn new(log: Log, interface: Interface) -> Self {
        Instance {
            magic: INSTANCE_MAGIC,
            info: M::INFO,
            phase: Phase::Instantiated,
            log,
            standard: Standard::Fmi2,
            interface,
            time: 0.0,
            stop_time: None,
            values: Values::from_table(M::INFO.variables),
            stale: true,
            computed: reals_of::<M>(&[Causality::Output, Causality::Local]),
            calculated: reals_of::<M>(&[Causality::CalculatedParameter]),
            calculated_unchecked: true,
            access: M::INFO.variables.iter().map(Access::of).collect(),
            model: M::new(),
            states: Vec::new(),
            hash: interface_hash(M::INFO),
        }
    }

    pub(crate) fn is_valid(&self) -> bool {
        self.magic == INSTANCE_MAGIC && std::ptr::eq(self.info, M::INFO)
    }

    pub(crate) fn invalidate(&mut self) {
        self.magic = 0;
    }

    pub(crate) fn error(&self, function: &str, message: &str) {
        self.log
            .message(Level::Error, &format!("{function}: {message}"));
    }

    /// Checks that `function` may be called in the current phase, by an instance of this interface.
    #[inline]
    pub(crate) fn check_phase(&self, mask: Mask) -> CallResult {
        let interface_ok = mask
            .only
            .is_none_or(|interface| interface == self.interface);
        if interface_ok && self.phase.bit() & mask.phases != 0 {
            Ok(())
        } else {
            Err(self.phase_refusal(mask))
        }
    }

    /// Why [`Self::check_phase`] refused a call.
    #[cold]
    #[inline(never)]
    fn phase_refusal(&self, mask: Mask) -> Failure {
        if let Some(interface) = mask.only
            && interface != self.interface
        {
            return Failure::refused(format!(
                "illegal call sequence: a {} function, but the instance was made for {}",
                interface.name(),
                self.interface.name()
            ));
        }
        Failure::refused(format!(
            "illegal call sequence: not allowed in state {}",
            self.phase_name()
        ))
    }

    pub(crate) fn phase_name(&self) -> &'static str {
        match self.standard {
            Standard::Fmi2 => self.phase.name(),
            Standard::Fmi3 => crate::fmi3::state_name(self.phase),
        }
    }

    pub(crate) fn type_name(&self, ty: Type) -> &'static str {
        match self.standard {
            Standard::Fmi2 => ty.name(),
            Standard::Fmi3 => crate::fmi3::type_name(ty),
        }
    }

    #[inline]
    fn variable(&self, vr: u32, ty: Type) -> CallResult<&'static Variable> {
        match M::INFO.variables.get(vr as usize) {
            Some(var) if var.ty == ty => Ok(var),
            _ => Err(self.bad_reference(vr, self.type_name(ty))),
        }
    }

    /// Why `vr` is not a variable of the type named `ty`.
    #[cold]
    #[inline(never)]
    pub(crate) fn bad_reference(&self, vr: u32, ty: &str) -> Failure {
        Failure::refused(match M::INFO.variables.get(vr as usize) {
            Some(var) => {
                // "an Integer", "an Int32"; "a Real", "a UInt8".
                let article = if ty.starts_with("Int") { "an" } else { "a" };
                format!(
                    "value reference {vr} is {} {}, not {article} {ty} variable",
                    self.type_name(var.ty),
                    var.name
                )
            }
            None => format!("unknown {ty} value reference {vr}"),
        })
    }

    /// Whether `value` may be stored in the variable `vr` of type `ty` now: settable in this
    /// phase, finite, in range. One lookup in the precomputed table.
    #[inline]
    fn accepts(&self, vr: u32, ty: Type, value: f64) -> bool {
        self.access.get(vr as usize).is_some_and(|a| {
            a.ty == ty && a.settable & self.phase.bit() != 0 && value >= a.lo && value <= a.hi
        })
    }

    /// Why [`Self::accepts`] refused `value` for `vr`.
    #[cold]
    #[inline(never)]
    fn set_refusal(&self, vr: u32, ty: Type, value: f64) -> Failure {
        if self.standard == Standard::Fmi3
            && ty == Type::Real
            && let Some(message) = crate::fmi3::time_set_refusal(M::INFO, vr)
        {
            return Failure::refused(message);
        }
        match self.variable(vr, ty) {
            Ok(var) => self.refusal(var, value),
            Err(failure) => failure,
        }
    }

    /// Why `var` refuses `value`.
    #[cold]
    #[inline(never)]
    fn refusal(&self, var: &Variable, value: f64) -> Failure {
        Failure::refused(
            if !var.settable(self.phase.initialized(), self.continuous_time()) {
                format!(
                    "variable {} ({}, {}) cannot be set in state {}",
                    var.name,
                    var.causality_name(),
                    var.variability_name(),
                    self.phase_name()
                )
            } else if !value.is_finite() {
                format!("{} = {value} is not a finite number", var.name)
            } else if var.min.is_some_and(|min| value < min) {
                format!(
                    "{} = {value} is below its minimum {}",
                    var.name,
                    var.min.unwrap_or_default()
                )
            } else {
                format!(
                    "{} = {value} is above its maximum {}",
                    var.name,
                    var.max.unwrap_or_default()
                )
            },
        )
    }

    fn continuous_time(&self) -> bool {
        self.phase == Phase::ContinuousTimeMode
    }

    fn model_exchange(&self) -> bool {
        self.interface == Interface::ModelExchange
    }

    /// Brings outputs (and in Model Exchange the derivatives and event indicators) up to date
    /// before a get.
    #[inline(always)]
    fn refresh(&mut self) -> CallResult {
        if self.stale { self.recompute() } else { Ok(()) }
    }

    /// [`Self::refresh`] when a set or a step happened since the outputs were last computed.
    #[inline(never)]
    fn recompute(&mut self) -> CallResult {
        let exchange = self.model_exchange();
        let result = match self.phase {
            Phase::InitializationMode => self.model.init_outputs(&mut self.values, self.time),
            Phase::EventMode | Phase::ContinuousTimeMode if exchange => {
                self.model.evaluate(&mut self.values, self.time)
            }
            Phase::StepComplete | Phase::EventMode => {
                self.model.update_outputs(&mut self.values, self.time)
            }
            _ => Ok(()),
        };
        result.map_err(|e| Failure::model(e.message))?;
        // No NaN or infinity leaves the FMU with fmi2OK: a model driven out of its range (inputs
        // near f64::MAX, a state restored from foreign bytes) fails the call instead.
        let computed = match self.phase {
            Phase::InitializationMode | Phase::StepComplete => true,
            Phase::EventMode | Phase::ContinuousTimeMode => exchange,
            _ => false,
        };
        if computed {
            self.all_finite(&self.computed)?;
            if self.calculated_unchecked || self.phase == Phase::InitializationMode {
                self.all_finite(&self.calculated)?;
            }
        }
        self.calculated_unchecked &= !computed;
        self.stale = false;
        Ok(())
    }

    /// Fails, naming the first of `vrs` that the model left not finite.
    #[inline]
    fn all_finite(&self, vrs: &[u32]) -> CallResult {
        match vrs.iter().find(|&&vr| !self.values.real(vr).is_finite()) {
            Some(&vr) => Err(self.out_of_range(vr)),
            None => Ok(()),
        }
    }

    /// Why a refresh failed: the model left the computed variable `vr` not finite.
    #[cold]
    #[inline(never)]
    fn out_of_range(&self, vr: u32) -> Failure {
        let name = M::INFO.variables.get(vr as usize).map_or("?", |v| v.name);
        Failure::model(format!(
            "{name} = {} is not finite: the model left its range",
            self.values.real(vr)
        ))
    }

    /// Checks that each of `vrs` is a variable of type `ty`, or is `extra` (FMI 3.0's `time`),
    /// before a get computes anything: a refused get leaves the instance as it was, down to the
    /// outputs it has not computed yet, so its serialized state is unchanged too.
    #[inline(always)]
    fn check_references(&self, vrs: &[u32], ty: Type, extra: Option<u32>) -> CallResult {
        for &vr in vrs {
            let known = self.access.get(vr as usize).is_some_and(|a| a.ty == ty);
            if !known && Some(vr) != extra {
                return Err(self.bad_reference(vr, self.type_name(ty)));
            }
        }
        Ok(())
    }

    pub(crate) fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.get_reals_or_time(vrs, out, None)
    }

    /// [`Self::get_reals`], where the value reference `time` (if any) reads the instance's time.
    #[inline(always)]
    pub(crate) fn get_reals_or_time(
        &mut self,
        vrs: &[u32],
        out: &mut [f64],
        time: Option<u32>,
    ) -> CallResult {
        self.check_references(vrs, Type::Real, time)?;
        self.refresh()?;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            if Some(*vr) == time {
                *slot = self.time;
                continue;
            }
            let x = self.values.real(*vr);
            if !x.is_finite() {
                // Left by a model that failed (the error state), or held by a state restored from
                // foreign bytes: inspected, not handed out, and the instance does not go on.
                return Err(self.not_finite(*vr));
            }
            *slot = x;
        }
        Ok(())
    }

    /// Why a get failed on the value of `vr`, which is not finite. After the refresh, so a model
    /// failure: the instance is (or stays) in the error state.
    #[cold]
    #[inline(never)]
    fn not_finite(&self, vr: u32) -> Failure {
        let name = M::INFO.variables.get(vr as usize).map_or("?", |v| v.name);
        let why = if self.phase == Phase::Error {
            "the model failed"
        } else {
            "the instance cannot go on from it"
        };
        Failure::model(format!(
            "{name} = {} is not finite: {why}",
            self.values.real(vr)
        ))
    }

    pub(crate) fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.check_references(vrs, Type::Integer, None)?;
        self.refresh()?;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = self.values.integer(*vr);
        }
        Ok(())
    }

    pub(crate) fn get_booleans(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.check_references(vrs, Type::Boolean, None)?;
        self.refresh()?;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = i32::from(self.values.boolean(*vr));
        }
        Ok(())
    }

    /// Pointers into the instance's own strings, valid until the next call on this instance.
    pub(crate) fn get_strings(
        &mut self,
        vrs: &[u32],
        out: &mut [*const std::ffi::c_char],
    ) -> CallResult {
        self.check_references(vrs, Type::String, None)?;
        self.refresh()?;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = self.values.strings[*vr as usize].as_ptr();
        }
        Ok(())
    }

    /// Checks every value before storing any, so that a refused call changes nothing.
    pub(crate) fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        for (vr, value) in vrs.iter().zip(values) {
            if !self.accepts(*vr, Type::Real, *value) {
                return Err(self.set_refusal(*vr, Type::Real, *value));
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.values.set_real(*vr, *value);
        }
        self.stale = true;
        Ok(())
    }

    pub(crate) fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        for (vr, value) in vrs.iter().zip(values) {
            if !self.accepts(*vr, Type::Integer, f64::from(*value)) {
                return Err(self.set_refusal(*vr, Type::Integer, f64::from(*value)));
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.values.set_integer(*vr, *value);
        }
        self.stale = true;
        Ok(())
    }

    pub(crate) fn set_booleans(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        for vr in vrs {
            if !self.accepts(*vr, Type::Boolean, 0.0) {
                return Err(self.set_refusal(*vr, Type::Boolean, 0.0));
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.values.set_boolean(*vr, *value != 0);
        }
        self.stale = true;
        Ok(())
    }

    pub(crate) fn set_strings(&mut self, vrs: &[u32], values: &[&CStr]) -> CallResult {
        for vr in vrs {
            if !self.accepts(*vr, Type::String, 0.0) {
                return Err(self.set_refusal(*vr, Type::String, 0.0));
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.values.strings[*vr as usize] = CString::from(*value);
        }
        self.stale = true;
        Ok(())
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> CallResult {
        if !start.is_finite() {
            return refuse(format!("startTime = {start} is not finite"));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return refuse(format!(
                "stopTime = {stop} is not a finite time after startTime = {start}"
            ));
        }
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    pub(crate) fn enter_initialization(&mut self) -> CallResult {
        self.phase = Phase::InitializationMode;
        self.stale = true;
        Ok(())
    }

    pub(crate) fn exit_initialization(&mut self) -> CallResult {
        self.model
            .exit_initialization(&mut self.values, &self.log)
            .map_err(|e| Failure::model(e.message))?;
        self.phase = if self.model_exchange() {
            self.model
                .enter_model_exchange(&mut self.values, &self.log)
                .map_err(|e| Failure::model(e.message))?;
            Phase::EventMode
        } else {
            Phase::StepComplete
        };
        // A calculated parameter the model left not finite fails the exit here: in Terminated,
        // where no refresh checks it again, a get would otherwise find it (found by a soak of
        // NdotsController: B20 = 1e300 gave paper_P4_eig = -inf).
        self.all_finite(&self.calculated)?;
        self.stale = true;
        self.calculated_unchecked = true;
        Ok(())
    }

    pub(crate) fn terminate(&mut self) -> CallResult {
        self.phase = Phase::Terminated;
        Ok(())
    }

    pub(crate) fn reset(&mut self) -> CallResult {
        self.phase = Phase::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        self.values = Values::from_table(M::INFO.variables);
        self.model.reset();
        self.stale = true;
        self.calculated_unchecked = true;
        Ok(())
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        if !self.takes_step(t, h) {
            return Err(self.step_refusal(t, h));
        }
        // The model steps from outputs that are current at t (see `Model::do_step`).
        self.time = t;
        if M::STEP_READS_OUTPUTS {
            self.refresh()?;
        }
        self.model
            .do_step(&mut self.values, t, h)
            .map_err(|e| Failure::model(e.message))?;
        self.time = t + h;
        self.stale = true;
        Ok(())
    }

    /// Whether a step from `t` by `h` may be taken: positive, continuing the last step within the
    /// drift tolerance, ending at a finite time no later than the stop time (within its
    /// tolerance). A finite end implies a finite `t` and `h`, and NaN fails every comparison.
    #[inline]
    fn takes_step(&self, t: f64, h: f64) -> bool {
        let end = t + h;
        h > 0.0
            && end.is_finite()
            && (t - self.time).abs() <= time_tolerance(self.time, h)
            && self
                .stop_time
                .is_none_or(|stop| end <= stop + time_tolerance(stop, h))
    }

    /// Why [`Self::takes_step`] refused a step from `t` by `h`.
    #[cold]
    #[inline(never)]
    fn step_refusal(&self, t: f64, h: f64) -> Failure {
        Failure::refused(if !(h.is_finite() && h > 0.0) {
            format!("communicationStepSize = {h} must be positive and finite")
        } else if !t.is_finite() || (t - self.time).abs() > time_tolerance(self.time, h) {
            format!(
                "currentCommunicationPoint = {t} does not continue the last step, which ended at {}",
                self.time
            )
        } else if !(t + h).is_finite() {
            format!(
                "a step from {t} by {h} ends at {}, which is not finite",
                t + h
            )
        } else {
            // Only the stop time is left: the step ends after it.
            format!(
                "a step from {t} by {h} passes the stop time {}",
                self.stop_time.unwrap_or(f64::NAN)
            )
        })
    }

    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    /// `fmi2SetTime`, `fmi3SetTime`.
    pub(crate) fn set_time(&mut self, time: f64) -> CallResult {
        if !time.is_finite() {
            return refuse(format!("time = {time} is not finite"));
        }
        self.time = time;
        self.stale = true;
        Ok(())
    }

    /// Checks the length of a continuous-state or event-indicator vector the importer passed.
    pub(crate) fn check_length(what: &str, n: usize, expected: usize) -> CallResult {
        if n == expected {
            Ok(())
        } else {
            refuse(format!(
                "{what} = {n}, but this FMU has {expected} (the model description's number)"
            ))
        }
    }

    /// `fmi2SetContinuousStates`: every value finite, checked before any is stored.
    pub(crate) fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        for (vr, value) in M::INFO.states().zip(x) {
            if !value.is_finite() {
                return refuse(format!(
                    "continuous state {} = {value} is not a finite number",
                    M::INFO.variables[vr as usize].name
                ));
            }
        }
        for (vr, value) in M::INFO.states().zip(x) {
            self.values.set_real(vr, *value);
        }
        self.stale = true;
        Ok(())
    }

    /// `fmi2GetContinuousStates`.
    pub(crate) fn get_continuous_states(&mut self, out: &mut [f64]) -> CallResult {
        self.refresh()?;
        for (vr, slot) in M::INFO.states().zip(out.iter_mut()) {
            *slot = self.values.real(vr);
        }
        Ok(())
    }

    /// `fmi2GetDerivatives`.
    pub(crate) fn get_derivatives(&mut self, out: &mut [f64]) -> CallResult {
        self.refresh()?;
        for (var, slot) in M::INFO.derivatives().zip(out.iter_mut()) {
            *slot = self.values.real(var.vr);
        }
        Ok(())
    }

    /// `fmi2GetEventIndicators`.
    pub(crate) fn get_event_indicators(&mut self, out: &mut [f64]) -> CallResult {
        self.refresh()?;
        for (var, slot) in M::INFO.event_indicators().zip(out.iter_mut()) {
            *slot = self.values.real(var.vr);
        }
        Ok(())
    }

    /// `fmi2GetNominalsOfContinuousStates`: fixed by the table.
    pub(crate) fn get_nominals(out: &mut [f64]) {
        for (vr, slot) in M::INFO.states().zip(out.iter_mut()) {
            *slot = M::INFO.variables[vr as usize].nominal.unwrap_or(1.0);
        }
    }

    /// `fmi2EnterEventMode`, `fmi3EnterEventMode` of Model Exchange.
    pub(crate) fn enter_event_mode(&mut self) {
        self.phase = Phase::EventMode;
        self.stale = true;
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub(crate) fn enter_continuous_time_mode(&mut self) {
        self.phase = Phase::ContinuousTimeMode;
        self.stale = true;
    }

    /// `fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`: the model updates its discrete state
    /// from the values at the event, computed first; a co-simulation instance has none to update.
    pub(crate) fn new_discrete_states(&mut self) -> CallResult<EventUpdate> {
        if !self.model_exchange() {
            return Ok(EventUpdate::default());
        }
        self.refresh()?;
        let update = self
            .model
            .update_discrete_states(&mut self.values, self.time, &self.log)
            .map_err(|e| Failure::model(e.message))?;
        self.stale = true;
        Ok(update)
    }

    /// Moves the instance to the error state after a model failure.
    pub(crate) fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            interface: self.interface,
            phase: self.phase,
            time: self.time,
            stop_time: self.stop_time,
            values: self.values.clone(),
            model: self.model.clone(),
        }
    }

    /// Stores `snapshot` in `*slot`: a new FMU state when the slot is null, else in place of the
    /// state of this instance that the slot holds.
    pub(crate) fn store_state(
        &mut self,
        slot: &mut *mut Snapshot<M>,
        snapshot: Snapshot<M>,
    ) -> CallResult {
        if slot.is_null() {
            let ptr = Box::into_raw(Box::new(snapshot));
            self.states.push(ptr);
            *slot = ptr;
        } else {
            *self.state(*slot)? = snapshot;
        }
        Ok(())
    }

    /// The FMU state behind a pointer the master handed back, if this instance made it.
    pub(crate) fn state(&mut self, ptr: *mut Snapshot<M>) -> CallResult<&mut Snapshot<M>> {
        if ptr.is_null() {
            return refuse("FMUstate is a null pointer".into());
        }
        if !self.states.contains(&ptr) {
            return refuse("FMUstate was not made by this FMU instance, or was freed".into());
        }
        // SAFETY: every pointer in `states` came from Box::into_raw in `store_state` and is
        // removed before its box is dropped.
        Ok(unsafe { &mut *ptr })
    }

    /// The bytes of the FMU state behind `ptr` (`fmi2SerializeFMUstate` and its size).
    pub(crate) fn serialize_state(&mut self, ptr: *mut Snapshot<M>) -> CallResult<Vec<u8>> {
        let hash = self.hash;
        Ok(self.state(ptr)?.serialize(hash))
    }

    /// An FMU state read back from bytes of `fmi2SerializeFMUstate`; refused with the reason.
    pub(crate) fn deserialize_state(&self, blob: &[u8]) -> CallResult<Snapshot<M>> {
        Snapshot::deserialize(blob, self.hash).map_err(|e| Failure::refused(e.to_string()))
    }

    /// Frees an FMU state of this instance.
    pub(crate) fn free_state(&mut self, ptr: *mut Snapshot<M>) -> CallResult {
        self.state(ptr)?;
        self.states.retain(|p| *p != ptr);
        // SAFETY: `ptr` was in `states` (checked above), so it is a live box of this instance,
        // and it has just been removed from the list.
        drop(unsafe { Box::from_raw(ptr) });
        Ok(())
    }

    /// Restores an FMU state of an instance of the same interface.
    pub(crate) fn restore(&mut self, snapshot: &Snapshot<M>) -> CallResult {
        if snapshot.interface != self.interface {
            return refuse(format!(
                "the FMU state was taken from a {} instance, this instance is {}",
                snapshot.interface.name(),
                self.interface.name()
            ));
        }
        self.model
            .adopt(&snapshot.model, &snapshot.values)
            .map_err(|e| Failure::refused(e.message))?;
        // A co-simulation state taken through FMI 3.0 in Event Mode is, in FMI 2.0's words, at a
        // communication point; Model Exchange's Event Mode is a state of FMI 2.0 too.
        self.phase = match (self.standard, self.interface, snapshot.phase) {
            (Standard::Fmi2, Interface::CoSimulation, Phase::EventMode) => Phase::StepComplete,
            (_, _, phase) => phase,
        };
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        self.values.clone_from(&snapshot.values);
        self.stale = true;
        self.calculated_unchecked = true;
        Ok(())
    }
}

impl<M: Model> Snapshot<M> {
    /// The framed bytes, under the model's interface hash `hash`.
    fn serialize(&self, hash: u64) -> Vec<u8> {
        let mut w = StateWriter::new();
        w.bool(self.interface == Interface::ModelExchange);
        w.u64(u64::from(self.phase.code()));
        w.f64(self.time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        let v = &self.values;
        w.u64(v.reals.len() as u64);
        for x in v.reals.iter() {
            w.f64(*x);
        }
        for x in v.integers.iter() {
            w.i32(*x);
        }
        for x in v.booleans.iter() {
            w.bool(*x);
        }
        for x in v.strings.iter() {
            w.bytes(x.as_bytes());
        }
        self.model.save(&mut w);
        w.finish(hash)
    }

    /// Reads bytes that [`Snapshot::serialize`] wrote under the same `hash`.
    fn deserialize(blob: &[u8], hash: u64) -> Result<Self, StateError> {
        let mut r = StateReader::open(blob, hash)?;
        let interface = if r.bool("interface")? {
            Interface::ModelExchange
        } else {
            Interface::CoSimulation
        };
        let phase = u8::try_from(r.u64("phase")?)
            .ok()
            .and_then(Phase::from_code)
            .ok_or(StateError::Malformed("phase"))?;
        let time = r.f64("time")?;
        let has_stop = r.bool("stop time flag")?;
        let stop = r.f64("stop time")?;
        let mut values = Values::from_table(M::INFO.variables);
        if r.u64("variable count")? != values.reals.len() as u64 {
            return Err(StateError::Malformed("variable count"));
        }
        for x in values.reals.iter_mut() {
            *x = r.f64("Real value")?;
        }
        for x in values.integers.iter_mut() {
            *x = r.i32("Integer value")?;
        }
        for x in values.booleans.iter_mut() {
            *x = r.bool("Boolean value")?;
        }
        for x in values.strings.iter_mut() {
            *x = CString::new(r.bytes("String value")?)
                .map_err(|_| StateError::Malformed("String value"))?;
        }
        let mut model = M::new();
        model.restore(&values, &mut r)?;
        r.finish()?;
        Ok(Snapshot {
            interface,
            phase,
            time,
            stop_time: has_stop.then_some(stop),
            values,
            model,
        })
    }
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        for ptr in self.states.drain(..) {
            // SAFETY: every pointer in `states` is a live box made by `store_state`.
            drop(unsafe { Box::from_raw(ptr) });
        }
    }
}
