//! The model description, derived from the variable table, and the check that the copy kept in
//! `modelDescription/` has not drifted from it.

use std::fmt::Write as _;

use crate::logger::CATEGORIES;
use crate::state::{FNV_OFFSET, fnv1a};
use crate::units::SI_UNITS;
use crate::variables::{Causality, Start, Type, Variability, Variable};
use crate::{Model, ModelInfo};

/// `generationTool` of both standards' model descriptions: this layer, whichever standard it
/// writes for.
pub(crate) const GENERATION_TOOL: &str =
    concat!("PAM co-simulation export layer ", env!("CARGO_PKG_VERSION"));

/// A hash of everything the binary and its model description must agree on: identifier, and each
/// variable's name, value reference, type, causality, variability, initial, start, range and unit.
pub fn interface_hash(info: &ModelInfo) -> u64 {
    hash_with(info, FNV_OFFSET)
}

fn hash_with(info: &ModelInfo, seed: u64) -> u64 {
    let mut h = fnv1a(info.model_identifier.as_bytes(), seed);
    for v in info.variables {
        h = fnv1a(v.name.as_bytes(), h);
        h = fnv1a(&v.vr.to_le_bytes(), h);
        let start = match v.start {
            Start::None => 0,
            Start::Real(x) => x.to_bits(),
            Start::Integer(x) => x as u64,
            Start::Boolean(x) => u64::from(x),
            Start::String(s) => fnv1a(s.as_bytes(), FNV_OFFSET),
        };
        let tags = [
            v.ty as u8,
            v.causality as u8,
            v.variability as u8,
            v.initial.map_or(9, |i| i as u8),
        ];
        h = fnv1a(&tags, h);
        for x in [
            start,
            v.min.map_or(0, f64::to_bits),
            v.max.map_or(0, f64::to_bits),
        ] {
            h = fnv1a(&x.to_le_bytes(), h);
        }
        h = fnv1a(v.unit.unwrap_or("").as_bytes(), h);
    }
    h
}

/// The GUID of the model: derived from the interface, so that it changes whenever the interface
/// does and a model description of another build is refused at instantiation.
pub fn guid(info: &ModelInfo) -> String {
    let a = hash_with(info, FNV_OFFSET);
    let b = hash_with(info, FNV_OFFSET ^ 0x9e37_79b9_7f4a_7c15);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

pub(crate) fn number(x: f64) -> String {
    format!("{x}")
}

/// Checks the table for what the XML schema and FMI 2.0's rules demand but Rust types cannot say.
pub(crate) fn check_table(info: &ModelInfo) -> Result<(), String> {
    let units: Vec<&str> = SI_UNITS
        .iter()
        .chain(info.extra_units)
        .map(|u| u.name)
        .collect();
    for (i, v) in info.variables.iter().enumerate() {
        let at = || format!("{}: variable {} ({})", info.model_identifier, v.name, v.vr);
        if v.vr as usize != i {
            return Err(format!(
                "{}: value reference must equal its position {i}",
                at()
            ));
        }
        if info.variables[..i].iter().any(|w| w.name == v.name) {
            return Err(format!("{}: name used twice", at()));
        }
        if let Some(u) = v.unit
            && !units.contains(&u)
        {
            return Err(format!("{}: unit {u} is not defined", at()));
        }
        let start_ok = matches!(
            (v.ty, v.start),
            (_, Start::None)
                | (Type::Real, Start::Real(_))
                | (Type::Integer, Start::Integer(_))
                | (Type::Boolean, Start::Boolean(_))
                | (Type::String, Start::String(_))
        );
        if !start_ok {
            return Err(format!("{}: start value of another type", at()));
        }
        let needs_start = matches!(v.causality, Causality::Input | Causality::Parameter);
        if needs_start && v.start == Start::None {
            return Err(format!(
                "{}: inputs and parameters need a start value",
                at()
            ));
        }
        if v.ty != Type::Real && v.variability == Variability::Continuous {
            return Err(format!("{}: only Real variables may be continuous", at()));
        }
        for dep in v.depends_on {
            match info.variables.get(*dep as usize) {
                Some(d) if d.causality == Causality::Input => {}
                Some(_) if info.states().any(|s| s == *dep) => {}
                _ => {
                    return Err(format!(
                        "{}: dependency {dep} is neither an input nor a continuous state",
                        at()
                    ));
                }
            }
        }
        if let Some(state) = v.derivative {
            match info.variables.get(state as usize) {
                Some(s) if s.ty == Type::Real && s.variability == Variability::Continuous => {}
                _ => {
                    return Err(format!(
                        "{}: derivative of {state}, not a continuous Real",
                        at()
                    ));
                }
            }
            if v.ty != Type::Real || !info.model_exchange {
                return Err(format!(
                    "{}: only a Real of a Model Exchange FMU may be a derivative",
                    at()
                ));
            }
        }
        if v.event_indicator && (v.ty != Type::Real || !info.model_exchange) {
            return Err(format!(
                "{}: only a Real of a Model Exchange FMU may be an event indicator",
                at()
            ));
        }
    }
    Ok(())
}

/// The `modelDescription.xml` of a model.
///
/// # Panics
/// If the variable table breaks a rule of FMI 2.0 (a programming error caught by the model
/// description test of every FMU crate).
pub fn model_description(info: &ModelInfo) -> String {
    if let Err(e) = check_table(info) {
        panic!("invalid variable table: {e}");
    }
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{}" generationTool="{}" variableNamingConvention="flat" numberOfEventIndicators="{}">"#,
        escape(info.model_name),
        guid(info),
        escape(info.description),
        escape(info.version),
        escape(GENERATION_TOOL),
        info.event_indicator_count(),
    );
    if info.model_exchange {
        let _ = writeln!(
            w,
            r#"  <ModelExchange modelIdentifier="{}" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
            escape(info.model_identifier)
        );
    }
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        escape(info.model_identifier)
    );
    let used: Vec<&str> = info.variables.iter().filter_map(|v| v.unit).collect();
    let _ = writeln!(w, "  <UnitDefinitions>");
    for unit in SI_UNITS
        .iter()
        .chain(info.extra_units)
        .filter(|u| used.contains(&u.name))
    {
        let mut base = String::new();
        for (name, e) in [("kg", unit.kg), ("m", unit.m), ("s", unit.s)] {
            if e != 0 {
                let _ = write!(base, r#" {name}="{e}""#);
            }
        }
        let _ = writeln!(
            w,
            r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
            escape(unit.name)
        );
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
    let _ = writeln!(w, "  <LogCategories>");
    for (name, description) in CATEGORIES {
        let _ = writeln!(
            w,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(description)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    let (start, stop, step) = info.default_experiment;
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
        number(start),
        number(stop),
        number(step)
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for v in info.variables {
        write_variable(w, v);
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let outputs: Vec<&Variable> = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        let _ = writeln!(w, "    <Outputs>");
        for v in &outputs {
            let deps: Vec<String> = sorted(v.depends_on).map(|d| (d + 1).to_string()).collect();
            let kinds: Vec<&str> = v.depends_on.iter().map(|_| "dependent").collect();
            let _ = writeln!(
                w,
                r#"      <Unknown index="{}" dependencies="{}" dependenciesKind="{}"/>"#,
                v.vr + 1,
                deps.join(" "),
                kinds.join(" ")
            );
        }
        let _ = writeln!(w, "    </Outputs>");
    }
    if info.state_count() > 0 {
        let _ = writeln!(w, "    <Derivatives>");
        for v in info.derivatives() {
            let deps: Vec<String> = sorted(v.depends_on).map(|d| (d + 1).to_string()).collect();
            let kinds: Vec<&str> = v.depends_on.iter().map(|_| "dependent").collect();
            let _ = writeln!(
                w,
                r#"      <Unknown index="{}" dependencies="{}" dependenciesKind="{}"/>"#,
                v.vr + 1,
                deps.join(" "),
                kinds.join(" ")
            );
        }
        let _ = writeln!(w, "    </Derivatives>");
    }
    let initial: Vec<&Variable> = info
        .variables
        .iter()
        .filter(|v| initial_unknown(info, v))
        .collect();
    if !initial.is_empty() {
        let _ = writeln!(w, "    <InitialUnknowns>");
        for v in initial {
            let _ = writeln!(w, r#"      <Unknown index="{}"/>"#, v.vr + 1);
        }
        let _ = writeln!(w, "    </InitialUnknowns>");
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// Value references in increasing order, as the dependency lists of both standards give them.
pub(crate) fn sorted(vrs: &[u32]) -> impl Iterator<Item = u32> + use<> {
    let mut v = vrs.to_vec();
    v.sort_unstable();
    v.into_iter()
}

/// Whether a variable is an initial unknown (FMI 2.0, 2.2.8; FMI 3.0, 2.4.8): an output or a
/// calculated parameter, or a continuous state or state derivative that is not exact.
pub(crate) fn initial_unknown(info: &ModelInfo, v: &Variable) -> bool {
    let state = info.states().any(|s| s == v.vr);
    matches!(
        v.causality,
        Causality::Output | Causality::CalculatedParameter
    ) || ((state || v.derivative.is_some()) && v.initial != Some(crate::Initial::Exact))
}

/// The `derivative` attribute (FMI 2.0: the state's index, from 1; FMI 3.0: its value
/// reference) and the `nominal` attribute of a Real.
pub(crate) fn write_state_attributes(w: &mut String, v: &Variable, index_base: u32) {
    if let Some(state) = v.derivative {
        let _ = write!(w, r#" derivative="{}""#, state + index_base);
    }
    if let Some(nominal) = v.nominal {
        let _ = write!(w, r#" nominal="{}""#, number(nominal));
    }
}

/// The `unit`, `min` and `max` attributes of a variable, as both FMI versions write them (an
/// Integer's bounds as integers).
pub(crate) fn write_unit_and_range(w: &mut String, v: &Variable) {
    if let Some(unit) = v.unit {
        let _ = write!(w, r#" unit="{}""#, escape(unit));
    }
    let integer = v.ty == Type::Integer;
    let fmt = |x: f64| {
        if integer {
            format!("{}", x as i64)
        } else {
            number(x)
        }
    };
    if let Some(min) = v.min {
        let _ = write!(w, r#" min="{}""#, fmt(min));
    }
    if let Some(max) = v.max {
        let _ = write!(w, r#" max="{}""#, fmt(max));
    }
}

fn write_variable(w: &mut String, v: &Variable) {
    let _ = write!(
        w,
        r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
        escape(v.name),
        v.vr,
        escape(v.description),
        v.causality_name(),
        v.variability_name()
    );
    if let Some(initial) = v.initial_name() {
        let _ = write!(w, r#" initial="{initial}""#);
    }
    let _ = write!(w, ">\n      <{}", v.ty.name());
    write_unit_and_range(w, v);
    write_state_attributes(w, v, 1);
    match v.start {
        Start::None => {}
        Start::Real(x) => {
            let _ = write!(w, r#" start="{}""#, number(x));
        }
        Start::Integer(x) => {
            let _ = write!(w, r#" start="{x}""#);
        }
        Start::Boolean(x) => {
            let _ = write!(w, r#" start="{x}""#);
        }
        Start::String(s) => {
            let _ = write!(w, r#" start="{}""#, escape(s));
        }
    }
    let _ = writeln!(w, "/>\n    </ScalarVariable>");
}

/// Asserts that the model description kept at `path` is the one derived from the table of `M`.
/// With `FMI_BLESS=1` in the environment it writes the file instead.
///
/// # Panics
/// When the file differs or cannot be read: this is the drift test of each FMU crate.
pub fn assert_model_description<M: Model>(path: &str) {
    let generated = model_description(M::INFO);
    if std::env::var_os("FMI_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(path, &generated).unwrap_or_else(|e| panic!("cannot write {path}: {e}"));
        return;
    }
    let kept = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    assert!(
        kept == generated,
        "{path} has drifted from the variable table of {}; regenerate it with \
         `FMI_BLESS=1 cargo test -p <crate> model_description` and review the diff",
        M::INFO.model_identifier
    );
}
