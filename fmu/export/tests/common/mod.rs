//! The test model and a Rust view of its C interface, shared by the export layer's tests:
//! `x(t + h) = x(t) + h (gain u - k x(t))` (forward Euler), the output `x` and its parameters.
//! Log messages come back through fmi-sys's C logger shim into a thread-local capture.
#![allow(dead_code)]

use std::cell::RefCell;
use std::ffi::{CString, c_char};
use std::ptr::null_mut;

use fmi2_export::__private::{self as b, sys};
use fmi2_export::{
    Log, Model, ModelError, ModelInfo, Start, StateError, StateReader, StateWriter, Values,
    Variable,
};

pub const U: u32 = 0;
pub const X: u32 = 1;
pub const K: u32 = 2;
pub const X0: u32 = 3;
pub const MODE: u32 = 4;
pub const GAIN: u32 = 5;
pub const FLAG: u32 = 6;
pub const LABEL: u32 = 7;

/// Input value that makes the test model panic inside fmi2DoStep.
pub const PANIC_INPUT: f64 = 13.0;

static VARIABLES: &[Variable] = &[
    Variable::real(U, "u", "input").input(Start::Real(0.0)),
    Variable::real(X, "x", "state").output().unit("m"),
    Variable::real(K, "k", "decay rate")
        .parameter(Start::Real(2.0))
        .unit("1/s")
        .min(0.0),
    Variable::real(X0, "x0", "initial state")
        .parameter(Start::Real(1.0))
        .unit("m"),
    Variable::integer(MODE, "mode", "an integer parameter")
        .parameter(Start::Integer(0))
        .min(0.0)
        .max(1.0),
    Variable::real(GAIN, "gain", "a tunable parameter")
        .parameter(Start::Real(1.0))
        .tunable(),
    Variable::boolean(FLAG, "flag", "a boolean parameter").parameter(Start::Boolean(false)),
    Variable {
        ty: fmi2_export::Type::String,
        ..Variable::real(LABEL, "label", "a string parameter").parameter(Start::String("start"))
    },
];

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "Decay",
    model_name: "Decay",
    description: "test model",
    version: "1",
    variables: VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 1.0, 0.01),
    model_exchange: false,
};

#[derive(Clone, Debug, Default)]
pub struct Decay {
    x: f64,
    k: f64,
    steps: u64,
}

impl Model for Decay {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Decay::default()
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        values.set_real(X, values.real(X0));
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        if values.real(X0) > 100.0 {
            return Err(ModelError::parameter(
                "x0",
                values.real(X0),
                "too large for this test",
            ));
        }
        self.x = values.real(X0);
        self.k = values.real(K);
        log.info("initialized: 100% ready");
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        values.set_real(X, self.x);
        Ok(())
    }

    fn do_step(&mut self, values: &mut Values, _time: f64, step: f64) -> Result<(), ModelError> {
        let u = values.real(U);
        assert!(u != PANIC_INPUT, "test panic");
        self.x += step * (values.real(GAIN) * u - self.k * self.x);
        self.steps += 1;
        Ok(())
    }

    fn save(&self, out: &mut StateWriter) {
        out.f64(self.x);
        out.f64(self.k);
        out.u64(self.steps);
    }

    fn restore(&mut self, _values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.x = input.f64("x")?;
        self.k = input.f64("k")?;
        self.steps = input.u64("steps")?;
        Ok(())
    }
}

thread_local! {
    static MESSAGES: RefCell<Vec<(log::Level, String)>> = const { RefCell::new(Vec::new()) };
}

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES.with(|m| {
            m.borrow_mut()
                .push((record.level(), record.args().to_string()))
        });
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

pub fn take_messages() -> Vec<(log::Level, String)> {
    MESSAGES.with(|m| std::mem::take(&mut *m.borrow_mut()))
}

pub fn assert_logged(fragment: &str) {
    let messages = take_messages();
    assert!(
        messages.iter().any(|(_, m)| m.contains(fragment)),
        "no message containing {fragment:?} in {messages:?}"
    );
}

pub const OK: u32 = sys::fmi2Status_fmi2OK;
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;
pub const FATAL: u32 = sys::fmi2Status_fmi2Fatal;
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;

pub fn callbacks() -> &'static sys::fmi2CallbackFunctions {
    let _ = log::set_logger(&CAPTURE);
    log::set_max_level(log::LevelFilter::Trace);
    Box::leak(Box::new(sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }))
}

pub fn guid() -> CString {
    let xml = fmi2_export::model_description(&INFO);
    let start = xml.find("guid=\"").unwrap() + 6;
    CString::new(&xml[start..start + 38]).unwrap()
}

pub struct Fmu(pub sys::fmi2Component);

impl Fmu {
    pub fn try_new(
        name: *const c_char,
        ty: u32,
        guid: *const c_char,
        res: *const c_char,
    ) -> sys::fmi2Component {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::instantiate::<Decay>(name, ty, guid, res, callbacks(), 0, 0) }
    }

    pub fn new() -> Fmu {
        let g = guid();
        let c = Fmu::try_new(
            c"decay".as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            g.as_ptr(),
            c"file:///tmp".as_ptr(),
        );
        assert!(!c.is_null(), "{:?}", take_messages());
        Fmu(c)
    }

    pub fn initialized() -> Fmu {
        let f = Fmu::new();
        assert_eq!(f.setup(0.0, Some(1.0)), OK);
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        f
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe {
            b::setup_experiment::<Decay>(
                self.0,
                0,
                0.0,
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::enter_initialization_mode::<Decay>(self.0) }
    }
    pub fn exit(&self) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::exit_initialization_mode::<Decay>(self.0) }
    }
    pub fn terminate(&self) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::terminate::<Decay>(self.0) }
    }
    pub fn reset(&self) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::reset::<Decay>(self.0) }
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::do_step::<Decay>(self.0, t, h, 1) }
    }
    pub fn set(&self, vr: u32, x: f64) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_real::<Decay>(self.0, &vr, 1, &x) }
    }
    pub fn get(&self, vr: u32) -> Result<f64, u32> {
        let mut x = f64::NAN;
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        match unsafe { b::get_real::<Decay>(self.0, &vr, 1, &mut x) } {
            OK => Ok(x),
            s => Err(s),
        }
    }
    pub fn set_int(&self, vr: u32, x: i32) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_integer::<Decay>(self.0, &vr, 1, &x) }
    }
    pub fn get_state(&self) -> sys::fmi2FMUstate {
        let mut s: sys::fmi2FMUstate = null_mut();
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        assert_eq!(unsafe { b::get_fmu_state::<Decay>(self.0, &mut s) }, OK);
        s
    }
    pub fn set_state(&self, s: sys::fmi2FMUstate) -> u32 {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::set_fmu_state::<Decay>(self.0, s) }
    }
    pub fn free_state(&self, mut s: sys::fmi2FMUstate) {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        assert_eq!(unsafe { b::free_fmu_state::<Decay>(self.0, &mut s) }, OK);
        assert!(s.is_null());
    }
    pub fn serialize(&self, s: sys::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0;
        assert_eq!(
            // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
            unsafe { b::serialized_fmu_state_size::<Decay>(self.0, s, &mut size) },
            OK
        );
        let mut buf = vec![0u8; size];
        assert_eq!(
            // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
            unsafe { b::serialize_fmu_state::<Decay>(self.0, s, buf.as_mut_ptr().cast(), size) },
            OK
        );
        buf
    }
    pub fn deserialize(&self, blob: &[u8]) -> Result<sys::fmi2FMUstate, u32> {
        let mut s: sys::fmi2FMUstate = null_mut();
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        match unsafe {
            b::deserialize_fmu_state::<Decay>(self.0, blob.as_ptr().cast(), blob.len(), &mut s)
        } {
            OK => Ok(s),
            e => Err(e),
        }
    }
    /// Steps `n` times by `h` from `t0` with input `u`, returning x after each step.
    pub fn run(&self, t0: f64, h: f64, n: usize, u: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                assert_eq!(self.set(U, u), OK);
                assert_eq!(self.step(t0 + i as f64 * h, h), OK, "{:?}", take_messages());
                self.get(X).unwrap()
            })
            .collect()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the component is null or a live fixture instance and every array holds the count passed with it.
        unsafe { b::free_instance::<Decay>(self.0) }
    }
}
