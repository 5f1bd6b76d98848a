//! The Model Exchange interface of the packed FMUs that offer it (PamPlant, PamReference), for
//! FMI 2.0 (`target/fmu`) and FMI 3.0 (`target/fmu3`), loaded as a foreign importer loads them,
//! each case for both standards:
//! - every function in every state of each standard's Model Exchange state machine, allowed or
//!   refused as its table says (FMI 2.0 section 3.2.3, FMI 3.0 section 3.2);
//! - vectors of the wrong length, null pointers and non-finite values refused with a message and
//!   changing nothing; co-simulation functions refused by a Model Exchange instance and the
//!   reverse;
//! - eight threads integrating their own instances bit for bit like one;
//! - FMU states in Continuous-Time Mode round-tripped (set, serialized, deserialized: the
//!   trajectory after restoring equals the one without), a state taken in Event Mode restoring
//!   Event Mode, a co-simulation instance's state refused;
//! - seeded random call sequences judged by the same tables: a legal call answers OK, a refused
//!   one Error with a message naming it and changes nothing (states, inputs and parameters read
//!   back as set), no Fatal; `FMU_CONFORMANCE_SEQUENCES` (default 400 per FMU and standard),
//!   `FMU_CONFORMANCE_CALLS` (80) and `FMU_CONFORMANCE_SEED` as for `random_calls`;
//! - 10 000 instantiate, initialize, integrate, free cycles with resident memory flat.
//!
//! The integrator, the state round trip, the random sequences and the cycles are written once,
//! over the trait `Me` that both standards' instances implement.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::collections::BTreeMap;
use std::ptr::{null, null_mut};

use fmu_conformance::fmi3::{ERROR3, FATAL3, Fmu3, Instance3, OK3, State3, packed_fmus3, sys3};
use fmu_conformance::{
    Causality, ERROR, FATAL, Fmu, Instance, OK, Rng, State, VarType, packed_fmus, resident_bytes,
    sys,
};

/// The states of the Model Exchange state machines these FMUs can be in (no Configuration Mode:
/// no structural parameters).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
}

use S::*;

const STATES: [S; 6] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
const ALL: &[S] = &STATES;

fn exchange_fmus() -> Vec<Fmu> {
    let fmus: Vec<Fmu> = packed_fmus()
        .iter()
        .map(|p| Fmu::load(p).unwrap_or_else(|e| panic!("{e}")))
        .filter(|f| f.description.model_exchange)
        .collect();
    assert_eq!(
        fmus.len(),
        2,
        "PamPlant and PamReference offer Model Exchange"
    );
    fmus
}

fn exchange_fmus3() -> Vec<Fmu3> {
    let fmus: Vec<Fmu3> = packed_fmus3()
        .iter()
        .map(|p| Fmu3::load(p).unwrap_or_else(|e| panic!("{e}")))
        .filter(|f| f.description.model_exchange)
        .collect();
    assert_eq!(
        fmus.len(),
        2,
        "PamPlant and PamReference offer Model Exchange"
    );
    fmus
}

/// A parameter value that makes initialization fail, if the FMU has one: the way into the error
/// state.
fn poison(fmu: &Fmu) -> Option<(u32, f64)> {
    let start = fmu.description.default_experiment.0;
    for var in fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.ty == VarType::Real)
    {
        for x in [0.0, -1.0, 1e300, -1e300] {
            if var.min.is_some_and(|m| x < m) || var.max.is_some_and(|m| x > m) {
                continue;
            }
            let inst = fmu.instantiate_me("poison").ok()?;
            assert_eq!(inst.setup(start, None), OK);
            assert_eq!(inst.set_real(var.vr, x), OK);
            assert_eq!(inst.enter(), OK);
            let failed = inst.exit() == ERROR;
            inst.free();
            if failed {
                return Some((var.vr, x));
            }
        }
    }
    None
}

/// An FMI 2.0 Model Exchange instance driven into `state`.
fn instance_in(fmu: &Fmu, state: S) -> Option<Instance<'_>> {
    let inst = fmu
        .instantiate_me("me")
        .unwrap_or_else(|m| panic!("{}: {m:?}", fmu.id()));
    if state == Instantiated {
        return Some(inst);
    }
    assert_eq!(inst.setup(fmu.description.default_experiment.0, None), OK);
    if state == Error {
        let (vr, x) = poison(fmu)?;
        assert_eq!(inst.set_real(vr, x), OK);
    }
    assert_eq!(inst.enter(), OK);
    if state == InitializationMode {
        return Some(inst);
    }
    let exited = inst.exit();
    if state == Error {
        assert_eq!(exited, ERROR);
        inst.capture().take();
        return Some(inst);
    }
    assert_eq!(exited, OK, "{}: {:?}", fmu.id(), inst.capture().take());
    if state == EventMode {
        return Some(inst);
    }
    let mut info = event_info();
    // SAFETY: a live instance and a writable event info.
    assert_eq!(
        // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
        unsafe { (fmu.api.new_discrete_states)(inst.raw(), &mut info) },
        OK
    );
    // SAFETY: a live instance.
    assert_eq!(
        // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
        unsafe { (fmu.api.enter_continuous_time_mode)(inst.raw()) },
        OK
    );
    if state == Terminated {
        assert_eq!(inst.terminate(), OK);
    }
    Some(inst)
}

fn event_info() -> sys::fmi2EventInfo {
    sys::fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    }
}

type Call2 = fn(&Instance<'_>, &Fmu) -> sys::fmi2Status;

/// Every function of FMI 2.0 Model Exchange (and the common ones whose table differs) with
/// valid arguments, and the states in which FMI 2.0's table (section 3.2.3) allows it.
fn calls2() -> Vec<(&'static str, &'static [S], Call2)> {
    const EVENT_CT: &[S] = &[EventMode, ContinuousTimeMode];
    const OBSERVE: &[S] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    vec![
        ("fmi2SetTime", EVENT_CT, |i, f| {
            // SAFETY: a live instance.
            unsafe { (f.api.set_time)(i.raw(), f.description.default_experiment.0) }
        }),
        ("fmi2SetContinuousStates", &[ContinuousTimeMode], |i, f| {
            let n = f.description.states;
            let mut x = vec![0.0; n];
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.get_continuous_states)(i.raw(), x.as_mut_ptr(), n) };
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.set_continuous_states)(i.raw(), x.as_ptr(), n) }
        }),
        (
            "fmi2GetDerivatives",
            &[EventMode, ContinuousTimeMode, Terminated, Error],
            |i, f| {
                let n = f.description.states;
                let mut dx = vec![0.0; n];
                // SAFETY: `dx` holds `n` values.
                unsafe { (f.api.get_derivatives)(i.raw(), dx.as_mut_ptr(), n) }
            },
        ),
        ("fmi2GetEventIndicators", OBSERVE, |i, f| {
            let n = f.description.event_indicators;
            let mut z = vec![0.0; n];
            // SAFETY: `z` holds `n` values.
            unsafe { (f.api.get_event_indicators)(i.raw(), z.as_mut_ptr(), n) }
        }),
        ("fmi2GetContinuousStates", OBSERVE, |i, f| {
            let n = f.description.states;
            let mut x = vec![0.0; n];
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.get_continuous_states)(i.raw(), x.as_mut_ptr(), n) }
        }),
        (
            "fmi2GetNominalsOfContinuousStates",
            &[
                Instantiated,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ],
            |i, f| {
                let n = f.description.states;
                let mut x = vec![0.0; n];
                // SAFETY: `x` holds `n` values.
                unsafe { (f.api.get_nominals_of_continuous_states)(i.raw(), x.as_mut_ptr(), n) }
            },
        ),
        ("fmi2EnterEventMode", EVENT_CT, |i, f| {
            // SAFETY: a live instance.
            unsafe { (f.api.enter_event_mode)(i.raw()) }
        }),
        ("fmi2NewDiscreteStates", &[EventMode], |i, f| {
            let mut info = event_info();
            // SAFETY: a writable event info.
            unsafe { (f.api.new_discrete_states)(i.raw(), &mut info) }
        }),
        ("fmi2EnterContinuousTimeMode", &[EventMode], |i, f| {
            // SAFETY: a live instance.
            unsafe { (f.api.enter_continuous_time_mode)(i.raw()) }
        }),
        (
            "fmi2CompletedIntegratorStep",
            &[ContinuousTimeMode],
            |i, f| {
                let (mut event, mut stop) = (1, 1);
                // SAFETY: two writable flags.
                let s =
                    unsafe { (f.api.completed_integrator_step)(i.raw(), 1, &mut event, &mut stop) };
                assert!(s != OK || (event, stop) == (0, 0), "no step event, no stop");
                s
            },
        ),
        ("fmi2Terminate", EVENT_CT, |i, _| i.terminate()),
        ("fmi2Reset", ALL, |i, _| i.reset()),
        ("fmi2SetupExperiment", &[Instantiated], |i, f| {
            i.setup(f.description.default_experiment.0, None)
        }),
        ("fmi2EnterInitializationMode", &[Instantiated], |i, _| {
            i.enter()
        }),
        (
            "fmi2ExitInitializationMode",
            &[InitializationMode],
            |i, _| i.exit(),
        ),
        ("fmi2GetReal", OBSERVE, |i, f| {
            let vr = f
                .description
                .variables
                .iter()
                .find(|v| v.causality == Causality::Output)
                .map_or(0, |v| v.vr);
            i.get_real(vr).err().unwrap_or(OK)
        }),
        (
            "fmi2SetReal",
            &[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
            ],
            |i, _| i.set_reals(&[], &[]),
        ),
        ("fmi2GetFMUstate", ALL, |i, _| match i.get_state() {
            Ok(s) => i.free_state(s),
            Err(s) => s,
        }),
        // The state of a fresh instance of the same FMU, deserialized, set and freed.
        ("fmi2SetFMUstate", ALL, |i, f| {
            let donor = f.instantiate_me("donor").unwrap();
            let blob = donor.serialize(&donor.get_state().unwrap()).unwrap();
            match i.deserialize(&blob) {
                Ok(s) => {
                    let status = i.set_state(&s);
                    i.free_state(s);
                    status
                }
                Err(s) => s,
            }
        }),
        ("fmi2DoStep", &[], |i, f| {
            i.step(f.description.default_experiment.0, 1e-4)
        }),
        ("fmi2GetRealStatus", &[], |i, _| {
            i.last_successful_time().err().unwrap_or(OK)
        }),
    ]
}

#[test]
fn fmi2_every_function_in_every_state_follows_the_model_exchange_table() {
    let mut cases = 0;
    for fmu in &exchange_fmus() {
        for state in STATES {
            for (name, allowed, call) in calls2() {
                let Some(inst) = instance_in(fmu, state) else {
                    continue;
                };
                let expected = if allowed.contains(&state) { OK } else { ERROR };
                let status = call(&inst, fmu);
                assert_eq!(
                    status,
                    expected,
                    "{} {name} in {state:?}: {:?}",
                    fmu.id(),
                    inst.capture().take()
                );
                if expected == ERROR {
                    inst.logged(ERROR, &[name])
                        .unwrap_or_else(|e| panic!("{} {name} in {state:?}: {e}", fmu.id()));
                }
                cases += 1;
            }
        }
    }
    eprintln!("FMI 2.0 Model Exchange state machine: {cases} cases (function x state x FMU)");
    assert!(cases >= 2 * 5 * calls2().len());
}

#[test]
fn fmi2_bad_vectors_are_refused_with_a_message_and_change_nothing() {
    let mut cases = 0;
    for fmu in &exchange_fmus() {
        let inst = instance_in(fmu, ContinuousTimeMode).unwrap();
        let (nx, nz) = (fmu.description.states, fmu.description.event_indicators);
        let mut x = vec![0.0; nx];
        let raw = inst.raw();
        // SAFETY: `x` holds `nx` values.
        assert_eq!(
            // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
            unsafe { (fmu.api.get_continuous_states)(raw, x.as_mut_ptr(), nx) },
            OK
        );
        let mut big = vec![0.0; nx + nz + 2];
        for (name, status) in [
            // SAFETY: every buffer is longer than the length passed.
            ("nx", unsafe {
                (fmu.api.get_continuous_states)(raw, big.as_mut_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("nx", unsafe {
                (fmu.api.get_derivatives)(raw, big.as_mut_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("nx", unsafe {
                (fmu.api.set_continuous_states)(raw, big.as_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("ni", unsafe {
                (fmu.api.get_event_indicators)(raw, big.as_mut_ptr(), nz + 1)
            }),
            // SAFETY: as above.
            ("nx", unsafe {
                (fmu.api.get_nominals_of_continuous_states)(raw, big.as_mut_ptr(), nx + 1)
            }),
            // SAFETY: a null pointer for a non-empty vector, which the FMU must refuse.
            ("null", unsafe {
                (fmu.api.get_event_indicators)(raw, null_mut(), nz.max(1))
            }),
            // SAFETY: as above.
            ("null", unsafe {
                (fmu.api.new_discrete_states)(raw, null_mut())
            }),
            // SAFETY: as above.
            ("null", unsafe {
                (fmu.api.completed_integrator_step)(raw, 0, null_mut(), null_mut())
            }),
            // SAFETY: a live instance.
            ("time", unsafe { (fmu.api.set_time)(raw, f64::NAN) }),
        ]
        .into_iter()
        .collect::<Vec<_>>()
        {
            assert_eq!(status, ERROR, "{} {name}", fmu.id());
            cases += 1;
        }
        let messages = inst.capture().take();
        for name in ["nx", "ni", "null", "time"] {
            assert!(
                messages
                    .iter()
                    .any(|m| m.status == ERROR && m.text.contains(name)),
                "{} {name}: {messages:?}",
                fmu.id()
            );
        }
        if nx > 0 {
            // SAFETY: a null pointer for a non-empty vector, which the FMU must refuse.
            assert_eq!(
                // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
                unsafe { (fmu.api.set_continuous_states)(raw, null(), nx) },
                ERROR
            );
            inst.logged(ERROR, &["null pointer"]).unwrap();
            let mut nan = x.clone();
            nan[0] = f64::NAN;
            // SAFETY: `nan` holds `nx` values.
            assert_eq!(
                // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
                unsafe { (fmu.api.set_continuous_states)(raw, nan.as_ptr(), nx) },
                ERROR
            );
            inst.logged(ERROR, &["not a finite number"]).unwrap();
            let mut after = vec![0.0; nx];
            // SAFETY: `after` holds `nx` values.
            assert_eq!(
                // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
                unsafe { (fmu.api.get_continuous_states)(raw, after.as_mut_ptr(), nx) },
                OK
            );
            assert_eq!(after, x, "{}: a refused set changed the states", fmu.id());
            cases += 1;
        }
        // The instance is still usable: an integrator step and an event.
        // SAFETY: `x` holds `nx` values.
        assert_eq!(
            // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
            unsafe { (fmu.api.set_continuous_states)(raw, x.as_ptr(), nx) },
            OK
        );
        // SAFETY: a live instance.
        assert_eq!(unsafe { (fmu.api.enter_event_mode)(raw) }, OK);
        // Co-simulation instances refuse the Model Exchange functions.
        let cs = fmu.initialized("cs");
        // SAFETY: a live instance.
        assert_eq!(unsafe { (fmu.api.set_time)(cs.raw(), 0.0) }, ERROR);
        cs.logged(ERROR, &["fmi2SetTime", "Model Exchange function"])
            .unwrap();
        cases += 1;
    }
    eprintln!("FMI 2.0 Model Exchange bad arguments: {cases} cases");
}

/// An FMI 3.0 Model Exchange instance driven into `state`.
fn instance3_in(fmu: &Fmu3, state: S) -> Option<Instance3<'_>> {
    let inst = fmu
        .instantiate_me("me")
        .unwrap_or_else(|m| panic!("{}: {m:?}", fmu.id()));
    let start = fmu.description.default_experiment.0;
    if state == Instantiated {
        return Some(inst);
    }
    if state == Error {
        // The plant refuses damping_rule = 1 without a lag in Model Exchange; the reference has
        // no parameter it refuses within its ranges at these values.
        let var = fmu.description.variable("damping_rule")?;
        assert_eq!(inst.enter(start, None), OK3);
        // SAFETY: one Int32 value.
        let s = unsafe { (fmu.api.set_int32)(inst.raw(), &var.vr, 1, &1, 1) };
        assert_eq!(s, OK3);
        assert_eq!(inst.exit(), ERROR3);
        inst.capture().take();
        return Some(inst);
    }
    assert_eq!(inst.enter(start, None), OK3);
    if state == InitializationMode {
        return Some(inst);
    }
    assert_eq!(
        inst.exit(),
        OK3,
        "{}: {:?}",
        fmu.id(),
        inst.capture().take()
    );
    if state == EventMode {
        return Some(inst);
    }
    assert_eq!(inst.update_discrete_states(), OK3);
    // SAFETY: a live instance.
    assert_eq!(
        // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
        unsafe { (fmu.api.enter_continuous_time_mode)(inst.raw()) },
        OK3
    );
    if state == Terminated {
        assert_eq!(inst.terminate(), OK3);
    }
    Some(inst)
}

type Call3 = fn(&Instance3<'_>, &Fmu3) -> sys3::fmi3Status;

/// Every function of FMI 3.0 Model Exchange (and the common ones whose table differs) with valid
/// arguments, and the states in which FMI 3.0's table allows it.
fn calls3() -> Vec<(&'static str, &'static [S], Call3)> {
    const EVENT_CT: &[S] = &[EventMode, ContinuousTimeMode];
    const OBSERVE: &[S] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
    ];
    vec![
        ("fmi3SetTime", EVENT_CT, |i, f| {
            // SAFETY: a live instance.
            unsafe { (f.api.set_time)(i.raw(), f.description.default_experiment.0) }
        }),
        ("fmi3SetContinuousStates", &[ContinuousTimeMode], |i, f| {
            let n = f.description.states;
            let mut x = vec![0.0; n];
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.get_continuous_states)(i.raw(), x.as_mut_ptr(), n) };
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.set_continuous_states)(i.raw(), x.as_ptr(), n) }
        }),
        ("fmi3GetContinuousStateDerivatives", OBSERVE, |i, f| {
            let n = f.description.states;
            let mut dx = vec![0.0; n];
            // SAFETY: `dx` holds `n` values.
            unsafe { (f.api.get_continuous_state_derivatives)(i.raw(), dx.as_mut_ptr(), n) }
        }),
        ("fmi3GetEventIndicators", OBSERVE, |i, f| {
            let n = f.description.event_indicators;
            let mut z = vec![0.0; n];
            // SAFETY: `z` holds `n` values.
            unsafe { (f.api.get_event_indicators)(i.raw(), z.as_mut_ptr(), n) }
        }),
        ("fmi3GetContinuousStates", OBSERVE, |i, f| {
            let n = f.description.states;
            let mut x = vec![0.0; n];
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.get_continuous_states)(i.raw(), x.as_mut_ptr(), n) }
        }),
        ("fmi3GetNominalsOfContinuousStates", OBSERVE, |i, f| {
            let n = f.description.states;
            let mut x = vec![0.0; n];
            // SAFETY: `x` holds `n` values.
            unsafe { (f.api.get_nominals_of_continuous_states)(i.raw(), x.as_mut_ptr(), n) }
        }),
        ("fmi3GetNumberOfContinuousStates", ALL, |i, f| {
            let mut n = usize::MAX;
            // SAFETY: a writable count.
            let s = unsafe { (f.api.get_number_of_continuous_states)(i.raw(), &mut n) };
            assert!(s != OK3 || n == f.description.states);
            s
        }),
        ("fmi3GetNumberOfEventIndicators", ALL, |i, f| {
            let mut n = usize::MAX;
            // SAFETY: a writable count.
            let s = unsafe { (f.api.get_number_of_event_indicators)(i.raw(), &mut n) };
            assert!(s != OK3 || n == f.description.event_indicators);
            s
        }),
        ("fmi3EnterInitializationMode", &[Instantiated], |i, f| {
            i.enter(f.description.default_experiment.0, None)
        }),
        (
            "fmi3ExitInitializationMode",
            &[InitializationMode],
            |i, _| i.exit(),
        ),
        ("fmi3EnterEventMode", &[ContinuousTimeMode], |i, _| {
            i.enter_event_mode()
        }),
        ("fmi3UpdateDiscreteStates", &[EventMode], |i, _| {
            i.update_discrete_states()
        }),
        ("fmi3EnterContinuousTimeMode", &[EventMode], |i, f| {
            // SAFETY: a live instance.
            unsafe { (f.api.enter_continuous_time_mode)(i.raw()) }
        }),
        (
            "fmi3CompletedIntegratorStep",
            &[ContinuousTimeMode],
            |i, f| {
                let (mut event, mut stop) = (true, true);
                // SAFETY: two writable flags.
                let s = unsafe {
                    (f.api.completed_integrator_step)(i.raw(), true, &mut event, &mut stop)
                };
                assert!(s != OK3 || (!event && !stop), "no step event, no stop");
                s
            },
        ),
        ("fmi3Terminate", EVENT_CT, |i, _| i.terminate()),
        ("fmi3Reset", ALL, |i, _| i.reset()),
        ("fmi3EnterStepMode", &[], |i, _| i.enter_step_mode()),
        ("fmi3DoStep", &[], |i, f| {
            i.step(f.description.default_experiment.0, 1e-4)
                .err()
                .unwrap_or(OK3)
        }),
        ("fmi3GetFloat64", OBSERVE, |i, f| {
            let vr = f
                .description
                .variables
                .iter()
                .find(|v| v.causality == "output")
                .map_or(0, |v| v.vr);
            i.get_real(vr).err().unwrap_or(OK3)
        }),
        (
            "fmi3SetFloat64",
            &[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
            ],
            |i, _| i.set_reals(&[], &[]),
        ),
        (
            "fmi3GetFMUState",
            &[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
            ],
            |i, _| match i.get_state() {
                Ok(s) => i.free_state(s),
                Err(s) => s,
            },
        ),
        // The state of a fresh instance of the same FMU, deserialized, set and freed: allowed in
        // the error state too, as the way out of it.
        ("fmi3SetFMUState", ALL, |i, f| {
            let donor = f.instantiate_me("donor").unwrap();
            let blob = donor.serialize(&donor.get_state().unwrap()).unwrap();
            match i.deserialize(&blob) {
                Ok(s) => {
                    let status = i.set_state(&s);
                    i.free_state(s);
                    status
                }
                Err(s) => s,
            }
        }),
    ]
}

#[test]
fn fmi3_every_function_in_every_state_follows_the_model_exchange_table() {
    let mut cases = 0;
    for fmu in &exchange_fmus3() {
        for state in STATES {
            for (name, allowed, call) in calls3() {
                let Some(inst) = instance3_in(fmu, state) else {
                    continue;
                };
                let expected = if allowed.contains(&state) {
                    OK3
                } else {
                    ERROR3
                };
                let status = call(&inst, fmu);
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
    eprintln!("FMI 3.0 Model Exchange state machine: {cases} cases (function x state x FMU)");
    assert!(cases >= 2 * 5 * calls3().len());
}

#[test]
fn fmi3_bad_vectors_are_refused_with_a_message_and_change_nothing() {
    let mut cases = 0;
    for fmu in &exchange_fmus3() {
        let inst = instance3_in(fmu, ContinuousTimeMode).unwrap();
        let (nx, nz) = (fmu.description.states, fmu.description.event_indicators);
        let raw = inst.raw();
        let api = &fmu.api;
        let mut x = vec![0.0; nx];
        // SAFETY: `x` holds `nx` values.
        assert_eq!(
            // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
            unsafe { (api.get_continuous_states)(raw, x.as_mut_ptr(), nx) },
            OK3
        );
        let mut big = vec![0.0; nx + nz + 2];
        for (name, status) in [
            // SAFETY: every buffer is longer than the length passed.
            ("nx", unsafe {
                (api.get_continuous_states)(raw, big.as_mut_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("nx", unsafe {
                (api.get_continuous_state_derivatives)(raw, big.as_mut_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("nx", unsafe {
                (api.set_continuous_states)(raw, big.as_ptr(), nx + 1)
            }),
            // SAFETY: as above.
            ("ni", unsafe {
                (api.get_event_indicators)(raw, big.as_mut_ptr(), nz + 1)
            }),
            // SAFETY: a null pointer, which the FMU must refuse.
            ("null", unsafe {
                (api.get_number_of_event_indicators)(raw, null_mut())
            }),
            // SAFETY: as above.
            ("null", unsafe {
                (api.completed_integrator_step)(raw, false, null_mut(), null_mut())
            }),
            // SAFETY: a live instance.
            ("time", unsafe { (api.set_time)(raw, f64::INFINITY) }),
        ]
        .into_iter()
        .collect::<Vec<_>>()
        {
            assert_eq!(status, ERROR3, "{} {name}", fmu.id());
            cases += 1;
        }
        let messages = inst.capture().take();
        for name in ["nx", "ni", "null", "time"] {
            assert!(
                messages
                    .iter()
                    .any(|(s, _, t)| *s == ERROR3 && t.contains(name)),
                "{} {name}: {messages:?}",
                fmu.id()
            );
        }
        if nx > 0 {
            let mut nan = x.clone();
            nan[nx - 1] = f64::NAN;
            // SAFETY: `nan` holds `nx` values.
            assert_eq!(
                // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
                unsafe { (api.set_continuous_states)(raw, nan.as_ptr(), nx) },
                ERROR3
            );
            let mut after = vec![0.0; nx];
            // SAFETY: `after` holds `nx` values.
            assert_eq!(
                // SAFETY: the buffers hold the lengths passed (or are null where refused); a live instance.
                unsafe { (api.get_continuous_states)(raw, after.as_mut_ptr(), nx) },
                OK3
            );
            assert_eq!(after, x, "{}: a refused set changed the states", fmu.id());
            cases += 1;
        }
        // Co-simulation functions are refused by a Model Exchange instance.
        assert_eq!(inst.enter_event_mode(), OK3);
        assert_eq!(inst.enter_step_mode(), ERROR3);
        inst.logged(ERROR3, &["fmi3EnterStepMode", "co-simulation function"])
            .unwrap();
        cases += 1;
    }
    eprintln!("FMI 3.0 Model Exchange bad arguments: {cases} cases");
}

// The drivers below are written once for both standards, over `Me`.

/// FMI 2.0 and 3.0 give their statuses the same values.
type Status = sys::fmi2Status;
const _: () = assert!(OK == OK3 && ERROR == ERROR3 && FATAL == FATAL3);

/// A vector of reals of Model Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Vector {
    States,
    Derivatives,
    Indicators,
    Nominals,
}

const VECTORS: [Vector; 4] = [
    Vector::States,
    Vector::Derivatives,
    Vector::Indicators,
    Vector::Nominals,
];

/// The functions the drivers call by purpose; [`Me::name`] gives each standard's name, under
/// which the tables above list the states it is allowed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F {
    EnterInit,
    ExitInit,
    SetTime,
    SetStates,
    Get(Vector),
    EnterEventMode,
    Update,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetReal,
    GetReal,
    Terminate,
    Reset,
    GetState,
    SetState,
    FreeState,
    Serialize,
    Deserialize,
}

/// `x` as a pointer for a call that reads `n` values: null for `None`.
fn ptr(x: Option<&[f64]>, n: usize) -> *const f64 {
    x.map_or(null(), |x| {
        assert!(x.len() >= n, "a buffer shorter than the length passed");
        x.as_ptr()
    })
}

/// `x` as a pointer for a call that writes `n` values: null for `None`.
fn ptr_mut(x: Option<&mut [f64]>, n: usize) -> *mut f64 {
    x.map_or(null_mut(), |x| {
        assert!(x.len() >= n, "a buffer shorter than the length passed");
        x.as_mut_ptr()
    })
}

/// A function of a table: its name, the states it is allowed in, the call with valid arguments.
type Entry<I> = (&'static str, &'static [S], Box<dyn Fn(&I) -> Status>);

/// A Model Exchange instance of FMI 2.0 or 3.0, as the integrator, the FMU state round trip, the
/// random sequences and the cycles call it: every buffer is at least as long as the length passed
/// (checked), `None` passes a null pointer.
trait Me: Sized {
    type State;
    /// The standard's name of the function.
    fn name(f: F) -> &'static str;
    /// The standard's table above: each function with valid arguments and where it is allowed.
    fn table() -> Vec<Entry<Self>>;
    /// The numbers of continuous states and event indicators.
    fn sizes(&self) -> (usize, usize);
    fn set_time(&self, t: f64) -> Status;
    fn set_states(&self, x: Option<&[f64]>, n: usize) -> Status;
    fn get(&self, which: Vector, out: Option<&mut [f64]>, n: usize) -> Status;
    fn enter_event_mode(&self) -> Status;
    /// `fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`.
    fn update(&self) -> Status;
    fn enter_continuous_time_mode(&self) -> Status;
    /// With null flags if `null`; with fmi2OK, no step event and no stop asked (checked).
    fn completed_integrator_step(&self, null: bool) -> Status;
    fn set_reals(&self, vrs: &[u32], x: &[f64]) -> Status;
    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> Status;
    fn terminate(&self) -> Status;
    fn get_state(&self) -> Result<Self::State, Status>;
    fn set_state(&self, state: &Self::State) -> Status;
    fn free_state(&self, state: Self::State) -> Status;
    fn serialize(&self, state: &Self::State) -> Result<Vec<u8>, Status>;
    fn deserialize(&self, blob: &[u8]) -> Result<Self::State, Status>;
    /// The messages logged since the last call, status and text.
    fn messages(&self) -> Vec<(Status, String)>;
}

impl Me for Instance<'_> {
    type State = State;

    fn name(f: F) -> &'static str {
        match f {
            F::EnterInit => "fmi2EnterInitializationMode",
            F::ExitInit => "fmi2ExitInitializationMode",
            F::SetTime => "fmi2SetTime",
            F::SetStates => "fmi2SetContinuousStates",
            F::Get(Vector::States) => "fmi2GetContinuousStates",
            F::Get(Vector::Derivatives) => "fmi2GetDerivatives",
            F::Get(Vector::Indicators) => "fmi2GetEventIndicators",
            F::Get(Vector::Nominals) => "fmi2GetNominalsOfContinuousStates",
            F::EnterEventMode => "fmi2EnterEventMode",
            F::Update => "fmi2NewDiscreteStates",
            F::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            F::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            F::SetReal => "fmi2SetReal",
            F::GetReal => "fmi2GetReal",
            F::Terminate => "fmi2Terminate",
            F::Reset => "fmi2Reset",
            F::GetState => "fmi2GetFMUstate",
            F::SetState => "fmi2SetFMUstate",
            F::FreeState => "fmi2FreeFMUstate",
            F::Serialize => "fmi2SerializeFMUstate",
            F::Deserialize => "fmi2DeSerializeFMUstate",
        }
    }

    fn table() -> Vec<Entry<Self>> {
        calls2()
            .into_iter()
            .map(|(name, allowed, call)| {
                let call: Box<dyn Fn(&Self) -> Status> = Box::new(move |i: &Self| call(i, i.fmu));
                (name, allowed, call)
            })
            .collect()
    }

    fn sizes(&self) -> (usize, usize) {
        (
            self.fmu.description.states,
            self.fmu.description.event_indicators,
        )
    }

    fn set_time(&self, t: f64) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.api.set_time)(self.raw(), t) }
    }

    fn set_states(&self, x: Option<&[f64]>, n: usize) -> Status {
        let p = ptr(x, n);
        // SAFETY: `p` is null or points to at least `n` values.
        unsafe { (self.fmu.api.set_continuous_states)(self.raw(), p, n) }
    }

    fn get(&self, which: Vector, out: Option<&mut [f64]>, n: usize) -> Status {
        let a = &self.fmu.api;
        let f = match which {
            Vector::States => a.get_continuous_states,
            Vector::Derivatives => a.get_derivatives,
            Vector::Indicators => a.get_event_indicators,
            Vector::Nominals => a.get_nominals_of_continuous_states,
        };
        let p = ptr_mut(out, n);
        // SAFETY: `p` is null or points to at least `n` writable values.
        unsafe { f(self.raw(), p, n) }
    }

    fn enter_event_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.api.enter_event_mode)(self.raw()) }
    }

    fn update(&self) -> Status {
        let mut info = event_info();
        // SAFETY: a writable event info.
        unsafe { (self.fmu.api.new_discrete_states)(self.raw(), &mut info) }
    }

    fn enter_continuous_time_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.api.enter_continuous_time_mode)(self.raw()) }
    }

    fn completed_integrator_step(&self, null: bool) -> Status {
        let (mut event, mut stop) = (1, 1);
        let (e, s) = if null {
            (null_mut(), null_mut())
        } else {
            (&raw mut event, &raw mut stop)
        };
        // SAFETY: two writable flags, or null ones.
        let status = unsafe { (self.fmu.api.completed_integrator_step)(self.raw(), 1, e, s) };
        assert!(
            status != OK || (event, stop) == (0, 0),
            "no step event, no stop"
        );
        status
    }

    fn set_reals(&self, vrs: &[u32], x: &[f64]) -> Status {
        Instance::set_reals(self, vrs, x)
    }

    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> Status {
        Instance::get_reals(self, vrs, out)
    }

    fn terminate(&self) -> Status {
        Instance::terminate(self)
    }

    fn get_state(&self) -> Result<State, Status> {
        Instance::get_state(self)
    }

    fn set_state(&self, state: &State) -> Status {
        Instance::set_state(self, state)
    }

    fn free_state(&self, state: State) -> Status {
        Instance::free_state(self, state)
    }

    fn serialize(&self, state: &State) -> Result<Vec<u8>, Status> {
        Instance::serialize(self, state)
    }

    fn deserialize(&self, blob: &[u8]) -> Result<State, Status> {
        Instance::deserialize(self, blob)
    }

    fn messages(&self) -> Vec<(Status, String)> {
        self.capture()
            .take()
            .into_iter()
            .map(|m| (m.status, m.text))
            .collect()
    }
}

impl Me for Instance3<'_> {
    type State = State3;

    fn name(f: F) -> &'static str {
        match f {
            F::EnterInit => "fmi3EnterInitializationMode",
            F::ExitInit => "fmi3ExitInitializationMode",
            F::SetTime => "fmi3SetTime",
            F::SetStates => "fmi3SetContinuousStates",
            F::Get(Vector::States) => "fmi3GetContinuousStates",
            F::Get(Vector::Derivatives) => "fmi3GetContinuousStateDerivatives",
            F::Get(Vector::Indicators) => "fmi3GetEventIndicators",
            F::Get(Vector::Nominals) => "fmi3GetNominalsOfContinuousStates",
            F::EnterEventMode => "fmi3EnterEventMode",
            F::Update => "fmi3UpdateDiscreteStates",
            F::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            F::CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            F::SetReal => "fmi3SetFloat64",
            F::GetReal => "fmi3GetFloat64",
            F::Terminate => "fmi3Terminate",
            F::Reset => "fmi3Reset",
            F::GetState => "fmi3GetFMUState",
            F::SetState => "fmi3SetFMUState",
            F::FreeState => "fmi3FreeFMUState",
            F::Serialize => "fmi3SerializeFMUState",
            F::Deserialize => "fmi3DeserializeFMUState",
        }
    }

    fn table() -> Vec<Entry<Self>> {
        calls3()
            .into_iter()
            .map(|(name, allowed, call)| {
                let call: Box<dyn Fn(&Self) -> Status> = Box::new(move |i: &Self| call(i, i.fmu));
                (name, allowed, call)
            })
            .collect()
    }

    fn sizes(&self) -> (usize, usize) {
        (
            self.fmu.description.states,
            self.fmu.description.event_indicators,
        )
    }

    fn set_time(&self, t: f64) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.api.set_time)(self.raw(), t) }
    }

    fn set_states(&self, x: Option<&[f64]>, n: usize) -> Status {
        let p = ptr(x, n);
        // SAFETY: `p` is null or points to at least `n` values.
        unsafe { (self.fmu.api.set_continuous_states)(self.raw(), p, n) }
    }

    fn get(&self, which: Vector, out: Option<&mut [f64]>, n: usize) -> Status {
        let a = &self.fmu.api;
        let f = match which {
            Vector::States => a.get_continuous_states,
            Vector::Derivatives => a.get_continuous_state_derivatives,
            Vector::Indicators => a.get_event_indicators,
            Vector::Nominals => a.get_nominals_of_continuous_states,
        };
        let p = ptr_mut(out, n);
        // SAFETY: `p` is null or points to at least `n` writable values.
        unsafe { f(self.raw(), p, n) }
    }

    fn enter_event_mode(&self) -> Status {
        Instance3::enter_event_mode(self)
    }

    fn update(&self) -> Status {
        self.update_discrete_states()
    }

    fn enter_continuous_time_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.api.enter_continuous_time_mode)(self.raw()) }
    }

    fn completed_integrator_step(&self, null: bool) -> Status {
        let (mut event, mut stop) = (true, true);
        let (e, s) = if null {
            (null_mut(), null_mut())
        } else {
            (&raw mut event, &raw mut stop)
        };
        // SAFETY: two writable flags, or null ones.
        let status = unsafe { (self.fmu.api.completed_integrator_step)(self.raw(), true, e, s) };
        assert!(status != OK3 || (!event && !stop), "no step event, no stop");
        status
    }

    fn set_reals(&self, vrs: &[u32], x: &[f64]) -> Status {
        Instance3::set_reals(self, vrs, x)
    }

    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> Status {
        Instance3::get_reals(self, vrs, out)
    }

    fn terminate(&self) -> Status {
        Instance3::terminate(self)
    }

    fn get_state(&self) -> Result<State3, Status> {
        Instance3::get_state(self)
    }

    fn set_state(&self, state: &State3) -> Status {
        Instance3::set_state(self, state)
    }

    fn free_state(&self, state: State3) -> Status {
        Instance3::free_state(self, state)
    }

    fn serialize(&self, state: &State3) -> Result<Vec<u8>, Status> {
        Instance3::serialize(self, state)
    }

    fn deserialize(&self, blob: &[u8]) -> Result<State3, Status> {
        Instance3::deserialize(self, blob)
    }

    fn messages(&self) -> Vec<(Status, String)> {
        self.capture()
            .take()
            .into_iter()
            .map(|(s, _, t)| (s, t))
            .collect()
    }
}

/// A Real (Float64) variable, as the drivers use it.
#[derive(Clone, Debug)]
struct Var {
    vr: u32,
    /// A continuous input: settable in every state where a set is allowed (FMI 2.0 section
    /// 3.2.3, FMI 3.0 section 3.2: the inputs of Continuous-Time Mode).
    input: bool,
    /// An input or a parameter: the FMU stores it as set, and a get returns it.
    tracked: bool,
    start: f64,
    min: Option<f64>,
    max: Option<f64>,
}

/// What the drivers read of a model description, of either standard.
#[derive(Clone, Debug)]
struct Vars {
    reals: Vec<Var>,
    /// The plant's pressure command, driven as a ramp by the integrator.
    p_cmd: Option<u32>,
    /// The Real outputs, recorded by the integrator (the reference has no state).
    outputs: Vec<u32>,
    /// A value reference of no variable, and one of a variable that is not a Real.
    unknown: u32,
    not_real: Option<u32>,
    start: f64,
}

fn vars2(fmu: &Fmu) -> Vars {
    let d = &fmu.description;
    let real = |v: &&fmu_conformance::ScalarVariable| v.ty == VarType::Real;
    Vars {
        reals: d
            .variables
            .iter()
            .filter(real)
            .map(|v| Var {
                vr: v.vr,
                input: v.causality == Causality::Input
                    && v.variability == fmu_conformance::Variability::Continuous,
                tracked: matches!(v.causality, Causality::Input | Causality::Parameter),
                start: v.start_number().unwrap_or(0.0),
                min: v.min,
                max: v.max,
            })
            .collect(),
        p_cmd: d.vr("p_cmd"),
        outputs: d
            .variables
            .iter()
            .filter(|v| real(v) && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect(),
        unknown: d.unknown_vr(),
        not_real: d.variables.iter().find(|v| !real(v)).map(|v| v.vr),
        start: d.default_experiment.0,
    }
}

fn vars3(fmu: &Fmu3) -> Vars {
    let d = &fmu.description;
    let real = |v: &&fmu_conformance::fmi3::Variable3| v.ty == "Float64";
    Vars {
        reals: d
            .variables
            .iter()
            .filter(real)
            .map(|v| Var {
                vr: v.vr,
                // FMI 3.0: a Float64 without variability is continuous.
                input: v.causality == "input"
                    && matches!(v.variability.as_str(), "" | "continuous"),
                tracked: matches!(v.causality.as_str(), "input" | "parameter"),
                start: 0.0,
                min: v.min,
                max: v.max,
            })
            .collect(),
        p_cmd: d.variable("p_cmd").map(|v| v.vr),
        outputs: d
            .variables
            .iter()
            .filter(|v| real(v) && v.causality == "output")
            .map(|v| v.vr)
            .collect(),
        unknown: d.variables.iter().map(|v| v.vr).max().map_or(0, |m| m + 1),
        not_real: d.variables.iter().find(|v| !real(v)).map(|v| v.vr),
        start: d.default_experiment.0,
    }
}

/// Forward Euler over `n` steps of `h` from `t0` (the instance in Continuous-Time Mode at `t0`),
/// with an event whenever an indicator changes sign and the plant's pressure command a ramp: a
/// crude but deterministic integrator, so that runs can be compared bit for bit. Returns the
/// states and the Real outputs after each step.
fn euler<I: Me>(inst: &I, vars: &Vars, t0: f64, n: usize, h: f64) -> Vec<f64> {
    let (nx, nz) = inst.sizes();
    let (mut x, mut dx, mut z, mut z_old) =
        (vec![0.0; nx], vec![0.0; nx], vec![0.0; nz], vec![0.0; nz]);
    let mut y = vec![0.0; vars.outputs.len()];
    let ok = |what: F, status: Status| {
        assert_eq!(status, OK, "{}: {:?}", I::name(what), inst.messages());
    };
    let mut trajectory = Vec::with_capacity(n * (nx + y.len()));
    ok(
        F::Get(Vector::States),
        inst.get(Vector::States, Some(&mut x), nx),
    );
    ok(
        F::Get(Vector::Indicators),
        inst.get(Vector::Indicators, Some(&mut z_old), nz),
    );
    for k in 0..n {
        let t = t0 + k as f64 * h;
        ok(
            F::Get(Vector::Derivatives),
            inst.get(Vector::Derivatives, Some(&mut dx), nx),
        );
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += h * di;
        }
        ok(F::SetTime, inst.set_time(t + h));
        if let Some(vr) = vars.p_cmd {
            ok(F::SetReal, inst.set_reals(&[vr], &[30e3 + 3e5 * (t + h)]));
        }
        ok(F::SetStates, inst.set_states(Some(&x), nx));
        ok(
            F::Get(Vector::Indicators),
            inst.get(Vector::Indicators, Some(&mut z), nz),
        );
        if z.iter().zip(&z_old).any(|(a, b)| (*a > 0.0) != (*b > 0.0)) {
            ok(F::EnterEventMode, inst.enter_event_mode());
            ok(F::Update, inst.update());
            ok(
                F::EnterContinuousTimeMode,
                inst.enter_continuous_time_mode(),
            );
            ok(
                F::Get(Vector::Indicators),
                inst.get(Vector::Indicators, Some(&mut z), nz),
            );
        }
        z_old.clone_from(&z);
        ok(F::GetReal, inst.get_reals(&vars.outputs, &mut y));
        trajectory.extend_from_slice(&x);
        trajectory.extend_from_slice(&y);
    }
    trajectory
}

fn bitwise_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits())
}

/// `run` of each FMU alone, then in eight threads at once: every thread's result bit for bit
/// the one alone.
fn eight_threads_like_one<T: Sync>(fmus: &[T], id: fn(&T) -> &str, run: fn(&T) -> Vec<f64>) {
    for fmu in fmus {
        let alone = run(fmu);
        assert!(!alone.is_empty(), "{}: nothing recorded", id(fmu));
        let runs: Vec<Vec<f64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..8).map(|_| scope.spawn(|| run(fmu))).collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for run in runs {
            assert!(
                bitwise_eq(&run, &alone),
                "{}: a thread's run differs from the run alone",
                id(fmu)
            );
        }
    }
}

#[test]
fn fmi2_eight_threads_integrate_their_own_instances_bit_for_bit_like_one() {
    eight_threads_like_one(&exchange_fmus(), Fmu::id, |fmu| {
        let vars = vars2(fmu);
        euler(
            &instance_in(fmu, ContinuousTimeMode).unwrap(),
            &vars,
            vars.start,
            2000,
            1e-5,
        )
    });
}

#[test]
fn fmi3_eight_threads_integrate_their_own_instances_bit_for_bit_like_one() {
    eight_threads_like_one(&exchange_fmus3(), Fmu3::id, |fmu| {
        let vars = vars3(fmu);
        euler(
            &instance3_in(fmu, ContinuousTimeMode).unwrap(),
            &vars,
            vars.start,
            2000,
            1e-5,
        )
    });
}

/// In Continuous-Time Mode after 50 steps: a state taken, serialized and deserialized replays the
/// next 100 steps bit for bit, both copies; a state taken in Event Mode restores Event Mode; a
/// state of a co-simulation instance of the same FMU (`cs_blob`) is refused.
fn states_round_trip<I: Me>(me: &I, vars: &Vars, cs_blob: &[u8], id: &str) {
    let h = 1e-5;
    euler(me, vars, vars.start, 50, h);
    let t = vars.start + 50.0 * h;
    let saved = me.get_state().unwrap();
    let blob = me.serialize(&saved).unwrap();
    let ahead = euler(me, vars, t, 100, h);
    let copy = me.deserialize(&blob).unwrap();
    for (what, state) in [("deserialized", &copy), ("taken", &saved)] {
        assert_eq!(me.set_state(state), OK, "{id}: {:?}", me.messages());
        assert!(
            bitwise_eq(&euler(me, vars, t, 100, h), &ahead),
            "{id}: the trajectory after setting the {what} state differs"
        );
    }
    // Event Mode is where NewDiscreteStates (UpdateDiscreteStates) is allowed, and only there.
    assert_eq!(me.enter_event_mode(), OK);
    let event = me.get_state().unwrap();
    assert_eq!(me.enter_continuous_time_mode(), OK);
    assert_eq!(me.set_state(&event), OK);
    assert_eq!(
        me.update(),
        OK,
        "{id}: a state taken in Event Mode restores another state: {:?}",
        me.messages()
    );
    assert_eq!(me.enter_continuous_time_mode(), OK);
    // A state of a co-simulation instance is not one of a Model Exchange instance.
    let foreign = me.deserialize(cs_blob).unwrap();
    assert_eq!(me.set_state(&foreign), ERROR, "{id}");
    let name = I::name(F::SetState);
    assert!(
        me.messages()
            .iter()
            .any(|(s, t)| *s == ERROR && t.contains(name) && t.contains("co-simulation")),
        "{id}: {name} of a co-simulation state"
    );
    for s in [saved, copy, event, foreign] {
        assert_eq!(me.free_state(s), OK);
    }
}

#[test]
fn fmi2_fmu_states_round_trip_in_model_exchange_and_a_co_simulation_state_is_refused() {
    for fmu in &exchange_fmus() {
        let cs = fmu.initialized("cs");
        let cs_blob = cs.serialize(&cs.get_state().unwrap()).unwrap();
        let me = instance_in(fmu, ContinuousTimeMode).unwrap();
        states_round_trip(&me, &vars2(fmu), &cs_blob, fmu.id());
    }
}

#[test]
fn fmi3_fmu_states_round_trip_in_model_exchange_and_a_co_simulation_state_is_refused() {
    for fmu in &exchange_fmus3() {
        let cs = fmu.instantiate("cs", true).unwrap();
        assert_eq!(cs.enter(fmu.description.default_experiment.0, None), OK3);
        assert_eq!(cs.exit(), OK3);
        let cs_blob = cs.serialize(&cs.get_state().unwrap()).unwrap();
        let me = instance3_in(fmu, ContinuousTimeMode).unwrap();
        states_round_trip(&me, &vars3(fmu), &cs_blob, fmu.id());
    }
}

/// What a random sequence knows of its Model Exchange instance.
#[derive(Clone, Debug)]
struct Known {
    state: S,
    /// Inputs and parameters set in this sequence, by value reference: a get returns these bits.
    values: BTreeMap<u32, u64>,
    /// The continuous states, when set or read since the FMU last had occasion to change them.
    x: Option<Vec<f64>>,
}

impl Known {
    fn fresh() -> Self {
        Known {
            state: Instantiated,
            values: BTreeMap::new(),
            x: None,
        }
    }
}

/// How the FMU must answer one call.
enum Verdict {
    /// Forbidden in this state or with these arguments: Error with a message that names the
    /// function, and nothing changes.
    Refuse,
    /// Legal: OK, after which the instance is as `Known` says.
    Accept(Known),
    /// Left to the FMU by what this test models (a variable whose settability it does not
    /// track, a get in the error state of a value the failed model left): OK leading to the
    /// `Known`, or a refusal.
    Either(Known),
}

/// Whether a call computes the model (outputs, derivatives, event indicators, discrete states)
/// and so may fail into the error state: a model driven by extreme states or parameters does.
fn computes(name: &str) -> bool {
    matches!(
        &name[4..],
        "ExitInitializationMode"
            | "NewDiscreteStates"
            | "UpdateDiscreteStates"
            | "GetContinuousStates"
            | "GetDerivatives"
            | "GetContinuousStateDerivatives"
            | "GetEventIndicators"
            | "GetReal"
            | "GetFloat64"
            // The table's set reads the states first.
            | "SetContinuousStates"
    )
}

/// Where a function of the tables leads (the same words in both standards), from `known`.
fn after(name: &str, known: &Known) -> Known {
    let mut next = known.clone();
    match &name[4..] {
        "Reset" | "SetFMUstate" | "SetFMUState" => next = Known::fresh(),
        "EnterInitializationMode" => (next.state, next.x) = (InitializationMode, None),
        "ExitInitializationMode" => (next.state, next.x) = (EventMode, None),
        "EnterEventMode" => next.state = EventMode,
        "NewDiscreteStates" | "UpdateDiscreteStates" => next.x = None,
        "EnterContinuousTimeMode" => next.state = ContinuousTimeMode,
        "Terminate" => next.state = Terminated,
        _ => {}
    }
    next
}

/// One random sequence on one Model Exchange instance.
struct Sequence<'a, I: Me> {
    inst: &'a I,
    table: &'a [Entry<I>],
    vars: &'a Vars,
    cs_blob: &'a [u8],
    rng: Rng,
    known: Known,
    /// FMU states of this instance, with what was known when each was taken.
    states: Vec<(I::State, Known)>,
    /// States of a co-simulation instance, deserialized by this one.
    foreign: Vec<I::State>,
    blobs: Vec<(Vec<u8>, Known)>,
    trace: Vec<String>,
    id: &'a str,
}

impl<I: Me> Sequence<'_, I> {
    fn fail(&self, message: String) -> ! {
        let tail = self.trace.len().saturating_sub(25);
        panic!(
            "{} {}: {message}\nlast calls:\n  {}",
            self.id,
            I::name(F::Reset).get(..4).unwrap_or_default(),
            self.trace[tail..].join("\n  ")
        );
    }

    /// The states the table allows `name` in.
    fn allowed(&self, name: &str) -> &'static [S] {
        self.table
            .iter()
            .find(|e| e.0 == name)
            .map(|e| e.1)
            .unwrap_or_else(|| panic!("{name} is not in the table"))
    }

    fn legal(&self, f: F) -> bool {
        self.allowed(I::name(f)).contains(&self.known.state)
    }

    /// After fmi2Error (fmi3Error) from a call that computes, in a state where the model runs:
    /// whether the instance is now in the error state. A set of no variable is allowed in those
    /// states and not in the error state (the table's row), and changes nothing.
    fn in_error_now(&self, before: S) -> bool {
        let set = self.allowed(I::name(F::SetReal));
        if !set.contains(&before) || set.contains(&Error) || before == Error {
            return false;
        }
        let s = self.inst.set_reals(&[], &[]);
        self.inst.messages();
        s == ERROR
    }

    fn judge(&mut self, name: &str, computing: bool, verdict: Verdict, status: Status) {
        let before = self.known.state;
        self.trace.push(format!("{name} in {before:?} -> {status}"));
        let messages = self.inst.messages();
        if status == FATAL {
            self.fail(format!("{name}: Fatal (a panic?): {messages:?}"));
        }
        if status == ERROR && !messages.iter().any(|(s, _)| *s == ERROR) {
            self.fail(format!("{name}: Error without an error message"));
        }
        let failed = |seq: &mut Self| {
            if computing && seq.in_error_now(before) {
                seq.known.state = Error;
                seq.known.x = None;
            }
        };
        match verdict {
            Verdict::Refuse => {
                if status != ERROR {
                    self.fail(format!("{name}: forbidden here, the FMU answered {status}"));
                }
                let function = name.split('(').next().unwrap_or(name);
                if !messages
                    .iter()
                    .any(|(s, t)| *s == ERROR && t.contains(function))
                {
                    self.fail(format!("{name}: no error message naming it: {messages:?}"));
                }
                failed(self);
            }
            Verdict::Accept(next) => match status {
                OK => self.known = next,
                ERROR if computing && self.in_error_now(before) => {
                    self.known.state = Error;
                    self.known.x = None;
                }
                _ => self.fail(format!(
                    "{name}: a legal call answered {status}: {messages:?}"
                )),
            },
            Verdict::Either(next) => match status {
                OK => self.known = next,
                ERROR => failed(self),
                _ => self.fail(format!("{name}: answered {status}")),
            },
        }
    }

    /// One function of the table, with its valid arguments.
    fn table_call(&mut self, k: usize) {
        let table = self.table;
        let (name, allowed, call) = &table[k];
        let legal = allowed.contains(&self.known.state);
        let next = after(name, &self.known);
        let status = call(self.inst);
        let verdict = match (legal, self.known.state) {
            (false, _) => Verdict::Refuse,
            (true, Error) if computes(name) => Verdict::Either(next),
            (true, _) => Verdict::Accept(next),
        };
        self.judge(name, computes(name), verdict, status);
    }

    fn table_call_of(&mut self, f: F) {
        let name = I::name(f);
        let k = self
            .table
            .iter()
            .position(|e| e.0 == name)
            .unwrap_or_else(|| panic!("{name} is not in the table"));
        self.table_call(k);
    }

    fn one_call(&mut self) {
        // A third of the calls move the instance on, so that every state is visited often.
        if self.rng.chance(1.0 / 3.0) {
            let f = match self.known.state {
                Instantiated => Some(F::EnterInit),
                InitializationMode => Some(F::ExitInit),
                EventMode => Some(*self.rng.pick(&[F::Update, F::EnterContinuousTimeMode])),
                ContinuousTimeMode => Some(
                    *self
                        .rng
                        .pick(&[F::EnterEventMode, F::CompletedIntegratorStep]),
                ),
                Terminated | Error => self.rng.chance(0.3).then_some(F::Reset),
            };
            if let Some(f) = f {
                return self.table_call_of(f);
            }
        }
        match self.rng.below(12) {
            0 | 1 => {
                let k = self.rng.below(self.table.len());
                self.table_call(k)
            }
            2 => self.set_time(),
            3 => self.set_states(),
            4 | 5 => self.get_vector(),
            6 => {
                let null = self.rng.chance(0.2);
                let f = F::CompletedIntegratorStep;
                let v = if self.legal(f) && !null {
                    Verdict::Accept(self.known.clone())
                } else {
                    Verdict::Refuse
                };
                let s = self.inst.completed_integrator_step(null);
                self.judge(I::name(f), false, v, s);
            }
            7 => self.set_reals(),
            8 => self.get_reals(),
            9 => {
                let f = F::GetState;
                let legal = self.legal(f);
                let s = match self.inst.get_state() {
                    Ok(state) => {
                        self.states.push((state, self.known.clone()));
                        OK
                    }
                    Err(s) => s,
                };
                let v = if legal {
                    Verdict::Accept(self.known.clone())
                } else {
                    Verdict::Refuse
                };
                self.judge(I::name(f), false, v, s);
            }
            10 => self.set_or_free_state(),
            _ => self.blob(),
        }
    }

    fn set_time(&mut self) {
        let t = match self.rng.below(6) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => -1e300,
            _ => self.vars.start + 0.1 * self.rng.unit(),
        };
        let f = F::SetTime;
        let v = if self.legal(f) && t.is_finite() {
            Verdict::Accept(self.known.clone())
        } else {
            Verdict::Refuse
        };
        let s = self.inst.set_time(t);
        self.judge(&format!("{}({t})", I::name(f)), false, v, s);
    }

    fn set_states(&mut self) {
        let (nx, _) = self.inst.sizes();
        let n = match self.rng.below(6) {
            0 => nx + 1,
            1 if nx > 0 => nx - 1,
            _ => nx,
        };
        let null = nx > 0 && self.rng.chance(0.1);
        let base = self.known.x.clone().unwrap_or_else(|| vec![0.0; nx]);
        let mut x: Vec<f64> = (0..nx + 1)
            .map(|i| base.get(i).copied().unwrap_or(0.0) * (1.0 + 1e-3 * (self.rng.unit() - 0.5)))
            .collect();
        if nx > 0 && self.rng.chance(0.25) {
            let i = self.rng.below(nx);
            x[i] = *self
                .rng
                .pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300]);
        }
        let f = F::SetStates;
        let legal = self.legal(f) && n == nx && !null && x[..nx].iter().all(|v| v.is_finite());
        let v = if legal {
            Verdict::Accept(Known {
                x: Some(x[..nx].to_vec()),
                ..self.known.clone()
            })
        } else {
            Verdict::Refuse
        };
        let s = self.inst.set_states((!null).then_some(&x[..]), n);
        let name = I::name(f);
        self.judge(name, false, v, s);
    }

    fn get_vector(&mut self) {
        let which = *self.rng.pick(&VECTORS);
        let (nx, nz) = self.inst.sizes();
        let expected = if which == Vector::Indicators { nz } else { nx };
        let n = if self.rng.chance(0.15) {
            expected + 1
        } else {
            expected
        };
        let null = expected > 0 && self.rng.chance(0.1);
        let mut out = vec![f64::NAN; expected + 1];
        let s = self.inst.get(which, (!null).then_some(&mut out[..]), n);
        let f = F::Get(which);
        let name = I::name(f);
        let legal = self.legal(f) && n == expected && !null;
        let state = self.known.state;
        let mut next = self.known.clone();
        if legal && s == OK {
            let got = &out[..n];
            // No NaN or infinity leaves an FMU that computed it with OK (DESIGN.md).
            if matches!(state, InitializationMode | EventMode | ContinuousTimeMode)
                && got.iter().any(|v| !v.is_finite())
            {
                self.fail(format!("{name}: {got:?} with OK"));
            }
            if which == Vector::Nominals && !got.iter().all(|v| *v > 0.0) {
                self.fail(format!("{name}: nominals {got:?} are not positive"));
            }
            if which == Vector::States && state != Error {
                if let Some(x) = &self.known.x
                    && !bitwise_eq(x, got)
                {
                    self.fail(format!("{name}: {got:?}, but {x:?} were set or read"));
                }
                next.x = Some(got.to_vec());
            }
        }
        let v = match (legal, state) {
            (false, _) => Verdict::Refuse,
            (true, Error) => Verdict::Either(next),
            (true, _) => Verdict::Accept(next),
        };
        self.judge(name, which != Vector::Nominals, v, s);
    }

    /// A value reference: mostly of a Real, sometimes of no variable or of another type.
    fn vr(&mut self, of: fn(&Var) -> bool) -> u32 {
        let of_kind: Vec<u32> = self
            .vars
            .reals
            .iter()
            .filter(|v| of(v))
            .map(|v| v.vr)
            .collect();
        match self.rng.below(10) {
            0 => self.vars.unknown + self.rng.below(3) as u32,
            1 => u32::MAX,
            2 => self.vars.not_real.unwrap_or(u32::MAX),
            _ if !of_kind.is_empty() => *self.rng.pick(&of_kind),
            _ => self.vars.unknown,
        }
    }

    fn var(&self, vr: u32) -> Option<&Var> {
        self.vars.reals.iter().find(|v| v.vr == vr)
    }

    fn set_reals(&mut self) {
        let n = self.rng.below(4);
        let vrs: Vec<u32> = (0..n).map(|_| self.vr(|v| v.tracked)).collect();
        let mut values = Vec::with_capacity(n);
        for vr in &vrs {
            let var = self.var(*vr).cloned();
            let start = var.as_ref().map_or(0.0, |v| v.start);
            values.push(match self.rng.below(12) {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => -1e300,
                3 => 1e300,
                4 => var.as_ref().and_then(|v| v.min).map_or(-1.0, |m| m - 1.0),
                5 => var.as_ref().and_then(|v| v.max).map_or(1e6, |m| m + 1.0),
                6 => 0.0,
                _ => start * (0.8 + 0.4 * self.rng.unit()),
            });
        }
        let f = F::SetReal;
        let mut next = self.known.clone();
        let mut valid = true;
        let mut inputs_only = true;
        for (vr, x) in vrs.iter().zip(&values) {
            match self.var(*vr) {
                Some(v)
                    if x.is_finite()
                        && v.min.is_none_or(|m| *x >= m)
                        && v.max.is_none_or(|m| *x <= m) =>
                {
                    inputs_only &= v.input;
                    if v.tracked {
                        next.values.insert(*vr, x.to_bits());
                    }
                }
                _ => valid = false,
            }
        }
        let v = if !self.legal(f) || !valid {
            Verdict::Refuse
        } else if inputs_only {
            Verdict::Accept(next)
        } else {
            // Parameters: settable before initialization, tunable ones in Event Mode, none in
            // Continuous-Time Mode; this test does not model which.
            Verdict::Either(next)
        };
        let s = self.inst.set_reals(&vrs, &values);
        let name = format!("{}({vrs:?}, {values:?})", I::name(f));
        self.judge(&name, false, v, s);
    }

    fn get_reals(&mut self) {
        let n = self.rng.below(4);
        let vrs: Vec<u32> = (0..n).map(|_| self.vr(|_| true)).collect();
        let mut out = vec![f64::NAN; n];
        let s = self.inst.get_reals(&vrs, &mut out);
        let f = F::GetReal;
        let state = self.known.state;
        let legal = self.legal(f) && vrs.iter().all(|vr| self.var(*vr).is_some());
        let name = format!("{}({vrs:?})", I::name(f));
        if legal && s == OK {
            for (vr, got) in vrs.iter().zip(&out) {
                if !got.is_finite() {
                    self.fail(format!("{name}: {vr} reads {got} with OK"));
                }
                if let Some(want) = self.known.values.get(vr)
                    && got.to_bits() != *want
                {
                    self.fail(format!(
                        "{name}: {vr} reads {got}, {} was set",
                        f64::from_bits(*want)
                    ));
                }
            }
        }
        let v = match (legal, state) {
            (false, _) => Verdict::Refuse,
            (true, Error) => Verdict::Either(self.known.clone()),
            (true, _) => Verdict::Accept(self.known.clone()),
        };
        self.judge(&name, true, v, s);
    }

    /// FMI 2.0 and 3.0 give freeing and (de)serializing the row of setting a state.
    fn set_or_free_state(&mut self) {
        let f = F::SetState;
        let legal = self.legal(f);
        match self.rng.below(4) {
            0 if !self.foreign.is_empty() => {
                let k = self.rng.below(self.foreign.len());
                let s = self.inst.set_state(&self.foreign[k]);
                self.judge(I::name(f), false, Verdict::Refuse, s);
            }
            1 if !self.states.is_empty() => {
                let k = self.rng.below(self.states.len());
                let (state, _) = self.states.swap_remove(k);
                let s = self.inst.free_state(state);
                let v = if legal {
                    Verdict::Accept(self.known.clone())
                } else {
                    Verdict::Refuse
                };
                self.judge(I::name(F::FreeState), false, v, s);
            }
            _ if !self.states.is_empty() => {
                let k = self.rng.below(self.states.len());
                let s = self.inst.set_state(&self.states[k].0);
                let v = if legal {
                    Verdict::Accept(self.states[k].1.clone())
                } else {
                    Verdict::Refuse
                };
                self.judge(&format!("{}(#{k})", I::name(f)), false, v, s);
            }
            _ => {}
        }
    }

    fn blob(&mut self) {
        let legal = self.legal(F::SetState);
        let accept = |known: &Known| {
            if legal {
                Verdict::Accept(known.clone())
            } else {
                Verdict::Refuse
            }
        };
        let choice = self.rng.below(4);
        if choice == 0 && !self.states.is_empty() {
            let k = self.rng.below(self.states.len());
            let (s, v) = match self.inst.serialize(&self.states[k].0) {
                Ok(blob) => {
                    self.blobs.push((blob, self.states[k].1.clone()));
                    (OK, accept(&self.known))
                }
                Err(s) => (s, accept(&self.known)),
            };
            return self.judge(I::name(F::Serialize), false, v, s);
        }
        let name = I::name(F::Deserialize);
        if choice == 1 || self.blobs.is_empty() {
            let v = accept(&self.known);
            let s = match self.inst.deserialize(self.cs_blob) {
                Ok(state) => {
                    self.foreign.push(state);
                    OK
                }
                Err(s) => s,
            };
            return self.judge(name, false, v, s);
        }
        let k = self.rng.below(self.blobs.len());
        let (mut blob, known) = self.blobs[k].clone();
        let intact = match choice {
            2 => {
                let i = self.rng.below(blob.len());
                blob[i] ^= 1 << self.rng.below(8);
                false
            }
            _ if self.rng.chance(0.3) => {
                blob.truncate(self.rng.below(blob.len()));
                false
            }
            _ => true,
        };
        let v = if intact {
            accept(&self.known)
        } else {
            Verdict::Refuse
        };
        let s = match self.inst.deserialize(&blob) {
            Ok(state) => {
                self.states.push((state, known));
                OK
            }
            Err(s) => s,
        };
        self.judge(name, false, v, s);
    }
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Random sequences of Model Exchange calls on fresh instances of one FMU (`f`-th of its
/// standard): the number of calls made, and by state.
fn random_sequences<I: Me>(
    id: &str,
    f: usize,
    vars: &Vars,
    cs_blob: &[u8],
    instantiate: impl Fn(&str) -> I,
    visits: &mut BTreeMap<String, usize>,
) -> usize {
    let sequences = env("FMU_CONFORMANCE_SEQUENCES", SEQUENCES);
    let calls = env("FMU_CONFORMANCE_CALLS", 80) as usize;
    let seed = env("FMU_CONFORMANCE_SEED", 20_261_212);
    let table = I::table();
    let mut total = 0;
    for k in 0..sequences {
        let sequence_seed = seed.wrapping_add(k).wrapping_add((f as u64) << 32);
        let inst = instantiate("random");
        let mut seq = Sequence {
            inst: &inst,
            table: &table,
            vars,
            cs_blob,
            rng: Rng::new(sequence_seed),
            known: Known::fresh(),
            states: Vec::new(),
            foreign: Vec::new(),
            blobs: Vec::new(),
            trace: vec![format!(
                "seed {sequence_seed} (FMU_CONFORMANCE_SEED={seed}, sequence {k})"
            )],
            id,
        };
        for _ in 0..calls {
            seq.one_call();
            *visits.entry(format!("{:?}", seq.known.state)).or_default() += 1;
        }
        total += seq.trace.len() - 1;
        let states = std::mem::take(&mut seq.states);
        let foreign = std::mem::take(&mut seq.foreign);
        drop(seq);
        for state in states.into_iter().map(|s| s.0).chain(foreign) {
            assert_eq!(inst.free_state(state), OK);
        }
    }
    total
}

/// Sequences per FMU and standard unless `FMU_CONFORMANCE_SEQUENCES` says otherwise: as many
/// as `random_calls` runs per co-simulation FMU.
const SEQUENCES: u64 = 400;

#[test]
fn fmi2_random_model_exchange_call_sequences_get_legal_answers() {
    let started = std::time::Instant::now();
    let (mut calls, mut visits) = (0, BTreeMap::new());
    for (f, fmu) in exchange_fmus().iter().enumerate() {
        let cs = fmu.initialized("cs");
        let cs_blob = cs.serialize(&cs.get_state().unwrap()).unwrap();
        calls += random_sequences(
            fmu.id(),
            f,
            &vars2(fmu),
            &cs_blob,
            |name| fmu.instantiate_me(name).unwrap(),
            &mut visits,
        );
    }
    eprintln!(
        "FMI 2.0 Model Exchange random sequences: {calls} calls in {:.1} s, by state reached: {visits:?}",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn fmi3_random_model_exchange_call_sequences_get_legal_answers() {
    let started = std::time::Instant::now();
    let (mut calls, mut visits) = (0, BTreeMap::new());
    for (f, fmu) in exchange_fmus3().iter().enumerate() {
        let cs = fmu.instantiate("cs", true).unwrap();
        assert_eq!(cs.enter(fmu.description.default_experiment.0, None), OK3);
        assert_eq!(cs.exit(), OK3);
        let cs_blob = cs.serialize(&cs.get_state().unwrap()).unwrap();
        calls += random_sequences(
            fmu.id(),
            f,
            &vars3(fmu),
            &cs_blob,
            |name| fmu.instantiate_me(name).unwrap(),
            &mut visits,
        );
    }
    eprintln!(
        "FMI 3.0 Model Exchange random sequences: {calls} calls in {:.1} s, by state reached: {visits:?}",
        started.elapsed().as_secs_f64()
    );
}

/// 10 000 cycles of `cycle` per FMU after 500 to warm up, with resident memory flat: the bound
/// of the co-simulation cycles (lifetime.rs, 256 KiB, below the 320 KiB that one leaked
/// allocation per cycle would add).
fn cycles_keep_resident_memory_flat<T>(fmus: &[T], id: fn(&T) -> &str, cycle: fn(&T)) {
    const CYCLES: usize = 10_000;
    const BOUND: u64 = 256 << 10;
    for fmu in fmus {
        for _ in 0..500 {
            cycle(fmu);
        }
        let started = std::time::Instant::now();
        let before = resident_bytes();
        for _ in 0..CYCLES {
            cycle(fmu);
        }
        let growth = resident_bytes().saturating_sub(before);
        eprintln!(
            "{}: Model Exchange RSS +{} KiB over {CYCLES} cycles, {:.0} us/cycle",
            id(fmu),
            growth >> 10,
            started.elapsed().as_secs_f64() * 1e6 / CYCLES as f64
        );
        assert!(
            growth < BOUND,
            "{}: resident memory grew by {growth} bytes",
            id(fmu)
        );
    }
}

/// One cycle's work on an initialized instance in Continuous-Time Mode: ten Euler steps, a state
/// taken and freed, a refused call with its message, terminate.
fn cycle_work<I: Me>(inst: &I, vars: &Vars) {
    euler(inst, vars, vars.start, 10, 1e-5);
    let state = inst.get_state().unwrap();
    assert_eq!(inst.free_state(state), OK);
    assert_eq!(inst.set_time(f64::NAN), ERROR);
    assert!(inst.messages().iter().any(|(s, _)| *s == ERROR));
    assert_eq!(inst.terminate(), OK, "{}", I::name(F::Terminate));
}

#[test]
#[ignore = "resident memory is the whole process's: run alone, with -- --ignored --test-threads=1"]
fn fmi2_ten_thousand_model_exchange_cycles_keep_resident_memory_flat() {
    cycles_keep_resident_memory_flat(&exchange_fmus(), Fmu::id, |fmu| {
        let inst = instance_in(fmu, ContinuousTimeMode).unwrap();
        cycle_work(&inst, &vars2(fmu));
        inst.free();
    });
}

#[test]
#[ignore = "resident memory is the whole process's: run alone, with -- --ignored --test-threads=1"]
fn fmi3_ten_thousand_model_exchange_cycles_keep_resident_memory_flat() {
    cycles_keep_resident_memory_flat(&exchange_fmus3(), Fmu3::id, |fmu| {
        let inst = instance3_in(fmu, ContinuousTimeMode).unwrap();
        cycle_work(&inst, &vars3(fmu));
        inst.free();
    });
}
