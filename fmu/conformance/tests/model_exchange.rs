//! The Model Exchange interface of the packed FMUs that offer it (PamPlant, PamReference), for
//! FMI 2.0 (`target/fmu`) and FMI 3.0 (`target/fmu3`), loaded as a foreign importer loads them:
//! every function in every state of each standard's Model Exchange state machine, allowed or
//! refused as its table says (FMI 2.0 section 3.2.3, FMI 3.0 section 3.2); vectors of the wrong
//! length, null pointers and non-finite values refused with a message and changing nothing;
//! co-simulation functions refused by a Model Exchange instance and the reverse; eight threads
//! integrating their own instances bit for bit like one.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::ptr::{null, null_mut};

use fmu_conformance::fmi3::{ERROR3, Fmu3, Instance3, OK3, packed_fmus3, sys3};
use fmu_conformance::{Causality, ERROR, Fmu, Instance, OK, VarType, packed_fmus, sys};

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

/// Forward Euler over `n` steps of `h` from the start, with an event whenever an indicator
/// changes sign: a crude but deterministic integrator, so that runs can be compared bit for bit.
fn euler_run(fmu: &Fmu, n: usize, h: f64) -> Vec<f64> {
    let inst = instance_in(fmu, ContinuousTimeMode).unwrap();
    let raw = inst.raw();
    let (nx, nz) = (fmu.description.states, fmu.description.event_indicators);
    let (mut x, mut dx, mut z, mut z_old) =
        (vec![0.0; nx], vec![0.0; nx], vec![0.0; nz], vec![0.0; nz]);
    let api = &fmu.api;
    let p_cmd = fmu.description.variable("p_cmd").map(|v| v.vr);
    let start = fmu.description.default_experiment.0;
    let mut trajectory = Vec::with_capacity(n * nx);
    // SAFETY: every buffer holds the length passed; a live instance.
    unsafe {
        assert_eq!((api.get_continuous_states)(raw, x.as_mut_ptr(), nx), OK);
        assert_eq!((api.get_event_indicators)(raw, z_old.as_mut_ptr(), nz), OK);
        for k in 0..n {
            let t = start + k as f64 * h;
            assert_eq!((api.get_derivatives)(raw, dx.as_mut_ptr(), nx), OK);
            for (xi, di) in x.iter_mut().zip(&dx) {
                *xi += h * di;
            }
            assert_eq!((api.set_time)(raw, t + h), OK);
            if let Some(vr) = p_cmd {
                assert_eq!(inst.set_real(vr, 30e3 + 3e5 * (t + h)), OK);
            }
            assert_eq!((api.set_continuous_states)(raw, x.as_ptr(), nx), OK);
            assert_eq!((api.get_event_indicators)(raw, z.as_mut_ptr(), nz), OK);
            if z.iter().zip(&z_old).any(|(a, b)| (*a > 0.0) != (*b > 0.0)) {
                let mut info = event_info();
                assert_eq!((api.enter_event_mode)(raw), OK);
                assert_eq!((api.new_discrete_states)(raw, &mut info), OK);
                assert_eq!((api.enter_continuous_time_mode)(raw), OK);
                assert_eq!((api.get_event_indicators)(raw, z.as_mut_ptr(), nz), OK);
            }
            z_old.clone_from(&z);
            trajectory.extend_from_slice(&x);
        }
    }
    inst.free();
    trajectory
}

#[test]
fn fmi2_eight_threads_integrate_their_own_instances_bit_for_bit_like_one() {
    for fmu in &exchange_fmus() {
        let alone = euler_run(fmu, 2000, 1e-5);
        let runs: Vec<Vec<f64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..8)
                .map(|_| scope.spawn(|| euler_run(fmu, 2000, 1e-5)))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for run in runs {
            assert!(
                run.iter()
                    .zip(&alone)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{}: a thread's run differs from the run alone",
                fmu.id()
            );
        }
    }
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

#[test]
fn fmi2_fmu_states_round_trip_in_model_exchange_and_a_co_simulation_state_is_refused() {
    for fmu in exchange_fmus().iter().filter(|f| f.description.states > 0) {
        let inst = instance_in(fmu, ContinuousTimeMode).unwrap();
        let (raw, nx) = (inst.raw(), fmu.description.states);
        let mut x = vec![0.0; nx];
        // SAFETY: `x` holds `nx` values.
        assert_eq!(
            // SAFETY: the buffer holds the length passed; a live instance.
            unsafe { (fmu.api.get_continuous_states)(raw, x.as_mut_ptr(), nx) },
            OK
        );
        let saved = inst.get_state().unwrap();
        let blob = inst.serialize(&saved).unwrap();
        let moved: Vec<f64> = x.iter().map(|v| v + 1e-3).collect();
        // SAFETY: `moved` holds `nx` values.
        assert_eq!(
            // SAFETY: the buffer holds the length passed; a live instance.
            unsafe { (fmu.api.set_continuous_states)(raw, moved.as_ptr(), nx) },
            OK
        );
        let restored = inst.deserialize(&blob).unwrap();
        assert_eq!(inst.set_state(&restored), OK);
        let mut back = vec![0.0; nx];
        // SAFETY: `back` holds `nx` values; the restored state is in Continuous-Time Mode.
        assert_eq!(
            // SAFETY: the buffer holds the length passed; a live instance.
            unsafe { (fmu.api.get_continuous_states)(raw, back.as_mut_ptr(), nx) },
            OK
        );
        assert!(
            back.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{}: the states after a round trip",
            fmu.id()
        );
        // A state of a co-simulation instance is not one of a Model Exchange instance.
        let cs = fmu.initialized("cs");
        let cs_state = cs.get_state().unwrap();
        let cs_blob = cs.serialize(&cs_state).unwrap();
        let foreign = inst.deserialize(&cs_blob).unwrap();
        assert_eq!(inst.set_state(&foreign), ERROR);
        inst.logged(ERROR, &["fmi2SetFMUstate", "co-simulation"])
            .unwrap();
    }
}
