//! The FMU side: one FMU crate linked into the fuzz binary, its exported `fmi2*` functions found
//! with `dlsym` in the running program (the way an importer finds them in the FMU's shared
//! object, but with libFuzzer's coverage instrumentation inside the export layer and the model),
//! driven by a call sequence decoded from the fuzzer's bytes.
//!
//! Invariants checked after every call:
//! - the status is one of fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, and never fmi2Fatal (a
//!   panic contained at the boundary is a bug of the model);
//! - every fmi2Error comes with an error message through the logger;
//! - a call answered with fmi2Error or fmi2Discard changes nothing, unless it moved the instance
//!   to the error state (a failure of the model): the instance's serialized state before and
//!   after the call are compared;
//! - a Real read back while the instance only ever held values the FMU accepted is finite, and
//!   a String read back is a NUL-terminated string;
//! - `fmi2SerializedFMUstateSize` is the number of bytes `fmi2SerializeFMUstate` needs, and a
//!   blob `fmi2DeSerializeFMUstate` accepts serializes to bytes that deserialize and serialize
//!   to themselves.

use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

use fmi2_export::Model;
use fmu_conformance::{Api, Capture, DISCARD, Description, ERROR, FATAL, Message, OK, VarType, WARNING, status_name, sys};

use crate::Bytes;

/// Calls in one sequence at most, so that one input stays fast.
pub(crate) const MAX_CALLS: usize = 48;
/// FMU states held at once at most.
pub(crate) const MAX_STATES: usize = 4;
/// The phase code of the error state in a serialized state.
pub(crate) const ERROR_PHASE: u64 = 4;
/// Header of a serialized state: magic word, format version, interface hash, payload length.
pub(crate) const HEADER_LEN: usize = fmi2_export::__private::STATE_HEADER_LEN;
/// The payload length, the last field of the header.
const LENGTH_AT: usize = HEADER_LEN - 8;
/// The checksum behind the payload.
const TRAILER_LEN: usize = fmi2_export::__private::STATE_TRAILER_LEN;
/// Where the payload has the phase (after the one byte naming the interface) and the time.
const PHASE_AT: usize = HEADER_LEN + 1;
pub(crate) const TIME_AT: usize = PHASE_AT + 8;

/// One FMU, linked into this binary.
pub struct Harness {
    api: Api,
    description: Description,
    guid: CString,
    resources: CString,
    _library: libloading::Library,
    _dir: tempfile::TempDir,
}

impl Harness {
    /// The harness of the FMU crate whose model is `M`; that crate must be linked into the
    /// binary (the fuzz target names it).
    pub fn new<M: Model>() -> Self {
        let xml = fmi2_export::model_description(M::INFO);
        let description = Description::parse(&xml).expect("the layer's own model description parses");
        let library: libloading::Library = libloading::os::unix::Library::this().into();
        // SAFETY: this binary links exactly one FMU crate, whose `export_fmu!` defines the fmi2
        // symbols with the standard's signatures (exported with -rdynamic by build.rs).
        let api = unsafe { Api::load(&library) }.expect("the fmi2 symbols of the linked FMU");
        let dir = tempfile::tempdir().expect("a temporary resources folder");
        let resources = CString::new(format!("file://{}", dir.path().display())).expect("no NUL in a temp path");
        let guid = CString::new(description.guid.clone()).expect("no NUL in a GUID");
        Harness { api, description, guid, resources, _library: library, _dir: dir }
    }

    /// Runs one call sequence decoded from `data` on this thread's instance, reset first.
    pub fn run(&self, data: &[u8]) {
        let mut b = Bytes::new(data);
        let logging = b.bool();
        LIVE.with_borrow_mut(|live| {
            let live = self.ready(live, logging);
            let mut run =
                Run { h: self, c: live.c, capture: &live.capture, states: Vec::new(), freed: Vec::new(), trusted: true, untrusted: Vec::new(), now: None };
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

    /// This thread's instance, as after `fmi2Instantiate` with `logging`: the one of the last
    /// sequence after fmi2Reset (which must give what a new instance gives, as the conformance
    /// suite checks), else a new one. TsController and NdotsController keep their synthesised law
    /// across a reset, so a sequence that keeps the last one's design synthesises nothing.
    fn ready<'l>(&self, live: &'l mut Option<Live>, logging: bool) -> &'l Live {
        if let Some(l) = live.take() {
            // SAFETY: `l.c` is live; no categories are passed.
            let reset = unsafe {
                (self.api.reset)(l.c) == OK && (self.api.set_debug_logging)(l.c, i32::from(logging), 0, null()) == OK
            };
            if reset {
                l.capture.take();
                return live.insert(l);
            }
            // SAFETY: `l.c` is live; freeing it also frees the states it still holds.
            unsafe { (self.api.free_instance)(l.c) };
        }
        let capture = Capture::new();
        let callbacks = Box::new(capture.callbacks());
        // SAFETY: valid NUL-terminated strings; `callbacks` and `capture` are kept with the
        // instance in `Live` for as long as it lives.
        let c = unsafe {
            (self.api.instantiate)(
                c"fuzz".as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                self.resources.as_ptr(),
                &*callbacks,
                0,
                i32::from(logging),
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate with valid arguments failed: {:?}", capture.take());
        live.insert(Live { c, capture, _callbacks: callbacks })
    }
}

/// An instance and what its callbacks point to.
struct Live {
    c: sys::fmi2Component,
    capture: Box<Capture>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
}

thread_local! {
    /// The instance the sequences of this thread run on (see [`Harness::ready`]).
    static LIVE: std::cell::RefCell<Option<Live>> = const { std::cell::RefCell::new(None) };
}

/// The state of one sequence.
struct Run<'h> {
    h: &'h Harness,
    c: sys::fmi2Component,
    capture: &'h Capture,
    /// States handed out by this instance and not freed.
    states: Vec<sys::fmi2FMUstate>,
    /// States of this instance already freed: dangling pointers a buggy master might pass back.
    freed: Vec<sys::fmi2FMUstate>,
    /// False once a state from `fmi2DeSerializeFMUstate` of fuzzed bytes was restored: such a
    /// state may hold values the FMU would refuse to be set, so reads need not be finite.
    trusted: bool,
    /// The states that may hold such values: deserialized ones, and those taken while the
    /// instance was not trusted. Restoring a state makes the instance as trusted as the state,
    /// by whichever call it is restored.
    untrusted: Vec<sys::fmi2FMUstate>,
    /// The instance's fingerprint as it is now, when one was taken after the last call (it was
    /// refused): the next call's "before", taken once instead of twice.
    now: Option<Option<Vec<u8>>>,
}

pub(crate) fn phase_of(blob: &[u8]) -> Option<u64> {
    blob.get(PHASE_AT..PHASE_AT + 8).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
}

impl Run<'_> {
    /// The serialized state of the instance as it is, or `None` where the FMU gives no state (the
    /// fatal state). Taking it computes nothing: the instance meets the next call with its outputs
    /// as stale as the sequence left them, as under any master, and a refused call, which
    /// computes nothing either, must leave these bytes as they were.
    fn fingerprint(&self) -> Option<Vec<u8>> {
        let a = &self.h.api;
        let mut s: sys::fmi2FMUstate = null_mut();
        // SAFETY: `c` is live; `s` is a writable slot.
        unsafe {
            if (a.get_fmu_state)(self.c, &mut s) != OK {
                return None;
            }
        }
        let blob = self.serialize(s);
        // SAFETY: `s` is a state of this instance.
        unsafe { (a.free_fmu_state)(self.c, &mut s) };
        self.capture.take();
        blob
    }

    fn serialize(&self, s: sys::fmi2FMUstate) -> Option<Vec<u8>> {
        let a = &self.h.api;
        let mut size = 0usize;
        // SAFETY: `s` is a state of this instance; `size` is writable; the buffer has `size` bytes.
        unsafe {
            if (a.serialized_fmu_state_size)(self.c, s, &mut size) != OK {
                return None;
            }
            let mut blob = vec![0u8; size];
            let status = (a.serialize_fmu_state)(self.c, s, blob.as_mut_ptr().cast(), size);
            assert_eq!(status, OK, "fmi2SerializeFMUstate into the size fmi2SerializedFMUstateSize gave");
            Some(blob)
        }
    }

    /// A value reference: mostly one of the table's (of the wanted type or not), sometimes any.
    fn vr(&self, b: &mut Bytes, ty: VarType) -> u32 {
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

    fn vrs(&self, b: &mut Bytes, ty: VarType) -> Vec<u32> {
        let n = usize::from(b.u8() % 6);
        (0..n).map(|_| self.vr(b, ty)).collect()
    }

    fn state_ptr(&self, b: &mut Bytes) -> sys::fmi2FMUstate {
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
        let messages: Vec<Message> = self.capture.take();
        assert!(
            [OK, WARNING, DISCARD, ERROR].contains(&status),
            "{name} returned {} ({status}): {messages:?}",
            status_name(status)
        );
        if status == ERROR {
            assert!(messages.iter().any(|m| m.status == ERROR), "{name} returned fmi2Error without a message");
        }
        if status == ERROR || status == DISCARD {
            let after = self.fingerprint();
            let failed = after.as_deref().and_then(phase_of) == Some(ERROR_PHASE);
            assert!(
                after == before || failed,
                "{name} returned {} but changed the instance: {messages:?}",
                status_name(status)
            );
            self.now = Some(after);
        }
        assert!(!messages.iter().any(|m| m.status == FATAL), "{name}: {messages:?}");
    }

    fn call(&mut self, b: &mut Bytes) -> (&'static str, sys::fmi2Status) {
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
                    ("fmi2SetupExperiment", (a.setup_experiment)(c, i32::from(tol_def), tol, start, i32::from(stop_def), stop))
                }
                1 => ("fmi2EnterInitializationMode", (a.enter_initialization_mode)(c)),
                2 => ("fmi2ExitInitializationMode", (a.exit_initialization_mode)(c)),
                3 => ("fmi2Terminate", (a.terminate)(c)),
                4 => {
                    let status = (a.reset)(c);
                    if status == OK {
                        self.trusted = true;
                    }
                    ("fmi2Reset", status)
                }
                5 => {
                    let vrs = self.vrs(b, VarType::Real);
                    let values: Vec<f64> = vrs.iter().map(|_| b.f64()).collect();
                    ("fmi2SetReal", (a.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()))
                }
                6 => {
                    let vrs = self.vrs(b, VarType::Integer);
                    let values: Vec<i32> = vrs.iter().map(|_| b.u32() as i32).collect();
                    ("fmi2SetInteger", (a.set_integer)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()))
                }
                7 => {
                    let vrs = self.vrs(b, VarType::Boolean);
                    let values: Vec<i32> = vrs.iter().map(|_| i32::from(b.u8()) - 1).collect();
                    ("fmi2SetBoolean", (a.set_boolean)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()))
                }
                8 => {
                    let vrs = self.vrs(b, VarType::String);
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
                    ("fmi2SetString", (a.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()))
                }
                9 => {
                    let vrs = self.vrs(b, VarType::Real);
                    let mut out = vec![0.0; vrs.len()];
                    let status = (a.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    if status == OK && self.trusted {
                        assert!(out.iter().all(|x| x.is_finite()), "fmi2GetReal {vrs:?} gave {out:?}");
                    }
                    ("fmi2GetReal", status)
                }
                10 => {
                    let vrs = self.vrs(b, VarType::Integer);
                    let mut out = vec![0; vrs.len()];
                    ("fmi2GetInteger", (a.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()))
                }
                11 => {
                    let vrs = self.vrs(b, VarType::Boolean);
                    let mut out = vec![0; vrs.len()];
                    let status = (a.get_boolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    if status == OK {
                        assert!(out.iter().all(|&x| x == 0 || x == 1), "fmi2GetBoolean gave {out:?}");
                    }
                    ("fmi2GetBoolean", status)
                }
                12 => {
                    let vrs = self.vrs(b, VarType::String);
                    let mut out = vec![null::<c_char>(); vrs.len()];
                    let status = (a.get_string)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    if status == OK {
                        for p in &out {
                            assert!(!p.is_null(), "fmi2GetString gave a null pointer");
                            let _ = CStr::from_ptr(*p).to_bytes().len();
                        }
                    }
                    ("fmi2GetString", status)
                }
                13 => {
                    let mut now = 0.0;
                    let known = (a.get_real_status)(c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut now) == OK;
                    self.capture.take();
                    let t = if known && b.u8() < 200 { now } else { b.f64() };
                    let h = b.f64();
                    ("fmi2DoStep", (a.do_step)(c, t, h, i32::from(b.bool())))
                }
                14 => {
                    let mut slot = if b.bool() { self.state_ptr(b) } else { null_mut() };
                    let was_null = slot.is_null();
                    let status = (a.get_fmu_state)(c, &mut slot);
                    if status == OK && was_null {
                        if self.states.len() < MAX_STATES {
                            self.states.push(slot);
                        } else {
                            (a.free_fmu_state)(c, &mut slot);
                        }
                    }
                    if status == OK {
                        crate::mark(&mut self.untrusted, slot, self.trusted);
                    }
                    ("fmi2GetFMUstate", status)
                }
                15 => {
                    let s = self.state_ptr(b);
                    let status = (a.set_fmu_state)(c, s);
                    if status == OK {
                        self.trusted = !self.untrusted.contains(&s);
                    }
                    ("fmi2SetFMUstate", status)
                }
                16 => {
                    let mut s = self.state_ptr(b);
                    let orig = s;
                    let status = (a.free_fmu_state)(c, &mut s);
                    if status == OK && !orig.is_null() {
                        assert!(s.is_null(), "fmi2FreeFMUstate left the pointer set");
                        self.states.retain(|p| *p != orig);
                        crate::mark(&mut self.untrusted, orig, true);
                        if self.freed.len() < MAX_STATES {
                            self.freed.push(orig);
                        }
                    }
                    ("fmi2FreeFMUstate", status)
                }
                17 => {
                    let s = self.state_ptr(b);
                    let mut size = 0usize;
                    let status = (a.serialized_fmu_state_size)(c, s, &mut size);
                    if status == OK {
                        let blob = self.serialize(s).expect("a state with a size serializes");
                        assert_eq!(blob.len(), size);
                    }
                    ("fmi2SerializedFMUstateSize", status)
                }
                18 => {
                    let s = self.state_ptr(b);
                    let size = usize::from(b.u8()) * 4;
                    let mut buf = vec![0u8; size];
                    ("fmi2SerializeFMUstate", (a.serialize_fmu_state)(c, s, buf.as_mut_ptr().cast(), size))
                }
                19 => self.deserialize(b),
                20 => {
                    let kind = b.u32() % 6;
                    let (mut st, mut x, mut i, mut p) = (OK, 0.0, 0, null::<c_char>());
                    match b.u8() % 5 {
                        0 => ("fmi2GetStatus", (a.get_status)(c, kind, &mut st)),
                        1 => ("fmi2GetRealStatus", (a.get_real_status)(c, kind, &mut x)),
                        2 => ("fmi2GetIntegerStatus", (a.get_integer_status)(c, kind, &mut i)),
                        3 => ("fmi2GetBooleanStatus", (a.get_boolean_status)(c, kind, &mut i)),
                        _ => ("fmi2GetStringStatus", (a.get_string_status)(c, kind, &mut p)),
                    }
                }
                21 => {
                    let names: [&CStr; 8] = [
                        c"logEvents",
                        c"logStatusWarning",
                        c"logStatusDiscard",
                        c"logStatusError",
                        c"logStatusFatal",
                        c"logAll",
                        c"noSuchCategory",
                        c"",
                    ];
                    let n = usize::from(b.u8() % 4);
                    let cats: Vec<*const c_char> = (0..n).map(|_| names[usize::from(b.u8() % 8)].as_ptr()).collect();
                    ("fmi2SetDebugLogging", (a.set_debug_logging)(c, i32::from(b.bool()), cats.len(), cats.as_ptr()))
                }
                22 => match b.u8() % 4 {
                    0 => ("fmi2CancelStep", (a.cancel_step)(c)),
                    1 => {
                        let (vr, mut dv, seed) = (0u32, 0.0, 1.0);
                        ("fmi2GetDirectionalDerivative", (a.get_directional_derivative)(c, &vr, 1, &vr, 1, &seed, &mut dv))
                    }
                    2 => {
                        let (vr, order, value) = (self.vr(b, VarType::Real), 1i32, b.f64());
                        ("fmi2SetRealInputDerivatives", (a.set_real_input_derivatives)(c, &vr, 1, &order, &value))
                    }
                    _ => {
                        let (vr, order, mut value) = (self.vr(b, VarType::Real), 1i32, 0.0);
                        ("fmi2GetRealOutputDerivatives", (a.get_real_output_derivatives)(c, &vr, 1, &order, &mut value))
                    }
                },
                _ => {
                    // Null arrays with a non-zero length, and lengths no array can have: refused.
                    let n = if b.bool() { 1 + usize::from(b.u8()) } else { usize::MAX };
                    match b.u8() % 3 {
                        0 => ("fmi2GetReal", (a.get_real)(c, null(), n, null_mut())),
                        1 => ("fmi2SetReal", (a.set_real)(c, null(), n, null())),
                        _ => ("fmi2SetString", (a.set_string)(c, null(), n, null())),
                    }
                }
            }
        }
    }

    /// `fmi2DeSerializeFMUstate` on raw fuzzed bytes, on a fuzzed payload in a valid frame (so
    /// that the fields behind the checksum are reached), or on this instance's own serialization
    /// with a few bytes changed and the checksum fixed; an accepted state is then restored.
    fn deserialize(&mut self, b: &mut Bytes) -> (&'static str, sys::fmi2Status) {
        let a = &self.h.api;
        let blob = fuzzed_state(|| self.fingerprint(), b);
        let mut slot: sys::fmi2FMUstate = null_mut();
        // SAFETY: `blob` has `blob.len()` readable bytes; `slot` is writable; `c` is live.
        let status = unsafe { (a.deserialize_fmu_state)(self.c, blob.as_ptr().cast(), blob.len(), &mut slot) };
        if status != OK {
            assert!(slot.is_null(), "a refused fmi2DeSerializeFMUstate handed out a state");
            return ("fmi2DeSerializeFMUstate", status);
        }
        assert!(!slot.is_null(), "fmi2DeSerializeFMUstate returned fmi2OK without a state");
        // The encoding is not canonical (a stop time with its flag off, say, reads back as 0), so
        // the check is that what an accepted state serializes to is a fixed point.
        let again = self.serialize(slot).expect("an accepted state serializes");
        let mut copy: sys::fmi2FMUstate = null_mut();
        // SAFETY: `again` has `again.len()` readable bytes; `copy` is writable; `c` is live.
        let status = unsafe { (a.deserialize_fmu_state)(self.c, again.as_ptr().cast(), again.len(), &mut copy) };
        assert_eq!(status, OK, "the serialization of an accepted state is refused: {:?}", self.capture.take());
        let third = self.serialize(copy).expect("an accepted state serializes");
        assert!(third == again, "serializing an accepted state is not a fixed point");
        // SAFETY: `copy` is a state of this instance.
        unsafe { (a.free_fmu_state)(self.c, &mut copy) };
        if b.bool() {
            let before = self.fingerprint();
            // SAFETY: `slot` is a state of this instance.
            let restored = unsafe { (a.set_fmu_state)(self.c, slot) };
            if restored == OK {
                self.trusted = false;
            } else {
                // A state's bytes name the interface it was taken from: a well-formed state of the
                // other interface deserializes, and is refused by fmi2SetFMUstate. So is a state
                // of NdotsController whose observer runs while its design gives no law. Either
                // changes nothing.
                let log = self.capture.take();
                assert!(
                    restored == ERROR && log.iter().any(|m| REFUSED_RESTORES.iter().any(|r| m.text.contains(r))),
                    "fmi2SetFMUstate of a deserialized state: {log:?}"
                );
                assert!(self.fingerprint() == before, "a refused fmi2SetFMUstate changed the instance: {log:?}");
            }
        }
        if self.states.len() < MAX_STATES {
            self.states.push(slot);
            crate::mark(&mut self.untrusted, slot, false);
        } else {
            // SAFETY: `slot` is a state of this instance.
            unsafe { (a.free_fmu_state)(self.c, &mut slot) };
        }
        ("fmi2DeSerializeFMUstate", OK)
    }
}

/// What the messages of a refused restore of a well-formed state say: another interface, or a
/// running observer whose design gives no law.
pub(crate) const REFUSED_RESTORES: [&str; 2] = ["this instance is", "its design gives no law"];

/// The bytes to deserialize, decoded from `b`: raw fuzzed bytes, a fuzzed payload in the frame of
/// `own()` (the instance's own serialized state, asked for only then, so that the fields behind
/// the checksum are reached), or that state with a few payload bytes changed and the checksum
/// fixed.
pub(crate) fn fuzzed_state(own: impl FnOnce() -> Option<Vec<u8>>, b: &mut Bytes) -> Vec<u8> {
    let mode = b.u8() % 3;
    let len = usize::from(b.u8()) * 2;
    if mode == 0 {
        return b.take(len).to_vec();
    }
    let own = own().unwrap_or_default();
    if own.len() < HEADER_LEN + TRAILER_LEN {
        return b.take(len).to_vec();
    }
    let mut payload = own[HEADER_LEN..own.len() - TRAILER_LEN].to_vec();
    if mode == 1 {
        payload = b.take(len).to_vec();
    } else {
        for _ in 0..1 + b.u8() % 4 {
            let at = usize::from(b.u8()) | usize::from(b.u8()) << 8;
            if !payload.is_empty() {
                let i = at % payload.len();
                payload[i] = b.u8();
            }
        }
    }
    let mut blob = own[..LENGTH_AT].to_vec();
    blob.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    blob.extend_from_slice(&payload);
    blob.extend_from_slice(&fmi2_export::__private::payload_checksum(&payload).to_le_bytes());
    blob
}

/// A fuzz target over one FMU crate, after `#![no_main]`: `fmu_target!(pam_plant::PamPlant);`
#[macro_export]
macro_rules! fmu_target {
    ($model:ty) => {
        static HARNESS: std::sync::OnceLock<$crate::fmu::Harness> = std::sync::OnceLock::new();
        $crate::libfuzzer_sys::fuzz_target!(|data: &[u8]| {
            HARNESS.get_or_init($crate::fmu::Harness::new::<$model>).run(data);
        });
    };
}
