//! What the rig's position sensor gives the controller: the true contraction `y`, delayed,
//! disturbed by white noise and quantized to the encoder's resolution (`y_meas`), and a velocity
//! estimated from `y_meas` by a filtered differentiator (`v_est`), as a rig without a velocity
//! sensor has to.
//!
//! The signal path at a sample time `t_k`:
//!
//! ```text
//! y --delay--> y(t_k - delay) --+ noise n_k--> quantize(., resolution) = y_meas --D(s)--> v_est
//! ```
//!
//! - **Delay**: the latest input sample taken no later than `t_k - delay` (a sample-and-hold of the
//!   past input; before the first sample, the value at the start). With a delay of N
//!   communication steps the output is the input of N steps before, exactly.
//! - **Noise**: `n_k ~ N(0, noise_sd^2)`, one draw per sample from `ChaCha8Rng::seed_from_u64(seed)`,
//!   so a run is reproducible and two sensors with different seeds differ.
//! - **Quantization**: rounded to the nearest multiple of `resolution` (0 = none); the error is at
//!   most half a step.
//! - **Velocity**: `D(s) = s / (1 + s / w_c)^n`, `w_c = 2 pi cutoff`, `n = order`: a differentiator
//!   behind an n-th order low-pass, realised as n first-order stages `x_i' = w_c (x_{i-1} - x_i)`
//!   (`x_0 = y_meas`), so `v_est = w_c (x_{n-1} - x_n) = x_n'`. Each stage is discretised by the
//!   bilinear (Tustin) rule over the actual step, which keeps the phase of `D` exact up to the
//!   frequency warping `tan(w h / 2) / (w h / 2)` (1 + 2e-9 at 0.25 Hz and h = 1e-4 s).
//!
//! A sensor at rest starts in steady state: the filter stages hold `y_meas(t_0)`, so `v_est = 0`.
//!
//! The state is committed once per sample ([`Sensor::commit`]); [`Sensor::measure`] evaluates the
//! outputs for an input at a later time without changing anything, so a master may read the
//! outputs as often as it likes.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution as _, StandardNormal};

use crate::plant::ParamError;

/// Two sample times closer than this \[s\] are the same time: far below any usable step, far above
/// the rounding of `t = t0 + n h` over any run.
const SAME_TIME: f64 = 1e-9;

/// The highest order of the velocity filter.
pub const MAX_ORDER: usize = 4;

/// Parameters of the sensor. Field names are the FMU parameter names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorParams {
    /// Quantization step of the position reading \[m\]; 0 = none.
    pub resolution: f64,
    /// Standard deviation of the white noise added before quantization \[m\]; 0 = none.
    pub noise_sd: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Transport delay of the position reading \[s\].
    pub delay: f64,
    /// Cutoff frequency of the velocity filter \[Hz\].
    pub cutoff: f64,
    /// Order of the velocity filter's low-pass, 1 to [`MAX_ORDER`].
    pub order: usize,
}

impl SensorParams {
    /// A linear incremental encoder of the kind such a rig uses: 1 µm resolution, no noise beyond
    /// its quantization (an encoder counts; noise is for modelling an analogue sensor), no delay
    /// beyond the controller's own sampling, and a second-order 50 Hz velocity filter, which
    /// lags the 0.25 Hz reference by 0.57° and smooths the 1 µm steps (0.01 m/s per count and
    /// sample at 10 kHz, unfiltered) to about 1e-4 m/s.
    pub const ENCODER: SensorParams = SensorParams {
        resolution: 1e-6,
        noise_sd: 0.0,
        seed: 1,
        delay: 0.0,
        cutoff: 50.0,
        order: 2,
    };

    /// Rejects non-finite or negative values, a zero cutoff and an order outside 1..=MAX_ORDER.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value, reason) in [
            (
                "resolution",
                self.resolution,
                "a quantization step cannot be negative (0 = none)",
            ),
            (
                "noise_sd",
                self.noise_sd,
                "a standard deviation cannot be negative",
            ),
            ("delay", self.delay, "a transport delay cannot be negative"),
            (
                "cutoff",
                self.cutoff,
                "the velocity filter needs a positive cutoff frequency",
            ),
        ] {
            if !value.is_finite() {
                return Err(ParamError {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
            let bad = if name == "cutoff" {
                value <= 0.0
            } else {
                value < 0.0
            };
            if bad {
                return Err(ParamError {
                    name,
                    value,
                    reason,
                });
            }
        }
        if !(1..=MAX_ORDER).contains(&self.order) {
            return Err(ParamError {
                name: "order",
                value: self.order as f64,
                reason: "the velocity filter's order must be 1 to 4",
            });
        }
        Ok(())
    }
}

impl Default for SensorParams {
    fn default() -> Self {
        Self::ENCODER
    }
}

/// One committed sample of the input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// True position \[m\].
    pub y: f64,
}

/// The sensor's state after the last committed sample: everything [`Sensor::commit`] changes.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorState {
    /// Past input samples still needed by the delay, oldest first (never empty).
    pub history: VecDeque<Sample>,
    /// Filter stages `x_1..x_order` at the last sample (unused entries are 0).
    pub stages: [f64; MAX_ORDER],
    /// `y_meas` at the last sample: the filter's input there.
    pub y_meas: f64,
    /// Time of the last sample \[s\].
    pub t: f64,
    /// Noise of the last sample \[m\].
    pub noise_last: f64,
    /// Noise of the next sample \[m\].
    pub noise_next: f64,
    /// Position of the noise generator in its stream (ChaCha8 word position).
    pub word_pos: u128,
}

/// The sensor: parameters, generator and state.
#[derive(Clone, Debug)]
pub struct Sensor {
    params: SensorParams,
    rng: ChaCha8Rng,
    state: SensorState,
}

/// What the sensor outputs at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Measured position \[m\].
    pub y_meas: f64,
    /// Estimated velocity [m/s].
    pub v_est: f64,
}

impl Sensor {
    /// A sensor at rest at `y0` from time `t0`, with its first sample committed.
    pub fn new(params: SensorParams, t0: f64, y0: f64) -> Result<Self, ParamError> {
        params.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let noise_last = draw(&mut rng, params.noise_sd);
        let y_meas = quantize(y0 + noise_last, params.resolution);
        let mut stages = [0.0; MAX_ORDER];
        stages[..params.order].fill(y_meas);
        let noise_next = draw(&mut rng, params.noise_sd);
        let word_pos = rng.get_word_pos();
        let history = VecDeque::from([Sample { t: t0, y: y0 }]);
        let state = SensorState {
            history,
            stages,
            y_meas,
            t: t0,
            noise_last,
            noise_next,
            word_pos,
        };
        Ok(Sensor { params, rng, state })
    }

    /// A sensor in a state that [`Sensor::state`] returned, with the same parameters.
    pub fn with_state(params: SensorParams, state: SensorState) -> Result<Self, ParamError> {
        params.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        rng.set_word_pos(state.word_pos);
        Ok(Sensor { params, rng, state })
    }

    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// The committed state.
    pub fn state(&self) -> &SensorState {
        &self.state
    }

    /// The reading at the last committed sample.
    pub fn last(&self) -> Reading {
        let n = self.params.order;
        let below = if n == 1 {
            self.state.y_meas
        } else {
            self.state.stages[n - 2]
        };
        Reading {
            y_meas: self.state.y_meas,
            v_est: self.omega() * (below - self.state.stages[n - 1]),
        }
    }

    /// The reading for input `y` at time `t` (at or after the last sample), without committing it.
    pub fn measure(&self, t: f64, y: f64) -> Reading {
        self.advance(t, y).0
    }

    /// Commits the sample `y` at time `t` (at or after the last sample): the reading there becomes
    /// the state's, the sample joins the delay line and the next sample's noise is drawn. A sample
    /// at the time of the last one replaces its input and keeps its noise.
    pub fn commit(&mut self, t: f64, y: f64) -> Reading {
        let (reading, stages) = self.advance(t, y);
        let s = &mut self.state;
        s.stages = stages;
        s.y_meas = reading.y_meas;
        if t - s.t > SAME_TIME {
            s.noise_last = s.noise_next;
            s.noise_next = draw(&mut self.rng, self.params.noise_sd);
            s.word_pos = self.rng.get_word_pos();
        }
        s.t = t;
        match s.history.back_mut() {
            Some(last) if t - last.t <= SAME_TIME => *last = Sample { t, y },
            _ => s.history.push_back(Sample { t, y }),
        }
        // Later samples are read at times after t, so only the newest one at or before
        // t - delay and those after it are needed.
        let horizon = t - self.params.delay + SAME_TIME;
        while s.history.len() > 1 && s.history[1].t <= horizon {
            s.history.pop_front();
        }
        reading
    }

    fn omega(&self) -> f64 {
        std::f64::consts::TAU * self.params.cutoff
    }

    /// The reading and the filter stages at `(t, y)` from the committed state.
    fn advance(&self, t: f64, y: f64) -> (Reading, [f64; MAX_ORDER]) {
        let s = &self.state;
        let same_sample = t - s.t <= SAME_TIME;
        let delayed = self.delayed(t, y);
        let noise = if same_sample {
            s.noise_last
        } else {
            s.noise_next
        };
        let y_meas = quantize(delayed + noise, self.params.resolution);
        let h = (t - s.t).max(0.0);
        let half = 0.5 * self.omega() * h;
        let (a, b) = ((1.0 - half) / (1.0 + half), half / (1.0 + half));
        let mut stages = s.stages;
        let (mut input_new, mut input_old) = (y_meas, s.y_meas);
        for x in stages.iter_mut().take(self.params.order) {
            let old = *x;
            *x = a * old + b * (input_new + input_old);
            (input_new, input_old) = (*x, old);
        }
        let n = self.params.order;
        let below = if n == 1 { y_meas } else { stages[n - 2] };
        (
            Reading {
                y_meas,
                v_est: self.omega() * (below - stages[n - 1]),
            },
            stages,
        )
    }

    /// The input `delay` before `t`: the newest sample at or before `t - delay`, or `y` itself when
    /// there is no delay.
    fn delayed(&self, t: f64, y: f64) -> f64 {
        if self.params.delay <= SAME_TIME {
            return y;
        }
        let cut = t - self.params.delay + SAME_TIME;
        let h = &self.state.history;
        h.iter().rev().find(|s| s.t <= cut).unwrap_or(&h[0]).y
    }
}

fn draw(rng: &mut ChaCha8Rng, sd: f64) -> f64 {
    if sd == 0.0 {
        return 0.0;
    }
    let z: f64 = StandardNormal.sample(rng);
    sd * z
}

/// `x` rounded to the nearest multiple of `step` (`x` itself when `step` is 0).
pub fn quantize(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        (x / step).round() * step
    } else {
        x
    }
}
