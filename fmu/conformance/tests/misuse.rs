//! API misuse suite: every fmi2 function in every state, with valid and invalid arguments, on
//! every packed FMU, loaded with `dlopen` like a foreign importer. The reference for what is
//! allowed is FMI 2.0 (section numbers in the comments; the state table of section 4.2.4 is the
//! one the Reference-FMUs encode as call masks in `src/fmi2Functions.c`). A bad call must return
//! fmi2Error (never fmi2OK), log a message naming the function and the problem, change nothing,
//! and leave the instance usable after fmi2Reset.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

use common::{PHASES, Phase, all_fmus, assert_usable_after_reset, error_instance, instance_in};
use fmu_conformance::{
    Capture, Causality, DISCARD, ERROR, Fmu, Instance, OK, ScalarVariable, State, VarType,
    Variability, status_name, sys,
};

type Status = sys::fmi2Status;

/// What a valid call may answer in a state where FMI 2.0 allows it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    Ok,
    /// Status queries: fmi2Discard when the status is not available (section 4.2.3).
    OkOrDiscard,
    /// Optional capabilities these FMUs declare absent (`providesDirectionalDerivative`,
    /// `canInterpolateInputs`, `maxOutputDerivativeOrder` of section 4.3.1): always refused.
    Unsupported,
}

struct Call {
    name: &'static str,
    allowed: &'static [Phase],
    expect: Expect,
    run: fn(&Instance<'_>, &mut Option<State>) -> Status,
}

use Phase::{
    Error as E, InitializationMode as N, Instantiated as I, StepComplete as S, Terminated as T,
};

/// A variable that may be set in every state where fmi2SetReal is allowed (an input or a tunable
/// parameter), or `None`.
fn always_settable_real(inst: &Instance<'_>) -> Option<(u32, f64)> {
    inst.fmu
        .description
        .variables
        .iter()
        .find(|v| v.ty == VarType::Real && v.settable(true, false) && v.settable(false, true))
        .map(|v| (v.vr, v.start_number().unwrap_or(0.0)))
}

fn first_vr(inst: &Instance<'_>, ty: VarType) -> Option<u32> {
    inst.fmu
        .description
        .variables
        .iter()
        .find(|v| v.ty == ty)
        .map(|v| v.vr)
}

/// The value references of every Real variable of `fmu`.
fn real_vrs(fmu: &Fmu) -> Vec<u32> {
    fmu.description
        .variables
        .iter()
        .filter(|v| v.ty == VarType::Real)
        .map(|v| v.vr)
        .collect()
}

/// The Real parameters of `fmu`, in table order.
fn real_parameters(fmu: &Fmu) -> impl Iterator<Item = &ScalarVariable> {
    fmu.description
        .variables
        .iter()
        .filter(|v| v.ty == VarType::Real && v.causality == Causality::Parameter)
}

/// A value far beyond any physical one, yet in every range without a maximum.
const HUGE: f64 = 1e300;

/// The Real parameters of `fmu` whose range allows [`HUGE`].
fn huge_real_parameters(fmu: &Fmu) -> impl Iterator<Item = &ScalarVariable> {
    real_parameters(fmu).filter(|v| v.max.is_none_or(|max| max >= HUGE))
}

fn h(inst: &Instance<'_>) -> f64 {
    inst.fmu.description.default_experiment.2.unwrap_or(1e-3)
}

fn start(inst: &Instance<'_>) -> f64 {
    inst.fmu.description.default_experiment.0
}

/// One valid call of every fmi2 function that takes an instance, with the states in which
/// FMI 2.0 section 4.2.4 allows it.
fn calls() -> Vec<Call> {
    vec![
        Call {
            name: "fmi2SetDebugLogging",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| {
                // SAFETY: no categories.
                unsafe { (i.fmu.api.set_debug_logging)(i.raw(), 1, 0, null()) }
            },
        },
        Call {
            name: "fmi2SetupExperiment",
            allowed: &[I],
            expect: Expect::Ok,
            run: |i, _| i.setup(start(i), None),
        },
        Call {
            name: "fmi2EnterInitializationMode",
            allowed: &[I],
            expect: Expect::Ok,
            run: |i, _| i.enter(),
        },
        Call {
            name: "fmi2ExitInitializationMode",
            allowed: &[N],
            expect: Expect::Ok,
            run: |i, _| i.exit(),
        },
        Call {
            name: "fmi2Terminate",
            allowed: &[S],
            expect: Expect::Ok,
            run: |i, _| i.terminate(),
        },
        Call {
            name: "fmi2Reset",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| i.reset(),
        },
        Call {
            name: "fmi2GetReal",
            allowed: &[N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| {
                let vr = first_vr(i, VarType::Real).expect("a Real variable");
                i.get_real(vr).err().unwrap_or(OK)
            },
        },
        Call {
            name: "fmi2GetInteger",
            allowed: &[N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| {
                let vrs: Vec<u32> = first_vr(i, VarType::Integer).into_iter().collect();
                let mut out = [0i32; 1];
                // SAFETY: `vrs` holds 0 or 1 element, `out` one.
                unsafe {
                    (i.fmu.api.get_integer)(i.raw(), vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
            },
        },
        Call {
            name: "fmi2GetBoolean",
            allowed: &[N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| {
                let vrs: Vec<u32> = first_vr(i, VarType::Boolean).into_iter().collect();
                let mut out = [0i32; 1];
                // SAFETY: `vrs` holds 0 or 1 element, `out` one.
                unsafe {
                    (i.fmu.api.get_boolean)(i.raw(), vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
            },
        },
        Call {
            name: "fmi2GetString",
            allowed: &[N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| {
                let vrs: Vec<u32> = first_vr(i, VarType::String).into_iter().collect();
                let mut out = [null::<c_char>(); 1];
                // SAFETY: `vrs` holds 0 or 1 element, `out` one.
                unsafe {
                    (i.fmu.api.get_string)(i.raw(), vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
            },
        },
        Call {
            name: "fmi2SetReal",
            allowed: &[I, N, S],
            expect: Expect::Ok,
            run: |i, _| match always_settable_real(i) {
                Some((vr, x)) => i.set_real(vr, x),
                // SAFETY: an empty array.
                None => unsafe {
                    (i.fmu.api.set_real)(i.raw(), [0u32].as_ptr(), 0, [0.0].as_ptr())
                },
            },
        },
        Call {
            name: "fmi2SetInteger",
            allowed: &[I, N, S],
            expect: Expect::Ok,
            run: |i, _| {
                // SAFETY: an empty array.
                unsafe { (i.fmu.api.set_integer)(i.raw(), [0u32].as_ptr(), 0, [0].as_ptr()) }
            },
        },
        Call {
            name: "fmi2SetBoolean",
            allowed: &[I, N, S],
            expect: Expect::Ok,
            run: |i, _| {
                // SAFETY: an empty array.
                unsafe { (i.fmu.api.set_boolean)(i.raw(), [0u32].as_ptr(), 0, [0].as_ptr()) }
            },
        },
        Call {
            name: "fmi2SetString",
            allowed: &[I, N, S],
            expect: Expect::Ok,
            run: |i, _| {
                // SAFETY: an empty array.
                unsafe {
                    (i.fmu.api.set_string)(i.raw(), [0u32].as_ptr(), 0, [c"".as_ptr()].as_ptr())
                }
            },
        },
        Call {
            name: "fmi2GetFMUstate",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, _| match i.get_state() {
                Ok(s) => i.free_state(s),
                Err(s) => s,
            },
        },
        Call {
            name: "fmi2SetFMUstate",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, s| i.set_state(s.as_ref().expect("a state")),
        },
        Call {
            name: "fmi2FreeFMUstate",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, s| i.free_state(s.take().expect("a state")),
        },
        Call {
            name: "fmi2SerializedFMUstateSize",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, s| {
                let mut size = 0;
                // SAFETY: a live state of this instance and a writable size.
                unsafe {
                    (i.fmu.api.serialized_fmu_state_size)(
                        i.raw(),
                        s.as_ref().expect("a state").raw(),
                        &mut size,
                    )
                }
            },
        },
        Call {
            name: "fmi2SerializeFMUstate",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, s| {
                i.serialize(s.as_ref().expect("a state"))
                    .err()
                    .unwrap_or(OK)
            },
        },
        Call {
            name: "fmi2DeSerializeFMUstate",
            allowed: &[I, N, S, T, E],
            expect: Expect::Ok,
            run: |i, s| {
                // The blob is made by the same instance, then read back.
                match i.serialize(s.as_ref().expect("a state")) {
                    Ok(blob) => match i.deserialize(&blob) {
                        Ok(state) => i.free_state(state),
                        Err(status) => status,
                    },
                    Err(status) => status,
                }
            },
        },
        Call {
            name: "fmi2GetDirectionalDerivative",
            allowed: &[N, S, T, E],
            expect: Expect::Unsupported,
            run: |i, _| {
                let (vr, mut dv) = (first_vr(i, VarType::Real).unwrap_or(0), [0.0]);
                // SAFETY: one-element arrays.
                unsafe {
                    (i.fmu.api.get_directional_derivative)(
                        i.raw(),
                        &vr,
                        1,
                        &vr,
                        1,
                        [1.0].as_ptr(),
                        dv.as_mut_ptr(),
                    )
                }
            },
        },
        Call {
            name: "fmi2SetRealInputDerivatives",
            allowed: &[I, N, S],
            expect: Expect::Unsupported,
            run: |i, _| {
                let vr = first_vr(i, VarType::Real).unwrap_or(0);
                // SAFETY: one-element arrays.
                unsafe {
                    (i.fmu.api.set_real_input_derivatives)(
                        i.raw(),
                        &vr,
                        1,
                        [1].as_ptr(),
                        [0.0].as_ptr(),
                    )
                }
            },
        },
        Call {
            name: "fmi2GetRealOutputDerivatives",
            allowed: &[S, T, E],
            expect: Expect::Unsupported,
            run: |i, _| {
                let (vr, mut v) = (first_vr(i, VarType::Real).unwrap_or(0), [0.0]);
                // SAFETY: one-element arrays.
                unsafe {
                    (i.fmu.api.get_real_output_derivatives)(
                        i.raw(),
                        &vr,
                        1,
                        [1].as_ptr(),
                        v.as_mut_ptr(),
                    )
                }
            },
        },
        Call {
            name: "fmi2DoStep",
            allowed: &[S],
            expect: Expect::Ok,
            run: |i, _| i.step(start(i), h(i)),
        },
        // Section 4.2.3: only while a step is in progress, which never happens here.
        Call {
            name: "fmi2CancelStep",
            allowed: &[],
            expect: Expect::Ok,
            run: |i, _| {
                // SAFETY: a live instance.
                unsafe { (i.fmu.api.cancel_step)(i.raw()) }
            },
        },
        Call {
            name: "fmi2GetStatus",
            allowed: &[S, T],
            expect: Expect::OkOrDiscard,
            run: |i, _| {
                let mut v = OK;
                // SAFETY: a writable value.
                unsafe {
                    (i.fmu.api.get_status)(i.raw(), sys::fmi2StatusKind_fmi2DoStepStatus, &mut v)
                }
            },
        },
        Call {
            name: "fmi2GetRealStatus",
            allowed: &[S, T],
            expect: Expect::Ok,
            run: |i, _| i.last_successful_time().err().unwrap_or(OK),
        },
        Call {
            name: "fmi2GetIntegerStatus",
            allowed: &[S, T],
            expect: Expect::OkOrDiscard,
            run: |i, _| {
                let mut v = 0;
                // SAFETY: a writable value.
                unsafe {
                    (i.fmu.api.get_integer_status)(
                        i.raw(),
                        sys::fmi2StatusKind_fmi2DoStepStatus,
                        &mut v,
                    )
                }
            },
        },
        Call {
            name: "fmi2GetBooleanStatus",
            allowed: &[S, T],
            expect: Expect::Ok,
            run: |i, _| {
                let mut v = 1;
                // SAFETY: a writable value.
                let s = unsafe {
                    (i.fmu.api.get_boolean_status)(
                        i.raw(),
                        sys::fmi2StatusKind_fmi2Terminated,
                        &mut v,
                    )
                };
                // The FMU never asks the master to stop (section 4.2.3, fmi2Terminated).
                if s == OK {
                    assert_eq!(v, 0, "{}: fmi2Terminated status", i.fmu.id())
                }
                s
            },
        },
        Call {
            name: "fmi2GetStringStatus",
            allowed: &[S, T],
            expect: Expect::OkOrDiscard,
            run: |i, _| {
                let mut v = null();
                // SAFETY: a writable value.
                unsafe {
                    (i.fmu.api.get_string_status)(
                        i.raw(),
                        sys::fmi2StatusKind_fmi2PendingStatus,
                        &mut v,
                    )
                }
            },
        },
    ]
}

/// Whether `inst` is still in `phase`, by calls that are legal in it and only in states that
/// differ from it in the table of section 4.2.4.
fn still_in(inst: &Instance<'_>, phase: Phase) -> bool {
    let vr = first_vr(inst, VarType::Real).expect("a Real variable");
    let got = inst.get_real(vr).is_ok();
    let time = inst.last_successful_time();
    let result = match phase {
        I => !got && inst.setup(start(inst), None) == OK,
        N => got && time.is_err() && inst.exit() == OK,
        S => time.is_ok_and(|t| inst.step(t, h(inst)) == OK),
        T => time.is_ok_and(|t| inst.step(t, h(inst)) == ERROR),
        E => got && time.is_err() && inst.setup(start(inst), None) == ERROR,
    };
    inst.capture().take();
    result
}

#[test]
fn every_function_in_every_state() {
    let fmus = all_fmus();
    let mut cases = 0;
    let mut unreachable = Vec::new();
    for fmu in &fmus {
        for phase in PHASES {
            for call in calls() {
                let Some((inst, state)) = instance_in(fmu, phase, "table") else {
                    unreachable.push(format!("{} {phase:?}", fmu.id()));
                    break;
                };
                let mut state = Some(state);
                let status = (call.run)(&inst, &mut state);
                let allowed = call.allowed.contains(&phase);
                let context = format!("{} {} in {phase:?}", fmu.id(), call.name);
                match (allowed, call.expect) {
                    (true, Expect::Ok) => {
                        assert_eq!(
                            status,
                            OK,
                            "{context}: {}: {:?}",
                            status_name(status),
                            inst.capture().take()
                        )
                    }
                    (true, Expect::OkOrDiscard) => assert!(
                        status == OK || status == DISCARD,
                        "{context}: {}",
                        status_name(status)
                    ),
                    _ => {
                        assert_eq!(
                            status,
                            ERROR,
                            "{context}: FMI 2.0 section 4.2.4 forbids it, got {}",
                            status_name(status)
                        );
                        inst.logged(ERROR, &[call.name])
                            .unwrap_or_else(|e| panic!("{context}: {e}"));
                        if !allowed {
                            assert!(
                                still_in(&inst, phase),
                                "{context}: a refused call changed the state"
                            );
                        }
                    }
                }
                if let Some(s) = state.take() {
                    inst.free_state(s);
                }
                assert_usable_after_reset(&inst, &context);
                cases += 1;
            }
        }
    }
    eprintln!(
        "every_function_in_every_state: {cases} cases on {} FMUs; no way into: {unreachable:?}",
        fmus.len()
    );
}

#[test]
fn a_null_instance_is_refused_without_a_crash() {
    // Section 2.1.3: fmi2Error when a function cannot do its job; with no instance there is also
    // no logger to tell, so the status alone must say it.
    for fmu in all_fmus() {
        let a = &fmu.api;
        let c = null_mut();
        let (vr, mut x, mut i, mut p, mut state, mut size, mut st) =
            (0u32, 0.0, 0i32, null(), null_mut(), 0usize, OK);
        // SAFETY: every pointer argument is valid; only the instance is null.
        let statuses = unsafe {
            [
                (a.set_debug_logging)(c, 1, 0, null()),
                (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                (a.enter_initialization_mode)(c),
                (a.exit_initialization_mode)(c),
                (a.terminate)(c),
                (a.reset)(c),
                (a.get_real)(c, &vr, 1, &mut x),
                (a.get_integer)(c, &vr, 1, &mut i),
                (a.get_boolean)(c, &vr, 1, &mut i),
                (a.get_string)(c, &vr, 1, &mut p),
                (a.set_real)(c, &vr, 1, &x),
                (a.set_integer)(c, &vr, 1, &i),
                (a.set_boolean)(c, &vr, 1, &i),
                (a.set_string)(c, &vr, 1, [c"x".as_ptr()].as_ptr()),
                (a.get_fmu_state)(c, &mut state),
                (a.set_fmu_state)(c, state),
                (a.free_fmu_state)(c, &mut state),
                (a.serialized_fmu_state_size)(c, state, &mut size),
                (a.serialize_fmu_state)(c, state, [0 as c_char; 8].as_mut_ptr(), 8),
                (a.deserialize_fmu_state)(c, [0 as c_char; 8].as_ptr(), 8, &mut state),
                (a.get_directional_derivative)(c, &vr, 1, &vr, 1, &x, &mut x),
                (a.set_real_input_derivatives)(c, &vr, 1, &i, &x),
                (a.get_real_output_derivatives)(c, &vr, 1, &i, &mut x),
                (a.do_step)(c, 0.0, 1e-3, 0),
                (a.cancel_step)(c),
                (a.get_status)(c, 0, &mut st),
                (a.get_real_status)(c, 2, &mut x),
                (a.get_integer_status)(c, 0, &mut i),
                (a.get_boolean_status)(c, 3, &mut i),
                (a.get_string_status)(c, 1, &mut p),
            ]
        };
        for (k, s) in statuses.iter().enumerate() {
            assert_eq!(
                *s,
                ERROR,
                "{}: call {k} with a null instance gave {}",
                fmu.id(),
                status_name(*s)
            );
        }
        // SAFETY: section 2.1.5 lets fmi2FreeInstance receive null; it must do nothing.
        unsafe { (a.free_instance)(c) };
    }
}

#[test]
fn version_and_platform() {
    // Section 2.1.4: fmi2GetTypesPlatform returns fmi2TypesPlatform ("default"), fmi2GetVersion
    // returns fmi2Version ("2.0"); both may be called before any instance exists.
    for fmu in all_fmus() {
        // SAFETY: both return static NUL-terminated strings.
        let (platform, version) =
            // SAFETY: the string was just returned by fmi2GetString and the instance has not been called since.
            unsafe { (CStr::from_ptr((fmu.api.get_types_platform)()), CStr::from_ptr((fmu.api.get_version)())) };
        assert_eq!(platform, c"default", "{}", fmu.id());
        assert_eq!(version, c"2.0", "{}", fmu.id());
    }
}

/// `fmi2Instantiate` with the given arguments; returns the component (freed) and the messages.
fn try_instantiate(
    fmu: &Fmu,
    name: *const c_char,
    ty: sys::fmi2Type,
    guid: *const c_char,
    resources: *const c_char,
) -> (bool, Vec<fmu_conformance::Message>) {
    let capture = Capture::new();
    let callbacks = capture.callbacks();
    // SAFETY: every non-null string is NUL-terminated; the callbacks and the capture outlive the
    // instance, which is freed right away.
    let c = unsafe { (fmu.api.instantiate)(name, ty, guid, resources, &callbacks, 0, 0) };
    let made = !c.is_null();
    // SAFETY: null or a live instance.
    unsafe { (fmu.api.free_instance)(c) };
    (made, capture.take())
}

#[test]
fn instantiate_refuses_bad_arguments() {
    // Section 2.1.5: fmi2Instantiate returns NULL when it fails, after a message to the logger.
    let fmus = all_fmus();
    for fmu in &fmus {
        let id = fmu.id();
        let guid = fmu.guid().as_ptr();
        let res = fmu.resource_uri().as_ptr();
        let cs = sys::fmi2Type_fmi2CoSimulation;
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let other_guid = fmus
            .iter()
            .find(|f| f.guid() != fmu.guid())
            .map(|f| f.guid().to_owned());
        let http = c"http://example.org/resources";
        let relative = c"file:resources";
        let remote = c"file://server/share/resources";
        // (what, instanceName, fmuType, fmuGUID, fmuResourceLocation, fragments of the message)
        type Case<'a> = (
            &'a str,
            *const c_char,
            u32,
            *const c_char,
            *const c_char,
            &'a [&'a str],
        );
        let mut cases: Vec<Case> = vec![
            (
                "wrong GUID",
                c"a".as_ptr(),
                cs,
                wrong_guid.as_ptr(),
                res,
                &["GUID", "does not match"],
            ),
            ("null GUID", c"a".as_ptr(), cs, null(), res, &["fmuGUID"]),
            ("null name", null(), cs, guid, res, &["instanceName"]),
            ("empty name", c"".as_ptr(), cs, guid, res, &["instanceName"]),
            ("unknown type", c"a".as_ptr(), 7, guid, res, &["fmuType"]),
            (
                "null resources",
                c"a".as_ptr(),
                cs,
                guid,
                null(),
                &["fmuResourceLocation"],
            ),
            (
                "http resources",
                c"a".as_ptr(),
                cs,
                guid,
                http.as_ptr(),
                &["fmuResourceLocation", "file"],
            ),
            (
                "relative resources",
                c"a".as_ptr(),
                cs,
                guid,
                relative.as_ptr(),
                &["fmuResourceLocation"],
            ),
            (
                "remote resources",
                c"a".as_ptr(),
                cs,
                guid,
                remote.as_ptr(),
                &["fmuResourceLocation"],
            ),
        ];
        // Model Exchange by an FMU without it (the model_exchange suite checks the others).
        if !fmu.description.model_exchange {
            cases.push((
                "model exchange",
                c"a".as_ptr(),
                sys::fmi2Type_fmi2ModelExchange,
                guid,
                res,
                &["co-simulation"],
            ));
        }
        if let Some(g) = &other_guid {
            cases.push((
                "GUID of another FMU",
                c"a".as_ptr(),
                cs,
                g.as_ptr(),
                res,
                &["GUID"],
            ));
        }
        for (what, name, ty, g, r, fragments) in cases {
            let (made, messages) = try_instantiate(fmu, name, ty, g, r);
            assert!(!made, "{id}: fmi2Instantiate accepted a {what}");
            assert!(
                messages.iter().any(|m| m.status == ERROR
                    && m.text.contains("fmi2Instantiate")
                    && fragments.iter().all(|f| m.text.contains(f))),
                "{id}: {what}: no error naming {fragments:?}: {messages:?}"
            );
        }
        // The other spellings of a local file URI of RFC 8089 are accepted.
        let dir = fmu
            .resource_uri()
            .to_str()
            .expect("UTF-8")
            .trim_start_matches("file://")
            .to_owned();
        for uri in [
            format!("file:{dir}"),
            format!("file://localhost{dir}"),
            format!("file://{dir}/"),
        ] {
            let uri = CString::new(uri).expect("no NUL");
            let (made, messages) = try_instantiate(fmu, c"a".as_ptr(), cs, guid, uri.as_ptr());
            assert!(made, "{id}: {uri:?} refused: {messages:?}");
        }
        // Without callbacks, or without a logger, there is nobody to tell: NULL and no crash.
        // SAFETY: a null callback structure is passed on purpose; the FMU must check it.
        let c = unsafe { (fmu.api.instantiate)(c"a".as_ptr(), cs, guid, res, null(), 0, 0) };
        assert!(c.is_null(), "{id}: instantiated without callbacks");
        let callbacks = sys::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        // SAFETY: a callback structure with a null logger, on purpose.
        let c = unsafe { (fmu.api.instantiate)(c"a".as_ptr(), cs, guid, res, &callbacks, 0, 0) };
        assert!(c.is_null(), "{id}: instantiated without a logger");
    }
}

#[test]
fn log_messages_are_never_format_strings() {
    // Section 2.1.5: the logger's message is a printf format; an FMU that passes text it did not
    // write (an instance name, a category asked for by the master) as the format lets the master's
    // logger read arguments that were never passed. The unknown category comes back verbatim.
    for fmu in all_fmus() {
        let inst = fmu.instantiate("%s%n%x%%").expect("instantiate");
        let category = c"logBogus %s %n %99999d %%";
        // SAFETY: one valid C string.
        let status =
            unsafe { (fmu.api.set_debug_logging)(inst.raw(), 1, 1, [category.as_ptr()].as_ptr()) };
        assert_eq!(status, ERROR, "{}: unknown category accepted", fmu.id());
        let messages = inst.capture().take();
        assert!(
            messages
                .iter()
                .any(|m| m.text.contains("logBogus %s %n %99999d %%") && m.instance == "%s%n%x%%"),
            "{}: {messages:?}",
            fmu.id()
        );
    }
}

#[test]
fn set_debug_logging_checks_its_categories() {
    // Section 2.1.5: the categories are those of the model description's LogCategories.
    for fmu in all_fmus() {
        let id = fmu.id();
        let inst = fmu.instantiate("log").expect("instantiate");
        let names: Vec<CString> = fmu
            .description
            .log_categories
            .iter()
            .map(|c| CString::new(c.as_str()).expect("no NUL"))
            .collect();
        let ptrs: Vec<*const c_char> = names.iter().map(|c| c.as_ptr()).collect();
        assert_eq!(
            // SAFETY: `ptrs` holds valid C strings.
            unsafe { (fmu.api.set_debug_logging)(inst.raw(), 1, ptrs.len(), ptrs.as_ptr()) },
            OK,
            "{id}"
        );
        assert_eq!(
            // SAFETY: null with n = 1, on purpose.
            unsafe { (fmu.api.set_debug_logging)(inst.raw(), 1, 1, null()) },
            ERROR,
            "{id}"
        );
        inst.logged(ERROR, &["fmi2SetDebugLogging", "null"])
            .unwrap();
        assert_eq!(
            // SAFETY: an array holding a null pointer, on purpose.
            unsafe { (fmu.api.set_debug_logging)(inst.raw(), 1, 1, [null()].as_ptr()) },
            ERROR,
            "{id}"
        );
        inst.logged(ERROR, &["fmi2SetDebugLogging", "null"])
            .unwrap();
        assert_usable_after_reset(&inst, "fmi2SetDebugLogging");
    }
}

#[test]
fn null_arrays_and_impossible_lengths_are_refused() {
    // Section 2.1.7: vr and value point to nvr elements; null with nvr > 0 cannot be.
    for fmu in all_fmus() {
        let id = fmu.id();
        let inst = fmu.initialized("null");
        let a = &fmu.api;
        let c = inst.raw();
        let vr = [fmu.description.variables[0].vr];
        let (mut x, mut i, mut p) = ([0.0], [0i32], [null::<c_char>()]);
        let huge = usize::MAX / 2;
        let check = |name: &str, status: Status| {
            assert_eq!(status, ERROR, "{id}: {name}: {}", status_name(status));
            inst.logged(ERROR, &[name])
                .unwrap_or_else(|e| panic!("{id}: {e}"));
        };
        // Null pointers with n = 1, and valid pointers with a length no array can have: the FMU
        // must refuse both before it reads or writes.
        // SAFETY (every call below): the arguments are either valid or refused by the FMU before use.
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe {
            check("fmi2GetReal", (a.get_real)(c, null(), 1, x.as_mut_ptr()));
            check("fmi2GetReal", (a.get_real)(c, vr.as_ptr(), 1, null_mut()));
            check(
                "fmi2GetReal",
                (a.get_real)(c, vr.as_ptr(), huge, x.as_mut_ptr()),
            );
            check(
                "fmi2GetInteger",
                (a.get_integer)(c, null(), 1, i.as_mut_ptr()),
            );
            check(
                "fmi2GetInteger",
                (a.get_integer)(c, vr.as_ptr(), 1, null_mut()),
            );
            check(
                "fmi2GetBoolean",
                (a.get_boolean)(c, null(), 1, i.as_mut_ptr()),
            );
            check(
                "fmi2GetBoolean",
                (a.get_boolean)(c, vr.as_ptr(), 1, null_mut()),
            );
            check(
                "fmi2GetString",
                (a.get_string)(c, null(), 1, p.as_mut_ptr()),
            );
            check(
                "fmi2GetString",
                (a.get_string)(c, vr.as_ptr(), 1, null_mut()),
            );
            check("fmi2SetReal", (a.set_real)(c, null(), 1, x.as_ptr()));
            check("fmi2SetReal", (a.set_real)(c, vr.as_ptr(), 1, null()));
            check(
                "fmi2SetReal",
                (a.set_real)(c, vr.as_ptr(), huge, x.as_ptr()),
            );
            check("fmi2SetInteger", (a.set_integer)(c, null(), 1, i.as_ptr()));
            check("fmi2SetInteger", (a.set_integer)(c, vr.as_ptr(), 1, null()));
            check("fmi2SetBoolean", (a.set_boolean)(c, null(), 1, i.as_ptr()));
            check("fmi2SetBoolean", (a.set_boolean)(c, vr.as_ptr(), 1, null()));
            check(
                "fmi2SetString",
                (a.set_string)(c, null(), 1, [c"x".as_ptr()].as_ptr()),
            );
            check("fmi2SetString", (a.set_string)(c, vr.as_ptr(), 1, null()));
            check(
                "fmi2SetString",
                (a.set_string)(c, vr.as_ptr(), 1, [null()].as_ptr()),
            );
            check("fmi2GetFMUstate", (a.get_fmu_state)(c, null_mut()));
            check("fmi2FreeFMUstate", (a.free_fmu_state)(c, null_mut()));
            check("fmi2SetFMUstate", (a.set_fmu_state)(c, null_mut()));
            check(
                "fmi2SerializedFMUstateSize",
                (a.serialized_fmu_state_size)(c, null_mut(), &mut 0),
            );
            check("fmi2GetStatus", (a.get_status)(c, 0, null_mut()));
            check("fmi2GetRealStatus", (a.get_real_status)(c, 2, null_mut()));
            check(
                "fmi2GetIntegerStatus",
                (a.get_integer_status)(c, 0, null_mut()),
            );
            check(
                "fmi2GetBooleanStatus",
                (a.get_boolean_status)(c, 3, null_mut()),
            );
            check(
                "fmi2GetStringStatus",
                (a.get_string_status)(c, 1, null_mut()),
            );
        }
        // Empty arrays may be null: nothing to read (the Reference-FMUs check nvr > 0 first).
        assert_eq!(
            // SAFETY: null with n = 0.
            unsafe { (a.get_real)(c, null(), 0, null_mut()) },
            OK,
            "{id}"
        );
        // SAFETY: null with n = 0.
        assert_eq!(unsafe { (a.set_real)(c, null(), 0, null()) }, OK, "{id}");
        assert_usable_after_reset(&inst, "null arrays");
    }
}

#[test]
fn unknown_value_references_and_wrong_types_are_refused() {
    // Section 2.1.7: a value reference identifies a variable of the type of the function.
    for fmu in all_fmus() {
        let id = fmu.id();
        let d = &fmu.description;
        let inst = fmu.initialized("vr");
        let unknown = d.unknown_vr();
        for bad in [unknown, unknown + 1000, u32::MAX] {
            assert_eq!(inst.get_real(bad), Err(ERROR), "{id}: get vr {bad}");
            inst.logged(ERROR, &["fmi2GetReal", &bad.to_string()])
                .unwrap();
            assert_eq!(inst.set_real(bad, 0.0), ERROR, "{id}: set vr {bad}");
            inst.logged(ERROR, &["fmi2SetReal", &bad.to_string()])
                .unwrap();
            assert_eq!(
                inst.get_integer(bad),
                Err(ERROR),
                "{id}: get Integer vr {bad}"
            );
            assert_eq!(
                inst.get_boolean(bad),
                Err(ERROR),
                "{id}: get Boolean vr {bad}"
            );
            inst.capture().take();
        }
        for var in &d.variables {
            let vr = var.vr;
            let types = [VarType::Real, VarType::Integer, VarType::Boolean];
            for ty in types
                .into_iter()
                .filter(|t| *t != var.ty && d.by_vr(vr, *t).is_none())
            {
                let (status, function) = match ty {
                    VarType::Real => (inst.get_real(vr).err().unwrap_or(OK), "fmi2GetReal"),
                    VarType::Integer => {
                        (inst.get_integer(vr).err().unwrap_or(OK), "fmi2GetInteger")
                    }
                    _ => (inst.get_boolean(vr).err().unwrap_or(OK), "fmi2GetBoolean"),
                };
                assert_eq!(
                    status, ERROR,
                    "{id}: {function} of {} ({:?})",
                    var.name, var.ty
                );
                inst.logged(ERROR, &[function, &var.name])
                    .unwrap_or_else(|e| panic!("{id}: {e}"));
            }
            if var.ty != VarType::String {
                let mut p = [null::<c_char>()];
                // SAFETY: one-element arrays.
                let status = unsafe { (fmu.api.get_string)(inst.raw(), &vr, 1, p.as_mut_ptr()) };
                assert_eq!(status, ERROR, "{id}: fmi2GetString of {}", var.name);
                // SAFETY: one-element arrays.
                let status =
                    unsafe { (fmu.api.set_string)(inst.raw(), &vr, 1, [c"x".as_ptr()].as_ptr()) };
                assert_eq!(status, ERROR, "{id}: fmi2SetString of {}", var.name);
                inst.capture().take();
            }
        }
        assert_usable_after_reset(&inst, "value references");
    }
}

/// A value of `var`'s type that respects its range, different from its start value.
fn other_valid_value(var: &fmu_conformance::ScalarVariable) -> f64 {
    let start = var.start_number().unwrap_or(0.0);
    let candidate = if var.ty == VarType::Integer {
        start + 1.0
    } else {
        start * 0.5 + 0.25
    };
    match (var.min, var.max) {
        (_, Some(max)) if candidate > max => var.min.unwrap_or(max - 1.0).max(max - 1.0),
        (Some(min), _) if candidate < min => min,
        _ => candidate,
    }
}

#[test]
fn variables_are_settable_only_where_the_standard_allows() {
    // Section 4.2.4, footnotes of the state table: before initialization the variables with
    // initial = exact or approx and the inputs; in step complete only inputs and tunable
    // parameters; never outputs, calculated parameters or constants. A refused set leaves the value.
    for fmu in all_fmus() {
        let id = fmu.id();
        let d = &fmu.description;
        for phase in [I, N, S] {
            let (inst, state) = instance_in(&fmu, phase, "settable").expect("reachable");
            inst.free_state(state);
            for var in d.variables.iter().filter(|v| v.ty != VarType::String) {
                let allowed = var.settable(phase == S, phase == N);
                let x = other_valid_value(var);
                let status = match var.ty {
                    VarType::Real => inst.set_real(var.vr, x),
                    VarType::Integer => inst.set_integer(var.vr, x as i32),
                    _ => inst.set_boolean(var.vr, true),
                };
                let context = format!(
                    "{id} {phase:?}: set {} = {x} ({:?}, {:?})",
                    var.name, var.causality, var.variability
                );
                if allowed {
                    assert_eq!(status, OK, "{context}: {:?}", inst.capture().take());
                } else {
                    assert_eq!(status, ERROR, "{context}");
                    inst.logged(ERROR, &[&var.name])
                        .unwrap_or_else(|e| panic!("{context}: {e}"));
                    if phase != I
                        && var.ty == VarType::Real
                        && var.causality == Causality::Parameter
                    {
                        let now = inst.get_real(var.vr).expect("get");
                        assert_ne!(now, x, "{context}: the refused value was stored");
                    }
                }
            }
            assert_usable_after_reset(&inst, "settable");
        }
    }
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_change_nothing() {
    // DESIGN.md: every Real that reaches the model is finite and within its min/max; a refused
    // fmi2SetReal stores nothing, not even the valid values before the bad one in the same call.
    for fmu in all_fmus() {
        let id = fmu.id();
        let d = &fmu.description;
        for phase in [I, N, S] {
            let (inst, state) = instance_in(&fmu, phase, "values").expect("reachable");
            inst.free_state(state);
            let settable: Vec<_> = d
                .variables
                .iter()
                .filter(|v| v.ty == VarType::Real && v.settable(phase == S, phase == N))
                .collect();
            for var in &settable {
                let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN];
                bad.extend(var.min.map(|m| m - 1.0 - m.abs() * 1e-3));
                bad.extend(var.max.map(|m| m + 1.0 + m.abs() * 1e-3));
                for x in bad {
                    let context = format!("{id} {phase:?}: {} = {x}", var.name);
                    assert_eq!(inst.set_real(var.vr, x), ERROR, "{context}");
                    inst.logged(ERROR, &["fmi2SetReal", &var.name])
                        .unwrap_or_else(|e| panic!("{context}: {e}"));
                    // A good value first, then the bad one: neither is stored.
                    if let Some(first) = settable.iter().find(|v| v.vr != var.vr) {
                        let before = (phase != I).then(|| inst.get_real(first.vr).expect("get"));
                        let good = other_valid_value(first);
                        assert_eq!(
                            inst.set_reals(&[first.vr, var.vr], &[good, x]),
                            ERROR,
                            "{context}"
                        );
                        inst.capture().take();
                        if let Some(before) = before {
                            let after = inst.get_real(first.vr).expect("get");
                            assert_eq!(
                                after.to_bits(),
                                before.to_bits(),
                                "{context}: {} changed",
                                first.name
                            );
                        }
                    }
                }
            }
            if phase == S {
                let t = inst.last_successful_time().expect("time");
                assert_eq!(
                    inst.step(t, 1e-4),
                    OK,
                    "{id}: refused sets left the instance able to step"
                );
            }
            assert_usable_after_reset(&inst, "values");
        }
    }
}

#[test]
fn steps_must_be_positive_and_continue_the_last_one() {
    // Section 4.2.2: communicationStepSize > 0 and currentCommunicationPoint equal to the end of
    // the previous step (DESIGN.md: up to 1e-6 h of drift is tolerated and adopted).
    for fmu in all_fmus() {
        let id = fmu.id();
        let inst = fmu.initialized("steps");
        let h = 1e-3;
        let t0 = fmu.description.default_experiment.0;
        assert_eq!(inst.step(t0, h), OK, "{id}");
        let t = t0 + h;
        for bad_h in [0.0, -0.0, -h, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(inst.step(t, bad_h), ERROR, "{id}: step size {bad_h}");
            inst.logged(ERROR, &["fmi2DoStep", "communicationStepSize"])
                .unwrap();
        }
        for bad_t in [
            t + 0.5 * h,
            t - h,
            t0,
            t + h,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
        ] {
            assert_eq!(
                inst.step(bad_t, h),
                ERROR,
                "{id}: communication point {bad_t} after {t}"
            );
            inst.logged(ERROR, &["fmi2DoStep", "currentCommunicationPoint"])
                .unwrap();
        }
        assert_eq!(
            inst.last_successful_time(),
            Ok(t),
            "{id}: refused steps moved the time"
        );
        // A master that accumulates t += h drifts by ulps; a tenth of the tolerance is accepted.
        let drifted = t + 1e-7 * h;
        assert_eq!(
            inst.step(drifted, h),
            OK,
            "{id}: drift of 1e-7 h refused: {:?}",
            inst.capture().take()
        );
        assert_eq!(
            inst.last_successful_time(),
            Ok(drifted + h),
            "{id}: the master's time is adopted"
        );
        assert_usable_after_reset(&inst, "steps");

        // Section 2.1.6: with a stop time, no step may end after it.
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.setup(0.0, Some(2.5 * h)), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        assert_eq!(inst.step(0.0, h), OK, "{id}");
        assert_eq!(inst.step(h, h), OK, "{id}");
        assert_eq!(
            inst.step(2.0 * h, h),
            ERROR,
            "{id}: a step past the stop time"
        );
        inst.logged(ERROR, &["fmi2DoStep", "stop time"]).unwrap();
        assert_eq!(
            inst.step(2.0 * h, 0.5 * h),
            OK,
            "{id}: a step to the stop time"
        );
        // Past the stop time by less than the drift tolerance is at it; by more, past it. Both
        // take the full checks, where the usual step takes one test.
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.setup(0.0, Some(h)), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        assert_eq!(
            inst.step(0.0, h * (1.0 + 1e-5)),
            ERROR,
            "{id}: a step 1e-5 h past the stop time"
        );
        inst.logged(ERROR, &["fmi2DoStep", "stop time"]).unwrap();
        assert_eq!(
            inst.step(0.0, h * (1.0 + 1e-7)),
            OK,
            "{id}: a step 1e-7 h past the stop time: {:?}",
            inst.capture().take()
        );
        // A stop time before the start time, or not finite, is refused (section 2.1.6).
        assert_eq!(inst.reset(), OK);
        for (start, stop) in [
            (1.0, 0.5),
            (0.0, f64::NAN),
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
        ] {
            assert_eq!(
                inst.setup(start, Some(stop)),
                ERROR,
                "{id}: setup {start} .. {stop}"
            );
            inst.logged(ERROR, &["fmi2SetupExperiment"]).unwrap();
        }
        // A step of finite size whose end overflows to infinity is refused before the model
        // steps, so the time stays finite (found by the fmu3_pid fuzz target).
        let huge = f64::MAX / 2.0;
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.setup(huge, None), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        assert_eq!(
            inst.step(huge, f64::MAX),
            ERROR,
            "{id}: a step ending at inf"
        );
        inst.logged(ERROR, &["fmi2DoStep", "not finite"]).unwrap();
        assert_eq!(
            inst.last_successful_time(),
            Ok(huge),
            "{id}: the refused step moved the time"
        );
        assert_usable_after_reset(&inst, "stop time");
    }
}

/// Runs `n` steps of `h` from the instance's current time with its inputs held and returns every
/// Real output after each step.
fn outputs_after_steps(inst: &Instance<'_>, n: usize, h: f64) -> Vec<u64> {
    let outs: Vec<u32> = inst
        .fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| v.vr)
        .collect();
    let mut buf = vec![0.0; outs.len()];
    let mut bits = Vec::new();
    let mut t = inst.last_successful_time().expect("time");
    for _ in 0..n {
        assert_eq!(
            inst.step(t, h),
            OK,
            "{}: {:?}",
            inst.fmu.id(),
            inst.capture().take()
        );
        t += h;
        assert_eq!(inst.get_reals(&outs, &mut buf), OK);
        bits.extend(buf.iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn fmu_states_round_trip_and_bad_ones_are_refused() {
    // Sections 2.1.8: an FMU state restores everything; a serialized state is an opaque byte
    // vector the FMU must recognise, so another FMU's state, a truncated or a corrupted blob is
    // refused (never read as if it were valid).
    let fmus = all_fmus();
    for fmu in &fmus {
        let id = fmu.id();
        let inst = fmu.initialized("states");
        let h = 1e-3;
        outputs_after_steps(&inst, 5, h);
        let state = inst.get_state().expect("get state");
        let blob = inst.serialize(&state).expect("serialize");
        let expected = outputs_after_steps(&inst, 20, h);
        assert_eq!(inst.set_state(&state), OK, "{id}");
        assert_eq!(
            outputs_after_steps(&inst, 20, h),
            expected,
            "{id}: fmi2SetFMUstate does not reproduce"
        );
        let copy = inst.deserialize(&blob).expect("deserialize");
        assert_eq!(inst.set_state(&copy), OK, "{id}");
        assert_eq!(
            outputs_after_steps(&inst, 20, h),
            expected,
            "{id}: a deserialized state does not reproduce"
        );
        // Serialized into a second instance of the same FMU: the same trajectory.
        let other = fmu.initialized("states2");
        let copy2 = other
            .deserialize(&blob)
            .expect("deserialize in another instance");
        assert_eq!(other.set_state(&copy2), OK, "{id}");
        assert_eq!(
            outputs_after_steps(&other, 20, h),
            expected,
            "{id}: state moved between instances"
        );
        other.free_state(copy2);
        // And into an instance that was never initialized, which has no law of its own:
        // TsController and NdotsController make it when the state is restored.
        let fresh = fmu.instantiate("states3").expect("instantiate");
        let copy3 = fresh
            .deserialize(&blob)
            .expect("deserialize in a new instance");
        assert_eq!(fresh.set_state(&copy3), OK, "{id}");
        assert_eq!(
            outputs_after_steps(&fresh, 20, h),
            expected,
            "{id}: state moved into a new instance"
        );
        fresh.free_state(copy3);
        fresh.free();

        // Every truncation and every single-byte corruption is refused.
        for n in 0..blob.len() {
            assert_eq!(
                inst.deserialize(&blob[..n]).err(),
                Some(ERROR),
                "{id}: blob truncated to {n} bytes"
            );
            inst.capture().take();
        }
        for k in 0..blob.len() {
            let mut bad = blob.clone();
            bad[k] ^= 0x5a;
            assert_eq!(
                inst.deserialize(&bad).err(),
                Some(ERROR),
                "{id}: blob with byte {k} corrupted"
            );
            inst.capture().take();
        }
        let mut longer = blob.clone();
        longer.push(0);
        assert_eq!(
            inst.deserialize(&longer).err(),
            Some(ERROR),
            "{id}: blob with a trailing byte"
        );
        inst.logged(ERROR, &["fmi2DeSerializeFMUstate"]).unwrap();
        // Null buffer with a size, too small an output buffer, no output slot.
        let mut slot = null_mut();
        assert_eq!(
            // SAFETY: null buffer with size > 0, on purpose.
            unsafe { (fmu.api.deserialize_fmu_state)(inst.raw(), null(), blob.len(), &mut slot) },
            ERROR
        );
        // SAFETY: a valid buffer and a null slot, on purpose.
        let s = unsafe {
            (fmu.api.deserialize_fmu_state)(
                inst.raw(),
                blob.as_ptr().cast(),
                blob.len(),
                null_mut(),
            )
        };
        assert_eq!(s, ERROR, "{id}");
        let mut small = vec![0 as c_char; blob.len() - 1];
        // SAFETY: `small` holds blob.len() - 1 writable bytes, as passed.
        let s = unsafe {
            (fmu.api.serialize_fmu_state)(inst.raw(), state.raw(), small.as_mut_ptr(), small.len())
        };
        assert_eq!(s, ERROR, "{id}: serialize into a buffer one byte short");
        inst.logged(ERROR, &["fmi2SerializeFMUstate", "buffer"])
            .unwrap();
        // SAFETY: null buffer with a size, on purpose.
        let s = unsafe {
            (fmu.api.serialize_fmu_state)(inst.raw(), state.raw(), null_mut(), blob.len())
        };
        assert_eq!(s, ERROR, "{id}");
        // SAFETY: a null size pointer, on purpose.
        let s = unsafe { (fmu.api.serialized_fmu_state_size)(inst.raw(), state.raw(), null_mut()) };
        assert_eq!(s, ERROR, "{id}");
        // A slot holding null is freed as a no-op (section 2.1.8 lets the master free null).
        let mut empty: sys::fmi2FMUstate = null_mut();
        assert_eq!(
            // SAFETY: a writable slot holding null.
            unsafe { (fmu.api.free_fmu_state)(inst.raw(), &mut empty) },
            OK,
            "{id}"
        );

        // States and blobs of every other FMU are refused, and stay usable by their owner.
        for other_fmu in fmus.iter().filter(|f| f.guid() != fmu.guid()) {
            let owner = other_fmu.initialized("owner");
            let foreign = owner.get_state().expect("foreign state");
            let foreign_blob = owner.serialize(&foreign).expect("foreign blob");
            let what = format!("{id} given a state of {}", other_fmu.id());
            assert_eq!(inst.set_state(&foreign), ERROR, "{what}");
            inst.logged(ERROR, &["fmi2SetFMUstate"])
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            let mut slot = foreign.raw();
            assert_eq!(
                // SAFETY: a live state of another FMU in a writable slot: must be refused, not freed.
                unsafe { (fmu.api.free_fmu_state)(inst.raw(), &mut slot) },
                ERROR,
                "{what}: freed"
            );
            assert_eq!(
                // SAFETY: as above.
                unsafe { (fmu.api.serialized_fmu_state_size)(inst.raw(), slot, &mut 0) },
                ERROR,
                "{what}"
            );
            assert_eq!(
                inst.deserialize(&foreign_blob).err(),
                Some(ERROR),
                "{what} (serialized)"
            );
            inst.logged(ERROR, &["fmi2DeSerializeFMUstate"])
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(
                owner.set_state(&foreign),
                OK,
                "{what}: the owner can no longer use its state"
            );
            assert_eq!(owner.free_state(foreign), OK);
        }
        // A pointer to bytes that are no state at all (zeroed, aligned memory).
        let junk = [0u64; 64];
        let junk_state = junk.as_ptr().cast_mut().cast();
        assert_eq!(
            // SAFETY: 512 readable bytes that are not a state, on purpose.
            unsafe { (fmu.api.set_fmu_state)(inst.raw(), junk_state) },
            ERROR,
            "{id}: junk state"
        );
        inst.free_state(copy);
        inst.free_state(state);
        assert_usable_after_reset(&inst, "states");
    }
}

#[test]
fn a_state_taken_after_parameters_changed_in_initialization_mode_deserializes() {
    // Found by a soak of 10^6 random call sequences: PamSensor built its sensor at a get in
    // Initialization Mode, a later set gave cutoff its declared minimum 0 (in range, but no
    // sensor can be built with it), and the FMU could not deserialize the state it had just
    // serialized: it rebuilt the sensor from the variables instead of from what it had built.
    // Every FMU must read back every state it writes, here with each Real parameter at its
    // declared minimum after the outputs were computed.
    for fmu in all_fmus() {
        let id = fmu.id().to_owned();
        let reals = real_vrs(&fmu);
        let inst = fmu.instantiate("changed").unwrap();
        assert_eq!(inst.setup(start(&inst), None), OK);
        assert_eq!(inst.enter(), OK);
        let mut before = vec![0.0; reals.len()];
        assert_eq!(inst.get_reals(&reals, &mut before), OK, "{id}");
        for v in real_parameters(&fmu).filter(|v| v.min.is_some()) {
            let min = v.min.unwrap_or_default();
            assert_eq!(inst.set_real(v.vr, min), OK, "{id}: {} = {min}", v.name);
        }
        let state = inst.get_state().unwrap_or_else(|s| panic!("{id}: {s}"));
        let blob = inst
            .serialize(&state)
            .unwrap_or_else(|s| panic!("{id}: {s}"));
        let back = inst.deserialize(&blob);
        let messages = inst.capture().take();
        let back = back.unwrap_or_else(|s| panic!("{id}: deserialize: {s} {messages:?}"));
        // What a state holds is read back as it was written: serialized again, the same bytes.
        // (TsController and NdotsController once synthesised the law of the changed parameters
        // while reading, and wrote "no law" after a design that fails.)
        assert!(
            inst.serialize(&back).ok() == Some(blob.clone()),
            "{id}: a deserialized state serializes to other bytes"
        );
        assert_eq!(inst.set_state(&back), OK, "{id}");
        inst.free_state(back);
        inst.free_state(state);
        inst.free();
    }
}

/// Initializes `inst` from the instantiated state with the Real parameters `params` set, and
/// returns the status of fmi2ExitInitializationMode, then every Real after it and after 3
/// steps (as bits; empty when the exit failed).
fn initialized_reals(inst: &Instance<'_>, params: &[(u32, f64)]) -> (Status, Vec<u64>) {
    let id = inst.fmu.id();
    let reals = real_vrs(inst.fmu);
    assert_eq!(inst.setup(start(inst), None), OK, "{id}");
    for &(vr, value) in params {
        assert_eq!(inst.set_real(vr, value), OK, "{id}: vr {vr} = {value}");
    }
    assert_eq!(inst.enter(), OK, "{id}");
    let exit = inst.exit();
    if exit != OK {
        return (exit, Vec::new());
    }
    let mut values = vec![0.0; reals.len()];
    assert_eq!(inst.get_reals(&reals, &mut values), OK, "{id}");
    let mut bits: Vec<u64> = values.iter().map(|x| x.to_bits()).collect();
    bits.extend(outputs_after_steps(inst, 3, h(inst)));
    (exit, bits)
}

#[test]
fn a_reset_instance_computes_what_a_new_one_does() {
    // Section 2.1.6: fmi2Reset puts the instance back in the state after instantiation.
    // TsController and NdotsController keep their synthesised law across a reset, with the
    // design it came from, and synthesise again only for another design. Every FMU, reset and
    // initialized again with a parameter changed and then at its start values, must give every
    // Real bit for bit as a new instance with the same parameters does. The parameter is the
    // decay rate alpha where there is one (it changes the gains), else the first Real parameter.
    for fmu in all_fmus() {
        let id = fmu.id().to_owned();
        let Some(var) = real_parameters(&fmu)
            .find(|v| v.name == "alpha")
            .or_else(|| real_parameters(&fmu).next())
        else {
            continue;
        };
        let changed = [(var.vr, other_valid_value(var))];
        let fresh = |params: &[(u32, f64)]| {
            let inst = fmu.instantiate("fresh").unwrap();
            let got = initialized_reals(&inst, params);
            inst.free();
            got
        };
        let (with_change, at_start) = (fresh(&changed), fresh(&[]));
        assert_eq!(at_start.0, OK, "{id}: {:?}", at_start);
        if var.name == "alpha" {
            assert_eq!(with_change.0, OK, "{id}");
            assert_ne!(with_change, at_start, "{id}: alpha changes nothing");
        }
        let inst = fmu.instantiate("reset").unwrap();
        for (params, want, what) in [
            (&changed[..], &with_change, "changed"),
            (&[][..], &at_start, "back at the start values"),
            (&changed[..], &with_change, "changed again"),
            (&[][..], &at_start, "at the start values again"),
        ] {
            let got = initialized_reals(&inst, params);
            assert!(
                got == *want,
                "{id}: {} {what}: a reset instance differs from a new one",
                var.name
            );
            assert_eq!(inst.reset(), OK, "{id}");
        }
        inst.free();
    }
}

#[test]
fn a_huge_parameter_never_leaves_a_non_finite_real_after_initialization() {
    // Found by a soak of 10^5 random call sequences of NdotsController: B20 = 1e300 (in range)
    // made the exit of Initialization Mode succeed with the calculated parameter paper_P4_eig =
    // -inf, and a get in Terminated, a legal call, then failed. For every FMU and every Real
    // parameter set to 1e300 where its range allows: either the exit fails, or after it and
    // after fmi2Terminate every Real reads back finite with fmi2OK.
    for fmu in all_fmus() {
        let id = fmu.id().to_owned();
        let reals = real_vrs(&fmu);
        for v in huge_real_parameters(&fmu) {
            let inst = fmu.instantiate("huge").unwrap();
            assert_eq!(inst.setup(start(&inst), None), OK, "{id}");
            assert_eq!(inst.enter(), OK, "{id}");
            assert_eq!(inst.set_real(v.vr, HUGE), OK, "{id}: {} = {HUGE:e}", v.name);
            if inst.exit() == OK {
                assert_eq!(inst.terminate(), OK, "{id}");
                let mut values = vec![0.0; reals.len()];
                let status = inst.get_reals(&reals, &mut values);
                assert_eq!(
                    status,
                    OK,
                    "{id}: {} = {HUGE:e}: {:?}",
                    v.name,
                    inst.capture().take()
                );
                assert!(values.iter().all(|x| x.is_finite()), "{id}: {}", v.name);
            }
            inst.free();
        }
    }
}

/// `blob`, a serialized state of this layer, with the Real of value reference `vr` made `value`
/// and the checksum made right. The layout (fmu/export/src/state.rs and instance.rs): the
/// header; a payload that starts with the interface flag 1, the phase 8, the time 8, the stop
/// time flag 1 and value 8, the number of variables 8, then one Real per value reference; the
/// checksum of the payload.
fn with_real(blob: &[u8], vr: u32, value: f64) -> Vec<u8> {
    const REALS: usize = fmi2_export::__private::STATE_HEADER_LEN + 1 + 8 + 8 + 1 + 8 + 8;
    let mut out = blob.to_vec();
    let at = REALS + 8 * vr as usize;
    out[at..at + 8].copy_from_slice(&value.to_le_bytes());
    fmi2_export::__private::reseal(&mut out);
    out
}

#[test]
fn a_state_whose_bytes_were_changed_is_refused_or_restored_whole() {
    // A serialized state is bytes a master holds, and may have changed. For every FMU, each Real
    // parameter of a running state is made 1e300 in the bytes, where its range allows: the
    // restore is refused and changes nothing, or it is accepted. NdotsController's running
    // observer needs the law of its design, and no law reaches a decay rate of 1e300 (the LMIs
    // are infeasible): that restore must be refused, after the state was read without a
    // synthesis.
    for fmu in all_fmus() {
        let id = fmu.id().to_owned();
        let inst = fmu.initialized("forged");
        let h = h(&inst);
        outputs_after_steps(&inst, 3, h);
        let state = inst.get_state().unwrap_or_else(|s| panic!("{id}: {s}"));
        let blob = inst
            .serialize(&state)
            .unwrap_or_else(|s| panic!("{id}: {s}"));
        let expected = outputs_after_steps(&inst, 5, h);
        let mut refused_alpha = false;
        for v in huge_real_parameters(&fmu) {
            assert_eq!(inst.set_state(&state), OK, "{id}");
            let Ok(forged) = inst.deserialize(&with_real(&blob, v.vr, HUGE)) else {
                inst.capture().take();
                continue;
            };
            let restored = inst.set_state(&forged);
            let log = inst.capture().take();
            inst.free_state(forged);
            if restored == OK {
                continue;
            }
            assert_eq!(restored, ERROR, "{id}: {} = {HUGE:e}: {log:?}", v.name);
            refused_alpha |= v.name == "alpha"
                && log
                    .iter()
                    .any(|m| m.text.contains("its design gives no law"));
            assert_eq!(
                outputs_after_steps(&inst, 5, h),
                expected,
                "{id}: a refused fmi2SetFMUstate ({} = {HUGE:e}) changed the instance",
                v.name
            );
            assert_eq!(inst.set_state(&state), OK, "{id}");
        }
        assert!(
            refused_alpha || id != "NdotsController",
            "{id}: fmi2SetFMUstate of a running state with alpha = {HUGE:e} was not refused for its law"
        );
        inst.free_state(state);
        inst.free();
    }
}

#[test]
fn a_state_slot_that_holds_a_state_is_reused() {
    // Section 2.1.8: when *FMUstate is not NULL on input it is a state this FMU returned before,
    // and fmi2GetFMUstate / fmi2DeSerializeFMUstate overwrite it in place.
    for fmu in all_fmus() {
        let id = fmu.id();
        let inst = fmu.initialized("reuse");
        let h = 1e-3;
        let state = inst.get_state().expect("state");
        let mut slot = state.raw();
        outputs_after_steps(&inst, 3, h);
        assert_eq!(
            // SAFETY: a writable slot holding a live state of this instance.
            unsafe { (fmu.api.get_fmu_state)(inst.raw(), &mut slot) },
            OK,
            "{id}"
        );
        assert_eq!(
            slot,
            state.raw(),
            "{id}: the state was not updated in place"
        );
        let expected = outputs_after_steps(&inst, 5, h);
        assert_eq!(inst.set_state(&state), OK);
        assert_eq!(
            outputs_after_steps(&inst, 5, h),
            expected,
            "{id}: the updated state is not the later one"
        );
        let blob = inst.serialize(&state).expect("blob");
        outputs_after_steps(&inst, 2, h);
        let later = inst.get_state().expect("later");
        let mut slot = later.raw();
        // SAFETY: `blob` holds blob.len() bytes; the slot holds a live state of this instance.
        let s = unsafe {
            (fmu.api.deserialize_fmu_state)(inst.raw(), blob.as_ptr().cast(), blob.len(), &mut slot)
        };
        assert_eq!(
            (s, slot),
            (OK, later.raw()),
            "{id}: fmi2DeSerializeFMUstate into a used slot"
        );
        assert_eq!(inst.set_state(&later), OK);
        assert_eq!(
            outputs_after_steps(&inst, 5, h),
            expected,
            "{id}: the deserialized content was not stored"
        );
        inst.free_state(later);
        inst.free_state(state);
    }
}

#[test]
fn status_queries_refuse_unknown_kinds() {
    // Section 4.2.3: fmi2GetXXXStatus answers fmi2Discard when the status is not available; an
    // unknown kind can never be fmi2OK.
    for fmu in all_fmus() {
        let inst = fmu.initialized("status");
        let a = &fmu.api;
        let (mut s, mut x, mut i, mut p) = (OK, 0.0, 0, null());
        for kind in [4, 99, u32::MAX] {
            // SAFETY: writable values.
            let statuses = unsafe {
                [
                    (a.get_status)(inst.raw(), kind, &mut s),
                    (a.get_real_status)(inst.raw(), kind, &mut x),
                    (a.get_integer_status)(inst.raw(), kind, &mut i),
                    (a.get_boolean_status)(inst.raw(), kind, &mut i),
                    (a.get_string_status)(inst.raw(), kind, &mut p),
                ]
            };
            for st in statuses {
                assert!(
                    st == DISCARD || st == ERROR,
                    "{}: status kind {kind}: {}",
                    fmu.id(),
                    status_name(st)
                );
            }
        }
    }
}

#[test]
fn outputs_are_valid_in_initialization_mode() {
    // DESIGN.md ("Details that masters rely on"): outputs are finite already in initialization
    // mode, and stay finite through the default experiment's first steps.
    for fmu in all_fmus() {
        let (inst, state) = instance_in(&fmu, N, "init").expect("reachable");
        inst.free_state(state);
        for var in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            match var.ty {
                VarType::Real => {
                    let x = inst
                        .get_real(var.vr)
                        .unwrap_or_else(|s| panic!("{} {}: {s}", fmu.id(), var.name));
                    assert!(
                        x.is_finite(),
                        "{} {} = {x} in initialization mode",
                        fmu.id(),
                        var.name
                    );
                }
                VarType::Integer => assert!(
                    inst.get_integer(var.vr).is_ok(),
                    "{} {}",
                    fmu.id(),
                    var.name
                ),
                VarType::Boolean => assert!(
                    inst.get_boolean(var.vr).is_ok(),
                    "{} {}",
                    fmu.id(),
                    var.name
                ),
                VarType::String => {}
            }
        }
    }
}

#[test]
fn a_model_failure_leads_to_the_error_state_and_reset_recovers() {
    // Section 2.1.3: after fmi2Error the master may only get values, reset, restore a state taken
    // before, or free; fmi2Reset (section 2.1.6) makes the instance new.
    let mut reached = 0;
    for fmu in all_fmus() {
        let Some((inst, state)) = error_instance(&fmu, "error") else {
            continue;
        };
        reached += 1;
        let id = fmu.id();
        assert_eq!(inst.step(0.0, 1e-3), ERROR, "{id}: step in the error state");
        assert_eq!(
            inst.terminate(),
            ERROR,
            "{id}: terminate in the error state"
        );
        assert_eq!(
            inst.set_state(&state),
            OK,
            "{id}: restoring a state taken before the error"
        );
        assert_eq!(
            inst.exit(),
            ERROR,
            "{id}: the restored state still has the failing parameter"
        );
        inst.free_state(state);
        assert_usable_after_reset(&inst, "error state");
    }
    eprintln!(
        "a_model_failure_leads_to_the_error_state_and_reset_recovers: {reached} FMUs reach the error state"
    );
    assert!(reached > 0, "no FMU could be driven into the error state");
}

#[test]
fn inputs_far_out_of_range_never_give_a_non_finite_real_with_ok() {
    // Found by the soak of random call sequences: NdotsController with y = -1e300 stepped until its
    // observer's estimate overflowed, and fmi2GetReal answered the NaN command with fmi2OK. An FMU
    // may fail such a run (fmi2Error, error state) but never hand the master a NaN or infinity.
    let mut caught = 0;
    for fmu in all_fmus() {
        let id = fmu.id().to_owned();
        let vars = &fmu.description.variables;
        let inputs: Vec<u32> = vars
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Input)
            .map(|v| v.vr)
            .collect();
        let reals = real_vrs(&fmu);
        for x in [-1e300, 1e300, f64::MAX, -f64::MAX] {
            let inst = fmu
                .instantiate("far")
                .unwrap_or_else(|m| panic!("{id}: {m:?}"));
            assert_eq!(inst.setup(start(&inst), None), OK);
            for &vr in &inputs {
                let status = inst.set_real(vr, x);
                assert!(
                    status == OK || status == ERROR,
                    "{id}: set {vr} = {x:e}: {}",
                    status_name(status)
                );
            }
            assert_eq!(inst.enter(), OK);
            if inst.exit() != OK {
                continue;
            }
            let mut out = vec![0.0; reals.len()];
            for k in 0..100 {
                let h = 1e-3;
                let stepped = inst.step(start(&inst) + k as f64 * h, h);
                let read = inst.get_reals(&reals, &mut out);
                if read == OK {
                    assert!(
                        out.iter().all(|v| v.is_finite()),
                        "{id}: inputs {x:e}, step {k}: fmi2OK with {out:?}"
                    );
                }
                if stepped != OK || read != OK {
                    let messages = inst.capture().take();
                    assert!(!messages.is_empty(), "{id}: a failure without a message");
                    caught += messages
                        .iter()
                        .filter(|m| m.text.contains("is not finite: the model left its range"))
                        .count();
                    break;
                }
            }
            inst.free();
        }
    }
    // The check after the model computed its outputs is what stopped the overflow; it must have
    // acted at least once here (NdotsController's command), or it no longer looks.
    assert!(caught > 0, "no output was ever found not finite");
}

#[test]
fn many_instances_of_one_fmu_are_independent() {
    // canBeInstantiatedOnlyOncePerProcess = false (section 4.3.1): instances share nothing.
    for fmu in all_fmus() {
        let a = fmu.initialized("a");
        let b = fmu.initialized("b");
        let h = 1e-3;
        let alone = outputs_after_steps(&a, 10, h);
        let c = fmu.initialized("c");
        for var in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input && v.ty == VarType::Real)
        {
            assert_eq!(c.set_real(var.vr, other_valid_value(var)), OK);
        }
        outputs_after_steps(&c, 10, h);
        assert_eq!(
            outputs_after_steps(&b, 10, h),
            alone,
            "{}: instance c disturbed instance b",
            fmu.id()
        );
        assert!(
            a.capture().is_empty() && b.capture().is_empty(),
            "messages leaked between instances"
        );
    }
}

#[test]
fn get_fmu_state_is_allowed_in_the_error_state() {
    // Section 2.1.3 and the state table of 4.2.4: fmi2GetFMUstate is allowed in the error state
    // (a master may keep the failed state for a post-mortem).
    for fmu in all_fmus() {
        let Some((inst, state)) = error_instance(&fmu, "error") else {
            continue;
        };
        let got = inst.get_state();
        assert!(
            got.is_ok(),
            "{}: fmi2GetFMUstate in the error state: {:?}",
            fmu.id(),
            inst.capture().take()
        );
        if let Ok(s) = got {
            inst.free_state(s);
        }
        inst.free_state(state);
    }
}

#[test]
fn the_error_state_is_reached_only_by_model_failures() {
    // The layer's documented design (fmu/export lib.rs): a call refused for its arguments or its
    // timing changes nothing, so the instance keeps stepping; this is stricter for the FMU and
    // invisible to a master that follows section 2.1.3.
    for fmu in all_fmus() {
        let inst = fmu.initialized("refused");
        assert_eq!(inst.step(0.0, -1.0), ERROR);
        assert_eq!(inst.set_real(fmu.description.unknown_vr(), 0.0), ERROR);
        assert_eq!(
            inst.step(0.0, 1e-3),
            OK,
            "{}: {:?}",
            fmu.id(),
            inst.capture().take()
        );
        assert!(
            inst.fmu
                .description
                .variables
                .iter()
                .any(|v| v.variability != Variability::Constant)
        );
    }
}

#[test]
fn an_instance_of_another_fmu_is_refused() {
    // A multi-FMU master that mixes up its handles passes one binary's fmi2Component to another.
    // The export layer checks a magic word before it trusts a handle (section 2.1.5 leaves the
    // check to the FMU). Today the word is the same for every model and holds only because it
    // sits at a different offset in each model's (not repr(C)) instance; a model-specific word
    // at a fixed offset would make the refusal certain.
    let fmus = all_fmus();
    for fmu in &fmus {
        for other in fmus.iter().filter(|f| f.guid() != fmu.guid()) {
            let foreign = other.initialized("foreign");
            let vr = [0u32];
            let mut x = [0.0];
            // SAFETY: a live instance of another FMU, on purpose; the FMU must refuse it.
            let statuses = unsafe {
                [
                    (fmu.api.get_real)(foreign.raw(), vr.as_ptr(), 1, x.as_mut_ptr()),
                    (fmu.api.do_step)(foreign.raw(), 0.0, 1e-3, 0),
                    (fmu.api.reset)(foreign.raw()),
                ]
            };
            assert_eq!(
                statuses,
                [ERROR; 3],
                "{} accepted an instance of {}",
                fmu.id(),
                other.id()
            );
            assert_usable_after_reset(&foreign, "after the mix-up");
        }
    }
}
