//! FMI 3.0 co-simulation over the same [`Model`](crate::Model) trait and variable table as FMI 2.0.
//!
//! One binary serves both standards: `export_fmu!` emits the fmi2 and the fmi3 functions, and an
//! instance made through one API is refused by the other (each starts with its own magic word).
//! An FMI 3.0 instance wraps the FMI 2.0 one, whose checks, values, steps and FMU states it
//! reuses; what differs is here:
//!
//! - the FMI 3.0 co-simulation state machine (section 4.2) with its own masks: Instantiated,
//!   Initialization Mode, Event Mode (when the importer asks for it with `eventModeUsed`), Step
//!   Mode, Terminated, and the error states;
//! - Step Mode forbids a get after a set without `fmi3DoStep` in between, so an output that
//!   depends on an input set at the same communication point (a controller's command) is read in
//!   Event Mode: `fmi3EnterEventMode`, set, get, `fmi3UpdateDiscreteStates`, `fmi3EnterStepMode`;
//! - the types by FMI 3.0's names (Float64, Int32, Boolean, String), each get and set with its
//!   `nValues`; every other type has no variable, so any value reference of it is refused;
//! - the instantiation token (the same derived string as FMI 2.0's GUID), the log callback with
//!   the instance environment, and the functions this FMU does not support (Model Exchange,
//!   Scheduled Execution, clocks, configuration mode, derivatives), which return fmi3Error with a
//!   message;
//! - the FMI 3.0 model description ([`model_description3`]), with the independent variable `time`.

pub mod boundary;
mod macros;
mod xml;

pub use xml::{assert_kept_model_description3, assert_model_description3, model_description3};

use crate::Model;
use crate::instance::{CallResult, Failure, Instance, Interface, Phase, Standard};
use crate::logger::Log;
use crate::variables::Type;

/// Why a set names the value reference `vr` of a model described by `info`, if it is FMI 3.0's
/// independent variable `time`, which only a step or `fmi3SetTime` moves.
pub(crate) fn time_set_refusal(info: &crate::ModelInfo, vr: u32) -> Option<String> {
    (vr == xml::time_vr(info)).then(|| {
        format!(
            "{} is the independent variable: only fmi3DoStep and fmi3SetTime advance it",
            xml::TIME
        )
    })
}

/// FMI 3.0's name of a state, for messages.
pub(crate) fn state_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Instantiated => "Instantiated",
        Phase::InitializationMode => "Initialization Mode",
        Phase::StepComplete => "Step Mode",
        Phase::EventMode => "Event Mode",
        Phase::ContinuousTimeMode => "Continuous-Time Mode",
        Phase::Terminated => "Terminated",
        Phase::Error => "error",
        Phase::Fatal => "fatal",
    }
}

/// FMI 3.0's name of a variable type: the XML element and the word of `fmi3Get{VariableType}`.
pub(crate) fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Real => "Float64",
        Type::Integer => "Int32",
        Type::Boolean => "Boolean",
        Type::String => "String",
    }
}

/// Sets of states in which a call is allowed (FMI 3.0, sections 2.3, 3.2 and 4.2). Step Mode is
/// the FMI 2.0 layer's step-complete phase; Fatal allows nothing but `fmi3FreeInstance`. Event
/// Mode is a state of both interfaces; Step Mode only of co-simulation, Continuous-Time Mode only
/// of Model Exchange.
pub(crate) mod allowed {
    use crate::instance::Interface::{CoSimulation, ModelExchange};
    use crate::instance::Mask;
    use crate::instance::Phase::*;

    pub const ANY: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        EventMode,
        StepComplete,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const ENTER_INIT: Mask = Mask::of(&[Instantiated]);
    pub const EXIT_INIT: Mask = Mask::of(&[InitializationMode]);
    pub const ENTER_EVENT: Mask = Mask::of(&[StepComplete, ContinuousTimeMode]);
    pub const EVENT: Mask = Mask::of(&[EventMode]);
    pub const ENTER_STEP: Mask = Mask::of(&[EventMode]).only(CoSimulation);
    pub const TERMINATE: Mask = Mask::of(&[EventMode, StepComplete, ContinuousTimeMode]);
    pub const GET: Mask = Mask::of(&[
        InitializationMode,
        EventMode,
        StepComplete,
        ContinuousTimeMode,
        Terminated,
    ]);
    pub const SET: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        EventMode,
        StepComplete,
        ContinuousTimeMode,
    ]);
    pub const DO_STEP: Mask = Mask::of(&[StepComplete]).only(CoSimulation);
    pub const GET_STATE: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        EventMode,
        StepComplete,
        ContinuousTimeMode,
        Terminated,
    ]);
    /// Setting, freeing and serializing states also lead out of the error state.
    pub const STATE: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        EventMode,
        StepComplete,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const ENTER_CONTINUOUS_TIME: Mask = Mask::of(&[EventMode]).only(ModelExchange);
    pub const CONTINUOUS_TIME: Mask = Mask::of(&[ContinuousTimeMode]).only(ModelExchange);
    pub const SET_TIME: Mask = Mask::of(&[EventMode, ContinuousTimeMode]).only(ModelExchange);
    /// Derivatives, event indicators, states and nominals.
    pub const EVALUATE: Mask = Mask::of(&[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
    ])
    .only(ModelExchange);
}

const INSTANCE3_MAGIC: u64 = 0x5041_4d46_4d55_3330; // "PAMFMU30"

/// An FMI 3.0 instance. `repr(C)` puts its own magic word first, where an FMI 2.0 instance has
/// its own, so that a pointer made by one API is refused by the other.
#[repr(C)]
pub(crate) struct Instance3<M: Model> {
    magic: u64,
    info: *const crate::ModelInfo,
    pub(crate) inner: Instance<M>,
    /// `eventModeUsed` of `fmi3InstantiateCoSimulation`.
    event_mode_used: bool,
    /// A value was set in Step Mode since the last step: gets wait for `fmi3DoStep`.
    set_in_step_mode: bool,
}

impl<M: Model> Instance3<M> {
    pub(crate) fn new(log: Log, interface: Interface, event_mode_used: bool) -> Self {
        let mut inner = Instance::new(log, interface);
        inner.standard = Standard::Fmi3;
        Instance3 {
            magic: INSTANCE3_MAGIC,
            info: M::INFO,
            inner,
            event_mode_used,
            set_in_step_mode: false,
        }
    }

    pub(crate) fn is_valid(&self) -> bool {
        self.magic == INSTANCE3_MAGIC && std::ptr::eq(self.info, M::INFO) && self.inner.is_valid()
    }

    pub(crate) fn invalidate(&mut self) {
        self.magic = 0;
    }

    /// Before a get: refused in Step Mode after a set (FMI 3.0, 4.2.1, Step Mode).
    #[inline]
    pub(crate) fn check_get(&self, n: usize) -> CallResult {
        if n > 0 && self.set_in_step_mode && self.inner.phase == Phase::StepComplete {
            return Err(Failure::refused(
                "illegal call sequence: a get after a set in Step Mode needs fmi3DoStep in between \
                 (outputs that depend on inputs set now are read in Event Mode)"
                    .into(),
            ));
        }
        Ok(())
    }

    /// After a successful set of `n` values.
    #[inline]
    pub(crate) fn after_set(&mut self, n: usize) {
        if n > 0 && self.inner.phase == Phase::StepComplete {
            self.set_in_step_mode = true;
        }
    }

    pub(crate) fn exit_initialization(&mut self) -> CallResult {
        self.inner.exit_initialization()?;
        if self.event_mode_used && self.inner.interface == Interface::CoSimulation {
            self.inner.phase = Phase::EventMode;
        }
        Ok(())
    }

    pub(crate) fn enter_event_mode(&mut self) -> CallResult {
        if self.inner.interface == Interface::ModelExchange {
            self.inner.enter_event_mode();
            return Ok(());
        }
        if !self.event_mode_used {
            return Err(Failure::refused(
                "the instance was made with eventModeUsed = false, so Event Mode may not be entered".into(),
            ));
        }
        self.inner.phase = Phase::EventMode;
        self.set_in_step_mode = false;
        Ok(())
    }

    pub(crate) fn enter_step_mode(&mut self) {
        self.inner.phase = Phase::StepComplete;
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        self.inner.do_step(t, h)?;
        self.set_in_step_mode = false;
        Ok(())
    }

    pub(crate) fn reset(&mut self) -> CallResult {
        self.set_in_step_mode = false;
        self.inner.reset()
    }

    /// After `fmi3SetFMUState`: the instance is where the state was taken, before any set.
    pub(crate) fn after_restore(&mut self) {
        self.set_in_step_mode = false;
        if self.inner.phase == Phase::EventMode
            && !self.event_mode_used
            && self.inner.interface == Interface::CoSimulation
        {
            self.inner.phase = Phase::StepComplete;
        }
    }
}
