//! FMI 2.0 co-simulation export layer.
//!
//! A model implements the safe [`Model`] trait over a variable table ([`Variable`]s, one per
//! value reference) and the [`Values`] store the layer keeps for it; [`export_fmu!`] then emits
//! every function of the FMI 2.0 co-simulation API over that type. The layer owns everything the
//! standard asks of an FMU that is not physics:
//!
//! - the state machine of FMI 2.0 (section 4.2.4): a call in a state where the standard forbids
//!   it is refused with fmi2Error and an "illegal call sequence" message naming the function and
//!   the state;
//! - the checks of `fmi2Instantiate`: GUID, co-simulation type, instance name, callbacks, and the
//!   resource location parsed as a `file:` URI;
//! - argument checks: null pointers, unknown value references, the wrong type for a value
//!   reference, variables that may not be set in the current state, NaN and infinite values and
//!   values outside a variable's `min`/`max`, each refused with a message naming the variable;
//! - logging through the importer's callback with the standard categories and
//!   `fmi2SetDebugLogging` filtering; messages are formatted before the call;
//! - panic containment: a panic inside the model is caught at the boundary, logged, answered with
//!   fmi2Fatal, and every later call on that instance except `fmi2FreeInstance` returns fmi2Error;
//! - FMU states: get, set, free and serialization of every variable, the layer's own state
//!   (time, phase) and the model's internal state ([`Model::save`], [`Model::restore`]);
//! - [`variables!`]: each variable declared once, with the value references, the table rows and
//!   the reading of the model struct derived from that declaration;
//! - the model description, derived from the same table ([`model_description`]).
//!
//! The same binary exports FMI 3.0 co-simulation over the same model (the `fmi3` module,
//! [`model_description3`]).
//!
//! A call that is refused for its arguments or its timing changes nothing, down to the bytes of
//! the instance's serialized state (a get checks every value reference it names before it
//! computes the outputs), so the instance stays usable; a failure of the model itself (an infeasible synthesis, an error in a step) moves the
//! instance to the error state, from which `fmi2Reset`, `fmi2SetFMUstate` or `fmi2FreeInstance`
//! lead out.
//!
//! All state lives in the instance: any number of instances of any models live in one process,
//! in any threads (calls on one instance must be serialized, as FMI 2.0 requires).
//!
//! ## Outputs
//! The layer calls [`Model::init_outputs`] (in initialization mode) or [`Model::update_outputs`]
//! (afterwards) before it answers a get, whenever a set or a step happened since the last
//! refresh. Models therefore never compute outputs that nobody reads, and an output read right
//! after its inputs were set (direct feedthrough) is always current.

#![deny(clippy::undocumented_unsafe_blocks)]

mod boundary;
mod declare;
mod exchange;
mod fmi3;
mod guard;
mod instance;
mod logger;
mod macros;
mod panic;
mod state;
mod units;
mod variables;
mod xml;

#[doc(hidden)]
pub mod __private {
    pub use crate::boundary::*;
    pub use crate::fmi3::boundary as fmi3;
    pub use crate::instance::Mask;
    pub use crate::logger::Callback3;
    pub use crate::state::{
        HEADER_LEN as STATE_HEADER_LEN, TRAILER_LEN as STATE_TRAILER_LEN, payload_checksum, reseal,
    };
    pub use fmi_sys::fmi2 as sys;
    pub use fmi_sys::fmi3 as sys3;
}

pub use declare::table;
pub use fmi3::{assert_kept_model_description3, assert_model_description3, model_description3};
pub use logger::{CATEGORIES, Level, Log};
pub use state::{FORMAT_VERSION, StateError, StateReader, StateWriter};
pub use units::{SI_UNITS, Unit};
pub use variables::{Causality, Initial, Start, Type, Values, Variability, Variable};
pub use xml::{assert_model_description, interface_hash, model_description};

use std::fmt;

/// Static description of a model: what its model description says.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    /// `modelIdentifier`: the name of the binary and of the `.fmu`.
    pub model_identifier: &'static str,
    /// `modelName`.
    pub model_name: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Version of the model.
    pub version: &'static str,
    /// Variable table; `variables[i].vr == i`.
    pub variables: &'static [Variable],
    /// Units beyond [`SI_UNITS`] that the variables use.
    pub extra_units: &'static [Unit],
    /// `DefaultExperiment`: start time, stop time and step size \[s\].
    pub default_experiment: (f64, f64, f64),
    /// Whether the FMU also offers Model Exchange (the model implements [`Model::evaluate`] and
    /// [`Model::update_discrete_states`]); its continuous states, derivatives and event
    /// indicators are those the table declares (`derivative`, `event_indicator`).
    pub model_exchange: bool,
}

impl ModelInfo {
    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The state derivatives, in the order of the continuous-state vector.
    pub fn derivatives(&self) -> impl Iterator<Item = &'static Variable> + use<> {
        self.variables.iter().filter(|v| v.derivative.is_some())
    }

    /// Value references of the continuous states, in the order of the state vector.
    pub fn states(&self) -> impl Iterator<Item = u32> + use<> {
        self.derivatives().filter_map(|v| v.derivative)
    }

    /// Number of continuous states.
    pub fn state_count(&self) -> usize {
        self.derivatives().count()
    }

    /// The event indicators, in the order of the event-indicator vector.
    pub fn event_indicators(&self) -> impl Iterator<Item = &'static Variable> + use<> {
        self.variables.iter().filter(|v| v.event_indicator)
    }

    /// Number of event indicators.
    pub fn event_indicator_count(&self) -> usize {
        self.event_indicators().count()
    }
}

/// What a Model Exchange event changed ([`Model::update_discrete_states`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// The model set new values of continuous states (a re-initialization).
    pub states_changed: bool,
    /// The time of the next time event, if the model has one.
    pub next_event_time: Option<f64>,
}

/// A failure of the model, reported to the importer through the logger with fmi2Error.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// What went wrong, naming the variables involved.
    pub message: String,
}

impl ModelError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        ModelError {
            message: message.into(),
        }
    }

    /// A parameter with an unusable value.
    pub fn parameter(name: &str, value: f64, reason: &str) -> Self {
        ModelError {
            message: format!("parameter {name} = {value}: {reason}"),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ModelError {}

/// A model that the layer exports as an FMI 2.0 co-simulation FMU.
///
/// Variables live in the [`Values`] store the layer hands to every method; the model keeps only
/// its internal state (integrator state, observer state, synthesised gains). All methods are
/// called with validated inputs: every Real and Integer that reached the store is finite and
/// within its declared range.
pub trait Model: Clone + Send + 'static {
    /// The model's description and variable table.
    const INFO: &'static ModelInfo;

    /// A fresh instance, before any parameter is set (`fmi2Instantiate`).
    fn new() -> Self;

    /// Back to what [`Model::new`] gives (`fmi2Reset`, `fmi3Reset`). A model may keep, out of
    /// sight, what is a pure function of its parameters and checked against them before use
    /// (the synthesised gains, kept with the design they came from), so that an instance reset
    /// and initialized again with the same parameters does not compute it again.
    fn reset(&mut self) {
        *self = Self::new();
    }

    /// Computes the outputs and calculated parameters in initialization mode, at the start time,
    /// from the parameters and inputs set so far, so that masters may read them before the first
    /// step.
    fn init_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError>;

    /// `fmi2ExitInitializationMode`: the parameters are final; validate them and build the
    /// internal state for the first step.
    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError>;

    /// Computes the outputs at communication point `time` from the inputs set at `time` and the
    /// internal state.
    fn update_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError>;

    /// Advances the internal state from `time` to `time + step`, with the inputs held. The
    /// outputs in `values` are those of [`Model::update_outputs`] at `time` for these inputs, so
    /// a model whose state update needs its own output (a controller's applied command) reads it
    /// there instead of computing it again.
    fn do_step(&mut self, values: &mut Values, time: f64, step: f64) -> Result<(), ModelError>;

    /// Whether [`Model::do_step`] reads outputs of [`Model::update_outputs`]. A model that steps
    /// from its inputs and internal state alone says `false`, and the layer does not compute
    /// outputs before a step that no one reads.
    const STEP_READS_OUTPUTS: bool = true;

    /// Writes the internal state that the variable values do not hold (integrator, observer, PID
    /// integral), so that [`Model::restore`] reproduces it bit for bit. The layer serialises every
    /// variable value itself.
    fn save(&self, out: &mut StateWriter);

    /// Reads back what [`Model::save`] wrote; `values` are the variable values of the same state,
    /// already restored, from which the model reads its parameters again.
    fn restore(&mut self, values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError>;

    /// Takes over the model of an FMU state being restored into this instance
    /// (`fmi2SetFMUstate`, `fmi3SetFMUState`); `values` are the state's variable values. By
    /// default a copy. A model whose [`Model::restore`] left out what is a pure function of the
    /// parameters (the synthesised gains) makes it here, where what this instance keeps can
    /// serve. An error refuses the restore: the model must then be unchanged.
    fn adopt(&mut self, state: &Self, values: &Values) -> Result<(), ModelError> {
        let _ = values;
        self.clone_from(state);
        Ok(())
    }

    /// Model Exchange, at the end of initialization (after [`Model::exit_initialization`]): the
    /// continuous states in `values` hold their initial values; the model sets its discrete
    /// state (a branch in force) and refuses what it cannot run as Model Exchange.
    fn enter_model_exchange(&mut self, _values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        Err(ModelError::new(format!(
            "{} does not offer Model Exchange",
            Self::INFO.model_identifier
        )))
    }

    /// Model Exchange: computes the state derivatives, the event indicators and the outputs at
    /// `time` from the continuous states in `values`, the inputs and the discrete state, which
    /// stays as it is (a solver never integrates across a switch).
    fn evaluate(&mut self, _values: &mut Values, _time: f64) -> Result<(), ModelError> {
        Err(ModelError::new(format!(
            "{} does not offer Model Exchange",
            Self::INFO.model_identifier
        )))
    }

    /// Model Exchange, at an event (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`): updates
    /// the discrete state from the values at `time`, which [`Model::evaluate`] computed before.
    fn update_discrete_states(
        &mut self,
        _values: &mut Values,
        _time: f64,
        _log: &Log,
    ) -> Result<EventUpdate, ModelError> {
        Ok(EventUpdate::default())
    }
}
