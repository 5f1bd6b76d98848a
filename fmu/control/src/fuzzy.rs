//! The switched T-S fuzzy model of the PAM (eqs 12-14 as docs/paper-reading.md reads them): four linear subsystems,
//! each blended over three vertices of the input gain `f` by normalised Gaussian memberships.

use pam_model::{PlantParams, Reference};

use crate::ControlError;

/// The four subsystems of the switch model (eq 12), numbered as the paper numbers them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Subsystem {
    /// 1: inflation (`B10`, `B11`) on the high-pressure spring branch (`K10`, `K11`, p > p0).
    HighInflation,
    /// 2: inflation on the low-pressure spring branch (`K20`, `K21`).
    LowInflation,
    /// 3: deflation (`B20`, `B21`) on the high-pressure spring branch.
    HighDeflation,
    /// 4: deflation on the low-pressure spring branch.
    LowDeflation,
}

impl Subsystem {
    /// All four, in the paper's order.
    pub const ALL: [Subsystem; 4] = [
        Subsystem::HighInflation,
        Subsystem::LowInflation,
        Subsystem::HighDeflation,
        Subsystem::LowDeflation,
    ];

    /// The paper's number, 1 to 4.
    pub fn number(self) -> i32 {
        self.index() as i32 + 1
    }

    /// The subsystem with the paper's number `n` (1 to 4).
    pub fn from_number(n: i32) -> Option<Self> {
        usize::try_from(n - 1)
            .ok()
            .and_then(|i| Self::ALL.get(i).copied())
    }

    /// Zero-based index into per-subsystem arrays.
    pub fn index(self) -> usize {
        match self {
            Subsystem::HighInflation => 0,
            Subsystem::LowInflation => 1,
            Subsystem::HighDeflation => 2,
            Subsystem::LowDeflation => 3,
        }
    }

    /// Whether the subsystem uses the inflation damping `B10 + B11 p`.
    pub fn is_inflation(self) -> bool {
        matches!(self, Subsystem::HighInflation | Subsystem::LowInflation)
    }

    /// Whether the subsystem uses the spring branch for `p > p0`.
    pub fn is_high_pressure(self) -> bool {
        matches!(self, Subsystem::HighInflation | Subsystem::HighDeflation)
    }

    /// The subsystem for a damping mode and a spring branch.
    pub fn from_modes(inflation: bool, high_pressure: bool) -> Self {
        match (inflation, high_pressure) {
            (true, true) => Subsystem::HighInflation,
            (true, false) => Subsystem::LowInflation,
            (false, true) => Subsystem::HighDeflation,
            (false, false) => Subsystem::LowDeflation,
        }
    }

    /// Scheduling from the reference (docs/paper-reading.md, "Controllers"): inflation while `x_r' >= 0`, the high-pressure
    /// branch when the model's holding pressure at `x_r` exceeds `p0`. The measured velocity is
    /// not used because it chatters once the valves lag.
    pub fn schedule(params: &PlantParams, x_r: f64, v_r: f64) -> Self {
        Self::from_modes(v_r >= 0.0, params.holding_pressure(x_r) > params.p0)
    }

    /// The subsystem `scheduling` picks at one instant, from the reference `(x_r, v_r)`, the
    /// measured state `(x1, x2)` and the measured chamber pressure `p` \[Pa\].
    pub fn schedule_by(
        scheduling: Scheduling,
        params: &PlantParams,
        (x_r, v_r): (f64, f64),
        (x1, x2): (f64, f64),
        p: f64,
    ) -> Self {
        match scheduling {
            Scheduling::Reference => Self::schedule(params, x_r, v_r),
            Scheduling::MeasuredState => Self::schedule(params, x1, x2),
            Scheduling::MeasuredPressure => Self::from_modes(v_r >= 0.0, p > params.p0),
        }
    }
}

/// What the subsystem switch is scheduled on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scheduling {
    /// The reference, known in advance: inflation while `x_r' >= 0`, the high-pressure branch
    /// when the model's holding pressure at `x_r` exceeds `p0` (the default).
    #[default]
    Reference,
    /// The measured state: inflation while `v >= 0`, the high-pressure branch when the model's
    /// holding pressure at the measured `y` exceeds `p0`.
    MeasuredState,
    /// The damping branch from the reference, the spring branch from a measured chamber
    /// pressure (`p > p0`).
    MeasuredPressure,
}

impl Scheduling {
    /// The scheduling of index 0, 1 or 2 (the FMU parameter `schedule`), in the order above.
    pub fn from_index(index: i32) -> Option<Self> {
        [Self::Reference, Self::MeasuredState, Self::MeasuredPressure]
            .get(usize::try_from(index).ok()?)
            .copied()
    }
}

/// One subsystem of eq 12 with the controller's coefficients: `K = k0 + k1 p`, `B = b0 + b1 p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubsystemModel {
    /// Which subsystem these coefficients belong to.
    pub subsystem: Subsystem,
    /// Spring constant term `K10` or `K20` [N/m].
    pub k0: f64,
    /// Spring pressure slope `K11` or `K21` [N/(m Pa)].
    pub k1: f64,
    /// Damping constant term `B10` or `B20` [N s/m].
    pub b0: f64,
    /// Damping pressure slope `B11` or `B21` [N s/(m Pa)].
    pub b1: f64,
    /// Force offset `F0` \[N\].
    pub f0: f64,
    /// Force per pressure `F1` [N/Pa].
    pub f1: f64,
    /// Moved mass `M = m0 + load` the controller believes \[kg\].
    pub mass: f64,
    /// Gravity [m/s²].
    pub g: f64,
}

impl SubsystemModel {
    /// The coefficients of `subsystem` taken from the controller's model.
    pub fn new(params: &PlantParams, subsystem: Subsystem) -> Self {
        let (k0, k1) = if subsystem.is_high_pressure() {
            (params.k10, params.k11)
        } else {
            (params.k20, params.k21)
        };
        let (b0, b1) = if subsystem.is_inflation() {
            (params.b10, params.b11)
        } else {
            (params.b20, params.b21)
        };
        Self {
            subsystem,
            k0,
            k1,
            b0,
            b1,
            f0: params.f0,
            f1: params.f1,
            mass: params.mass(),
            g: params.g,
        }
    }

    /// `A_i` of eq 12 [row-major].
    pub fn a_matrix(&self) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [-self.k0 / self.mass, -self.b0 / self.mass]]
    }

    /// The premise `f(x1, x2) = (F1 - B1 x2 - K1 x1) / M` (eq 21, `b` of eq 24) [m/(s² Pa)].
    pub fn premise(&self, x1: f64, x2: f64) -> f64 {
        (self.f1 - self.b1 * x2 - self.k1 * x1) / self.mass
    }

    /// The drift `a(x1, x2) = -(K0 x1 + B0 x2)/M + F0/M - g` of eq 23 [m/s²].
    pub fn drift(&self, x1: f64, x2: f64) -> f64 {
        -(self.k0 * x1 + self.b0 * x2) / self.mass + self.f0 / self.mass - self.g
    }

    /// The range of `f` along the half-period of `reference` in which this subsystem's damping
    /// mode is active (rising for inflation, falling for deflation), exact: `f` is a sinusoid in
    /// the reference phase, so its extremes are at the ends or at the stationary phases.
    pub fn premise_range_along(&self, reference: &Reference) -> FRange {
        let w = 2.0 * std::f64::consts::PI * reference.freq;
        let pi = std::f64::consts::PI;
        // v_ref = amplitude w sin(theta) is >= 0 on [0, pi] when amplitude * w >= 0.
        let rising_first = reference.amplitude * w >= 0.0;
        let start = if self.subsystem.is_inflation() == rising_first {
            0.0
        } else {
            pi
        };
        let f_at = |theta: f64| {
            let x = reference.offset - reference.amplitude * theta.cos();
            let v = reference.amplitude * w * theta.sin();
            self.premise(x, v)
        };
        // d f / d theta = 0 where K1 sin(theta) + B1 w cos(theta) = 0.
        let stationary = (-self.b1 * w).atan2(self.k1);
        let mut range = FRange::point(f_at(start));
        range.include(f_at(start + pi));
        for k in -2..=2 {
            let theta = stationary + f64::from(k) * pi;
            if theta > start && theta < start + pi {
                range.include(f_at(theta));
            }
        }
        range
    }
}

/// A closed interval `[f_min, f_max]` of the premise `f` [m/(s² Pa)].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FRange {
    /// Lower end.
    pub f_min: f64,
    /// Upper end.
    pub f_max: f64,
}

impl FRange {
    /// The interval holding one value.
    pub fn point(f: f64) -> Self {
        Self { f_min: f, f_max: f }
    }

    /// Grows the interval to hold `f`.
    pub fn include(&mut self, f: f64) {
        self.f_min = self.f_min.min(f);
        self.f_max = self.f_max.max(f);
    }

    /// `f_max - f_min`.
    pub fn width(&self) -> f64 {
        self.f_max - self.f_min
    }

    /// The interval widened by `margin` times its width on each side, so that states near the
    /// reference (not only on it) stay inside the vertices.
    pub fn widened(&self, margin: f64) -> Self {
        let pad = margin * self.width();
        Self {
            f_min: self.f_min - pad,
            f_max: self.f_max + pad,
        }
    }
}

/// Three normalised Gaussian memberships over `f` (eq 14 as docs/paper-reading.md reads it): centres `f_min`,
/// `(f_min + f_max)/2`, `f_max`, common spread `sigma_frac (f_max - f_min)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Memberships {
    /// The three centres, which are also the vertices `B_i1..3 = [0, centre]` of the LMIs.
    pub centres: [f64; 3],
    /// The Gaussian spread [m/(s² Pa)].
    pub sigma: f64,
}

impl Memberships {
    /// Memberships over `range`; the range must be a positive, non-empty interval because the
    /// control law divides by the blend of the centres.
    pub fn new(subsystem: Subsystem, range: FRange, sigma_frac: f64) -> Result<Self, ControlError> {
        if !(range.f_min.is_finite() && range.f_max.is_finite() && range.f_max > range.f_min) {
            return Err(ControlError::DegenerateRange {
                subsystem: subsystem.number(),
                f_min: range.f_min,
                f_max: range.f_max,
            });
        }
        if range.f_min <= 0.0 {
            return Err(ControlError::NonPositivePremise {
                subsystem: subsystem.number(),
                f_min: range.f_min,
            });
        }
        if !(sigma_frac.is_finite() && sigma_frac > 0.0) {
            return Err(ControlError::InvalidDesign {
                name: "sigma_frac",
                value: sigma_frac,
            });
        }
        Ok(Self {
            centres: [range.f_min, 0.5 * (range.f_min + range.f_max), range.f_max],
            sigma: sigma_frac * range.width(),
        })
    }

    /// Normalised membership degrees of `f`; they sum to one for any finite `f` (the exponents
    /// are shifted by the nearest centre's so that far-off values do not underflow to 0/0).
    pub fn weights(&self, f: f64) -> [f64; 3] {
        let scale = 0.5 / (self.sigma * self.sigma);
        let d = self.centres.map(|c| (f - c) * (f - c) * scale);
        let nearest = d[0].min(d[1]).min(d[2]);
        let mu = d.map(|di| (nearest - di).exp());
        let sum = mu[0] + mu[1] + mu[2];
        mu.map(|m| m / sum)
    }

    /// The blended input gain `sum_k w_k f_k`, a convex combination of positive centres.
    pub fn blend(&self, weights: &[f64; 3]) -> f64 {
        weights[0] * self.centres[0] + weights[1] * self.centres[1] + weights[2] * self.centres[2]
    }
}

/// What the T-S design needs besides the controller's model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyDesign {
    /// The reference the f ranges are computed along.
    pub reference: Reference,
    /// Gaussian spread as a fraction of the range width (docs/paper-reading.md: 0.27).
    pub sigma_frac: f64,
    /// Widening of each range by this fraction of its width on each side (docs/paper-reading.md: 0.2).
    pub range_margin: f64,
    /// Per-subsystem ends given by the user instead of computed (index = subsystem - 1).
    pub overrides: [RangeOverride; 4],
}

/// User-given ends of one subsystem's f range; an end left `None` is computed.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RangeOverride {
    /// Lower end [m/(s² Pa)].
    pub f_min: Option<f64>,
    /// Upper end [m/(s² Pa)].
    pub f_max: Option<f64>,
}

impl FuzzyDesign {
    /// The paper's design along the paper's reference.
    pub const PAPER: Self = Self::paper(Reference::PAPER);

    /// The paper's design along `reference`, no overrides.
    pub const fn paper(reference: Reference) -> Self {
        Self {
            reference,
            sigma_frac: 0.27,
            range_margin: 0.2,
            overrides: [RangeOverride {
                f_min: None,
                f_max: None,
            }; 4],
        }
    }

    /// The f range used for `model`: the widened range along the reference, with each end the
    /// user overrides replaced.
    pub fn range_for(&self, model: &SubsystemModel) -> Result<FRange, ControlError> {
        let user = self.overrides[model.subsystem.index()];
        if let (Some(f_min), Some(f_max)) = (user.f_min, user.f_max) {
            return Ok(FRange { f_min, f_max });
        }
        if !(self.range_margin.is_finite() && self.range_margin >= 0.0) {
            return Err(ControlError::InvalidDesign {
                name: "range_margin",
                value: self.range_margin,
            });
        }
        let computed = model
            .premise_range_along(&self.reference)
            .widened(self.range_margin);
        Ok(FRange {
            f_min: user.f_min.unwrap_or(computed.f_min),
            f_max: user.f_max.unwrap_or(computed.f_max),
        })
    }
}

/// One subsystem of the fuzzy model: its coefficients and memberships.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzySubsystem {
    /// Coefficients of the subsystem.
    pub model: SubsystemModel,
    /// The f range the memberships span.
    pub range: FRange,
    /// Memberships over that range.
    pub memberships: Memberships,
}

impl FuzzySubsystem {
    /// Builds subsystem `subsystem` of the controller's model `params` for `design`.
    pub fn new(
        params: &PlantParams,
        subsystem: Subsystem,
        design: &FuzzyDesign,
    ) -> Result<Self, ControlError> {
        let model = SubsystemModel::new(params, subsystem);
        let range = design.range_for(&model)?;
        let memberships = Memberships::new(subsystem, range, design.sigma_frac)?;
        Ok(Self {
            model,
            range,
            memberships,
        })
    }

    /// All four subsystems.
    pub fn all(params: &PlantParams, design: &FuzzyDesign) -> Result<[Self; 4], ControlError> {
        Ok([
            Self::new(params, Subsystem::HighInflation, design)?,
            Self::new(params, Subsystem::LowInflation, design)?,
            Self::new(params, Subsystem::HighDeflation, design)?,
            Self::new(params, Subsystem::LowDeflation, design)?,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_reference() -> Reference {
        Reference {
            offset: 0.0125,
            amplitude: 0.0125,
            freq: 0.25,
        }
    }

    /// The exact range equals a dense sampling of the half-period (reference: brute force).
    #[test]
    fn premise_range_matches_dense_sampling() {
        let params = PlantParams::default();
        let reference = paper_reference();
        for sub in Subsystem::ALL {
            let model = SubsystemModel::new(&params, sub);
            let exact = model.premise_range_along(&reference);
            let half = 0.5 / reference.freq;
            let t0 = if sub.is_inflation() { 0.0 } else { half };
            let n = 200_000;
            let (y0, v0, _) = reference.eval(t0);
            let mut sampled = FRange::point(model.premise(y0, v0));
            for j in 0..=n {
                let (y, v, _) = reference.eval(t0 + half * f64::from(j) / f64::from(n));
                sampled.include(model.premise(y, v));
            }
            // Sampling at 200 000 points misses an extreme by at most ~(pi/n)^2 of the amplitude.
            let tol = 1e-9 * exact.f_max.abs();
            assert!(
                (exact.f_min - sampled.f_min).abs() < tol,
                "{sub:?} {exact:?} {sampled:?}"
            );
            assert!(
                (exact.f_max - sampled.f_max).abs() < tol,
                "{sub:?} {exact:?} {sampled:?}"
            );
        }
    }

    /// Weights are normalised, peak at their centre and stay finite far outside the range.
    #[test]
    fn memberships_are_normalised() {
        let m = Memberships::new(
            Subsystem::LowDeflation,
            FRange {
                f_min: 0.006,
                f_max: 0.008,
            },
            0.27,
        )
        .unwrap();
        for f in [-1.0, 0.0, 0.006, 0.0065, 0.007, 0.008, 1.0, 1e6] {
            let w = m.weights(f);
            assert!(((w[0] + w[1] + w[2]) - 1.0).abs() < 1e-15, "{f}: {w:?}");
            assert!(w.iter().all(|x| x.is_finite() && *x >= 0.0));
        }
        assert!(m.weights(0.007)[1] > m.weights(0.007)[0]);
        let w = m.weights(0.006);
        assert!(w[0] > w[1] && w[1] > w[2]);
        // At the midpoint the outer two are equal by symmetry.
        let w = m.weights(0.007);
        assert!((w[0] - w[2]).abs() < 1e-15);
    }

    #[test]
    fn degenerate_and_negative_ranges_are_errors() {
        let sub = Subsystem::LowInflation;
        let flat = FRange::point(0.007);
        assert!(matches!(
            Memberships::new(sub, flat, 0.27),
            Err(ControlError::DegenerateRange { subsystem: 2, .. })
        ));
        let negative = FRange {
            f_min: -0.001,
            f_max: 0.007,
        };
        assert!(matches!(
            Memberships::new(sub, negative, 0.27),
            Err(ControlError::NonPositivePremise { subsystem: 2, .. })
        ));
    }

    /// Scheduling on the paper's trajectory uses subsystems 2 and 4 only (docs/paper-reading.md).
    #[test]
    fn paper_trajectory_schedules_low_branch() {
        let params = PlantParams::default();
        let reference = paper_reference();
        for j in 0..4000 {
            let (y, v, _) = reference.eval(f64::from(j) * 1e-3);
            let sub = Subsystem::schedule(&params, y, v);
            assert!(!sub.is_high_pressure());
            assert_eq!(sub.is_inflation(), v >= 0.0);
        }
    }
}
