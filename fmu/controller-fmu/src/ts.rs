//! The T-S fuzzy (PDC) tracking controller of eq 18 as TsController and NdotsController expose it:
//! the variables both declare, the design read from their parameters, the gain synthesis at the
//! end of initialization and the outputs and calculated parameters it gives.

use fmi2_export::{
    Log, ModelError, StateError, StateReader, StateWriter, Unit, Values, Variable, table,
};
use pam_control::{FuzzyDesign, GainDesign, Inversion, RangeOverride, Scheduling, TsLaw, paper};
use pam_model::PlantParams;

use crate::{Inputs, inputs};

/// The inputs the outputs depend on at the same instant; not `p`, which the law reads one
/// communication point late ([`PressureSample`]).
const INPUTS: &[u32] = &[vr::y_ref, vr::v_ref, vr::a_ref, vr::y, vr::v];
/// The subsystem is scheduled on the reference, the measured state or the sampled `p`, as
/// `schedule` says.
const SCHEDULE_INPUTS: &[u32] = &[vr::y_ref, vr::v_ref, vr::y, vr::v];

/// The outputs, from value reference 5 on.
pub mod outputs {
    use super::{INPUTS, SCHEDULE_INPUTS};
    use pam_control::LawOutput;

    fmi2_export::variables! {
        /// The law's outputs.
        pub const ROWS, mod vr, from crate::inputs::ROWS.len() as u32;
        p_cmd: Real output().unit("Pa").depends_on(INPUTS), "Pressure command u of eq 18, saturated to [p_min, p_max]";
        subsystem: Integer output().depends_on(SCHEDULE_INPUTS),
            "Scheduled subsystem (eq 12, on what schedule selects), numbered as PamPlant's: 2 inflating, 4 deflating \
             below p0 (the paper's trajectory), 1 and 3 above p0";
        w1: Real output().depends_on(SCHEDULE_INPUTS), "Membership degree of the vertex f_min";
        w2: Real output().depends_on(SCHEDULE_INPUTS), "Membership degree of the vertex (f_min + f_max)/2";
        w3: Real output().depends_on(SCHEDULE_INPUTS), "Membership degree of the vertex f_max";
    }

    /// Writes `p_cmd`, `subsystem` and the membership degrees.
    pub fn write(out: &LawOutput, values: &mut fmi2_export::Values) {
        values.set_real(vr::p_cmd, out.u);
        values.set_integer(vr::subsystem, out.subsystem.number());
        for (w, k) in out.weights.iter().zip([vr::w1, vr::w2, vr::w3]) {
            values.set_real(k, *w);
        }
    }
}

/// The controller's plant model, from value reference 10 on.
pub mod block {
    // After the last output, counted from its value reference rather than from the outputs'
    // rows, which depend on the input `p` declared after this block.
    crate::plant_block!(crate::ts::outputs::vr::w3 + 1);
}

/// The design parameters of [`Design`] and the synthesis results, from value reference 26 on.
pub mod design {
    use super::Design;

    fmi2_export::variables! {
        /// Design parameters bound to [`Design`], starting from [`Design::PAPER`]; then the
        /// calculated parameters that [`super::write_design`] fills in.
        pub const ROWS, mod vr, from crate::ts::block::vr::F0 + crate::ts::block::ROWS.len() as u32;
        read pub fn design -> Design = Design::PAPER;
        alpha: Real parameter().unit("1/s").min(0.0), "Decay rate imposed by the LMIs" => alpha;
        sigma_frac: Real parameter().min(0.0), "Gaussian spread as a fraction of f_max - f_min" => fuzzy.sigma_frac;
        range_margin: Real parameter().min(0.0), "Widening of each f range by this fraction of its width on each side"
            => fuzzy.range_margin;
        ref_offset: Real parameter().unit("m"), "Expected reference: mean contraction" => fuzzy.reference.offset;
        ref_amplitude: Real parameter().unit("m").min(0.0), "Expected reference: half the stroke"
            => fuzzy.reference.amplitude;
        ref_freq: Real parameter().unit("Hz").min(0.0), "Expected reference: frequency" => fuzzy.reference.freq;
    f_min1: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_min for subsystem 1 (0 = along the reference)";
    f_min2: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_min for subsystem 2 (0 = along the reference)";
    f_min3: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_min for subsystem 3 (0 = along the reference)";
    f_min4: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_min for subsystem 4 (0 = along the reference)";
    f_max1: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_max for subsystem 1 (0 = along the reference)";
    f_max2: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_max for subsystem 2 (0 = along the reference)";
    f_max3: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_max for subsystem 3 (0 = along the reference)";
    f_max4: Real parameter(0.0).unit("m2/kg").min(0.0), "Override of f_max for subsystem 4 (0 = along the reference)";
    H1_1: Real calculated_parameter().unit("Pa/m"), "Gain of subsystem 1 on the position error";
    H1_2: Real calculated_parameter().unit("Pa.s/m"), "Gain of subsystem 1 on the velocity error";
    H2_1: Real calculated_parameter().unit("Pa/m"), "Gain of subsystem 2 on the position error";
    H2_2: Real calculated_parameter().unit("Pa.s/m"), "Gain of subsystem 2 on the velocity error";
    H3_1: Real calculated_parameter().unit("Pa/m"), "Gain of subsystem 3 on the position error";
    H3_2: Real calculated_parameter().unit("Pa.s/m"), "Gain of subsystem 3 on the velocity error";
    H4_1: Real calculated_parameter().unit("Pa/m"), "Gain of subsystem 4 on the position error";
    H4_2: Real calculated_parameter().unit("Pa.s/m"), "Gain of subsystem 4 on the velocity error";
    decay1: Real calculated_parameter().unit("1/s"), "Certified decay rate of subsystem 1 (slowest vertex)";
    decay2: Real calculated_parameter().unit("1/s"), "Certified decay rate of subsystem 2 (slowest vertex)";
    decay3: Real calculated_parameter().unit("1/s"), "Certified decay rate of subsystem 3 (slowest vertex)";
    decay4: Real calculated_parameter().unit("1/s"), "Certified decay rate of subsystem 4 (slowest vertex)";
    f_lo1: Real calculated_parameter().unit("m2/kg"), "f_min in use for subsystem 1";
    f_lo2: Real calculated_parameter().unit("m2/kg"), "f_min in use for subsystem 2";
    f_lo3: Real calculated_parameter().unit("m2/kg"), "f_min in use for subsystem 3";
    f_lo4: Real calculated_parameter().unit("m2/kg"), "f_min in use for subsystem 4";
    f_hi1: Real calculated_parameter().unit("m2/kg"), "f_max in use for subsystem 1";
    f_hi2: Real calculated_parameter().unit("m2/kg"), "f_max in use for subsystem 2";
    f_hi3: Real calculated_parameter().unit("m2/kg"), "f_max in use for subsystem 3";
    f_hi4: Real calculated_parameter().unit("m2/kg"), "f_max in use for subsystem 4";
    P1_11: Real calculated_parameter().unit("1/m2"), "Lyapunov matrix P = Q^-1 of subsystem 1, entry 11 (V = E' P E, E = (e, e') in m, m/s)";
    P1_12: Real calculated_parameter().unit("s/m2"), "Lyapunov matrix P = Q^-1 of subsystem 1, entry 12 (V = E' P E, E = (e, e') in m, m/s)";
    P1_22: Real calculated_parameter().unit("s2/m2"), "Lyapunov matrix P = Q^-1 of subsystem 1, entry 22 (V = E' P E, E = (e, e') in m, m/s)";
    P2_11: Real calculated_parameter().unit("1/m2"), "Lyapunov matrix P of subsystem 2, entry 11 (V = E' P E, E = (e, e') in m, m/s)";
    P2_12: Real calculated_parameter().unit("s/m2"), "Lyapunov matrix P of subsystem 2, entry 12 (V = E' P E, E = (e, e') in m, m/s)";
    P2_22: Real calculated_parameter().unit("s2/m2"), "Lyapunov matrix P of subsystem 2, entry 22 (V = E' P E, E = (e, e') in m, m/s)";
    P3_11: Real calculated_parameter().unit("1/m2"), "Lyapunov matrix P of subsystem 3, entry 11 (V = E' P E, E = (e, e') in m, m/s)";
    P3_12: Real calculated_parameter().unit("s/m2"), "Lyapunov matrix P of subsystem 3, entry 12 (V = E' P E, E = (e, e') in m, m/s)";
    P3_22: Real calculated_parameter().unit("s2/m2"), "Lyapunov matrix P of subsystem 3, entry 22 (V = E' P E, E = (e, e') in m, m/s)";
    P4_11: Real calculated_parameter().unit("1/m2"), "Lyapunov matrix P of subsystem 4, entry 11 (V = E' P E, E = (e, e') in m, m/s)";
    P4_12: Real calculated_parameter().unit("s/m2"), "Lyapunov matrix P of subsystem 4, entry 12 (V = E' P E, E = (e, e') in m, m/s)";
    P4_22: Real calculated_parameter().unit("s2/m2"), "Lyapunov matrix P of subsystem 4, entry 22 (V = E' P E, E = (e, e') in m, m/s)";
        gain_source: Integer parameter().min(0.0).max(1.0),
            "Where the gains come from: 0 the LMI synthesis that lmi_problem selects, 1 the paper's Tables II and III \
             as printed, entering u = ... + H E as H = -H_printed (docs/paper-reading.md, Controllers)" => gain_source;
        lmi_problem: Integer parameter().min(0.0).max(1.0),
            "LMI problem of the synthesis: 0 decay rate alpha with minimum effort, 1 Theorem 1 as printed \
             (feasibility of (28)-(30), no decay rate, no objective)" => lmi_problem;
        schedule: Integer parameter().min(0.0).max(2.0),
            "What the subsystem switch is scheduled on: 0 the reference (inflation while v_ref >= 0, spring branch \
             from the holding pressure at y_ref), 1 the measured state (the sign of v, the holding pressure at y), \
             2 the damping branch from the reference and the spring branch from the measured pressure p" => schedule;
        p: Real input(pam_model::PlantParams::NOMINAL.holding_pressure(0.0)).unit("Pa"),
            "Measured chamber pressure (gauge), used only with schedule = 2, one communication step late: the law at a \
             communication point schedules on the p of the point before (in initialization on the p set there), as a \
             rig's sampled sensor gives it, so no output depends on p at the same instant and a loop through the \
             plant's pressure is no algebraic loop; the start value is the nominal model's holding pressure at y = 0, \
             below p0, so an unconnected p schedules as the reference does";
        paper_P1_eig: Real calculated_parameter(),
            "Largest eigenvalue over the vertices of (A - B H)' P + P (A - B H) (eq 40) for the paper's printed P1 and \
             H1 on this model's subsystem 1, P in units of (0.01 m)^2: negative where the printed design is feasible";
        paper_P2_eig: Real calculated_parameter(), "As paper_P1_eig for the printed P2, H2 on subsystem 2";
        paper_P3_eig: Real calculated_parameter(), "As paper_P1_eig for the printed P3, H3 on subsystem 3";
        paper_P4_eig: Real calculated_parameter(), "As paper_P1_eig for the printed P4, H4 on subsystem 4";
    }
}

/// Value references of every variable of [`VARIABLES`], named as the variables.
pub mod vr {
    pub use super::block::vr::*;
    pub use super::design::vr::*;
    pub use super::outputs::vr::*;
    pub use crate::inputs::vr::*;
}

/// Rows of [`VARIABLES`]; NdotsController's own variables follow from this value reference on.
pub const ROWS: usize =
    inputs::ROWS.len() + outputs::ROWS.len() + block::ROWS.len() + design::ROWS.len();

/// The signals, the controller's model, the design parameters and the synthesis results.
pub const VARIABLES: [Variable; ROWS] =
    table(&[&inputs::ROWS, &outputs::ROWS, &block::ROWS, &design::ROWS]);

/// Units of the Lyapunov matrices, beyond the layer's SI units.
pub const EXTRA_UNITS: &[Unit] = &[
    Unit {
        name: "1/m2",
        kg: 0,
        m: -2,
        s: 0,
    },
    Unit {
        name: "s/m2",
        kg: 0,
        m: -2,
        s: 1,
    },
    Unit {
        name: "s2/m2",
        kg: 0,
        m: -2,
        s: 2,
    },
];

/// Everything the synthesis depends on but the inversion, as read from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    /// The controller's plant model.
    pub params: PlantParams,
    /// Expected reference, spreads and ranges of the fuzzy model.
    pub fuzzy: FuzzyDesign,
    /// Decay rate the LMIs impose [1/s].
    pub alpha: f64,
    /// The parameter `gain_source`: 0 the LMI synthesis, 1 the printed gains.
    pub gain_source: i32,
    /// The parameter `lmi_problem`: 0 minimum effort with decay `alpha`, 1 Theorem 1 as printed.
    pub lmi_problem: i32,
    /// The parameter `schedule`: [`Scheduling::from_index`].
    pub schedule: i32,
}

/// A zero override means "computed along the reference" (f is positive wherever the law can use
/// it, so zero is never a valid end).
fn given(v: f64) -> Option<f64> {
    (v > 0.0).then_some(v)
}

impl Design {
    /// The paper's design (docs/paper-reading.md, "Controllers"): Table I, the paper's reference,
    /// spreads and margins, alpha = 20 1/s.
    pub const PAPER: Design = Design {
        params: PlantParams::NOMINAL,
        fuzzy: FuzzyDesign::PAPER,
        alpha: 20.0,
        gain_source: 0,
        lmi_problem: 0,
        schedule: 0,
    };

    /// The gain design that `gain_source`, `lmi_problem` and `alpha` select (the layer keeps the
    /// indices in their declared ranges).
    pub fn gain_design(&self) -> GainDesign {
        match (self.gain_source, self.lmi_problem) {
            (1, _) => GainDesign::Printed,
            (_, 1) => GainDesign::Theorem1,
            _ => GainDesign::MinimumEffort { alpha: self.alpha },
        }
    }

    /// The scheduling that `schedule` selects.
    pub fn scheduling(&self) -> Scheduling {
        Scheduling::from_index(self.schedule).unwrap_or_default()
    }

    /// Reads the design from the parameters: the declared fields, the model block and the range
    /// overrides, whose zero means "none".
    pub fn from_values(values: &Values) -> Self {
        let mut d = design::design(values);
        d.params = block::plant(values);
        let f_min = [vr::f_min1, vr::f_min2, vr::f_min3, vr::f_min4];
        let f_max = [vr::f_max1, vr::f_max2, vr::f_max3, vr::f_max4];
        d.fuzzy.overrides = std::array::from_fn(|i| RangeOverride {
            f_min: given(values.real(f_min[i])),
            f_max: given(values.real(f_max[i])),
        });
        d
    }

    /// Designs the law for `inversion` with the gains and the scheduling the parameters select;
    /// `model` names the FMU in the message.
    pub fn synthesize(&self, inversion: Inversion, model: &str) -> Result<TsLaw, ModelError> {
        TsLaw::design_with(&self.params, &self.fuzzy, self.gain_design(), inversion)
            .map(|law| law.with_scheduling(self.scheduling()))
            .map_err(|e| ModelError::new(format!("{model}: gain synthesis failed: {e}")))
    }
}

/// A controller's design: what its law is synthesised from.
pub trait LawDesign: Copy + PartialEq {
    /// Model identifier, for messages.
    const MODEL: &'static str;

    /// Reads the design from the parameters.
    fn from_values(values: &Values) -> Self;

    /// Synthesises the law; deterministic, so the same design gives the same gains bit for bit.
    fn synthesize(&self) -> Result<TsLaw, ModelError>;
}

/// A design and the law synthesised from it, once there is one; and the law of before the last
/// reset, kept for a design that comes back.
#[derive(Clone, Debug)]
pub struct Synthesis<D> {
    current: Option<(D, TsLaw)>,
    kept: Option<(D, TsLaw)>,
    /// Read from a serialized FMU state that had a law: the law is found or made when the state
    /// is restored into an instance ([`Synthesis::adopt`]), where that instance's laws can serve.
    /// Never set in an instance's own model.
    pending: bool,
}

impl<D: LawDesign> Synthesis<D> {
    /// No design yet.
    pub const fn new() -> Self {
        Synthesis {
            current: None,
            kept: None,
            pending: false,
        }
    }

    /// The law for the parameters in `values`, re-synthesised only when they differ from those
    /// of the law in use, and of the law kept from before a reset: the synthesis is
    /// deterministic, so a law kept for an equal design is the one a new synthesis would give,
    /// bit for bit. On failure there is no law in use.
    pub fn law_for(&mut self, values: &Values) -> Result<(&D, &TsLaw), ModelError> {
        let design = D::from_values(values);
        let same = |kept: &mut Option<(D, TsLaw)>| kept.take_if(|(d, _)| *d == design);
        let found = same(&mut self.current).or_else(|| same(&mut self.kept));
        let current = match found {
            Some(current) => current,
            None => match design.synthesize() {
                Ok(law) => (design, law),
                Err(e) => {
                    self.reset();
                    return Err(e);
                }
            },
        };
        let (design, law) = self.current.insert(current);
        Ok((design, law))
    }

    /// Back to no design (`fmi2Reset`), keeping the law for [`Synthesis::law_for`]: a sweep that
    /// resets an instance and initializes it with the same design again does not synthesise.
    pub fn reset(&mut self) {
        if let Some(current) = self.current.take() {
            self.kept = Some(current);
        }
    }

    /// The design and its law; an error before initialization has ended.
    pub fn get(&self) -> Result<(&D, &TsLaw), ModelError> {
        self.current
            .as_ref()
            .map(|(d, law)| (d, law))
            .ok_or_else(|| ModelError::new(format!("{}: no gains", D::MODEL)))
    }

    /// Writes whether there is a law; its design is in the variable values.
    pub fn save(&self, out: &mut StateWriter) {
        out.bool(self.current.is_some() || self.pending);
    }

    /// Reads back what [`Synthesis::save`] wrote, into a new model. No law is synthesised here:
    /// a state whose law is in use gets it when it is restored into an instance
    /// ([`Synthesis::adopt`]), so `fmi2DeSerializeFMUstate` costs no LMI solve, and a state
    /// serialized again gives the same bytes.
    pub fn restore(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.pending = input.bool("design present")?;
        Ok(())
    }

    /// Whether the state read by [`Synthesis::restore`] has a law in use (its design is in the
    /// restored values).
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// Takes over the synthesis of an FMU state being restored into this instance, whose
    /// restored parameters are in `values`. A state taken from an instance brings its law; a
    /// deserialized one whose law is in use gets the law in use or kept here when its design is
    /// the same (a state restored into the instance it came from), else a new synthesis. Once
    /// initialization has ended those are the parameters the law was made from, so the law is
    /// the same bit for bit. Before, or in the error state after a failed initialization, the
    /// parameters may have changed since the last synthesis, and their design may fail: then the
    /// error is returned and nothing has changed, for the model to decide.
    pub fn adopt(&mut self, state: &Self, values: &Values) -> Result<(), ModelError> {
        if !state.pending {
            if state.current.is_none() && state.kept.is_none() {
                // A deserialized state with no law: this instance keeps its own for later.
                self.reset();
            } else {
                self.clone_from(state);
            }
            return Ok(());
        }
        let design = D::from_values(values);
        let is_for = |slot: &Option<(D, TsLaw)>| slot.as_ref().is_some_and(|(d, _)| *d == design);
        if is_for(&self.current) {
            return Ok(());
        }
        if is_for(&self.kept) {
            std::mem::swap(&mut self.current, &mut self.kept);
        } else {
            let law = design.synthesize()?;
            if let Some(current) = self.current.replace((design, law)) {
                self.kept = Some(current);
            }
        }
        Ok(())
    }
}

impl<D: LawDesign> Default for Synthesis<D> {
    fn default() -> Self {
        Self::new()
    }
}

/// Writes the gains, decay rates, ranges and Lyapunov matrices as calculated parameters.
pub fn write_design(law: &TsLaw, values: &mut Values) {
    let h = [
        [vr::H1_1, vr::H1_2],
        [vr::H2_1, vr::H2_2],
        [vr::H3_1, vr::H3_2],
        [vr::H4_1, vr::H4_2],
    ];
    let decay = [vr::decay1, vr::decay2, vr::decay3, vr::decay4];
    let f_lo = [vr::f_lo1, vr::f_lo2, vr::f_lo3, vr::f_lo4];
    let f_hi = [vr::f_hi1, vr::f_hi2, vr::f_hi3, vr::f_hi4];
    let p = [
        [vr::P1_11, vr::P1_12, vr::P1_22],
        [vr::P2_11, vr::P2_12, vr::P2_22],
        [vr::P3_11, vr::P3_12, vr::P3_22],
        [vr::P4_11, vr::P4_12, vr::P4_22],
    ];
    for (i, (g, sub)) in law.gains().iter().zip(law.subsystems().iter()).enumerate() {
        values.set_real(h[i][0], g.h[0]);
        values.set_real(h[i][1], g.h[1]);
        values.set_real(decay[i], g.check.min_decay_rate);
        values.set_real(f_lo[i], sub.range.f_min);
        values.set_real(f_hi[i], sub.range.f_max);
        values.set_real(p[i][0], g.p[0][0]);
        values.set_real(p[i][1], g.p[0][1]);
        values.set_real(p[i][2], g.p[1][1]);
    }
    let paper_eig = [
        vr::paper_P1_eig,
        vr::paper_P2_eig,
        vr::paper_P3_eig,
        vr::paper_P4_eig,
    ];
    for (k, check) in paper_eig.iter().zip(paper::check_printed(law.subsystems())) {
        values.set_real(*k, check.max_lyapunov_eigenvalue);
    }
}

/// The measured pressure the law schedules on: the input `p` as it was when the last step began
/// (in initialization, as it is). A sampled-data law reads its sensors at one communication
/// point and commands at the next, so `p_cmd` does not depend on `p` at the same instant: a
/// loop that feeds the plant's pressure back (which depends on `p_cmd` where the plant has no
/// pressure lag) stays free of algebraic loops in every master.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureSample(f64);

impl PressureSample {
    /// The start value of `p`.
    pub fn new() -> Self {
        PressureSample(pam_model::PlantParams::NOMINAL.holding_pressure(0.0))
    }

    /// Takes the value of `p` in `values`.
    pub fn take(&mut self, values: &Values) {
        self.0 = values.real(vr::p);
    }

    /// Writes the sample into an FMU state.
    pub fn save(&self, out: &mut StateWriter) {
        out.f64(self.0);
    }

    /// Reads back what [`PressureSample::save`] wrote.
    pub fn restore(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.0 = input.f64("pressure sample")?;
        Ok(())
    }
}

impl Default for PressureSample {
    fn default() -> Self {
        Self::new()
    }
}

/// Evaluates the law at the inputs with the disturbance estimate `d_hat` and the pressure
/// sample, and writes `p_cmd`, `subsystem` and the membership degrees.
pub fn write_outputs(law: &TsLaw, d_hat: f64, pressure: &PressureSample, values: &mut Values) {
    let Inputs { reference, y, v } = inputs::inputs(values);
    outputs::write(
        &law.evaluate_with_pressure(&reference, y, v, pressure.0, d_hat),
        values,
    );
}

/// Logs the design's choices and each subsystem's gains, Lyapunov matrix, certified decay rate
/// and solver outcome.
pub fn log_gains(log: &Log, model: &str, law: &TsLaw, design: &Design) {
    let alpha = design.alpha;
    log.info(&format!(
        "{model}: gains {:?}, scheduling {:?}",
        design.gain_design(),
        design.scheduling()
    ));
    for g in law.gains() {
        log.info(&format!(
            "{model}: subsystem {}: H = [{:e} Pa/m, {:e} Pa s/m], P = [[{:e}, {:e}], [{:e}, {:e}]], \
             decay rate {} 1/s (alpha = {}), LMI solver {:?} in {} iterations",
            g.subsystem.number(),
            g.h[0],
            g.h[1],
            g.p[0][0],
            g.p[0][1],
            g.p[1][0],
            g.p[1][1],
            g.check.min_decay_rate,
            alpha,
            g.status,
            g.iterations
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_defaults_are_the_paper_design() {
        let d = Design::from_values(&Values::from_table(&VARIABLES));
        assert_eq!(d, Design::PAPER);
        assert_eq!(
            (vr::p_cmd, vr::F0, vr::alpha, vr::P4_22, ROWS),
            (5, 10, 26, 71, 80)
        );
        assert_eq!(
            (vr::gain_source, vr::lmi_problem, vr::schedule, vr::p),
            (72, 73, 74, 75)
        );
    }
}
