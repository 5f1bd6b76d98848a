//! The C side of every fmi2 function, generic over the model; `export_fmu!` forwards the exported
//! symbols here. This module and `logger` hold all of the export layer's `unsafe`.

use std::ffi::{CStr, c_char};
use std::path::PathBuf;

use fmi_sys::fmi2 as sys;

use crate::Model;
use crate::instance::{CallResult, Failure, Instance, Interface, Mask, Snapshot, allowed};
use crate::logger::{Level, Log};
use crate::panic::catch;
use crate::xml::guid;

use crate::exchange as me;
use crate::guard::{DISCARD, OK, guard};

/// The guard of every FMI 2.0 call on an instance.
///
/// # Safety
/// `c` is null or a pointer returned by `instantiate::<M>` and not yet freed.
#[inline(always)]
unsafe fn call<M: Model>(
    c: sys::fmi2Component,
    function: &str,
    mask: Mask,
    body: impl FnOnce(&mut Instance<M>) -> CallResult<sys::fmi2Status>,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<Instance<M>>(c, function, mask, body) }
}

#[inline]
/// A slice from a C array; a null pointer is accepted only for an empty array.
///
/// # Safety
/// A non-null `ptr` points to `n` readable elements that stay valid for `'a`.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> CallResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(bad_array(ptr.is_null(), n, what));
    }
    // SAFETY: non-null, length checked against isize::MAX, readability by the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

#[inline]
/// A mutable slice from a C array; a null pointer is accepted only for an empty array.
///
/// # Safety
/// A non-null `ptr` points to `n` writable elements, not aliased, valid for `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> CallResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(bad_array(ptr.is_null(), n, what));
    }
    // SAFETY: non-null, length checked against isize::MAX, writability by the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

#[inline]
/// A non-null out-pointer as a reference.
///
/// # Safety
/// A non-null `ptr` points to a writable `T`.
pub(crate) unsafe fn out<'a, T>(ptr: *mut T, what: &str) -> CallResult<&'a mut T> {
    // SAFETY: writability of a non-null pointer by the caller's contract.
    unsafe { ptr.as_mut() }.ok_or_else(|| null_pointer(what))
}

/// Why [`slice`] or [`slice_mut`] refused a C array: a null pointer, or a length no array has.
#[cold]
#[inline(never)]
fn bad_array(null: bool, n: usize, what: &str) -> Failure {
    Failure::refused(if null {
        format!("{what} is a null pointer for {n} elements")
    } else {
        format!("{what}: {n} elements is not a valid length")
    })
}

/// Why [`out`] refused its pointer.
#[cold]
#[inline(never)]
fn null_pointer(what: &str) -> Failure {
    Failure::refused(format!("{what} is a null pointer"))
}

fn ok(result: CallResult) -> CallResult<sys::fmi2Status> {
    result.map(|()| OK)
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// The directory a `file:` URI names (`file:///abs`, `file:/abs`, `file://localhost/abs`),
/// percent-decoded.
fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| format!("fmuResourceLocation '{uri}' is not a file: URI"))?;
    let path = match rest.strip_prefix("//") {
        Some(authority_and_path) => {
            let slash = authority_and_path
                .find('/')
                .unwrap_or(authority_and_path.len());
            let (host, path) = authority_and_path.split_at(slash);
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(format!(
                    "fmuResourceLocation '{uri}' names a remote host '{host}'"
                ));
            }
            path
        }
        None => rest,
    };
    if !path.starts_with('/') {
        return Err(format!("fmuResourceLocation '{uri}' has no absolute path"));
    }
    let bytes = path.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("fmuResourceLocation '{uri}' has a bad percent escape"))?;
            decoded.push(hex);
            i += 3;
        } else {
            decoded.push(bytes[i]);
            i += 1;
        }
    }
    local_path(uri, decoded)
}

/// The local path of a decoded `file:` URI path: its bytes, on Unix.
#[cfg(unix)]
fn local_path(_uri: &str, decoded: Vec<u8>) -> Result<PathBuf, String> {
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(decoded)))
}

/// The local path of a decoded `file:` URI path, on Windows: UTF-8, and `/C:/x` is `C:\x`
/// (RFC 8089, appendix E.2).
#[cfg(windows)]
fn local_path(uri: &str, decoded: Vec<u8>) -> Result<PathBuf, String> {
    let path = String::from_utf8(decoded)
        .map_err(|_| format!("fmuResourceLocation '{uri}' is not UTF-8"))?;
    let drive = path
        .as_bytes()
        .get(1..3)
        .is_some_and(|d| d[0].is_ascii_alphabetic() && d[1] == b':');
    let path = if drive { &path[1..] } else { &path[..] };
    Ok(PathBuf::from(path.replace('/', "\\")))
}

/// `fmi2Instantiate`.
///
/// # Safety
/// String arguments are null or NUL-terminated; `functions` is null or points to a callback
/// structure that outlives the instance.
pub unsafe fn instantiate<M: Model>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    fmu_guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    _visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    // SAFETY: a non-null `functions` points to a callback structure (contract above).
    let Some(functions) = (unsafe { functions.as_ref() }) else {
        return std::ptr::null_mut();
    };
    let Some(logger) = functions.logger else {
        return std::ptr::null_mut();
    };
    // SAFETY: non-null strings are NUL-terminated (contract above).
    let cstr = |p: sys::fmi2String| (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) });
    let name = cstr(instance_name)
        .filter(|n| !n.is_empty())
        .map(CStr::to_owned);
    let log = Log::new(
        logger,
        functions.componentEnvironment,
        name.clone().unwrap_or_else(|| c"?".to_owned()),
        logging_on != 0,
    );
    let result = catch(|| -> Result<Instance<M>, String> {
        if name.is_none() {
            return Err("instanceName is null or empty".into());
        }
        let interface = match fmu_type {
            sys::fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            sys::fmi2Type_fmi2ModelExchange if M::INFO.model_exchange => Interface::ModelExchange,
            sys::fmi2Type_fmi2ModelExchange => {
                return Err(format!(
                    "{} supports co-simulation only; fmuType fmi2ModelExchange is refused",
                    M::INFO.model_identifier
                ));
            }
            other => {
                return Err(format!(
                    "fmuType {other} is neither fmi2ModelExchange nor fmi2CoSimulation"
                ));
            }
        };
        let expected = guid(M::INFO);
        match cstr(fmu_guid).map(|g| g.to_string_lossy().into_owned()) {
            Some(g) if g == expected => {}
            Some(g) => return Err(format!("GUID {g} does not match this binary's {expected}")),
            None => return Err("fmuGUID is a null pointer".into()),
        }
        // No model of this project reads resources, but the location must still be a usable URI.
        let uri = cstr(resource_location).ok_or("fmuResourceLocation is a null pointer")?;
        resource_dir(&uri.to_string_lossy())?;
        Ok(Instance::new(log.clone(), interface))
    });
    match result {
        Ok(Ok(instance)) => Box::into_raw(Box::new(instance)).cast(),
        Ok(Err(message)) => {
            log.message(Level::Error, &format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        }
        Err(panic) => {
            log.message(
                Level::Fatal,
                &format!("fmi2Instantiate: internal error: {panic}"),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance` (see `crate::guard::free`).
///
/// # Safety
/// `c` is null or a pointer returned by `instantiate::<M>` and not yet freed.
pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    // SAFETY: forwarded contract.
    unsafe { crate::guard::free::<Instance<M>>(c) }
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// As for every call on an instance; `categories` points to `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys::fmi2Component,
    logging_on: sys::fmi2Boolean,
    n: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SetDebugLogging", allowed::ANY, |inst| {
            let ptrs = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(ptrs.len());
            for p in ptrs {
                if p.is_null() {
                    return Err(Failure::refused("a category is a null pointer".into()));
                }
                names.push(CStr::from_ptr(*p).to_str().unwrap_or("<not UTF-8>"));
            }
            inst.log
                .set_debug(logging_on != 0, &names)
                .map_err(|unknown| Failure::refused(format!("unknown log category '{unknown}'")))?;
            Ok(OK)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn setup_experiment<M: Model>(
    c: sys::fmi2Component,
    _tolerance_defined: sys::fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: sys::fmi2Boolean,
    stop_time: f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SetupExperiment", allowed::SETUP, |inst| {
            ok(inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time)))
        })
    }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $mask:expr, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance.
        pub unsafe fn $fn_name<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
            // SAFETY: forwarded contract.
            unsafe { call::<M>(c, $c_name, $mask, |inst| ok(inst.$method())) }
        }
    };
}

simple_call!(
    /// `fmi2EnterInitializationMode`.
    enter_initialization_mode, "fmi2EnterInitializationMode", allowed::SETUP, enter_initialization
);
simple_call!(
    /// `fmi2ExitInitializationMode`.
    exit_initialization_mode, "fmi2ExitInitializationMode", allowed::EXIT_INIT, exit_initialization
);
simple_call!(
    /// `fmi2Terminate`.
    terminate, "fmi2Terminate", allowed::TERMINATE, terminate
);
simple_call!(
    /// `fmi2Reset`.
    reset, "fmi2Reset", allowed::ANY, reset
);

macro_rules! get_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $ty:ty, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `vr` and `value` point to `n` elements.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi2Component,
            vr: *const sys::fmi2ValueReference,
            n: usize,
            value: *mut $ty,
        ) -> sys::fmi2Status {
            // SAFETY: forwarded contract.
            unsafe {
                call::<M>(c, $c_name, allowed::GET, |inst| {
                    let vrs = slice(vr, n, "vr")?;
                    let out = slice_mut(value, n, "value")?;
                    ok(inst.$method(vrs, out))
                })
            }
        }
    };
}

get_call!(
    /// `fmi2GetReal`.
    get_real, "fmi2GetReal", f64, get_reals
);
get_call!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", i32, get_integers
);
get_call!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", i32, get_booleans
);
get_call!(
    /// `fmi2GetString`.
    get_string, "fmi2GetString", sys::fmi2String, get_strings
);

macro_rules! set_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $ty:ty, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `vr` and `value` point to `n` elements.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi2Component,
            vr: *const sys::fmi2ValueReference,
            n: usize,
            value: *const $ty,
        ) -> sys::fmi2Status {
            // SAFETY: forwarded contract.
            unsafe {
                call::<M>(c, $c_name, allowed::SET, |inst| {
                    let vrs = slice(vr, n, "vr")?;
                    let values = slice(value, n, "value")?;
                    ok(inst.$method(vrs, values))
                })
            }
        }
    };
}

set_call!(
    /// `fmi2SetReal`.
    set_real, "fmi2SetReal", f64, set_reals
);
set_call!(
    /// `fmi2SetInteger`.
    set_integer, "fmi2SetInteger", i32, set_integers
);
set_call!(
    /// `fmi2SetBoolean`.
    set_boolean, "fmi2SetBoolean", i32, set_booleans
);

/// `fmi2SetString`.
///
/// # Safety
/// As for every call on an instance; `vr` and `value` point to `n` elements, each string
/// NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SetString", allowed::SET, |inst| {
            let vrs = slice(vr, n, "vr")?;
            let ptrs = slice(value, n, "value")?;
            let mut strings = Vec::with_capacity(n);
            for p in ptrs {
                if p.is_null() {
                    return Err(Failure::refused("a String value is a null pointer".into()));
                }
                strings.push(CStr::from_ptr(*p));
            }
            ok(inst.set_strings(vrs, &strings))
        })
    }
}

/// `fmi2GetFMUstate`.
///
/// # Safety
/// As for every call on an instance; `state` points to null or to a state of this FMU.
pub unsafe fn get_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetFMUstate", allowed::ANY, |inst| {
            let slot = out(state.cast::<*mut Snapshot<M>>(), "FMUstate")?;
            let snapshot = inst.snapshot();
            ok(inst.store_state(slot, snapshot))
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// As for every call on an instance; `state` is a state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SetFMUstate", allowed::ANY, |inst| {
            let snapshot = inst.state(state.cast())?.clone();
            ok(inst.restore(&snapshot))
        })
    }
}

/// `fmi2FreeFMUstate`.
///
/// # Safety
/// As for every call on an instance; `state` points to null or to a state of this FMU.
pub unsafe fn free_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2FreeFMUstate", allowed::ANY, |inst| {
            let slot = out(state, "FMUstate")?;
            if slot.is_null() {
                return Ok(OK);
            }
            inst.free_state(slot.cast())?;
            *slot = std::ptr::null_mut();
            Ok(OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// As for every call on an instance; `state` is a state of this FMU, `size` writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SerializedFMUstateSize", allowed::ANY, |inst| {
            let len = inst.serialize_state(state.cast())?.len();
            *out(size, "size")? = len;
            Ok(OK)
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// As for every call on an instance; `buffer` points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    buffer: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2SerializeFMUstate", allowed::ANY, |inst| {
            let blob = inst.serialize_state(state.cast())?;
            if size < blob.len() {
                return Err(Failure::refused(format!(
                    "buffer of {size} bytes is smaller than the serialized state of {} bytes",
                    blob.len()
                )));
            }
            let dest = slice_mut(buffer.cast::<u8>(), blob.len(), "serializedState")?;
            dest.copy_from_slice(&blob);
            Ok(OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`.
///
/// # Safety
/// As for every call on an instance; `buffer` points to `size` readable bytes, `state` to null
/// or to a state of this FMU.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    buffer: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2DeSerializeFMUstate", allowed::ANY, |inst| {
            let bytes = slice(buffer.cast::<u8>(), size, "serializedState")?;
            let slot = out(state.cast::<*mut Snapshot<M>>(), "FMUstate")?;
            let snapshot = inst.deserialize_state(bytes)?;
            ok(inst.store_state(slot, snapshot))
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn get_directional_derivative<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            allowed::DIRECTIONAL,
            |_| {
                Err(Failure::refused(
                    "directional derivatives are not provided by this FMU".into(),
                ))
            },
        )
    }
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn set_real_input_derivatives<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            allowed::INPUT_DERIVATIVES,
            |_| {
                Err(Failure::refused(
                    "input derivatives are not supported (canInterpolateInputs=false)".into(),
                ))
            },
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn get_real_output_derivatives<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            allowed::OUTPUT_DERIVATIVES,
            |_| {
                Err(Failure::refused(
                    "output derivatives are not provided (maxOutputDerivativeOrder=0)".into(),
                ))
            },
        )
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn do_step<M: Model>(
    c: sys::fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2DoStep", allowed::DO_STEP, |inst| {
            ok(inst.do_step(current_communication_point, communication_step_size))
        })
    }
}

/// `fmi2CancelStep`: steps are never asynchronous, so there is never one to cancel.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn cancel_step<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, "fmi2CancelStep", allowed::NONE, |_| Ok(OK)) }
}

fn status_kind_name(kind: sys::fmi2StatusKind) -> &'static str {
    match kind {
        sys::fmi2StatusKind_fmi2DoStepStatus => "fmi2DoStepStatus",
        sys::fmi2StatusKind_fmi2PendingStatus => "fmi2PendingStatus",
        sys::fmi2StatusKind_fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        sys::fmi2StatusKind_fmi2Terminated => "fmi2Terminated",
        _ => "an unknown status kind",
    }
}

/// The answer to a status query this FMU cannot give: fmi2Discard with a message.
fn no_status(
    inst: &Instance<impl Model>,
    function: &str,
    kind: sys::fmi2StatusKind,
) -> CallResult<sys::fmi2Status> {
    inst.log.message(
        Level::Discard,
        &format!(
            "{function}: {} is not available: steps are synchronous",
            status_kind_name(kind)
        ),
    );
    Ok(DISCARD)
}

/// `fmi2GetStatus`.
///
/// # Safety
/// As for every call on an instance; `value` writable.
pub unsafe fn get_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetStatus", allowed::STATUS, |inst| {
            out(value, "value")?;
            no_status(inst, "fmi2GetStatus", kind)
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the end of the last step.
///
/// # Safety
/// As for every call on an instance; `value` writable.
pub unsafe fn get_real_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetRealStatus", allowed::STATUS, |inst| {
            let value = out(value, "value")?;
            if kind == sys::fmi2StatusKind_fmi2LastSuccessfulTime {
                *value = inst.time();
                Ok(OK)
            } else {
                no_status(inst, "fmi2GetRealStatus", kind)
            }
        })
    }
}

/// `fmi2GetIntegerStatus`.
///
/// # Safety
/// As for every call on an instance; `value` writable.
pub unsafe fn get_integer_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut i32,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetIntegerStatus", allowed::STATUS, |inst| {
            out(value, "value")?;
            no_status(inst, "fmi2GetIntegerStatus", kind)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the FMU never asks to stop).
///
/// # Safety
/// As for every call on an instance; `value` writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetBooleanStatus", allowed::STATUS, |inst| {
            let value = out(value, "value")?;
            if kind == sys::fmi2StatusKind_fmi2Terminated {
                *value = 0;
                Ok(OK)
            } else {
                no_status(inst, "fmi2GetBooleanStatus", kind)
            }
        })
    }
}

/// `fmi2GetStringStatus`.
///
/// # Safety
/// As for every call on an instance; `value` writable.
pub unsafe fn get_string_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2GetStringStatus", allowed::STATUS, |inst| {
            out(value, "value")?;
            no_status(inst, "fmi2GetStringStatus", kind)
        })
    }
}

/// `fmi2EnterEventMode`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_event_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { me::enter_event_mode::<Instance<M>>(c, "fmi2EnterEventMode", allowed::ENTER_EVENT) }
}

/// `fmi2NewDiscreteStates`: one call settles the event (`newDiscreteStatesNeeded` is false).
///
/// # Safety
/// As for every call on an instance; `info` is writable.
pub unsafe fn new_discrete_states<M: Model>(
    c: sys::fmi2Component,
    info: *mut sys::fmi2EventInfo,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, "fmi2NewDiscreteStates", allowed::EVENT, |inst| {
            let info = out(info, "fmi2EventInfo")?;
            let update = inst.new_discrete_states()?;
            *info = sys::fmi2EventInfo {
                newDiscreteStatesNeeded: 0,
                terminateSimulation: 0,
                nominalsOfContinuousStatesChanged: 0,
                valuesOfContinuousStatesChanged: i32::from(update.states_changed),
                nextEventTimeDefined: i32::from(update.next_event_time.is_some()),
                nextEventTime: update.next_event_time.unwrap_or(0.0),
            };
            Ok(OK)
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::enter_continuous_time_mode::<Instance<M>>(
            c,
            "fmi2EnterContinuousTimeMode",
            allowed::EVENT,
        )
    }
}

/// `fmi2CompletedIntegratorStep`.
///
/// # Safety
/// As for every call on an instance; both out-pointers writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi2Component,
    enter_event_mode: *mut sys::fmi2Boolean,
    terminate_simulation: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::completed_integrator_step::<Instance<M>, _>(
            c,
            "fmi2CompletedIntegratorStep",
            allowed::CONTINUOUS_TIME,
            enter_event_mode,
            terminate_simulation,
        )
    }
}

/// `fmi2SetTime`.
///
/// # Safety
/// As for every call on an instance.
pub unsafe fn set_time<M: Model>(c: sys::fmi2Component, time: f64) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { me::set_time::<Instance<M>>(c, "fmi2SetTime", allowed::SET_TIME, time) }
}

/// `fmi2SetContinuousStates`.
///
/// # Safety
/// As for every call on an instance; `x` points to `nx` values.
pub unsafe fn set_continuous_states<M: Model>(
    c: sys::fmi2Component,
    x: *const f64,
    nx: usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        me::set_continuous_states::<Instance<M>>(
            c,
            "fmi2SetContinuousStates",
            allowed::CONTINUOUS_TIME,
            x,
            nx,
        )
    }
}

macro_rules! vector_call {
    ($(#[$doc:meta])* $fn_name:ident, $c_name:literal, $mask:expr, $which:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As for every call on an instance; `values` points to `n` writable values.
        pub unsafe fn $fn_name<M: Model>(
            c: sys::fmi2Component,
            values: *mut f64,
            n: usize,
        ) -> sys::fmi2Status {
            // SAFETY: forwarded contract.
            unsafe { me::get_vector::<Instance<M>>(c, $c_name, $mask, me::Vector::$which, values, n) }
        }
    };
}

vector_call!(
    /// `fmi2GetContinuousStates`.
    get_continuous_states, "fmi2GetContinuousStates", allowed::EVENT_INDICATORS, States
);
vector_call!(
    /// `fmi2GetDerivatives`.
    get_derivatives, "fmi2GetDerivatives", allowed::DERIVATIVES, Derivatives
);
vector_call!(
    /// `fmi2GetEventIndicators`.
    get_event_indicators, "fmi2GetEventIndicators", allowed::EVENT_INDICATORS, EventIndicators
);
vector_call!(
    /// `fmi2GetNominalsOfContinuousStates`.
    get_nominals_of_continuous_states, "fmi2GetNominalsOfContinuousStates", allowed::NOMINALS, Nominals
);

#[cfg(test)]
mod tests {
    use super::resource_dir;
    use std::path::Path;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources").unwrap(),
            Path::new("/tmp/a b/resources")
        );
        assert_eq!(resource_dir("file:/tmp/x").unwrap(), Path::new("/tmp/x"));
        assert_eq!(
            resource_dir("file://localhost/tmp/x").unwrap(),
            Path::new("/tmp/x")
        );
        assert!(resource_dir("http://example.org/x").is_err());
        assert!(resource_dir("file://server/x").is_err());
        assert!(resource_dir("file:relative").is_err());
        assert!(resource_dir("file:///bad%zz").is_err());
    }

    #[cfg(windows)]
    #[test]
    fn windows_resource_uris() {
        assert_eq!(
            resource_dir("file:///C:/a%20b/resources").unwrap(),
            Path::new(r"C:\a b\resources")
        );
        assert_eq!(
            resource_dir("file:/Z:/tmp/x").unwrap(),
            Path::new(r"Z:\tmp\x")
        );
        assert!(resource_dir("file:///C:/%FF").is_err());
    }
}
