//! The paper's reference trajectory: `y_ref = offset - amplitude cos(2 pi freq t)`, starting at
//! rest at `offset - amplitude` (0 m by default) and rising to `offset + amplitude`.

use core::f64::consts::TAU;

use crate::plant::ParamError;

/// A cosine reference with analytic derivatives. Field names are the FMU parameter names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Mean contraction \[m\].
    pub offset: f64,
    /// Half the stroke \[m\].
    pub amplitude: f64,
    /// Frequency \[Hz\].
    pub freq: f64,
}

impl Reference {
    /// The paper's trajectory: 0 to 25 mm at 0.25 Hz.
    pub const PAPER: Self = Self {
        offset: 0.0125,
        amplitude: 0.0125,
        freq: 0.25,
    };
}

impl Default for Reference {
    /// [`Reference::PAPER`].
    fn default() -> Self {
        Self::PAPER
    }
}

impl Reference {
    /// `(y_ref, v_ref, a_ref)` at time `t` \[s\], in m, m/s, m/s^2.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let w = TAU * self.freq;
        let (sin, cos) = (w * t).sin_cos();
        (
            self.offset - self.amplitude * cos,
            self.amplitude * w * sin,
            self.amplitude * w * w * cos,
        )
    }

    /// Rejects non-finite values, a negative amplitude (a phase shift, not a stroke) and a negative
    /// frequency.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value) in [
            ("offset", self.offset),
            ("amplitude", self.amplitude),
            ("freq", self.freq),
        ] {
            if !value.is_finite() {
                return Err(ParamError {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if self.amplitude < 0.0 {
            return Err(ParamError {
                name: "amplitude",
                value: self.amplitude,
                reason: "cannot be negative",
            });
        }
        if self.freq < 0.0 {
            return Err(ParamError {
                name: "freq",
                value: self.freq,
                reason: "cannot be negative",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences() {
        let r = Reference::default();
        let dt = 1e-5;
        for t in [0.0, 0.3, 1.7, 3.9] {
            let (y, v, a) = r.eval(t);
            let (yp, vp, _) = r.eval(t + dt);
            let (ym, vm, _) = r.eval(t - dt);
            // Central differences are good to O(dt^2 w^3 A) ~ 1e-12 here.
            assert!(((yp - ym) / (2.0 * dt) - v).abs() < 1e-9);
            assert!(((vp - vm) / (2.0 * dt) - a).abs() < 1e-9);
            assert!(((yp - 2.0 * y + ym) / (dt * dt) - a).abs() < 1e-4);
        }
    }

    #[test]
    fn starts_at_rest_at_the_bottom_and_peaks_at_half_period() {
        let r = Reference::default();
        assert_eq!(r.eval(0.0).0, 0.0);
        assert_eq!(r.eval(0.0).1, 0.0);
        assert!((r.eval(2.0).0 - 0.025).abs() < 1e-15);
    }

    #[test]
    fn validate_names_the_parameter() {
        let bad = Reference {
            freq: -1.0,
            ..Reference::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "freq");
        assert!(Reference::default().validate().is_ok());
    }
}
