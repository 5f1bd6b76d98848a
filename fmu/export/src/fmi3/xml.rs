//! The FMI 3.0 model description, derived from the same variable table as FMI 2.0's, and its
//! drift check against the copy kept in `modelDescription/fmi3/`.

use std::fmt::Write as _;

use super::type_name;
use crate::logger::CATEGORIES;
use crate::units::SI_UNITS;
use crate::variables::{Causality, Start, Variable};
use crate::xml::{
    GENERATION_TOOL, check_table, escape, guid, initial_unknown, number, sorted,
    write_state_attributes, write_unit_and_range,
};
use crate::{Model, ModelInfo};

/// Name of the independent variable FMI 3.0 requires (section 2.4.7.4); the table may not use it.
pub const TIME: &str = "time";

/// Value reference of `time`: the first one after the table's.
#[inline]
pub(crate) fn time_vr(info: &ModelInfo) -> u32 {
    info.variables.len() as u32
}

/// The FMI 3.0 `modelDescription.xml` of a model.
///
/// # Panics
/// If the variable table breaks a rule of FMI 2.0 or 3.0 (a programming error caught by the model
/// description test that `export_fmu!` adds to every FMU crate).
pub fn model_description3(info: &ModelInfo) -> String {
    if let Err(e) = check_table(info) {
        panic!("invalid variable table: {e}");
    }
    assert!(
        info.variable(TIME).is_none(),
        "{}: '{TIME}' is FMI 3.0's independent variable",
        info.model_identifier
    );
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" version="{}" generationTool="{}" variableNamingConvention="flat">"#,
        escape(info.model_name),
        guid(info),
        escape(info.description),
        escape(info.version),
        escape(GENERATION_TOOL),
    );
    if info.model_exchange {
        let _ = writeln!(
            w,
            r#"  <ModelExchange modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>"#,
            escape(info.model_identifier)
        );
    }
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>"#,
        escape(info.model_identifier)
    );
    let used: Vec<&str> = info
        .variables
        .iter()
        .filter_map(|v| v.unit)
        .chain(["s"])
        .collect();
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
            escape(&description.replace("fmi2", "fmi3"))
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
    let _ = writeln!(
        w,
        r#"    <Float64 name="{TIME}" valueReference="{}" description="Simulation time" causality="independent" variability="continuous" unit="s"/>"#,
        time_vr(info)
    );
    for v in info.variables {
        write_variable(w, v);
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    for v in info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        let deps: Vec<String> = sorted(v.depends_on).map(|d| d.to_string()).collect();
        let kinds: Vec<&str> = v.depends_on.iter().map(|_| "dependent").collect();
        let _ = writeln!(
            w,
            r#"    <Output valueReference="{}" dependencies="{}" dependenciesKind="{}"/>"#,
            v.vr,
            deps.join(" "),
            kinds.join(" ")
        );
    }
    for v in info.derivatives() {
        let deps: Vec<String> = sorted(v.depends_on).map(|d| d.to_string()).collect();
        let kinds: Vec<&str> = v.depends_on.iter().map(|_| "dependent").collect();
        let _ = writeln!(
            w,
            r#"    <ContinuousStateDerivative valueReference="{}" dependencies="{}" dependenciesKind="{}"/>"#,
            v.vr,
            deps.join(" "),
            kinds.join(" ")
        );
    }
    for v in info.variables.iter().filter(|v| initial_unknown(info, v)) {
        let _ = writeln!(w, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr);
    }
    for v in info.event_indicators() {
        let _ = writeln!(w, r#"    <EventIndicator valueReference="{}"/>"#, v.vr);
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

fn write_variable(w: &mut String, v: &Variable) {
    let _ = write!(
        w,
        r#"    <{} name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
        type_name(v.ty),
        escape(v.name),
        v.vr,
        escape(v.description),
        v.causality_name(),
        v.variability_name()
    );
    if let Some(initial) = v.initial_name() {
        let _ = write!(w, r#" initial="{initial}""#);
    }
    write_unit_and_range(w, v);
    write_state_attributes(w, v, 0);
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
            // FMI 3.0 gives a String its start values as child elements (String arrays).
            let _ = writeln!(
                w,
                ">\n      <Start value=\"{}\"/>\n    </String>",
                escape(s)
            );
            return;
        }
    }
    let _ = writeln!(w, "/>");
}

/// Asserts that the FMI 3.0 model description kept at `path` is the one derived from the table
/// of `M`. With `FMI_BLESS=1` in the environment it writes the file instead.
///
/// # Panics
/// When the file differs or cannot be read.
pub fn assert_model_description3<M: Model>(path: &str) {
    let generated = model_description3(M::INFO);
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

/// The drift test `export_fmu!` adds to every FMU crate: the FMI 3.0 description of an FMU whose
/// FMI 2.0 description is kept (in `modelDescription/` of the crate's folder or an ancestor) is
/// kept beside it, in `modelDescription/fmi3/`, and equals the generated one. An FMU whose
/// interface is kept nowhere (a test FMU) must still give a valid description.
///
/// # Panics
/// When the kept file differs or cannot be read, or the table is invalid.
pub fn assert_kept_model_description3<M: Model>(manifest_dir: &str) {
    let id = M::INFO.model_identifier;
    let kept = std::path::Path::new(manifest_dir)
        .ancestors()
        .map(|dir| dir.join("modelDescription"))
        .find(|dir| dir.join(format!("{id}.xml")).is_file());
    match kept {
        Some(dir) => assert_model_description3::<M>(
            &dir.join("fmi3").join(format!("{id}.xml")).to_string_lossy(),
        ),
        None => assert!(model_description3(M::INFO).contains(r#"fmiVersion="3.0""#)),
    }
}
