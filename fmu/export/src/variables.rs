//! Variable tables: the one place where a variable's name, value reference, causality, variability,
//! initial, unit, start, range and description are written. The model description XML, the start
//! values of an instance and every check at the C boundary are derived from it.

use std::ffi::CString;

/// FMI 2.0 base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    /// `fmi2Real`
    Real,
    /// `fmi2Integer`
    Integer,
    /// `fmi2Boolean`
    Boolean,
    /// `fmi2String`
    String,
}

impl Type {
    /// The XML element name and the word used in log messages.
    pub const fn name(self) -> &'static str {
        match self {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
            Type::String => "String",
        }
    }
}

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Independent parameter set by the user.
    Parameter,
    /// Computed from parameters in initialization mode.
    CalculatedParameter,
    /// Input set by the master.
    Input,
    /// Output read by the master.
    Output,
    /// Internal variable exposed for inspection.
    Local,
}

impl Causality {
    const fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May change between communication steps.
    Tunable,
    /// Changes only at communication points.
    Discrete,
    /// Changes continuously in time.
    Continuous,
}

impl Variability {
    const fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// The start value is used as is.
    Exact,
    /// The start value is a guess.
    Approx,
    /// Computed by the FMU; no start value.
    Calculated,
}

impl Initial {
    const fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// Start value of a variable, of its own type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// No start value (calculated variables).
    None,
    /// Real start value.
    Real(f64),
    /// Integer start value.
    Integer(i32),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    String(&'static str),
}

/// One scalar variable of a model. Build it with the `const` constructors, for example
/// `Variable::real(0, "p_cmd", "Commanded pressure").input(30e3).unit("Pa")`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Value reference; equal to the variable's position in its table.
    pub vr: u32,
    /// Name, unique in the model.
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Base type.
    pub ty: Type,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial` attribute, written only where FMI 2.0 allows a choice.
    pub initial: Option<Initial>,
    /// Start value.
    pub start: Start,
    /// Unit name (Real only), declared in the model's unit definitions.
    pub unit: Option<&'static str>,
    /// Smallest allowed value (Real and Integer).
    pub min: Option<f64>,
    /// Largest allowed value (Real and Integer).
    pub max: Option<f64>,
    /// For outputs: value references of the inputs it depends on directly at a communication point
    /// (co-simulation); for Model Exchange also the states it depends on, and for a state
    /// derivative the states and inputs it depends on.
    pub depends_on: &'static [u32],
    /// Model Exchange: this variable is the time derivative of the continuous state with this
    /// value reference. The continuous-state vector is the states of these variables, in table order.
    pub derivative: Option<u32>,
    /// Model Exchange: the nominal value of a continuous state (1 when absent), which a solver
    /// scales its absolute tolerance by.
    pub nominal: Option<f64>,
    /// Model Exchange: this variable is an event indicator; the event-indicator vector is these
    /// variables, in table order.
    pub event_indicator: bool,
}

impl Variable {
    const fn new(vr: u32, name: &'static str, description: &'static str, ty: Type) -> Self {
        Variable {
            vr,
            name,
            description,
            ty,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: Start::None,
            unit: None,
            min: None,
            max: None,
            depends_on: &[],
            derivative: None,
            nominal: None,
            event_indicator: false,
        }
    }

    /// A Real variable (local until a causality is chosen).
    pub const fn real(vr: u32, name: &'static str, description: &'static str) -> Self {
        Self::new(vr, name, description, Type::Real)
    }

    /// An Integer variable.
    pub const fn integer(vr: u32, name: &'static str, description: &'static str) -> Self {
        Self::new(vr, name, description, Type::Integer)
    }

    /// A Boolean variable.
    pub const fn boolean(vr: u32, name: &'static str, description: &'static str) -> Self {
        Self::new(vr, name, description, Type::Boolean)
    }

    /// A fixed parameter with its start value (of the variable's type).
    pub const fn parameter(mut self, start: Start) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start = start;
        self
    }

    /// Makes a parameter tunable: it may be set between communication steps.
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// A continuous input with its start value.
    pub const fn input(mut self, start: Start) -> Self {
        self.causality = Causality::Input;
        self.variability = self.time_variability();
        self.initial = None;
        self.start = start;
        self
    }

    /// An output computed by the model.
    pub const fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self.variability = self.time_variability();
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }

    /// A parameter computed in initialization mode from the other parameters.
    pub const fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }

    /// A local variable computed by the model (a state, a derivative, an event indicator),
    /// readable but never set by the importer.
    pub const fn local(mut self) -> Self {
        self.causality = Causality::Local;
        self.variability = self.time_variability();
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }

    /// Model Exchange: declares this variable the time derivative of the state `state`.
    pub const fn derivative(mut self, state: u32) -> Self {
        self.derivative = Some(state);
        self
    }

    /// Model Exchange: the nominal value of a continuous state.
    pub const fn nominal(mut self, nominal: f64) -> Self {
        self.nominal = Some(nominal);
        self
    }

    /// Model Exchange: declares this variable an event indicator (a state event where it
    /// changes sign).
    pub const fn event_indicator(mut self) -> Self {
        self.event_indicator = true;
        self
    }

    /// Continuous for Real, discrete for the other types (FMI 2.0 allows `continuous` only for Real).
    const fn time_variability(&self) -> Variability {
        match self.ty {
            Type::Real => Variability::Continuous,
            _ => Variability::Discrete,
        }
    }

    /// Declares the unit (one of the model's unit definitions).
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    /// Declares the smallest allowed value.
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Declares the largest allowed value.
    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// For an output: the inputs it depends on directly (direct feedthrough).
    pub const fn depends_on(mut self, inputs: &'static [u32]) -> Self {
        self.depends_on = inputs;
        self
    }

    /// Whether the master may set this variable while the instance is in the given phase
    /// (FMI 2.0, sections 3.2.3 and 4.2.4: before and in initialization mode every non-constant
    /// variable with an exact or approximate start value; afterwards only inputs and tunable
    /// parameters; in Model Exchange's Continuous-Time Mode only continuous inputs).
    pub(crate) fn settable(&self, initialized: bool, continuous_time: bool) -> bool {
        if continuous_time {
            self.causality == Causality::Input && self.variability == Variability::Continuous
        } else if initialized {
            self.causality == Causality::Input
                || (self.causality == Causality::Parameter
                    && self.variability == Variability::Tunable)
        } else {
            matches!(self.causality, Causality::Input)
                || matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx))
        }
    }

    pub(crate) const fn causality_name(&self) -> &'static str {
        self.causality.name()
    }

    pub(crate) const fn variability_name(&self) -> &'static str {
        self.variability.name()
    }

    pub(crate) fn initial_name(&self) -> Option<&'static str> {
        self.initial.map(Initial::name)
    }
}

/// The values of all variables of one instance, indexed by value reference.
///
/// Each type has its own array as long as the table, so that a value reference indexes it
/// directly; the slots of the other types are unused.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    pub(crate) reals: Box<[f64]>,
    pub(crate) integers: Box<[i32]>,
    pub(crate) booleans: Box<[bool]>,
    pub(crate) strings: Box<[CString]>,
}

impl Values {
    /// All variables at their start values (zero where there is none).
    pub fn from_table(table: &[Variable]) -> Self {
        let n = table.len();
        let mut values = Values {
            reals: vec![0.0; n].into_boxed_slice(),
            integers: vec![0; n].into_boxed_slice(),
            booleans: vec![false; n].into_boxed_slice(),
            strings: vec![CString::default(); n].into_boxed_slice(),
        };
        for (i, var) in table.iter().enumerate() {
            match var.start {
                Start::None => {}
                Start::Real(x) => values.reals[i] = x,
                Start::Integer(x) => values.integers[i] = x,
                Start::Boolean(x) => values.booleans[i] = x,
                Start::String(x) => values.strings[i] = CString::new(x).unwrap_or_default(),
            }
        }
        values
    }

    /// The Real variable `vr`.
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }

    /// Sets the Real variable `vr`.
    #[inline]
    pub fn set_real(&mut self, vr: u32, value: f64) {
        self.reals[vr as usize] = value;
    }

    /// The Integer variable `vr`.
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.integers[vr as usize]
    }

    /// Sets the Integer variable `vr`.
    #[inline]
    pub fn set_integer(&mut self, vr: u32, value: i32) {
        self.integers[vr as usize] = value;
    }

    /// The Boolean variable `vr`.
    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.booleans[vr as usize]
    }

    /// Sets the Boolean variable `vr`.
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, value: bool) {
        self.booleans[vr as usize] = value;
    }
}
