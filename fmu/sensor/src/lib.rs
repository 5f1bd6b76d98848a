//! The PamSensor FMU: what the paper's rig gives the controller instead of the plant's exact
//! state. The true contraction `y` goes in; the delayed, noisy, quantized reading `y_meas` and the
//! velocity `v_est` of a filtered differentiator come out (`pam_model::sensor` has the signal path
//! and its discretisation).
//!
//! The defaults are those of a linear incremental encoder of such a rig
//! ([`SensorParams::ENCODER`]): 1 µm resolution, no noise beyond the quantization, no delay beyond
//! the controller's sampling, a second-order 50 Hz velocity filter. The noise generator and the
//! delay line are part of the FMU state, so a restored state continues bit for bit.

#![forbid(unsafe_code)]

use std::collections::VecDeque;

use fmi2_export::{
    Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
};
use pam_model::sensor::{MAX_ORDER, Sample, SensorState};
use pam_model::{Sensor, SensorParams};

const Y: &[u32] = &[vr::y];

fmi2_export::variables! {
    /// The input, the outputs, then the parameters of [`SensorParams`], starting from
    /// [`SensorParams::ENCODER`].
    const VARIABLES, mod vr, from 0;
    read fn params -> SensorParams = SensorParams::ENCODER;
    y: Real input(0.0).unit("m"), "True contraction (PamPlant's y)";
    y_meas: Real output().unit("m").depends_on(Y),
        "Measured contraction: y delayed by delay, plus white noise, rounded to a multiple of resolution";
    v_est: Real output().unit("m/s").depends_on(Y),
        "Estimated velocity: y_meas through s / (1 + s / (2 pi cutoff))^order, discretised by Tustin's rule";
    resolution: Real parameter().unit("m").min(0.0), "Quantization step of the reading (0 = none; an encoder's count)"
        => resolution;
    noise_sd: Real parameter().unit("m").min(0.0), "Standard deviation of the white noise added before quantization (0 = none)"
        => noise_sd;
    seed: Integer parameter(SensorParams::ENCODER.seed as i32).min(0.0),
        "Seed of the noise generator (ChaCha8): equal seeds give equal noise, other seeds other noise";
    delay: Real parameter().unit("s").min(0.0), "Transport delay of the reading (exact in whole communication steps)"
        => delay;
    cutoff: Real parameter().unit("Hz").min(0.0), "Cutoff frequency of the velocity filter (positive)" => cutoff;
    order: Integer parameter(SensorParams::ENCODER.order as i32).min(1.0).max(MAX_ORDER as f64),
        "Order of the velocity filter's low-pass (1 to 4)";
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PamSensor",
    model_name: "PamSensor",
    description: "Position sensor of the PAM rig: delayed, noisy, quantized contraction y_meas and a filtered-differentiator \
                  velocity v_est, as a rig without a velocity sensor gives them to the controller",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    extra_units: &[],
    default_experiment: (0.0, 20.0, 1e-4),
    // A sampled device (delay line, noise draws, a filter discretised over the step): no
    // continuous states for a solver to integrate.
    model_exchange: false,
};

/// The sensor parameters: the bound ones and the two integers (the layer keeps them in range).
fn read_params(values: &Values) -> SensorParams {
    let mut p = params(values);
    p.seed = u64::try_from(values.integer(vr::seed)).unwrap_or_default();
    p.order = usize::try_from(values.integer(vr::order)).unwrap_or(1);
    p
}

/// A sensor at rest at the input `y` from `time`.
fn build(values: &Values, time: f64) -> Result<Sensor, ModelError> {
    Sensor::new(read_params(values), time, values.real(vr::y))
        .map_err(|e| ModelError::parameter(e.name, e.value, e.reason))
}

/// The sensor FMU: the sensor once initialization has given it its parameters.
#[derive(Clone, Debug)]
pub struct PamSensor {
    sensor: Option<Sensor>,
}

impl PamSensor {
    fn sensor(&self) -> Result<&Sensor, ModelError> {
        self.sensor
            .as_ref()
            .ok_or_else(|| ModelError::new("PamSensor: no sensor before initialization"))
    }
}

fn write(values: &mut Values, reading: pam_model::sensor::Reading) {
    values.set_real(vr::y_meas, reading.y_meas);
    values.set_real(vr::v_est, reading.v_est);
}

impl Model for PamSensor {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        PamSensor { sensor: None }
    }

    fn init_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError> {
        let sensor = build(values, time)?;
        write(values, sensor.last());
        self.sensor = Some(sensor);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        let time = self.sensor().map_or(0.0, |s| s.state().t);
        let sensor = build(values, time)?;
        let p = sensor.params();
        log.info(&format!(
            "PamSensor: resolution {} m, noise {} m (seed {}), delay {} s, velocity filter order {} at {} Hz",
            p.resolution, p.noise_sd, p.seed, p.delay, p.order, p.cutoff
        ));
        write(values, sensor.last());
        self.sensor = Some(sensor);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), ModelError> {
        let reading = self.sensor()?.measure(time, values.real(vr::y));
        write(values, reading);
        Ok(())
    }

    /// Commits the sample at the step's start: the input there joins the delay line, the filter
    /// advances to it and the next sample's noise is drawn.
    fn do_step(&mut self, values: &mut Values, time: f64, _step: f64) -> Result<(), ModelError> {
        let y = values.real(vr::y);
        self.sensor
            .as_mut()
            .ok_or_else(|| ModelError::new("PamSensor: no sensor before initialization"))?
            .commit(time, y);
        Ok(())
    }

    /// The committed state (delay line, filter stages, noise and the generator's position); the
    /// parameters are variable values, read again on restore.
    fn save(&self, out: &mut StateWriter) {
        out.bool(self.sensor.is_some());
        let Some(sensor) = &self.sensor else {
            return;
        };
        // The parameters the sensor was built with: in Initialization Mode, and in the error
        // state after a failed exit from it, the variables may already hold others.
        let p = sensor.params();
        out.f64(p.resolution);
        out.f64(p.noise_sd);
        out.u64(p.seed);
        out.f64(p.delay);
        out.f64(p.cutoff);
        out.u64(p.order as u64);
        let s = sensor.state();
        out.u64(s.history.len() as u64);
        for sample in &s.history {
            out.f64(sample.t);
            out.f64(sample.y);
        }
        for x in s.stages {
            out.f64(x);
        }
        out.f64(s.y_meas);
        out.f64(s.t);
        out.f64(s.noise_last);
        out.f64(s.noise_next);
        out.u64((s.word_pos >> 64) as u64);
        out.u64(s.word_pos as u64);
    }

    fn restore(&mut self, _values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        if !input.bool("sensor present")? {
            self.sensor = None;
            return Ok(());
        }
        let params = SensorParams {
            resolution: input.f64("resolution")?,
            noise_sd: input.f64("noise_sd")?,
            seed: input.u64("seed")?,
            delay: input.f64("delay")?,
            cutoff: input.f64("cutoff")?,
            order: usize::try_from(input.u64("order")?)
                .map_err(|_| StateError::Malformed("filter order"))?,
        };
        let len = input.u64("delay line length")?;
        if len == 0 {
            return Err(StateError::Malformed("empty delay line"));
        }
        let mut history = VecDeque::new();
        for _ in 0..len {
            let t = input.f64("sample time")?;
            let y = input.f64("sample value")?;
            if history.back().is_some_and(|s: &Sample| s.t > t) {
                return Err(StateError::Malformed("delay line out of time order"));
            }
            history.push_back(Sample { t, y });
        }
        let mut stages = [0.0; MAX_ORDER];
        for x in &mut stages {
            *x = input.f64("filter stage")?;
        }
        let y_meas = input.f64("y_meas")?;
        let t = input.f64("sample time")?;
        let noise_last = input.f64("noise")?;
        let noise_next = input.f64("next noise")?;
        let word_pos = (u128::from(input.u64("generator position")?) << 64)
            | u128::from(input.u64("generator position")?);
        let state = SensorState {
            history,
            stages,
            y_meas,
            t,
            noise_last,
            noise_next,
            word_pos,
        };
        self.sensor = Some(
            Sensor::with_state(params, state)
                .map_err(|_| StateError::Malformed("sensor parameters"))?,
        );
        Ok(())
    }
}

fmi2_export::export_fmu!(PamSensor);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<PamSensor>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/PamSensor.xml"
        ));
    }

    #[test]
    fn table_defaults_are_the_encoder() {
        assert_eq!(
            read_params(&Values::from_table(&VARIABLES)),
            SensorParams::ENCODER
        );
    }
}
