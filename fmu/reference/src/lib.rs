//! The PamReference FMU: the paper's reference trajectory
//! `y_ref = offset - amplitude cos(2 pi freq t)` (eq 51) and its analytic derivatives.
//!
//! Model Exchange: no continuous states, no event indicators and no time events (the outputs are
//! smooth functions of time, so `nextEventTimeDefined` stays false); the outputs are evaluated at
//! the time the importer sets.

#![forbid(unsafe_code)]

use fmi2_export::{
    Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
};
use pam_model::Reference;

fmi2_export::variables! {
    /// The outputs, then the parameters of [`Reference`], starting from [`Reference::PAPER`].
    const VARIABLES, mod vr, from 0;
    read fn reference -> Reference = Reference::PAPER;
    y_ref: Real output().unit("m"), "Reference contraction";
    v_ref: Real output().unit("m/s"), "Reference velocity";
    a_ref: Real output().unit("m/s2"), "Reference acceleration";
    offset: Real parameter().unit("m"), "Mean contraction" => offset;
    amplitude: Real parameter().unit("m").min(0.0), "Half the stroke" => amplitude;
    freq: Real parameter().unit("Hz").min(0.0), "Frequency" => freq;
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PamReference",
    model_name: "PamReference",
    description: "Reference trajectory of the PAM: y_ref = offset - amplitude cos(2 pi freq t), with v_ref and a_ref",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 20.0, 1e-4),
    model_exchange: true,
};

/// The reference FMU: the trajectory its parameters describe; the outputs are a function of time.
#[derive(Clone, Debug)]
pub struct PamReference {
    reference: Reference,
}

fn build(values: &Values) -> Result<Reference, ModelError> {
    let r = reference(values);
    r.validate()
        .map_err(|e| ModelError::parameter(e.name, e.value, e.reason))?;
    Ok(r)
}

impl PamReference {
    fn write_outputs(&self, values: &mut Values, time: f64) {
        let (y, v, a) = self.reference.eval(time);
        values.set_real(vr::y_ref, y);
        values.set_real(vr::v_ref, v);
        values.set_real(vr::a_ref, a);
    }
}

impl Model for PamReference {
    const INFO: &'static ModelInfo = &INFO;
    /// The trajectory is a function of time: a step changes nothing.
    const STEP_READS_OUTPUTS: bool = false;

    fn new() -> Self {
        PamReference {
            reference: Reference::PAPER,
        }
    }

    fn init_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError> {
        self.reference = build(values)?;
        self.write_outputs(values, time);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        self.reference = build(values)?;
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError> {
        self.write_outputs(values, time);
        Ok(())
    }

    fn do_step(&mut self, _values: &mut Values, _time: f64, _step: f64) -> Result<(), ModelError> {
        Ok(())
    }

    /// Nothing beyond the variable values: the parameters are read again on restore.
    fn save(&self, _out: &mut StateWriter) {}

    fn restore(&mut self, values: &Values, _input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.reference = reference(values);
        Ok(())
    }

    fn enter_model_exchange(&mut self, _values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        Ok(())
    }

    fn evaluate(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError> {
        self.write_outputs(values, time);
        Ok(())
    }
}

fmi2_export::export_fmu!(PamReference);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<PamReference>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/PamReference.xml"
        ));
    }
}
