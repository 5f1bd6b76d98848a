//! What the master steps: one instance of a unit, whatever standard or interface it speaks.
//!
//! [`crate::master`] drives every component through [`Component`] alone: values by value
//! reference, initialization with start, stop and tolerance, the exchange at a communication
//! point, the step and the end. FMI 2.0 co-simulation instances ([`crate::instance`]) and FMI 3.0
//! co-simulation instances ([`crate::instance3`]) implement it; another kind of unit (a Model
//! Exchange FMU under an integrator of this library) plugs in by implementing it and being
//! returned from [`crate::loader::Fmu::instantiate`].
//!
//! A trait, so that a new kind adds one `impl` and touches no match of the master. The master
//! holds each instance as a [`Unit`], which names this library's two co-simulation kinds by
//! type and keeps any other behind the trait: their calls then inline into the master's loop
//! instead of going through an indirect call that returns its status through memory. Every
//! method is called in the master's hot path with buffers the master owns, so implementations
//! must not allocate there.

/// An FMU call that did not succeed: the C function called and the status it returned, by their
/// names in the standard (`"fmi3DoStep"`, `"fmi3Discard"`). OK and Warning are success.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failed {
    /// The function, e.g. `fmi2GetReal`.
    pub call: &'static str,
    /// The status it returned, e.g. `fmi2Error`, or what else went wrong (`a status outside
    /// fmi3Status`).
    pub status: &'static str,
}

/// Result of one call of a [`Component`].
pub type Called = Result<(), Failed>;

/// One instance of a unit that the master initializes, exchanges values with and steps.
///
/// The master calls, per run:
/// 1. [`Component::set_real`] and the other setters for start values;
/// 2. [`Component::enter_initialization`], then, once every component is there,
///    [`Component::exit_initialization`];
/// 3. at every communication point `t`: the getters of the values that depend on none of its
///    connected inputs, then the setters of the inputs some output depends on and the getters
///    of the other values, framed by [`Component::begin_exchange`] and
///    [`Component::end_exchange`] where the component is read after a set at that point, then
///    the setters of the inputs no output depends on (see [`crate::master`]);
/// 4. [`Component::step`] from `t` to `t + h`, except after the last point;
/// 5. [`Component::terminate`]; a later run may call [`Component::reset`] and start again at 1.
///
/// Slices of value references and values passed together have the same length (the master's
/// buffers); an implementation returns [`Failed`] rather than panicking when they do not.
pub trait Component: std::fmt::Debug {
    /// The instance name given at instantiation.
    fn name(&self) -> &str;
    /// Sets Float64 (FMI 2.0: Real) values.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Called;
    /// Sets Int32 (FMI 2.0: Integer, Enumeration) values.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Called;
    /// Sets Boolean values.
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Called;
    /// Sets String values.
    fn set_string(&mut self, vrs: &[u32], values: &[std::ffi::CString]) -> Called;
    /// Gets Float64 (Real) values.
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Called;
    /// Gets Int32 (Integer, Enumeration) values.
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Called;
    /// Gets Boolean values.
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Called;
    /// Enters Initialization Mode for a run from `start` to `stop` (FMI 2.0: with
    /// `fmi2SetupExperiment` before).
    fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Called;
    /// Leaves Initialization Mode.
    fn exit_initialization(&mut self) -> Called;
    /// Before the inputs of communication point `t` are set (FMI 3.0 with Event Mode: enters it).
    fn begin_exchange(&mut self, t: f64) -> Called {
        let _ = t;
        Ok(())
    }
    /// After the outputs of communication point `t` were read (FMI 3.0 with Event Mode: updates
    /// the discrete states and enters Step Mode).
    fn end_exchange(&mut self, t: f64) -> Called {
        let _ = t;
        Ok(())
    }
    /// Advances from `t` to `t + h` with the inputs held.
    fn step(&mut self, t: f64, h: f64) -> Called;
    /// Ends the run.
    fn terminate(&mut self) -> Called;
    /// Back to the state after instantiation, for another run.
    fn reset(&mut self) -> Called;
    /// What the integration counted since the last reset, for a component integrated by this
    /// library (Model Exchange, [`crate::me`]); `None` for the others.
    fn counts(&self) -> Option<crate::me::Counts> {
        None
    }
}

/// One instance as the master holds it: an FMI 2.0 or FMI 3.0 co-simulation instance of this
/// library by its type, any other [`Component`] (a Model Exchange FMU under [`crate::me`])
/// behind the trait. It is a [`Component`] itself, each call going to the instance's own.
#[derive(Debug)]
pub enum Unit {
    /// An FMI 2.0 co-simulation instance.
    Fmi2(crate::instance::Instance),
    /// An FMI 3.0 co-simulation instance.
    Fmi3(crate::instance3::Instance3),
    /// Any other kind.
    Other(Box<dyn Component>),
}

/// `$call` on the instance inside `$unit`, bound to `$c`, whatever its kind.
macro_rules! each {
    ($unit:expr, $c:ident => $call:expr) => {
        match $unit {
            Unit::Fmi2($c) => $call,
            Unit::Fmi3($c) => $call,
            Unit::Other($c) => $call,
        }
    };
}

impl Component for Unit {
    fn name(&self) -> &str {
        each!(self, c => c.name())
    }
    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Called {
        each!(self, c => c.set_real(vrs, values))
    }
    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Called {
        each!(self, c => c.set_integer(vrs, values))
    }
    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Called {
        each!(self, c => c.set_boolean(vrs, values))
    }
    fn set_string(&mut self, vrs: &[u32], values: &[std::ffi::CString]) -> Called {
        each!(self, c => c.set_string(vrs, values))
    }
    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Called {
        each!(self, c => c.get_real(vrs, values))
    }
    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Called {
        each!(self, c => c.get_integer(vrs, values))
    }
    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Called {
        each!(self, c => c.get_boolean(vrs, values))
    }
    fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Called {
        each!(self, c => c.enter_initialization(tolerance, start, stop))
    }
    fn exit_initialization(&mut self) -> Called {
        each!(self, c => c.exit_initialization())
    }
    #[inline]
    fn begin_exchange(&mut self, t: f64) -> Called {
        each!(self, c => c.begin_exchange(t))
    }
    #[inline]
    fn end_exchange(&mut self, t: f64) -> Called {
        each!(self, c => c.end_exchange(t))
    }
    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Called {
        each!(self, c => c.step(t, h))
    }
    fn terminate(&mut self) -> Called {
        each!(self, c => c.terminate())
    }
    fn reset(&mut self) -> Called {
        each!(self, c => c.reset())
    }
    fn counts(&self) -> Option<crate::me::Counts> {
        each!(self, c => c.counts())
    }
}
