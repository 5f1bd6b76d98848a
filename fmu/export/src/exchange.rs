//! The C side of the Model Exchange functions, written once for FMI 2.0 and FMI 3.0: each
//! standard's boundary names the function and the states it is allowed in, and forwards here.

use std::ffi::c_void;

use crate::Model;
use crate::boundary::{out, slice, slice_mut};
use crate::guard::{Guarded, OK, Status, guard};
use crate::instance::{Instance, Mask};

/// A vector of Model Exchange reals the importer reads.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Vector {
    States,
    Derivatives,
    EventIndicators,
    Nominals,
}

impl Vector {
    /// Its length, and the argument name of the length, as FMI 2.0 and 3.0 spell it.
    fn len<M: Model>(self) -> (usize, &'static str) {
        match self {
            Vector::EventIndicators => (M::INFO.event_indicator_count(), "ni"),
            _ => (M::INFO.state_count(), "nx"),
        }
    }
}

/// `SetTime`.
///
/// # Safety
/// As for [`guard`].
pub(crate) unsafe fn set_time<G: Guarded>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
    time: f64,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<G>(c, f, mask, |inst| inst.inner().set_time(time).map(|()| OK)) }
}

/// `SetContinuousStates`.
///
/// # Safety
/// As for [`guard`]; `x` points to `nx` readable values.
pub(crate) unsafe fn set_continuous_states<G: Guarded>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
    x: *const f64,
    nx: usize,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |inst| {
            Instance::<G::Model>::check_length("nx", nx, G::Model::INFO.state_count())?;
            let x = slice(x, nx, "x")?;
            inst.inner().set_continuous_states(x).map(|()| OK)
        })
    }
}

/// `GetContinuousStates`, `GetDerivatives`, `GetEventIndicators`, `GetNominalsOfContinuousStates`.
///
/// # Safety
/// As for [`guard`]; `values` points to `n` writable values.
pub(crate) unsafe fn get_vector<G: Guarded>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
    which: Vector,
    values: *mut f64,
    n: usize,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |inst| {
            let (expected, name) = which.len::<G::Model>();
            Instance::<G::Model>::check_length(name, n, expected)?;
            let out = slice_mut(values, n, "values")?;
            let inner = inst.inner();
            match which {
                Vector::States => inner.get_continuous_states(out)?,
                Vector::Derivatives => inner.get_derivatives(out)?,
                Vector::EventIndicators => inner.get_event_indicators(out)?,
                Vector::Nominals => Instance::<G::Model>::get_nominals(out),
            }
            Ok(OK)
        })
    }
}

/// `EnterEventMode` of FMI 2.0 Model Exchange.
///
/// # Safety
/// As for [`guard`].
pub(crate) unsafe fn enter_event_mode<G: Guarded>(c: *mut c_void, f: &str, mask: Mask) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |inst| {
            inst.inner().enter_event_mode();
            Ok(OK)
        })
    }
}

/// `EnterContinuousTimeMode`.
///
/// # Safety
/// As for [`guard`].
pub(crate) unsafe fn enter_continuous_time_mode<G: Guarded>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |inst| {
            inst.inner().enter_continuous_time_mode();
            Ok(OK)
        })
    }
}

/// `CompletedIntegratorStep`: the models have no step events and never ask to stop.
///
/// # Safety
/// As for [`guard`]; both out-pointers are writable.
pub(crate) unsafe fn completed_integrator_step<G: Guarded, B: From<bool>>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |_| {
            *out(enter_event_mode, "enterEventMode")? = B::from(false);
            *out(terminate_simulation, "terminateSimulation")? = B::from(false);
            Ok(OK)
        })
    }
}

/// `fmi3GetNumberOfContinuousStates`, `fmi3GetNumberOfEventIndicators`.
///
/// # Safety
/// As for [`guard`]; `n` is writable.
pub(crate) unsafe fn count<G: Guarded>(
    c: *mut c_void,
    f: &str,
    mask: Mask,
    which: Vector,
    n: *mut usize,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<G>(c, f, mask, |_| {
            *out(n, "n")? = which.len::<G::Model>().0;
            Ok(OK)
        })
    }
}
