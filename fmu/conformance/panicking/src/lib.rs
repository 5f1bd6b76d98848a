//! Test-only FMU whose model panics on request, built from the same export layer as the real
//! FMUs, so that the panic containment test exercises the code path a real model bug would take:
//! the panic unwinds out of the model into the layer's guard inside `fmi2DoStep`.
//!
//! The model integrates its input, `x(t + h) = x(t) + h u`, and panics in `fmi2DoStep` when the
//! input equals the parameter `panic_at`. As a Model Exchange FMU (`x' = u`) it panics where it
//! evaluates its derivative on that input.

#![forbid(unsafe_code)]

use fmi2_export::{
    Log, Model, ModelError, ModelInfo, Start, StateError, StateReader, StateWriter, Values,
    Variable,
};

/// Value reference of the input `u`.
pub const U: u32 = 0;
/// Value reference of the output `x`.
pub const X: u32 = 1;
/// Value reference of the parameter `panic_at`.
pub const PANIC_AT: u32 = 2;
/// Value reference of the derivative `der_x` (Model Exchange).
pub const DER_X: u32 = 3;
/// Start value of `panic_at`: the input that makes the model panic.
pub const PANIC_INPUT: f64 = 13.0;
/// Text carried by the panic, so that the test can find it in the log.
pub const PANIC_TEXT: &str = "requested panic of the test model";

static VARIABLES: &[Variable] = &[
    Variable::real(
        U,
        "u",
        "Input; the model panics in fmi2DoStep when u = panic_at",
    )
    .input(Start::Real(0.0)),
    Variable::real(X, "x", "Integral of u").output(),
    Variable::real(
        PANIC_AT,
        "panic_at",
        "Input value that makes fmi2DoStep panic",
    )
    .parameter(Start::Real(PANIC_INPUT)),
    Variable::real(DER_X, "der_x", "dx/dt = u")
        .local()
        .derivative(X)
        .depends_on(&[U]),
];

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PanickingFmu",
    model_name: "PanickingFmu",
    description: "Test model that panics inside fmi2DoStep on a given input",
    version: env!("CARGO_PKG_VERSION"),
    variables: VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 1.0, 0.01),
    model_exchange: true,
};

/// The model description of this FMU, for packing it in a test.
pub fn model_description() -> String {
    fmi2_export::model_description(&INFO)
}

/// The integrator state.
#[derive(Clone, Debug)]
pub struct Panicking {
    x: f64,
}

impl Model for Panicking {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Panicking { x: 0.0 }
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        values.set_real(X, self.x);
        values.set_real(DER_X, values.real(U));
        Ok(())
    }

    fn exit_initialization(&mut self, _values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        values.set_real(X, self.x);
        Ok(())
    }

    fn do_step(&mut self, values: &mut Values, _time: f64, step: f64) -> Result<(), ModelError> {
        let u = values.real(U);
        if u == values.real(PANIC_AT) {
            panic!("{PANIC_TEXT}: u = {u}");
        }
        self.x += step * u;
        Ok(())
    }

    fn save(&self, out: &mut StateWriter) {
        out.f64(self.x);
    }

    fn restore(&mut self, _values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.x = input.f64("x")?;
        Ok(())
    }

    fn enter_model_exchange(&mut self, _values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        Ok(())
    }

    fn evaluate(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        let u = values.real(U);
        if u == values.real(PANIC_AT) {
            panic!("{PANIC_TEXT}: u = {u}");
        }
        values.set_real(DER_X, u);
        Ok(())
    }
}

fmi2_export::export_fmu!(Panicking);
