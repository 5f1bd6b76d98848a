//! The FMU side through FMI 3.0: the same FMU crate as in [`crate::fmu`] (every FMU binary exports
//! both APIs), its `fmi3*` functions found with `dlsym` in the running program, driven by a call
//! sequence decoded from the fuzzer's bytes on a co-simulation instance, with or without Event
//! Mode.
//!
//! Invariants checked after every call, as for FMI 2.0:
//! - the status is one of fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, and never fmi3Fatal;
//! - every fmi3Error comes with an error message through the logger;
//! - a call answered with fmi3Error or fmi3Discard changes nothing, unless it moved the instance
//!   to the error state (a failure of the model): the instance's serialized state before and
//!   after the call are compared;
//! - a Float64 read back while the instance only ever held values the FMU accepted is finite, a
//!   Boolean is true or false, and a String is a NUL-terminated string;
//! - `fmi3SerializedFMUStateSize` is the number of bytes `fmi3SerializeFMUState` needs, and a blob
//!   `fmi3DeserializeFMUState` accepts serializes to bytes that deserialize and serialize to
//!   themselves.

use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

use fmi2_export::Model;
use fmu_conformance::fmi3::{Api3, Capture3, Description3, ERROR3, FATAL3, OK3, log_message, sys3};

use crate::Bytes;
use crate::fmu::{ERROR_PHASE, MAX_CALLS, MAX_STATES, TIME_AT, fuzzed_state, phase_of};

const WARNING3: sys3::fmi3Status = sys3::fmi3Status_fmi3Warning;
const DISCARD3: sys3::fmi3Status = sys3::fmi3Status_fmi3Discard;

/// One FMU, linked into this binary, seen through its FMI 3.0 functions.
pub struct Harness3 {
    api: Api3,
    description: Description3,
    token: CString,
    resources: CString,
    _library: libloading::Library,
    _dir: tempfile::TempDir,
}

impl Harness3 {
    /// The harness of the FMU crate whose model is `M`, which the binary links.
    pub fn new<M: Model>() -> Self {
        let xml = fmi2_export::model_description3(M::INFO);
        let description = Description3::parse(&xml).expect("the layer's own FMI 3.0 model description parses");
        let library: libloading::Library = libloading::os::unix::Library::this().into();
        // SAFETY: this binary links exactly one FMU crate, whose `export_fmu!` defines the fmi3
        // symbols with the standard's signatures (exported with -rdynamic by build.rs).
        let api = unsafe { Api3::load(&library) }.expect("the fmi3 symbols of the linked FMU");
        let dir = tempfile::tempdir().expect("a temporary resources folder");
        let resources = CString::new(format!("{}/", dir.path().display())).expect("no NUL in a temp path");
        let token = CString::new(description.token.clone()).expect("no NUL in a token");
        Harness3 { api, description, token, resources, _library: library, _dir: dir }
    }

    /// Runs one call sequence decoded from `data` on this thread's co-simulation instance of the
    /// Event Mode choice it names, reset first (see [`crate::fmu::Harness`]).
    pub fn run(&self, data: &[u8]) {
        let mut b = Bytes::new(data);
        let (logging, event_mode_used) = (b.bool(), b.bool());
        LIVE3.with_borrow_mut(|live| {
            let Some(live) = self.ready(&mut live[usize::from(event_mode_used)], logging, event_mode_used) else {
                return;
            };
            let mut run = Run3 {
                h: self,
                c: live.c,
                capture: &live.capture,
                states: Vec::new(),
                freed: Vec::new(),
                trusted: true,
                untrusted: Vec::new(),
                now: None,
            };
            for _ in 0..MAX_CALLS {
                if b.is_empty() {
                    break;
                }
                run.one(&mut b);
            }
            for mut s in run.states {
                // SAFETY: a state of this live instance, not yet freed.
                unsafe { (self.api.free_fmu_state)(live.c, &mut s) };
            }
            live.capture.take();
        });
    }

    /// This thread's instance of the Event Mode choice `event_mode_used`, as after
    /// `fmi3InstantiateCoSimulation` with `logging`: the last one after fmi3Reset, else a new
    /// one; none when the FMU refuses the choice (only an FMU without Event Mode may, and says
    /// so).
    fn ready<'l>(&self, live: &'l mut Option<Live3>, logging: bool, event_mode_used: bool) -> Option<&'l Live3> {
        if let Some(l) = live.take() {
            // SAFETY: `l.c` is live; no categories are passed.
            let reset =
                unsafe { (self.api.reset)(l.c) == OK3 && (self.api.set_debug_logging)(l.c, logging, 0, null()) == OK3 };
            if reset {
                l.capture.take();
                return Some(live.insert(l));
            }
            // SAFETY: `l.c` is live; freeing it also frees the states it still holds.
            unsafe { (self.api.free_instance)(l.c) };
        }
        let capture = Box::new(Capture3::default());
        // SAFETY: valid NUL-terminated strings; `capture` is kept with the instance in `Live3` for
        // as long as it lives; no intermediate variables are asked for.
        let c = unsafe {
            (self.api.instantiate_co_simulation)(
                c"fuzz".as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                false,
                logging,
                event_mode_used,
                false,
                null(),
                0,
                capture.environment(),
                Some(log_message),
                None,
            )
        };
        if c.is_null() {
            assert!(event_mode_used && !capture.take().is_empty(), "fmi3InstantiateCoSimulation with valid arguments failed");
            return None;
        }
        Some(live.insert(Live3 { c, capture }))
    }
}

/// An instance and what its logger's environment points to.
struct Live3 {
    c: sys3::fmi3Instance,
    capture: Box<Capture3>,
}

thread_local! {
    /// The instances the sequences of this thread run on, without and with Event Mode.
    static LIVE3: std::cell::RefCell<[Option<Live3>; 2]> = const { std::cell::RefCell::new([None, None]) };
}

/// The state of one sequence.
struct Run3<'h> {
    h: &'h Harness3,
    c: sys3::fmi3Instance,
    capture: &'h Capture3,
    /// States handed out by this instance and not freed.
    states: Vec<sys3::fmi3FMUState>,
    /// States of this instance already freed: dangling pointers a buggy master might pass back.
    freed: Vec<sys3::fmi3FMUState>,
    /// False once a state deserialized from fuzzed bytes was restored (see [`crate::fmu`]).
    trusted: bool,
    /// States that may hold such values (see [`crate::fmu`]).
    untrusted: Vec<sys3::fmi3FMUState>,
    /// The fingerprint after the last call, when it was refused (see [`crate::fmu`]).
    now: Option<Option<Vec<u8>>>,
}

impl Run3<'_> {
    /// The serialized state of the instance as it is, or `None` where the FMU gives no state
    /// (see [`crate::fmu`]: taking it computes nothing).
    fn fingerprint(&self) -> Option<Vec<u8>> {
        let a = &self.h.api;
        let mut s: sys3::fmi3FMUState = null_mut();
        // SAFETY: `c` is live; `s` is a writable slot.
        unsafe {
            if (a.get_fmu_state)(self.c, &mut s) != OK3 {
                self.capture.take();
                return None;
            }
        }
        let blob = self.serialize(s);
        // SAFETY: `s` is a state of this instance.
        unsafe { (a.free_fmu_state)(self.c, &mut s) };
        self.capture.take();
        blob
    }

    fn serialize(&self, s: sys3::fmi3FMUState) -> Option<Vec<u8>> {
        let a = &self.h.api;
        let mut size = 0usize;
        // SAFETY: `s` is a state of this instance; `size` is writable; the buffer has `size` bytes.
        unsafe {
            if (a.serialized_fmu_state_size)(self.c, s, &mut size) != OK3 {
                return None;
            }
            let mut blob = vec![0u8; size];
            let status = (a.serialize_fmu_state)(self.c, s, blob.as_mut_ptr(), size);
            assert_eq!(status, OK3, "fmi3SerializeFMUState into the size fmi3SerializedFMUStateSize gave");
            Some(blob)
        }
    }

    /// A value reference: mostly one of the table's (of the wanted type or not), sometimes any.
    fn vr(&self, b: &mut Bytes, ty: &str) -> u32 {
        let vars = &self.h.description.variables;
        match b.u8() {
            0..=159 => {
                let of_type: Vec<u32> = vars.iter().filter(|v| v.ty == ty).map(|v| v.vr).collect();
                if of_type.is_empty() { 0 } else { of_type[usize::from(b.u8()) % of_type.len()] }
            }
            160..=223 => vars[usize::from(b.u8()) % vars.len()].vr,
            _ => b.u32(),
        }
    }

    fn vrs(&self, b: &mut Bytes, ty: &str) -> Vec<u32> {
        let n = usize::from(b.u8() % 6);
        (0..n).map(|_| self.vr(b, ty)).collect()
    }

    fn state_ptr(&self, b: &mut Bytes) -> sys3::fmi3FMUState {
        let k = usize::from(b.u8());
        match k % 4 {
            0 if !self.freed.is_empty() => self.freed[k / 4 % self.freed.len()],
            1 => null_mut(),
            _ if !self.states.is_empty() => self.states[k / 4 % self.states.len()],
            _ => null_mut(),
        }
    }

    /// One call decoded from `b`, then the invariants.
    fn one(&mut self, b: &mut Bytes) {
        let before = self.now.take().unwrap_or_else(|| self.fingerprint());
        let (name, status) = self.call(b);
        let messages = self.capture.take();
        assert!(
            [OK3, WARNING3, DISCARD3, ERROR3].contains(&status),
            "{name} returned {status}: {messages:?}"
        );
        if status == ERROR3 {
            assert!(messages.iter().any(|m| m.0 == ERROR3), "{name} returned fmi3Error without a message");
        }
        if status == ERROR3 || status == DISCARD3 {
            let after = self.fingerprint();
            // FMI 3.0 gives no FMU state in the error state (fmi3GetFMUState is refused there,
            // naming the state), so there the refusal's message tells.
            let failed = after.as_deref().and_then(phase_of) == Some(ERROR_PHASE)
                || (after.is_none() && self.in_error_state());
            assert!(
                after == before || failed,
                "{name} returned {status} but changed the instance: {messages:?}"
            );
            self.now = Some(after);
        }
        assert!(!messages.iter().any(|m| m.0 == FATAL3), "{name}: {messages:?}");
    }

    fn call(&mut self, b: &mut Bytes) -> (&'static str, sys3::fmi3Status) {
        let a = &self.h.api;
        let c = self.c;
        let op = b.u8() % 24;
        // SAFETY (every call below): `c` is a live instance of this FMU; every array has the
        // length passed with it; out-pointers are writable; states are null, of this instance, or
        // freed ones of this instance (which the FMI contract forbids but the layer must refuse).
        unsafe {
            match op {
                0 => {
                    let (tol_def, tol, start, stop_def, stop) = (b.bool(), b.f64(), b.f64(), b.bool(), b.f64());
                    ("fmi3EnterInitializationMode", (a.enter_initialization_mode)(c, tol_def, tol, start, stop_def, stop))
                }
                1 => ("fmi3ExitInitializationMode", (a.exit_initialization_mode)(c)),
                2 => match b.u8() % 3 {
                    0 => ("fmi3EnterEventMode", (a.enter_event_mode)(c)),
                    1 => ("fmi3EnterStepMode", (a.enter_step_mode)(c)),
                    _ => {
                        let mut flags = [false; 5];
                        let mut next = 0.0;
                        let [f0, f1, f2, f3, f4] = &mut flags;
                        ("fmi3UpdateDiscreteStates", (a.update_discrete_states)(c, f0, f1, f2, f3, f4, &mut next))
                    }
                },
                3 => ("fmi3Terminate", (a.terminate)(c)),
                4 => {
                    let status = (a.reset)(c);
                    if status == OK3 {
                        self.trusted = true;
                    }
                    ("fmi3Reset", status)
                }
                5 => {
                    let vrs = self.vrs(b, "Float64");
                    let values: Vec<f64> = vrs.iter().map(|_| b.f64()).collect();
                    ("fmi3SetFloat64", (a.set_float64)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()))
                }
                6 => {
                    let vrs = self.vrs(b, "Int32");
                    let values: Vec<i32> = vrs.iter().map(|_| b.u32() as i32).collect();
                    ("fmi3SetInt32", (a.set_int32)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()))
                }
                7 => {
                    let vrs = self.vrs(b, "Boolean");
                    let values: Vec<bool> = vrs.iter().map(|_| b.bool()).collect();
                    ("fmi3SetBoolean", (a.set_boolean)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()))
                }
                8 => {
                    let vrs = self.vrs(b, "String");
                    let strings: Vec<CString> = vrs
                        .iter()
                        .map(|_| {
                            let n = usize::from(b.u8() % 16);
                            CString::new(b.take(n).iter().map(|&x| x.max(1)).collect::<Vec<u8>>()).expect("no NUL")
                        })
                        .collect();
                    let mut ptrs: Vec<*const c_char> = strings.iter().map(|s| s.as_ptr()).collect();
                    if b.u8() == 255 && !ptrs.is_empty() {
                        ptrs[0] = null();
                    }
                    ("fmi3SetString", (a.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len()))
                }
                9 => {
                    let vrs = self.vrs(b, "Float64");
                    let mut out = vec![0.0; vrs.len()];
                    let status = (a.get_float64)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                    if status == OK3 && self.trusted {
                        assert!(out.iter().all(|x| x.is_finite()), "fmi3GetFloat64 {vrs:?} gave {out:?}");
                    }
                    ("fmi3GetFloat64", status)
                }
                10 => {
                    let vrs = self.vrs(b, "Int32");
                    let mut out = vec![0; vrs.len()];
                    ("fmi3GetInt32", (a.get_int32)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()))
                }
                11 => {
                    let vrs = self.vrs(b, "Boolean");
                    // Read as bytes: a bool that is neither 0 nor 1 would be undefined in Rust.
                    let mut out = vec![0u8; vrs.len()];
                    let status = (a.get_boolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr().cast(), out.len());
                    if status == OK3 {
                        assert!(out.iter().all(|&x| x <= 1), "fmi3GetBoolean gave {out:?}");
                    }
                    ("fmi3GetBoolean", status)
                }
                12 => {
                    let vrs = self.vrs(b, "String");
                    let mut out = vec![null::<c_char>(); vrs.len()];
                    let status = (a.get_string)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                    if status == OK3 {
                        for p in &out {
                            assert!(!p.is_null(), "fmi3GetString gave a null pointer");
                            let _ = CStr::from_ptr(*p).to_bytes().len();
                        }
                    }
                    ("fmi3GetString", status)
                }
                13 => {
                    // Mostly a step that continues from the last one (its end is the last
                    // successful time a refused step reports), sometimes any.
                    let t = match b.u8() {
                        0..=199 => self.time(),
                        _ => b.f64(),
                    };
                    let h = b.f64();
                    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
                    let status = (a.do_step)(c, t, h, b.bool(), &mut event, &mut terminate, &mut early, &mut last);
                    if status == OK3 {
                        assert!(!early, "fmi3DoStep returned early though early return was not allowed");
                    }
                    ("fmi3DoStep", status)
                }
                14 => {
                    let mut slot = if b.bool() { self.state_ptr(b) } else { null_mut() };
                    let was_null = slot.is_null();
                    let status = (a.get_fmu_state)(c, &mut slot);
                    if status == OK3 && was_null {
                        if self.states.len() < MAX_STATES {
                            self.states.push(slot);
                        } else {
                            (a.free_fmu_state)(c, &mut slot);
                        }
                    }
                    if status == OK3 {
                        crate::mark(&mut self.untrusted, slot, self.trusted);
                    }
                    ("fmi3GetFMUState", status)
                }
                15 => {
                    let s = self.state_ptr(b);
                    let status = (a.set_fmu_state)(c, s);
                    if status == OK3 {
                        self.trusted = !self.untrusted.contains(&s);
                    }
                    ("fmi3SetFMUState", status)
                }
                16 => {
                    let mut s = self.state_ptr(b);
                    let orig = s;
                    let status = (a.free_fmu_state)(c, &mut s);
                    if status == OK3 && !orig.is_null() {
                        assert!(s.is_null(), "fmi3FreeFMUState left the pointer set");
                        self.states.retain(|p| *p != orig);
                        crate::mark(&mut self.untrusted, orig, true);
                        if self.freed.len() < MAX_STATES {
                            self.freed.push(orig);
                        }
                    }
                    ("fmi3FreeFMUState", status)
                }
                17 => {
                    let s = self.state_ptr(b);
                    let mut size = 0usize;
                    let status = (a.serialized_fmu_state_size)(c, s, &mut size);
                    if status == OK3 {
                        let blob = self.serialize(s).expect("a state with a size serializes");
                        assert_eq!(blob.len(), size);
                    }
                    ("fmi3SerializedFMUStateSize", status)
                }
                18 => {
                    let s = self.state_ptr(b);
                    let size = usize::from(b.u8()) * 4;
                    let mut buf = vec![0u8; size];
                    ("fmi3SerializeFMUState", (a.serialize_fmu_state)(c, s, buf.as_mut_ptr(), size))
                }
                19 => self.deserialize(b),
                20 => {
                    let names: [&CStr; 6] =
                        [c"logEvents", c"logStatusWarning", c"logStatusError", c"logAll", c"noSuchCategory", c""];
                    let n = usize::from(b.u8() % 4);
                    let cats: Vec<*const c_char> = (0..n).map(|_| names[usize::from(b.u8() % 6)].as_ptr()).collect();
                    let ptr = if cats.is_empty() { null() } else { cats.as_ptr() };
                    ("fmi3SetDebugLogging", (a.set_debug_logging)(c, b.bool(), cats.len(), ptr))
                }
                21 => self.other_type(b),
                22 => self.not_for_this_interface(b),
                _ => {
                    // Null arrays with a non-zero length, and lengths no array can have: refused.
                    let n = if b.bool() { 1 + usize::from(b.u8()) } else { usize::MAX };
                    match b.u8() % 3 {
                        0 => ("fmi3GetFloat64", (a.get_float64)(c, null(), n, null_mut(), n)),
                        1 => ("fmi3SetFloat64", (a.set_float64)(c, null(), n, null(), n)),
                        _ => ("fmi3SetString", (a.set_string)(c, null(), n, null(), n)),
                    }
                }
            }
        }
    }

    /// Whether the instance is in the error state, as the refusal of fmi3GetFMUState says.
    fn in_error_state(&self) -> bool {
        let mut s: sys3::fmi3FMUState = null_mut();
        // SAFETY: `c` is live; `s` is a writable slot.
        let status = unsafe { (self.h.api.get_fmu_state)(self.c, &mut s) };
        let log = self.capture.take();
        if status == OK3 {
            // SAFETY: `s` is a state of this instance.
            unsafe { (self.h.api.free_fmu_state)(self.c, &mut s) };
            return false;
        }
        log.iter().any(|m| m.2.contains("not allowed in state error"))
    }

    /// The instance's time (the end of the last step), from its own serialized state; 0 where
    /// there is none.
    fn time(&self) -> f64 {
        self.fingerprint()
            .and_then(|blob| blob.get(TIME_AT..TIME_AT + 8).map(|t| f64::from_le_bytes(t.try_into().expect("8 bytes"))))
            .unwrap_or(0.0)
    }

    /// A get or set of a type this FMU has no variable of (or of any type, with a value
    /// reference of another): refused, changing nothing.
    fn other_type(&mut self, b: &mut Bytes) -> (&'static str, sys3::fmi3Status) {
        let a = &self.h.api;
        let c = self.c;
        let vr = self.vr(b, "Float64");
        let mut buf = [0u64; 2];
        let out = buf.as_mut_ptr();
        // SAFETY: one value reference; the buffer holds one value of every type (16 bytes).
        unsafe {
            match b.u8() % 12 {
                0 => ("fmi3GetFloat32", (a.get_float32)(c, &vr, 1, out.cast(), 1)),
                1 => ("fmi3SetFloat32", (a.set_float32)(c, &vr, 1, out.cast(), 1)),
                2 => ("fmi3GetInt8", (a.get_int8)(c, &vr, 1, out.cast(), 1)),
                3 => ("fmi3SetUInt8", (a.set_uint8)(c, &vr, 1, out.cast(), 1)),
                4 => ("fmi3GetInt16", (a.get_int16)(c, &vr, 1, out.cast(), 1)),
                5 => ("fmi3SetUInt16", (a.set_uint16)(c, &vr, 1, out.cast(), 1)),
                6 => ("fmi3GetUInt32", (a.get_uint32)(c, &vr, 1, out.cast(), 1)),
                7 => ("fmi3SetInt64", (a.set_int64)(c, &vr, 1, out.cast(), 1)),
                8 => ("fmi3GetUInt64", (a.get_uint64)(c, &vr, 1, out.cast(), 1)),
                9 => ("fmi3SetInt32", (a.set_int32)(c, &vr, 1, out.cast(), 1)),
                10 => {
                    let mut size = 0usize;
                    let mut value: *const u8 = null();
                    ("fmi3GetBinary", (a.get_binary)(c, &vr, 1, &mut size, &mut value, 1))
                }
                _ => {
                    let mut clock = false;
                    ("fmi3GetClock", (a.get_clock)(c, &vr, 1, &mut clock))
                }
            }
        }
    }

    /// A function of Model Exchange, Scheduled Execution or a capability this FMU lacks, on a
    /// co-simulation instance: refused with a message.
    fn not_for_this_interface(&mut self, b: &mut Bytes) -> (&'static str, sys3::fmi3Status) {
        let a = &self.h.api;
        let c = self.c;
        let mut x = [0.0f64; 4];
        let vr = 0u32;
        // SAFETY: arrays of 4 doubles with lengths of at most 4; `c` is live.
        unsafe {
            match b.u8() % 8 {
                0 => ("fmi3SetTime", (a.set_time)(c, b.f64())),
                1 => ("fmi3SetContinuousStates", (a.set_continuous_states)(c, x.as_ptr(), usize::from(b.u8() % 4))),
                2 => ("fmi3GetContinuousStates", (a.get_continuous_states)(c, x.as_mut_ptr(), usize::from(b.u8() % 4))),
                3 => ("fmi3GetEventIndicators", (a.get_event_indicators)(c, x.as_mut_ptr(), usize::from(b.u8() % 4))),
                4 => ("fmi3EnterConfigurationMode", (a.enter_configuration_mode)(c)),
                5 => {
                    let seed = 1.0;
                    ("fmi3GetDirectionalDerivative", (a.get_directional_derivative)(c, &vr, 1, &vr, 1, &seed, 1, x.as_mut_ptr(), 1))
                }
                6 => {
                    let order = 1i32;
                    ("fmi3GetOutputDerivatives", (a.get_output_derivatives)(c, &vr, 1, &order, x.as_mut_ptr(), 1))
                }
                _ => {
                    let mut n = 0usize;
                    ("fmi3GetNumberOfVariableDependencies", (a.get_number_of_variable_dependencies)(c, vr, &mut n))
                }
            }
        }
    }

    /// `fmi3DeserializeFMUState` on raw fuzzed bytes, on a fuzzed payload in a valid frame, or on
    /// this instance's own serialization with a few bytes changed and the checksum fixed; an
    /// accepted state is then restored (see [`crate::fmu`]).
    fn deserialize(&mut self, b: &mut Bytes) -> (&'static str, sys3::fmi3Status) {
        let a = &self.h.api;
        let blob = fuzzed_state(|| self.fingerprint(), b);
        let mut slot: sys3::fmi3FMUState = null_mut();
        // SAFETY: `blob` has `blob.len()` readable bytes; `slot` is writable; `c` is live.
        let status = unsafe { (a.deserialize_fmu_state)(self.c, blob.as_ptr(), blob.len(), &mut slot) };
        if status != OK3 {
            assert!(slot.is_null(), "a refused fmi3DeserializeFMUState handed out a state");
            return ("fmi3DeserializeFMUState", status);
        }
        assert!(!slot.is_null(), "fmi3DeserializeFMUState returned fmi3OK without a state");
        let again = self.serialize(slot).expect("an accepted state serializes");
        let mut copy: sys3::fmi3FMUState = null_mut();
        // SAFETY: `again` has `again.len()` readable bytes; `copy` is writable; `c` is live.
        let status = unsafe { (a.deserialize_fmu_state)(self.c, again.as_ptr(), again.len(), &mut copy) };
        assert_eq!(status, OK3, "the serialization of an accepted state is refused: {:?}", self.capture.take());
        let third = self.serialize(copy).expect("an accepted state serializes");
        assert!(third == again, "serializing an accepted state is not a fixed point");
        // SAFETY: `copy` is a state of this instance.
        unsafe { (a.free_fmu_state)(self.c, &mut copy) };
        if b.bool() {
            let before = self.fingerprint();
            // SAFETY: `slot` is a state of this instance.
            let restored = unsafe { (a.set_fmu_state)(self.c, slot) };
            if restored == OK3 {
                self.trusted = false;
            } else {
                // A well-formed state of another interface or another Event Mode choice
                // deserializes, and is refused by fmi3SetFMUState with a message, as is one whose
                // running observer has no law (see [`crate::fmu`]); either changes nothing.
                let log = self.capture.take();
                assert!(restored == ERROR3 && !log.is_empty(), "fmi3SetFMUState of a deserialized state: {log:?}");
                assert!(self.fingerprint() == before, "a refused fmi3SetFMUState changed the instance: {log:?}");
            }
        }
        if self.states.len() < MAX_STATES {
            self.states.push(slot);
            crate::mark(&mut self.untrusted, slot, false);
        } else {
            // SAFETY: `slot` is a state of this instance.
            unsafe { (a.free_fmu_state)(self.c, &mut slot) };
        }
        ("fmi3DeserializeFMUState", OK3)
    }
}

/// An FMI 3.0 fuzz target over one FMU crate, after `#![no_main]`:
/// `fmu3_target!(pam_plant::PamPlant);`
#[macro_export]
macro_rules! fmu3_target {
    ($model:ty) => {
        static HARNESS: std::sync::OnceLock<$crate::fmu3::Harness3> = std::sync::OnceLock::new();
        $crate::libfuzzer_sys::fuzz_target!(|data: &[u8]| {
            HARNESS.get_or_init($crate::fmu3::Harness3::new::<$model>).run(data);
        });
    };
}
