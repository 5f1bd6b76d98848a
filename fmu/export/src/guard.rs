//! The one guard of every call on an instance, for FMI 2.0 and FMI 3.0 alike: pointer check,
//! state check, panic containment, status and log message; and the release of an instance.
//! `fmi2Status` and `fmi3Status` are the same C type with the same codes, so one guard answers
//! both.

use std::ffi::c_void;

use fmi_sys::{fmi2 as sys2, fmi3 as sys3};

use crate::Model;
use crate::instance::{CallResult, Failure, Instance, Kind, Mask, Phase};
use crate::logger::Level;
use crate::panic::catch;

/// The status of a call, as both standards' C types hold it.
pub(crate) type Status = sys2::fmi2Status;

pub(crate) const OK: Status = sys2::fmi2Status_fmi2OK;
pub(crate) const DISCARD: Status = sys2::fmi2Status_fmi2Discard;
pub(crate) const ERROR: Status = sys2::fmi2Status_fmi2Error;
pub(crate) const FATAL: Status = sys2::fmi2Status_fmi2Fatal;

const _: () = assert!(
    sys3::fmi3Status_fmi3OK == OK
        && sys3::fmi3Status_fmi3Discard == DISCARD
        && sys3::fmi3Status_fmi3Error == ERROR
        && sys3::fmi3Status_fmi3Fatal == FATAL
);

/// An instance as a C pointer names it: the FMI 2.0 one, or the FMI 3.0 one that wraps it.
pub(crate) trait Guarded {
    /// The model of the instance.
    type Model: Model;
    /// The magic word and the model's description are this type's.
    fn is_valid(&self) -> bool;
    /// Clears the magic word before the instance is released.
    fn invalidate(&mut self);
    /// The FMI 2.0 instance: state machine, values, model.
    fn inner(&mut self) -> &mut Instance<Self::Model>;
}

impl<M: Model> Guarded for Instance<M> {
    type Model = M;
    fn is_valid(&self) -> bool {
        Instance::is_valid(self)
    }
    fn invalidate(&mut self) {
        Instance::invalidate(self);
    }
    fn inner(&mut self) -> &mut Instance<M> {
        self
    }
}

/// Runs `body` on the instance behind `c` if `mask` allows the call in its state.
///
/// # Safety
/// `c` is null or a pointer to a live `G` made by this layer's instantiate function of the same
/// standard, and no other call on that instance runs at the same time (both standards require
/// calls on one instance to be serialized).
#[inline(always)] // into every C function: one frame per call
pub(crate) unsafe fn guard<G: Guarded>(
    c: *mut c_void,
    function: &str,
    mask: Mask,
    body: impl FnOnce(&mut G) -> CallResult<Status>,
) -> Status {
    let ptr = c.cast::<G>();
    if ptr.is_null() {
        return ERROR;
    }
    // SAFETY: by the contract above `ptr` points to a live instance, and this is the only
    // reference to it while the call runs.
    let instance = unsafe { &mut *ptr };
    if !instance.is_valid() {
        return ERROR;
    }
    if let Err(failure) = instance.inner().check_phase(mask) {
        return report(instance.inner(), function, failure);
    }
    match catch(|| body(&mut *instance)) {
        Ok(Ok(status)) => status,
        Ok(Err(failure)) => report(instance.inner(), function, failure),
        Err(panic) => contain(instance.inner(), function, &panic),
    }
}

/// Logs a failed call; a model failure leaves the instance in the error state.
#[cold]
#[inline(never)]
fn report<M: Model>(instance: &mut Instance<M>, function: &str, failure: Failure) -> Status {
    let (kind, message) = failure.into_parts();
    instance.error(function, &message);
    if kind == Kind::Model {
        instance.fail();
    }
    ERROR
}

/// Logs a panic caught at the boundary and makes the instance unusable.
#[cold]
#[inline(never)]
fn contain<M: Model>(instance: &mut Instance<M>, function: &str, panic: &str) -> Status {
    instance.phase = Phase::Fatal;
    let text = format!("{function}: internal error, instance unusable: {panic}");
    instance.log.message(Level::Fatal, &text);
    FATAL
}

/// `fmi2FreeInstance`, `fmi3FreeInstance`.
///
/// A pointer freed already cannot be checked soundly: reading the block after its release is
/// undefined behaviour, whatever the magic word holds. Both standards make a second free the
/// importer's error, so no test calls it; the cleared magic word is only a best effort.
///
/// # Safety
/// `c` is null or a pointer to a live `G` made by this layer, not yet freed.
pub(crate) unsafe fn free<G: Guarded>(c: *mut c_void) {
    let ptr = c.cast::<G>();
    if ptr.is_null() {
        return;
    }
    // SAFETY: a live instance by the contract; the magic word catches most stale pointers, and
    // clearing it before the memory is released makes a second free of the same pointer a no-op
    // as long as the allocator has not reused the block.
    unsafe {
        if !(*ptr).is_valid() {
            return;
        }
        (*ptr).invalidate();
        let _ = catch(|| drop(Box::from_raw(ptr)));
    }
}
