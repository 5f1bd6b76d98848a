//! Loads any FMI 2.0 or FMI 3.0 co-simulation FMU, archive or unpacked folder, through the `fmi`
//! crate (FMI 2.0: its importer; FMI 3.0: its binding, the model description read by
//! [`crate::loader3`]); the version comes from the model description's `fmiVersion`.
//!
//! Each [`Fmu`] is extracted to its own temporary folder, every entry checked first
//! ([`crate::archive`]: names, file types, sizes; of the binaries, only the host platform's are
//! written), and its library is opened once with
//! `dlopen(RTLD_LAZY | RTLD_LOCAL)` (libloading's default, never `RTLD_GLOBAL`), so the
//! `fmi2*`/`fmi3*` symbols of different FMUs never shadow each other. No library is opened before the
//! whole archive is extracted and the library's ELF headers are checked (on Linux), so none of
//! its constructors runs for a file that is refused. Instances created from the same [`Fmu`]
//! share that handle (the loader counts references to the same file), and every problem found
//! while loading is an [`Error::Fmu`] that names the file. The `fmi` crate's binding does the
//! `dlopen`; instances are made by [`crate::instance`] (FMI 2.0) and [`crate::instance3`]
//! (FMI 3.0), both [`Component`](crate::component::Component)s, held as a [`Unit`]; this
//! module needs no `unsafe`. FMI 3.0 binaries live under `binaries/<platform tuple>/`
//! (`x86_64-linux`), FMI 2.0 ones under `binaries/linux64/`.

use std::collections::HashMap;
use std::io::Read;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{
    Causality, Fmi2ModelDescription, ScalarVariable, ScalarVariableElement, Variability,
};
use fmi::traits::FmiImport;

use crate::component::Unit;
use crate::error::{Error, FmuProblem};
use crate::instance::{Instance, InstantiateFailure, Interface};
use crate::instance3::Instance3;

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
    /// Enumeration (an `fmi2Integer` on the wire; FMI 3.0 enumerations are [`VarType::Other`]).
    Enumeration,
    /// An FMI 3.0 type that connections, parameters and recording do not carry (`Float32`,
    /// `Int64`, `Binary`, `Clock`, ...): its element name.
    Other(&'static str),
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
            VarType::Other(name) => name,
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

/// The FMI version of an FMU, from its model description's `fmiVersion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

impl std::fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        })
    }
}

/// The parsed model description of an FMU, of either version.
#[derive(Debug, Clone, Copy)]
pub enum ModelDescription<'a> {
    /// An FMI 2.0 model description.
    Fmi2(&'a Fmi2ModelDescription),
    /// An FMI 3.0 model description.
    Fmi3(&'a crate::loader3::Fmi3Description),
}

/// The importer of an FMU and its library, held open for the lifetime of the FMU: one handle
/// per FMU.
// One per loaded FMU, so the size of the larger variant costs nothing.
#[allow(clippy::large_enum_variant)]
enum Import {
    Fmi2 {
        import: Box<Fmi2Import>,
        _library: Box<fmi::fmi2::binding::Fmi2Binding>,
        /// The Model Exchange library when its identifier differs from co-simulation's.
        _me_library: Option<Box<fmi::fmi2::binding::Fmi2Binding>>,
    },
    /// FMI 3.0 without the `fmi` crate's importer, whose schema refuses valid model
    /// descriptions (a `unit` on a `<Float64>`): the folder, the model description as
    /// [`crate::loader3`] reads it and the library's path.
    Fmi3 {
        dir: tempfile::TempDir,
        md: Box<crate::loader3::Fmi3Description>,
        library: PathBuf,
        _library: Box<fmi::fmi3::binding::Fmi3Binding>,
        /// The Model Exchange library, when the FMU declares that interface.
        me_library: Option<PathBuf>,
        /// Its handle when its identifier differs from co-simulation's.
        _me_library: Option<Box<fmi::fmi3::binding::Fmi3Binding>>,
    },
}

/// A unit of `<UnitDefinitions>`: its base-unit exponents (kg, m, s, A, K, mol, cd, rad),
/// factor and offset, as both FMI versions write them.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitDefinition {
    /// The unit's name.
    pub name: String,
    /// Exponents of the SI base units and rad, in the order of [`UnitDefinition::BASE_UNITS`].
    pub exponents: [i32; 8],
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

impl UnitDefinition {
    /// The attribute names of `<BaseUnit>`, in the order of [`UnitDefinition::exponents`].
    pub const BASE_UNITS: [&'static str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
}

/// A loaded FMU: its extracted files, parsed model description and opened library.
pub struct Fmu {
    path: PathBuf,
    import: Import,
    identifier: String,
    /// The Model Exchange model identifier, when the FMU declares that interface.
    me_identifier: Option<String>,
    variables: Vec<Variable>,
    units: Vec<UnitDefinition>,
    dependencies: Dependencies,
    platforms: Vec<String>,
}

/// What each output depends on among the inputs, from `<ModelStructure>`: per output value
/// reference, the input value references it lists, or `None` when it has no `dependencies`
/// attribute (it depends on every input).
#[derive(Debug, Clone, Default)]
pub(crate) struct Dependencies(Vec<(u32, Option<Vec<u32>>)>);

impl Dependencies {
    /// From (output value reference, listed value references) pairs: only the inputs are kept.
    pub(crate) fn new(
        variables: &[Variable],
        outputs: impl IntoIterator<Item = (u32, Option<Vec<u32>>)>,
    ) -> Self {
        let input = |vr: &u32| {
            variables
                .iter()
                .any(|v| v.vr == *vr && v.causality == Causality::Input)
        };
        Dependencies(
            outputs
                .into_iter()
                .map(|(out, deps)| (out, deps.map(|d| d.into_iter().filter(input).collect())))
                .collect(),
        )
    }
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// FMI 3.0 platform folder name (the platform tuple) for the machine this runs on.
pub fn platform_folder3() -> Option<&'static str> {
    fmi::fmi3::platform_folder(std::env::consts::OS, std::env::consts::ARCH).ok()
}

/// FMI 2.0 platform folder name for the machine this runs on.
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
        let version = check_root(&doc).map_err(fail)?;
        let bad_xml =
            |e: fmi::Error| fail(FmuProblem::BadModelDescription(one_line(&e.to_string())));
        let me_identifier;
        let (import, identifier, variables, dependencies, platforms) = match version {
            FmiVersion::Fmi2 => {
                let import = <Fmi2Import as FmiImport>::new(dir, &xml).map_err(bad_xml)?;
                let md = import.model_description();
                let cs_identifier = md
                    .co_simulation
                    .as_ref()
                    .map(|cs| c_identifier(Some(cs.model_identifier.clone())))
                    .transpose()
                    .map_err(fail)?;
                me_identifier = md
                    .model_exchange
                    .as_ref()
                    .map(|me| c_identifier(Some(me.model_identifier.clone())))
                    .transpose()
                    .map_err(fail)?;
                // check_root made sure there is one of the two.
                let identifier =
                    c_identifier(cs_identifier.clone().or(me_identifier.clone())).map_err(fail)?;
                let platforms = list_platforms(import.archive_path());
                let platform = platform_folder().unwrap_or("unknown");
                let (binding, _) = open_library(
                    import.archive_path(),
                    &identifier,
                    platform,
                    &platforms,
                    |_| import.binding(&identifier).map_err(|e| e.to_string()),
                )
                .map_err(fail)?;
                let me_binding = match &me_identifier {
                    Some(me) if *me != identifier => {
                        let (me_binding, _) =
                            open_library(import.archive_path(), me, platform, &platforms, |_| {
                                import.binding(me).map_err(|e| e.to_string())
                            })
                            .map_err(fail)?;
                        Some(Box::new(me_binding))
                    }
                    _ => None,
                };
                if cs_identifier.is_some()
                    && let Some(missing) = missing_function(&binding, Interface::CoSimulation)
                {
                    return Err(fail(FmuProblem::MissingFunction(missing)));
                }
                if me_identifier.is_some() {
                    let me = me_binding.as_deref().unwrap_or(&binding);
                    if let Some(missing) = missing_function(me, Interface::ModelExchange) {
                        return Err(fail(FmuProblem::MissingFunction(missing)));
                    }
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
                let dependencies = extra.dependencies(&variables);
                (
                    Import::Fmi2 {
                        import: Box::new(import),
                        _library: Box::new(binding),
                        _me_library: me_binding,
                    },
                    identifier,
                    variables,
                    dependencies,
                    platforms,
                )
            }
            FmiVersion::Fmi3 => {
                let md = crate::loader3::Fmi3Description::read(&doc).map_err(fail)?;
                let identifier = c_identifier(
                    md.co_simulation_attribute("modelIdentifier")
                        .map(str::to_owned),
                )
                .map_err(fail)?;
                let variables = crate::loader3::variables(&doc).map_err(fail)?;
                let dependencies = crate::loader3::dependencies(&doc, &variables);
                let platforms = list_platforms(dir.path());
                let platform = platform_folder3().unwrap_or("unknown");
                let (binding, library) = open_library(
                    dir.path(),
                    &identifier,
                    platform,
                    &platforms,
                    crate::instance3::open,
                )
                .map_err(fail)?;
                if let Some(missing) = crate::loader3::missing_function(&binding) {
                    return Err(fail(FmuProblem::MissingFunction(missing)));
                }
                me_identifier = md
                    .model_exchange
                    .as_ref()
                    .map(|_| {
                        c_identifier(
                            md.model_exchange_attribute("modelIdentifier")
                                .map(str::to_owned),
                        )
                    })
                    .transpose()
                    .map_err(fail)?;
                let (me_library, me_binding) = match &me_identifier {
                    Some(me) if *me != identifier => {
                        let (me_binding, me_library) = open_library(
                            dir.path(),
                            me,
                            platform,
                            &platforms,
                            crate::instance3::open,
                        )
                        .map_err(fail)?;
                        (Some(me_library), Some(Box::new(me_binding)))
                    }
                    Some(_) => (Some(library.clone()), None),
                    None => (None, None),
                };
                if me_identifier.is_some()
                    && let Some(missing) = crate::loader3::missing_me_function(
                        me_binding.as_deref().unwrap_or(&binding),
                    )
                {
                    return Err(fail(FmuProblem::MissingFunction(missing)));
                }
                (
                    Import::Fmi3 {
                        dir,
                        md: Box::new(md),
                        library,
                        _library: Box::new(binding),
                        me_library,
                        _me_library: me_binding,
                    },
                    identifier,
                    variables,
                    dependencies,
                    platforms,
                )
            }
        };
        Ok(Fmu {
            path: path.to_owned(),
            import,
            identifier,
            me_identifier,
            variables,
            units: unit_definitions(&doc),
            dependencies,
            platforms,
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
    pub fn model_description(&self) -> ModelDescription<'_> {
        match &self.import {
            Import::Fmi2 { import: i, .. } => ModelDescription::Fmi2(i.model_description()),
            Import::Fmi3 { md, .. } => ModelDescription::Fmi3(md),
        }
    }

    /// The FMI version of the model description.
    pub fn fmi_version(&self) -> FmiVersion {
        match &self.import {
            Import::Fmi2 { .. } => FmiVersion::Fmi2,
            Import::Fmi3 { .. } => FmiVersion::Fmi3,
        }
    }

    /// The co-simulation library of this platform and the `fmuResourceLocation` an FMI 2.0
    /// instance of it is given; `None` for FMI 3.0.
    pub fn fmi2_library(&self) -> Option<(PathBuf, String)> {
        match &self.import {
            Import::Fmi2 { import, .. } => Some((
                import
                    .archive_path()
                    .join(import.shared_lib_path(&self.identifier).ok()?),
                import.canonical_resource_path_string(),
            )),
            Import::Fmi3 { .. } => None,
        }
    }

    /// The co-simulation model identifier (the library's name).
    pub fn model_identifier(&self) -> &str {
        &self.identifier
    }

    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0) the library checks at instantiation.
    pub fn instantiation_token(&self) -> &str {
        match self.model_description() {
            ModelDescription::Fmi2(md) => &md.guid,
            ModelDescription::Fmi3(md) => &md.instantiation_token,
        }
    }

    /// `canBeInstantiatedOnlyOncePerProcess` of the co-simulation interface.
    pub fn once_per_process(&self) -> bool {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md
                .co_simulation
                .as_ref()
                .and_then(|cs| cs.can_be_instantiated_only_once_per_process),
            ModelDescription::Fmi3(md) => {
                md.co_simulation_flag("canBeInstantiatedOnlyOncePerProcess")
            }
        }
        .unwrap_or(false)
    }

    /// Whether the model description declares `interface` (its functions are then exported:
    /// the loader checked them).
    pub fn has_interface(&self, interface: Interface) -> bool {
        match (interface, self.model_description()) {
            (Interface::CoSimulation, ModelDescription::Fmi2(md)) => md.co_simulation.is_some(),
            // check_root made sure an FMI 3.0 FMU has <CoSimulation>.
            (Interface::CoSimulation, ModelDescription::Fmi3(_)) => true,
            (Interface::ModelExchange, _) => self.me_identifier.is_some(),
        }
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

    /// `canBeInstantiatedOnlyOncePerProcess` of the Model Exchange interface.
    pub fn once_per_process_me(&self) -> bool {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md
                .model_exchange
                .as_ref()
                .and_then(|me| me.can_be_instantiated_only_once_per_process)
                .unwrap_or(false),
            ModelDescription::Fmi3(md) => md
                .model_exchange_flag("canBeInstantiatedOnlyOncePerProcess")
                .unwrap_or(false),
        }
    }

    /// Number of continuous states (the `<Derivatives>`, FMI 3.0 `<ContinuousStateDerivative>`s
    /// of the `<ModelStructure>`).
    pub fn number_of_states(&self) -> usize {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md.num_states(),
            ModelDescription::Fmi3(md) => md.states,
        }
    }

    /// `numberOfEventIndicators` (0 when absent; FMI 3.0: the `<EventIndicator>`s of the
    /// `<ModelStructure>`).
    pub fn number_of_event_indicators(&self) -> usize {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md.num_event_indicators(),
            ModelDescription::Fmi3(md) => md.event_indicators,
        }
    }

    /// Whether Model Exchange lets the importer leave out `CompletedIntegratorStep`: FMI 2.0's
    /// `completedIntegratorStepNotNeeded`, FMI 3.0's `needsCompletedIntegratorStep` false (its
    /// default).
    pub fn completed_integrator_step_not_needed(&self) -> bool {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md
                .model_exchange
                .as_ref()
                .and_then(|me| me.completed_integrator_step_not_needed)
                .unwrap_or(false),
            ModelDescription::Fmi3(md) => !md
                .model_exchange_flag("needsCompletedIntegratorStep")
                .unwrap_or(false),
        }
    }

    /// The FMI 2.0 `DefaultExperiment` tolerance, if given.
    pub fn default_tolerance(&self) -> Option<f64> {
        match self.model_description() {
            ModelDescription::Fmi2(md) => md.default_experiment.as_ref()?.tolerance,
            ModelDescription::Fmi3(md) => md.default_experiment?[3],
        }
    }

    /// Creates an FMI 2.0 Model Exchange instance with this library's callbacks, for
    /// [`crate::me::MeComponent`]; an FMU without that interface is [`FmuProblem::NoInterface`].
    pub fn instantiate_me(&self, name: &str, logging_on: bool) -> Result<Instance, Error> {
        let no = || {
            Error::fmu(
                &self.path,
                FmuProblem::NoInterface(Interface::ModelExchange),
            )
        };
        let (Import::Fmi2 { import, .. }, Some(identifier)) = (&self.import, &self.me_identifier)
        else {
            return Err(no());
        };
        let fail = || self.instantiate_failure("fmi2Instantiate", name);
        let binding = import.binding(identifier).map_err(|_| fail())?;
        let resources = import.canonical_resource_path_string();
        Instance::new(
            binding,
            Interface::ModelExchange,
            name,
            self.instantiation_token(),
            &resources,
            logging_on,
        )
        .map_err(|e| match e {
            InstantiateFailure::Nul | InstantiateFailure::Null => fail(),
        })
    }

    /// Creates an FMI 3.0 Model Exchange instance (`fmi3InstantiateModelExchange`) with this
    /// library's log callback, for [`crate::me::MeComponent`]; an FMU without that interface is
    /// [`FmuProblem::NoInterface`].
    pub fn instantiate_me3(&self, name: &str, logging_on: bool) -> Result<Instance3, Error> {
        let Import::Fmi3 {
            dir,
            me_library: Some(library),
            ..
        } = &self.import
        else {
            return Err(Error::fmu(
                &self.path,
                FmuProblem::NoInterface(Interface::ModelExchange),
            ));
        };
        let fail = || self.instantiate_failure("fmi3InstantiateModelExchange", name);
        let binding = crate::instance3::open(library).map_err(|_| fail())?;
        let resources = resource_path3(dir.path()).map_err(|_| fail())?;
        Instance3::new(
            binding,
            name,
            self.instantiation_token(),
            &resources,
            logging_on,
            None,
        )
        .map_err(|e| match e {
            InstantiateFailure::Nul | InstantiateFailure::Null => fail(),
        })
    }

    /// The error of a failed call `call` making instance `name` (the instantiate function, or a
    /// query right after it), with the last message the FMU logged for it.
    pub(crate) fn instantiate_failure(&self, call: &'static str, name: &str) -> Error {
        let message = crate::logging::take_last_message(name)
            .map(|m| format!(": {}", one_line(&m)))
            .unwrap_or_default();
        Error::fmu(
            &self.path,
            FmuProblem::Instantiate {
                call,
                instance: name.replace('\0', ""),
                message,
            },
        )
    }

    /// `hasEventMode` of an FMI 3.0 co-simulation interface (FMI 2.0 has no Event Mode).
    pub fn has_event_mode(&self) -> bool {
        match self.model_description() {
            ModelDescription::Fmi2(_) => false,
            ModelDescription::Fmi3(md) => md.co_simulation_flag("hasEventMode").unwrap_or(false),
        }
    }

    /// The unit `name` of `<UnitDefinitions>`, if the FMU defines it.
    pub fn unit_definition(&self, name: &str) -> Option<&UnitDefinition> {
        self.units.iter().find(|u| u.name == name)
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
        let has_inputs = self
            .variables
            .iter()
            .any(|v| v.causality == Causality::Input);
        has_inputs
            && self.dependencies.0.iter().any(|(_, deps)| match deps {
                None => true,
                Some(list) => !list.is_empty(),
            })
    }

    /// Whether some output depends directly on the input `input` ([`Fmu::depends_on`]).
    pub fn feeds_through(&self, input: u32) -> bool {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .any(|v| self.depends_on(v.vr, input))
    }

    /// Whether the output `output` depends directly on the input `input` at the same time
    /// instant, by `<ModelStructure>`: an output without a `dependencies` attribute, or one the
    /// structure does not list, depends on every input.
    pub fn depends_on(&self, output: u32, input: u32) -> bool {
        match self.dependencies.0.iter().find(|(vr, _)| *vr == output) {
            Some((_, Some(list))) => list.contains(&input),
            _ => true,
        }
    }

    /// Platform folders under `binaries/`.
    pub fn platforms(&self) -> &[String] {
        &self.platforms
    }

    /// Creates a co-simulation instance with this library's callbacks ([`crate::instance`],
    /// [`crate::instance3`]). `name` must not contain NUL (scenario names are checked to be
    /// letters, digits and `_`). `event_mode`: an FMI 3.0 instance is made with
    /// `eventModeUsed`, to be read after its inputs were set at a communication point (in
    /// Event Mode, see [`crate::instance3`]), which its FMU must allow with `hasEventMode`;
    /// FMI 2.0 needs no mode for that.
    pub fn instantiate(
        &self,
        name: &str,
        logging_on: bool,
        event_mode: bool,
    ) -> Result<Unit, Error> {
        if !self.has_interface(Interface::CoSimulation) {
            return Err(Error::fmu(
                &self.path,
                FmuProblem::NoInterface(Interface::CoSimulation),
            ));
        }
        let fail = || {
            let call = match self.fmi_version() {
                FmiVersion::Fmi2 => "fmi2Instantiate",
                FmiVersion::Fmi3 => "fmi3InstantiateCoSimulation",
            };
            self.instantiate_failure(call, name)
        };
        let token = self.instantiation_token();
        match &self.import {
            Import::Fmi2 { import, .. } => {
                // A second handle of the same library: the dynamic loader counts it, nothing
                // is reloaded.
                let binding = import.binding(&self.identifier).map_err(|_| fail())?;
                let resources = import.canonical_resource_path_string();
                Instance::new(
                    binding,
                    Interface::CoSimulation,
                    name,
                    token,
                    &resources,
                    logging_on,
                )
                .map(Unit::Fmi2)
                .map_err(|e| match e {
                    InstantiateFailure::Nul | InstantiateFailure::Null => fail(),
                })
            }
            Import::Fmi3 { dir, library, .. } => {
                if event_mode && !self.has_event_mode() {
                    return Err(Error::fmu(
                        &self.path,
                        FmuProblem::FeedthroughWithoutEventMode,
                    ));
                }
                let binding = crate::instance3::open(library).map_err(|_| fail())?;
                let resources = resource_path3(dir.path()).map_err(|_| fail())?;
                Instance3::new(
                    binding,
                    name,
                    token,
                    &resources,
                    logging_on,
                    Some(event_mode),
                )
                .map(Unit::Fmi3)
                .map_err(|e| match e {
                    InstantiateFailure::Nul | InstantiateFailure::Null => fail(),
                })
            }
        }
    }

    /// The model name from the model description.
    pub fn model_name(&self) -> &str {
        match self.model_description() {
            ModelDescription::Fmi2(md) => &md.model_name,
            ModelDescription::Fmi3(md) => &md.model_name,
        }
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
        // Only the host's binaries are written: the others are checked, never inflated.
        let host: Vec<&str> = [platform_folder(), platform_folder3()]
            .into_iter()
            .flatten()
            .collect();
        crate::archive::extract_platforms(path, dir.path(), &host)?;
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

/// The FMI 3.0 `resourcePath` of the FMU unpacked in `dir`: the absolute path of `resources/`
/// with a trailing separator.
fn resource_path3(dir: &Path) -> std::io::Result<String> {
    let mut resources = std::path::absolute(dir.join("resources"))?
        .to_string_lossy()
        .into_owned();
    resources.push(std::path::MAIN_SEPARATOR);
    Ok(resources)
}

/// Checks that `doc` is an FMI 2.0 or 3.0 model description with a co-simulation interface,
/// and says which.
fn check_root(doc: &roxmltree::Document) -> Result<FmiVersion, FmuProblem> {
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(FmuProblem::BadModelDescription(format!(
            "root element is <{}>, not <fmiModelDescription>",
            root.tag_name().name()
        )));
    }
    let version = root.attribute("fmiVersion").unwrap_or("");
    let is = |major: &str| version == major || version.starts_with(&format!("{major}."));
    let version = if is("2.0") {
        FmiVersion::Fmi2
    } else if is("3") {
        FmiVersion::Fmi3
    } else {
        return Err(FmuProblem::UnsupportedVersion(version.to_owned()));
    };
    // FMI 2.0 Model Exchange is imported (crate::me) alone; FMI 3.0 Model Exchange beside
    // co-simulation (crate::loader3 reads the model identifier from <CoSimulation>).
    let interface = |n: roxmltree::Node| {
        n.has_tag_name("CoSimulation")
            || (version == FmiVersion::Fmi2 && n.has_tag_name("ModelExchange"))
    };
    if !root.children().any(interface) {
        return Err(FmuProblem::NoCoSimulation);
    }
    Ok(version)
}

/// The co-simulation model identifier `identifier`, which must be a C name.
fn c_identifier(identifier: Option<String>) -> Result<String, FmuProblem> {
    let identifier = identifier.ok_or(FmuProblem::NoCoSimulation)?;
    // FMI makes the identifier a C name; anything else could point outside binaries/.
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
    Ok(identifier)
}

/// Opens the library of `identifier` in `binaries/<platform>/` once its ELF headers are
/// checked.
/// `open` opens it (the `fmi` crate's binding) and gives the dynamic loader's message on failure.
fn open_library<B>(
    root: &Path,
    identifier: &str,
    platform: &str,
    platforms: &[String],
    open: impl FnOnce(&Path) -> Result<B, String>,
) -> Result<(B, PathBuf), FmuProblem> {
    let file = format!("{identifier}{}", std::env::consts::DLL_SUFFIX);
    let lib = root.join("binaries").join(platform).join(&file);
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
    let (head, len) = elf_head(&lib).map_err(|e| FmuProblem::Io(e.to_string()))?;
    if let Some(reason) = elf_problem(&head, len) {
        return Err(FmuProblem::Load {
            platform: platform.to_owned(),
            file,
            reason,
        });
    }
    let binding = open(&lib).map_err(|e| {
        let reason = one_line(&e);
        // The loader's message repeats the temporary path; the error names the FMU already.
        let reason = reason.replace(&format!("{}: ", lib.display()), "");
        FmuProblem::Load {
            platform: platform.to_owned(),
            file: file.clone(),
            reason,
        }
    })?;
    Ok((binding, lib))
}

/// Reads what the `fmi` crate's schema does not keep: units and output dependencies.
struct XmlExtras {
    /// Unit per variable index (0-based, model-description order).
    units: Vec<Option<String>>,
    /// Each output unknown (its variable index, 0-based) with its dependencies: variable
    /// indices (0-based), or `None` when the attribute is absent (depends on everything).
    output_deps: Vec<(usize, Option<Vec<usize>>)>,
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
                    .filter_map(|u| {
                        let index = u
                            .attribute("index")?
                            .parse::<usize>()
                            .ok()?
                            .checked_sub(1)?;
                        let deps = u.attribute("dependencies").map(|deps| {
                            deps.split_whitespace()
                                .filter_map(|d| d.parse::<usize>().ok())
                                .filter_map(|d| d.checked_sub(1))
                                .collect()
                        });
                        Some((index, deps))
                    })
                    .collect()
            })
            .unwrap_or_default();
        Self { units, output_deps }
    }

    /// The outputs' dependencies: the `<Unknown>` elements name variables by index.
    fn dependencies(&self, variables: &[Variable]) -> Dependencies {
        Dependencies::new(
            variables,
            self.output_deps.iter().filter_map(|(index, deps)| {
                let out = variables.get(*index)?.vr;
                let deps = deps.as_ref().map(|list| {
                    list.iter()
                        .filter_map(|&i| variables.get(i).map(|v| v.vr))
                        .collect()
                });
                Some((out, deps))
            }),
        )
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

/// The units of `<UnitDefinitions>` that have a `<BaseUnit>` (the same XML in FMI 2.0 and 3.0);
/// an attribute that does not parse counts as absent.
fn unit_definitions(doc: &roxmltree::Document) -> Vec<UnitDefinition> {
    let Some(defs) = child(doc.root_element(), "UnitDefinitions") else {
        return Vec::new();
    };
    defs.children()
        .filter(|n| n.has_tag_name("Unit"))
        .filter_map(|unit| {
            let base = child(unit, "BaseUnit")?;
            let number = |name: &str| base.attribute(name).and_then(|v| v.parse::<f64>().ok());
            Some(UnitDefinition {
                name: unit.attribute("name")?.to_owned(),
                exponents: UnitDefinition::BASE_UNITS.map(|name| {
                    base.attribute(name)
                        .and_then(|v| v.parse().ok())
                        .unwrap_or(0)
                }),
                factor: number("factor").unwrap_or(1.0),
                offset: number("offset").unwrap_or(0.0),
            })
        })
        .collect()
}

/// The first child element of `node` named `tag`.
pub(crate) fn child<'a, 'i>(
    node: roxmltree::Node<'a, 'i>,
    tag: &str,
) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(tag))
}

/// The folders under `binaries/` of the unpacked FMU at `root`, sorted.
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

/// The little-endian unsigned field of `n` bytes at `at` of `bytes`, if it lies inside.
fn le_field(bytes: &[u8], at: u64, n: u64) -> Option<u64> {
    let start = usize::try_from(at).ok()?;
    let field = bytes.get(start..start.checked_add(usize::try_from(n).ok()?)?)?;
    Some(field.iter().rev().fold(0, |v, &b| (v << 8) | u64::from(b)))
}

/// Size of a 64-bit ELF header.
const ELF_HEADER_LEN: u64 = 64;

/// The start of the library at `lib` that [`elf_problem`] reads, its header and its program
/// headers (where they lie inside the file), and the file's length. Only that much is read: a
/// library's program headers follow its header, so a 1.9 MB binary costs a few hundred bytes,
/// not a read of the whole file before `dlopen` maps it.
fn elf_head(lib: &Path) -> std::io::Result<(Vec<u8>, u64)> {
    let mut file = std::fs::File::open(lib)?;
    let len = file.metadata()?.len();
    let mut head = Vec::new();
    (&mut file).take(ELF_HEADER_LEN).read_to_end(&mut head)?;
    let field = |at, n| le_field(&head, at, n);
    if let (Some(phoff), Some(phentsize), Some(phnum)) =
        (field(0x20, 8), field(0x36, 2), field(0x38, 2))
    {
        let end = phoff.saturating_add(phentsize * phnum).min(len);
        (&mut file)
            .take(end.saturating_sub(ELF_HEADER_LEN))
            .read_to_end(&mut head)?;
    }
    Ok((head, len))
}

/// What is wrong with the headers of a library (`bytes`, the start of the file as [`elf_head`]
/// reads it, of a file of `len` bytes), checked before `dlopen` runs any of its code: on Linux
/// it must be a 64-bit little-endian ELF shared object (`ET_DYN`) for this machine whose
/// program headers and loadable segments lie inside the file. The dynamic loader maps a segment
/// past the end and dies of SIGBUS when it touches the missing pages. Other systems leave the
/// file to their loader.
fn elf_problem(bytes: &[u8], len: u64) -> Option<String> {
    if !cfg!(target_os = "linux") {
        return None;
    }
    let word = |at, n| le_field(bytes, at, n);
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
            (Some(1), Some(offset), Some(size)) => offset.saturating_add(size) > len,
            (Some(_), Some(_), Some(_)) => false,
            _ => true,
        }
    });
    truncated.then(|| "truncated ELF file: a loadable segment ends past the end of the file".into())
}

/// The first fmi2 function the runtime may call that the binary does not export.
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
