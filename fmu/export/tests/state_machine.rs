//! The FMI 2.0 state machine and argument checks of the export layer, exercised through the same
//! generic functions the exported symbols forward to, on the test model of `common`.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::ffi::{CStr, c_void};
use std::ptr::{null, null_mut};

use common::*;
use fmi2_export::__private::{self as b, sys};

#[test]
fn a_full_run_follows_forward_euler() {
    let f = Fmu::initialized();
    assert_eq!(f.get(X), Ok(1.0));
    let xs = f.run(0.0, 0.1, 3, 0.5);
    let mut x = 1.0;
    for got in xs {
        x += 0.1 * (0.5 - 2.0 * x);
        assert_eq!(got, x);
    }
    assert_eq!(f.terminate(), OK);
    assert!(f.get(X).is_ok(), "get is allowed after terminate");
}

#[test]
fn instantiate_refuses_bad_arguments() {
    let g = guid();
    let co = sys::fmi2Type_fmi2CoSimulation;
    let res = c"file:///tmp".as_ptr();
    let cases: [(&str, &dyn Fn() -> sys::fmi2Component); 7] = [
        ("does not match", &|| {
            Fmu::try_new(
                c"a".as_ptr(),
                co,
                c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
                res,
            )
        }),
        ("null or empty", &|| {
            Fmu::try_new(null(), co, g.as_ptr(), res)
        }),
        ("null or empty", &|| {
            Fmu::try_new(c"".as_ptr(), co, g.as_ptr(), res)
        }),
        ("co-simulation only", &|| {
            Fmu::try_new(
                c"a".as_ptr(),
                sys::fmi2Type_fmi2ModelExchange,
                g.as_ptr(),
                res,
            )
        }),
        ("fmuResourceLocation is a null pointer", &|| {
            Fmu::try_new(c"a".as_ptr(), co, g.as_ptr(), null())
        }),
        ("not a file: URI", &|| {
            Fmu::try_new(c"a".as_ptr(), co, g.as_ptr(), c"http://x/y".as_ptr())
        }),
        ("fmuGUID is a null pointer", &|| {
            Fmu::try_new(c"a".as_ptr(), co, null(), res)
        }),
    ];
    for (fragment, instantiate) in cases {
        take_messages();
        assert!(instantiate().is_null(), "{fragment}: instance created");
        assert_logged(fragment);
    }
    let no_logger = sys::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
    let c =
        unsafe { b::instantiate::<Decay>(c"a".as_ptr(), co, g.as_ptr(), res, &no_logger, 0, 0) };
    assert!(c.is_null());
    // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
    let c = unsafe { b::instantiate::<Decay>(c"a".as_ptr(), co, g.as_ptr(), res, null(), 0, 0) };
    assert!(c.is_null());
}

#[test]
fn calls_out_of_order_are_refused_and_change_nothing() {
    let f = Fmu::new();
    // Instantiated.
    assert_eq!(f.get(X), Err(ERROR));
    assert_logged("fmi2GetReal: illegal call sequence");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_logged("fmi2DoStep: illegal call sequence");
    assert_eq!(f.exit(), ERROR);
    assert_eq!(f.terminate(), ERROR);
    // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
    assert_eq!(unsafe { b::cancel_step::<Decay>(f.0) }, ERROR);
    // Initialization mode.
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.setup(0.0, None), ERROR);
    assert_eq!(f.enter(), ERROR);
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_eq!(
        f.set(X0, 3.0),
        OK,
        "parameters are settable in initialization mode"
    );
    assert_eq!(
        f.get(X),
        Ok(3.0),
        "outputs are valid in initialization mode"
    );
    assert_eq!(f.exit(), OK);
    // Step complete.
    assert_eq!(f.setup(0.0, None), ERROR);
    assert_eq!(f.enter(), ERROR);
    assert_eq!(f.exit(), ERROR);
    assert_eq!(f.set(K, 1.0), ERROR);
    assert_logged("variable k (parameter, fixed) cannot be set in state step complete");
    assert_eq!(f.set(X, 1.0), ERROR, "outputs are never settable");
    assert_eq!(f.set(GAIN, 2.0), OK, "tunable parameters are settable");
    // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
    assert_eq!(unsafe { b::cancel_step::<Decay>(f.0) }, ERROR);
    assert_eq!(
        f.run(0.0, 0.1, 1, 0.0).len(),
        1,
        "the refused calls left the instance usable"
    );
    // Terminated.
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.step(0.1, 0.1), ERROR);
    assert_eq!(f.set(U, 1.0), ERROR);
    assert_eq!(f.terminate(), ERROR);
    assert_eq!(f.reset(), OK);
    assert_eq!(
        f.get(X),
        Err(ERROR),
        "after reset the instance is instantiated again"
    );
}

#[test]
fn bad_arguments_are_refused_with_the_variable_named() {
    let f = Fmu::initialized();
    let vr = [U];
    // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
    assert_eq!(unsafe { b::set_real::<Decay>(f.0, null(), 1, &1.0) }, ERROR);
    assert_logged("vr is a null pointer");
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::set_real::<Decay>(f.0, vr.as_ptr(), 1, null()) },
        ERROR
    );
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::get_real::<Decay>(f.0, vr.as_ptr(), 1, null_mut()) },
        ERROR
    );
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::set_real::<Decay>(f.0, null(), 0, null()) },
        OK,
        "empty arrays may be null"
    );
    assert_eq!(f.get(99), Err(ERROR));
    assert_logged("unknown Real value reference 99");
    assert_eq!(f.get(MODE), Err(ERROR));
    assert_logged("is Integer mode, not a Real variable");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.set(U, bad), ERROR);
        assert_logged("u = ");
    }
    // A call with one bad value among good ones stores none of them.
    let vrs = [U, GAIN];
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_real::<Decay>(f.0, vrs.as_ptr(), 2, [5.0, f64::NAN].as_ptr()) },
        ERROR
    );
    assert_eq!(f.get(U), Ok(0.0));
    assert_eq!(f.run(0.0, 0.1, 1, 0.0).len(), 1);

    let g = Fmu::new();
    assert_eq!(g.set(K, -1.0), ERROR);
    assert_logged("k = -1 is below its minimum 0");
    assert_eq!(g.set_int(MODE, 2), ERROR);
    assert_logged("mode = 2 is above its maximum 1");
    assert_eq!(g.set_int(MODE, 1), OK);
    let label = c"renamed";
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_string::<Decay>(g.0, &LABEL, 1, &label.as_ptr()) },
        OK
    );
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::set_string::<Decay>(g.0, &LABEL, 1, &null()) },
        ERROR
    );
    assert_eq!(g.enter(), OK);
    let mut s: sys::fmi2String = null();
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::get_string::<Decay>(g.0, &LABEL, 1, &mut s) },
        OK
    );
    // SAFETY: the string was just returned by fmi2GetString and the instance has not been called since.
    assert_eq!(unsafe { CStr::from_ptr(s) }, label);
    let mut flag = 7;
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::get_boolean::<Decay>(g.0, &FLAG, 1, &mut flag) },
        OK
    );
    assert_eq!(flag, 0);
}

#[test]
fn steps_must_continue_in_time_and_stay_before_the_stop_time() {
    let f = Fmu::initialized();
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(f.step(0.0, h), ERROR);
        assert_logged("communicationStepSize");
    }
    assert_eq!(f.step(0.5, 0.1), ERROR);
    assert_logged("does not continue the last step");
    assert_eq!(f.step(0.0, 1.5), ERROR);
    assert_logged("passes the stop time");
    // A master computing t = n h and one accumulating t += h differ by rounding only.
    let mut t = 0.0;
    for n in 0..10 {
        assert_eq!(f.step(t, 0.1), OK);
        t += 0.1;
        assert!((t - f64::from(n + 1) * 0.1).abs() < 1e-15);
    }
    let mut time = 0.0;
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe {
            b::get_real_status::<Decay>(f.0, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut time)
        },
        OK
    );
    assert!((time - 1.0).abs() < 1e-12);
    let mut status = 0;
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::get_status::<Decay>(f.0, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status) },
        DISCARD
    );
}

#[test]
fn a_model_failure_moves_to_the_error_state_and_reset_recovers() {
    let f = Fmu::new();
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set(X0, 1000.0), OK);
    assert_eq!(f.exit(), ERROR);
    assert_logged("parameter x0 = 1000: too large for this test");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_logged("not allowed in state error");
    assert!(
        f.get(X0).is_ok(),
        "values may be inspected in the error state"
    );
    assert_eq!(f.reset(), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
}

#[test]
fn a_real_that_turns_non_finite_fails_the_call_and_never_reaches_the_master() {
    // x += h (gain u - k x): u = f64::MAX and the tunable gain = 2 overflow gain u to +inf in the
    // first step. The get after it must fail, not answer x = inf with fmi2OK.
    let f = Fmu::initialized();
    assert_eq!(f.set(U, f64::MAX), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert!(f.get(X).is_ok_and(f64::is_finite), "gain 1: x stays finite");
    assert_eq!(f.set(GAIN, 2.0), OK);
    assert_eq!(f.step(0.1, 0.1), OK);
    assert_eq!(f.get(X), Err(ERROR));
    assert_logged("x = inf is not finite");
    assert_eq!(
        f.step(0.2, 0.1),
        ERROR,
        "the instance is in the error state"
    );
    // There the values stay readable for debugging, except the one that is not a number.
    assert_eq!(f.get(GAIN), Ok(2.0));
    assert_eq!(f.get(X), Err(ERROR));
    assert_logged("x = inf is not finite: the model failed");
    assert_eq!(f.reset(), OK);
}

#[test]
fn a_panic_is_contained_and_the_instance_refuses_later_calls() {
    let f = Fmu::initialized();
    assert_eq!(f.set(U, PANIC_INPUT), OK);
    assert_eq!(f.step(0.0, 0.1), FATAL);
    assert_logged("fmi2DoStep: internal error, instance unusable: test panic");
    assert_eq!(f.get(X), Err(ERROR));
    assert_eq!(f.reset(), ERROR);
    assert_eq!(f.step(0.0, 0.1), ERROR);
}

/// The serialized bytes of the instance as it is now.
fn state_bytes(f: &Fmu) -> Vec<u8> {
    let s = f.get_state();
    let blob = f.serialize(s);
    f.free_state(s);
    blob
}

#[test]
fn a_refused_get_computes_nothing_so_the_serialized_state_is_unchanged() {
    // In Initialization Mode, x follows x0 when the outputs are next computed, which a get does
    // first. A get the layer refuses must refuse before that: a refused call changes nothing,
    // down to the bytes of the serialized state.
    let f = Fmu::new();
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set(X0, 3.0), OK);
    let before = state_bytes(&f);
    let mut x = [0.0; 2];
    for (vrs, refusal) in [
        ([X, 99], "unknown Real value reference 99"),
        (
            [X, MODE],
            "value reference 4 is Integer mode, not a Real variable",
        ),
    ] {
        // SAFETY: a live fixture instance; both arrays hold the 2 elements passed.
        let status = unsafe { b::get_real::<Decay>(f.0, vrs.as_ptr(), 2, x.as_mut_ptr()) };
        assert_eq!(status, ERROR, "{vrs:?}");
        assert_logged(refusal);
        assert_eq!(
            state_bytes(&f),
            before,
            "fmi2GetReal {vrs:?} refused, yet changed the state"
        );
    }
    let mut n = [0; 2];
    // SAFETY: as above.
    let status = unsafe { b::get_integer::<Decay>(f.0, [MODE, X].as_ptr(), 2, n.as_mut_ptr()) };
    assert_eq!(status, ERROR);
    assert_logged("value reference 1 is Real x, not an Integer variable");
    assert_eq!(
        state_bytes(&f),
        before,
        "fmi2GetInteger refused, yet changed the state"
    );
    // The check above can fail: a get that is answered computes x, and the bytes change.
    assert_eq!(f.get(X), Ok(3.0));
    assert_ne!(state_bytes(&f), before);
}

#[test]
fn a_restored_state_holding_a_value_that_is_not_finite_fails_the_get_and_the_instance() {
    // A state from foreign bytes may hold a value a set would refuse: here the input u = NaN, in a
    // frame whose checksum is made right. Restoring it is accepted; a get that meets
    // the value does not hand it out, and the instance does not go on from it.
    let f = Fmu::initialized();
    let u = 0.375_244_140_625;
    assert_eq!(f.set(U, u), OK);
    let mut blob = state_bytes(&f);
    let at = blob
        .windows(8)
        .position(|w| w == u.to_le_bytes())
        .expect("u in the serialized state");
    blob[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    fmi2_export::__private::reseal(&mut blob);
    let restored = f
        .deserialize(&blob)
        .expect("a well-framed state deserializes");
    assert_eq!(f.set_state(restored), OK);
    assert_eq!(f.get(U), Err(ERROR));
    assert_logged("u = NaN is not finite: the instance cannot go on from it");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_logged("not allowed in state error");
    assert_eq!(f.reset(), OK);
}

#[test]
fn fmu_states_reproduce_a_trajectory_bit_for_bit() {
    let f = Fmu::initialized();
    f.run(0.0, 0.01, 5, 0.3);
    let state = f.get_state();
    let first = f.run(0.05, 0.01, 20, 0.7);
    assert_eq!(f.set_state(state), OK);
    assert_eq!(f.run(0.05, 0.01, 20, 0.7), first);

    let blob = f.serialize(state);
    f.free_state(state);
    let restored = f.deserialize(&blob).unwrap();
    assert_eq!(f.set_state(restored), OK);
    assert_eq!(f.run(0.05, 0.01, 20, 0.7), first);
    assert_eq!(
        f.serialize(restored),
        blob,
        "serialization is deterministic"
    );

    // Into another instance, after a reset: the state carries the phase and the time too.
    let g = Fmu::new();
    let s = g.deserialize(&blob).unwrap();
    assert_eq!(g.set_state(s), OK);
    assert_eq!(g.run(0.05, 0.01, 20, 0.7), first);
    g.free_state(s);

    for n in [0, 10, blob.len() - 1] {
        assert_eq!(f.deserialize(&blob[..n]), Err(ERROR));
        assert_logged("truncated");
    }
    let mut corrupt = blob.clone();
    corrupt[40] ^= 0x10;
    assert_eq!(f.deserialize(&corrupt), Err(ERROR));
    assert_logged("corrupted");
    let mut size = 0usize;
    let mut small = vec![0u8; 4];
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::serialize_fmu_state::<Decay>(f.0, restored, small.as_mut_ptr().cast(), 4) },
        ERROR
    );
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::serialized_fmu_state_size::<Decay>(f.0, null_mut(), &mut size) },
        ERROR
    );
    assert_eq!(f.set_state(null_mut()), ERROR);
    let mut foreign = [0u64; 16];
    assert_eq!(f.set_state(foreign.as_mut_ptr().cast::<c_void>()), ERROR);
    assert_logged("not made by this FMU");
    f.free_state(restored);
}

#[test]
fn reset_then_the_same_run_gives_the_same_result() {
    let f = Fmu::initialized();
    let first = f.run(0.0, 0.01, 50, 0.4);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.setup(0.0, Some(1.0)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.run(0.0, 0.01, 50, 0.4), first);
}

#[test]
fn debug_logging_filters_information_but_never_errors() {
    let f = Fmu::new();
    take_messages();
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert!(take_messages().is_empty(), "information is off by default");
    assert_eq!(f.reset(), OK);
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_debug_logging::<Decay>(f.0, 1, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    // The percent sign reaches the importer literally, not as a conversion.
    assert_logged("initialized: 100% ready");
    let bad = [c"logNothing".as_ptr()];
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_debug_logging::<Decay>(f.0, 1, 1, bad.as_ptr()) },
        ERROR
    );
    assert_logged("unknown log category 'logNothing'");
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::set_debug_logging::<Decay>(f.0, 0, 0, null()) },
        OK
    );
    assert_eq!(f.get(99), Err(ERROR));
    assert_logged("unknown Real value reference 99");
}

#[test]
fn null_and_freed_instances_are_refused() {
    assert_eq!(
        // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
        unsafe { b::do_step::<Decay>(null_mut(), 0.0, 0.1, 0) },
        ERROR
    );
    // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
    assert_eq!(unsafe { b::reset::<Decay>(null_mut()) }, ERROR);
    // SAFETY: the component is null or a live fixture instance; the null arrays are deliberate and must be refused.
    unsafe { b::free_instance::<Decay>(null_mut()) };
}

#[test]
fn instances_in_threads_are_independent() {
    let runs: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|i| {
                s.spawn(move || {
                    let f = Fmu::initialized();
                    f.run(0.0, 0.001, 500, f64::from(i))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, run) in runs.iter().enumerate() {
        assert_eq!(*run, Fmu::initialized().run(0.0, 0.001, 500, i as f64));
    }
    assert_ne!(runs[0], runs[1]);
}
