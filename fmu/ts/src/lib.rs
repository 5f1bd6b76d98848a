//! The TsController FMU: the paper's T-S fuzzy (PDC) tracking controller, eq 18 with `d = 0`.
//!
//! The fuzzy model comes from the controller's own plant coefficients and the reference it
//! expects; the gains are synthesised by LMIs (Clarabel) when initialization ends, from the
//! parameters then in force, and exposed as calculated parameters. The variables, the design and
//! the outputs are [`controller_fmu::ts`]'s, which NdotsController extends.

#![forbid(unsafe_code)]

use controller_fmu::ts::{self, LawDesign, PressureSample, Synthesis};
use fmi2_export::{
    Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
};
use pam_control::{Inversion, TsLaw};

static INFO: ModelInfo = ModelInfo {
    model_identifier: "TsController",
    model_name: "TsController",
    description: "T-S fuzzy PDC tracking controller of the PAM (eq 18, d = 0) with gains from LMIs solved by Clarabel \
                  at the end of initialization",
    version: env!("CARGO_PKG_VERSION"),
    variables: &ts::VARIABLES,
    extra_units: ts::EXTRA_UNITS,
    default_experiment: (0.0, 20.0, 1e-4),
    model_exchange: false,
};

/// The T-S design, inverting the paper's fuzzy blend of the input gain.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Design(ts::Design);

impl LawDesign for Design {
    const MODEL: &'static str = "TsController";

    fn from_values(values: &Values) -> Self {
        Design(ts::Design::from_values(values))
    }

    fn synthesize(&self) -> Result<TsLaw, ModelError> {
        self.0.synthesize(Inversion::FuzzyBlend, Self::MODEL)
    }
}

/// The controller: the design it was built from and the resulting law.
#[derive(Clone, Debug)]
pub struct TsController {
    synthesis: Synthesis<Design>,
    pressure: PressureSample,
}

impl Model for TsController {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        TsController {
            synthesis: Synthesis::new(),
            pressure: PressureSample::new(),
        }
    }

    /// A new controller that keeps the synthesised law for a design that comes back.
    fn reset(&mut self) {
        let mut synthesis = std::mem::take(&mut self.synthesis);
        synthesis.reset();
        *self = TsController {
            synthesis,
            ..Self::new()
        };
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        self.pressure.take(values);
        let (_, law) = self.synthesis.law_for(values)?;
        ts::write_design(law, values);
        ts::write_outputs(law, 0.0, &self.pressure, values);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        let (design, law) = self.synthesis.law_for(values)?;
        ts::log_gains(log, Design::MODEL, law, &design.0);
        ts::write_design(law, values);
        self.pressure.take(values);
        ts::write_outputs(law, 0.0, &self.pressure, values);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        let (_, law) = self.synthesis.get()?;
        ts::write_outputs(law, 0.0, &self.pressure, values);
        Ok(())
    }

    /// The T-S law is static: nothing to integrate; the pressure is sampled for the next point.
    fn do_step(&mut self, values: &mut Values, _time: f64, _step: f64) -> Result<(), ModelError> {
        self.pressure.take(values);
        Ok(())
    }

    fn save(&self, out: &mut StateWriter) {
        self.synthesis.save(out);
        self.pressure.save(out);
    }

    fn restore(&mut self, _values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.synthesis.restore(input)?;
        self.pressure.restore(input)
    }

    /// A state whose design gives no law is restored without one, as the instance it came from
    /// had before its next synthesis.
    fn adopt(&mut self, state: &Self, values: &Values) -> Result<(), ModelError> {
        if self.synthesis.adopt(&state.synthesis, values).is_err() {
            self.synthesis.reset();
        }
        self.pressure = state.pressure;
        Ok(())
    }
}

fmi2_export::export_fmu!(TsController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<TsController>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/TsController.xml"
        ));
    }
}
