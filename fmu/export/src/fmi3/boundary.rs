//! The C side of every fmi3 function, generic over the model; `export_fmu!` forwards the exported
//! fmi3 symbols here. Beside the FMI 2.0 boundary and the logger, the only `unsafe` of the layer.
//!
//! `fmi3Boolean` is C's `bool`; arguments and arrays of it are read as bytes (any non-zero byte is
//! true), so that an importer passing another value than 0 or 1 cannot make Rust read an invalid
//! `bool`.

use std::ffi::{CStr, c_char, c_void};

use fmi_sys::fmi3 as sys;

use super::xml::{TIME, time_vr};
use super::{Instance3, allowed};
use crate::Model;
use crate::boundary::{out, slice, slice_mut};
use crate::instance::{CallResult, Failure, Phase, Snapshot};
use crate::logger::{Callback3, Level, Log};
use crate::panic::catch;
use crate::xml::guid;

const OK: sys::fmi3Status = sys::fmi3Status_fmi3OK;
const ERROR: sys::fmi3Status = sys::fmi3Status_fmi3Error;
const FATAL: sys::fmi3Status = sys::fmi3Status_fmi3Fatal;

/// The common guard of every call on an instance: pointer check, state check, panic
/// containment, status and log message.
///
/// # Safety
/// `c` is null or a pointer returned by `instantiate_co_simulation::<M>` and not yet freed.
unsafe fn call<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    mask: u8,
    body: impl FnOnce(&mut Instance3<M>) -> CallResult,
) -> sys::fmi3Status {
    let ptr = c.cast::<Instance3<M>>();
    if ptr.is_null() {
        return ERROR;
    }
    // SAFETY: by the contract above `ptr` points to a live instance; calls on one instance are
    // serialized by the importer (FMI 3.0, 2.2.5), so this is the only reference.
    let instance = unsafe { &mut *ptr };
    if !instance.is_valid() {
        return ERROR;
    }
    if let Err(failure) = instance.inner.check_phase(mask) {
        return report(instance, function, failure);
    }
    match catch(|| body(&mut *instance)) {
        Ok(Ok(())) => OK,
        Ok(Err(failure)) => report(instance, function, failure),
        Err(panic) => contain(instance, function, &panic),
    }
}

/// The guard of a call whose body runs no model code and cannot panic (a change of state and
/// writes through checked out-pointers): [`call`] without the panic containment, which costs a
/// few thread-local accesses per call and is paid by the Event Mode calls of every
/// communication point (`fmi3EnterEventMode`, `fmi3UpdateDiscreteStates`, `fmi3EnterStepMode`).
///
/// # Safety
/// As for [`call`].
unsafe fn state_call<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    mask: u8,
    body: impl FnOnce(&mut Instance3<M>) -> CallResult,
) -> sys::fmi3Status {
    let ptr = c.cast::<Instance3<M>>();
    if ptr.is_null() {
        return ERROR;
    }
    // SAFETY: as in `call`.
    let instance = unsafe { &mut *ptr };
    if !instance.is_valid() {
        return ERROR;
    }
    match instance
        .inner
        .check_phase(mask)
        .and_then(|()| body(instance))
    {
        Ok(()) => OK,
        Err(failure) => report(instance, function, failure),
    }
}

/// Logs a failed call; a model failure leaves the instance in the error state.
#[cold]
#[inline(never)]
fn report<M: Model>(
    instance: &mut Instance3<M>,
    function: &str,
    failure: Failure,
) -> sys::fmi3Status {
    match failure {
        Failure::Refused(message) => instance.inner.error(function, &message),
        Failure::Model(message) => {
            instance.inner.error(function, &message);
            instance.inner.fail();
        }
    }
    ERROR
}

/// Logs a panic caught at the boundary and makes the instance unusable.
#[cold]
#[inline(never)]
fn contain<M: Model>(instance: &mut Instance3<M>, function: &str, panic: &str) -> sys::fmi3Status {
    instance.inner.phase = Phase::Fatal;
    let text = format!("{function}: internal error, instance unusable: {panic}");
    instance.inner.log.message(Level::Fatal, &text);
    FATAL
}

fn refuse(message: impl Into<String>) -> CallResult {
    Err(Failure::Refused(message.into()))
}

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// Why an instantiation argument is unusable, if one is.
///
/// # Safety
/// Non-null strings are NUL-terminated; `required` points to `n_required` elements.
unsafe fn instantiation_problem<M: Model>(
    name: Option<&CStr>,
    token: sys::fmi3String,
    resource_path: sys::fmi3String,
    required: *const sys::fmi3ValueReference,
    n_required: usize,
) -> Option<String> {
    if name.is_none() {
        return Some("instanceName is null or empty".into());
    }
    let expected = guid(M::INFO);
    // SAFETY: a non-null token is NUL-terminated (contract above).
    match (!token.is_null()).then(|| unsafe { CStr::from_ptr(token) }.to_string_lossy()) {
        Some(t) if t == expected => {}
        Some(t) => {
            return Some(format!(
                "instantiationToken {t} does not match this binary's {expected}"
            ));
        }
        None => return Some("instantiationToken is a null pointer".into()),
    }
    // No model of this project reads resources; a given path must still be an absolute one.
    if !resource_path.is_null() {
        // SAFETY: a non-null path is NUL-terminated (contract above).
        let path = unsafe { CStr::from_ptr(resource_path) }.to_string_lossy();
        if !std::path::Path::new(path.as_ref()).is_absolute() {
            return Some(format!("resourcePath '{path}' is not an absolute path"));
        }
    }
    if n_required > 0 {
        // SAFETY: `required` points to `n_required` elements (contract above).
        let first = unsafe { slice(required, n_required, "requiredIntermediateVariables") };
        return Some(match first {
            Ok(vrs) => format!(
                "requiredIntermediateVariables names {} variables (first {}), but this FMU provides no \
                 intermediate update (providesIntermediateUpdate=false)",
                vrs.len(),
                vrs[0]
            ),
            Err(Failure::Refused(m) | Failure::Model(m)) => m,
        });
    }
    None
}

/// `fmi3InstantiateCoSimulation`.
///
/// # Safety
/// String arguments are null or NUL-terminated; `required` points to `n_required` elements;
/// `log_message`, when given, stays callable with `environment` while the instance lives.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: sys::fmi3String,
    instantiation_token: sys::fmi3String,
    resource_path: sys::fmi3String,
    _visible: u8,
    logging_on: u8,
    event_mode_used: u8,
    _early_return_allowed: u8,
    required: *const sys::fmi3ValueReference,
    n_required: usize,
    environment: sys::fmi3InstanceEnvironment,
    log_message: Option<Callback3>,
    _intermediate_update: *const c_void,
) -> sys::fmi3Instance {
    let Some(callback) = log_message else {
        return std::ptr::null_mut();
    };
    let log = Log::new3(callback, environment, logging_on != 0);
    // SAFETY: a non-null name is NUL-terminated (contract above).
    let name = (!instance_name.is_null())
        .then(|| unsafe { CStr::from_ptr(instance_name) })
        .filter(|n| !n.is_empty());
    let result = catch(|| {
        // SAFETY: forwarded contract.
        match unsafe {
            instantiation_problem::<M>(
                name,
                instantiation_token,
                resource_path,
                required,
                n_required,
            )
        } {
            Some(problem) => Err(problem),
            None => Ok(Instance3::<M>::new(log.clone(), event_mode_used != 0)),
        }
    });
    match result {
        Ok(Ok(instance)) => Box::into_raw(Box::new(instance)).cast(),
        Ok(Err(message)) => {
            log.message(
                Level::Error,
                &format!("fmi3InstantiateCoSimulation: {message}"),
            );
            std::ptr::null_mut()
        }
        Err(panic) => {
            log.message(
                Level::Fatal,
                &format!("fmi3InstantiateCoSimulation: internal error: {panic}"),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: this FMU is a
/// co-simulation FMU only; the importer is told so through its logger, if it gave one.
///
/// # Safety
/// `log_message`, when given, is callable with `environment`.
pub unsafe fn instantiate_other<M: Model>(
    function: &str,
    environment: sys::fmi3InstanceEnvironment,
    log_message: Option<Callback3>,
) -> sys::fmi3Instance {
    if let Some(callback) = log_message {
        Log::new3(callback, environment, false).message(
            Level::Error,
            &format!(
                "{function}: {} is a co-simulation FMU only",
                M::INFO.model_identifier
            ),
        );
    }
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
///
/// # Safety
/// `c` is null or a pointer returned by `instantiate_co_simulation::<M>`.
pub unsafe fn free_instance<M: Model>(c: sys::fmi3Instance) {
    let ptr = c.cast::<Instance3<M>>();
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

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// As for every call on an instance; `categories` points to `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys::fmi3Instance,
    logging_on: u8,
    n: usize,
    categories: *const sys::fmi3String,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SetDebugLogging", allowed::ANY, |inst| {
            let ptrs = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(ptrs.len());
            for p in ptrs {
                if p.is_null() {
                    return refuse("a category is a null pointer");
                }
                names.push(CStr::from_ptr(*p).to_str().unwrap_or("<not UTF-8>"));
            }
            inst.inner
                .log
                .set_debug(logging_on != 0, &names)
                .map_err(|unknown| Failure::Refused(format!("unknown log category '{unknown}'")))
        })
    }
}

/// `fmi3EnterInitializationMode`: the experiment's start and stop time; the tolerance is not
/// used (the models are solved exactly over each step).
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: sys::fmi3Instance,
    _tolerance_defined: u8,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: u8,
    stop_time: f64,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(
            c,
            "fmi3EnterInitializationMode",
            allowed::ENTER_INIT,
            |inst| {
                inst.inner
                    .setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
                inst.inner.enter_initialization()
            },
        )
    }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $mask:expr, |$inst:ident| $body:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance.
        pub unsafe fn $fn_name<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
            // SAFETY: forwarded contract.
            unsafe { call::<M>(c, $c_name, $mask, |$inst| $body) }
        }
    };
}

simple_call!(
    /// `fmi3ExitInitializationMode`: to Event Mode when the importer uses it, else to Step Mode.
    exit_initialization_mode, "fmi3ExitInitializationMode", allowed::EXIT_INIT, |inst| inst.exit_initialization()
);
/// `fmi3EnterEventMode`: from Step Mode, if the instance was made with `eventModeUsed`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_event_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    // SAFETY: forwarded contract; the body changes the state only.
    unsafe {
        state_call::<M>(c, "fmi3EnterEventMode", allowed::ENTER_EVENT, |inst| {
            inst.enter_event_mode()
        })
    }
}

/// `fmi3EnterStepMode`: from Event Mode.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_step_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    // SAFETY: forwarded contract; the body changes the state only.
    unsafe {
        state_call::<M>(c, "fmi3EnterStepMode", allowed::EVENT, |inst| {
            inst.enter_step_mode();
            Ok(())
        })
    }
}
simple_call!(
    /// `fmi3Terminate`.
    terminate, "fmi3Terminate", allowed::TERMINATE, |inst| inst.inner.terminate()
);
simple_call!(
    /// `fmi3Reset`.
    reset, "fmi3Reset", allowed::ANY, |inst| inst.reset()
);

/// Checks `nValues` against the value references: every variable of this FMU is a scalar.
#[inline]
fn scalar_values(n_vr: usize, n_values: usize) -> CallResult {
    if n_values == n_vr {
        Ok(())
    } else {
        refuse(format!(
            "nValues = {n_values}, but the {n_vr} value references name {n_vr} scalar variables"
        ))
    }
}

macro_rules! get_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $ty:ty, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi3Instance,
            vr: *const sys::fmi3ValueReference,
            n_vr: usize,
            value: *mut $ty,
            n_values: usize,
        ) -> sys::fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                call::<M>(c, $c_name, allowed::GET, |inst| {
                    scalar_values(n_vr, n_values)?;
                    inst.check_get(n_vr)?;
                    let vrs = slice(vr, n_vr, "valueReferences")?;
                    let out = slice_mut(value, n_values, "values")?;
                    inst.inner.$method(vrs, out)
                })
            }
        }
    };
}

/// `fmi3GetFloat64`, the independent variable `time` included.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
pub unsafe fn get_float64<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
    value: *mut f64,
    n_values: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3GetFloat64", allowed::GET, |inst| {
            scalar_values(n_vr, n_values)?;
            inst.check_get(n_vr)?;
            let vrs = slice(vr, n_vr, "valueReferences")?;
            let out = slice_mut(value, n_values, "values")?;
            let time = time_vr(M::INFO);
            if !vrs.contains(&time) {
                return inst.inner.get_reals(vrs, out);
            }
            for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
                if *vr == time {
                    *slot = inst.inner.time();
                } else {
                    inst.inner
                        .get_reals(std::slice::from_ref(vr), std::slice::from_mut(slot))?;
                }
            }
            Ok(())
        })
    }
}
get_call!(
    /// `fmi3GetInt32`.
    get_int32, "fmi3GetInt32", i32, get_integers
);
get_call!(
    /// `fmi3GetString`: pointers into the instance's own strings, valid until its next call.
    get_string, "fmi3GetString", sys::fmi3String, get_strings
);

/// `fmi3GetBoolean`.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
pub unsafe fn get_boolean<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
    value: *mut u8,
    n_values: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3GetBoolean", allowed::GET, |inst| {
            scalar_values(n_vr, n_values)?;
            inst.check_get(n_vr)?;
            let vrs = slice(vr, n_vr, "valueReferences")?;
            let out = slice_mut(value, n_values, "values")?;
            let mut ints = vec![0i32; n_vr];
            inst.inner.get_booleans(vrs, &mut ints)?;
            for (slot, x) in out.iter_mut().zip(ints) {
                *slot = u8::from(x != 0);
            }
            Ok(())
        })
    }
}

macro_rules! set_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $ty:ty, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi3Instance,
            vr: *const sys::fmi3ValueReference,
            n_vr: usize,
            value: *const $ty,
            n_values: usize,
        ) -> sys::fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                call::<M>(c, $c_name, allowed::SET, |inst| {
                    scalar_values(n_vr, n_values)?;
                    let vrs = slice(vr, n_vr, "valueReferences")?;
                    let values = slice(value, n_values, "values")?;
                    inst.inner.$method(vrs, values)?;
                    inst.after_set(n_vr);
                    Ok(())
                })
            }
        }
    };
}

/// `fmi3SetFloat64`; the independent variable `time` is never set.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
pub unsafe fn set_float64<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
    value: *const f64,
    n_values: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SetFloat64", allowed::SET, |inst| {
            scalar_values(n_vr, n_values)?;
            let vrs = slice(vr, n_vr, "valueReferences")?;
            let values = slice(value, n_values, "values")?;
            if vrs.contains(&time_vr(M::INFO)) {
                return refuse(format!(
                    "{TIME} is the independent variable: only fmi3DoStep advances it"
                ));
            }
            inst.inner.set_reals(vrs, values)?;
            inst.after_set(n_vr);
            Ok(())
        })
    }
}
set_call!(
    /// `fmi3SetInt32`.
    set_int32, "fmi3SetInt32", i32, set_integers
);

/// `fmi3SetBoolean`.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`.
pub unsafe fn set_boolean<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
    value: *const u8,
    n_values: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SetBoolean", allowed::SET, |inst| {
            scalar_values(n_vr, n_values)?;
            let vrs = slice(vr, n_vr, "valueReferences")?;
            let values: Vec<i32> = slice(value, n_values, "values")?
                .iter()
                .map(|b| i32::from(*b != 0))
                .collect();
            inst.inner.set_booleans(vrs, &values)?;
            inst.after_set(n_vr);
            Ok(())
        })
    }
}

/// `fmi3SetString`.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements, `value` to `n_values`
/// NUL-terminated strings.
pub unsafe fn set_string<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
    value: *const sys::fmi3String,
    n_values: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SetString", allowed::SET, |inst| {
            scalar_values(n_vr, n_values)?;
            let vrs = slice(vr, n_vr, "valueReferences")?;
            let ptrs = slice(value, n_values, "values")?;
            let mut strings = Vec::with_capacity(ptrs.len());
            for p in ptrs {
                if p.is_null() {
                    return refuse("a String value is a null pointer");
                }
                strings.push(CStr::from_ptr(*p));
            }
            inst.inner.set_strings(vrs, &strings)?;
            inst.after_set(n_vr);
            Ok(())
        })
    }
}

/// A get or set of a type no variable of this FMU has (Float32, the other integer types, Binary,
/// Clock): allowed with no value reference, else refused naming the first one.
///
/// # Safety
/// As for every call on an instance; `vr` points to `n_vr` elements.
pub unsafe fn no_variable_of_type<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    mask: u8,
    ty: &str,
    vr: *const sys::fmi3ValueReference,
    n_vr: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, mask, |inst| {
            match slice(vr, n_vr, "valueReferences")?.first() {
                None => Ok(()),
                Some(first) => Err(inst.inner.bad_reference(*first, ty)),
            }
        })
    }
}

/// The masks of the get and set functions, for the macro.
pub const GET: u8 = allowed::GET;
/// See [`GET`].
pub const SET: u8 = allowed::SET;

/// `fmi3GetFMUState`.
///
/// # Safety
/// As for every call on an instance; `state` points to null or to a state of this FMU.
pub unsafe fn get_fmu_state<M: Model>(
    c: sys::fmi3Instance,
    state: *mut sys::fmi3FMUState,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3GetFMUState", allowed::GET_STATE, |inst| {
            let slot = out(state.cast::<*mut Snapshot<M>>(), "FMUState")?;
            let snapshot = inst.inner.snapshot();
            inst.inner.store_state(slot, snapshot)
        })
    }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// As for every call on an instance; `state` is a state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(
    c: sys::fmi3Instance,
    state: sys::fmi3FMUState,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SetFMUState", allowed::STATE, |inst| {
            let snapshot = inst.inner.state(state.cast())?.clone();
            inst.inner.restore(&snapshot);
            inst.after_restore();
            Ok(())
        })
    }
}

/// `fmi3FreeFMUState`.
///
/// # Safety
/// As for every call on an instance; `state` points to null or to a state of this FMU.
pub unsafe fn free_fmu_state<M: Model>(
    c: sys::fmi3Instance,
    state: *mut sys::fmi3FMUState,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3FreeFMUState", allowed::STATE, |inst| {
            let slot = out(state, "FMUState")?;
            if slot.is_null() {
                return Ok(());
            }
            inst.inner.free_state(slot.cast())?;
            *slot = std::ptr::null_mut();
            Ok(())
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// As for every call on an instance; `state` is a state of this FMU, `size` writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys::fmi3Instance,
    state: sys::fmi3FMUState,
    size: *mut usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SerializedFMUStateSize", allowed::STATE, |inst| {
            let len = inst.inner.state(state.cast())?.serialize().len();
            *out(size, "size")? = len;
            Ok(())
        })
    }
}

/// `fmi3SerializeFMUState`.
///
/// # Safety
/// As for every call on an instance; `buffer` points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys::fmi3Instance,
    state: sys::fmi3FMUState,
    buffer: *mut sys::fmi3Byte,
    size: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3SerializeFMUState", allowed::STATE, |inst| {
            let blob = inst.inner.state(state.cast())?.serialize();
            if size < blob.len() {
                return refuse(format!(
                    "buffer of {size} bytes is smaller than the serialized state of {} bytes",
                    blob.len()
                ));
            }
            slice_mut(buffer, blob.len(), "serializedState")?.copy_from_slice(&blob);
            Ok(())
        })
    }
}

/// `fmi3DeserializeFMUState`.
///
/// # Safety
/// As for every call on an instance; `buffer` points to `size` readable bytes, `state` to null
/// or to a state of this FMU.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys::fmi3Instance,
    buffer: *const sys::fmi3Byte,
    size: usize,
    state: *mut sys::fmi3FMUState,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3DeserializeFMUState", allowed::STATE, |inst| {
            let bytes = slice(buffer, size, "serializedState")?;
            let slot = out(state.cast::<*mut Snapshot<M>>(), "FMUState")?;
            let snapshot =
                Snapshot::<M>::deserialize(bytes).map_err(|e| Failure::Refused(e.to_string()))?;
            inst.inner.store_state(slot, snapshot)
        })
    }
}

/// `fmi3DoStep`: always the whole step, no event, no early return, never a request to stop.
///
/// # Safety
/// As for every call on an instance; the four out-pointers are writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: sys::fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: u8,
    event_handling_needed: *mut u8,
    terminate_simulation: *mut u8,
    early_return: *mut u8,
    last_successful_time: *mut f64,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3DoStep", allowed::DO_STEP, |inst| {
            let event = out(event_handling_needed, "eventHandlingNeeded")?;
            let terminate = out(terminate_simulation, "terminateSimulation")?;
            let early = out(early_return, "earlyReturn")?;
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            let result = inst.do_step(current_communication_point, communication_step_size);
            (*event, *terminate, *early) = (0, 0, 0);
            *last = inst.inner.time();
            result
        })
    }
}

/// `fmi3UpdateDiscreteStates` in Event Mode: this FMU has no discrete state that changes at an
/// event and no time event, so nothing needs a further update.
///
/// # Safety
/// As for every call on an instance; the six out-pointers are writable.
pub unsafe fn update_discrete_states<M: Model>(
    c: sys::fmi3Instance,
    discrete_states_need_update: *mut u8,
    terminate_simulation: *mut u8,
    nominals_changed: *mut u8,
    values_changed: *mut u8,
    next_event_time_defined: *mut u8,
    next_event_time: *mut f64,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract; the body only writes through the checked out-pointers.
    unsafe {
        state_call::<M>(c, "fmi3UpdateDiscreteStates", allowed::EVENT, |_| {
            for (flag, what) in [
                (discrete_states_need_update, "discreteStatesNeedUpdate"),
                (terminate_simulation, "terminateSimulation"),
                (nominals_changed, "nominalsOfContinuousStatesChanged"),
                (values_changed, "valuesOfContinuousStatesChanged"),
                (next_event_time_defined, "nextEventTimeDefined"),
            ] {
                *out(flag, what)? = 0;
            }
            *out(next_event_time, "nextEventTime")? = 0.0;
            Ok(())
        })
    }
}

/// A function this FMU does not support: fmi3Error with the reason, in any state but fatal.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn unsupported<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    reason: &str,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, allowed::ANY, |_| {
            refuse(format!("not supported: {reason}"))
        })
    }
}
