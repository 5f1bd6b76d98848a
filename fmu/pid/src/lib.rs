//! The PidController FMU: the paper's PID, `p_cmd = bias + Kp e + Ki int(e) + Kd (v_ref - v)`,
//! with the integral frozen while the command saturates.
//!
//! It declares the same inputs, output and model block as the T-S controllers, so that a master
//! swaps controllers by file name only, and it uses the block for its bias: left at its start
//! value, the bias is the holding pressure at y = 0 of the model and load it is told, so that the
//! loop starts at rest without a bump whatever load the PID is told. With the nominal model that
//! is the start value itself, bit for bit; a bias set to any other value is used as it is.

#![forbid(unsafe_code)]

use controller_fmu::{Inputs, PlantParams, inputs};
use fmi2_export::{
    Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values, Variable,
    table,
};
use pam_control::{Pid, PidGains};

const ERROR_INPUTS: &[u32] = &[vr::y_ref, vr::v_ref, vr::y, vr::v];

/// The outputs, from value reference 5 on.
mod outputs {
    use super::ERROR_INPUTS;

    fmi2_export::variables! {
        /// The command and whether it saturates.
        pub const ROWS, mod vr, from controller_fmu::inputs::ROWS.len() as u32;
        p_cmd: Real output().unit("Pa").depends_on(ERROR_INPUTS), "Pressure command, saturated to [p_min, p_max]";
        saturated: Boolean output().depends_on(ERROR_INPUTS),
            "The command is clipped (the integral is frozen over the next step)";
    }
}

/// The model block, from value reference 7 on.
mod block {
    controller_fmu::plant_block!(
        (controller_fmu::inputs::ROWS.len() + crate::outputs::ROWS.len()) as u32
    );
}

/// The gains, bound to [`PidGains`] and starting from [`PidGains::PAPER`].
mod gains {
    use pam_control::PidGains;

    fmi2_export::variables! {
        /// The gains and the bias.
        pub const ROWS, mod vr, from crate::block::vr::F0 + crate::block::ROWS.len() as u32;
        read pub fn gains -> PidGains = PidGains::PAPER;
        Kp: Real parameter().unit("Pa/m"), "Proportional gain (paper: 1e7)" => kp;
        Ki: Real parameter().unit("Pa/(m.s)"), "Integral gain (paper: 2.1e8)" => ki;
        Kd: Real parameter().unit("Pa.s/m"), "Gain on the velocity error v_ref - v (paper: 1e3)" => kd;
        bias: Real parameter().unit("Pa"),
            "Constant command; at its start value, the holding pressure at y = 0 of the told model and load \
             (F0, F1, K20, K21, m0 + load, g; K10, K11 above p0) for a bumpless start" => bias;
    }
}

/// Value references of the inputs and outputs, named as the variables.
mod vr {
    pub use super::outputs::vr::*;
    pub use controller_fmu::vr::*;
}

static VARIABLES: [Variable; 27] =
    table(&[&inputs::ROWS, &outputs::ROWS, &block::ROWS, &gains::ROWS]);

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PidController",
    model_name: "PidController",
    description: "PID tracking controller of the PAM with holding-pressure bias and anti-windup (the paper's baseline)",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 20.0, 1e-4),
    model_exchange: false,
};

/// The gains in force: the declared ones, the command limits of the block, and the bias of the
/// told model unless the bias was given.
fn pid_gains(values: &Values) -> Result<PidGains, ModelError> {
    let model: PlantParams = block::plant(values);
    let mut g = gains::gains(values);
    (g.p_min, g.p_max) = (model.p_min, model.p_max);
    if g.bias.to_bits() == PidGains::PAPER.bias.to_bits() {
        model
            .validate()
            .map_err(|e| ModelError::new(format!("PidController: bias from the model: {e}")))?;
        g.bias = model.holding_pressure(0.0);
    }
    Ok(g)
}

fn build(values: &Values) -> Result<Pid, ModelError> {
    Pid::new(pid_gains(values)?).map_err(|e| ModelError::new(format!("PidController: {e}")))
}

/// Position and velocity errors at the inputs.
fn errors(values: &Values) -> (f64, f64) {
    let Inputs { reference, y, v } = inputs::inputs(values);
    (reference.y - y, reference.v - v)
}

fn write_outputs(pid: &Pid, values: &mut Values) {
    let (e, e_dot) = errors(values);
    let out = pid.output(e, e_dot);
    values.set_real(vr::p_cmd, out.u);
    values.set_boolean(vr::saturated, out.saturated);
}

/// The controller's state: the PID with its integral, once initialization has ended.
#[derive(Clone, Debug)]
pub struct PidController {
    pid: Option<Pid>,
}

impl PidController {
    fn running(&mut self) -> Result<&mut Pid, ModelError> {
        self.pid
            .as_mut()
            .ok_or_else(|| ModelError::new("PidController: not initialized"))
    }
}

impl Model for PidController {
    const INFO: &'static ModelInfo = &INFO;
    /// The integral advances by the error, from the inputs.
    const STEP_READS_OUTPUTS: bool = false;

    fn new() -> Self {
        PidController { pid: None }
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        write_outputs(&build(values)?, values);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        let pid = build(values)?;
        let g = pid.gains();
        log.info(&format!(
            "PidController: Kp = {} Pa/m, Ki = {} Pa/(m s), Kd = {} Pa s/m, bias = {} Pa, limits {}..{} Pa",
            g.kp, g.ki, g.kd, g.bias, g.p_min, g.p_max
        ));
        write_outputs(&pid, values);
        self.pid = Some(pid);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        write_outputs(self.running()?, values);
        Ok(())
    }

    /// Integrates the error at `time` over the step, unless the command there saturates.
    fn do_step(&mut self, values: &mut Values, _time: f64, step: f64) -> Result<(), ModelError> {
        let (e, e_dot) = errors(values);
        let pid = self.running()?;
        let saturated = pid.output(e, e_dot).saturated;
        pid.advance(e, saturated, step);
        Ok(())
    }

    /// The integral, once there is a PID; its gains are variable values, read again on restore.
    fn save(&self, out: &mut StateWriter) {
        out.bool(self.pid.is_some());
        out.f64(self.pid.map_or(0.0, |p| p.integral()));
    }

    fn restore(&mut self, values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        let present = input.bool("pid present")?;
        let integral = input.f64("pid integral")?;
        self.pid = None;
        if present {
            let mut pid = build(values).map_err(|_| StateError::Malformed("pid gains"))?;
            pid.set_integral(integral);
            self.pid = Some(pid);
        }
        Ok(())
    }
}

fmi2_export::export_fmu!(PidController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<PidController>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/PidController.xml"
        ));
    }

    /// The defaults are the paper's gains and, from the nominal model, the bias of the paper's
    /// reading: 30 304.29 Pa at y = 0 for M = 1 kg (docs/paper-reading.md, "Plant").
    #[test]
    fn table_defaults_are_the_paper_gains() {
        let values = Values::from_table(&VARIABLES);
        assert_eq!(pid_gains(&values), Ok(PidGains::PAPER));
        assert!((PidGains::PAPER.bias - 30_304.29).abs() < 0.01);
    }

    /// A told load moves the default bias to that load's holding pressure; a given bias stays.
    #[test]
    fn default_bias_follows_the_told_load() {
        let mut values = Values::from_table(&VARIABLES);
        values.set_real(block::vr::load, 2.5);
        let told = PlantParams {
            load: 2.5,
            ..PlantParams::NOMINAL
        };
        assert_eq!(
            pid_gains(&values).map(|g| g.bias),
            Ok(told.holding_pressure(0.0))
        );
        values.set_real(gains::vr::bias, 1e5);
        assert_eq!(pid_gains(&values).map(|g| g.bias), Ok(1e5));
    }
}
