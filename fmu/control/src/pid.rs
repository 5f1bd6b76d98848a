//! The paper's PID: `u = bias + Kp e + Ki int(e) + Kd (x_r' - x2)` with the holding pressure as
//! bias (a bumpless start from rest) and anti-windup by freezing the integral while saturated.

use pam_model::PlantParams;

use crate::ControlError;

/// PID gains and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain [Pa/m] (paper: 1e7).
    pub kp: f64,
    /// Integral gain [Pa/(m s)] (paper: 2.1e8).
    pub ki: f64,
    /// Derivative gain on the velocity error [Pa s/m] (paper: 1e3).
    pub kd: f64,
    /// Constant bias \[Pa\]: the holding pressure at y = 0 of the plant model, for a bumpless start
    /// (docs/paper-reading.md, "Controllers").
    pub bias: f64,
    /// Lower pressure limit \[Pa\].
    pub p_min: f64,
    /// Upper pressure limit \[Pa\].
    pub p_max: f64,
}

impl PidGains {
    /// The paper's gains, with the bias and the limits of the nominal plant
    /// ([`PlantParams::NOMINAL`]).
    pub const PAPER: Self = Self::paper(
        PlantParams::NOMINAL.holding_pressure(0.0),
        PlantParams::NOMINAL.p_min,
        PlantParams::NOMINAL.p_max,
    );

    /// The paper's gains with `bias` and the limits.
    pub const fn paper(bias: f64, p_min: f64, p_max: f64) -> Self {
        Self {
            kp: 1e7,
            ki: 2.1e8,
            kd: 1e3,
            bias,
            p_min,
            p_max,
        }
    }
}

/// The PID output at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidOutput {
    /// Command after saturation \[Pa\].
    pub u: f64,
    /// Whether the command was clipped, which freezes the integral over the next step.
    pub saturated: bool,
}

/// The PID with its integral state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid {
    gains: PidGains,
    integral: f64,
}

impl Pid {
    /// A PID with zero integral; all gains finite and `p_max > p_min`.
    pub fn new(gains: PidGains) -> Result<Self, ControlError> {
        let named = [
            ("Kp", gains.kp),
            ("Ki", gains.ki),
            ("Kd", gains.kd),
            ("bias", gains.bias),
            ("p_min", gains.p_min),
            ("p_max", gains.p_max),
        ];
        if let Some((name, value)) = named.into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::InvalidDesign { name, value });
        }
        if gains.p_max <= gains.p_min {
            return Err(ControlError::InvalidDesign {
                name: "p_max",
                value: gains.p_max,
            });
        }
        Ok(Self {
            gains,
            integral: 0.0,
        })
    }

    /// The command for position error `e = x_r - x1` \[m\] and velocity error `x_r' - x2` [m/s].
    pub fn output(&self, e: f64, e_dot: f64) -> PidOutput {
        let g = &self.gains;
        let raw = g.bias + g.kp * e + g.ki * self.integral + g.kd * e_dot;
        let u = raw.clamp(g.p_min, g.p_max);
        PidOutput {
            u,
            saturated: u != raw,
        }
    }

    /// Integrates the error held over a step of `h` \[s\] (rectangle rule), unless the output at
    /// the start of the step was saturated.
    pub fn advance(&mut self, e: f64, saturated: bool, h: f64) {
        if !saturated {
            self.integral += h * e;
        }
    }

    /// The gains and limits.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// The integral of the error [m s], for FMU state snapshots.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Restores the integral from a snapshot.
    pub fn set_integral(&mut self, integral: f64) {
        self.integral = integral;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bias_is_output_at_zero_error() {
        let pid = Pid::new(PidGains::paper(30_304.29, 0.0, 700e3)).unwrap();
        assert_eq!(pid.output(0.0, 0.0).u, 30_304.29);
    }

    /// Integration stops while the output is clipped (anti-windup) and resumes after.
    #[test]
    fn integral_frozen_while_saturated() {
        let mut pid = Pid::new(PidGains::paper(0.0, 0.0, 700e3)).unwrap();
        let out = pid.output(1.0, 0.0);
        assert!(out.saturated && out.u == 700e3);
        pid.advance(1.0, out.saturated, 1e-4);
        assert_eq!(pid.integral(), 0.0);
        let out = pid.output(1e-3, 0.0);
        assert!(!out.saturated);
        assert_eq!(out.u, 1e7 * 1e-3);
        pid.advance(1e-3, out.saturated, 1e-4);
        assert_eq!(pid.integral(), 1e-4 * 1e-3);
    }

    #[test]
    fn invalid_limits_are_errors() {
        let err = Pid::new(PidGains::paper(0.0, 10.0, 5.0)).unwrap_err();
        assert!(matches!(
            err,
            ControlError::InvalidDesign { name: "p_max", .. }
        ));
    }
}
