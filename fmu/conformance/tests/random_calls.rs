//! Random call sequences: a seeded generator drives random fmi2 calls with random arguments (NaN,
//! infinities, huge values, unknown and mistyped value references, null pointers where the C
//! types allow them, foreign and corrupted FMU states) into every packed FMU, and a model of the
//! FMI 2.0 co-simulation state machine (section 4.2.4, kept here independently of the export
//! layer, from the model description's attributes) checks every answer:
//!
//! - a call the standard forbids in the current state, or with arguments it cannot accept, must
//!   return fmi2Error with an error message, never fmi2OK, and change nothing;
//! - a legal call must succeed, except that a call which runs the model (fmi2ExitInitializationMode,
//!   fmi2DoStep, a get that computes outputs) may fail with fmi2Error into the error state;
//! - values read back are the values set (inputs and parameters), every Real read is finite, the
//!   time is the end of the last step, and FMU states restore all of it; fmi2Fatal (a panic) never
//!   happens.
//!
//! `FMU_CONFORMANCE_SEQUENCES` (default 400 per FMU) and `FMU_CONFORMANCE_CALLS` (default 80 per
//! sequence) set the amount; `FMU_CONFORMANCE_SEED` (default 20261212) the base seed;
//! `FMU_CONFORMANCE_ONLY` (model identifiers, separated by commas) the FMUs, for long runs by hand.
//! A failure prints the seed of its sequence and the calls that led to it.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::collections::BTreeMap;
use std::ffi::{CString, c_char};
use std::ptr::{null, null_mut};

use common::{Phase, all_fmus};
use fmu_conformance::{
    DISCARD, ERROR, Fmu, Instance, OK, Rng, ScalarVariable, State, VarType, status_name, sys,
};

use Phase::{
    Error as E, InitializationMode as N, Instantiated as I, StepComplete as S, Terminated as T,
};

type Status = sys::fmi2Status;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// What the master-side model expects the FMU to hold.
#[derive(Clone, Debug, PartialEq)]
struct Expected {
    phase: Phase,
    time: f64,
    stop: Option<f64>,
    /// Inputs and parameters by (type, value reference): what a get must return.
    values: BTreeMap<(u8, u32), f64>,
}

fn key(ty: VarType, vr: u32) -> (u8, u32) {
    (ty as u8, vr)
}

impl Expected {
    fn fresh(fmu: &Fmu) -> Self {
        let values = fmu
            .description
            .variables
            .iter()
            .filter(|v| v.ty != VarType::String && tracked(v))
            .filter_map(|v| v.start_number().map(|x| (key(v.ty, v.vr), x)))
            .collect();
        Expected {
            phase: I,
            time: 0.0,
            stop: None,
            values,
        }
    }
}

/// Variables whose value the FMU stores as set (FMI 2.0 section 2.2.7: inputs and parameters
/// are not computed by the FMU).
fn tracked(v: &ScalarVariable) -> bool {
    matches!(
        v.causality,
        fmu_conformance::Causality::Input | fmu_conformance::Causality::Parameter
    )
}

/// Whether FMI 2.0 lets `v` hold `x`: finite (a Real is a number, section 2.2.7) and within its
/// declared min and max (section 2.2.7, attributes of Real and Integer).
fn acceptable(v: &ScalarVariable, x: f64) -> bool {
    (v.ty == VarType::Boolean || x.is_finite())
        && v.min.is_none_or(|m| x >= m)
        && v.max.is_none_or(|m| x <= m)
}

/// How the FMU must answer one call.
enum Verdict {
    /// Forbidden in this state or with these arguments: fmi2Error, nothing changes.
    Refuse,
    /// Legal: fmi2OK (or the listed alternative), then the expectation becomes `next`. `runs_model`
    /// calls may also fail into the error state.
    Accept {
        next: Expected,
        runs_model: bool,
        discard_ok: bool,
    },
    /// At the edge of a tolerance: fmi2OK leading to `next`, or a refusal.
    Either { next: Expected },
}

struct Sequence<'a, 'f> {
    fmu: &'f Fmu,
    inst: &'a Instance<'f>,
    rng: Rng,
    want: Expected,
    states: Vec<(State, Expected)>,
    blobs: Vec<(Vec<u8>, Expected)>,
    foreign_state: &'a State,
    foreign_blob: &'a [u8],
    trace: Vec<String>,
    calls: usize,
    name: String,
}

const STEPS: [f64; 8] = [1e-4, 1e-3, 0.05, 0.0, -1e-4, f64::NAN, f64::INFINITY, 1e300];

impl<'f> Sequence<'_, 'f> {
    fn fail(&self, message: String) -> ! {
        let tail = self.trace.len().saturating_sub(25);
        panic!(
            "{}: {message}\nlast calls:\n  {}",
            self.fmu.id(),
            self.trace[tail..].join("\n  ")
        );
    }

    fn vars(&self) -> &'f [ScalarVariable] {
        &self.fmu.description.variables
    }

    /// A value reference for a call on type `ty`: mostly one of that type, sometimes of another
    /// type or unknown.
    fn vr(&mut self, ty: VarType) -> u32 {
        let of_type: Vec<u32> = self
            .vars()
            .iter()
            .filter(|v| v.ty == ty)
            .map(|v| v.vr)
            .collect();
        match self.rng.below(10) {
            0 => self.fmu.description.unknown_vr() + self.rng.below(3) as u32,
            1 => u32::MAX,
            2 | 3 => self.vars()[self.rng.below(self.vars().len())].vr,
            _ if !of_type.is_empty() => *self.rng.pick(&of_type),
            _ => self.vars()[0].vr,
        }
    }

    fn real(&mut self, var: Option<&ScalarVariable>) -> f64 {
        let start = var.and_then(|v| v.start_number()).unwrap_or(0.0);
        match self.rng.below(14) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 1e300,
            4 => -1e300,
            5 => var.and_then(|v| v.min).map_or(-1.0, |m| m - 1.0),
            6 => var.and_then(|v| v.max).map_or(1e6, |m| m + 1.0),
            7 => 0.0,
            8 => -start,
            _ => start * (0.8 + 0.4 * self.rng.unit()),
        }
    }

    fn by_vr(&self, vr: u32, ty: VarType) -> Option<&'f ScalarVariable> {
        self.fmu.description.by_vr(vr, ty)
    }

    fn settable(&self, v: &ScalarVariable) -> bool {
        let p = self.want.phase;
        matches!(p, I | N | S) && v.settable(p == S, p == N)
    }

    /// Runs one random call and checks the answer.
    fn one_call(&mut self) {
        let w = self.want.clone();
        // A third of the calls move the instance on (setup, enter, exit, a valid step), so that
        // every state is visited often; the rest are drawn from every function uniformly.
        let progress = self.rng.chance(1.0 / 3.0);
        let pick = match w.phase {
            I if progress => *self.rng.pick(&[0, 1, 1]),
            N if progress => 2,
            S if progress => 25,
            E | T if progress && self.rng.chance(0.2) => 4,
            _ => self.rng.below(24),
        };
        let (name, verdict, status): (String, Verdict, Status) = match pick {
            0 => {
                let start = *self
                    .rng
                    .pick(&[0.0, 0.0, 0.5, -1.0, f64::NAN, f64::INFINITY, 1e300]);
                let stop = match self.rng.below(6) {
                    0 | 1 => None,
                    2 => Some(start + 1.0),
                    3 => Some(start + 2e-3),
                    4 => Some(start - 1.0),
                    _ => Some(f64::NAN),
                };
                let legal = w.phase == I
                    && start.is_finite()
                    && stop.is_none_or(|s| s.is_finite() && s >= start);
                let verdict = if legal {
                    Verdict::Accept {
                        next: Expected {
                            time: start,
                            stop,
                            ..w.clone()
                        },
                        runs_model: false,
                        discard_ok: false,
                    }
                } else {
                    Verdict::Refuse
                };
                (
                    format!("fmi2SetupExperiment({start}, {stop:?})"),
                    verdict,
                    self.inst.setup(start, stop),
                )
            }
            1 => {
                let v = if w.phase == I {
                    accept(
                        Expected {
                            phase: N,
                            ..w.clone()
                        },
                        false,
                    )
                } else {
                    Verdict::Refuse
                };
                ("fmi2EnterInitializationMode".into(), v, self.inst.enter())
            }
            2 => {
                let v = if w.phase == N {
                    accept(
                        Expected {
                            phase: S,
                            ..w.clone()
                        },
                        true,
                    )
                } else {
                    Verdict::Refuse
                };
                ("fmi2ExitInitializationMode".into(), v, self.inst.exit())
            }
            3 => {
                let v = if w.phase == S {
                    accept(
                        Expected {
                            phase: T,
                            ..w.clone()
                        },
                        false,
                    )
                } else {
                    Verdict::Refuse
                };
                ("fmi2Terminate".into(), v, self.inst.terminate())
            }
            4 => (
                "fmi2Reset".into(),
                accept(Expected::fresh(self.fmu), false),
                self.inst.reset(),
            ),
            25 => self.do_step(&w, true),
            5..=8 => self.do_step(&w, false),
            9..=11 => self.set(&w),
            12..=14 => self.get(&w),
            15 => {
                let null_slot = self.rng.chance(0.1);
                if null_slot {
                    // SAFETY: a null slot, refused by the FMU.
                    let s = unsafe { (self.fmu.api.get_fmu_state)(self.inst.raw(), null_mut()) };
                    ("fmi2GetFMUstate(null)".into(), Verdict::Refuse, s)
                } else {
                    match self.inst.get_state() {
                        Ok(state) => {
                            self.states.push((state, w.clone()));
                            ("fmi2GetFMUstate".into(), accept(w.clone(), false), OK)
                        }
                        Err(s) => ("fmi2GetFMUstate".into(), accept(w.clone(), false), s),
                    }
                }
            }
            16 => self.set_state(),
            17 => self.free_state(&w),
            18 | 19 => self.serialization(&w),
            20 => self.status_query(&w),
            21 => self.debug_logging(&w),
            22 => self.unsupported(),
            23 => {
                let (vrs, n) = (self.vr(VarType::String), self.rng.below(2));
                let mut out = [null::<c_char>()];
                // SAFETY: one-element arrays, n <= 1.
                let s = unsafe {
                    (self.fmu.api.get_string)(self.inst.raw(), &vrs, n, out.as_mut_ptr())
                };
                let legal = matches!(w.phase, N | S | T | E)
                    && (n == 0 || self.by_vr(vrs, VarType::String).is_some());
                let v = if legal {
                    accept(w.clone(), matches!(w.phase, N | S))
                } else {
                    Verdict::Refuse
                };
                (format!("fmi2GetString(vr {vrs}, n {n})"), v, s)
            }
            _ => unreachable!("call {pick}"),
        };
        self.trace.push(format!(
            "{name} in {:?} -> {}",
            w.phase,
            status_name(status)
        ));
        self.calls += 1;
        self.judge(&name, verdict, status);
    }

    /// fmi2DoStep; `valid` draws a step that continues the last one with a usable size.
    fn do_step(&mut self, w: &Expected, valid: bool) -> (String, Verdict, Status) {
        let h = *self.rng.pick(if valid { &STEPS[..3] } else { &STEPS });
        let t = match if valid { 7 } else { self.rng.below(8) } {
            0 => w.time + 0.5 * h.abs().max(1e-4),
            1 => w.time - 1e-3,
            2 => f64::NAN,
            3 => 0.0,
            _ => w.time,
        };
        let status = self.inst.step(t, h);
        let name = format!("fmi2DoStep({t:e}, {h:e})");
        let tol = 1e-3 * h.abs() + 1e-12 * w.time.abs();
        let good_h = h.is_finite() && h > 0.0;
        let exact = t == w.time;
        let far = !t.is_finite() || (t - w.time).abs() > tol;
        let past_stop = w.stop.map(|stop| (t + h - stop) / h.max(f64::MIN_POSITIVE));
        let verdict = if w.phase != S || !good_h || far || past_stop.is_some_and(|x| x > 1e-3) {
            Verdict::Refuse
        } else if exact && past_stop.is_none_or(|x| x < -1e-3) {
            accept(
                Expected {
                    time: t + h,
                    ..w.clone()
                },
                true,
            )
        } else {
            // Inside the drift tolerance (DESIGN.md) or at the stop time: either answer is legal.
            Verdict::Either {
                next: Expected {
                    time: t + h,
                    ..w.clone()
                },
            }
        };
        (name, verdict, status)
    }

    fn set(&mut self, w: &Expected) -> (String, Verdict, Status) {
        let ty = *self.rng.pick(&[
            VarType::Real,
            VarType::Real,
            VarType::Integer,
            VarType::Boolean,
        ]);
        let n = self.rng.below(4);
        let vrs: Vec<u32> = (0..n).map(|_| self.vr(ty)).collect();
        let values: Vec<f64> = vrs
            .iter()
            .map(|vr| {
                let var = self.by_vr(*vr, ty);
                match ty {
                    VarType::Integer => {
                        let start = var.and_then(|v| v.start_number()).unwrap_or(0.0);
                        *self.rng.pick(&[
                            start,
                            start + 1.0,
                            start - 1.0,
                            2.0,
                            f64::from(i32::MAX),
                            f64::from(i32::MIN),
                        ])
                    }
                    VarType::Boolean => *self.rng.pick(&[0.0, 1.0, 2.0, -1.0]),
                    _ => self.real(var),
                }
            })
            .collect();
        let null_vr = n > 0 && self.rng.chance(0.05);
        let null_value = n > 0 && self.rng.chance(0.05);
        let mut legal = matches!(w.phase, I | N | S) && !null_vr && !null_value;
        let mut next = w.clone();
        for (vr, x) in vrs.iter().zip(&values) {
            match self.by_vr(*vr, ty) {
                Some(var) if self.settable(var) && acceptable(var, *x) => {
                    let stored = if ty == VarType::Boolean {
                        f64::from(u8::from(*x != 0.0))
                    } else {
                        *x
                    };
                    if tracked(var) {
                        next.values.insert(key(ty, *vr), stored);
                    }
                }
                _ => legal = false,
            }
        }
        let vr_ptr = if null_vr { null() } else { vrs.as_ptr() };
        let ints: Vec<i32> = values.iter().map(|x| *x as i32).collect();
        let name = format!(
            "fmi2Set{ty:?}({vrs:?}, {values:?}{})",
            if null_vr || null_value { ", null" } else { "" }
        );
        // SAFETY: each array is null or holds `n` elements.
        let status = unsafe {
            match ty {
                VarType::Real => {
                    let p = if null_value { null() } else { values.as_ptr() };
                    (self.fmu.api.set_real)(self.inst.raw(), vr_ptr, n, p)
                }
                VarType::Integer => {
                    let p = if null_value { null() } else { ints.as_ptr() };
                    (self.fmu.api.set_integer)(self.inst.raw(), vr_ptr, n, p)
                }
                _ => {
                    let p = if null_value { null() } else { ints.as_ptr() };
                    (self.fmu.api.set_boolean)(self.inst.raw(), vr_ptr, n, p)
                }
            }
        };
        (
            name,
            if legal {
                accept(next, false)
            } else {
                Verdict::Refuse
            },
            status,
        )
    }

    fn get(&mut self, w: &Expected) -> (String, Verdict, Status) {
        let ty = *self.rng.pick(&[
            VarType::Real,
            VarType::Real,
            VarType::Integer,
            VarType::Boolean,
        ]);
        let n = self.rng.below(4);
        let vrs: Vec<u32> = (0..n).map(|_| self.vr(ty)).collect();
        let null_out = n > 0 && self.rng.chance(0.05);
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![-7i32; n];
        // SAFETY: each array holds `n` elements, or the output is null (refused by the FMU).
        let status = unsafe {
            match ty {
                VarType::Real => {
                    let p = if null_out {
                        null_mut()
                    } else {
                        reals.as_mut_ptr()
                    };
                    (self.fmu.api.get_real)(self.inst.raw(), vrs.as_ptr(), n, p)
                }
                VarType::Integer => {
                    let p = if null_out {
                        null_mut()
                    } else {
                        ints.as_mut_ptr()
                    };
                    (self.fmu.api.get_integer)(self.inst.raw(), vrs.as_ptr(), n, p)
                }
                _ => {
                    let p = if null_out {
                        null_mut()
                    } else {
                        ints.as_mut_ptr()
                    };
                    (self.fmu.api.get_boolean)(self.inst.raw(), vrs.as_ptr(), n, p)
                }
            }
        };
        let legal = matches!(w.phase, N | S | T | E)
            && !null_out
            && vrs.iter().all(|vr| self.by_vr(*vr, ty).is_some());
        let name = format!("fmi2Get{ty:?}({vrs:?})");
        if legal && status == OK {
            for (k, vr) in vrs.iter().enumerate() {
                let got = match ty {
                    VarType::Real => reals[k],
                    VarType::Boolean => {
                        if ints[k] != 0 && ints[k] != 1 {
                            self.fail(format!(
                                "{name}: Boolean {} is neither fmi2True nor fmi2False",
                                ints[k]
                            ));
                        }
                        f64::from(ints[k])
                    }
                    _ => f64::from(ints[k]),
                };
                // DESIGN.md: outputs are valid numbers whatever legal values the master set.
                if !got.is_finite() {
                    self.fail(format!(
                        "{name}: value reference {vr} reads {got} with fmi2OK"
                    ));
                }
                if let Some(want) = w.values.get(&key(ty, *vr))
                    && got.to_bits() != want.to_bits()
                {
                    self.trace.push(format!("{name} -> {got}"));
                    self.fail(format!(
                        "{name}: value reference {vr} reads {got}, {want} was set"
                    ));
                }
            }
        }
        // In the error state a get may refuse a value the failed model left NaN or infinite.
        (
            name,
            if legal {
                accept(w.clone(), matches!(w.phase, N | S | E))
            } else {
                Verdict::Refuse
            },
            status,
        )
    }

    fn set_state(&mut self) -> (String, Verdict, Status) {
        match self.rng.below(6) {
            0 => (
                "fmi2SetFMUstate(foreign)".into(),
                Verdict::Refuse,
                self.inst.set_state(self.foreign_state),
            ),
            // SAFETY: a null state, refused by the FMU.
            1 => ("fmi2SetFMUstate(null)".into(), Verdict::Refuse, unsafe {
                (self.fmu.api.set_fmu_state)(self.inst.raw(), null_mut())
            }),
            _ if !self.states.is_empty() => {
                let k = self.rng.below(self.states.len());
                let (state, snap) = &self.states[k];
                let next = snap.clone();
                let status = self.inst.set_state(state);
                (
                    format!("fmi2SetFMUstate(#{k})"),
                    accept(next, false),
                    status,
                )
            }
            _ => (
                "fmi2SetFMUstate(foreign)".into(),
                Verdict::Refuse,
                self.inst.set_state(self.foreign_state),
            ),
        }
    }

    fn free_state(&mut self, w: &Expected) -> (String, Verdict, Status) {
        match self.rng.below(5) {
            0 => {
                let mut slot = self.foreign_state.raw();
                // SAFETY: a live state of another FMU: refused, not freed.
                let s = unsafe { (self.fmu.api.free_fmu_state)(self.inst.raw(), &mut slot) };
                ("fmi2FreeFMUstate(foreign)".into(), Verdict::Refuse, s)
            }
            // SAFETY: a null slot, refused by the FMU.
            1 => (
                "fmi2FreeFMUstate(null slot)".into(),
                Verdict::Refuse,
                unsafe { (self.fmu.api.free_fmu_state)(self.inst.raw(), null_mut()) },
            ),
            _ if !self.states.is_empty() => {
                let k = self.rng.below(self.states.len());
                let (state, _) = self.states.swap_remove(k);
                (
                    format!("fmi2FreeFMUstate(#{k})"),
                    accept(w.clone(), false),
                    self.inst.free_state(state),
                )
            }
            _ => {
                let mut slot: sys::fmi2FMUstate = null_mut();
                // SAFETY: a slot holding null, which is a no-op.
                let s = unsafe { (self.fmu.api.free_fmu_state)(self.inst.raw(), &mut slot) };
                (
                    "fmi2FreeFMUstate(slot holding null)".into(),
                    accept(w.clone(), false),
                    s,
                )
            }
        }
    }

    fn serialization(&mut self, w: &Expected) -> (String, Verdict, Status) {
        let choice = self.rng.below(7);
        if choice < 2 && !self.states.is_empty() {
            let k = self.rng.below(self.states.len());
            let snap = self.states[k].1.clone();
            let result = self.inst.serialize(&self.states[k].0);
            let status = match result {
                Ok(blob) => {
                    if choice == 1 && blob.len() > 1 {
                        let mut small = vec![0 as c_char; blob.len() - 1];
                        // SAFETY: `small` holds blob.len() - 1 writable bytes, as passed.
                        let s = unsafe {
                            (self.fmu.api.serialize_fmu_state)(
                                self.inst.raw(),
                                self.states[k].0.raw(),
                                small.as_mut_ptr(),
                                small.len(),
                            )
                        };
                        return (
                            format!("fmi2SerializeFMUstate(#{k}, one byte short)"),
                            Verdict::Refuse,
                            s,
                        );
                    }
                    self.blobs.push((blob, snap));
                    OK
                }
                Err(s) => s,
            };
            return (
                format!("fmi2SerializeFMUstate(#{k})"),
                accept(w.clone(), false),
                status,
            );
        }
        if choice == 2 || self.blobs.is_empty() {
            return match self.inst.deserialize(self.foreign_blob) {
                Ok(s) => {
                    self.states.push((s, w.clone()));
                    (
                        "fmi2DeSerializeFMUstate(foreign)".into(),
                        Verdict::Refuse,
                        OK,
                    )
                }
                Err(s) => (
                    "fmi2DeSerializeFMUstate(foreign)".into(),
                    Verdict::Refuse,
                    s,
                ),
            };
        }
        let k = self.rng.below(self.blobs.len());
        let mut blob = self.blobs[k].0.clone();
        let snap = self.blobs[k].1.clone();
        let (what, intact) = match choice {
            3 => {
                let n = self.rng.below(blob.len());
                blob.truncate(n);
                (format!("truncated to {n}"), false)
            }
            4 => {
                let i = self.rng.below(blob.len());
                blob[i] ^= 1 << self.rng.below(8);
                (format!("bit flipped in byte {i}"), false)
            }
            5 => {
                blob.extend((0..1 + self.rng.below(8)).map(|_| self.rng.next_u64() as u8));
                ("with trailing bytes".into(), false)
            }
            _ => ("intact".into(), true),
        };
        let name = format!("fmi2DeSerializeFMUstate(blob {k} {what})");
        match self.inst.deserialize(&blob) {
            Ok(state) => {
                self.states.push((state, snap));
                (
                    name,
                    if intact {
                        accept(w.clone(), false)
                    } else {
                        Verdict::Refuse
                    },
                    OK,
                )
            }
            Err(s) => (
                name,
                if intact {
                    accept(w.clone(), false)
                } else {
                    Verdict::Refuse
                },
                s,
            ),
        }
    }

    fn status_query(&mut self, w: &Expected) -> (String, Verdict, Status) {
        let kind = *self.rng.pick(&[0u32, 1, 2, 3, 4, 99]);
        let null_value = self.rng.chance(0.15);
        let which = self.rng.below(5);
        let (mut st, mut x, mut i, mut p) = (OK, f64::NAN, -1i32, null::<c_char>());
        // SAFETY: each output is writable or null (refused by the FMU).
        let status = unsafe {
            let c = self.inst.raw();
            let a = &self.fmu.api;
            match which {
                0 => (a.get_status)(c, kind, if null_value { null_mut() } else { &mut st }),
                1 => (a.get_real_status)(c, kind, if null_value { null_mut() } else { &mut x }),
                2 => (a.get_integer_status)(c, kind, if null_value { null_mut() } else { &mut i }),
                3 => (a.get_boolean_status)(c, kind, if null_value { null_mut() } else { &mut i }),
                _ => (a.get_string_status)(c, kind, if null_value { null_mut() } else { &mut p }),
            }
        };
        let name = format!(
            "fmi2Get{}Status(kind {kind}{})",
            ["", "Real", "Integer", "Boolean", "String"][which],
            if null_value { ", null" } else { "" }
        );
        if status == OK
            && which == 1
            && kind == sys::fmi2StatusKind_fmi2LastSuccessfulTime
            && x.to_bits() != w.time.to_bits()
        {
            self.fail(format!(
                "{name}: fmi2LastSuccessfulTime {x}, the last step ended at {}",
                w.time
            ));
        }
        if status == OK && which == 3 && kind == sys::fmi2StatusKind_fmi2Terminated && i != 0 {
            self.fail(format!("{name}: the FMU asks to terminate ({i})"));
        }
        let legal = matches!(w.phase, S | T) && !null_value;
        let verdict = if legal {
            Verdict::Accept {
                next: w.clone(),
                runs_model: false,
                discard_ok: true,
            }
        } else {
            Verdict::Refuse
        };
        (name, verdict, status)
    }

    fn debug_logging(&mut self, w: &Expected) -> (String, Verdict, Status) {
        let known = self.fmu.description.log_categories.clone();
        let n = self.rng.below(3);
        let mut names = Vec::new();
        let mut legal = true;
        for _ in 0..n {
            if self.rng.chance(0.7) && !known.is_empty() {
                names.push(CString::new(self.rng.pick(&known).as_str()).expect("no NUL"));
            } else {
                names.push(c"logNothing%s".to_owned());
                legal = false;
            }
        }
        let mut ptrs: Vec<*const c_char> = names.iter().map(|c| c.as_ptr()).collect();
        if n > 0 && self.rng.chance(0.1) {
            ptrs[0] = null();
            legal = false;
        }
        let on = i32::from(self.rng.chance(0.5));
        // SAFETY: `ptrs` holds `n` entries, each null or a valid C string.
        let status =
            unsafe { (self.fmu.api.set_debug_logging)(self.inst.raw(), on, n, ptrs.as_ptr()) };
        // Section 4.2.4: allowed in every state but start/end and fatal.
        let verdict = if legal {
            accept(w.clone(), false)
        } else {
            Verdict::Refuse
        };
        (
            format!("fmi2SetDebugLogging({on}, {names:?})"),
            verdict,
            status,
        )
    }

    fn unsupported(&mut self) -> (String, Verdict, Status) {
        let vr = self.vr(VarType::Real);
        let (mut x, order) = ([0.0], [1i32]);
        // SAFETY: one-element arrays.
        let (name, status) = unsafe {
            let c = self.inst.raw();
            let a = &self.fmu.api;
            match self.rng.below(4) {
                0 => (
                    "fmi2GetDirectionalDerivative",
                    (a.get_directional_derivative)(
                        c,
                        &vr,
                        1,
                        &vr,
                        1,
                        [1.0].as_ptr(),
                        x.as_mut_ptr(),
                    ),
                ),
                1 => (
                    "fmi2SetRealInputDerivatives",
                    (a.set_real_input_derivatives)(c, &vr, 1, order.as_ptr(), [1.0].as_ptr()),
                ),
                2 => (
                    "fmi2GetRealOutputDerivatives",
                    (a.get_real_output_derivatives)(c, &vr, 1, order.as_ptr(), x.as_mut_ptr()),
                ),
                _ => ("fmi2CancelStep", (a.cancel_step)(c)),
            }
        };
        (name.into(), Verdict::Refuse, status)
    }

    /// After fmi2Error from a call that may have run the model in initialization mode or step
    /// complete: `Some(true)` when the FMU is now in the error state. fmi2SetReal of no variables
    /// is legal in both of those states and forbidden in the error state, and changes nothing.
    fn probe_error(&self) -> Option<bool> {
        if !matches!(self.want.phase, N | S) {
            return None;
        }
        // SAFETY: an empty array.
        let s = unsafe { (self.fmu.api.set_real)(self.inst.raw(), null(), 0, null()) };
        self.inst.capture().take();
        Some(s == ERROR)
    }

    fn judge(&mut self, name: &str, verdict: Verdict, status: Status) {
        let messages = self.inst.capture().take();
        if status == sys::fmi2Status_fmi2Fatal {
            self.fail(format!(
                "{name}: fmi2Fatal (a panic in the model?): {messages:?}"
            ));
        }
        // Section 2.1.5: a message carries the instance's name and a category of the model
        // description's LogCategories.
        for m in &messages {
            if m.instance != self.name || !self.fmu.description.log_categories.contains(&m.category)
            {
                self.fail(format!(
                    "{name}: message from '{}' in category '{}': {}",
                    m.instance, m.category, m.text
                ));
            }
        }
        if status == ERROR && !messages.iter().any(|m| m.status == ERROR) {
            self.fail(format!("{name}: fmi2Error without an error message"));
        }
        match verdict {
            Verdict::Refuse => {
                if status != ERROR {
                    self.fail(format!(
                        "{name}: FMI 2.0 forbids this call here, the FMU answered {}",
                        status_name(status)
                    ));
                }
                if self.probe_error() == Some(true) {
                    // A refused get may still have run the model first (outputs are computed
                    // before the value references are checked); its failure is the error state.
                    self.want.phase = E;
                }
            }
            Verdict::Either { next } => match status {
                OK => self.want = next,
                ERROR => {
                    if self.probe_error() == Some(true) {
                        self.want.phase = E;
                    }
                }
                _ => self.fail(format!("{name}: answered {}", status_name(status))),
            },
            Verdict::Accept {
                next,
                runs_model,
                discard_ok,
            } => match status {
                OK => self.want = next,
                DISCARD if discard_ok => {}
                ERROR
                    if runs_model && (self.want.phase == E || self.probe_error() == Some(true)) =>
                {
                    self.want.phase = E
                }
                _ => self.fail(format!(
                    "{name}: a legal call answered {}: {messages:?}",
                    status_name(status)
                )),
            },
        }
    }
}

fn accept(next: Expected, runs_model: bool) -> Verdict {
    Verdict::Accept {
        next,
        runs_model,
        discard_ok: false,
    }
}

#[test]
fn random_call_sequences_get_legal_answers() {
    let sequences = env("FMU_CONFORMANCE_SEQUENCES", 400);
    let calls = env("FMU_CONFORMANCE_CALLS", 80) as usize;
    let seed = env("FMU_CONFORMANCE_SEED", 20_261_212);
    let fmus = all_fmus();
    let started = std::time::Instant::now();
    let mut total_calls = 0;
    let mut phases: BTreeMap<String, usize> = BTreeMap::new();
    let mut ran = 0;
    for (f, fmu) in fmus.iter().enumerate() {
        if !fmu_conformance::sequences_run_on(fmu.id()) {
            continue;
        }
        ran += 1;
        let began = std::time::Instant::now();
        // A state and a blob of another FMU, to hand over as foreign ones.
        let other = &fmus[(f + 1) % fmus.len()];
        let owner = other.initialized("owner");
        let foreign_state = owner.get_state().expect("foreign state");
        let foreign_blob = owner.serialize(&foreign_state).expect("foreign blob");
        for s in 0..sequences {
            let seq_seed = seed.wrapping_add(s).wrapping_add((f as u64) << 32);
            let name = format!("random{s}");
            let inst = fmu.instantiate(&name).unwrap_or_else(|m| panic!("{m:?}"));
            let mut seq = Sequence {
                fmu,
                inst: &inst,
                rng: Rng::new(seq_seed),
                want: Expected::fresh(fmu),
                states: Vec::new(),
                blobs: Vec::new(),
                foreign_state: &foreign_state,
                foreign_blob: &foreign_blob,
                trace: vec![format!(
                    "seed {seq_seed} (FMU_CONFORMANCE_SEED={seed}, sequence {s})"
                )],
                calls: 0,
                name,
            };
            for _ in 0..calls {
                seq.one_call();
                *phases.entry(format!("{:?}", seq.want.phase)).or_default() += 1;
            }
            total_calls += seq.calls;
            let states = std::mem::take(&mut seq.states);
            drop(seq);
            for (state, _) in states {
                inst.free_state(state);
            }
        }
        owner.free_state(foreign_state);
        eprintln!(
            "random_call_sequences: {}: {sequences} sequences in {:.1} s",
            fmu.id(),
            began.elapsed().as_secs_f64()
        );
    }
    eprintln!(
        "random_call_sequences: {} sequences ({sequences} per FMU x {} FMUs), {total_calls} calls in {:.1} s; \
         calls by state reached: {phases:?}",
        sequences * ran,
        ran,
        started.elapsed().as_secs_f64()
    );
}
