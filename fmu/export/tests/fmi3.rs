//! The FMI 3.0 state machine and argument checks of the export layer, through the same generic
//! functions the exported fmi3 symbols forward to, on the test model of `common`. Log messages
//! come back through the instance environment, which points to the test's own message list.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};

use common::{Decay, INFO, K, LABEL, MODE, PANIC_INPUT, U, X, X0};
use fmi2_export::__private::{fmi3 as b, sys3 as sys};

const OK: u32 = sys::fmi3Status_fmi3OK;
const ERROR: u32 = sys::fmi3Status_fmi3Error;
const FATAL: u32 = sys::fmi3Status_fmi3Fatal;

type Messages = RefCell<Vec<(u32, String)>>;

unsafe extern "C" fn logger(
    env: *mut c_void,
    status: u32,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: every instance of these tests is made with a pointer to a live `Messages` as its
    // environment, and the message is a NUL-terminated string living across the call.
    let (messages, text) = unsafe { (&*env.cast::<Messages>(), CStr::from_ptr(message)) };
    messages
        .borrow_mut()
        .push((status, text.to_string_lossy().into_owned()));
}

fn token() -> CString {
    let xml = fmi2_export::model_description3(&INFO);
    let start = xml.find("instantiationToken=\"").unwrap() + 20;
    CString::new(&xml[start..start + 38]).unwrap()
}

/// One FMI 3.0 instance of the test model with its messages.
struct Fmu3 {
    c: sys::fmi3Instance,
    messages: Box<Messages>,
}

impl Fmu3 {
    fn try_new(
        token: &CStr,
        event_mode: bool,
        res: *const c_char,
    ) -> (sys::fmi3Instance, Box<Messages>) {
        let messages: Box<Messages> = Box::default();
        let env = (&*messages as *const Messages).cast_mut().cast();
        // SAFETY: name, token and res are null or NUL-terminated and outlive the call; `required` is null with count
        // 0; `env` is the boxed `Messages` returned with the instance, which Fmu3 frees before dropping them.
        let c = unsafe {
            b::instantiate_co_simulation::<Decay>(
                c"decay".as_ptr(),
                token.as_ptr(),
                res,
                0,
                0,
                u8::from(event_mode),
                0,
                null(),
                0,
                env,
                Some(logger),
                null(),
            )
        };
        (c, messages)
    }

    fn new(event_mode: bool) -> Fmu3 {
        let (c, messages) = Fmu3::try_new(&token(), event_mode, c"/tmp/resources/".as_ptr());
        assert!(!c.is_null(), "{:?}", messages.borrow());
        Fmu3 { c, messages }
    }

    fn initialized(event_mode: bool) -> Fmu3 {
        let f = Fmu3::new(event_mode);
        assert_eq!(f.enter(0.0, Some(1.0)), OK);
        assert_eq!(f.exit(), OK);
        if event_mode {
            assert_eq!(f.update(), OK);
            // SAFETY: f.c is the live instance made by Fmu3::new above; no other pointer is passed.
            assert_eq!(unsafe { b::enter_step_mode::<Decay>(f.c) }, OK);
        }
        f
    }

    fn logged(&self, fragment: &str) {
        let messages = std::mem::take(&mut *self.messages.borrow_mut());
        assert!(
            messages.iter().any(|(_, m)| m.contains(fragment)),
            "no message with {fragment:?} in {messages:?}"
        );
    }

    fn enter(&self, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: self.c is the live instance this Fmu3 owns (freed only in Drop); no other pointer is passed.
        unsafe {
            b::enter_initialization_mode::<Decay>(
                self.c,
                0,
                0.0,
                start,
                u8::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }
    fn exit(&self) -> u32 {
        // SAFETY: self.c is the live instance this Fmu3 owns (freed only in Drop); no other pointer is passed.
        unsafe { b::exit_initialization_mode::<Decay>(self.c) }
    }
    fn update(&self) -> u32 {
        let (mut a, mut b_, mut c, mut d, mut e, mut t) = (9u8, 9u8, 9u8, 9u8, 9u8, 1.0);
        // SAFETY: self.c is the live instance this Fmu3 owns; the six out-pointers point to the locals above.
        let s = unsafe {
            b::update_discrete_states::<Decay>(
                self.c, &mut a, &mut b_, &mut c, &mut d, &mut e, &mut t,
            )
        };
        if s == OK {
            assert_eq!(
                (a, b_, c, d, e),
                (0, 0, 0, 0, 0),
                "nothing needs an update, no time event"
            );
        }
        s
    }
    fn step(&self, t: f64, h: f64) -> u32 {
        let (mut event, mut terminate, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        // SAFETY: self.c is the live instance this Fmu3 owns; the four out-pointers point to the locals above.
        let s = unsafe {
            b::do_step::<Decay>(
                self.c,
                t,
                h,
                1,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s == OK {
            assert_eq!((event, terminate, early), (0, 0, 0));
            assert_eq!(last, t + h, "the whole step is always done");
        }
        s
    }
    fn set(&self, vr: u32, x: f64) -> u32 {
        // SAFETY: self.c is the live instance this Fmu3 owns; `vr` and `x` are one element each, as the counts 1 say.
        unsafe { b::set_float64::<Decay>(self.c, &vr, 1, &x, 1) }
    }
    fn get(&self, vr: u32) -> Result<f64, u32> {
        let mut x = f64::NAN;
        // SAFETY: self.c is the live instance this Fmu3 owns; `vr` is one element, `x` a local for the one value.
        match unsafe { b::get_float64::<Decay>(self.c, &vr, 1, &mut x, 1) } {
            OK => Ok(x),
            s => Err(s),
        }
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        // SAFETY: self.c is the live instance this Fmu3 owns, freed here once; `messages` is dropped only after it.
        unsafe { b::free_instance::<Decay>(self.c) }
    }
}

#[test]
fn a_full_run_follows_forward_euler_and_time_is_readable() {
    let f = Fmu3::initialized(false);
    let time_vr = INFO.variables.len() as u32;
    let mut x = 1.0;
    for i in 0..3 {
        let t = f64::from(i) * 0.1;
        assert_eq!(f.get(time_vr), Ok(t));
        assert_eq!(f.set(U, 0.5), OK);
        assert_eq!(f.step(t, 0.1), OK);
        x += 0.1 * (0.5 - 2.0 * x);
        assert_eq!(
            f.get(X),
            Ok(x),
            "FMI 3.0 steps as FMI 2.0 does (common::Decay's Euler step)"
        );
    }
    assert_eq!(f.set(time_vr, 1.0), ERROR);
    f.logged("time is the independent variable");
    // SAFETY: f.c is the live instance of Fmu3::initialized; no other pointer is passed.
    assert_eq!(unsafe { b::terminate::<Decay>(f.c) }, OK);
    assert!(f.get(X).is_ok(), "get is allowed in Terminated");
}

#[test]
fn instantiation_checks_the_token_name_path_and_callback() {
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let (c, m) = Fmu3::try_new(&bad, false, null());
    assert!(c.is_null());
    assert!(
        m.borrow()
            .iter()
            .any(|(s, t)| *s == ERROR && t.contains("does not match")),
        "{:?}",
        m.borrow()
    );
    let (c, m) = Fmu3::try_new(&token(), false, c"relative/path".as_ptr());
    assert!(c.is_null());
    assert!(
        m.borrow()
            .iter()
            .any(|(_, t)| t.contains("not an absolute path"))
    );
    let (c, _) = Fmu3::try_new(&token(), false, null());
    assert!(
        !c.is_null(),
        "a null resourcePath is accepted: this FMU has no resources"
    );
    // SAFETY: c is the live instance just made (asserted non-null), freed once; its message list is already dropped,
    // but fmi3FreeInstance logs nothing, so that dangling environment is never read.
    unsafe { b::free_instance::<Decay>(c) };
    // SAFETY: NUL-terminated literals and a token CString living to the end of the statement; null `required` with
    // count 0; no logger and a null environment: refused before anything else is read.
    let none = unsafe {
        b::instantiate_co_simulation::<Decay>(
            c"a".as_ptr(),
            token().as_ptr(),
            null(),
            0,
            0,
            0,
            0,
            null(),
            0,
            null_mut(),
            None,
            null(),
        )
    };
    assert!(none.is_null(), "no logger, no instance");
    let vrs = [X];
    let messages: Messages = RefCell::default();
    let env = (&messages as *const Messages).cast_mut().cast();
    // SAFETY: NUL-terminated literals and a token CString living to the end of the statement; `vrs` holds the 1
    // element passed; `env` points to the local `messages`, which outlives the call and is what `logger` reads.
    let required = unsafe {
        b::instantiate_co_simulation::<Decay>(
            c"a".as_ptr(),
            token().as_ptr(),
            null(),
            0,
            0,
            0,
            0,
            vrs.as_ptr(),
            1,
            env,
            Some(logger),
            null(),
        )
    };
    assert!(required.is_null());
    assert!(
        messages
            .borrow()
            .iter()
            .any(|(_, t)| t.contains("providesIntermediateUpdate=false"))
    );
    // SAFETY: `env` points to the local `messages`, which outlives the call and is what `logger` reads.
    let me = unsafe {
        b::instantiate_model_exchange::<Decay>(
            c"decay".as_ptr(),
            c"token".as_ptr(),
            null(),
            0,
            0,
            env,
            Some(logger),
        )
    };
    assert!(me.is_null());
    assert!(
        messages
            .borrow()
            .iter()
            .any(|(_, t)| t.contains("co-simulation FMU only"))
    );
}

#[test]
fn the_fmi3_state_machine_refuses_calls_out_of_order() {
    let f = Fmu3::new(false);
    assert_eq!(f.get(X), Err(ERROR));
    f.logged("fmi3GetFloat64: illegal call sequence: not allowed in state Instantiated");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_eq!(f.exit(), ERROR);
    assert_eq!(f.enter(0.0, None), OK);
    assert_eq!(f.enter(0.0, None), ERROR);
    assert_eq!(f.set(X0, 3.0), OK);
    assert_eq!(
        f.get(X),
        Ok(3.0),
        "outputs are valid in Initialization Mode, right after a set"
    );
    // SAFETY: f.c is the live instance of Fmu3::new; no other pointer is passed.
    assert_eq!(unsafe { b::enter_step_mode::<Decay>(f.c) }, ERROR);
    assert_eq!(f.exit(), OK);
    // Step Mode, made without Event Mode.
    // SAFETY: f.c is the live instance of Fmu3::new; no other pointer is passed.
    assert_eq!(unsafe { b::enter_event_mode::<Decay>(f.c) }, ERROR);
    f.logged("eventModeUsed = false");
    assert_eq!(f.update(), ERROR);
    assert_eq!(f.set(K, 1.0), ERROR);
    f.logged("variable k (parameter, fixed) cannot be set in state Step Mode");
    assert_eq!(f.set(U, 0.5), OK);
    assert_eq!(
        f.get(X),
        Err(ERROR),
        "Step Mode: no get after a set before fmi3DoStep"
    );
    f.logged("needs fmi3DoStep in between");
    assert_eq!(f.step(0.0, 0.1), OK);
    assert!(f.get(X).is_ok());
    // SAFETY: f.c is the live instance of Fmu3::new; no other pointer is passed.
    assert_eq!(unsafe { b::terminate::<Decay>(f.c) }, OK);
    assert_eq!(f.step(0.1, 0.1), ERROR);
    assert_eq!(f.set(U, 1.0), ERROR);
    // SAFETY: f.c is the live instance of Fmu3::new (terminated, not freed); no other pointer is passed.
    assert_eq!(unsafe { b::reset::<Decay>(f.c) }, OK);
    assert_eq!(
        f.get(X),
        Err(ERROR),
        "after reset the instance is Instantiated again"
    );
}

#[test]
fn event_mode_gives_outputs_for_inputs_set_at_the_same_point() {
    let f = Fmu3::initialized(true);
    assert_eq!(f.step(0.0, 0.1), OK);
    // SAFETY: f.c is the live instance of Fmu3::initialized; no other pointer is passed.
    assert_eq!(unsafe { b::enter_event_mode::<Decay>(f.c) }, OK);
    assert_eq!(f.step(0.1, 0.1), ERROR, "no step in Event Mode");
    assert_eq!(f.set(U, 2.0), OK);
    assert!(f.get(X).is_ok(), "Event Mode: get after set");
    assert_eq!(f.update(), OK);
    // SAFETY: f.c is the live instance of Fmu3::initialized; no other pointer is passed.
    assert_eq!(unsafe { b::enter_step_mode::<Decay>(f.c) }, OK);
    assert_eq!(f.step(0.1, 0.1), OK);
}

#[test]
fn values_types_and_counts_are_checked_with_the_variable_named() {
    let f = Fmu3::initialized(false);
    let vrs = [U, U];
    assert_eq!(
        // SAFETY: f.c is live; `vrs` holds the 2 value references passed, the value array 2, more than nValues = 1.
        unsafe { b::set_float64::<Decay>(f.c, vrs.as_ptr(), 2, [1.0, 2.0].as_ptr(), 1) },
        ERROR
    );
    f.logged("nValues = 1");
    assert_eq!(
        // SAFETY: f.c is live; the null valueReferences with count 1 is deliberate, refused unread; `&1.0` is one value.
        unsafe { b::set_float64::<Decay>(f.c, null(), 1, &1.0, 1) },
        ERROR
    );
    f.logged("valueReferences is a null pointer");
    for bad in [f64::NAN, f64::INFINITY] {
        assert_eq!(f.set(U, bad), ERROR);
        f.logged("u = ");
    }
    assert_eq!(f.get(99), Err(ERROR));
    f.logged("unknown Float64 value reference 99");
    assert_eq!(f.get(MODE), Err(ERROR));
    f.logged("is Int32 mode, not a Float64 variable");
    let mut s: sys::fmi3String = null();
    assert_eq!(
        // SAFETY: f.c is live; `LABEL` is one value reference and `s` a local out-pointer for the one string.
        unsafe { b::get_string::<Decay>(f.c, &LABEL, 1, &mut s, 1) },
        OK
    );
    // SAFETY: the string was just returned by fmi3GetString and the instance has not been called since.
    assert_eq!(unsafe { CStr::from_ptr(s) }, c"start");
    assert_eq!(
        // SAFETY: f.c is live; `&X` is the one value reference n_vr = 1 says.
        unsafe { b::no_variable_of_type::<Decay>(f.c, "fmi3GetFloat32", b::GET, "Float32", &X, 1) },
        ERROR
    );
    f.logged("value reference 1 is Float64 x, not a Float32 variable");
    assert_eq!(
        // SAFETY: f.c is live; a null valueReferences with count 0 is the empty array, never read.
        unsafe { b::no_variable_of_type::<Decay>(f.c, "fmi3GetInt8", b::GET, "Int8", null(), 0) },
        OK
    );
    assert_eq!(
        // SAFETY: f.c is live; the function name and reason are Rust strings, no raw pointer besides the instance.
        unsafe { b::unsupported::<Decay>(f.c, "fmi3GetClock", "this FMU has no clocks") },
        ERROR
    );
    f.logged("fmi3GetClock: not supported: this FMU has no clocks");
}

#[test]
fn a_refused_get_computes_nothing_so_the_serialized_state_is_unchanged() {
    // As in FMI 2.0 (state_machine.rs), with `time` among the value references: the whole list
    // is checked before x is computed from x0.
    let f = Fmu3::new(false);
    assert_eq!(f.enter(0.0, None), OK);
    assert_eq!(f.set(X0, 3.0), OK);
    let bytes = || {
        let mut s: sys::fmi3FMUState = null_mut();
        let mut size = 0;
        // SAFETY: f.c is live; `s` points to a null local, so a new state is made, serialized
        // into `blob` (`size` writable bytes) and freed.
        unsafe {
            assert_eq!(b::get_fmu_state::<Decay>(f.c, &mut s), OK);
            assert_eq!(b::serialized_fmu_state_size::<Decay>(f.c, s, &mut size), OK);
            let mut blob = vec![0u8; size];
            assert_eq!(
                b::serialize_fmu_state::<Decay>(f.c, s, blob.as_mut_ptr(), size),
                OK
            );
            assert_eq!(b::free_fmu_state::<Decay>(f.c, &mut s), OK);
            blob
        }
    };
    let before = bytes();
    let time_vr = INFO.variables.len() as u32;
    let mut x = [f64::NAN; 3];
    let refused = [X, time_vr, 99];
    // SAFETY: f.c is live; both arrays hold the 3 elements passed.
    let status = unsafe { b::get_float64::<Decay>(f.c, refused.as_ptr(), 3, x.as_mut_ptr(), 3) };
    assert_eq!(status, ERROR);
    f.logged("unknown Float64 value reference 99");
    assert_eq!(
        bytes(),
        before,
        "a refused fmi3GetFloat64 changed the state"
    );
    let answered = [time_vr, X];
    // SAFETY: as above, 2 elements.
    let status = unsafe { b::get_float64::<Decay>(f.c, answered.as_ptr(), 2, x.as_mut_ptr(), 2) };
    assert_eq!((status, x[0], x[1]), (OK, 0.0, 3.0), "time, then x = x0");
    assert_ne!(bytes(), before, "an answered get computes x");
}

#[test]
fn states_round_trip_and_corrupted_ones_are_refused() {
    let f = Fmu3::initialized(false);
    assert_eq!(f.step(0.0, 0.1), OK);
    let mut s: sys::fmi3FMUState = null_mut();
    // SAFETY: f.c is live; `s` points to a null local, so a new state is made.
    assert_eq!(unsafe { b::get_fmu_state::<Decay>(f.c, &mut s) }, OK);
    let mut size = 0;
    assert_eq!(
        // SAFETY: f.c is live; `s` is the state it just returned; `size` points to a local.
        unsafe { b::serialized_fmu_state_size::<Decay>(f.c, s, &mut size) },
        OK
    );
    let mut blob = vec![0u8; size];
    assert_eq!(
        // SAFETY: f.c is live; `s` is its state, not freed; `blob` holds the `size` writable bytes passed.
        unsafe { b::serialize_fmu_state::<Decay>(f.c, s, blob.as_mut_ptr(), size) },
        OK
    );
    let ahead: Vec<f64> = (1..4)
        .map(|i| {
            assert_eq!(f.step(f64::from(i) * 0.1, 0.1), OK);
            f.get(X).unwrap()
        })
        .collect();
    let mut copy: sys::fmi3FMUState = null_mut();
    assert_eq!(
        // SAFETY: f.c is live; `blob` holds the `size` bytes passed; `copy` points to a null local, for a new state.
        unsafe { b::deserialize_fmu_state::<Decay>(f.c, blob.as_ptr(), size, &mut copy) },
        OK
    );
    // SAFETY: f.c is live; `copy` is the state it just deserialized, not freed.
    assert_eq!(unsafe { b::set_fmu_state::<Decay>(f.c, copy) }, OK);
    let again: Vec<f64> = (1..4)
        .map(|i| {
            assert_eq!(f.step(f64::from(i) * 0.1, 0.1), OK);
            f.get(X).unwrap()
        })
        .collect();
    assert_eq!(ahead, again, "a deserialized state replays bit for bit");
    blob[size / 2] ^= 1;
    let mut bad: sys::fmi3FMUState = null_mut();
    assert_eq!(
        // SAFETY: f.c is live; `blob` holds the `size` bytes passed (one bit flipped: refused); `bad` is a null local.
        unsafe { b::deserialize_fmu_state::<Decay>(f.c, blob.as_ptr(), size, &mut bad) },
        ERROR
    );
    f.logged("corrupted");
    for mut state in [s, copy] {
        // SAFETY: f.c is live; `state` is a local copy of `s` or `copy`, each a state of f.c, freed once here.
        assert_eq!(unsafe { b::free_fmu_state::<Decay>(f.c, &mut state) }, OK);
        assert!(state.is_null());
    }
}

#[test]
fn a_panic_is_contained_as_fatal_and_the_instance_refuses_later_calls() {
    let f = Fmu3::initialized(false);
    assert_eq!(f.set(U, PANIC_INPUT), OK);
    assert_eq!(f.step(0.0, 0.1), FATAL);
    f.logged("internal error, instance unusable: test panic");
    // SAFETY: f.c is live (a fatal status marks it unusable but does not free it); the instance must refuse the call.
    assert_eq!(unsafe { b::reset::<Decay>(f.c) }, ERROR);
    assert_eq!(f.get(X), Err(ERROR));
}

#[test]
fn an_fmi2_instance_is_refused_by_the_fmi3_functions() {
    let f2 = common::Fmu::new();
    // SAFETY: f2.0 is a live FMI 2.0 instance, foreign to the FMI 3.0 functions: its own magic word at the same
    // offset makes fmi3Reset refuse it without touching the rest.
    assert_eq!(unsafe { b::reset::<Decay>(f2.0) }, ERROR);
    let f3 = Fmu3::new(false);
    assert_eq!(
        // SAFETY: f3.c is a live FMI 3.0 instance, foreign to the FMI 2.0 functions: its own magic word at the same
        // offset makes fmi2Reset refuse it without touching the rest.
        unsafe { fmi2_export::__private::reset::<Decay>(f3.c) },
        common::ERROR
    );
}
