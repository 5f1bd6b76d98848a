//! Scenario files: which FMUs, their parameters, how they are wired, how long to run, what to
//! record and which tracking errors to compute.
//!
//! # Format (TOML)
//!
//! ```toml
//! start = 0.0            # s, default 0
//! stop = 20.0            # s
//! step = 1e-4            # s, fixed communication step, > 0; stop - start must be whole steps
//! record_every = 10      # write every 10th communication point (default 1)
//! record = ["reference.y_ref", "plant.y", "controller.p_cmd"]   # default: every output
//!
//! [[component]]
//! name = "plant"                      # instance name: letters, digits, '_'
//! fmu = "../target/fmu/PamPlant.fmu"  # archive or unpacked folder, relative to this file
//! logging = false                     # fmi2Instantiate's loggingOn (default false)
//! parameters = { load = 2.5, tau_p = 0.03, damping_rule = 0 }
//! interface = "me"                    # "cs" or "me"; default "cs" when the FMU has it, else "me"
//! rtol = 1e-10                        # Model Exchange only: the integrator's relative tolerance
//! atol = 1e-12                        # Model Exchange only: absolute tolerance x each state's nominal
//! max_step = 1e-3                     # Model Exchange only: largest integrator step \[s\]
//!
//! [[connection]]
//! from = "controller.p_cmd"           # an output
//! to = "plant.p_cmd"                  # an input of the same type, fed once
//!
//! [[metric]]
//! name = "tracking"
//! reference = "reference.y_ref"
//! signal = "plant.y"
//! from = 0.5                          # s, default start
//! ```
//!
//! A Model Exchange component is integrated between communication points by [`crate::me`] with
//! its inputs held, and is stepped like a co-simulation one. Without `rtol` it takes the FMU's
//! `DefaultExperiment` tolerance, else 1e-6; without `atol` it takes `rtol`. The tolerance keys
//! on a co-simulation component are an error.
//!
//! Parameter values are TOML floats or integers for Real variables, integers for Integer and
//! Enumeration, booleans for Boolean and strings for String variables; the variable must be a
//! parameter or an input. A metric reports max and RMS of `|reference - signal|` over every
//! communication point `t >= from`, the final one included.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, ScenarioProblem};

/// A parsed scenario; FMU paths are resolved against the scenario's folder.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Start time \[s\].
    #[serde(default)]
    pub start: f64,
    /// Stop time \[s\].
    pub stop: f64,
    /// Communication step \[s\].
    pub step: f64,
    /// Record every k-th communication point.
    #[serde(default = "one")]
    pub record_every: u64,
    /// `instance.variable` references to record; empty records every output.
    #[serde(default)]
    pub record: Vec<String>,
    /// The FMU instances.
    #[serde(rename = "component")]
    pub components: Vec<Component>,
    /// Output-to-input connections.
    #[serde(default, rename = "connection")]
    pub connections: Vec<Connection>,
    /// Tracking-error metrics.
    #[serde(default, rename = "metric")]
    pub metrics: Vec<Metric>,
}

fn one() -> u64 {
    1
}

/// One FMU instance.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    /// Instance name.
    pub name: String,
    /// Path of the `.fmu` archive or unpacked folder.
    pub fmu: PathBuf,
    /// `loggingOn` of `fmi2Instantiate`.
    #[serde(default)]
    pub logging: bool,
    /// Start values to set before initialization, by variable name.
    #[serde(default)]
    pub parameters: BTreeMap<String, Value>,
    /// `"cs"` (co-simulation) or `"me"` (Model Exchange, integrated by [`crate::me`]); default:
    /// co-simulation when the FMU has it, else Model Exchange.
    #[serde(default)]
    pub interface: Option<crate::instance::Interface>,
    /// Model Exchange only: relative tolerance of the integrator (default: the FMU's
    /// `DefaultExperiment` tolerance, else [`crate::me::DEFAULT_RTOL`]).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Model Exchange only: absolute tolerance, per state times its nominal value (default:
    /// `rtol`).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Model Exchange only: largest integrator step \[s\] (default: none beyond the
    /// communication step).
    #[serde(default)]
    pub max_step: Option<f64>,
}

/// A parameter value as written in TOML.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// `true` / `false`.
    Bool(bool),
    /// An integer literal.
    Integer(i64),
    /// A float literal.
    Float(f64),
    /// A string.
    String(String),
}

/// A connection from an output to an input.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    /// `instance.variable` of an output.
    pub from: String,
    /// `instance.variable` of an input.
    pub to: String,
}

/// Max and RMS of `|reference - signal|` from a given time on.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metric {
    /// Name shown in the report.
    pub name: String,
    /// `instance.variable` of the reference.
    pub reference: String,
    /// `instance.variable` of the signal.
    pub signal: String,
    /// First time included \[s\] (default: start).
    pub from: Option<f64>,
}

impl Scenario {
    /// Reads and parses a scenario file; relative FMU paths are taken from the file's folder.
    pub fn from_file(path: &Path) -> Result<Scenario, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, path, base)
    }

    /// Parses scenario text; `origin` names it in errors, `base` resolves relative FMU paths.
    pub fn parse(text: &str, origin: &Path, base: &Path) -> Result<Scenario, Error> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
            let place = e
                .span()
                .map(|span| {
                    let before = &text[..span.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                    format!("line {line}, column {column}: ")
                })
                .unwrap_or_default();
            Error::scenario(
                origin,
                ScenarioProblem::Syntax(format!("{place}{}", crate::loader::one_line(e.message()))),
            )
        })?;
        // Errors quote names, references and paths as written: a control character in one
        // would break the one-line message.
        if let Some(text) = scenario.texts().find(|t| t.chars().any(char::is_control)) {
            return Err(Error::scenario(
                origin,
                ScenarioProblem::Syntax(format!("control character in {text:?}")),
            ));
        }
        for component in &mut scenario.components {
            if component.fmu.is_relative() {
                component.fmu = base.join(&component.fmu);
            }
        }
        Ok(scenario)
    }

    /// Every name, reference and FMU path of the scenario.
    fn texts(&self) -> impl Iterator<Item = std::borrow::Cow<'_, str>> {
        let components = self.components.iter().flat_map(|c| {
            [c.name.as_str().into(), c.fmu.to_string_lossy()]
                .into_iter()
                .chain(c.parameters.keys().map(|k| k.as_str().into()))
        });
        let connections = self
            .connections
            .iter()
            .flat_map(|c| [c.from.as_str(), c.to.as_str()]);
        let metrics = self
            .metrics
            .iter()
            .flat_map(|m| [m.name.as_str(), m.reference.as_str(), m.signal.as_str()]);
        components.chain(
            self.record
                .iter()
                .map(String::as_str)
                .chain(connections)
                .chain(metrics)
                .map(Into::into),
        )
    }
}

/// Splits `instance.variable` at the first dot (FMU variable names may contain dots).
pub fn split_reference(reference: &str) -> Option<(&str, &str)> {
    reference
        .split_once('.')
        .filter(|(c, v)| !c.is_empty() && !v.is_empty())
}
