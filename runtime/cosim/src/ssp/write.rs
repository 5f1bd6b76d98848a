//! Writes a scenario as an SSP archive.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use fmi::fmi2::schema::Causality;

use super::{
    DEFAULT_SSD, FMU_TYPE, NS_OMS, NS_PAMSIM, NS_SSC, NS_SSD, NS_SSV, OMS_ANNOTATION,
    PAMSIM_ANNOTATION, SspProblem,
};
use crate::error::{Error, ScenarioProblem};
use crate::loader::{Fmu, UnitDefinition, VarType};
use crate::scenario::{Scenario, Value};

/// The name of the scenario's own parameter set: `resources/parameters.ssv`.
pub const SCENARIO_SET: &str = "parameters";

/// A named set of parameter values, written as `resources/NAME.ssv` with a variant SSD
/// `NAME.ssd` that binds it after the scenario's own parameters.
#[derive(Debug, Clone)]
pub struct ParameterSet {
    /// File stem: letters, digits, `_`, `-` and `.`.
    pub name: String,
    /// What the set is, for the variant's `description`.
    pub description: String,
    /// Values by component, then variable.
    pub values: BTreeMap<String, BTreeMap<String, Value>>,
}

/// What [`write()`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The archive.
    pub path: PathBuf,
    /// Its entries, in order.
    pub entries: Vec<String>,
}

/// Writes `scenario` (whose FMUs are `fmus`, as [`load_fmus`](crate::master::load_fmus)
/// returns them) as the SSP archive `out`, with the root system called `name` and one variant
/// SSD per set of `variants`. The archive appears complete or not at all.
pub fn write(
    scenario: &Scenario,
    fmus: &[(PathBuf, Fmu)],
    name: &str,
    variants: &[ParameterSet],
    out: &Path,
) -> Result<Written, Error> {
    let fail = |problem| Error::Ssp {
        path: out.to_owned(),
        problem: Box::new(problem),
    };
    let resources = resource_names(scenario, fmus)?;
    // The SSD writes every component as co-simulation; a Model Exchange one would change
    // meaning on the way.
    for (c, (index, _)) in scenario.components.iter().zip(&resources) {
        let fmu = &fmus[*index].1;
        if c.interface.unwrap_or_else(|| fmu.default_interface())
            == crate::instance::Interface::ModelExchange
        {
            return Err(fail(SspProblem::Unsupported {
                file: "SystemStructure.ssd".into(),
                what: format!("component \"{}\" as Model Exchange", c.name),
            }));
        }
    }
    let fmu_of = |component: &str| {
        scenario
            .components
            .iter()
            .position(|c| c.name == component)
            .map(|i| &fmus[resources[i].0].1)
    };
    let own: BTreeMap<String, BTreeMap<String, Value>> = scenario
        .components
        .iter()
        .filter(|c| !c.parameters.is_empty())
        .map(|c| (c.name.clone(), c.parameters.clone()))
        .collect();
    let mut sets = Vec::new();
    if !own.is_empty() {
        sets.push((
            SCENARIO_SET.to_owned(),
            ssv(SCENARIO_SET, "the scenario's parameters", &own, &fmu_of)?,
        ));
    }
    for set in variants {
        let valid = !set.name.is_empty()
            && set.name != SCENARIO_SET
            && set
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
            && !sets.iter().any(|(n, _)| *n == set.name);
        if !valid {
            return Err(fail(SspProblem::Malformed {
                file: format!("resources/{}.ssv", set.name),
                message: "a parameter set needs a new name of letters, digits, '_', '-' and '.'"
                    .into(),
            }));
        }
        sets.push((
            set.name.clone(),
            ssv(&set.name, &set.description, &set.values, &fmu_of)?,
        ));
    }
    let system = System {
        scenario,
        fmus,
        resources: &resources,
        name,
        own: &own,
    };
    let mut documents = vec![(DEFAULT_SSD.to_owned(), system.ssd(name, "", None))];
    for set in variants {
        let ssd_text = system.ssd(&set.name, &set.description, Some(&set.name));
        documents.push((format!("{}.ssd", set.name), ssd_text));
    }
    for (set, text) in sets {
        documents.push((format!("resources/{set}.ssv"), text));
    }
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let file = crate::record::part_file(out, ".ssp.part").map_err(|e| Error::io(out, e))?;
    let mut zip = zip::ZipWriter::new(file);
    let io = |e: std::io::Error| Error::io(out, e);
    let zipped = |e: zip::result::ZipError| fail(SspProblem::Io(e.to_string()));
    let mut entries = Vec::new();
    // A fixed date (the zip epoch) makes the same scenario give the same archive.
    let options =
        zip::write::SimpleFileOptions::default().last_modified_time(zip::DateTime::default());
    let deflated = options.compression_method(zip::CompressionMethod::Deflated);
    for (entry, text) in &documents {
        zip.start_file(entry.as_str(), deflated).map_err(zipped)?;
        zip.write_all(text.as_bytes()).map_err(io)?;
        entries.push(entry.clone());
    }
    // The FMUs are zip archives already.
    let stored = options.compression_method(zip::CompressionMethod::Stored);
    let mut written = Vec::new();
    for (index, entry) in &resources {
        if written.contains(index) {
            continue;
        }
        written.push(*index);
        let path = &fmus[*index].0;
        let bytes = fmu_bytes(path).map_err(|e| Error::io(path, e))?;
        zip.start_file(entry.as_str(), stored).map_err(zipped)?;
        zip.write_all(&bytes).map_err(io)?;
        entries.push(entry.clone());
    }
    let file = zip.finish().map_err(zipped)?;
    // A temporary file is private; the archive is for anyone, as any file written.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = 0o666 & !umask();
        file.as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode))
            .map_err(io)?;
    }
    file.persist(out).map_err(|e| Error::io(out, e.error))?;
    Ok(Written {
        path: out.to_owned(),
        entries,
    })
}

/// The process's file-creation mask, read without changing it (from `/proc`, 0o022 if unknown).
#[cfg(unix)]
fn umask() -> u32 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Umask:").map(|v| v.trim().to_owned()))
        })
        .and_then(|v| u32::from_str_radix(&v, 8).ok())
        .unwrap_or(0o022)
}

/// For each component, the index of its FMU in `fmus` and its entry `resources/NAME.fmu`; one
/// entry per distinct FMU, names made unique.
fn resource_names(
    scenario: &Scenario,
    fmus: &[(PathBuf, Fmu)],
) -> Result<Vec<(usize, String)>, Error> {
    let mut names: Vec<(usize, String)> = Vec::new();
    let mut out = Vec::with_capacity(scenario.components.len());
    for c in &scenario.components {
        let index = fmus
            .iter()
            .position(|(p, _)| *p == c.fmu)
            .ok_or_else(|| Error::fmu(&c.fmu, crate::error::FmuProblem::NotFound))?;
        if let Some((_, entry)) = names.iter().find(|(i, _)| *i == index) {
            out.push((index, entry.clone()));
            continue;
        }
        let file = c.fmu.file_name().map_or_else(
            || "component".to_owned(),
            |n| n.to_string_lossy().into_owned(),
        );
        let stem = file.strip_suffix(".fmu").unwrap_or(&file).to_owned();
        let stem: String = stem
            .chars()
            .map(|ch| {
                if ch.is_ascii_alphanumeric() || "_-.".contains(ch) {
                    ch
                } else {
                    '_'
                }
            })
            .collect();
        let mut entry = format!("resources/{stem}.fmu");
        let mut n = 2;
        while names.iter().any(|(_, e)| *e == entry) {
            entry = format!("resources/{stem}_{n}.fmu");
            n += 1;
        }
        names.push((index, entry.clone()));
        out.push((index, entry));
    }
    Ok(out)
}

/// The bytes of an `.fmu`: the archive itself, or a folder zipped.
fn fmu_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    if !path.is_dir() {
        return std::fs::read(path);
    }
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let mut entries: Vec<_> = std::fs::read_dir(path.join(&rel))?.collect::<Result<_, _>>()?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let inner = rel.join(e.file_name());
            let name = inner.to_string_lossy().replace('\\', "/");
            if e.file_type()?.is_dir() {
                stack.push(inner);
            } else {
                zip.start_file(name, options)
                    .map_err(std::io::Error::other)?;
                zip.write_all(&std::fs::read(e.path())?)?;
            }
        }
    }
    Ok(zip.finish().map_err(std::io::Error::other)?.into_inner())
}

/// Escapes text for an XML attribute.
fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// An `xs:double` that reads back to the same `f64`.
fn double(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        format!("{x:?}")
    }
}

fn generation_tool() -> String {
    format!("pamsim {}", env!("CARGO_PKG_VERSION"))
}

/// The `.ssv` of a parameter set, names hierarchical (`component.variable`), each value typed
/// by its variable.
fn ssv<'f>(
    name: &str,
    description: &str,
    values: &BTreeMap<String, BTreeMap<String, Value>>,
    fmu_of: &dyn Fn(&str) -> Option<&'f Fmu>,
) -> Result<String, Error> {
    let file = format!("resources/{name}.ssv");
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<ssv:ParameterSet xmlns:ssv="{NS_SSV}" xmlns:ssc="{NS_SSC}" version="1.0" name="{}" description="{}" generationTool="{}">"#,
        esc(name),
        esc(description),
        esc(&generation_tool())
    );
    let _ = writeln!(s, "  <ssv:Parameters>");
    for (component, vars) in values {
        let fmu = fmu_of(component).ok_or_else(|| {
            Error::scenario(
                &file,
                ScenarioProblem::UnknownComponent {
                    reference: component.clone(),
                    component: component.clone(),
                },
            )
        })?;
        for (var_name, value) in vars {
            let reference = format!("{component}.{var_name}");
            let var = fmu.variable(var_name).ok_or_else(|| {
                Error::scenario(
                    &file,
                    ScenarioProblem::UnknownVariable {
                        reference: reference.clone(),
                        fmu: fmu.file_name(),
                        variable: var_name.clone(),
                    },
                )
            })?;
            let bad = |reason: String| {
                Error::scenario(
                    &file,
                    ScenarioProblem::BadParameter {
                        reference: reference.clone(),
                        reason,
                    },
                )
            };
            let element = match (var.kind, value) {
                (VarType::Real, Value::Float(x)) => {
                    format!(r#"<ssv:Real value="{}"/>"#, double(*x))
                }
                (VarType::Real, Value::Integer(i)) => {
                    format!(r#"<ssv:Real value="{}"/>"#, double(*i as f64))
                }
                (VarType::Integer | VarType::Enumeration, Value::Integer(i)) => {
                    let i = i32::try_from(*i)
                        .map_err(|_| bad(format!("{i} does not fit an ssv:Integer")))?;
                    format!(r#"<ssv:Integer value="{i}"/>"#)
                }
                (VarType::Boolean, Value::Bool(b)) => format!(r#"<ssv:Boolean value="{b}"/>"#),
                (VarType::String, Value::String(text)) => {
                    format!(r#"<ssv:String value="{}"/>"#, esc(text))
                }
                (kind, value) => {
                    return Err(bad(format!(
                        "a {} variable cannot take the value {value:?}",
                        kind.name()
                    )));
                }
            };
            let _ = writeln!(
                s,
                r#"    <ssv:Parameter name="{}">{element}</ssv:Parameter>"#,
                esc(&reference)
            );
        }
    }
    let _ = writeln!(s, "  </ssv:Parameters>");
    let _ = writeln!(s, "</ssv:ParameterSet>");
    Ok(s)
}

/// The scenario as the root system of an SSD.
struct System<'a> {
    scenario: &'a Scenario,
    fmus: &'a [(PathBuf, Fmu)],
    /// FMU index and entry of each component.
    resources: &'a [(usize, String)],
    /// The system's name.
    name: &'a str,
    /// The scenario's own parameters.
    own: &'a BTreeMap<String, BTreeMap<String, Value>>,
}

impl System<'_> {
    /// An SSD called `ssd_name`, binding the scenario's own parameters (when there are any) and
    /// then the set `variant`.
    fn ssd(&self, ssd_name: &str, description: &str, variant: Option<&str>) -> String {
        let System {
            scenario,
            fmus,
            resources,
            name,
            own,
        } = *self;
        let mut s = String::new();
        let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let description = if description.is_empty() {
            String::new()
        } else {
            format!(r#" description="{}""#, esc(description))
        };
        let _ = writeln!(
            s,
            r#"<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" xmlns:ssc="{NS_SSC}" xmlns:oms="{NS_OMS}" xmlns:pamsim="{NS_PAMSIM}" version="1.0" name="{}"{description} generationTool="{}">"#,
            esc(ssd_name),
            esc(&generation_tool())
        );
        let _ = writeln!(s, r#"  <ssd:System name="{}">"#, esc(name));
        let bound: Vec<&str> = (!own.is_empty())
            .then_some(SCENARIO_SET)
            .into_iter()
            .chain(variant)
            .collect();
        if !bound.is_empty() {
            let _ = writeln!(s, "    <ssd:ParameterBindings>");
            for set in bound {
                let _ = writeln!(
                    s,
                    r#"      <ssd:ParameterBinding source="resources/{}.ssv"/>"#,
                    esc(set)
                );
            }
            let _ = writeln!(s, "    </ssd:ParameterBindings>");
        }
        let _ = writeln!(s, "    <ssd:Elements>");
        let mut units: Vec<String> = Vec::new();
        for (component, (index, entry)) in scenario.components.iter().zip(resources) {
            let fmu = &fmus[*index].1;
            let _ = writeln!(
                s,
                r#"      <ssd:Component name="{}" type="{FMU_TYPE}" source="{}" implementation="CoSimulation">"#,
                esc(&component.name),
                esc(entry)
            );
            // Every output, and the inputs that are connected: SSP asks only for the connectors
            // that connections use, and fmpy's simulate_ssp (0.3.32) wires an unconnected input
            // to the source of the input listed before it.
            let connected = |v: &str| {
                scenario
                    .connections
                    .iter()
                    .any(|c| c.to == format!("{}.{v}", component.name))
            };
            let connectors: Vec<_> = fmu
                .variables()
                .iter()
                .filter(|v| {
                    v.causality == Causality::Output
                        || (v.causality == Causality::Input && connected(&v.name))
                })
                .collect();
            if !connectors.is_empty() {
                let _ = writeln!(s, "        <ssd:Connectors>");
                for v in connectors {
                    let kind = if v.causality == Causality::Input {
                        "input"
                    } else {
                        "output"
                    };
                    let ty = match v.kind {
                        VarType::Real => match &v.unit {
                            Some(unit) => {
                                if !units.contains(unit) {
                                    units.push(unit.clone());
                                }
                                format!(r#"<ssc:Real unit="{}"/>"#, esc(unit))
                            }
                            None => "<ssc:Real/>".to_owned(),
                        },
                        VarType::Integer => "<ssc:Integer/>".to_owned(),
                        VarType::Boolean => "<ssc:Boolean/>".to_owned(),
                        VarType::String => "<ssc:String/>".to_owned(),
                        // ssc:Enumeration must name an ssd:Enumerations entry; without the type
                        // element the FMU's own type applies, as for the FMI 3.0 types SSP 1.0
                        // has no word for.
                        VarType::Enumeration | VarType::Other(_) => String::new(),
                    };
                    let description = v
                        .description
                        .as_deref()
                        .map(|d| format!(r#" description="{}""#, esc(d)))
                        .unwrap_or_default();
                    let _ = writeln!(
                        s,
                        r#"          <ssd:Connector name="{}" kind="{kind}"{description}>{ty}</ssd:Connector>"#,
                        esc(&v.name)
                    );
                }
                let _ = writeln!(s, "        </ssd:Connectors>");
            }
            let _ = writeln!(s, "      </ssd:Component>");
        }
        let _ = writeln!(s, "    </ssd:Elements>");
        if !scenario.connections.is_empty() {
            let _ = writeln!(s, "    <ssd:Connections>");
            for c in &scenario.connections {
                let split = |r: &str| {
                    crate::scenario::split_reference(r)
                        .map_or((String::new(), r.to_owned()), |(a, b)| {
                            (a.to_owned(), b.to_owned())
                        })
                };
                let ((se, sc), (ee, ec)) = (split(&c.from), split(&c.to));
                let _ = writeln!(
                    s,
                    r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                    esc(&se),
                    esc(&sc),
                    esc(&ee),
                    esc(&ec)
                );
            }
            let _ = writeln!(s, "    </ssd:Connections>");
        }
        // OMSimulator keeps the fixed step of a system in this annotation; pamsim reads it back.
        let _ = writeln!(s, "    <ssd:Annotations>");
        let _ = writeln!(s, r#"      <ssc:Annotation type="{OMS_ANNOTATION}">"#);
        let _ = writeln!(
            s,
            r#"        <oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="{}"/></oms:SimulationInformation></oms:Annotations>"#,
            double(scenario.step)
        );
        let _ = writeln!(s, "      </ssc:Annotation>");
        let _ = writeln!(s, "    </ssd:Annotations>");
        let _ = writeln!(s, "  </ssd:System>");
        let definitions = unit_definitions(fmus, &units);
        if !definitions.is_empty() {
            let _ = writeln!(s, "  <ssd:Units>");
            for d in definitions {
                let _ = writeln!(s, "    {d}");
            }
            let _ = writeln!(s, "  </ssd:Units>");
        }
        let _ = writeln!(
            s,
            r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}">"#,
            double(scenario.start),
            double(scenario.stop)
        );
        let _ = writeln!(s, "    <ssd:Annotations>");
        let _ = writeln!(s, r#"      <ssc:Annotation type="{PAMSIM_ANNOTATION}">"#);
        let _ = writeln!(
            s,
            r#"        <pamsim:Run recordEvery="{}">"#,
            scenario.record_every
        );
        for r in &scenario.record {
            let _ = writeln!(s, r#"          <pamsim:Record variable="{}"/>"#, esc(r));
        }
        for m in &scenario.metrics {
            let from = m
                .from
                .map(|f| format!(r#" from="{}""#, double(f)))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                r#"          <pamsim:Metric name="{}" reference="{}" signal="{}"{from}/>"#,
                esc(&m.name),
                esc(&m.reference),
                esc(&m.signal)
            );
        }
        let _ = writeln!(s, "        </pamsim:Run>");
        let _ = writeln!(s, "      </ssc:Annotation>");
        let _ = writeln!(s, "    </ssd:Annotations>");
        let _ = writeln!(s, "  </ssd:DefaultExperiment>");
        let _ = writeln!(s, "</ssd:SystemStructureDescription>");
        s
    }
}

/// `ssc:Unit` elements for `units`, from the FMUs' unit definitions (a unit no FMU defines is
/// left out: the connector still names it).
fn unit_definitions(fmus: &[(PathBuf, Fmu)], units: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for unit in units {
        let found = fmus.iter().find_map(|(_, fmu)| fmu.unit_definition(unit));
        let Some(base) = found else { continue };
        let mut attrs = String::new();
        for (name, value) in UnitDefinition::BASE_UNITS.iter().zip(base.exponents) {
            if value != 0 {
                let _ = write!(attrs, r#" {name}="{value}""#);
            }
        }
        if base.factor != 1.0 {
            let _ = write!(attrs, r#" factor="{}""#, double(base.factor));
        }
        if base.offset != 0.0 {
            let _ = write!(attrs, r#" offset="{}""#, double(base.offset));
        }
        out.push(format!(
            r#"<ssc:Unit name="{}"><ssc:BaseUnit{attrs}/></ssc:Unit>"#,
            esc(unit)
        ));
    }
    out
}
