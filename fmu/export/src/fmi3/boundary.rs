//! The C side of every fmi3 function, generic over the model; `export_fmu!` forwards the exported
//! fmi3 symbols here. Beside the FMI 2.0 boundary and the logger, the only `unsafe` of the layer.
//!
//! `fmi3Boolean` is C's `bool`; arguments and arrays of it are read as bytes (any non-zero byte is
//! true), so that an importer passing another value than 0 or 1 cannot make Rust read an invalid
//! `bool`.

use std::ffi::{CStr, c_char, c_void};

use fmi_sys::fmi3 as sys;

use super::xml::time_vr;
use super::{Instance3, allowed};
use crate::Model;
use crate::boundary::{out, slice, slice_mut};
use crate::exchange as me;
use crate::guard::{OK, guard};
use crate::instance::{CallResult, Failure, Instance, Interface, Mask, Snapshot};
use crate::logger::{Callback3, Level, Log};
use crate::panic::catch;
use crate::xml::guid;

/// The guard of every FMI 3.0 call on an instance.
///
/// # Safety
/// `c` is null or a pointer returned by this module's instantiate functions and not yet freed.
#[inline(always)]
unsafe fn call<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    mask: Mask,
    body: impl FnOnce(&mut Instance3<M>) -> CallResult,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<Instance3<M>>(c, function, mask, |inst| body(inst).map(|()| OK)) }
}

fn refuse(message: impl Into<String>) -> CallResult {
    Err(Failure::refused(message.into()))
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
            Err(failure) => failure.into_parts().1,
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
            None => Ok(Instance3::<M>::new(
                log.clone(),
                Interface::CoSimulation,
                event_mode_used != 0,
            )),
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

/// `fmi3InstantiateModelExchange`: refused, with a message to the importer's logger, by an FMU
/// that offers co-simulation only.
///
/// # Safety
/// As for [`instantiate_co_simulation`].
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: sys::fmi3String,
    instantiation_token: sys::fmi3String,
    resource_path: sys::fmi3String,
    _visible: u8,
    logging_on: u8,
    environment: sys::fmi3InstanceEnvironment,
    log_message: Option<Callback3>,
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
        if !M::INFO.model_exchange {
            return Err(format!(
                "{} is a co-simulation FMU only",
                M::INFO.model_identifier
            ));
        }
        // SAFETY: forwarded contract; no required intermediate variables.
        match unsafe {
            instantiation_problem::<M>(
                name,
                instantiation_token,
                resource_path,
                std::ptr::null(),
                0,
            )
        } {
            Some(problem) => Err(problem),
            None => Ok(Instance3::<M>::new(
                log.clone(),
                Interface::ModelExchange,
                false,
            )),
        }
    });
    match result {
        Ok(Ok(instance)) => Box::into_raw(Box::new(instance)).cast(),
        Ok(Err(message)) => {
            log.message(
                Level::Error,
                &format!("fmi3InstantiateModelExchange: {message}"),
            );
            std::ptr::null_mut()
        }
        Err(panic) => {
            log.message(
                Level::Fatal,
                &format!("fmi3InstantiateModelExchange: internal error: {panic}"),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateScheduledExecution`: this FMU does not offer Scheduled Execution; the importer
/// is told so through its logger, if it gave one.
///
/// # Safety
/// `log_message`, when given, is callable with `environment`.
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    environment: sys::fmi3InstanceEnvironment,
    log_message: Option<Callback3>,
) -> sys::fmi3Instance {
    if let Some(callback) = log_message {
        Log::new3(callback, environment, false).message(
            Level::Error,
            &format!(
                "fmi3InstantiateScheduledExecution: {} does not offer Scheduled Execution",
                M::INFO.model_identifier
            ),
        );
    }
    std::ptr::null_mut()
}

/// `fmi3FreeInstance` (see `crate::guard::free`).
///
/// # Safety
/// `c` is null or a pointer returned by this module's instantiate functions, not yet freed.
pub unsafe fn free_instance<M: Model>(c: sys::fmi3Instance) {
    // SAFETY: forwarded contract.
    unsafe { crate::guard::free::<Instance3<M>>(c) }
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
                .map_err(|unknown| Failure::refused(format!("unknown log category '{unknown}'")))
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
simple_call!(
    /// `fmi3EnterEventMode`: from Step Mode, if the instance was made with `eventModeUsed`
    /// (co-simulation), or from Continuous-Time Mode (Model Exchange).
    enter_event_mode, "fmi3EnterEventMode", allowed::ENTER_EVENT, |inst| inst.enter_event_mode()
);
simple_call!(
    /// `fmi3EnterStepMode`: from Event Mode.
    enter_step_mode, "fmi3EnterStepMode", allowed::ENTER_STEP, |inst| {
        inst.enter_step_mode();
        Ok(())
    }
);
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
            inst.inner
                .get_reals_or_time(vrs, out, Some(time_vr(M::INFO)))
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
            // `time` has no row in the access table, so the checks refuse it, with its own
            // message.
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
    mask: Mask,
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
pub const GET: Mask = allowed::GET;
/// See [`GET`].
pub const SET: Mask = allowed::SET;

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
            inst.inner.restore(&snapshot)?;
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
            let len = inst.inner.serialize_state(state.cast())?.len();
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
            let blob = inst.inner.serialize_state(state.cast())?;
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
            let snapshot = inst.inner.deserialize_state(bytes)?;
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

/// `fmi3UpdateDiscreteStates` in Event Mode: a Model Exchange instance updates its discrete
/// state at the event; a co-simulation instance has no discrete state that changes at an event
/// and no time event. Either way one call settles the event.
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
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi3UpdateDiscreteStates", allowed::EVENT, |inst| {
            let flags = [
                out(discrete_states_need_update, "discreteStatesNeedUpdate")?,
                out(terminate_simulation, "terminateSimulation")?,
                out(nominals_changed, "nominalsOfContinuousStatesChanged")?,
                out(values_changed, "valuesOfContinuousStatesChanged")?,
                out(next_event_time_defined, "nextEventTimeDefined")?,
            ];
            let next = out(next_event_time, "nextEventTime")?;
            let update = inst.inner.new_discrete_states()?;
            let [need, terminate, nominals, values, defined] = flags;
            (*need, *terminate, *nominals) = (0, 0, 0);
            *values = u8::from(update.states_changed);
            *defined = u8::from(update.next_event_time.is_some());
            *next = update.next_event_time.unwrap_or(0.0);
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

/// `fmi3EnterContinuousTimeMode`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::enter_continuous_time_mode::<Instance3<M>>(
            c,
            "fmi3EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME,
        )
    }
}

/// `fmi3CompletedIntegratorStep`.
///
/// # Safety
/// As for every call on an instance; both out-pointers writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi3Instance,
    enter_event_mode: *mut u8,
    terminate_simulation: *mut u8,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::completed_integrator_step::<Instance3<M>, _>(
            c,
            "fmi3CompletedIntegratorStep",
            allowed::CONTINUOUS_TIME,
            enter_event_mode,
            terminate_simulation,
        )
    }
}

/// `fmi3SetTime`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn set_time<M: Model>(c: sys::fmi3Instance, time: f64) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { me::set_time::<Instance3<M>>(c, "fmi3SetTime", allowed::SET_TIME, time) }
}

/// `fmi3SetContinuousStates`.
///
/// # Safety
/// As for every call on an instance; `x` points to `nx` values.
pub unsafe fn set_continuous_states<M: Model>(
    c: sys::fmi3Instance,
    x: *const f64,
    nx: usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::set_continuous_states::<Instance3<M>>(
            c,
            "fmi3SetContinuousStates",
            allowed::CONTINUOUS_TIME,
            x,
            nx,
        )
    }
}

macro_rules! vector_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $which:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `values` points to `n` writable values.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi3Instance,
            values: *mut f64,
            n: usize,
        ) -> sys::fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                me::get_vector::<Instance3<M>>(c, $c_name, allowed::EVALUATE, me::Vector::$which, values, n)
            }
        }
    };
}

vector_call!(
    /// `fmi3GetContinuousStates`.
    get_continuous_states, "fmi3GetContinuousStates", States
);
vector_call!(
    /// `fmi3GetContinuousStateDerivatives`.
    get_continuous_state_derivatives, "fmi3GetContinuousStateDerivatives", Derivatives
);
vector_call!(
    /// `fmi3GetEventIndicators`.
    get_event_indicators, "fmi3GetEventIndicators", EventIndicators
);
vector_call!(
    /// `fmi3GetNominalsOfContinuousStates`.
    get_nominals_of_continuous_states, "fmi3GetNominalsOfContinuousStates", Nominals
);

/// `fmi3GetNumberOfContinuousStates`: 0 for an FMU without Model Exchange.
///
/// # Safety
/// As for every call on an instance; `n` writable.
pub unsafe fn get_number_of_continuous_states<M: Model>(
    c: sys::fmi3Instance,
    n: *mut usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::count::<Instance3<M>>(
            c,
            "fmi3GetNumberOfContinuousStates",
            allowed::ANY,
            me::Vector::States,
            n,
        )
    }
}

/// `fmi3GetNumberOfEventIndicators`.
///
/// # Safety
/// As for every call on an instance; `n` writable.
pub unsafe fn get_number_of_event_indicators<M: Model>(
    c: sys::fmi3Instance,
    n: *mut usize,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::count::<Instance3<M>>(
            c,
            "fmi3GetNumberOfEventIndicators",
            allowed::ANY,
            me::Vector::EventIndicators,
            n,
        )
    }
}

impl<M: Model> crate::guard::Guarded for Instance3<M> {
    type Model = M;
    fn is_valid(&self) -> bool {
        Instance3::is_valid(self)
    }
    fn invalidate(&mut self) {
        Instance3::invalidate(self);
    }
    fn inner(&mut self) -> &mut Instance<M> {
        &mut self.inner
    }
}
