//! Loads any FMI 2.0 FMU, co-simulation or Model Exchange or both, archive or unpacked folder,
//! through the `fmi` crate's importer.
//!
//! Each [`Fmu`] is extracted to its own temporary folder, every entry checked first
//! ([`crate::archive`]: names, file types, sizes), and its library is opened once with
//! `dlopen(RTLD_LAZY | RTLD_LOCAL)` (libloading's default, never `RTLD_GLOBAL`), so the
//! `fmi2*` symbols of different FMUs never shadow each other. No library is opened before the
//! whole archive is extracted and the library's ELF headers are checked (on Linux), so none of
//! its constructors runs for a file that is refused. Instances created from the same [`Fmu`]
//! share that handle (the loader counts references to the same file), and every problem found
//! while loading is an [`Error::Fmu`] that names the file. The `fmi` crate's binding does the
//! `dlopen`; instances are made by [`crate::instance`]; this module needs no `unsafe`.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{
    Causality, Fmi2ModelDescription, ScalarVariable, ScalarVariableElement, Variability,
};
use fmi::schema::traits::FmiModelDescription;
use fmi::traits::FmiImport;

use crate::error::{Error, FmuProblem};
use crate::instance::{Instance, InstantiateFailure, Interface};

/// Type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
    /// Enumeration (an `fmi2Integer` on the wire).
    Enumeration,
}

impl VarType {
    /// The element name of the model description.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

/// One scalar variable of a model description, in the form the runtime needs.
#[derive(Debug, Clone)]
pub struct Variable {
    /// Name as in the model description.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Type.
    pub kind: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability (FMI default: continuous).
    pub variability: Variability,
    /// Start value as written in the XML, if any.
    pub start: Option<String>,
    /// Unit (the `unit` attribute, or the unit of its declared type).
    pub unit: Option<String>,
    /// Description.
    pub description: Option<String>,
}

/// A loaded FMU: its extracted files, parsed model description and opened library.
pub struct Fmu {
    path: PathBuf,
    import: Fmi2Import,
    variables: Vec<Variable>,
    feedthrough: bool,
    platforms: Vec<String>,
    /// Holds the library of each declared interface open for the lifetime of the FMU: one
    /// handle per library (one when both interfaces share a model identifier).
    _bindings: Vec<fmi::fmi2::binding::Fmi2Binding>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// FMI platform folder name for the machine this runs on.
pub fn platform_folder() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") | ("linux", "aarch64") => Some("linux64"),
        ("linux", "x86") => Some("linux32"),
        ("windows", "x86_64") => Some("win64"),
        ("windows", "x86") => Some("win32"),
        ("macos", "x86_64") | ("macos", "aarch64") => Some("darwin64"),
        _ => None,
    }
}

impl Fmu {
    /// Loads the FMU at `path` (a `.fmu` archive or a folder holding an unpacked FMU) and opens
    /// its library for this platform.
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu, Error> {
        let path = path.as_ref();
        let fail = |problem| Error::fmu(path, problem);
        // The schema parser of the `fmi` crate has a few `expect`s on malformed XML; a panic
        // there is a bad file, not a bug of the caller.
        match catch_unwind(AssertUnwindSafe(|| Self::load_inner(path))) {
            Ok(result) => result,
            Err(_) => Err(fail(FmuProblem::BadModelDescription(
                "the model description parser gave up on this file".into(),
            ))),
        }
    }

    fn load_inner(path: &Path) -> Result<Fmu, Error> {
        let fail = |problem| Error::fmu(path, problem);
        let dir = unpack(path).map_err(fail)?;
        let xml = read_model_description(dir.path()).map_err(fail)?;
        let doc = roxmltree::Document::parse(&xml)
            .map_err(|e| fail(FmuProblem::BadModelDescription(one_line(&e.to_string()))))?;
        check_root(&doc).map_err(fail)?;
        let import = <Fmi2Import as FmiImport>::new(dir, &xml)
            .map_err(|e| fail(FmuProblem::BadModelDescription(one_line(&e.to_string()))))?;
        let md = import.model_description();
        let platforms = list_platforms(import.archive_path());
        let mut bindings: Vec<(String, fmi::fmi2::binding::Fmi2Binding)> = Vec::new();
        for interface in [Interface::CoSimulation, Interface::ModelExchange] {
            let Some(identifier) = model_identifier(md, interface).map_err(fail)? else {
                continue;
            };
            if !bindings.iter().any(|(id, _)| *id == identifier) {
                let binding = open_library(&import, &identifier, &platforms).map_err(fail)?;
                bindings.push((identifier.clone(), binding));
            }
            let binding = bindings
                .iter()
                .find(|(id, _)| *id == identifier)
                .map(|(_, b)| b);
            if let Some(missing) = binding.and_then(|b| missing_function(b, interface)) {
                return Err(fail(FmuProblem::MissingFunction(missing)));
            }
        }
        if md.model_exchange.is_some() {
            check_states(md).map_err(fail)?;
        }
        let extra = XmlExtras::read(&doc);
        let variables = md
            .model_variables
            .variables
            .iter()
            .enumerate()
            .map(|(i, sv)| variable(sv, extra.units.get(i).cloned().flatten()))
            .collect::<Vec<_>>();
        let feedthrough = extra.feedthrough(&variables);
        Ok(Fmu {
            path: path.to_owned(),
            import,
            variables,
            feedthrough,
            platforms,
            _bindings: bindings.into_iter().map(|(_, b)| b).collect(),
        })
    }

    /// The path the FMU was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// File name of the FMU, for messages (control characters escaped, as [`crate::error::shown`]).
    pub fn file_name(&self) -> String {
        crate::error::shown(self.path.file_name().map_or(self.path.as_path(), Path::new))
    }

    /// The parsed model description.
    pub fn model_description(&self) -> &Fmi2ModelDescription {
        self.import.model_description()
    }

    /// All scalar variables in model-description order.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Looks a variable up by name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Whether some output depends directly on some input at the same time instant (from the
    /// `<ModelStructure>`; an output without a `dependencies` attribute depends on all inputs).
    pub fn has_feedthrough(&self) -> bool {
        self.feedthrough
    }

    /// Platform folders under `binaries/`.
    pub fn platforms(&self) -> &[String] {
        &self.platforms
    }

    /// Creates a co-simulation instance with this library's callbacks ([`crate::instance`]).
    /// `name` must not contain NUL (scenario names are checked to be letters, digits and `_`).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<Instance, Error> {
        self.instantiate_as(Interface::CoSimulation, name, logging_on)
    }

    /// Creates an instance of `interface`, as [`Fmu::instantiate`]; an interface the FMU does
    /// not declare is [`FmuProblem::NoInterface`].
    pub fn instantiate_as(
        &self,
        interface: Interface,
        name: &str,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        let fail = || Error::fmu(&self.path, FmuProblem::Instantiate(name.replace('\0', "")));
        let md = self.model_description();
        let identifier = self
            .identifier(interface)
            .ok_or_else(|| Error::fmu(&self.path, FmuProblem::NoInterface(interface)))?;
        // A second handle of the same library: the dynamic loader counts it, nothing is reloaded.
        let binding = self.import.binding(identifier).map_err(|_| fail())?;
        let resources = self.import.canonical_resource_path_string();
        Instance::new(binding, interface, name, &md.guid, &resources, logging_on).map_err(|e| {
            match e {
                InstantiateFailure::Nul | InstantiateFailure::Null => fail(),
            }
        })
    }

    /// The model identifier of `interface`, when the FMU declares it.
    fn identifier(&self, interface: Interface) -> Option<&str> {
        let md = self.model_description();
        match interface {
            Interface::CoSimulation => md.co_simulation.as_ref().map(|cs| &cs.model_identifier),
            Interface::ModelExchange => md.model_exchange.as_ref().map(|me| &me.model_identifier),
        }
        .map(String::as_str)
    }

    /// Whether the model description declares `interface` (its functions are then exported:
    /// the loader checked them).
    pub fn has_interface(&self, interface: Interface) -> bool {
        self.identifier(interface).is_some()
    }

    /// The interface a component uses when its scenario does not say: co-simulation when the
    /// FMU has it, else Model Exchange.
    pub fn default_interface(&self) -> Interface {
        if self.has_interface(Interface::CoSimulation) {
            Interface::CoSimulation
        } else {
            Interface::ModelExchange
        }
    }

    /// Whether `interface` declares `canBeInstantiatedOnlyOncePerProcess`.
    pub fn once_per_process(&self, interface: Interface) -> bool {
        let md = self.model_description();
        match interface {
            Interface::CoSimulation => md
                .co_simulation
                .as_ref()
                .and_then(|cs| cs.can_be_instantiated_only_once_per_process),
            Interface::ModelExchange => md
                .model_exchange
                .as_ref()
                .and_then(|me| me.can_be_instantiated_only_once_per_process),
        }
        .unwrap_or(false)
    }

    /// Number of continuous states (the `<Derivatives>` of the `<ModelStructure>`).
    pub fn number_of_states(&self) -> usize {
        self.model_description().num_states()
    }

    /// `numberOfEventIndicators` (0 when absent).
    pub fn number_of_event_indicators(&self) -> usize {
        self.model_description().num_event_indicators()
    }

    /// Whether Model Exchange declares `completedIntegratorStepNotNeeded`.
    pub fn completed_integrator_step_not_needed(&self) -> bool {
        self.model_description()
            .model_exchange
            .as_ref()
            .and_then(|me| me.completed_integrator_step_not_needed)
            .unwrap_or(false)
    }

    /// The model name from the model description.
    pub fn model_name(&self) -> &str {
        self.model_description().model_name()
    }
}

/// Extracts the archive, or copies the unpacked folder, at `path` into a new temporary folder.
fn unpack(path: &Path) -> Result<tempfile::TempDir, FmuProblem> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => FmuProblem::NotFound,
        _ => FmuProblem::Io(e.to_string()),
    })?;
    // Opening a FIFO blocks until someone writes to it, and a device is no archive.
    if !meta.is_file() && !meta.is_dir() {
        return Err(FmuProblem::Io("not a regular file or folder".into()));
    }
    let dir = tempfile::Builder::new()
        .prefix("fmi-cosim-fmu")
        .tempdir()
        .map_err(|e| FmuProblem::Io(format!("cannot create a temporary folder: {e}")))?;
    // Only a folder with a model description at its top is copied: `fmu = "/"` must not
    // copy the file system (into itself: the temporary folder is inside it).
    if meta.is_dir() && !path.join("modelDescription.xml").is_file() {
        return Err(FmuProblem::NoModelDescription);
    }
    if meta.is_dir() {
        crate::archive::copy_folder(path, dir.path())?;
    } else {
        crate::archive::extract(path, dir.path())?;
    }
    Ok(dir)
}

/// The text of `modelDescription.xml` at the top of `dir`.
fn read_model_description(dir: &Path) -> Result<String, FmuProblem> {
    let xml_path = dir.join("modelDescription.xml");
    match std::fs::read(&xml_path) {
        Ok(bytes) => String::from_utf8(bytes)
            .map_err(|_| FmuProblem::BadModelDescription("not valid UTF-8".into())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(FmuProblem::NoModelDescription),
        Err(e) => Err(FmuProblem::Io(e.to_string())),
    }
}

/// Checks that `doc` is an FMI 2.0 model description with a co-simulation or Model Exchange
/// interface.
fn check_root(doc: &roxmltree::Document) -> Result<(), FmuProblem> {
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(FmuProblem::BadModelDescription(format!(
            "root element is <{}>, not <fmiModelDescription>",
            root.tag_name().name()
        )));
    }
    let version = root.attribute("fmiVersion").unwrap_or("");
    if version != "2.0" && !version.starts_with("2.0.") {
        return Err(FmuProblem::NotFmi2(version.to_owned()));
    }
    if !root
        .children()
        .any(|n| n.has_tag_name("CoSimulation") || n.has_tag_name("ModelExchange"))
    {
        return Err(FmuProblem::NoCoSimulation);
    }
    Ok(())
}

/// The model identifier of `interface` in `md`, when declared; it must be a C name.
fn model_identifier(
    md: &Fmi2ModelDescription,
    interface: Interface,
) -> Result<Option<String>, FmuProblem> {
    let identifier = match interface {
        Interface::CoSimulation => md.co_simulation.as_ref().map(|cs| &cs.model_identifier),
        Interface::ModelExchange => md.model_exchange.as_ref().map(|me| &me.model_identifier),
    };
    let Some(identifier) = identifier.cloned() else {
        return Ok(None);
    };
    // FMI 2.0 makes the identifier a C name; anything else could point outside binaries/.
    let c_name = identifier
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !c_name {
        return Err(FmuProblem::BadModelDescription(format!(
            "modelIdentifier \"{identifier}\" is not a C identifier"
        )));
    }
    Ok(Some(identifier))
}

/// Checks the continuous states of a Model Exchange FMU: each `<Derivatives>` unknown is a Real
/// variable whose `derivative` attribute names a Real state (FMI 2.0, section 2.2.8).
fn check_states(md: &Fmi2ModelDescription) -> Result<(), FmuProblem> {
    let variables = &md.model_variables.variables;
    let real = |index: u32| {
        index
            .checked_sub(1)
            .and_then(|i| variables.get(i as usize))
            .and_then(|sv| match &sv.elem {
                ScalarVariableElement::Real(r) => Some(r),
                _ => None,
            })
    };
    for unknown in &md.model_structure.derivatives.unknowns {
        let bad = |what: &str| {
            FmuProblem::BadModelDescription(format!(
                "ModelStructure/Derivatives: Unknown index {} {what}",
                unknown.index
            ))
        };
        let derivative = real(unknown.index).ok_or_else(|| bad("is not a Real variable"))?;
        let state = derivative
            .derivative
            .ok_or_else(|| bad("has no derivative attribute"))?;
        real(state).ok_or_else(|| bad("is the derivative of no Real variable"))?;
    }
    Ok(())
}

/// Opens the library of `identifier` for this platform once its ELF headers are checked.
fn open_library(
    import: &Fmi2Import,
    identifier: &str,
    platforms: &[String],
) -> Result<fmi::fmi2::binding::Fmi2Binding, FmuProblem> {
    let platform = platform_folder().unwrap_or("unknown");
    let file = format!("{identifier}{}", std::env::consts::DLL_SUFFIX);
    let lib = import
        .archive_path()
        .join("binaries")
        .join(platform)
        .join(&file);
    if !lib.is_file() {
        let available = if platforms.is_empty() {
            "no binaries".to_owned()
        } else {
            platforms
                .iter()
                .map(|p| format!("binaries/{p}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        return Err(FmuProblem::NoBinary {
            platform: platform.to_owned(),
            file,
            available,
        });
    }
    let bytes = std::fs::read(&lib).map_err(|e| FmuProblem::Io(e.to_string()))?;
    if let Some(reason) = elf_problem(&bytes) {
        return Err(FmuProblem::Load {
            platform: platform.to_owned(),
            file,
            reason,
        });
    }
    import.binding(identifier).map_err(|e| {
        let reason = one_line(&e.to_string());
        // The loader's message repeats the temporary path; the error names the FMU already.
        let reason = reason.replace(&format!("{}: ", lib.display()), "");
        FmuProblem::Load {
            platform: platform.to_owned(),
            file: file.clone(),
            reason,
        }
    })
}

/// Reads what the `fmi` crate's schema does not keep: units and output dependencies.
struct XmlExtras {
    /// Unit per variable index (0-based, model-description order).
    units: Vec<Option<String>>,
    /// Dependencies of each output unknown: variable indices (0-based), or `None` when the
    /// attribute is absent (depends on everything).
    output_deps: Vec<Option<Vec<usize>>>,
}

impl XmlExtras {
    fn read(doc: &roxmltree::Document) -> Self {
        let root = doc.root_element();
        let mut type_units = HashMap::new();
        if let Some(types) = child(root, "TypeDefinitions") {
            for simple in types.children().filter(|n| n.has_tag_name("SimpleType")) {
                if let (Some(name), Some(unit)) = (
                    simple.attribute("name"),
                    child(simple, "Real").and_then(|r| r.attribute("unit")),
                ) {
                    type_units.insert(name.to_owned(), unit.to_owned());
                }
            }
        }
        let units = child(root, "ModelVariables")
            .map(|vars| {
                vars.children()
                    .filter(|n| n.has_tag_name("ScalarVariable"))
                    .map(|sv| {
                        let real = child(sv, "Real")?;
                        real.attribute("unit").map(str::to_owned).or_else(|| {
                            real.attribute("declaredType")
                                .and_then(|t| type_units.get(t).cloned())
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        let output_deps = child(root, "ModelStructure")
            .and_then(|ms| child(ms, "Outputs"))
            .map(|outs| {
                outs.children()
                    .filter(|n| n.has_tag_name("Unknown"))
                    .map(|u| {
                        u.attribute("dependencies").map(|deps| {
                            deps.split_whitespace()
                                .filter_map(|d| d.parse::<usize>().ok())
                                .filter_map(|d| d.checked_sub(1))
                                .collect()
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        Self { units, output_deps }
    }

    fn feedthrough(&self, variables: &[Variable]) -> bool {
        let has_inputs = variables.iter().any(|v| v.causality == Causality::Input);
        has_inputs
            && self.output_deps.iter().any(|deps| match deps {
                None => true,
                Some(list) => list.iter().any(|&i| {
                    variables
                        .get(i)
                        .is_some_and(|v| v.causality == Causality::Input)
                }),
            })
    }
}

fn variable(sv: &ScalarVariable, unit: Option<String>) -> Variable {
    let (kind, start) = match &sv.elem {
        ScalarVariableElement::Real(r) => (VarType::Real, r.start.map(|s| s.to_string())),
        ScalarVariableElement::Integer(i) => (VarType::Integer, i.start.map(|s| s.to_string())),
        ScalarVariableElement::Boolean(b) => (VarType::Boolean, b.start.map(|s| s.to_string())),
        ScalarVariableElement::String => (VarType::String, None),
        ScalarVariableElement::Enumeration => (VarType::Enumeration, None),
    };
    Variable {
        name: sv.name.clone(),
        vr: sv.value_reference,
        kind,
        causality: sv.causality.clone(),
        variability: sv.variability.unwrap_or_default(),
        start,
        unit,
        description: sv.description.clone(),
    }
}

/// The first child element of `node` named `tag`.
fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(tag))
}

fn list_platforms(root: &Path) -> Vec<String> {
    let mut platforms: Vec<String> = std::fs::read_dir(root.join("binaries"))
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    platforms.sort();
    platforms
}

/// Expected `e_machine` of a library for this machine, if the loader knows it.
const ELF_MACHINE: Option<u64> = match std::env::consts::ARCH.as_bytes() {
    b"x86_64" => Some(62),
    b"aarch64" => Some(183),
    _ => None,
};

/// What is wrong with the headers of the library `bytes`, checked before `dlopen` runs any of
/// its code: on Linux it must be a 64-bit little-endian ELF shared object (`ET_DYN`) for this
/// machine whose program headers and loadable segments lie inside the file. The dynamic loader
/// maps a segment past the end and dies of SIGBUS when it touches the missing pages. Other
/// systems leave the file to their loader.
fn elf_problem(bytes: &[u8]) -> Option<String> {
    if !cfg!(target_os = "linux") {
        return None;
    }
    let word = |at: u64, len: u64| -> Option<u64> {
        let start = usize::try_from(at).ok()?;
        let field = bytes.get(start..start.checked_add(usize::try_from(len).ok()?)?)?;
        Some(field.iter().rev().fold(0, |v, &b| (v << 8) | u64::from(b)))
    };
    if !bytes.starts_with(b"\x7fELF") {
        return Some("not an ELF file".into());
    }
    if !bytes.starts_with(b"\x7fELF\x02\x01\x01") {
        return Some("not a 64-bit little-endian ELF file".into());
    }
    let (Some(kind), Some(machine)) = (word(0x10, 2), word(0x12, 2)) else {
        return Some("truncated ELF header".into());
    };
    if kind != 3 {
        return Some(format!("ELF type {kind}, not a shared object (3)"));
    }
    if ELF_MACHINE.is_some_and(|m| m != machine) {
        return Some(format!("ELF machine {machine}, not this machine's"));
    }
    let (Some(phoff), Some(phentsize), Some(phnum)) = (word(0x20, 8), word(0x36, 2), word(0x38, 2))
    else {
        return Some("truncated ELF header".into());
    };
    let truncated = (0..phnum).any(|i| {
        let at = phoff.saturating_add(i * phentsize);
        // p_type, p_offset and p_filesz of program header i; PT_LOAD is 1.
        match (
            word(at, 4),
            word(at.saturating_add(8), 8),
            word(at.saturating_add(0x20), 8),
        ) {
            (Some(1), Some(offset), Some(size)) => offset.saturating_add(size) > bytes.len() as u64,
            (Some(_), Some(_), Some(_)) => false,
            _ => true,
        }
    });
    truncated.then(|| "truncated ELF file: a loadable segment ends past the end of the file".into())
}

/// The first fmi2 function of `interface` the runtime may call that the binary does not export.
fn missing_function(
    b: &fmi::fmi2::binding::Fmi2Binding,
    interface: Interface,
) -> Option<&'static str> {
    let common = [
        ("fmi2GetTypesPlatform", b.fmi2GetTypesPlatform.is_err()),
        ("fmi2GetVersion", b.fmi2GetVersion.is_err()),
        ("fmi2SetDebugLogging", b.fmi2SetDebugLogging.is_err()),
        ("fmi2Instantiate", b.fmi2Instantiate.is_err()),
        ("fmi2FreeInstance", b.fmi2FreeInstance.is_err()),
        ("fmi2SetupExperiment", b.fmi2SetupExperiment.is_err()),
        (
            "fmi2EnterInitializationMode",
            b.fmi2EnterInitializationMode.is_err(),
        ),
        (
            "fmi2ExitInitializationMode",
            b.fmi2ExitInitializationMode.is_err(),
        ),
        ("fmi2Terminate", b.fmi2Terminate.is_err()),
        ("fmi2Reset", b.fmi2Reset.is_err()),
        ("fmi2GetReal", b.fmi2GetReal.is_err()),
        ("fmi2GetInteger", b.fmi2GetInteger.is_err()),
        ("fmi2GetBoolean", b.fmi2GetBoolean.is_err()),
        ("fmi2GetString", b.fmi2GetString.is_err()),
        ("fmi2SetReal", b.fmi2SetReal.is_err()),
        ("fmi2SetInteger", b.fmi2SetInteger.is_err()),
        ("fmi2SetBoolean", b.fmi2SetBoolean.is_err()),
        ("fmi2SetString", b.fmi2SetString.is_err()),
        ("fmi2FreeFMUstate", b.fmi2FreeFMUstate.is_err()),
    ];
    let co_simulation = [
        ("fmi2DoStep", b.fmi2DoStep.is_err()),
        ("fmi2GetStatus", b.fmi2GetStatus.is_err()),
    ];
    let model_exchange = [
        ("fmi2EnterEventMode", b.fmi2EnterEventMode.is_err()),
        ("fmi2NewDiscreteStates", b.fmi2NewDiscreteStates.is_err()),
        (
            "fmi2EnterContinuousTimeMode",
            b.fmi2EnterContinuousTimeMode.is_err(),
        ),
        (
            "fmi2CompletedIntegratorStep",
            b.fmi2CompletedIntegratorStep.is_err(),
        ),
        ("fmi2SetTime", b.fmi2SetTime.is_err()),
        (
            "fmi2SetContinuousStates",
            b.fmi2SetContinuousStates.is_err(),
        ),
        ("fmi2GetDerivatives", b.fmi2GetDerivatives.is_err()),
        ("fmi2GetEventIndicators", b.fmi2GetEventIndicators.is_err()),
        (
            "fmi2GetContinuousStates",
            b.fmi2GetContinuousStates.is_err(),
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            b.fmi2GetNominalsOfContinuousStates.is_err(),
        ),
    ];
    let specific: &[(&'static str, bool)] = match interface {
        Interface::CoSimulation => &co_simulation,
        Interface::ModelExchange => &model_exchange,
    };
    common
        .iter()
        .chain(specific)
        .find_map(|&(name, missing)| missing.then_some(name))
}

/// Collapses a multi-line message into one line; control characters a file put in it (a NUL
/// quoted by a parser) are written as escapes.
pub fn one_line(text: &str) -> String {
    let mut line = String::with_capacity(text.len());
    for (i, word) in text.split_whitespace().enumerate() {
        if i > 0 {
            line.push(' ');
        }
        for c in word.chars() {
            if c.is_control() {
                line.extend(c.escape_default());
            } else {
                line.push(c);
            }
        }
    }
    line
}
