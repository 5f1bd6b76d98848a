//! What a foreign importer reads from `modelDescription.xml`: identifier, GUID, capabilities, log
//! categories and the variables with their attributes. Read with the XML of the `.fmu`, not with
//! the Rust variable tables, so the suites test the FMU the way a master sees it.

/// Base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// `<Real>`
    Real,
    /// `<Integer>` (and `<Enumeration>`, which is accessed as Integer).
    Integer,
    /// `<Boolean>`
    Boolean,
    /// `<String>`
    String,
}

/// `causality` (FMI 2.0 section 2.2.7; default `local`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`
    Parameter,
    /// `calculatedParameter`
    CalculatedParameter,
    /// `input`
    Input,
    /// `output`
    Output,
    /// `local`
    Local,
    /// `independent`
    Independent,
}

/// `variability` (FMI 2.0 section 2.2.7; default `continuous`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// `constant`
    Constant,
    /// `fixed`
    Fixed,
    /// `tunable`
    Tunable,
    /// `discrete`
    Discrete,
    /// `continuous`
    Continuous,
}

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// `name`
    pub name: String,
    /// `valueReference`
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// `causality`
    pub causality: Causality,
    /// `variability`
    pub variability: Variability,
    /// `initial`, with FMI 2.0's default for the causality and variability when absent.
    pub initial: Option<String>,
    /// `start`, as written.
    pub start: Option<String>,
    /// `min`
    pub min: Option<f64>,
    /// `max`
    pub max: Option<f64>,
}

impl ScalarVariable {
    /// Whether FMI 2.0 lets the master set this variable in the given state (section 4.2.4, the
    /// footnotes of the state table): before initialization (instantiated, and initialization mode
    /// for `initial = exact`) the non-constant variables with an exact or approximate start value
    /// and the inputs; after initialization only inputs and tunable parameters.
    pub fn settable(&self, initialized: bool, in_initialization_mode: bool) -> bool {
        if self.variability == Variability::Constant {
            return false;
        }
        if self.causality == Causality::Input {
            return true;
        }
        if initialized {
            return self.causality == Causality::Parameter
                && self.variability == Variability::Tunable;
        }
        match self.initial.as_deref() {
            Some("exact") => true,
            Some("approx") => !in_initialization_mode,
            _ => false,
        }
    }

    /// The start value of a Real, Integer or Boolean as a float (Booleans as 0 or 1).
    pub fn start_number(&self) -> Option<f64> {
        let s = self.start.as_deref()?;
        match self.ty {
            VarType::Boolean => Some(if s == "true" || s == "1" { 1.0 } else { 0.0 }),
            VarType::String => None,
            _ => s.parse().ok(),
        }
    }
}

/// The parts of a model description the suites use.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// `CoSimulation/@modelIdentifier`
    pub model_identifier: String,
    /// `guid`
    pub guid: String,
    /// `canGetAndSetFMUstate`
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate`
    pub can_serialize_state: bool,
    /// `LogCategories/Category/@name`
    pub log_categories: Vec<String>,
    /// `DefaultExperiment` start, stop and step size, with FMI's defaults where absent.
    pub default_experiment: (f64, Option<f64>, Option<f64>),
    /// Every scalar variable in document order.
    pub variables: Vec<ScalarVariable>,
    /// A `<ModelExchange>` element is there.
    pub model_exchange: bool,
    /// `ModelStructure/Derivatives/Unknown` elements: the number of continuous states.
    pub states: usize,
    /// `numberOfEventIndicators`.
    pub event_indicators: usize,
}

fn attr_f64(node: roxmltree::Node, name: &str) -> Result<Option<f64>, String> {
    node.attribute(name)
        .map(|s| {
            s.parse::<f64>()
                .map_err(|e| format!("attribute {name}=\"{s}\": {e}"))
        })
        .transpose()
}

fn flag(node: roxmltree::Node, name: &str) -> bool {
    node.attribute(name) == Some("true")
}

/// FMI 2.0 section 2.2.7: the default of `initial` when it is not written.
fn default_initial(causality: Causality, variability: Variability) -> Option<&'static str> {
    match (causality, variability) {
        (_, Variability::Constant) => Some("exact"),
        (Causality::Parameter, _) => Some("exact"),
        (Causality::CalculatedParameter, _) | (Causality::Output | Causality::Local, _) => {
            Some("calculated")
        }
        _ => None,
    }
}

impl Description {
    /// Parses the text of a `modelDescription.xml`.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| e.to_string())?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription"
            || root.attribute("fmiVersion") != Some("2.0")
        {
            return Err("not an FMI 2.0 model description".into());
        }
        let guid = root.attribute("guid").ok_or("no guid")?.to_owned();
        let cs = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .ok_or("no CoSimulation element")?;
        let model_identifier = cs
            .attribute("modelIdentifier")
            .ok_or("no modelIdentifier")?
            .to_owned();
        let log_categories = root
            .descendants()
            .filter(|n| n.has_tag_name("Category"))
            .filter_map(|n| n.attribute("name").map(str::to_owned))
            .collect();
        let default_experiment = match root
            .children()
            .find(|n| n.has_tag_name("DefaultExperiment"))
        {
            Some(d) => (
                attr_f64(d, "startTime")?.unwrap_or(0.0),
                attr_f64(d, "stopTime")?,
                attr_f64(d, "stepSize")?,
            ),
            None => (0.0, None, None),
        };
        let mut variables = Vec::new();
        for sv in root
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
        {
            let name = sv
                .attribute("name")
                .ok_or("a variable without name")?
                .to_owned();
            let vr = sv
                .attribute("valueReference")
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| format!("{name}: no valueReference"))?;
            let causality = match sv.attribute("causality").unwrap_or("local") {
                "parameter" => Causality::Parameter,
                "calculatedParameter" => Causality::CalculatedParameter,
                "input" => Causality::Input,
                "output" => Causality::Output,
                "local" => Causality::Local,
                "independent" => Causality::Independent,
                other => return Err(format!("{name}: causality {other}")),
            };
            let variability = match sv.attribute("variability").unwrap_or("continuous") {
                "constant" => Variability::Constant,
                "fixed" => Variability::Fixed,
                "tunable" => Variability::Tunable,
                "discrete" => Variability::Discrete,
                "continuous" => Variability::Continuous,
                other => return Err(format!("{name}: variability {other}")),
            };
            let ty_node = sv
                .children()
                .find(|n| n.is_element())
                .ok_or_else(|| format!("{name}: no type element"))?;
            let ty = match ty_node.tag_name().name() {
                "Real" => VarType::Real,
                "Integer" | "Enumeration" => VarType::Integer,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                other => return Err(format!("{name}: type {other}")),
            };
            let initial = sv
                .attribute("initial")
                .map(str::to_owned)
                .or_else(|| default_initial(causality, variability).map(str::to_owned));
            variables.push(ScalarVariable {
                name,
                vr,
                ty,
                causality,
                variability,
                initial,
                start: ty_node.attribute("start").map(str::to_owned),
                min: attr_f64(ty_node, "min")?,
                max: attr_f64(ty_node, "max")?,
            });
        }
        Ok(Description {
            model_identifier,
            guid,
            can_get_and_set_state: flag(cs, "canGetAndSetFMUstate"),
            can_serialize_state: flag(cs, "canSerializeFMUstate"),
            log_categories,
            default_experiment,
            variables,
            model_exchange: root.children().any(|n| n.has_tag_name("ModelExchange")),
            states: root
                .descendants()
                .find(|n| n.has_tag_name("Derivatives"))
                .map_or(0, |d| {
                    d.children().filter(|n| n.has_tag_name("Unknown")).count()
                }),
            event_indicators: root
                .attribute("numberOfEventIndicators")
                .and_then(|n| n.parse().ok())
                .unwrap_or(0),
        })
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The value reference of the variable with this name.
    pub fn vr(&self, name: &str) -> Option<u32> {
        self.variable(name).map(|v| v.vr)
    }

    /// The variable with this value reference and type.
    pub fn by_vr(&self, vr: u32, ty: VarType) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.vr == vr && v.ty == ty)
    }

    /// A value reference that no variable of any type uses.
    pub fn unknown_vr(&self) -> u32 {
        self.variables
            .iter()
            .map(|v| v.vr)
            .max()
            .map_or(0, |m| m + 1)
    }

    /// Whether every name is an output (or input) of this model: used to tell the roles apart.
    pub fn has(&self, causality: Causality, names: &[&str]) -> bool {
        names
            .iter()
            .all(|n| self.variable(n).is_some_and(|v| v.causality == causality))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
  <LogCategories><Category name="logAll"/></LogCategories>
  <DefaultExperiment startTime="0.5" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="2" min="0"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="3" causality="parameter" variability="tunable"><Real start="3"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="4" initial="approx"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="5" variability="constant"><Integer start="4"/></ScalarVariable>
    <ScalarVariable name="d" valueReference="6" causality="calculatedParameter" variability="fixed"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn attributes_and_defaults_of_section_2_2_7() {
        let d = Description::parse(XML).unwrap();
        assert_eq!((d.model_identifier.as_str(), d.guid.as_str()), ("m", "{g}"));
        assert!(d.can_get_and_set_state && !d.can_serialize_state);
        assert_eq!(d.default_experiment, (0.5, None, Some(0.01)));
        assert_eq!(d.log_categories, ["logAll"]);
        let k = d.variable("k").unwrap();
        assert_eq!(
            (k.initial.as_deref(), k.min, k.start_number()),
            (Some("exact"), Some(0.0), Some(2.0))
        );
        assert_eq!(
            d.variable("y").unwrap().initial.as_deref(),
            Some("calculated")
        );
        assert_eq!(d.variable("u").unwrap().initial, None);
        assert_eq!(d.variable("c").unwrap().ty, VarType::Integer);
        assert_eq!(d.unknown_vr(), 7);
    }

    #[test]
    fn settable_follows_the_state_table_footnotes() {
        let d = Description::parse(XML).unwrap();
        // (name, instantiated, initialization mode, step complete)
        for (name, inst, init, step) in [
            ("u", true, true, true),
            ("y", false, false, false),
            ("k", true, true, false),
            ("g", true, true, true),
            ("a", true, false, false),
            ("c", false, false, false),
            ("d", false, false, false),
        ] {
            let v = d.variable(name).unwrap();
            assert_eq!(
                (
                    v.settable(false, false),
                    v.settable(false, true),
                    v.settable(true, false)
                ),
                (inst, init, step),
                "{name}"
            );
        }
    }
}
