//! The three-element PAM plant (paper eqs 1-7, Table I, read as in docs/paper-reading.md, "Plant") and its
//! exact integrator:
//!
//! `M y'' + B y' + K y = F0 + F1 p - M g + F_ext`, `M = m0 + load`,
//! `K = K10 + K11 p` when `p > p0`, else `K20 + K21 p`,
//! `B = B10 + B11 p` while inflating, `B20 + B21 p` while deflating.
//!
//! While p and both branches are constant the plant is linear time-invariant, and a step is the
//! closed-form 2x2 matrix exponential about the static equilibrium. With a pressure lag the
//! coefficients follow the analytic exponential pressure, and sub-steps use a fourth-order Magnus
//! integrator (exact for constant coefficients). Steps are split where p crosses p0 and, under the
//! velocity-sign damping rule, where the velocity reverses.

use core::fmt;

use crate::linalg::Mat2;

/// Which signal selects the damping branch (FMU parameter `damping_rule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DampingRule {
    /// 0: inflation while the muscle contracts (`y' >= 0`), deflation while it lengthens (docs/paper-reading.md).
    VelocitySign,
    /// 1: inflation while `dp/dt > 0`, deflation while `dp/dt < 0`, unchanged while `dp/dt = 0`.
    PressureRate,
}

impl DampingRule {
    /// The rule with FMU index `i` (0 or 1), `None` for any other value.
    pub fn from_index(i: i32) -> Option<Self> {
        match i {
            0 => Some(Self::VelocitySign),
            1 => Some(Self::PressureRate),
            _ => None,
        }
    }

    /// The FMU index of the rule.
    pub const fn index(self) -> i32 {
        match self {
            Self::VelocitySign => 0,
            Self::PressureRate => 1,
        }
    }
}

/// Plant coefficients, SI units. Field names are the FMU parameter names in lower case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// F0 \[N\], eq 5: muscle force at zero pressure.
    pub f0: f64,
    /// F1 [N/Pa], eq 5: force per pressure (positive: the printed sign of eq 12 is a typo, docs/paper-reading.md).
    pub f1: f64,
    /// K10 [N/m], eq 6: spring coefficient offset for `p > p0`.
    pub k10: f64,
    /// K11 [N/(m Pa)], eq 6.
    pub k11: f64,
    /// K20 [N/m], eq 7: spring coefficient offset for `p <= p0`.
    pub k20: f64,
    /// K21 [N/(m Pa)], eq 7.
    pub k21: f64,
    /// B10 [N s/m], eq 3: damping offset while inflating.
    pub b10: f64,
    /// B11 [N s/(m Pa)], eq 3.
    pub b11: f64,
    /// B20 [N s/m], eq 4: damping offset while deflating.
    pub b20: f64,
    /// B21 [N s/(m Pa)], eq 4.
    pub b21: f64,
    /// p0 \[Pa\], eqs 6-7: pressure where the spring law switches.
    pub p0: f64,
    /// m0 \[kg\]: fixture mass, so that `M = m0 + load` never vanishes (docs/paper-reading.md).
    pub m0: f64,
    /// load \[kg\]: mass hung on the muscle.
    pub load: f64,
    /// g [m/s^2].
    pub g: f64,
    /// tau_p \[s\]: time constant of the first-order pressure lag, 0 for none.
    pub tau_p: f64,
    /// p_min \[Pa\]: lower pressure limit.
    pub p_min: f64,
    /// p_max \[Pa\]: upper pressure limit.
    pub p_max: f64,
    /// Selects the damping branch.
    pub damping_rule: DampingRule,
}

impl PlantParams {
    /// Table I of the paper as the project reads it (docs/paper-reading.md, "Plant"): positive
    /// F1, a fixture mass `m0 = 1 kg`, no load, no pressure lag, pressure limited to 0..700 kPa.
    /// The one place where these numbers are written: every FMU start value and every default
    /// of the workspace reads them from here.
    pub const NOMINAL: Self = Self {
        f0: -202.32,
        f1: 0.007,
        k10: 17_845.0,
        k11: 0.011,
        k20: 77_548.0,
        k21: -0.206,
        b10: 1_546.0,
        b11: 0.067,
        b20: 15_424.0,
        b21: 0.0040,
        p0: 325_420.0,
        m0: 1.0,
        load: 0.0,
        g: 9.81,
        tau_p: 0.0,
        p_min: 0.0,
        p_max: 700e3,
        damping_rule: DampingRule::VelocitySign,
    };
}

impl Default for PlantParams {
    /// [`PlantParams::NOMINAL`].
    fn default() -> Self {
        Self::NOMINAL
    }
}

/// A parameter value the plant cannot run with: `name` is the FMU parameter name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// FMU parameter name, e.g. `"K21"` or `"tau_p"`.
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// Why it is rejected.
    pub reason: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter {} = {}: {}",
            self.name, self.value, self.reason
        )
    }
}

impl std::error::Error for ParamError {}

/// A step the plant would integrate less accurately than its stiffness bound asks: under the
/// pressure lag, a piece of the step wants more Magnus sub-steps than the integrator takes
/// ([`Plant::check_step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooStiff {
    /// The step \[s\].
    pub step: f64,
    /// The sub-steps the stiffness bound asks for on the piece that wants the most.
    pub wanted: f64,
    /// The longest step \[s\] whose pieces would all keep to the bound from this state: at most
    /// `MAX_SUBSTEPS` sub-steps of that piece's bound.
    pub longest: f64,
}

impl fmt::Display for TooStiff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "a step of {} s would need {:.3e} sub-steps of the pressure lag's integrator, more than \
             its {MAX_SUBSTEPS:e} (the moving mass is too light, or the damping or tau_p too large, \
             for so long a step): take steps of at most {:.3e} s",
            self.step, self.wanted, self.longest
        )
    }
}

impl std::error::Error for TooStiff {}

impl PlantParams {
    /// Moving mass `M = m0 + load` \[kg\].
    pub const fn mass(&self) -> f64 {
        self.m0 + self.load
    }

    /// Spring coefficient K [N/m] at pressure `p` (eqs 6-7; the high branch only above p0).
    pub fn spring(&self, p: f64) -> f64 {
        if p > self.p0 {
            self.k10 + self.k11 * p
        } else {
            self.k20 + self.k21 * p
        }
    }

    /// Damping coefficient B [N s/m] at pressure `p` on the inflation or deflation branch (eqs 3-4).
    pub fn damping(&self, p: f64, inflating: bool) -> f64 {
        if inflating {
            self.b10 + self.b11 * p
        } else {
            self.b20 + self.b21 * p
        }
    }

    /// Muscle force `F = F0 + F1 p` \[N\] (eq 5).
    pub fn force(&self, p: f64) -> f64 {
        self.f0 + self.f1 * p
    }

    /// Spring coefficient K [N/m] at pressure `p` on a given spring branch: `high` is eq 6
    /// (`p > p0`), else eq 7. The exact integrator decides the branch per piece of a step, a Model
    /// Exchange solver keeps the branch of the last event.
    pub fn spring_on(&self, p: f64, high: bool) -> f64 {
        if high {
            self.k10 + self.k11 * p
        } else {
            self.k20 + self.k21 * p
        }
    }

    /// The right-hand side of the motion, `y'' = (F0 + F1 p - M g + F_ext - K y - B y') / M`
    /// [m/s^2], at contraction `y`, velocity `v`, pressure `p` and external force `f_ext`, on the
    /// spring branch `high` and the damping branch `inflating`: the one copy of the equation of
    /// motion, which the exact integrator and the Model Exchange derivatives both evaluate.
    pub fn acceleration(
        &self,
        y: f64,
        v: f64,
        p: f64,
        f_ext: f64,
        high: bool,
        inflating: bool,
    ) -> f64 {
        let m = self.mass();
        (self.force(p) - m * self.g + f_ext
            - self.spring_on(p, high) * y
            - self.damping(p, inflating) * v)
            / m
    }

    /// The rate of the pressure lag, `p' = (target - p) / tau_p` [Pa/s] toward the saturated
    /// command `target`; 0 without a lag, where the pressure is the command itself.
    pub fn pressure_rate(&self, p: f64, target: f64) -> f64 {
        if self.tau_p > 0.0 {
            (target - p) / self.tau_p
        } else {
            0.0
        }
    }

    /// `p` limited to `[p_min, p_max]`; NaN maps to `p_min`.
    pub fn saturate(&self, p: f64) -> f64 {
        p.max(self.p_min).min(self.p_max)
    }

    /// Static pressure \[Pa\] that holds the muscle at rest at contraction `y` (not saturated).
    ///
    /// Solves `K(p) y = F0 + F1 p - M g` on the low branch,
    /// `(K20 y - F0 + M g) / (F1 - K21 y)`, and on the high branch when that exceeds p0. Where no
    /// pressure holds `y` the result is negative or not finite; saturating it gives the nearest
    /// reachable pressure.
    pub const fn holding_pressure(&self, y: f64) -> f64 {
        let weight = self.mass() * self.g;
        let low = (self.k20 * y - self.f0 + weight) / (self.f1 - self.k21 * y);
        if low > self.p0 {
            (self.k10 * y - self.f0 + weight) / (self.f1 - self.k11 * y)
        } else {
            low
        }
    }

    /// Rejects every value the plant cannot run with or that has no physical meaning: non-finite
    /// values, `F1 <= 0`, `m0 <= 0`, `load < 0`, `g < 0`, `tau_p < 0`, negative pressures,
    /// `p_max < p_min`, and coefficients that make K non-positive or B negative somewhere in
    /// `[p_min, p_max]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields = [
            ("F0", self.f0),
            ("F1", self.f1),
            ("K10", self.k10),
            ("K11", self.k11),
            ("K20", self.k20),
            ("K21", self.k21),
            ("B10", self.b10),
            ("B11", self.b11),
            ("B20", self.b20),
            ("B21", self.b21),
            ("p0", self.p0),
            ("m0", self.m0),
            ("load", self.load),
            ("g", self.g),
            ("tau_p", self.tau_p),
            ("p_min", self.p_min),
            ("p_max", self.p_max),
        ];
        for (name, value) in fields {
            if !value.is_finite() {
                return Err(ParamError {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        let err = |name, value, reason| {
            Err(ParamError {
                name,
                value,
                reason,
            })
        };
        if self.f1 <= 0.0 {
            return err(
                "F1",
                self.f1,
                "must be positive: the muscle pulls harder as pressure rises",
            );
        }
        if self.m0 <= 0.0 {
            return err(
                "m0",
                self.m0,
                "must be positive: the moving mass M = m0 + load may not vanish",
            );
        }
        if self.load < 0.0 {
            return err("load", self.load, "a load is a mass and cannot be negative");
        }
        if self.g < 0.0 {
            return err(
                "g",
                self.g,
                "gravity pulls the load down: g cannot be negative",
            );
        }
        if self.tau_p < 0.0 {
            return err(
                "tau_p",
                self.tau_p,
                "a time constant cannot be negative (0 = no lag)",
            );
        }
        if self.p0 < 0.0 {
            return err(
                "p0",
                self.p0,
                "pressures are gauge (above atmosphere) and the model holds for p >= 0 only",
            );
        }
        if self.p_min < 0.0 {
            return err(
                "p_min",
                self.p_min,
                "pressures are gauge (above atmosphere) and the model holds for p >= 0 only",
            );
        }
        if self.p_max < self.p_min {
            return err("p_max", self.p_max, "must not be below p_min");
        }
        // K and B are affine in p, so their extremes over a pressure interval are at its ends.
        if self.p_min <= self.p0 {
            let ends = [self.p_min, self.p0.min(self.p_max)];
            if self.k20 <= 0.0 {
                return err(
                    "K20",
                    self.k20,
                    "the spring coefficient K20 + K21 p must stay positive",
                );
            }
            if ends.iter().any(|&p| self.k20 + self.k21 * p <= 0.0) {
                return err(
                    "K21",
                    self.k21,
                    "makes K20 + K21 p non-positive within [p_min, min(p0, p_max)]",
                );
            }
        }
        if self.p_max > self.p0 {
            let ends = [self.p0.max(self.p_min), self.p_max];
            if self.k10 <= 0.0 {
                return err(
                    "K10",
                    self.k10,
                    "the spring coefficient K10 + K11 p must stay positive",
                );
            }
            if ends.iter().any(|&p| self.k10 + self.k11 * p <= 0.0) {
                return err(
                    "K11",
                    self.k11,
                    "makes K10 + K11 p non-positive within [p0, p_max]",
                );
            }
        }
        let ends = [self.p_min, self.p_max];
        if self.b10 < 0.0 {
            return err(
                "B10",
                self.b10,
                "the damping coefficient B10 + B11 p cannot be negative",
            );
        }
        if ends.iter().any(|&p| self.b10 + self.b11 * p < 0.0) {
            return err(
                "B11",
                self.b11,
                "makes B10 + B11 p negative within [p_min, p_max]",
            );
        }
        if self.b20 < 0.0 {
            return err(
                "B20",
                self.b20,
                "the damping coefficient B20 + B21 p cannot be negative",
            );
        }
        if ends.iter().any(|&p| self.b20 + self.b21 * p < 0.0) {
            return err(
                "B21",
                self.b21,
                "makes B20 + B21 p negative within [p_min, p_max]",
            );
        }
        let largest = [
            (self.k10, self.k11),
            (self.k20, self.k21),
            (self.b10, self.b11),
            (self.b20, self.b21),
        ]
        .iter()
        .map(|&(c0, c1)| c0.abs() + c1.abs() * self.p_max)
        .fold(0.0, f64::max);
        if !(largest / self.mass()).is_finite() {
            return err("m0", self.m0, "too small: the rates K/M and B/M overflow");
        }
        Ok(())
    }
}

/// Every piece of the plant's internal state: restoring it reproduces a trajectory bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    /// Contraction y \[m\].
    pub y: f64,
    /// Velocity y' [m/s].
    pub v: f64,
    /// Chamber pressure p \[Pa\].
    pub p: f64,
    /// Damping branch in use: inflation (true) or deflation. Under the pressure-rate rule it is
    /// the memory that keeps the branch while p is steady.
    pub inflating: bool,
}

/// Most pieces a step is split into at velocity reversals. Overdamped motion reverses
/// at most once between switches, so 64 is reached only by a strongly underdamped plant stepped far
/// beyond its period; the rest of such a step keeps its last branch.
const MAX_SEGMENTS: usize = 64;

/// Magnus sub-step bounds. The error of the fourth-order Magnus step on this stiff system grows as
/// `(h^2 B / (M tau_p))^2`, so the sub-step is `0.05 sqrt(tau_p M / B_max)`. Over 2 s of the
/// aggressive profile that gives 1e-11 to 6e-11 m at 0.05, 1 and 3.5 kg, measured against sub-steps
/// 25 times shorter (themselves within 1e-14 m of scipy Radau) and against the RK4 reference of
/// the tests. The bound `0.05 tau_p` covers a nearly undamped plant.
const MAGNUS_STIFFNESS: f64 = 0.05;
const MAGNUS_STEP_PER_TAU: f64 = 0.05;

/// Most Magnus sub-steps per piece of a step (besides one per velocity reversal). The pressure
/// settles within ~30 tau_p, after which the step is exact, so this binds only where the stiffness
/// bound asks for more over those ~30 tau_p: a mass, a lag or damping far outside any rig's, where
/// the sub-steps are then all as long as this bound allows (and a sub-step too short to advance
/// the time is replaced by the rest of the piece). [`Plant::check_step`] tells such a step apart.
const MAX_SUBSTEPS: f64 = 1e6;

/// The sub-steps of one piece `[ta, tb]` of a lagged step: at most `h_max` long, and about
/// [`MAX_SUBSTEPS`] of them at most, spread evenly over what is left of the piece. Each takes what
/// is left over the whole number of sub-steps that still fit, so their number falls by one at each
/// (rounding the time can add one, and up to half again on a piece that starts far from 0
/// compared with its length, where the time advances by whole units in its last place).
#[derive(Clone, Copy, Debug)]
struct Substeps {
    tb: f64,
    /// The longest sub-step: `h_max`, or longer where `h_max` would need too many.
    h: f64,
}

impl Substeps {
    fn new(ta: f64, tb: f64, h_max: f64) -> Self {
        Self {
            tb,
            h: h_max.max((tb - ta) / MAX_SUBSTEPS),
        }
    }

    /// The next sub-step from `t < tb`: its length and its end, `tb` itself on the last.
    fn next(&self, t: f64) -> (f64, f64) {
        let left = self.tb - t;
        let n = (left / self.h).ceil().min(MAX_SUBSTEPS);
        let (s, next) = (left / n, t + left / n);
        if n > 1.0 && next > t && next < self.tb {
            (s, next)
        } else {
            (left, self.tb)
        }
    }
}

/// The PAM plant: parameters and state, advanced by [`Plant::step`].
#[derive(Clone, Debug)]
pub struct Plant {
    params: PlantParams,
    state: PlantState,
}

/// Position, velocity and acceleration at a probed time inside a segment.
#[derive(Clone, Copy, Debug)]
struct Probe {
    y: f64,
    v: f64,
    a: f64,
}

impl Plant {
    /// The plant at contraction `y0` \[m\] and velocity `v0` [m/s], with the (saturated) holding
    /// pressure of `y0`, on the inflation branch when `v0 >= 0`. `params` should pass
    /// [`PlantParams::validate`]: other values give meaningless numbers, never a panic.
    pub fn new(params: PlantParams, y0: f64, v0: f64) -> Self {
        let p = params.saturate(params.holding_pressure(y0));
        Self {
            params,
            state: PlantState {
                y: y0,
                v: v0,
                p,
                inflating: v0 >= 0.0,
            },
        }
    }

    /// The parameters in force.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// A snapshot of the whole internal state.
    pub fn state(&self) -> PlantState {
        self.state
    }

    /// Restores a snapshot taken with [`Plant::state`].
    pub fn set_state(&mut self, s: PlantState) {
        self.state = s;
    }

    /// Contraction y \[m\].
    pub fn y(&self) -> f64 {
        self.state.y
    }

    /// Velocity y' [m/s].
    pub fn v(&self) -> f64 {
        self.state.v
    }

    /// Chamber pressure p \[Pa\].
    pub fn p(&self) -> f64 {
        self.state.p
    }

    /// Muscle force `F0 + F1 p` \[N\] at the current pressure.
    pub fn muscle_force(&self) -> f64 {
        self.params.force(self.state.p)
    }

    /// Active subsystem of the paper's switch model (eq 12): 1 = K1 (p > p0) and inflation,
    /// 2 = K2 and inflation, 3 = K1 and deflation, 4 = K2 and deflation.
    pub fn subsystem(&self) -> i32 {
        match (self.state.p > self.params.p0, self.state.inflating) {
            (true, true) => 1,
            (false, true) => 2,
            (true, false) => 3,
            (false, false) => 4,
        }
    }

    /// Whether [`Plant::step`] of `h` with the command `p_cmd` from this state keeps to the
    /// stiffness bound of its integrator: a step whose pieces under the pressure lag would want
    /// more than `MAX_SUBSTEPS` (1e6) sub-steps is taken with longer ones, less accurately, and
    /// the error says so, with the longest step that would keep to the bound. Only a mass, a lag or
    /// a damping far outside any rig's, with a long step, gets there: on a 30 ms lag, no step of
    /// a moving mass of 1 g or more does (the pressure settles within about 1 s), a milligram
    /// does beyond steps of about 57 ms, a microgram beyond 1.2 ms.
    pub fn check_step(&self, p_cmd: f64, h: f64) -> Result<(), TooStiff> {
        if !(h > 0.0 && h.is_finite()) {
            return Ok(());
        }
        // Every pressure of a lagged step lies between the command, within [p_min, p_max], and
        // the pressure now, and the damping is affine in p, so the bound at those three ends is
        // the shortest sub-step any piece can ask for. A step of at most half the cap of those
        // (the half covers rounding) needs no closer look: every rig's step ends here.
        if self.params.tau_p > 0.0 {
            let prm = &self.params;
            let shortest = self.h_max_over(&[prm.p_min, prm.p_max, self.state.p]);
            if h / shortest <= 0.5 * MAX_SUBSTEPS {
                return Ok(());
            }
        }
        self.check_pieces(p_cmd, h)
    }

    /// [`Plant::check_step`] piece by piece.
    fn check_pieces(&self, p_cmd: f64, h: f64) -> Result<(), TooStiff> {
        let Some((lag, cuts, t_settle)) = self.lag_pieces(self.params.saturate(p_cmd), h) else {
            return Ok(());
        };
        let (mut wanted, mut longest) = (0.0_f64, f64::INFINITY);
        for piece in cuts.windows(2) {
            let (ta, tb) = (piece[0], piece[1]);
            if tb > ta && ta < t_settle {
                let h_max = self.lagged_h_max(&lag, ta);
                wanted = wanted.max((tb - ta) / h_max);
                if (tb - ta) / h_max > MAX_SUBSTEPS {
                    longest = longest.min(ta + MAX_SUBSTEPS * h_max);
                }
            }
        }
        if wanted > MAX_SUBSTEPS {
            Err(TooStiff {
                step: h,
                wanted,
                longest,
            })
        } else {
            Ok(())
        }
    }

    /// Advances by `h` \[s\] with the command `p_cmd` \[Pa\] held over the step and the external force
    /// `f_ext` \[N\] (positive along y). The command is saturated to `[p_min, p_max]`; with
    /// `tau_p > 0` the pressure follows `p' = (p_cmd - p)/tau_p`, else it takes the command at once.
    /// A step with `h` not positive or not finite changes nothing.
    pub fn step(&mut self, p_cmd: f64, f_ext: f64, h: f64) {
        if !(h > 0.0 && h.is_finite()) {
            return;
        }
        let target = self.params.saturate(p_cmd);
        if self.params.damping_rule == DampingRule::PressureRate {
            // The sign of dp/dt is that of target - p over the whole step, lag or not.
            if target > self.state.p {
                self.state.inflating = true;
            } else if target < self.state.p {
                self.state.inflating = false;
            }
        }
        let mut budget = MAX_SEGMENTS;
        if self.params.tau_p > 0.0 && self.state.p != target {
            self.step_lagged(target, f_ext, h, &mut budget);
        } else {
            self.state.p = target;
            self.hold(target, target > self.params.p0, f_ext, h, &mut budget);
        }
    }

    /// Damping branch for motion starting at the current state under the velocity-sign rule.
    fn velocity_branch(&self, a: f64, da_dt: f64) -> bool {
        damping_branch(self.state.v, a, da_dt, self.state.inflating)
    }

    /// Advances the motion by `h` at the constant pressure `p` on the spring branch `high`:
    /// exact, split at velocity reversals while `budget` lasts.
    fn hold(&mut self, p: f64, high: bool, f_ext: f64, h: f64, budget: &mut usize) {
        let prm = self.params;
        let m = prm.mass();
        let spring = prm.spring_on(p, high);
        let load = prm.force(p) - m * prm.g + f_ext;
        let y_eq = load / spring;
        let k = spring / m;
        let split = prm.damping_rule == DampingRule::VelocitySign;
        let mut left = h;
        loop {
            let (y0, v0) = (self.state.y, self.state.v);
            let a0 = prm.acceleration(y0, 0.0, p, f_ext, high, self.state.inflating);
            if split {
                self.state.inflating = self.velocity_branch(a0, 0.0);
            }
            let b = prm.damping(p, self.state.inflating) / m;
            let zy0 = y0 - y_eq;
            let flow = |t: f64| {
                let (zy, v) = Mat2::companion(k, b, t).exp().apply(zy0, v0);
                Probe {
                    y: y_eq + zy,
                    v,
                    a: -k * zy - b * v,
                }
            };
            let end = flow(left);
            let dir = if self.state.inflating { 1.0 } else { -1.0 };
            if !split || *budget <= 1 || (v0 == 0.0 && a0 == 0.0) {
                self.set_motion(end);
                return;
            }
            // v(t) = e^(-bt/2) (v0 C(t) + w S(t)) has at most one zero in (0, pi/omega] when
            // underdamped, and at most one in all of (0, inf) otherwise.
            let disc = 0.25 * b * b - k;
            let cap = if disc < 0.0 {
                core::f64::consts::PI / (-disc).sqrt()
            } else {
                f64::INFINITY
            };
            let t_hi = left.min(cap);
            let hi = if t_hi == left { end } else { flow(t_hi) };
            if dir * hi.v > 0.0 && t_hi == left {
                self.set_motion(end);
                return;
            }
            let t_rev = if dir * hi.v > 0.0 {
                t_hi
            } else {
                let guess = first_reversal_estimate(k, b, zy0, v0);
                locate_reversal(flow, dir, t_hi, guess)
            };
            *budget -= 1;
            self.state.y = flow(t_rev).y;
            self.state.v = 0.0;
            left -= t_rev;
            if left <= 0.0 {
                return;
            }
        }
    }

    /// One step under the pressure lag. The pressure is analytic; the step is cut where it crosses
    /// p0 and where it has settled on the target (within 1e-12 relative, a force below 1e-8 N),
    /// after which the exact constant-pressure motion takes over, so a long step stays cheap.
    fn step_lagged(&mut self, target: f64, f_ext: f64, h: f64, budget: &mut usize) {
        let prm = self.params;
        let Some((lag, cuts, t_settle)) = self.lag_pieces(target, h) else {
            return;
        };
        for piece in cuts.windows(2) {
            let (ta, tb) = (piece[0], piece[1]);
            if tb <= ta {
                continue;
            }
            let high = lag.pressure(0.5 * (ta + tb)) > prm.p0;
            if ta >= t_settle {
                self.hold(target, high, f_ext, tb - ta, budget);
            } else {
                self.integrate_lagged(&lag, high, f_ext, ta, tb, budget);
            }
        }
        self.state.p = lag.pressure(h);
    }

    /// The pressure lag of a step of `h` toward `target` and the cuts of the step into pieces:
    /// where the pressure crosses p0 and where it has settled (the third value), after which the
    /// motion is at constant pressure. `None` when no pressure lag moves the pressure.
    fn lag_pieces(&self, target: f64, h: f64) -> Option<(Lag, [f64; 4], f64)> {
        let prm = self.params;
        if !(prm.tau_p > 0.0 && self.state.p != target) {
            return None;
        }
        let lag = Lag {
            target,
            dp: self.state.p - target,
            tau: prm.tau_p,
        };
        let rho = (prm.p0 - target) / lag.dp;
        let t_cross = if rho > 0.0 && rho < 1.0 {
            -lag.tau * rho.ln()
        } else {
            f64::INFINITY
        };
        let settled = 1e-12 * (target.abs() + prm.p0.abs()).max(1.0);
        let t_settle = lag.tau * (lag.dp.abs() / settled).ln().max(0.0);
        let mut cuts = [0.0, t_cross.min(h), t_settle.min(h), h];
        if cuts[1] > cuts[2] {
            cuts.swap(1, 2);
        }
        Some((lag, cuts, t_settle))
    }

    /// The longest Magnus sub-step the stiffness bound allows on a piece of a lagged step that
    /// starts at `ta`: the damping rate per mass at its worst over the piece's pressures.
    fn lagged_h_max(&self, lag: &Lag, ta: f64) -> f64 {
        self.h_max_over(&[lag.target, lag.pressure(ta)])
    }

    /// The longest Magnus sub-step the stiffness bound allows where the pressure stays between
    /// the least and the greatest of `pressures` (the damping is affine in p).
    fn h_max_over(&self, pressures: &[f64]) -> f64 {
        let prm = self.params;
        let b_max = pressures
            .iter()
            .map(|&p| prm.damping(p, true).max(prm.damping(p, false)))
            .fold(0.0, f64::max)
            / prm.mass();
        (MAGNUS_STEP_PER_TAU * prm.tau_p).min(MAGNUS_STIFFNESS * (prm.tau_p / b_max).sqrt())
    }

    /// Integrates over `[ta, tb]` of the step, on which p stays on the spring branch `high`.
    fn integrate_lagged(
        &mut self,
        lag: &Lag,
        high: bool,
        f_ext: f64,
        ta: f64,
        tb: f64,
        budget: &mut usize,
    ) {
        let prm = self.params;
        let m = prm.mass();
        let (k0, k1) = if high {
            (prm.k10, prm.k11)
        } else {
            (prm.k20, prm.k21)
        };
        let split = prm.damping_rule == DampingRule::VelocitySign;
        let substeps = Substeps::new(ta, tb, self.lagged_h_max(lag, ta));
        let mut t = ta;
        while t < tb {
            let (s, next) = substeps.next(t);
            if split {
                let p = lag.pressure(t);
                let y = self.state.y;
                let a0 = prm.acceleration(y, 0.0, p, f_ext, high, self.state.inflating);
                // At rest, a' = (F1 - K1 y) p' / M with p' of the sign of target - p.
                let da_dt = (prm.f1 - k1 * y) * (lag.target - p);
                self.state.inflating = self.velocity_branch(a0, da_dt);
            }
            let (b0, b1) = if self.state.inflating {
                (prm.b10, prm.b11)
            } else {
                (prm.b20, prm.b21)
            };
            let seg = LagSegment {
                lag: *lag,
                k0: k0 / m,
                k1: k1 / m,
                b0: b0 / m,
                b1: b1 / m,
                f0: (prm.f0 - m * prm.g + f_ext) / m,
                f1: prm.f1 / m,
            };
            let (y0, v0) = (self.state.y, self.state.v);
            let end = seg.magnus(t, s, y0, v0);
            let dir = if self.state.inflating { 1.0 } else { -1.0 };
            if split && *budget > 1 && dir * end.v < 0.0 {
                *budget -= 1;
                let guess = s * v0 / (v0 - end.v);
                let t_rev = locate_reversal(|x| seg.magnus(t, x, y0, v0), dir, s, guess);
                self.state.y = seg.magnus(t, t_rev, y0, v0).y;
                self.state.v = 0.0;
                t += t_rev;
                continue;
            }
            self.set_motion(end);
            t = next;
        }
    }

    fn set_motion(&mut self, probe: Probe) {
        self.state.y = probe.y;
        self.state.v = probe.v;
    }
}

/// The damping branch under the velocity-sign rule for motion leaving velocity `v` with
/// acceleration `a` and jerk sign `da_dt`: inflation while the muscle contracts. At rest the
/// acceleration decides (the damping force vanishes there on both branches, so it does not depend
/// on the choice), then its rate; at a true equilibrium the branch `current` is kept.
pub fn damping_branch(v: f64, a: f64, da_dt: f64, current: bool) -> bool {
    if v != 0.0 {
        v > 0.0
    } else if a != 0.0 {
        a > 0.0
    } else if da_dt != 0.0 {
        da_dt > 0.0
    } else {
        current
    }
}

/// The lagged pressure over a step: `p(t) = target + dp e^(-t/tau)`.
#[derive(Clone, Copy, Debug)]
struct Lag {
    target: f64,
    dp: f64,
    tau: f64,
}

impl Lag {
    fn pressure(&self, t: f64) -> f64 {
        self.target + self.dp * (-t / self.tau).exp()
    }
}

/// Coefficients per unit mass of one piece of a lagged step (fixed spring and damping branches):
/// `y'' = -(k0 + k1 p) y - (b0 + b1 p) y' + f0 + f1 p`.
#[derive(Clone, Copy, Debug)]
struct LagSegment {
    lag: Lag,
    k0: f64,
    k1: f64,
    b0: f64,
    b1: f64,
    f0: f64,
    f1: f64,
}

impl LagSegment {
    /// State at `t0 + s` from `(y, v)` at `t0` by one fourth-order Magnus step with Gauss nodes on
    /// the system augmented with the forcing: `Omega = s/2 (A1 + A2) + sqrt(3)/12 s^2 [A2, A1]`,
    /// then `x = x* + exp(Omega) (x0 - x*)` about the fixed point `x* = -Omega^-1 omega` of the
    /// affine part. Exact when the coefficients are constant.
    fn magnus(&self, t0: f64, s: f64, y: f64, v: f64) -> Probe {
        const NODE: f64 = 0.288_675_134_594_812_9; // sqrt(3)/6
        const W: f64 = 0.144_337_567_297_406_4; // sqrt(3)/12
        let tau = self.lag.tau;
        let e1 = (-(t0 + (0.5 - NODE) * s) / tau).exp();
        let p1 = self.lag.target + self.lag.dp * e1;
        // p2 - p1 without cancellation: dp e1 (e^(-2 NODE s / tau) - 1).
        let dp12 = self.lag.dp * e1 * (-2.0 * NODE * s / tau).exp_m1();
        let p2 = p1 + dp12;
        let (k1, k2) = (self.k0 + self.k1 * p1, self.k0 + self.k1 * p2);
        let (b1, b2) = (self.b0 + self.b1 * p1, self.b0 + self.b1 * p2);
        let (f1, f2) = (self.f0 + self.f1 * p1, self.f0 + self.f1 * p2);
        let (dk, db, df) = (self.k1 * dp12, self.b1 * dp12, self.f1 * dp12);
        let ws2 = W * s * s;
        let omega = Mat2 {
            a11: ws2 * dk,
            a12: s + ws2 * db,
            a21: -0.5 * s * (k1 + k2) + ws2 * (db * k1 - b1 * dk),
            a22: -0.5 * s * (b1 + b2) - ws2 * dk,
        };
        let (w1, w2) = (-ws2 * df, 0.5 * s * (f1 + f2) + ws2 * (b1 * df - db * f1));
        let e = omega.exp();
        let (y1, v1) = match omega.solve(-w1, -w2) {
            Some((ys, vs)) => {
                let (zy, zv) = e.apply(y - ys, v - vs);
                (ys + zy, vs + zv)
            }
            // Omega is singular only for a zero spring coefficient (validate() rejects it) or a
            // sub-step so short (below ~1e-150 s) that its determinant underflows: then Omega ~ 0.
            None => {
                let (zy, zv) = e.apply(y, v);
                (zy + w1, zv + w2)
            }
        };
        let p = self.lag.pressure(t0 + s);
        let a =
            -(self.k0 + self.k1 * p) * y1 - (self.b0 + self.b1 * p) * v1 + self.f0 + self.f1 * p;
        Probe { y: y1, v: v1, a }
    }
}

/// First zero of the velocity `v(t) = e^(-bt/2) (v0 C(t) + w S(t))` of the constant-coefficient
/// motion from `(y_eq + zy, v0)`, with `w = -k zy - b v0 / 2` and `C = cosh`, `S = sinh(dt)/d` (or
/// cos, sin): `tanh(d t) = -v0 d / w` (or `tan`). Only a starting guess for [`locate_reversal`],
/// NaN when there is none (then it bisects).
fn first_reversal_estimate(k: f64, b: f64, zy: f64, v0: f64) -> f64 {
    let half_b = 0.5 * b;
    let disc = half_b * half_b - k;
    let r = -v0 / (-k * zy - half_b * v0);
    if disc > 0.0 {
        let x = r * disc.sqrt();
        if r > 0.0 && x < 1e-8 {
            r
        } else if r > 0.0 && x < 1.0 {
            r * (x.atanh() / x)
        } else {
            f64::NAN
        }
    } else if disc < 0.0 {
        let omega = (-disc).sqrt();
        let x = r * omega;
        if x >= 0.0 {
            x.atan() / omega
        } else {
            (core::f64::consts::PI + x.atan()) / omega
        }
    } else if r > 0.0 {
        r
    } else {
        f64::NAN
    }
}

/// The time in `(0, hi]` where the velocity of `flow` changes sign, given that it has the sign
/// `dir` just after 0 and not at `hi`: Newton on v with a' as slope, kept inside a shrinking
/// bracket and replaced by bisection when it leaves the bracket or converges too slowly.
fn locate_reversal(flow: impl Fn(f64) -> Probe, dir: f64, hi: f64, guess: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    let mut t = if guess > lo && guess < hi {
        guess
    } else {
        0.5 * hi
    };
    let mut last_step = hi;
    for _ in 0..200 {
        let probe = flow(t);
        if probe.v == 0.0 {
            return t;
        }
        if dir * probe.v > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            return hi;
        }
        let newton = t - probe.v / probe.a;
        let inside = newton > lo && newton < hi;
        if inside && (newton - t).abs() <= 2.0 * f64::EPSILON * t {
            return newton;
        }
        let next = if inside && (newton - t).abs() <= 0.5 * last_step {
            newton
        } else {
            0.5 * (lo + hi)
        };
        last_step = (next - t).abs();
        t = next;
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::{MAX_SUBSTEPS, Plant, PlantParams, Substeps};

    /// Walks the sub-steps of `[ta, tb]`: their number and their longest length.
    fn walk(ta: f64, tb: f64, h_max: f64) -> (usize, f64) {
        let substeps = Substeps::new(ta, tb, h_max);
        let (mut t, mut count, mut longest) = (ta, 0, 0.0_f64);
        while t < tb {
            let (s, next) = substeps.next(t);
            assert!(
                next > t && next <= tb && s > 0.0,
                "[{ta}, {tb}], h_max {h_max}: stuck at {t}"
            );
            (t, count, longest) = (next, count + 1, longest.max(s));
        }
        assert_eq!(t, tb);
        (count, longest)
    }

    #[test]
    fn the_quick_check_passes_only_steps_the_piecewise_check_passes() {
        // Random plants, states (pressures inside and far outside [p_min, p_max]), commands and
        // steps around the cap: wherever check_step answers without cutting the step into
        // pieces, check_pieces agrees, and the two agree on every step.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut unit = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1_u64 << 53) as f64
        };
        let (mut quick, mut refused) = (0, 0);
        for _ in 0..20_000 {
            let prm = PlantParams {
                m0: 10_f64.powf(-12.0 + 12.0 * unit()),
                load: 0.0,
                tau_p: 10_f64.powf(-4.0 + 5.0 * unit()),
                b11: 0.1 * unit(),
                b21: 0.1 * unit(),
                ..PlantParams::default()
            };
            assert_eq!(prm.validate(), Ok(()));
            let mut plant = Plant::new(prm, 0.0, 0.0);
            let mut state = plant.state();
            state.p = -2e6 + 1e7 * unit();
            plant.set_state(state);
            let p_cmd = -1e6 + 3e6 * unit();
            let h = 10_f64.powf(-6.0 + 9.0 * unit());
            let full = plant.check_pieces(p_cmd, h);
            assert_eq!(
                plant.check_step(p_cmd, h),
                full,
                "{prm:?}, p {}, p_cmd {p_cmd}, h {h}",
                state.p
            );
            let shortest = plant.h_max_over(&[prm.p_min, prm.p_max, state.p]);
            if h / shortest <= 0.5 * MAX_SUBSTEPS {
                quick += 1;
            }
            if full.is_err() {
                refused += 1;
            }
        }
        // Both answers occur often enough for the agreement to mean something.
        assert!(
            quick > 2_000 && refused > 2_000,
            "{quick} quick, {refused} refused"
        );
    }

    #[test]
    fn substeps_keep_to_h_max_where_it_needs_few_enough() {
        // The rig's lag (30 ms) and a stiffness bound of 70 us: ceil(1.2 s / 70 us) sub-steps.
        let (count, longest) = walk(0.0, 1.2, 7e-5);
        assert_eq!(count, (1.2_f64 / 7e-5).ceil() as usize);
        assert!(longest <= 7e-5 * (1.0 + 1e-12), "{longest}");
        let (count, _) = walk(0.25, 0.25 + 1e-3, 1.0);
        assert_eq!(count, 1);
    }

    #[test]
    fn substeps_are_at_most_max_substeps_however_small_h_max_is() {
        // A stiffness bound that would ask for 1e12 sub-steps, one of 0 (an overflowing damping
        // rate per mass), one below any time step and one on the longest piece: each takes
        // MAX_SUBSTEPS, give or take the one that rounding can add. Cut to a millionth of what
        // was left at each sub-step instead, as before, the 0 case took 2.2e7.
        let cases = [
            (0.0, 1e3, 1e-9),
            (0.0, 40.0, 0.0),
            (1.0, 2.0, 5e-324),
            (0.0, f64::MAX, 1e150),
        ];
        for (ta, tb, h_max) in cases {
            let (count, _) = walk(ta, tb, h_max);
            let near = (count as f64 - MAX_SUBSTEPS).abs() <= 1.0;
            assert!(near, "[{ta}, {tb}], h_max {h_max}: {count} sub-steps");
        }
    }
}
