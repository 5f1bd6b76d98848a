//! The PamPlant FMU: the three-element PAM model of `pam_model::Plant` with a load mass, the
//! inflation/deflation and p0 switches, optional pressure lag and saturation, and an external
//! force input, integrated exactly over each communication step (co-simulation), or integrated by
//! the importer's solver (Model Exchange).
//!
//! Model Exchange: the continuous states are `y`, `v` and `p_lag` (FMI fixes the number of states
//! in the model description, so `p_lag` is a state even without a lag: then it keeps its start
//! value, its derivative is 0 and the pressure `p` is the saturated command itself). Their
//! derivatives `v`, `a`, `p_lag_rate` come from `pam_model`'s right-hand side, the one the exact
//! integrator uses. The spring branch (p > p0) and the damping branch are discrete states,
//! changed only at events, located by three event indicators: `z_reversal` (the velocity, under
//! `damping_rule = 0`), `z_spring` (p - p0) and `z_inflation` (the sign of dp/dt under
//! `damping_rule = 1`, which needs `tau_p > 0`: without a lag dp/dt is the derivative of the input
//! `p_cmd`, which Model Exchange does not give, so that combination is refused at initialization).
//! No time events.
//!
//! The outputs `p` and `F` depend on the input `p_cmd` in Model Exchange when `tau_p = 0`, and on
//! the state `p_lag` otherwise. The model description has one `<ModelStructure>` for both
//! interfaces and a parameter does not change it, so it lists both for them: exact in Model
//! Exchange, an over-approximation in co-simulation, where the pressure at a communication point
//! is the one the last step ended with. A master that orders variables rather than components
//! sees no loop in the closed loop: `y` and `v` depend on no input, and the controllers read `p`
//! one communication step late.

#![forbid(unsafe_code)]

use fmi2_export::{
    EventUpdate, Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
};
use pam_model::{DampingRule, Plant, PlantParams, PlantState, damping_branch};

/// What the parameters set: the plant's coefficients and its initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Setup {
    params: PlantParams,
    y_start: f64,
    v_start: f64,
}

impl Setup {
    /// Table I at rest at y = 0.
    const NOMINAL: Setup = Setup {
        params: PlantParams::NOMINAL,
        y_start: 0.0,
        v_start: 0.0,
    };
}

fmi2_export::variables! {
    /// Inputs, outputs, then the parameters of [`Setup`], starting from [`Setup::NOMINAL`].
    const VARIABLES, mod vr, from 0;
    read fn setup -> Setup = Setup::NOMINAL;
    p_cmd: Real input(PlantParams::NOMINAL.holding_pressure(0.0)).unit("Pa"),
        "Commanded chamber pressure (gauge), held over each step";
    F_ext: Real input(0.0).unit("N"), "External force on the load, positive along y";
    y: Real output().unit("m").depends_on(&[vr::y]).nominal(0.01),
        "Contraction of the muscle (positive when it shortens); a continuous state";
    v: Real output().unit("m/s").depends_on(&[vr::v]).derivative(vr::y).nominal(0.1),
        "Contraction velocity dy/dt; a continuous state";
    p: Real output().unit("Pa").depends_on(&[vr::p_lag, vr::p_cmd]), "Chamber pressure (gauge)";
    subsystem: Integer output(),
        "Active subsystem of the switch model (eq 12): 1 p > p0 (K10, K11) inflating (B10, B11), \
         2 p <= p0 (K20, K21) inflating, 3 p > p0 deflating (B20, B21), 4 p <= p0 deflating";
    F: Real output().unit("N").depends_on(&[vr::p_lag, vr::p_cmd]), "Muscle force F0 + F1 p (eq 5)";
    F0: Real parameter().unit("N"), "Force at zero pressure (eq 5, Table I)" => params.f0;
    F1: Real parameter().unit("N/Pa").min(0.0), "Force per pressure (eq 5, Table I)" => params.f1;
    K10: Real parameter().unit("N/m"), "Spring coefficient offset for p > p0 (eq 6)" => params.k10;
    K11: Real parameter().unit("N/(m.Pa)"), "Spring coefficient slope for p > p0 (eq 6)" => params.k11;
    K20: Real parameter().unit("N/m"), "Spring coefficient offset for p <= p0 (eq 7)" => params.k20;
    K21: Real parameter().unit("N/(m.Pa)"), "Spring coefficient slope for p <= p0 (eq 7)" => params.k21;
    B10: Real parameter().unit("N.s/m"), "Damping offset while inflating (eq 3)" => params.b10;
    B11: Real parameter().unit("N.s/(m.Pa)"), "Damping slope while inflating (eq 3)" => params.b11;
    B20: Real parameter().unit("N.s/m"), "Damping offset while deflating (eq 4)" => params.b20;
    B21: Real parameter().unit("N.s/(m.Pa)"), "Damping slope while deflating (eq 4)" => params.b21;
    p0: Real parameter().unit("Pa").min(0.0), "Critical pressure of the spring switch (gauge)" => params.p0;
    m0: Real parameter().unit("kg").min(0.0), "Fixture mass moved with the load (M = m0 + load)" => params.m0;
    load: Real parameter().unit("kg").min(0.0), "Load mass" => params.load;
    g: Real parameter().unit("m/s2"), "Gravitational acceleration" => params.g;
    tau_p: Real parameter().unit("s").min(0.0), "Time constant of the pressure lag (0 = none)" => params.tau_p;
    p_min: Real parameter().unit("Pa").min(0.0), "Lowest chamber pressure (saturation, on by default)" => params.p_min;
    p_max: Real parameter().unit("Pa").min(0.0), "Highest chamber pressure (saturation, on by default)" => params.p_max;
    damping_rule: Integer parameter(PlantParams::NOMINAL.damping_rule.index()).min(0.0).max(1.0),
        "Damping branch rule: 0 sign of velocity, 1 sign of dp/dt";
    y_start: Real parameter().unit("m"), "Initial contraction (at rest, with its holding pressure)" => y_start;
    v_start: Real parameter().unit("m/s"), "Initial contraction velocity" => v_start;
    p_lag: Real local().unit("Pa").nominal(1e5),
        "Chamber pressure as the state of the pressure lag (Model Exchange); constant when tau_p = 0";
    a: Real local().unit("m/s2").depends_on(&[vr::y, vr::v, vr::p_lag, vr::p_cmd, vr::F_ext])
        .derivative(vr::v), "Contraction acceleration dv/dt (eqs 1-7)";
    p_lag_rate: Real local().unit("Pa/s").depends_on(&[vr::p_lag, vr::p_cmd]).derivative(vr::p_lag),
        "dp_lag/dt = (sat(p_cmd) - p_lag) / tau_p, 0 when tau_p = 0";
    z_reversal: Real local().unit("m/s").event_indicator(),
        "Event indicator of the damping switch under damping_rule = 0: the velocity (1 otherwise)";
    z_spring: Real local().unit("Pa").event_indicator(), "Event indicator of the spring switch: p - p0";
    z_inflation: Real local().unit("Pa").event_indicator(),
        "Event indicator of the damping switch under damping_rule = 1: sat(p_cmd) - p_lag (1 otherwise)";
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PamPlant",
    model_name: "PamPlant",
    description: "Three-element pneumatic artificial muscle lifting a load: M y'' + B y' + K y = F0 + F1 p - M g + F_ext, \
                  with the spring switch at p0, the inflation/deflation damping switch, optional pressure lag and saturation",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 20.0, 1e-4),
    model_exchange: true,
};

/// The plant FMU's internal state: the integrator with the parameters it was built from, whose
/// damping branch is also Model Exchange's, and Model Exchange's spring branch.
#[derive(Clone, Debug)]
pub struct PamPlant {
    plant: Plant,
    /// The spring branch in force: eq 6 (p > p0) or eq 7.
    high: bool,
}

/// The setup the parameters describe; the integer `damping_rule` is the one field not bound by
/// the declaration (the layer enforces its range 0..=1).
fn read_setup(values: &Values) -> Setup {
    let mut s = setup(values);
    s.params.damping_rule = DampingRule::from_index(values.integer(vr::damping_rule))
        .unwrap_or(DampingRule::VelocitySign);
    s
}

/// The plant the parameters describe, at rest at `y_start` with its holding pressure.
fn build(values: &Values) -> Result<Plant, ModelError> {
    let s = read_setup(values);
    s.params
        .validate()
        .map_err(|e| ModelError::parameter(e.name, e.value, e.reason))?;
    Ok(Plant::new(s.params, s.y_start, s.v_start))
}

impl PamPlant {
    /// Co-simulation: the outputs at a communication point, from the integrator's state; the
    /// Model Exchange variables follow from the same state.
    fn write_outputs(&mut self, values: &mut Values) {
        values.set_real(vr::y, self.plant.y());
        values.set_real(vr::v, self.plant.v());
        values.set_real(vr::p_lag, self.plant.p());
        self.high = self.plant.p() > self.plant.params().p0;
        self.evaluate_at(values, self.plant.p());
    }

    /// The pressure in Model Exchange: the lag state, or without a lag the saturated command.
    fn pressure(&self, values: &Values) -> f64 {
        let prm = self.plant.params();
        if prm.tau_p > 0.0 {
            values.real(vr::p_lag)
        } else {
            prm.saturate(values.real(vr::p_cmd))
        }
    }

    /// Everything but the states, at the states in `values` and the pressure `p`, on the branches
    /// in force: the pressure outputs, the derivatives, the event indicators.
    fn evaluate_at(&self, values: &mut Values, p: f64) {
        let prm = self.plant.params();
        let inflating = self.plant.state().inflating;
        let (y, v) = (values.real(vr::y), values.real(vr::v));
        let target = prm.saturate(values.real(vr::p_cmd));
        let f_ext = values.real(vr::F_ext);
        values.set_real(vr::p, p);
        values.set_real(vr::F, prm.force(p));
        values.set_integer(
            vr::subsystem,
            match (self.high, inflating) {
                (true, true) => 1,
                (false, true) => 2,
                (true, false) => 3,
                (false, false) => 4,
            },
        );
        let a = prm.acceleration(y, v, p, f_ext, self.high, inflating);
        values.set_real(vr::a, a);
        let p_lag = values.real(vr::p_lag);
        let rate = prm.pressure_rate(p_lag, target);
        values.set_real(vr::p_lag_rate, rate);
        // Each indicator is positive exactly when its branch rule picks inflation or K1, so the
        // branch an event selects is the side of the root the importer stopped on.
        let velocity_rule = prm.damping_rule == DampingRule::VelocitySign;
        let reversal = signed(v, self.velocity_branch(prm, y, 0.0, a, rate));
        values.set_real(vr::z_reversal, if velocity_rule { reversal } else { 1.0 });
        values.set_real(vr::z_spring, signed(p - prm.p0, false));
        let lagged = !velocity_rule && prm.tau_p > 0.0;
        let inflation = signed(target - p_lag, inflating);
        values.set_real(vr::z_inflation, if lagged { inflation } else { 1.0 });
    }

    /// The damping branch under the velocity-sign rule at `(y, v)` with acceleration `a` and the
    /// pressure rate `rate` (`pam_model::damping_branch`; the jerk at rest is `(F1 - K1 y) p' / M`).
    fn velocity_branch(&self, prm: &PlantParams, y: f64, v: f64, a: f64, rate: f64) -> bool {
        let k1 = if self.high { prm.k11 } else { prm.k21 };
        damping_branch(v, a, (prm.f1 - k1 * y) * rate, self.plant.state().inflating)
    }
}

/// `value` where it is not zero, else the smallest positive or negative number: an event
/// indicator that is never zero, so that its sign alone tells the branch.
fn signed(value: f64, positive_at_zero: bool) -> f64 {
    match (value == 0.0, positive_at_zero) {
        (false, _) => value,
        (true, true) => f64::MIN_POSITIVE,
        (true, false) => -f64::MIN_POSITIVE,
    }
}

impl Model for PamPlant {
    const INFO: &'static ModelInfo = &INFO;
    /// The integrator steps from its state and the inputs.
    const STEP_READS_OUTPUTS: bool = false;

    fn new() -> Self {
        PamPlant {
            plant: Plant::new(PlantParams::NOMINAL, 0.0, 0.0),
            high: false,
        }
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        self.plant = build(values)?;
        self.write_outputs(values);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        self.plant = build(values)?;
        let p = self.plant.params();
        log.info(&format!(
            "PamPlant: M = {} kg, tau_p = {} s, pressure {}..{} Pa, start y = {} m at p = {} Pa",
            p.mass(),
            p.tau_p,
            p.p_min,
            p.p_max,
            self.plant.y(),
            self.plant.p()
        ));
        self.write_outputs(values);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        self.write_outputs(values);
        Ok(())
    }

    /// A step the integrator would take less accurately than its stiffness bound asks is refused
    /// before it changes anything (`Plant::check_step`), with the longest step that would do.
    fn do_step(&mut self, values: &mut Values, _time: f64, step: f64) -> Result<(), ModelError> {
        let p_cmd = values.real(vr::p_cmd);
        self.plant
            .check_step(p_cmd, step)
            .map_err(|e| ModelError::new(e.to_string()))?;
        self.plant.step(p_cmd, values.real(vr::F_ext), step);
        Ok(())
    }

    /// The integrator's state; the parameters are variable values, read again on restore.
    fn save(&self, out: &mut StateWriter) {
        let s = self.plant.state();
        out.f64(s.y);
        out.f64(s.v);
        out.f64(s.p);
        out.bool(s.inflating);
        out.bool(self.high);
    }

    fn restore(&mut self, values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        let state = PlantState {
            y: input.f64("y")?,
            v: input.f64("v")?,
            p: input.f64("p")?,
            inflating: input.bool("inflating")?,
        };
        self.high = input.bool("spring branch")?;
        self.plant = Plant::new(read_setup(values).params, state.y, state.v);
        self.plant.set_state(state);
        Ok(())
    }

    fn enter_model_exchange(&mut self, _values: &mut Values, _log: &Log) -> Result<(), ModelError> {
        let prm = self.plant.params();
        if prm.damping_rule == DampingRule::PressureRate && prm.tau_p == 0.0 {
            return Err(ModelError::new(
                "damping_rule = 1 (damping branch by the sign of dp/dt) needs tau_p > 0 in Model \
                 Exchange: without a lag dp/dt is the derivative of the input p_cmd, which Model \
                 Exchange does not give; set tau_p > 0 or damping_rule = 0",
            ));
        }
        Ok(())
    }

    fn evaluate(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        let p = self.pressure(values);
        self.evaluate_at(values, p);
        Ok(())
    }

    /// The branches the state at the event selects, the signs of the event indicators: the spring
    /// by p > p0, the damping by the rule in force (`pam_model::damping_branch` at a reversal,
    /// the sign of dp/dt under the pressure-rate rule, unchanged while it is 0).
    fn update_discrete_states(
        &mut self,
        values: &mut Values,
        time: f64,
        log: &Log,
    ) -> Result<EventUpdate, ModelError> {
        let prm = *self.plant.params();
        let p = self.pressure(values);
        let target = prm.saturate(values.real(vr::p_cmd));
        let rate = values.real(vr::p_lag_rate);
        let high = p > prm.p0;
        let (y, v, f_ext) = (
            values.real(vr::y),
            values.real(vr::v),
            values.real(vr::F_ext),
        );
        let mut state = self.plant.state();
        let was_high = std::mem::replace(&mut self.high, high);
        let inflating = match prm.damping_rule {
            DampingRule::VelocitySign => {
                let a = prm.acceleration(y, v, p, f_ext, high, state.inflating);
                self.velocity_branch(&prm, y, v, a, rate)
            }
            DampingRule::PressureRate if target != values.real(vr::p_lag) => {
                target > values.real(vr::p_lag)
            }
            DampingRule::PressureRate => state.inflating,
        };
        if high != was_high || inflating != state.inflating {
            log.info(&format!(
                "event at t = {time}: spring branch {}, damping branch {}",
                if high { "K1 (p > p0)" } else { "K2 (p <= p0)" },
                if inflating { "inflation" } else { "deflation" }
            ));
        }
        state.inflating = inflating;
        self.plant.set_state(state);
        Ok(EventUpdate::default())
    }
}

fmi2_export::export_fmu!(PamPlant);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<PamPlant>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/PamPlant.xml"
        ));
    }

    #[test]
    fn table_defaults_are_the_model_defaults() {
        let values = Values::from_table(&VARIABLES);
        assert_eq!(read_setup(&values), Setup::NOMINAL);
    }

    #[test]
    fn a_step_too_long_for_the_integrator_fails_before_it_changes_anything() {
        // A microgram on the rig's 30 ms lag (the plant model's tests give the figures): a 1 s
        // step would need about 5e8 sub-steps, a 1 ms one keeps to the bound.
        let mut values = Values::from_table(&VARIABLES);
        values.set_real(vr::m0, 1e-9);
        values.set_real(vr::load, 0.0);
        values.set_real(vr::tau_p, 0.03);
        values.set_real(vr::p_cmd, 300e3);
        let mut plant = PamPlant::new();
        plant.plant = build(&values).unwrap();
        let before = plant.plant.state();
        let err = plant.do_step(&mut values, 0.0, 1.0).unwrap_err();
        assert!(err.message.contains("sub-steps"), "{}", err.message);
        assert!(
            err.message.contains("take steps of at most"),
            "{}",
            err.message
        );
        assert_eq!(plant.plant.state(), before);
        assert!(plant.do_step(&mut values, 0.0, 1e-3).is_ok());
        assert_ne!(plant.plant.state(), before);
    }
}
