//! The NdotsController FMU: the paper's T-S fuzzy (PDC) tracking controller with the nonlinear
//! disturbance observer (NDOTS): eq 18 with `eta = F0/M - g + d_hat`, `d_hat` from eqs 25-27.
//!
//! The T-S part (variables, design, gain synthesis at the end of initialization, outputs) is
//! TsController's, [`controller_fmu::ts`]; this crate adds the observer, which integrates with
//! the communication step it is given, and the choice of the inverted input gain.

#![forbid(unsafe_code)]

use controller_fmu::ts::{self, LawDesign, PressureSample, Synthesis};
use fmi2_export::{
    Log, Model, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values, Variable,
    table,
};
use pam_control::{DisturbanceObserver, Inversion, Subsystem, TsLaw};

const STATE_INPUTS: &[u32] = &[ts::vr::y, ts::vr::v];

/// The observer's variables, after TsController's.
mod observer {
    use super::{Gains, STATE_INPUTS};

    fmi2_export::variables! {
        /// The estimate, the observer gains bound to [`Gains`] and the choice of inversion.
        pub const ROWS, mod vr, from controller_fmu::ts::ROWS as u32;
        read pub fn gains -> Gains = Gains::PAPER;
        d_hat: Real output().unit("m/s2").depends_on(STATE_INPUTS),
            "Disturbance estimate d_hat = z + c1 y + c2 v (eq 25)";
        c1: Real parameter().unit("1/s2"), "Observer gain on the position (eq 27; cancels in the estimate)" => c1;
        c2: Real parameter().unit("1/s").min(0.0),
            "Observer gain on the velocity per second (eq 30: c2 > 0), the rate of d_tilde' = -c2 d_tilde. The \
             paper prints 0.003: read per 1e-4 s sample (this default) that is 30 1/s, read per second 0.003 1/s \
             (a 333 s time constant: NDOTS would equal TS). The forward-Euler observer needs c2 h < 2: \
             initialization refuses a larger c2 at the default step 1e-4 s, and a step refuses it at its own h" => c2;
        inversion: Integer parameter(0).min(0.0).max(1.0),
            "Input gain the law inverts: 0 the paper's fuzzy blend, 1 the exact f(y, v)";
    }
}

/// Value references: TsController's, then the observer's.
mod vr {
    pub use super::observer::vr::*;
    pub use controller_fmu::ts::vr::*;
}

static VARIABLES: [Variable; ts::ROWS + observer::ROWS.len()] =
    table(&[&ts::VARIABLES, &observer::ROWS]);

/// The observer gains of eq 27.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gains {
    c1: f64,
    c2: f64,
}

impl Gains {
    /// The paper's gains read as in docs/paper-reading.md, "Controllers": the printed 0.003 is per
    /// sample of 1e-4 s, so c2 = 30 1/s; c1 cancels.
    const PAPER: Gains = Gains {
        c1: -5000.0,
        c2: 30.0,
    };
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "NdotsController",
    model_name: "NdotsController",
    description: "Nonlinear disturbance observer based T-S fuzzy tracking controller of the PAM (NDOTS: eqs 18, 25-27) \
                  with gains from LMIs solved by Clarabel at the end of initialization",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    extra_units: ts::EXTRA_UNITS,
    default_experiment: (0.0, 20.0, 1e-4),
    model_exchange: false,
};

/// Everything the synthesis and the observer depend on, as read from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Design {
    ts: ts::Design,
    gains: Gains,
    inversion: Inversion,
}

/// The parameter `inversion`: 0 the fuzzy blend, 1 the exact premise (the layer enforces 0..=1).
fn inversion_from_index(i: i32) -> Inversion {
    if i == 1 {
        Inversion::ExactPremise
    } else {
        Inversion::FuzzyBlend
    }
}

impl Design {
    /// An observer with `d_hat = 0` at the state `(y, v)`.
    fn observer_at(&self, y: f64, v: f64) -> Result<DisturbanceObserver, ModelError> {
        DisturbanceObserver::new(self.gains.c1, self.gains.c2, y, v)
            .map_err(|e| ModelError::new(format!("{}: {e}", Self::MODEL)))
    }
}

/// Refuses a step `h` \[s\] at which the forward-Euler observer diverges, with the reason.
fn check_step(observer: &DisturbanceObserver, h: f64) -> Result<(), ModelError> {
    observer
        .check_step(h)
        .map_err(|e| ModelError::new(format!("{}: {e}", Design::MODEL)))
}

impl Design {
    /// Checks c1 and c2 (eq 30) and, since FMI tells no step before the first one, `c2 h` at the
    /// default experiment's step.
    fn check_observer(&self) -> Result<(), ModelError> {
        check_step(&self.observer_at(0.0, 0.0)?, INFO.default_experiment.2)
    }
}

impl LawDesign for Design {
    const MODEL: &'static str = "NdotsController";

    fn from_values(values: &Values) -> Self {
        Design {
            ts: ts::Design::from_values(values),
            gains: observer::gains(values),
            inversion: inversion_from_index(values.integer(vr::inversion)),
        }
    }

    fn synthesize(&self) -> Result<TsLaw, ModelError> {
        self.check_observer()?;
        self.ts.synthesize(self.inversion, Self::MODEL)
    }
}

/// The controller: the design it was built from, the resulting law and the observer.
#[derive(Clone, Debug)]
pub struct NdotsController {
    synthesis: Synthesis<Design>,
    /// Started at the first state seen after initialization, with `d_hat = 0` there.
    observer: Option<DisturbanceObserver>,
    pressure: PressureSample,
}

/// Evaluates the law at the inputs with the estimate `d_hat` and the pressure sample and writes
/// the outputs.
fn write_outputs(law: &TsLaw, d_hat: f64, pressure: &PressureSample, values: &mut Values) {
    ts::write_outputs(law, d_hat, pressure, values);
    values.set_real(vr::d_hat, d_hat);
}

impl NdotsController {
    /// The law, and the observer, started at the measured state if it has not been yet.
    fn running(
        &mut self,
        values: &Values,
    ) -> Result<(&TsLaw, &mut DisturbanceObserver), ModelError> {
        let (design, law) = self.synthesis.get()?;
        let observer = match self.observer {
            Some(o) => o,
            None => design.observer_at(values.real(vr::y), values.real(vr::v))?,
        };
        Ok((law, self.observer.insert(observer)))
    }
}

impl Model for NdotsController {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        NdotsController {
            synthesis: Synthesis::new(),
            observer: None,
            pressure: PressureSample::new(),
        }
    }

    /// A new controller that keeps the synthesised law for a design that comes back.
    fn reset(&mut self) {
        let mut synthesis = std::mem::take(&mut self.synthesis);
        synthesis.reset();
        *self = NdotsController {
            synthesis,
            ..Self::new()
        };
    }

    fn init_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        // The observer starts after initialization; until then d_hat = 0.
        self.pressure.take(values);
        let (_, law) = self.synthesis.law_for(values)?;
        ts::write_design(law, values);
        write_outputs(law, 0.0, &self.pressure, values);
        Ok(())
    }

    fn exit_initialization(&mut self, values: &mut Values, log: &Log) -> Result<(), ModelError> {
        let (design, law) = self.synthesis.law_for(values)?;
        ts::log_gains(log, Design::MODEL, law, &design.ts);
        log.info(&format!(
            "NdotsController: observer c1 = {} 1/s2, c2 = {} 1/s, inversion {:?}",
            design.gains.c1, design.gains.c2, design.inversion
        ));
        ts::write_design(law, values);
        self.pressure.take(values);
        write_outputs(law, 0.0, &self.pressure, values);
        self.observer = None;
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _time: f64) -> Result<(), ModelError> {
        let pressure = self.pressure;
        let (law, observer) = self.running(values)?;
        let d_hat = observer.estimate(values.real(vr::y), values.real(vr::v));
        write_outputs(law, d_hat, &pressure, values);
        Ok(())
    }

    /// Advances the observer over the step by forward Euler from the state at `time`, with the
    /// command the law applies there: the `p_cmd` and `subsystem` that the outputs hold at `time`.
    fn do_step(&mut self, values: &mut Values, _time: f64, step: f64) -> Result<(), ModelError> {
        let (law, observer) = self.running(values)?;
        check_step(observer, step)?;
        let subsystem = Subsystem::from_number(values.integer(vr::subsystem))
            .ok_or_else(|| ModelError::new("NdotsController: no subsystem scheduled"))?;
        let (y, v) = (values.real(vr::y), values.real(vr::v));
        observer.advance(law.model(subsystem), y, v, values.real(vr::p_cmd), step);
        self.pressure.take(values);
        Ok(())
    }

    fn save(&self, out: &mut StateWriter) {
        self.synthesis.save(out);
        out.bool(self.observer.is_some());
        out.f64(self.observer.map_or(0.0, |o| o.z()));
        self.pressure.save(out);
    }

    fn restore(&mut self, values: &Values, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.synthesis.restore(input)?;
        let started = input.bool("observer started")?;
        let z = input.f64("observer z")?;
        self.observer = match (self.synthesis.pending(), started) {
            (true, true) => {
                let mut o = Design::from_values(values)
                    .observer_at(0.0, 0.0)
                    .map_err(|_| StateError::Malformed("observer gains"))?;
                o.set_z(z);
                Some(o)
            }
            (false, true) => return Err(StateError::Malformed("observer without design")),
            (_, false) => None,
        };
        self.pressure.restore(input)
    }

    /// A running observer needs the law: a state whose design gives none is refused (no instance
    /// runs its observer without one). Before the observer starts, such a state is restored
    /// without a law, as the instance it came from had before its next synthesis.
    fn adopt(&mut self, state: &Self, values: &Values) -> Result<(), ModelError> {
        match self.synthesis.adopt(&state.synthesis, values) {
            Ok(()) => {}
            Err(e) if state.observer.is_some() => {
                return Err(ModelError::new(format!(
                    "the FMU state's observer runs, but its design gives no law: {}",
                    e.message
                )));
            }
            Err(_) => self.synthesis.reset(),
        }
        self.observer = state.observer;
        self.pressure = state.pressure;
        Ok(())
    }
}

fmi2_export::export_fmu!(NdotsController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_description_is_current() {
        fmi2_export::assert_model_description::<NdotsController>(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../modelDescription/NdotsController.xml"
        ));
    }

    #[test]
    fn table_defaults_are_the_paper_design() {
        let values = Values::from_table(&VARIABLES);
        let d = Design::from_values(&values);
        assert_eq!(
            d.ts,
            ts::Design::from_values(&Values::from_table(&ts::VARIABLES))
        );
        assert_eq!(
            (d.gains, d.inversion),
            (Gains::PAPER, Inversion::FuzzyBlend)
        );
        assert_eq!((vr::d_hat, vr::inversion), (80, 83));
    }

    #[test]
    fn initialization_refuses_a_c2_at_which_the_euler_observer_diverges() {
        // Forward Euler keeps d_tilde(n+1) = (1 - c2 h) d_tilde(n) bounded only for c2 h < 2;
        // at the default step 1e-4 s that is c2 < 20 000 1/s.
        let mut values = Values::from_table(&VARIABLES);
        values.set_real(vr::c2, 2.0e4);
        let err = Design::from_values(&values).synthesize().unwrap_err();
        assert!(err.to_string().contains("c2 h < 2"), "{err}");
        values.set_real(vr::c2, 1.9e4);
        assert!(Design::from_values(&values).check_observer().is_ok());
    }
}
