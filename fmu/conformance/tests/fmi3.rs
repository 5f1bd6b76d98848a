//! The FMI 3.0 FMUs of `target/fmu3`, loaded as a foreign FMI 3.0 importer loads them: every
//! function exported; every function in every state of the FMI 3.0 co-simulation state machine
//! that these FMUs can be in, with valid arguments, against the standard's table; null and bad
//! arguments, bad value references and `nValues`; FMU states round-tripped, truncated and
//! corrupted; a panic contained; eight threads stepping their own closed loops bit for bit like
//! the FMI 2.0 loop; 10 000 instantiate/free cycles with flat resident memory.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::ptr::{null, null_mut};

use fmu_conformance::fmi3::{
    ERROR3, FATAL3, FMI3_FUNCTIONS, Fmu3, Instance3, OK3, State3, pack_fmu3, packed_fmus3, sys3,
};
use fmu_conformance::{Fmu, Loop, Trajectory, packed_fmus, resident_bytes, target_dir};

fn all_fmus3() -> Vec<Fmu3> {
    packed_fmus3()
        .iter()
        .map(|p| Fmu3::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// The states of the FMI 3.0 co-simulation state machine (sections 2.3 and 4.2) these FMUs can
/// be in: no Configuration, Reconfiguration, Intermediate Update or Clock Activation Mode (no
/// structural parameters, no intermediate update, no clocks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    Terminated,
    Error,
}

use S::*;

const STATES: [S; 6] = [
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    Terminated,
    Error,
];
const ALL: &[S] = &STATES;
const GET: &[S] = &[InitializationMode, EventMode, StepMode, Terminated];
const SET: &[S] = &[Instantiated, InitializationMode, EventMode, StepMode];
const NOT_ERROR: &[S] = &[
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    Terminated,
];

/// Values within a declared range that a model may still reject (a zero mass, a huge gain).
fn poison_values(min: Option<f64>, max: Option<f64>) -> Vec<f64> {
    [0.0, -1.0, 1e300, -1e300, 1e-300]
        .into_iter()
        .filter(|x| min.is_none_or(|m| *x >= m) && max.is_none_or(|m| *x <= m))
        .collect()
}

/// An instance (with `eventModeUsed`) driven into `state`, with an FMU state taken right after
/// instantiation; `None` when the FMU has no way into `state` (an FMU that accepts every value
/// of every parameter never reaches the error state).
fn instance_in<'a>(fmu: &'a Fmu3, state: S) -> Option<(Instance3<'a>, State3)> {
    let start = fmu.description.default_experiment.0;
    if state == Error {
        for var in
            fmu.description.variables.iter().filter(|v| {
                v.ty == "Float64" && v.causality == "parameter" && v.variability == "fixed"
            })
        {
            for x in poison_values(var.min, var.max) {
                let inst = fmu.instantiate("error", true).ok()?;
                let saved = inst.get_state().ok()?;
                assert_eq!(inst.enter(start, None), OK3);
                assert_eq!(
                    inst.set_reals(&[var.vr], &[x]),
                    OK3,
                    "{} {} = {x}",
                    fmu.id(),
                    var.name
                );
                if inst.exit() == ERROR3 {
                    inst.capture().take();
                    return Some((inst, saved));
                }
                inst.free_state(saved);
            }
        }
        return None;
    }
    let inst = fmu
        .instantiate("probe", true)
        .unwrap_or_else(|m| panic!("{}: {m:?}", fmu.id()));
    let saved = inst.get_state().expect("fmi3GetFMUState in Instantiated");
    let ok = |what: &str, status| {
        assert_eq!(
            status,
            OK3,
            "{} {what}: {:?}",
            fmu.id(),
            inst.capture().take()
        )
    };
    if state != Instantiated {
        ok("enter", inst.enter(start, None));
    }
    if matches!(state, EventMode | StepMode | Terminated) {
        ok("exit", inst.exit());
    }
    if matches!(state, StepMode | Terminated) {
        ok("update", inst.update_discrete_states());
        ok("enter step mode", inst.enter_step_mode());
    }
    if state == Terminated {
        ok("terminate", inst.terminate());
    }
    inst.capture().take();
    Some((inst, saved))
}

type Call = fn(&Instance3<'_>, &State3, &[u8]) -> u32;

/// Every function with valid arguments, and the states FMI 3.0 allows it in for these FMUs
/// (fmi3Error with a message everywhere else). The functions an FMU does not support are refused
/// in every state.
fn calls() -> Vec<(&'static str, &'static [S], Call)> {
    vec![
        ("fmi3EnterInitializationMode", &[Instantiated], |i, _, _| {
            i.enter(0.0, None)
        }),
        (
            "fmi3ExitInitializationMode",
            &[InitializationMode],
            |i, _, _| i.exit(),
        ),
        ("fmi3EnterEventMode", &[StepMode], |i, _, _| {
            i.enter_event_mode()
        }),
        ("fmi3UpdateDiscreteStates", &[EventMode], |i, _, _| {
            i.update_discrete_states()
        }),
        ("fmi3EnterStepMode", &[EventMode], |i, _, _| {
            i.enter_step_mode()
        }),
        ("fmi3DoStep", &[StepMode], |i, _, _| {
            let h = i.fmu.description.default_experiment.2.unwrap_or(1e-4);
            i.step(i.fmu.description.default_experiment.0, h)
                .err()
                .unwrap_or(OK3)
        }),
        ("fmi3Terminate", &[EventMode, StepMode], |i, _, _| {
            i.terminate()
        }),
        ("fmi3Reset", ALL, |i, _, _| i.reset()),
        ("fmi3SetDebugLogging", ALL, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: no category, a live instance.
            unsafe { (api.set_debug_logging)(c, true, 0, null()) }
        }),
        ("fmi3GetFloat64", GET, |i, _, _| {
            let vr = i.fmu.description.first_of("output").map_or(0, |v| v.vr);
            i.get_real(vr).err().unwrap_or(OK3)
        }),
        ("fmi3GetInt32", GET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.get_int32)(c, null(), 0, null_mut(), 0) }
        }),
        ("fmi3GetBoolean", GET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.get_boolean)(c, null(), 0, null_mut(), 0) }
        }),
        ("fmi3GetString", GET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.get_string)(c, null(), 0, null_mut(), 0) }
        }),
        ("fmi3GetFloat32", GET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.get_float32)(c, null(), 0, null_mut(), 0) }
        }),
        ("fmi3SetFloat64", SET, |i, _, _| i.set_reals(&[], &[])),
        ("fmi3SetInt32", SET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.set_int32)(c, null(), 0, null(), 0) }
        }),
        ("fmi3SetUInt64", SET, |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe { (api.set_uint64)(c, null(), 0, null(), 0) }
        }),
        ("fmi3GetFMUState", NOT_ERROR, |i, _, _| {
            match i.get_state() {
                Ok(s) => i.free_state(s),
                Err(s) => s,
            }
        }),
        ("fmi3SetFMUState", ALL, |i, saved, _| i.set_state(saved)),
        ("fmi3SerializedFMUStateSize", ALL, |i, saved, _| {
            i.serialize(saved).err().unwrap_or(OK3)
        }),
        ("fmi3DeserializeFMUState", ALL, |i, _, blob| {
            match i.deserialize(blob) {
                Ok(s) => i.free_state(s),
                Err(s) => s,
            }
        }),
        ("fmi3FreeFMUState", ALL, |i, saved, _| {
            i.free_state(State3(saved.0))
        }),
        ("fmi3GetDirectionalDerivative", &[], |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe {
                (api.get_directional_derivative)(c, null(), 0, null(), 0, null(), 0, null_mut(), 0)
            }
        }),
        ("fmi3GetAdjointDerivative", &[], |i, _, _| {
            let (api, c) = (&i.fmu.api, i.raw());
            // SAFETY: empty arrays.
            unsafe {
                (api.get_adjoint_derivative)(c, null(), 0, null(), 0, null(), 0, null_mut(), 0)
            }
        }),
        ("fmi3EnterConfigurationMode", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.enter_configuration_mode)(i.raw()) }
        }),
        ("fmi3ExitConfigurationMode", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.exit_configuration_mode)(i.raw()) }
        }),
        ("fmi3GetOutputDerivatives", &[], |i, _, _| {
            // SAFETY: empty arrays.
            unsafe { (i.fmu.api.get_output_derivatives)(i.raw(), null(), 0, null(), null_mut(), 0) }
        }),
        ("fmi3EvaluateDiscreteStates", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.evaluate_discrete_states)(i.raw()) }
        }),
        ("fmi3EnterContinuousTimeMode", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.enter_continuous_time_mode)(i.raw()) }
        }),
        ("fmi3SetTime", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.set_time)(i.raw(), 0.0) }
        }),
        ("fmi3GetNumberOfContinuousStates", ALL, |i, _, _| {
            let mut n = 0usize;
            // SAFETY: a writable count.
            unsafe { (i.fmu.api.get_number_of_continuous_states)(i.raw(), &mut n) }
        }),
        ("fmi3GetNumberOfVariableDependencies", &[], |i, _, _| {
            let mut n = 0usize;
            // SAFETY: a writable count.
            unsafe { (i.fmu.api.get_number_of_variable_dependencies)(i.raw(), 0, &mut n) }
        }),
        ("fmi3SetIntervalDecimal", &[], |i, _, _| {
            // SAFETY: empty arrays.
            unsafe { (i.fmu.api.set_interval_decimal)(i.raw(), null(), 0, null()) }
        }),
        ("fmi3ActivateModelPartition", &[], |i, _, _| {
            // SAFETY: a live instance.
            unsafe { (i.fmu.api.activate_model_partition)(i.raw(), 0, 0.0) }
        }),
    ]
}

#[test]
fn every_fmi3_function_is_exported() {
    // Loading resolves every symbol of the header (Fmu3::load fails on a missing one).
    let fmus = all_fmus3();
    assert_eq!(
        FMI3_FUNCTIONS.len(),
        75,
        "the functions of fmi3FunctionTypes.h (FMI 3.0.2)"
    );
    for fmu in &fmus {
        // SAFETY: fmi3GetVersion takes nothing and returns a static string.
        let version = unsafe { std::ffi::CStr::from_ptr((fmu.api.get_version)()) };
        assert_eq!(version, c"3.0", "{}", fmu.id());
    }
}

#[test]
fn every_function_in_every_state_follows_the_fmi3_state_machine() {
    let fmus = all_fmus3();
    let mut cases = 0;
    for fmu in &fmus {
        let blob = {
            let (donor, saved) = instance_in(fmu, Instantiated).unwrap();
            donor.serialize(&saved).unwrap()
        };
        for state in STATES {
            for (name, allowed, call) in calls() {
                let Some((inst, saved)) = instance_in(fmu, state) else {
                    continue;
                };
                let expected = if allowed.contains(&state) {
                    OK3
                } else {
                    ERROR3
                };
                let status = call(&inst, &saved, &blob);
                assert_eq!(
                    status,
                    expected,
                    "{} {name} in {state:?}: {:?}",
                    fmu.id(),
                    inst.capture().take()
                );
                if expected == ERROR3 {
                    inst.logged(ERROR3, &[name])
                        .unwrap_or_else(|e| panic!("{} {name} in {state:?}: {e}", fmu.id()));
                }
                cases += 1;
            }
        }
    }
    eprintln!("FMI 3.0 state machine: {cases} cases (function x state x FMU)");
    assert!(
        cases >= fmus.len() * 5 * calls().len(),
        "every FMU reaches at least five states"
    );
}

#[test]
fn a_get_after_a_set_in_step_mode_waits_for_do_step_and_event_mode_allows_it() {
    for fmu in &all_fmus3() {
        let Some(input) = fmu.description.first_of("input") else {
            continue;
        };
        let output = fmu.description.first_of("output").unwrap();
        let (inst, _) = instance_in(fmu, StepMode).unwrap();
        let start = inst.get_real(input.vr).unwrap();
        assert_eq!(inst.set_reals(&[input.vr], &[start]), OK3);
        assert_eq!(inst.get_real(output.vr), Err(ERROR3), "{}", fmu.id());
        inst.logged(ERROR3, &["fmi3GetFloat64", "needs fmi3DoStep in between"])
            .unwrap();
        assert_eq!(inst.enter_event_mode(), OK3);
        assert_eq!(inst.set_reals(&[input.vr], &[start]), OK3);
        assert!(
            inst.get_real(output.vr).is_ok(),
            "{}: Event Mode, get after set",
            fmu.id()
        );
    }
}

#[test]
fn bad_arguments_are_refused_with_a_message_and_change_nothing() {
    let mut cases = 0;
    for fmu in &all_fmus3() {
        let (inst, _) = instance_in(fmu, StepMode).unwrap();
        let (api, c) = (&fmu.api, inst.raw());
        let output = fmu.description.first_of("output").unwrap();
        let unknown = fmu
            .description
            .variables
            .iter()
            .map(|v| v.vr)
            .max()
            .unwrap()
            + 100;
        let time = fmu.description.first_of("independent").unwrap();
        let mut x = [0.0f64; 2];
        let vrs = [output.vr, output.vr];
        let mut i = 0i32;
        // SAFETY: each call passes either valid arrays or the null pointer or length under test;
        // the FMU must check them before it reads.
        let results = unsafe {
            [
                (
                    "null valueReferences",
                    (api.get_float64)(c, null(), 1, x.as_mut_ptr(), 1),
                    "null pointer",
                ),
                (
                    "null values",
                    (api.get_float64)(c, vrs.as_ptr(), 1, null_mut(), 1),
                    "null pointer",
                ),
                (
                    "nValues too small",
                    (api.get_float64)(c, vrs.as_ptr(), 2, x.as_mut_ptr(), 1),
                    "nValues = 1",
                ),
                (
                    "nValues too large",
                    (api.set_float64)(c, vrs.as_ptr(), 1, x.as_ptr(), 2),
                    "nValues = 2",
                ),
                (
                    "unknown value reference",
                    (api.get_float64)(c, &unknown, 1, x.as_mut_ptr(), 1),
                    "unknown Float64",
                ),
                (
                    "wrong type",
                    (api.get_int32)(c, &output.vr, 1, &mut i, 1),
                    "not an Int32 variable",
                ),
                (
                    "type without variables",
                    (api.get_uint8)(c, &output.vr, 1, null_mut(), 1),
                    "not a UInt8 variable",
                ),
                (
                    "output set",
                    (api.set_float64)(c, &output.vr, 1, &1.0, 1),
                    "cannot be set",
                ),
                (
                    "independent variable set",
                    (api.set_float64)(c, &time.vr, 1, &0.5, 1),
                    "time is the independent variable",
                ),
                (
                    "null FMU state",
                    (api.set_fmu_state)(c, null_mut()),
                    "null pointer",
                ),
                (
                    "null step answers",
                    (api.do_step)(
                        c,
                        0.0,
                        1e-4,
                        false,
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                    ),
                    "null pointer",
                ),
                (
                    "non-positive step",
                    inst.step(0.0, 0.0).unwrap_err(),
                    "must be positive",
                ),
                (
                    "step not continuing",
                    inst.step(1.0, 1e-4).unwrap_err(),
                    "does not continue",
                ),
            ]
        };
        let messages = inst.capture().take();
        assert_eq!(
            messages.len(),
            results.len(),
            "{}: one message per refused call: {messages:#?}",
            fmu.id()
        );
        for ((what, status, fragment), (level, _, text)) in results.iter().zip(&messages) {
            assert_eq!((*status, *level), (ERROR3, ERROR3), "{} {what}", fmu.id());
            assert!(
                text.contains(fragment),
                "{} {what}: {text:?} lacks {fragment:?}",
                fmu.id()
            );
            cases += 1;
        }
        for v in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.causality == "input")
        {
            for bad in [f64::NAN, f64::INFINITY] {
                assert_eq!(inst.set_reals(&[v.vr], &[bad]), ERROR3);
                inst.logged(ERROR3, &[&format!("{} = ", v.name)]).unwrap();
                cases += 1;
            }
        }
        let start = fmu.description.default_experiment.0;
        assert!(
            inst.step(start, 1e-4).is_ok(),
            "{}: refused calls left the instance usable",
            fmu.id()
        );
        // Instantiation: a wrong token is refused, and Model Exchange by a co-simulation FMU.
        let mut wrong = fmu.token().to_bytes().to_vec();
        wrong[1] ^= 1;
        let wrong = std::ffi::CString::new(wrong).unwrap();
        let capture = fmu_conformance::fmi3::Capture3::default();
        // SAFETY: valid strings and a capture that outlives the calls.
        let (bad, me) = unsafe {
            (
                (api.instantiate_co_simulation)(
                    c"x".as_ptr(),
                    wrong.as_ptr(),
                    null(),
                    false,
                    false,
                    false,
                    false,
                    null(),
                    0,
                    capture.environment(),
                    Some(fmu_conformance::fmi3::log_message),
                    None,
                ),
                (api.instantiate_model_exchange)(
                    c"x".as_ptr(),
                    fmu.token().as_ptr(),
                    null(),
                    false,
                    false,
                    capture.environment(),
                    Some(fmu_conformance::fmi3::log_message),
                ),
            )
        };
        assert!(bad.is_null(), "{}", fmu.id());
        // A co-simulation-only FMU refuses Model Exchange; the suite of Model Exchange checks
        // the others.
        let exchange = fmu.description.model_exchange;
        assert_eq!(me.is_null(), !exchange, "{}", fmu.id());
        if !me.is_null() {
            // SAFETY: a live instance made just above, freed once.
            unsafe { (api.free_instance)(me) };
        }
        let messages = capture.take();
        assert!(
            messages
                .iter()
                .any(|(s, _, t)| *s == ERROR3 && t.contains("does not match")),
            "{messages:?}"
        );
        assert!(
            exchange
                || messages
                    .iter()
                    .any(|(_, _, t)| t.contains("co-simulation FMU only")),
            "{messages:?}"
        );
        cases += 2;
    }
    eprintln!("FMI 3.0 bad arguments: {cases} cases");
}

/// The outputs after each of `n` steps from `t0` by `h`.
fn outputs_over(inst: &Instance3<'_>, t0: f64, h: f64, n: usize) -> Vec<u64> {
    let outputs: Vec<u32> = inst
        .fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == "output" && v.ty == "Float64")
        .map(|v| v.vr)
        .collect();
    let mut out = vec![0.0; outputs.len()];
    let mut bits = Vec::new();
    for k in 0..n {
        inst.step(t0 + k as f64 * h, h).unwrap();
        assert_eq!(inst.get_reals(&outputs, &mut out), OK3);
        bits.extend(out.iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn states_round_trip_bit_for_bit_and_truncated_or_corrupted_ones_are_refused() {
    let fmus = all_fmus3();
    let mut refused = 0;
    for fmu in &fmus {
        let (start, _, step) = fmu.description.default_experiment;
        let h = step.unwrap_or(1e-4);
        let (inst, saved) = instance_in(fmu, StepMode).unwrap();
        inst.free_state(saved);
        outputs_over(&inst, start, h, 10);
        let t = start + 10.0 * h;
        let state = inst.get_state().unwrap();
        let blob = inst.serialize(&state).unwrap();
        let ahead = outputs_over(&inst, t, h, 50);
        let copy = inst.deserialize(&blob).unwrap();
        assert_eq!(inst.set_state(&copy), OK3);
        assert_eq!(
            outputs_over(&inst, t, h, 50),
            ahead,
            "{}: a deserialized state replays",
            fmu.id()
        );
        assert_eq!(inst.set_state(&state), OK3);
        assert_eq!(
            outputs_over(&inst, t, h, 50),
            ahead,
            "{}: a state replays",
            fmu.id()
        );
        for n in 0..blob.len() {
            assert_eq!(
                inst.deserialize(&blob[..n]).err(),
                Some(ERROR3),
                "{}: prefix of {n} bytes",
                fmu.id()
            );
            refused += 1;
        }
        for k in 0..blob.len() {
            let mut bad = blob.clone();
            bad[k] ^= 0x10;
            assert_eq!(
                inst.deserialize(&bad).err(),
                Some(ERROR3),
                "{}: byte {k} flipped",
                fmu.id()
            );
            refused += 1;
        }
        inst.capture().take();
        for other in fmus.iter().filter(|o| o.id() != fmu.id()) {
            let (o, s) = instance_in(other, Instantiated).unwrap();
            let foreign = o.serialize(&s).unwrap();
            assert_eq!(
                inst.deserialize(&foreign).err(),
                Some(ERROR3),
                "{}: a state of {}",
                fmu.id(),
                other.id()
            );
            inst.logged(ERROR3, &["another FMU"]).unwrap();
            refused += 1;
        }
    }
    eprintln!("FMI 3.0 FMU states: {refused} truncated, corrupted or foreign blobs refused");
}

#[test]
fn a_panic_in_do_step_is_fatal_for_its_instance_only() {
    let so = target_dir().join("release/libpanicking_fmu.so");
    assert!(
        so.is_file(),
        "{} is missing: run `cargo build --release --workspace` first",
        so.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let xml =
        fmi2_export::model_description3(<panicking_fmu::Panicking as fmi2_export::Model>::INFO);
    let fmu =
        Fmu3::load(&pack_fmu3(&so, &xml, dir.path()).unwrap()).unwrap_or_else(|e| panic!("{e}"));
    let (victim, _) = instance_in(&fmu, StepMode).unwrap();
    let (bystander, _) = instance_in(&fmu, StepMode).unwrap();
    assert_eq!(
        victim.set_reals(&[panicking_fmu::U], &[panicking_fmu::PANIC_INPUT]),
        OK3
    );
    assert_eq!(victim.step(0.0, 0.01), Err(FATAL3));
    victim
        .logged(FATAL3, &["fmi3DoStep", panicking_fmu::PANIC_TEXT])
        .unwrap();
    for (what, status) in [
        ("fmi3DoStep", victim.step(0.01, 0.01).unwrap_err()),
        (
            "fmi3GetFloat64",
            victim.get_real(panicking_fmu::X).unwrap_err(),
        ),
        ("fmi3Reset", victim.reset()),
        ("fmi3GetFMUState", victim.get_state().unwrap_err()),
    ] {
        assert_eq!(status, ERROR3, "{what} after fmi3Fatal");
    }
    assert_eq!(bystander.set_reals(&[panicking_fmu::U], &[1.0]), OK3);
    assert_eq!(
        bystander.step(0.0, 0.01),
        Ok(0.01),
        "the other instance is untouched"
    );
    victim.free();
}

#[test]
fn a_panic_in_a_model_exchange_evaluation_is_fatal_for_its_instance_only() {
    let so = target_dir().join("release/libpanicking_fmu.so");
    assert!(
        so.is_file(),
        "{} is missing: run `cargo build --release --workspace` first",
        so.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let xml =
        fmi2_export::model_description3(<panicking_fmu::Panicking as fmi2_export::Model>::INFO);
    let fmu =
        Fmu3::load(&pack_fmu3(&so, &xml, dir.path()).unwrap()).unwrap_or_else(|e| panic!("{e}"));
    let me = |name| {
        let inst = fmu.instantiate_me(name).unwrap_or_else(|m| panic!("{m:?}"));
        assert_eq!(inst.enter(0.0, None), OK3);
        assert_eq!(inst.exit(), OK3);
        assert_eq!(inst.update_discrete_states(), OK3);
        // SAFETY: a live instance.
        let s = unsafe { (fmu.api.enter_continuous_time_mode)(inst.raw()) };
        assert_eq!(s, OK3);
        inst
    };
    let (victim, bystander) = (me("victim"), me("bystander"));
    let mut dx = [0.0];
    assert_eq!(
        victim.set_reals(&[panicking_fmu::U], &[panicking_fmu::PANIC_INPUT]),
        OK3
    );
    // SAFETY: one writable derivative.
    let s = unsafe { (fmu.api.get_continuous_state_derivatives)(victim.raw(), dx.as_mut_ptr(), 1) };
    assert_eq!(s, FATAL3);
    victim
        .logged(
            FATAL3,
            &[
                "fmi3GetContinuousStateDerivatives",
                panicking_fmu::PANIC_TEXT,
            ],
        )
        .unwrap();
    // SAFETY: a live (fatal) instance.
    let s = unsafe { (fmu.api.set_time)(victim.raw(), 0.1) };
    assert_eq!(s, ERROR3, "fmi3SetTime after fmi3Fatal");
    assert_eq!(bystander.set_reals(&[panicking_fmu::U], &[1.0]), OK3);
    // SAFETY: one writable derivative.
    let s =
        unsafe { (fmu.api.get_continuous_state_derivatives)(bystander.raw(), dx.as_mut_ptr(), 1) };
    assert_eq!((s, dx), (OK3, [1.0]), "the other instance is untouched");
    victim.free();
}

/// The closed loop of `fmu_conformance::Loop` through FMI 3.0: the controller exchanges in Event
/// Mode (its command depends on the inputs set at the same point).
fn fmi3_loop(
    reference: &Fmu3,
    plant: &Fmu3,
    controller: &Fmu3,
    steps: usize,
    h: f64,
) -> Trajectory {
    fn start(f: &Fmu3) -> Instance3<'_> {
        let i = f.instantiate("loop", true).unwrap();
        assert_eq!(i.enter(0.0, None), OK3);
        assert_eq!(i.exit(), OK3);
        assert_eq!(i.update_discrete_states(), OK3);
        assert_eq!(i.enter_step_mode(), OK3);
        i
    }
    let (r, p, c) = (start(reference), start(plant), start(controller));
    let vr = |f: &Fmu3, n: &str| {
        f.description
            .variable(n)
            .unwrap_or_else(|| panic!("{} has no {n}", f.id()))
            .vr
    };
    let ref_out = ["y_ref", "v_ref", "a_ref"].map(|n| vr(reference, n));
    let plant_out = ["y", "v"].map(|n| vr(plant, n));
    let ctrl_in = ["y_ref", "v_ref", "a_ref", "y", "v"].map(|n| vr(controller, n));
    let (ctrl_cmd, plant_cmd) = (vr(controller, "p_cmd"), vr(plant, "p_cmd"));
    let mut trajectory = Trajectory::default();
    let (mut refs, mut ys, mut cmd) = ([0.0; 3], [0.0; 2], [0.0]);
    for k in 0..steps {
        let t = k as f64 * h;
        assert_eq!(r.get_reals(&ref_out, &mut refs), OK3);
        assert_eq!(p.get_reals(&plant_out, &mut ys), OK3);
        assert_eq!(c.enter_event_mode(), OK3);
        assert_eq!(
            c.set_reals(&ctrl_in, &[refs[0], refs[1], refs[2], ys[0], ys[1]]),
            OK3
        );
        assert_eq!(c.get_reals(&[ctrl_cmd], &mut cmd), OK3);
        assert_eq!(c.update_discrete_states(), OK3);
        assert_eq!(c.enter_step_mode(), OK3);
        assert_eq!(p.set_reals(&[plant_cmd], &cmd), OK3);
        trajectory.y.push(ys[0]);
        trajectory.v.push(ys[1]);
        trajectory.p_cmd.push(cmd[0]);
        for i in [&r, &p, &c] {
            i.step(t, h)
                .unwrap_or_else(|s| panic!("step at {t}: {s} {:?}", i.capture().take()));
        }
    }
    trajectory
}

#[test]
fn eight_threads_step_their_own_loops_bit_for_bit_like_the_fmi2_loop() {
    const THREADS: usize = 8;
    // 2 s of model time at the paper's sampling time: every subsystem of the switch model is
    // visited, and a difference anywhere in the first 20 000 steps would show.
    const STEPS: usize = 20_000;
    const H: f64 = 1e-4;
    let fmus3 = all_fmus3();
    let fmus2: Vec<Fmu> = packed_fmus()
        .iter()
        .map(|p| Fmu::load(p).unwrap())
        .collect();
    let by3 = |id: &str| fmus3.iter().find(|f| f.id() == id).unwrap();
    let by2 = |id: &str| fmus2.iter().find(|f| f.id() == id).unwrap();
    let controllers = ["PidController", "TsController", "NdotsController"];
    let fmi2: Vec<Trajectory> = controllers
        .iter()
        .map(|c| Loop::new(by2("PamReference"), by2("PamPlant"), by2(c), "fmi2").run(STEPS, H))
        .collect();
    let fmi3: Vec<Trajectory> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|k| {
                let controller = by3(controllers[k % controllers.len()]);
                let (r, p) = (by3("PamReference"), by3("PamPlant"));
                scope.spawn(move || fmi3_loop(r, p, controller, STEPS, H))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, t) in fmi3.iter().enumerate() {
        t.bitwise_eq(&fmi2[k % controllers.len()])
            .unwrap_or_else(|e| panic!("thread {k} ({}): {e}", controllers[k % controllers.len()]));
    }
}

#[test]
fn ten_thousand_cycles_keep_resident_memory_flat() {
    // As for FMI 2.0 (lifetime.rs): a leak of one small allocation per cycle would add at least
    // 320 KiB over 10 000 cycles; the bound is 256 KiB, above the page-granular noise.
    const CYCLES: usize = 10_000;
    const BOUND: u64 = 256 << 10;
    for fmu in &all_fmus3() {
        let (start, _, step) = fmu.description.default_experiment;
        let h = step.unwrap_or(1e-4);
        let cycle = || {
            let inst = fmu.instantiate("cycle", false).unwrap();
            assert_eq!(inst.enter(start, None), OK3);
            assert_eq!(inst.exit(), OK3);
            for k in 0..10 {
                inst.step(start + k as f64 * h, h).unwrap();
            }
            let state = inst.get_state().unwrap();
            assert_eq!(inst.free_state(state), OK3);
            assert_eq!(inst.step(0.0, -1.0), Err(ERROR3));
            assert_eq!(inst.terminate(), OK3);
            inst.free();
        };
        for _ in 0..500 {
            cycle();
        }
        let before = resident_bytes();
        for _ in 0..CYCLES {
            cycle();
        }
        let growth = resident_bytes().saturating_sub(before);
        eprintln!(
            "{}: FMI 3.0 RSS +{} KiB over {CYCLES} cycles",
            fmu.id(),
            growth >> 10
        );
        assert!(
            growth < BOUND,
            "{}: resident memory grew by {growth} bytes",
            fmu.id()
        );
    }
}

#[test]
fn a_state_of_an_fmi3_instance_is_not_an_instance_of_fmi2() {
    // One binary serves both APIs; a pointer made by one is refused by the other.
    let fmus2: Vec<Fmu> = packed_fmus()
        .iter()
        .map(|p| Fmu::load(p).unwrap())
        .collect();
    let fmus3 = all_fmus3();
    let plant2 = fmus2.iter().find(|f| f.id() == "PamPlant").unwrap();
    let plant3 = fmus3.iter().find(|f| f.id() == "PamPlant").unwrap();
    let i3 = plant3.instantiate("three", false).unwrap();
    let i2 = plant2.instantiate("two").unwrap();
    // SAFETY: live instances of the same model through the other API: each must refuse.
    unsafe {
        assert_eq!((plant2.api.reset)(i3.raw()), fmu_conformance::ERROR);
        assert_eq!((plant3.api.reset)(i2.raw()), ERROR3);
    }
    let _ = sys3::fmi3Status_fmi3OK;
}

/// What the importer knows of an instance in a random sequence: its state, the time of its next
/// step, and whether the FMU state taken at instantiation was freed.
struct Model {
    state: S,
    steps: u32,
    saved_freed: bool,
}

/// The calls of the random sequences: each returns the status the FMU gave; `expect` predicts it
/// and moves the model on success.
const RANDOM_CALLS: &[&str] = &[
    "enter",
    "exit",
    "event",
    "update",
    "stepmode",
    "step",
    "terminate",
    "reset",
    "get",
    "getstate",
    "setstate",
    "freestate",
    "unsupported",
];

fn random_call(inst: &Instance3<'_>, saved: &State3, m: &Model, h: f64, name: &str) -> u32 {
    let t0 = inst.fmu.description.default_experiment.0;
    match name {
        "enter" => inst.enter(t0, None),
        "exit" => inst.exit(),
        "event" => inst.enter_event_mode(),
        "update" => inst.update_discrete_states(),
        "stepmode" => inst.enter_step_mode(),
        "step" => inst
            .step(t0 + f64::from(m.steps) * h, h)
            .err()
            .unwrap_or(OK3),
        "terminate" => inst.terminate(),
        "reset" => inst.reset(),
        "get" => {
            let vr = inst.fmu.description.first_of("output").map_or(0, |v| v.vr);
            inst.get_real(vr).err().unwrap_or(OK3)
        }
        "getstate" => match inst.get_state() {
            Ok(s) => inst.free_state(s),
            Err(s) => s,
        },
        "setstate" => inst.set_state(saved),
        "freestate" => inst.free_state(State3(saved.0)),
        // SAFETY: a live instance.
        _ => unsafe { (inst.fmu.api.enter_configuration_mode)(inst.raw()) },
    }
}

/// The status FMI 3.0 gives `name` in the model's state; on success the model moves on.
fn expect(m: &mut Model, name: &str) -> u32 {
    let s = m.state;
    let ok = match name {
        "enter" => s == Instantiated,
        "exit" => s == InitializationMode,
        "event" | "step" => s == StepMode,
        "update" | "stepmode" => s == EventMode,
        "terminate" => matches!(s, EventMode | StepMode),
        "reset" => true,
        "get" => GET.contains(&s),
        "getstate" => NOT_ERROR.contains(&s),
        "setstate" | "freestate" => !m.saved_freed,
        _ => false,
    };
    if ok {
        match name {
            "enter" => m.state = InitializationMode,
            "exit" | "event" => m.state = EventMode,
            "stepmode" => m.state = StepMode,
            "step" => m.steps += 1,
            "terminate" => m.state = Terminated,
            // The saved state was taken right after instantiation.
            "reset" | "setstate" => (m.state, m.steps) = (Instantiated, 0),
            "freestate" => m.saved_freed = true,
            _ => {}
        }
    }
    if ok { OK3 } else { ERROR3 }
}

#[test]
fn random_call_sequences_follow_a_model_of_the_state_machine() {
    let env = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let sequences = env("FMU_CONFORMANCE_SEQUENCES", 400);
    let length = env("FMU_CONFORMANCE_CALLS", 80) as usize;
    let seed = env("FMU_CONFORMANCE_SEED", 20_261_212);
    let fmus = all_fmus3();
    let mut calls = 0;
    for (f, fmu) in fmus.iter().enumerate() {
        if !fmu_conformance::sequences_run_on(fmu.id()) {
            continue;
        }
        let began = std::time::Instant::now();
        let h = fmu.description.default_experiment.2.unwrap_or(1e-4);
        for k in 0..sequences {
            let sequence_seed = seed ^ ((f as u64) << 32) ^ k;
            let mut rng = fmu_conformance::Rng::new(sequence_seed);
            let (inst, saved) = instance_in(fmu, Instantiated).unwrap();
            let mut model = Model {
                state: Instantiated,
                steps: 0,
                saved_freed: false,
            };
            let mut history = Vec::new();
            for _ in 0..length {
                let name = *rng.pick(RANDOM_CALLS);
                history.push(name);
                let got = random_call(&inst, &saved, &model, h, name);
                let want = expect(&mut model, name);
                assert_eq!(
                    got,
                    want,
                    "{} seed {sequence_seed}: after {history:?} in {:?}: {:?}",
                    fmu.id(),
                    model.state,
                    inst.capture().take()
                );
                calls += 1;
            }
            inst.capture().take();
        }
        eprintln!(
            "FMI 3.0 random sequences: {}: {sequences} sequences in {:.1} s",
            fmu.id(),
            began.elapsed().as_secs_f64()
        );
    }
    eprintln!("FMI 3.0 random sequences: {calls} calls checked");
}
