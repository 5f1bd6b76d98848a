//! Turns a parsed SSD and its loaded FMUs into a flat [`Scenario`]: one component per FMU
//! instance, connections from the output that drives each input (followed through system
//! connectors), and the parameter values that win by the standard's precedence.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

use fmi::fmi2::schema::Causality;

use super::SspProblem;
use super::ssd::{
    BindingDef, ComponentDef, ConnType, ConnectionDef, ConnectorDef, ElementDef, Kind, SetValue,
    SsdDef, SystemDef, Transformation, UnitDef,
};
use crate::loader::{Fmu, VarType, Variable};
use crate::scenario::{Component, Connection, Metric, Scenario, Value};

/// A component of the SSD with its place in the hierarchy.
#[derive(Debug, Clone)]
pub(super) struct FlatComp<'a> {
    /// Instance name in the scenario: the element names of its path joined by `_`, with every
    /// character other than letters, digits and `_` replaced by `_`.
    pub name: String,
    /// Element names from the root system (excluded) down to the component.
    pub path: Vec<String>,
    pub def: &'a ComponentDef,
}

/// The components of `system` and its subsystems, depth first in document order.
pub(super) fn components<'a>(
    system: &'a SystemDef,
    file: &str,
) -> Result<Vec<FlatComp<'a>>, SspProblem> {
    fn walk<'a>(system: &'a SystemDef, prefix: &[String], out: &mut Vec<FlatComp<'a>>) {
        for element in &system.elements {
            let mut path = prefix.to_vec();
            path.push(element.name().to_owned());
            match element {
                ElementDef::Component(def) => {
                    let name = path
                        .join("_")
                        .chars()
                        .map(|c| {
                            if c.is_ascii_alphanumeric() || c == '_' {
                                c
                            } else {
                                '_'
                            }
                        })
                        .collect();
                    out.push(FlatComp { name, path, def });
                }
                ElementDef::System(sub) => walk(sub, &path, out),
            }
        }
    }
    let mut out = Vec::new();
    walk(system, &[], &mut out);
    for (i, a) in out.iter().enumerate() {
        if let Some(b) = out[..i].iter().find(|b| b.name == a.name) {
            return Err(SspProblem::Unsupported {
                file: file.to_owned(),
                what: format!(
                    "components \"{}\" and \"{}\" both flattened to the instance name {}",
                    b.path.join("."),
                    a.path.join("."),
                    a.name
                ),
            });
        }
    }
    Ok(out)
}

/// Settings given on the command line, which take precedence over the SSD.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Communication step \[s\].
    pub step: Option<f64>,
    /// Stop time \[s\].
    pub stop: Option<f64>,
}

/// What flattening needs besides the SSD.
pub(super) struct Context<'a, 'f> {
    /// The SSD file, for messages.
    pub file: &'a str,
    /// The origin of the whole SSP, for warnings.
    pub origin: &'a str,
    pub comps: &'a [FlatComp<'a>],
    /// The FMU of each component.
    pub fmus: &'a [&'f Fmu],
    /// The path naming each component's FMU in the scenario.
    pub fmu_paths: &'a [PathBuf],
}

/// Builds the scenario.
pub(super) fn scenario(
    ssd: &SsdDef,
    cx: &Context,
    options: Options,
) -> Result<Scenario, SspProblem> {
    for (comp, fmu) in cx.comps.iter().zip(cx.fmus) {
        for connector in &comp.def.connectors {
            check_connector(cx.file, comp, fmu, connector)?;
        }
    }
    let by_path: HashMap<&[String], usize> = cx
        .comps
        .iter()
        .enumerate()
        .map(|(i, c)| (c.path.as_slice(), i))
        .collect();
    let connections = Wiring::new(ssd, cx, &by_path).connect(&ssd.system, &[])?;
    let mut parameters = vec![BTreeMap::new(); cx.comps.len()];
    Parameters {
        ssd,
        cx,
        by_path: &by_path,
        values: &mut parameters,
    }
    .system(&ssd.system, &[])?;
    let start = ssd.start.unwrap_or(0.0);
    let stop = options.stop.or(ssd.stop).ok_or_else(|| {
        SspProblem::Experiment(format!(
            "{}: no stop time (no stopTime in <ssd:DefaultExperiment>): give --stop",
            cx.file
        ))
    })?;
    let step = options.step.or(ssd.step).ok_or_else(|| {
        SspProblem::Experiment(format!(
            "{}: no communication step (no <oms:FixedStepMaster stepSize> annotation): give --step",
            cx.file
        ))
    })?;
    Ok(Scenario {
        start,
        stop,
        step,
        record_every: ssd.run.record_every.unwrap_or(1),
        record: ssd.run.record.clone(),
        components: cx
            .comps
            .iter()
            .zip(parameters)
            .zip(cx.fmu_paths)
            .map(|((comp, parameters), fmu)| Component {
                name: comp.name.clone(),
                fmu: fmu.clone(),
                logging: false,
                parameters,
                interface: None,
                rtol: None,
                atol: None,
                max_step: None,
            })
            .collect(),
        connections,
        metrics: ssd
            .run
            .metrics
            .iter()
            .map(|(name, reference, signal, from)| Metric {
                name: name.clone(),
                reference: reference.clone(),
                signal: signal.clone(),
                from: *from,
            })
            .collect(),
    })
}

/// A component connector must name a variable of the FMU, with the causality its kind says and
/// the type its type element says (SSP 1.0 on `ssd:Connector kind`, for FMI 2.0).
fn check_connector(
    file: &str,
    comp: &FlatComp,
    fmu: &Fmu,
    connector: &ConnectorDef,
) -> Result<(), SspProblem> {
    let fail = |reason: String| SspProblem::Connector {
        file: file.to_owned(),
        connector: format!("{}.{}", comp.path.join("."), connector.name),
        reason,
    };
    let var = fmu
        .variable(&connector.name)
        .ok_or_else(|| fail(format!("{} has no variable of that name", fmu.file_name())))?;
    let causality = match connector.kind {
        Kind::Input => Causality::Input,
        Kind::Output => Causality::Output,
        Kind::Parameter => Causality::Parameter,
        Kind::CalculatedParameter => Causality::CalculatedParameter,
    };
    if var.causality != causality {
        return Err(fail(format!(
            "kind {} but the variable of {} has causality {}",
            connector.kind.name(),
            fmu.file_name(),
            var.causality
        )));
    }
    let fits = match connector.ty {
        None => true,
        Some(ConnType::Real) => var.kind == VarType::Real,
        Some(ConnType::Integer) => var.kind == VarType::Integer,
        Some(ConnType::Boolean) => var.kind == VarType::Boolean,
        Some(ConnType::String) => var.kind == VarType::String,
        Some(ConnType::Enumeration) => var.kind == VarType::Enumeration,
        Some(ConnType::Binary) => false,
    };
    if !fits {
        return Err(fail(format!(
            "{} but the variable of {} is a {}",
            connector.ty.map_or("", ConnType::name),
            fmu.file_name(),
            var.kind.name()
        )));
    }
    Ok(())
}

/// Whether units `a` and `b` are the same: the same name, or definitions with the same base
/// unit, factor and offset in one of `tables` (searched in order).
fn same_unit(a: &str, b: &str, tables: &[&[UnitDef]]) -> bool {
    let find = |name: &str| {
        tables
            .iter()
            .find_map(|t| t.iter().find(|u| u.name == name))
    };
    a == b
        || match (find(a), find(b)) {
            (Some(x), Some(y)) => {
                x.exponents == y.exponents && x.factor == y.factor && x.offset == y.offset
            }
            _ => false,
        }
}

/// Which way data flows through a connection end, seen from inside the system that holds the
/// connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Source,
    Sink,
}

/// A connector of the flattened hierarchy: its key is the path of element names to it.
type Key = Vec<String>;

struct Wiring<'a, 'f> {
    ssd: &'a SsdDef,
    cx: &'a Context<'a, 'f>,
    by_path: &'a HashMap<&'a [String], usize>,
    /// Union-find parents of the connector keys met so far.
    parent: HashMap<Key, Key>,
    /// Component inputs at a connection end, in document order.
    sinks: Vec<(usize, String, Key)>,
    /// Component outputs at a connection end.
    sources: Vec<(usize, String, Key)>,
}

impl<'a, 'f> Wiring<'a, 'f> {
    fn new(
        ssd: &'a SsdDef,
        cx: &'a Context<'a, 'f>,
        by_path: &'a HashMap<&'a [String], usize>,
    ) -> Self {
        Self {
            ssd,
            cx,
            by_path,
            parent: HashMap::new(),
            sinks: Vec::new(),
            sources: Vec::new(),
        }
    }

    fn root(&mut self, key: &Key) -> Key {
        let mut at = key.clone();
        while let Some(up) = self.parent.get(&at) {
            if *up == at {
                break;
            }
            at = up.clone();
        }
        at
    }

    fn union(&mut self, a: &Key, b: &Key) {
        let (ra, rb) = (self.root(a), self.root(b));
        self.parent.entry(ra.clone()).or_insert_with(|| ra.clone());
        self.parent.insert(rb, ra);
    }

    /// Collects the connections of `system` (at `path`) and its subsystems, then returns the
    /// flat connections.
    fn connect(
        mut self,
        system: &SystemDef,
        path: &[String],
    ) -> Result<Vec<Connection>, SspProblem> {
        self.collect(system, path)?;
        let mut drivers: HashMap<Key, Vec<(usize, String)>> = HashMap::new();
        for (comp, connector, key) in std::mem::take(&mut self.sources) {
            let root = self.root(&key);
            let list = drivers.entry(root).or_default();
            if !list.iter().any(|(c, n)| *c == comp && *n == connector) {
                list.push((comp, connector));
            }
        }
        let mut connections: Vec<Connection> = Vec::new();
        let name =
            |comp: usize, connector: &str| format!("{}.{connector}", self.cx.comps[comp].name);
        for (comp, connector, key) in std::mem::take(&mut self.sinks) {
            let to = name(comp, &connector);
            if connections.iter().any(|c| c.to == to) {
                continue;
            }
            match drivers
                .get(&self.root(&key))
                .map(Vec::as_slice)
                .unwrap_or_default()
            {
                [] => log::warn!(
                    "{}: {}: input {} is connected to no output, only to system connectors (pamsim has no \
                     external inputs): it keeps its start value",
                    self.cx.origin,
                    self.cx.file,
                    self.cx.comps[comp].path.join(".") + "." + &connector
                ),
                [(from, output)] => connections.push(Connection {
                    from: name(*from, output),
                    to,
                }),
                [(a, x), (b, y), ..] => {
                    return Err(SspProblem::Malformed {
                        file: self.cx.file.to_owned(),
                        message: format!(
                            "input {} is driven by two outputs, {}.{x} and {}.{y}",
                            self.cx.comps[comp].path.join(".") + "." + &connector,
                            self.cx.comps[*a].path.join("."),
                            self.cx.comps[*b].path.join(".")
                        ),
                    });
                }
            }
        }
        Ok(connections)
    }

    fn collect(&mut self, system: &SystemDef, path: &[String]) -> Result<(), SspProblem> {
        for connection in &system.connections {
            let start = self.end(system, path, connection, true)?;
            let end = self.end(system, path, connection, false)?;
            let unsupported = |what: String| SspProblem::Unsupported {
                file: self.cx.file.to_owned(),
                what: format!(
                    "connection {} (line {}): {what}",
                    connection.label(),
                    connection.line
                ),
            };
            if [start.kind, end.kind]
                .iter()
                .any(|k| matches!(k, Kind::Parameter | Kind::CalculatedParameter))
            {
                return Err(unsupported("a connection of parameters".into()));
            }
            if start.role == end.role {
                return Err(SspProblem::Malformed {
                    file: self.cx.file.to_owned(),
                    message: format!(
                        "line {}: connection {} joins two {}s (a {} and a {} connector)",
                        connection.line,
                        connection.label(),
                        if start.role == Role::Source {
                            "source"
                        } else {
                            "sink"
                        },
                        start.kind.name(),
                        end.kind.name()
                    ),
                });
            }
            match (&start.unit, &end.unit) {
                (Some(a), Some(b))
                    if !connection.suppress_unit_conversion
                        && !same_unit(a, b, &[&self.ssd.units]) =>
                {
                    return Err(unsupported(format!("a unit conversion from {a} to {b}")));
                }
                _ => {}
            }
            for side in [&start, &end] {
                if let Some((comp, connector)) = &side.component {
                    let entry = (*comp, connector.clone(), side.key.clone());
                    if side.role == Role::Source {
                        self.sources.push(entry);
                    } else {
                        self.sinks.push(entry);
                    }
                }
            }
            self.union(&start.key, &end.key);
        }
        for element in &system.elements {
            if let ElementDef::System(sub) = element {
                let mut inner = path.to_vec();
                inner.push(sub.name.clone());
                self.collect(sub, &inner)?;
            }
        }
        Ok(())
    }

    /// One end of `connection` in `system` at `path`.
    fn end(
        &self,
        system: &SystemDef,
        path: &[String],
        connection: &ConnectionDef,
        start: bool,
    ) -> Result<End, SspProblem> {
        let (element, connector) = if start {
            (&connection.start_element, &connection.start_connector)
        } else {
            (&connection.end_element, &connection.end_connector)
        };
        let unknown = |end: String| SspProblem::UnknownConnector {
            file: self.cx.file.to_owned(),
            connection: format!("{} (line {})", connection.label(), connection.line),
            end,
        };
        let mut key = path.to_vec();
        let Some(element) = element else {
            let def = system
                .connectors
                .iter()
                .find(|c| c.name == *connector)
                .ok_or_else(|| {
                    unknown(format!(
                        "system \"{}\" has no connector \"{connector}\"",
                        system.name
                    ))
                })?;
            key.push(connector.clone());
            return Ok(End {
                kind: def.kind,
                role: if def.kind == Kind::Input {
                    Role::Source
                } else {
                    Role::Sink
                },
                unit: def.unit.clone(),
                component: None,
                key,
            });
        };
        let found = system
            .elements
            .iter()
            .find(|e| e.name() == element)
            .ok_or_else(|| {
                unknown(format!(
                    "system \"{}\" has no element \"{element}\"",
                    system.name
                ))
            })?;
        let def = found
            .connectors()
            .iter()
            .find(|c| c.name == *connector)
            .ok_or_else(|| {
                unknown(format!(
                    "element \"{element}\" has no connector \"{connector}\""
                ))
            })?;
        key.push(element.clone());
        let component = match found {
            ElementDef::Component(_) => self.by_path.get(key.as_slice()).copied(),
            ElementDef::System(_) => None,
        };
        let unit = def.unit.clone().or_else(|| {
            component.and_then(|c| {
                self.cx.fmus[c]
                    .variable(connector)
                    .and_then(|v| v.unit.clone())
            })
        });
        key.push(connector.clone());
        Ok(End {
            kind: def.kind,
            role: if def.kind == Kind::Output {
                Role::Source
            } else {
                Role::Sink
            },
            unit,
            component: component.map(|c| (c, connector.clone())),
            key,
        })
    }
}

/// A connection end, resolved.
struct End {
    kind: Kind,
    role: Role,
    unit: Option<String>,
    /// The component and connector, when the end is on a component.
    component: Option<(usize, String)>,
    key: Key,
}

/// Applies the parameter bindings: elements before their system, so a system's bindings take
/// precedence over its elements', and bindings in document order, so a later one wins.
struct Parameters<'a, 'f> {
    ssd: &'a SsdDef,
    cx: &'a Context<'a, 'f>,
    by_path: &'a HashMap<&'a [String], usize>,
    values: &'a mut Vec<BTreeMap<String, Value>>,
}

/// Where a binding's names are resolved.
enum Scope<'a> {
    Component(usize),
    System(&'a SystemDef, &'a [String]),
}

impl<'f> Parameters<'_, 'f> {
    fn system(&mut self, system: &SystemDef, path: &[String]) -> Result<(), SspProblem> {
        for element in &system.elements {
            let mut inner = path.to_vec();
            inner.push(element.name().to_owned());
            match element {
                ElementDef::Component(def) => {
                    let comp = self.by_path[inner.as_slice()];
                    self.bindings(&def.bindings, &Scope::Component(comp))?;
                }
                ElementDef::System(sub) => self.system(sub, &inner)?,
            }
        }
        self.bindings(&system.bindings, &Scope::System(system, path))
    }

    fn bindings(&mut self, bindings: &[BindingDef], scope: &Scope) -> Result<(), SspProblem> {
        for binding in bindings {
            let set = &binding.set;
            for parameter in &set.parameters {
                let name = format!("{}{}", binding.prefix, parameter.name);
                let entry = binding
                    .mapping
                    .as_ref()
                    .and_then(|m| m.entries.iter().find(|e| e.source == name).map(|e| (m, e)));
                let target = entry.map_or(name.as_str(), |(_, e)| e.target.as_str());
                let Some((comp, var)) = self.resolve(scope, target, &set.file)? else {
                    let place = match scope {
                        Scope::Component(c) => {
                            format!("component {}", self.cx.comps[*c].path.join("."))
                        }
                        Scope::System(s, _) => format!("system {}", s.name),
                    };
                    log::warn!(
                        "{}: {}: parameter \"{}\" matches no variable of {place}: ignored, as SSP 1.0 says",
                        self.cx.origin,
                        set.file,
                        parameter.name
                    );
                    continue;
                };
                let variable = format!("{}.{}", self.cx.comps[comp].name, var.name);
                let mut value = parameter.value.clone();
                if let Some((mapping, entry, t)) =
                    entry.and_then(|(m, e)| e.transformation.as_ref().map(|t| (m, e, t)))
                {
                    value = transform(value, t).ok_or_else(|| SspProblem::Malformed {
                        file: mapping.file.clone(),
                        message: format!(
                            "mapping entry {} -> {}: its transformation does not apply to an {}",
                            entry.source,
                            entry.target,
                            parameter.value.element()
                        ),
                    })?;
                }
                let suppress = entry.is_some_and(|(_, e)| e.suppress_unit_conversion);
                match (&parameter.unit, &var.unit) {
                    (Some(given), Some(unit))
                        if !suppress && !same_unit(given, unit, &[&set.units, &self.ssd.units]) =>
                    {
                        return Err(SspProblem::Unsupported {
                            file: set.file.clone(),
                            what: format!(
                                "parameter \"{}\": a unit conversion from {given} to {unit} (of {variable})",
                                parameter.name
                            ),
                        });
                    }
                    _ => {}
                }
                let typed = typed(&value, var).ok_or_else(|| SspProblem::ParameterType {
                    file: set.file.clone(),
                    parameter: parameter.name.clone(),
                    given: value.element(),
                    variable: variable.clone(),
                    kind: var.kind.name(),
                })?;
                self.values[comp].insert(var.name.clone(), typed);
            }
        }
        Ok(())
    }

    /// The component and variable a name in `scope` refers to; `None` when nothing matches.
    fn resolve(
        &self,
        scope: &Scope,
        name: &str,
        file: &str,
    ) -> Result<Option<(usize, &'f Variable)>, SspProblem> {
        match scope {
            Scope::Component(comp) => {
                let fmu: &'f Fmu = self.cx.fmus[*comp];
                Ok(fmu.variable(name).map(|v| (*comp, v)))
            }
            Scope::System(system, path) => {
                if system.connectors.iter().any(|c| c.name == name) {
                    return Err(SspProblem::Unsupported {
                        file: file.to_owned(),
                        what: format!(
                            "parameter \"{name}\" on the connector of system \"{}\" (parameters through system connectors)",
                            system.name
                        ),
                    });
                }
                for element in &system.elements {
                    let Some(rest) = name
                        .strip_prefix(element.name())
                        .and_then(|r| r.strip_prefix('.'))
                    else {
                        continue;
                    };
                    let mut inner = path.to_vec();
                    inner.push(element.name().to_owned());
                    let found = match element {
                        ElementDef::Component(_) => {
                            let comp = self.by_path[inner.as_slice()];
                            self.resolve(&Scope::Component(comp), rest, file)?
                        }
                        ElementDef::System(sub) => {
                            self.resolve(&Scope::System(sub, &inner), rest, file)?
                        }
                    };
                    if found.is_some() {
                        return Ok(found);
                    }
                }
                Ok(None)
            }
        }
    }
}

/// Applies a mapping transformation; `None` when it does not fit the value's type.
fn transform(value: SetValue, t: &Transformation) -> Option<SetValue> {
    match (value, t) {
        (SetValue::Real(x), Transformation::Linear { factor, offset }) => {
            Some(SetValue::Real(factor * x + offset))
        }
        (SetValue::Integer(i), Transformation::Integer(map)) => Some(SetValue::Integer(
            map.iter().find(|(s, _)| *s == i).map_or(i, |(_, t)| *t),
        )),
        (SetValue::Boolean(b), Transformation::Boolean(map)) => Some(SetValue::Boolean(
            map.iter().find(|(s, _)| *s == b).map_or(b, |(_, t)| *t),
        )),
        _ => None,
    }
}

/// The scenario value of a parameter for `var`; `None` when the types differ.
fn typed(value: &SetValue, var: &Variable) -> Option<Value> {
    match (value, var.kind) {
        (SetValue::Real(x), VarType::Real) => Some(Value::Float(*x)),
        (SetValue::Integer(i), VarType::Integer | VarType::Enumeration) => {
            Some(Value::Integer(i64::from(*i)))
        }
        (SetValue::Boolean(b), VarType::Boolean) => Some(Value::Bool(*b)),
        (SetValue::String(s), VarType::String) => Some(Value::String(s.clone())),
        _ => None,
    }
}
