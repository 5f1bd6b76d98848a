//! The T-S control law of eq 18 (as docs/paper-reading.md reads it) and the nonlinear disturbance observer of
//! eqs 25-27. Both run per communication step without allocation.

use pam_model::PlantParams;

use crate::ControlError;
use crate::fuzzy::{FuzzyDesign, FuzzySubsystem, Scheduling, Subsystem, SubsystemModel};
use crate::lmi::{SubsystemGains, synthesize_all, synthesize_theorem1};
use crate::paper;

/// How the law inverts the input gain `f`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Inversion {
    /// The paper's fuzzy blend `sum_k w_k f_k` of the vertices.
    #[default]
    FuzzyBlend,
    /// The exact `f(x1, x2)` of the scheduled subsystem (beyond the paper): removes the blend's
    /// modelling error; falls back to the blend where `f` is not positive.
    ExactPremise,
}

/// Reference sample `X_r`, `x_r'` and `x_r''` at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ReferenceSample {
    /// `x_r` \[m\].
    pub y: f64,
    /// `x_r'` [m/s].
    pub v: f64,
    /// `x_r''` [m/s²].
    pub a: f64,
}

/// What the law computed at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawOutput {
    /// Pressure command after saturation \[Pa\]: the applied `u`.
    pub u: f64,
    /// Pressure command before saturation \[Pa\].
    pub u_unsaturated: f64,
    /// The scheduled subsystem.
    pub subsystem: Subsystem,
    /// Membership degrees of the measured premise.
    pub weights: [f64; 3],
    /// The premise `f(x1, x2)` at the measured state [m/(s² Pa)].
    pub premise: f64,
}

/// The T-S (PDC) controller: the fuzzy model, its gains and the pressure limits.
#[derive(Clone, Debug, PartialEq)]
pub struct TsLaw {
    params: PlantParams,
    subsystems: [FuzzySubsystem; 4],
    gains: [SubsystemGains; 4],
    inversion: Inversion,
    scheduling: Scheduling,
}

/// Where the law's feedback gains come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainDesign {
    /// LMIs with decay rate `alpha` [1/s] and minimum effort (the default design).
    MinimumEffort {
        /// Decay rate [1/s].
        alpha: f64,
    },
    /// Theorem 1 as printed: feasibility of (28)-(30), no decay rate, no objective.
    Theorem1,
    /// The paper's Tables II and III as printed, in this crate's sign convention
    /// ([`paper::printed_gains`]), with its printed `P_i` as the Lyapunov matrices.
    Printed,
}

impl TsLaw {
    /// Designs the controller for the model `params` (its `load` is what the controller
    /// believes): f ranges along the design's reference, gains by LMIs with decay `alpha`.
    pub fn design(
        params: &PlantParams,
        design: &FuzzyDesign,
        alpha: f64,
        inversion: Inversion,
    ) -> Result<Self, ControlError> {
        Self::design_with(
            params,
            design,
            GainDesign::MinimumEffort { alpha },
            inversion,
        )
    }

    /// Designs the controller for the model `params` with gains from `gains`.
    pub fn design_with(
        params: &PlantParams,
        design: &FuzzyDesign,
        gains: GainDesign,
        inversion: Inversion,
    ) -> Result<Self, ControlError> {
        params
            .validate()
            .map_err(|e| ControlError::InvalidModel(e.to_string()))?;
        if params.p_max.is_nan() || params.p_max <= params.p_min {
            return Err(ControlError::InvalidDesign {
                name: "p_max",
                value: params.p_max,
            });
        }
        let subsystems = FuzzySubsystem::all(params, design)?;
        let gains = match gains {
            GainDesign::MinimumEffort { alpha } => synthesize_all(&subsystems, alpha)?,
            GainDesign::Theorem1 => {
                let mut out = Vec::with_capacity(4);
                for sub in &subsystems {
                    out.push(synthesize_theorem1(sub)?);
                }
                [out[0], out[1], out[2], out[3]]
            }
            GainDesign::Printed => {
                let checks = paper::check_printed(&subsystems);
                std::array::from_fn(|i| SubsystemGains {
                    subsystem: subsystems[i].model.subsystem,
                    h: paper::printed_gains()[i],
                    p: paper::PRINTED_P[i],
                    effort: f64::NAN,
                    status: clarabel::solver::SolverStatus::Unsolved,
                    iterations: 0,
                    check: checks[i],
                })
            }
        };
        Ok(Self {
            params: *params,
            subsystems,
            gains,
            inversion,
            scheduling: Scheduling::Reference,
        })
    }

    /// The same law scheduled on `scheduling`.
    pub fn with_scheduling(mut self, scheduling: Scheduling) -> Self {
        self.scheduling = scheduling;
        self
    }

    /// The four fuzzy subsystems (index = number - 1).
    pub fn subsystems(&self) -> &[FuzzySubsystem; 4] {
        &self.subsystems
    }

    /// The four synthesised gains (index = number - 1).
    pub fn gains(&self) -> &[SubsystemGains; 4] {
        &self.gains
    }

    /// The coefficients of `subsystem`, for the observer.
    pub fn model(&self, subsystem: Subsystem) -> &SubsystemModel {
        &self.subsystems[subsystem.index()].model
    }

    /// Eq 18, second row, with `eta = F0/M - g + d_hat`:
    /// `u = [x_r'' + (K0 x_r + B0 x_r')/M - eta] / (sum_g w_g f_g) + H E`, `E = X_r - X`,
    /// saturated to `[p_min, p_max]`. `d_hat = 0` gives the plain T-S controller.
    pub fn evaluate(&self, r: &ReferenceSample, x1: f64, x2: f64, d_hat: f64) -> LawOutput {
        let p = match self.scheduling {
            Scheduling::MeasuredPressure => self.params.holding_pressure(0.0),
            _ => f64::NAN,
        };
        self.evaluate_with_pressure(r, x1, x2, p, d_hat)
    }

    /// [`TsLaw::evaluate`] with a measured chamber pressure `p` \[Pa\] for
    /// [`Scheduling::MeasuredPressure`] (the other schedulings ignore it). [`TsLaw::evaluate`]
    /// passes the model's holding pressure at `y = 0`.
    pub fn evaluate_with_pressure(
        &self,
        r: &ReferenceSample,
        x1: f64,
        x2: f64,
        p: f64,
        d_hat: f64,
    ) -> LawOutput {
        let subsystem =
            Subsystem::schedule_by(self.scheduling, &self.params, (r.y, r.v), (x1, x2), p);
        let sub = &self.subsystems[subsystem.index()];
        let m = &sub.model;
        let premise = m.premise(x1, x2);
        let weights = sub.memberships.weights(premise);
        let blend = sub.memberships.blend(&weights);
        let gain = match self.inversion {
            Inversion::ExactPremise if premise > 0.0 => premise,
            _ => blend,
        };
        let eta = m.f0 / m.mass - m.g + d_hat;
        let feedforward = (r.a + (m.k0 * r.y + m.b0 * r.v) / m.mass - eta) / gain;
        let h = self.gains[subsystem.index()].h;
        let u_unsaturated = feedforward + h[0] * (r.y - x1) + h[1] * (r.v - x2);
        LawOutput {
            u: u_unsaturated.clamp(self.params.p_min, self.params.p_max),
            u_unsaturated,
            subsystem,
            weights,
            premise,
        }
    }
}

/// The nonlinear disturbance observer (eqs 25-27): `d_hat = z + c1 x1 + c2 x2`,
/// `z' = -c1 x2 - c2 (a(X) + b(X) u + d_hat)`, so that `d_tilde' = -c2 d_tilde`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceObserver {
    c1: f64,
    c2: f64,
    z: f64,
}

impl DisturbanceObserver {
    /// An observer with `d_hat(0) = 0` at the state `(x1, x2)`; `c2 > 0` (eq 30) [1/s].
    pub fn new(c1: f64, c2: f64, x1: f64, x2: f64) -> Result<Self, ControlError> {
        if !(c2.is_finite() && c2 > 0.0) {
            return Err(ControlError::InvalidDesign {
                name: "c2",
                value: c2,
            });
        }
        if !c1.is_finite() {
            return Err(ControlError::InvalidDesign {
                name: "c1",
                value: c1,
            });
        }
        Ok(Self {
            c1,
            c2,
            z: -(c1 * x1 + c2 * x2),
        })
    }

    /// The estimate `d_hat` at the measured state [m/s²].
    pub fn estimate(&self, x1: f64, x2: f64) -> f64 {
        self.z + self.c1 * x1 + self.c2 * x2
    }

    /// One forward-Euler step of `z` over `h` \[s\] from the state `(x1, x2)` at the start of the
    /// step, with the subsystem's exact `a`, `b` (eqs 23-24) and the applied (saturated) `u`.
    pub fn advance(&mut self, model: &SubsystemModel, x1: f64, x2: f64, u: f64, h: f64) {
        let d_hat = self.estimate(x1, x2);
        let z_dot =
            -self.c1 * x2 - self.c2 * (model.drift(x1, x2) + model.premise(x1, x2) * u + d_hat);
        self.z += h * z_dot;
    }

    /// Checks that a forward-Euler step of `h` \[s\] keeps the observer stable. The estimation
    /// error obeys `d_tilde(n+1) = (1 - c2 h) d_tilde(n)` for a slowly varying disturbance, so
    /// the error decays only while `0 < c2 h < 2` (monotonically while `c2 h <= 1`).
    pub fn check_step(&self, h: f64) -> Result<(), ControlError> {
        if self.c2 * h < 2.0 {
            Ok(())
        } else {
            Err(ControlError::UnstableObserver {
                c2: self.c2,
                step: h,
            })
        }
    }

    /// The observer's internal state `z`, for FMU state snapshots.
    pub fn z(&self) -> f64 {
        self.z
    }

    /// Restores `z` from a snapshot.
    pub fn set_z(&mut self, z: f64) {
        self.z = z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pam_model::Reference;

    fn paper_law(inversion: Inversion) -> TsLaw {
        let params = PlantParams::default();
        TsLaw::design(
            &params,
            &FuzzyDesign::paper(Reference::default()),
            20.0,
            inversion,
        )
        .unwrap()
    }

    /// Eq 18 with the exact premise and `d_hat = d`: the model's error dynamics become
    /// `E'' = -(K0 e1 + B0 e2)/M - f H E` exactly (the second row of `(A - B H) E`).
    #[test]
    fn exact_inversion_gives_linear_error_dynamics() {
        let law = paper_law(Inversion::ExactPremise);
        let d = 0.37;
        let r = ReferenceSample {
            y: 0.011,
            v: 0.012,
            a: -0.02,
        };
        let (x1, x2) = (0.0105, 0.0118);
        let out = law.evaluate(&r, x1, x2, d);
        assert_eq!(out.u, out.u_unsaturated, "not saturated here");
        let m = law.model(out.subsystem);
        let x2_dot = m.drift(x1, x2) + m.premise(x1, x2) * out.u + d;
        let (e1, e2) = (r.y - x1, r.v - x2);
        let h = law.gains()[out.subsystem.index()].h;
        let expected =
            -(m.k0 * e1 + m.b0 * e2) / m.mass - m.premise(x1, x2) * (h[0] * e1 + h[1] * e2);
        let got = r.a - x2_dot;
        assert!(
            (got - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "{got} vs {expected}"
        );
    }

    /// On the reference with `d_hat = 0` the command is the model's holding-plus-motion pressure:
    /// `x_r'' = a(X_r) + f(X_r) u` when `f` is inverted exactly.
    #[test]
    fn feedforward_tracks_the_reference_exactly() {
        let law = paper_law(Inversion::ExactPremise);
        let reference = Reference::default();
        for j in 0..40 {
            let (y, v, a) = reference.eval(0.1 * f64::from(j));
            let out = law.evaluate(&ReferenceSample { y, v, a }, y, v, 0.0);
            let m = law.model(out.subsystem);
            let accel = m.drift(y, v) + m.premise(y, v) * out.u;
            assert!(
                (accel - a).abs() < 1e-9,
                "t = {}: {accel} vs {a}",
                0.1 * f64::from(j)
            );
        }
        // At rest at y = 0 this is the holding pressure of docs/paper-reading.md, 30 304.29 Pa.
        let out = law.evaluate(&ReferenceSample::default(), 0.0, 0.0, 0.0);
        assert!((out.u - 30_304.29).abs() < 0.01, "{}", out.u);
    }

    /// In deflation (v_ref < 0; the inflation subsystem needs almost no feedback) a large error
    /// drives the command to either limit.
    #[test]
    fn command_saturates_to_the_limits() {
        let law = paper_law(Inversion::FuzzyBlend);
        let r = ReferenceSample {
            y: 0.02,
            v: -1e-3,
            a: 0.0,
        };
        let high = law.evaluate(&r, -0.05, 0.0, 0.0);
        assert_eq!(high.u, 700e3);
        assert!(high.u_unsaturated > 700e3);
        let low = law.evaluate(&r, 0.08, 0.0, 0.0);
        assert_eq!(low.u, 0.0);
    }

    /// With a plant stepped by forward Euler, the observer's discrete error obeys
    /// `d_tilde(n+1) = (1 - c2 h_n) d_tilde(n)` exactly for any sequence of steps h_n: the
    /// observer integrates with the step it is given (eq 37, discretised).
    #[test]
    fn observer_error_decays_at_c2_with_the_given_steps() {
        let law = paper_law(Inversion::FuzzyBlend);
        let m = *law.model(Subsystem::LowDeflation);
        let (c1, c2, d) = (-5000.0, 30.0, 1.7);
        let (mut x1, mut x2) = (0.004, -0.002);
        let mut obs = DisturbanceObserver::new(c1, c2, x1, x2).unwrap();
        let mut expected = d;
        for n in 0..2000_u32 {
            // Steps below 2 M / B20 (1.3e-4 s), where the explicit plant step is stable.
            let h = [1e-4, 5e-5, 2e-5, 1.2e-4][(n % 4) as usize];
            let u = 40e3 + 1e3 * f64::from(n % 7);
            obs.advance(&m, x1, x2, u, h);
            let x2_dot = m.drift(x1, x2) + m.premise(x1, x2) * u + d;
            x1 += h * x2;
            x2 += h * x2_dot;
            expected *= 1.0 - c2 * h;
            let tilde = d - obs.estimate(x1, x2);
            assert!(
                (tilde - expected).abs() < 1e-9,
                "step {n}: {tilde} vs {expected}"
            );
        }
    }

    #[test]
    fn observer_needs_positive_c2() {
        for c2 in [0.0, -1.0, f64::NAN] {
            assert!(matches!(
                DisturbanceObserver::new(-5000.0, c2, 0.0, 0.0),
                Err(ControlError::InvalidDesign { name: "c2", .. })
            ));
        }
    }
}
