//! The sweep file: its schema, the distributions and the draws.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution as _, Normal, Uniform};
use serde::Deserialize;

use fmi_cosim::error::{Error, ScenarioProblem};
use fmi_cosim::loader::{Fmu, VarType};
use fmi_cosim::master::{FmuSource, System};
use fmi_cosim::record::NoRecorder;
use fmi_cosim::scenario::{Scenario, Value, split_reference};

/// Default chatter threshold on the command's total variation rate [Pa/s] (see the module
/// documentation for where it comes from).
pub const DEFAULT_CHATTER_TV_RATE: f64 = 1e6;

/// Default length of the windows over which the command's TV rate is judged \[s\].
pub const DEFAULT_CHATTER_WINDOW: f64 = 0.1;

/// Default limit on consecutive invalid draws of one sample under [`Invalid::Redraw`].
pub const DEFAULT_MAX_REDRAWS: usize = 1000;

/// What a sample whose draw the FMUs refuse becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Invalid {
    /// Its runs are recorded as failed, with the FMU's message (the default).
    #[default]
    Fail,
    /// It is drawn again until the FMUs accept it (rejection sampling); the rejected draws are
    /// counted per sample.
    Redraw,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    scenario: PathBuf,
    samples: usize,
    seed: u64,
    #[serde(default)]
    controllers: Vec<PathBuf>,
    #[serde(default = "default_controller")]
    controller: String,
    #[serde(default = "default_command")]
    command: String,
    metric: Option<String>,
    #[serde(default = "default_chatter")]
    chatter_tv_rate: f64,
    #[serde(default = "default_chatter_window")]
    chatter_window: f64,
    stop: Option<f64>,
    x_axis: Option<String>,
    #[serde(default)]
    invalid: Invalid,
    #[serde(default = "default_max_redraws")]
    max_redraws: usize,
    #[serde(default)]
    parameters: BTreeMap<String, DistributionToml>,
}

fn default_max_redraws() -> usize {
    DEFAULT_MAX_REDRAWS
}

fn default_controller() -> String {
    "controller".to_owned()
}

fn default_command() -> String {
    "controller.p_cmd".to_owned()
}

fn default_chatter() -> f64 {
    DEFAULT_CHATTER_TV_RATE
}

fn default_chatter_window() -> f64 {
    DEFAULT_CHATTER_WINDOW
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DistributionToml {
    uniform: Option<[f64; 2]>,
    normal: Option<[f64; 2]>,
    list: Option<Vec<Value>>,
    #[serde(default)]
    relative: bool,
    group: Option<String>,
}

/// How one parameter is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, >= 0.
        std_dev: f64,
    },
    /// One of the values, equally likely.
    List(Vec<Value>),
}

/// A drawn parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// `component.variable`.
    pub name: String,
    /// The distribution.
    pub distribution: Distribution,
    /// The draw multiplies the nominal value.
    pub relative: bool,
    /// Parameters of one group share one draw per sample.
    pub group: Option<String>,
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// The scenario, with `stop` overridden when the sweep says so.
    pub scenario: Scenario,
    /// Number of parameter draws.
    pub samples: usize,
    /// Seed of the generator.
    pub seed: u64,
    /// Controller FMUs (resolved paths); the scenario's own when the file lists none.
    pub controllers: Vec<PathBuf>,
    /// The component whose FMU is swapped.
    pub controller: String,
    /// `component.variable` of the command.
    pub command: String,
    /// Index of the metric in the scenario.
    pub metric: usize,
    /// Chatter threshold on the peak TV rate [Pa/s].
    pub chatter_tv_rate: f64,
    /// Length of the chatter windows \[s\].
    pub chatter_window: f64,
    /// Abscissa of the scatter figure, if any parameter is drawn.
    pub x_axis: Option<String>,
    /// Drawn parameters, sorted by name.
    pub parameters: Vec<Parameter>,
    /// What a draw the FMUs refuse becomes.
    pub invalid: Invalid,
    /// Under [`Invalid::Redraw`], the most invalid draws in a row before the sweep gives up.
    pub max_redraws: usize,
}

/// One closed loop to run: a sample's draws applied for one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sample number, from 0.
    pub sample: usize,
    /// Index into [`Sweep::controllers`].
    pub controller: usize,
    /// Applied parameter values, in [`Sweep::parameters`] order.
    pub values: Vec<Value>,
    /// Draws of this sample rejected before these values (always 0 under [`Invalid::Fail`]).
    pub rejections: usize,
}

impl Sweep {
    /// Reads a sweep file; relative paths are taken from its folder.
    pub fn from_file(path: &Path) -> Result<Sweep, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, path, base)
    }

    /// Parses sweep text; `origin` names it in errors, `base` resolves relative paths.
    pub fn parse(text: &str, origin: &Path, base: &Path) -> Result<Sweep, Error> {
        let bad = |problem| Error::scenario(origin, problem);
        let file: SweepToml = toml::from_str(text).map_err(|e| {
            bad(ScenarioProblem::Syntax(fmi_cosim::loader::one_line(
                &e.to_string(),
            )))
        })?;
        let scenario_path = base.join(&file.scenario);
        let mut scenario = Scenario::from_file(&scenario_path)?;
        if let Some(stop) = file.stop {
            scenario.stop = stop;
        }
        check_numbers(&file).map_err(|m| bad(ScenarioProblem::Syntax(m)))?;
        let metric = metric_index(&file, &scenario, &scenario_path)
            .map_err(|m| bad(ScenarioProblem::Syntax(m)))?;
        let Some(swapped) = scenario
            .components
            .iter()
            .find(|c| c.name == file.controller)
        else {
            return Err(bad(ScenarioProblem::UnknownComponent {
                reference: format!("controller = \"{}\"", file.controller),
                component: file.controller.clone(),
            }));
        };
        let controllers = if file.controllers.is_empty() {
            vec![swapped.fmu.clone()]
        } else {
            file.controllers.iter().map(|p| base.join(p)).collect()
        };
        let mut parameters = Vec::with_capacity(file.parameters.len());
        for (name, d) in file.parameters {
            parameters.push(parameter(name, d, &scenario).map_err(bad)?);
        }
        check_groups(&parameters).map_err(bad)?;
        let x_axis =
            x_axis(file.x_axis, &parameters).map_err(|m| bad(ScenarioProblem::Syntax(m)))?;
        Ok(Sweep {
            path: origin.to_owned(),
            scenario,
            samples: file.samples,
            seed: file.seed,
            controllers,
            controller: file.controller,
            command: file.command,
            metric,
            chatter_tv_rate: file.chatter_tv_rate,
            chatter_window: file.chatter_window,
            x_axis,
            parameters,
            invalid: file.invalid,
            max_redraws: file.max_redraws,
        })
    }

    /// Controller names: the FMU file stems.
    pub fn controller_names(&self) -> Vec<String> {
        self.controllers
            .iter()
            .map(|p| {
                p.file_stem().map_or_else(
                    || p.display().to_string(),
                    |s| s.to_string_lossy().into_owned(),
                )
            })
            .collect()
    }

    /// Names of the drawn parameters, in column order.
    pub fn parameter_names(&self) -> Vec<&str> {
        self.parameters.iter().map(|p| p.name.as_str()).collect()
    }

    /// Loads the scenario's FMUs and the controllers, each distinct file once.
    pub fn load_fmus(&self) -> Result<Vec<(PathBuf, Fmu)>, Error> {
        let mut fmus = fmi_cosim::master::load_fmus(&self.scenario)?;
        for path in &self.controllers {
            if !fmus.iter().any(|(p, _)| p == path) {
                fmus.push((path.clone(), Fmu::load(path)?));
            }
        }
        Ok(fmus)
    }

    /// Raw draws, `samples x parameters`: values, or factors of `relative` parameters, with no
    /// draw rejected.
    pub fn draws(&self) -> Result<Vec<Vec<Value>>, Error> {
        let mut draws = Draws::new(self)?;
        Ok((0..self.samples).map(|_| draws.next()).collect())
    }

    /// The scenario of controller `k`, unchanged otherwise.
    pub(super) fn scenario_of(&self, k: usize) -> Scenario {
        let mut s = self.scenario.clone();
        if let Some(c) = s.components.iter_mut().find(|c| c.name == self.controller) {
            c.fmu = self.controllers[k].clone();
        }
        s
    }

    /// Every closed loop of the sweep, sample by sample and controllers in file order, with
    /// relative draws turned into values against the nominal of each controller's scenario.
    /// Under [`Invalid::Redraw`] a draw that a component other than the swapped controller
    /// refuses ([`Sweep::accepts`]) is drawn again; the plan counts the rejections.
    pub fn plans(&self, fmus: &[(PathBuf, Fmu)]) -> Result<Vec<Plan>, Error> {
        let mut draws = Draws::new(self)?;
        let mut nominal: Vec<Vec<Option<f64>>> = Vec::with_capacity(self.controllers.len());
        for k in 0..self.controllers.len() {
            let s = self.scenario_of(k);
            let mut row = Vec::with_capacity(self.parameters.len());
            for p in &self.parameters {
                row.push(if p.relative {
                    Some(self.nominal(&s, fmus, &p.name)?)
                } else {
                    None
                });
            }
            nominal.push(row);
        }
        let applied = |draw: &[Value], nominal: &[Option<f64>]| -> Vec<Value> {
            draw.iter()
                .zip(nominal)
                .map(|(v, n)| match (v, n) {
                    (Value::Float(factor), Some(n)) => Value::Float(n * factor),
                    (v, _) => v.clone(),
                })
                .collect()
        };
        let mut plans = Vec::with_capacity(self.samples * self.controllers.len());
        for sample in 0..self.samples {
            let mut rejections = 0;
            let draw = loop {
                let draw = draws.next();
                if self.invalid == Invalid::Fail {
                    break draw;
                }
                match self.accepts(&applied(&draw, &nominal[0]), fmus) {
                    Ok(()) => break draw,
                    Err(e) if rejections + 1 >= self.max_redraws => {
                        return Err(Error::scenario(
                            &self.path,
                            ScenarioProblem::BadParameter {
                                reference: format!("sample {sample}"),
                                reason: format!(
                                    "{} draws in a row were invalid (max_redraws), the last: {e}",
                                    rejections + 1
                                ),
                            },
                        ));
                    }
                    Err(_) => rejections += 1,
                }
            };
            for (controller, nominal) in nominal.iter().enumerate() {
                plans.push(Plan {
                    sample,
                    controller,
                    values: applied(&draw, nominal),
                    rejections,
                });
            }
        }
        Ok(plans)
    }

    /// Whether the components with drawn parameters, except the swapped controller, accept the
    /// applied `values`: each is instantiated alone with them, its inputs at their start values,
    /// and initialised and stepped once; an error there (a refused parameter) makes the draw
    /// invalid.
    pub fn accepts(&self, values: &[Value], fmus: &[(PathBuf, Fmu)]) -> Result<(), Error> {
        let mut s = self.scenario.clone();
        s.components.retain(|c| {
            c.name != self.controller
                && self.parameters.iter().any(|p| {
                    split_reference(&p.name).is_some_and(|(component, _)| component == c.name)
                })
        });
        if s.components.is_empty() {
            return Ok(());
        }
        for (p, value) in self.parameters.iter().zip(values) {
            if let Some((cname, vname)) = split_reference(&p.name)
                && let Some(c) = s.components.iter_mut().find(|c| c.name == cname)
            {
                c.parameters.insert(vname.to_owned(), value.clone());
            }
        }
        s.connections.clear();
        s.metrics.clear();
        s.record = Vec::new();
        s.stop = s.start + s.step;
        s.record_every = 1;
        System::build(&s, &self.path, fmus)?.run(&mut NoRecorder)?;
        Ok(())
    }

    /// The value `name` has without the sweep: set by the scenario, else the FMU's start.
    fn nominal(&self, s: &Scenario, fmus: &[(PathBuf, Fmu)], name: &str) -> Result<f64, Error> {
        let (cname, vname) = split_reference(name).ok_or_else(|| {
            Error::scenario(&self.path, ScenarioProblem::BadReference(name.into()))
        })?;
        let no_nominal = |reason: String| {
            Error::scenario(
                &self.path,
                ScenarioProblem::BadParameter {
                    reference: name.to_owned(),
                    reason,
                },
            )
        };
        let component = s
            .components
            .iter()
            .find(|c| c.name == cname)
            .ok_or_else(|| no_nominal(format!("no component named '{cname}'")))?;
        match component.parameters.get(vname) {
            Some(Value::Float(x)) => return Ok(*x),
            Some(Value::Integer(i)) => return Ok(*i as f64),
            Some(other) => {
                return Err(no_nominal(format!(
                    "relative needs a numeric nominal, the scenario sets {other:?}"
                )));
            }
            None => {}
        }
        let fmu = fmus.fmu(&component.fmu)?;
        let var = fmu.variable(vname).ok_or_else(|| {
            Error::scenario(
                &self.path,
                ScenarioProblem::UnknownVariable {
                    reference: name.to_owned(),
                    fmu: fmu.file_name(),
                    variable: vname.to_owned(),
                },
            )
        })?;
        if var.kind != VarType::Real {
            return Err(no_nominal(format!(
                "relative needs a Real variable, {vname} is {}",
                var.kind.name()
            )));
        }
        var.start
            .as_deref()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| {
                no_nominal(format!(
                    "{} declares no start value to scale",
                    fmu.file_name()
                ))
            })
    }

    /// The unit the FMU declares for a `component.variable` (for the swapped component, the
    /// first controller's).
    pub fn unit(&self, fmus: &[(PathBuf, Fmu)], name: &str) -> Option<String> {
        let (cname, vname) = split_reference(name)?;
        let path = if cname == self.controller {
            self.controllers.first()?
        } else {
            &self
                .scenario
                .components
                .iter()
                .find(|c| c.name == cname)?
                .fmu
        };
        fmus.fmu(path).ok()?.variable(vname)?.unit.clone()
    }
}

/// The draw generator of a sweep: one stream from `ChaCha8Rng::seed_from_u64(seed)`, sample by
/// sample, the parameters of a sample in name order, a group drawn once, at its first member.
struct Draws<'s> {
    sweep: &'s Sweep,
    rng: ChaCha8Rng,
    samplers: Vec<Sampler>,
}

enum Sampler {
    Uniform(Uniform<f64>),
    Normal(Normal<f64>),
    List(Uniform<usize>, Vec<Value>),
}

impl<'s> Draws<'s> {
    fn new(sweep: &'s Sweep) -> Result<Self, Error> {
        let bad = |name: &str, reason: String| {
            Error::scenario(
                &sweep.path,
                ScenarioProblem::BadParameter {
                    reference: name.to_owned(),
                    reason,
                },
            )
        };
        let mut samplers = Vec::with_capacity(sweep.parameters.len());
        for p in &sweep.parameters {
            samplers.push(match &p.distribution {
                Distribution::Uniform { low, high } => Sampler::Uniform(
                    Uniform::new_inclusive(*low, *high).map_err(|e| bad(&p.name, e.to_string()))?,
                ),
                Distribution::Normal { mean, std_dev } => Sampler::Normal(
                    Normal::new(*mean, *std_dev).map_err(|e| bad(&p.name, e.to_string()))?,
                ),
                Distribution::List(values) => Sampler::List(
                    Uniform::new(0, values.len()).map_err(|e| bad(&p.name, e.to_string()))?,
                    values.clone(),
                ),
            });
        }
        Ok(Draws {
            sweep,
            rng: ChaCha8Rng::seed_from_u64(sweep.seed),
            samplers,
        })
    }

    /// The next sample's draw.
    fn next(&mut self) -> Vec<Value> {
        let parameters = &self.sweep.parameters;
        let mut out: Vec<Value> = Vec::with_capacity(parameters.len());
        for (i, (p, sampler)) in parameters.iter().zip(&self.samplers).enumerate() {
            let shared = p.group.as_ref().and_then(|g| {
                parameters[..i]
                    .iter()
                    .position(|q| q.group.as_ref() == Some(g))
            });
            let value = match shared {
                Some(first) => out[first].clone(),
                None => match sampler {
                    Sampler::Uniform(u) => Value::Float(u.sample(&mut self.rng)),
                    Sampler::Normal(n) => Value::Float(n.sample(&mut self.rng)),
                    Sampler::List(index, values) => values[index.sample(&mut self.rng)].clone(),
                },
            };
            out.push(value);
        }
        out
    }
}

/// The members of a group share one draw, so they must share its distribution.
fn check_groups(parameters: &[Parameter]) -> Result<(), ScenarioProblem> {
    for (i, p) in parameters.iter().enumerate() {
        let Some(group) = &p.group else { continue };
        if let Some(first) = parameters[..i]
            .iter()
            .find(|q| q.group.as_ref() == Some(group))
            && (first.distribution != p.distribution || first.relative != p.relative)
        {
            return Err(ScenarioProblem::BadParameter {
                reference: p.name.clone(),
                reason: format!(
                    "group \"{group}\" shares one draw: give it the distribution and relative of {}",
                    first.name
                ),
            });
        }
    }
    Ok(())
}

/// Checks the sweep's own numbers: samples, chatter window and threshold.
fn check_numbers(file: &SweepToml) -> Result<(), String> {
    if file.samples == 0 {
        return Err("samples must be at least 1".into());
    }
    if file.max_redraws == 0 {
        return Err("max_redraws must be at least 1".into());
    }
    if !(file.chatter_window.is_finite() && file.chatter_window > 0.0) {
        return Err(format!(
            "chatter_window must be finite and > 0, got {}",
            file.chatter_window
        ));
    }
    if !(file.chatter_tv_rate.is_finite() && file.chatter_tv_rate >= 0.0) {
        return Err(format!(
            "chatter_tv_rate must be finite and >= 0, got {}",
            file.chatter_tv_rate
        ));
    }
    Ok(())
}

/// Index of the swept metric in the scenario at `scenario_path`.
fn metric_index(
    file: &SweepToml,
    scenario: &Scenario,
    scenario_path: &Path,
) -> Result<usize, String> {
    match &file.metric {
        None if scenario.metrics.is_empty() => Err(format!(
            "{} defines no [[metric]] to sweep",
            fmi_cosim::error::shown(scenario_path)
        )),
        None => Ok(0),
        Some(name) => scenario
            .metrics
            .iter()
            .position(|m| m.name == *name)
            .ok_or_else(|| {
                format!(
                    "{} has no metric named '{name}'",
                    fmi_cosim::error::shown(scenario_path)
                )
            }),
    }
}

/// The drawn parameter `name` of `scenario`, distributed as `d` says.
fn parameter(
    name: String,
    d: DistributionToml,
    scenario: &Scenario,
) -> Result<Parameter, ScenarioProblem> {
    let reason = |r: String| ScenarioProblem::BadParameter {
        reference: name.clone(),
        reason: r,
    };
    let Some((component, _)) = split_reference(&name) else {
        return Err(ScenarioProblem::BadReference(name.clone()));
    };
    if !scenario.components.iter().any(|c| c.name == component) {
        return Err(ScenarioProblem::UnknownComponent {
            reference: name.clone(),
            component: component.to_owned(),
        });
    }
    let distribution = match (d.uniform, d.normal, d.list) {
        (Some([low, high]), None, None) => {
            if !(low.is_finite() && high.is_finite() && low <= high) {
                return Err(reason(format!(
                    "uniform needs finite low <= high, got [{low}, {high}]"
                )));
            }
            Distribution::Uniform { low, high }
        }
        (None, Some([mean, std_dev]), None) => {
            if !(mean.is_finite() && std_dev.is_finite() && std_dev >= 0.0) {
                return Err(reason(format!(
                    "normal needs a finite mean and std_dev >= 0, got [{mean}, {std_dev}]"
                )));
            }
            Distribution::Normal { mean, std_dev }
        }
        (None, None, Some(list)) => {
            if list.is_empty() {
                return Err(reason("list is empty".into()));
            }
            if d.relative {
                return Err(reason("relative applies to uniform and normal only".into()));
            }
            Distribution::List(list)
        }
        _ => {
            return Err(reason(
                "give exactly one of uniform = [lo, hi], normal = [mean, sd], list = [...]".into(),
            ));
        }
    };
    Ok(Parameter {
        name,
        distribution,
        relative: d.relative,
        group: d.group,
    })
}

/// The abscissa of the scatter figure: the one asked for, else plant.load if drawn, else the
/// first drawn parameter.
fn x_axis(asked: Option<String>, parameters: &[Parameter]) -> Result<Option<String>, String> {
    match asked {
        Some(x) if parameters.iter().any(|p| p.name == x) => Ok(Some(x)),
        Some(x) => Err(format!("x_axis = \"{x}\" is not a drawn parameter")),
        None => Ok(parameters
            .iter()
            .find(|p| p.name == "plant.load")
            .or(parameters.first())
            .map(|p| p.name.clone())),
    }
}
