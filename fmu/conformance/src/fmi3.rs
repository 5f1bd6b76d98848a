//! A minimal FMI 3.0 co-simulation importer, beside the FMI 2.0 one: unzip a `target/fmu3` archive,
//! read its model description, `dlopen` the `x86_64-linux` binary (`RTLD_LOCAL`, one handle per
//! unpacked copy) and call its fmi3 functions through pointers. The logger is FMI 3.0's (no
//! format string): each instance's `instanceEnvironment` points to its own message list.

use std::ffi::{CStr, CString, c_char};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use libloading::Library;

pub use fmi_sys::fmi3 as sys3;

use crate::importer::{FnOf, LoadError, target_dir};

/// `fmi3OK`.
pub const OK3: sys3::fmi3Status = sys3::fmi3Status_fmi3OK;
/// `fmi3Error`.
pub const ERROR3: sys3::fmi3Status = sys3::fmi3Status_fmi3Error;
/// `fmi3Fatal`.
pub const FATAL3: sys3::fmi3Status = sys3::fmi3Status_fmi3Fatal;

macro_rules! api3 {
    ($($field:ident: $ty:ident = $symbol:literal,)*) => {
        /// Every function of the FMI 3.0 API (`fmi3FunctionTypes.h`), resolved from one binary:
        /// a co-simulation FMU must export them all, the ones it does not support included.
        #[allow(missing_docs)]
        pub struct Api3 {
            $(pub $field: <sys3::$ty as FnOf>::F,)*
        }

        /// The names of every function of [`Api3`].
        pub const FMI3_FUNCTIONS: &[&str] = &[$($symbol),*];

        impl Api3 {
            /// # Safety
            /// `library` is an FMI 3.0 binary whose symbols have the standard's signatures.
            pub unsafe fn load(library: &Library) -> Result<Self, String> {
                Ok(Api3 {
                    $($field: {
                        // SAFETY: the symbol has the signature FMI 3.0 gives it (contract above);
                        // the pointer stays valid while `library` is loaded, which `Fmu3` ensures
                        // by owning both.
                        let symbol = unsafe { library.get::<<sys3::$ty as FnOf>::F>(concat!($symbol, "\0").as_bytes()) };
                        *symbol.map_err(|e| format!("{}: {e}", $symbol))?
                    },)*
                })
            }
        }
    };
}

api3! {
    get_version: fmi3GetVersionTYPE = "fmi3GetVersion",
    set_debug_logging: fmi3SetDebugLoggingTYPE = "fmi3SetDebugLogging",
    instantiate_model_exchange: fmi3InstantiateModelExchangeTYPE = "fmi3InstantiateModelExchange",
    instantiate_co_simulation: fmi3InstantiateCoSimulationTYPE = "fmi3InstantiateCoSimulation",
    instantiate_scheduled_execution: fmi3InstantiateScheduledExecutionTYPE = "fmi3InstantiateScheduledExecution",
    free_instance: fmi3FreeInstanceTYPE = "fmi3FreeInstance",
    enter_initialization_mode: fmi3EnterInitializationModeTYPE = "fmi3EnterInitializationMode",
    exit_initialization_mode: fmi3ExitInitializationModeTYPE = "fmi3ExitInitializationMode",
    enter_event_mode: fmi3EnterEventModeTYPE = "fmi3EnterEventMode",
    terminate: fmi3TerminateTYPE = "fmi3Terminate",
    reset: fmi3ResetTYPE = "fmi3Reset",
    get_float32: fmi3GetFloat32TYPE = "fmi3GetFloat32",
    get_float64: fmi3GetFloat64TYPE = "fmi3GetFloat64",
    get_int8: fmi3GetInt8TYPE = "fmi3GetInt8",
    get_uint8: fmi3GetUInt8TYPE = "fmi3GetUInt8",
    get_int16: fmi3GetInt16TYPE = "fmi3GetInt16",
    get_uint16: fmi3GetUInt16TYPE = "fmi3GetUInt16",
    get_int32: fmi3GetInt32TYPE = "fmi3GetInt32",
    get_uint32: fmi3GetUInt32TYPE = "fmi3GetUInt32",
    get_int64: fmi3GetInt64TYPE = "fmi3GetInt64",
    get_uint64: fmi3GetUInt64TYPE = "fmi3GetUInt64",
    get_boolean: fmi3GetBooleanTYPE = "fmi3GetBoolean",
    get_string: fmi3GetStringTYPE = "fmi3GetString",
    get_binary: fmi3GetBinaryTYPE = "fmi3GetBinary",
    get_clock: fmi3GetClockTYPE = "fmi3GetClock",
    set_float32: fmi3SetFloat32TYPE = "fmi3SetFloat32",
    set_float64: fmi3SetFloat64TYPE = "fmi3SetFloat64",
    set_int8: fmi3SetInt8TYPE = "fmi3SetInt8",
    set_uint8: fmi3SetUInt8TYPE = "fmi3SetUInt8",
    set_int16: fmi3SetInt16TYPE = "fmi3SetInt16",
    set_uint16: fmi3SetUInt16TYPE = "fmi3SetUInt16",
    set_int32: fmi3SetInt32TYPE = "fmi3SetInt32",
    set_uint32: fmi3SetUInt32TYPE = "fmi3SetUInt32",
    set_int64: fmi3SetInt64TYPE = "fmi3SetInt64",
    set_uint64: fmi3SetUInt64TYPE = "fmi3SetUInt64",
    set_boolean: fmi3SetBooleanTYPE = "fmi3SetBoolean",
    set_string: fmi3SetStringTYPE = "fmi3SetString",
    set_binary: fmi3SetBinaryTYPE = "fmi3SetBinary",
    set_clock: fmi3SetClockTYPE = "fmi3SetClock",
    get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependenciesTYPE = "fmi3GetNumberOfVariableDependencies",
    get_variable_dependencies: fmi3GetVariableDependenciesTYPE = "fmi3GetVariableDependencies",
    get_fmu_state: fmi3GetFMUStateTYPE = "fmi3GetFMUState",
    set_fmu_state: fmi3SetFMUStateTYPE = "fmi3SetFMUState",
    free_fmu_state: fmi3FreeFMUStateTYPE = "fmi3FreeFMUState",
    serialized_fmu_state_size: fmi3SerializedFMUStateSizeTYPE = "fmi3SerializedFMUStateSize",
    serialize_fmu_state: fmi3SerializeFMUStateTYPE = "fmi3SerializeFMUState",
    deserialize_fmu_state: fmi3DeserializeFMUStateTYPE = "fmi3DeserializeFMUState",
    get_directional_derivative: fmi3GetDirectionalDerivativeTYPE = "fmi3GetDirectionalDerivative",
    get_adjoint_derivative: fmi3GetAdjointDerivativeTYPE = "fmi3GetAdjointDerivative",
    enter_configuration_mode: fmi3EnterConfigurationModeTYPE = "fmi3EnterConfigurationMode",
    exit_configuration_mode: fmi3ExitConfigurationModeTYPE = "fmi3ExitConfigurationMode",
    get_interval_decimal: fmi3GetIntervalDecimalTYPE = "fmi3GetIntervalDecimal",
    get_interval_fraction: fmi3GetIntervalFractionTYPE = "fmi3GetIntervalFraction",
    get_shift_decimal: fmi3GetShiftDecimalTYPE = "fmi3GetShiftDecimal",
    get_shift_fraction: fmi3GetShiftFractionTYPE = "fmi3GetShiftFraction",
    set_interval_decimal: fmi3SetIntervalDecimalTYPE = "fmi3SetIntervalDecimal",
    set_interval_fraction: fmi3SetIntervalFractionTYPE = "fmi3SetIntervalFraction",
    set_shift_decimal: fmi3SetShiftDecimalTYPE = "fmi3SetShiftDecimal",
    set_shift_fraction: fmi3SetShiftFractionTYPE = "fmi3SetShiftFraction",
    evaluate_discrete_states: fmi3EvaluateDiscreteStatesTYPE = "fmi3EvaluateDiscreteStates",
    update_discrete_states: fmi3UpdateDiscreteStatesTYPE = "fmi3UpdateDiscreteStates",
    enter_continuous_time_mode: fmi3EnterContinuousTimeModeTYPE = "fmi3EnterContinuousTimeMode",
    completed_integrator_step: fmi3CompletedIntegratorStepTYPE = "fmi3CompletedIntegratorStep",
    set_time: fmi3SetTimeTYPE = "fmi3SetTime",
    set_continuous_states: fmi3SetContinuousStatesTYPE = "fmi3SetContinuousStates",
    get_continuous_state_derivatives: fmi3GetContinuousStateDerivativesTYPE = "fmi3GetContinuousStateDerivatives",
    get_event_indicators: fmi3GetEventIndicatorsTYPE = "fmi3GetEventIndicators",
    get_continuous_states: fmi3GetContinuousStatesTYPE = "fmi3GetContinuousStates",
    get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStatesTYPE = "fmi3GetNominalsOfContinuousStates",
    get_number_of_event_indicators: fmi3GetNumberOfEventIndicatorsTYPE = "fmi3GetNumberOfEventIndicators",
    get_number_of_continuous_states: fmi3GetNumberOfContinuousStatesTYPE = "fmi3GetNumberOfContinuousStates",
    enter_step_mode: fmi3EnterStepModeTYPE = "fmi3EnterStepMode",
    get_output_derivatives: fmi3GetOutputDerivativesTYPE = "fmi3GetOutputDerivatives",
    do_step: fmi3DoStepTYPE = "fmi3DoStep",
    activate_model_partition: fmi3ActivateModelPartitionTYPE = "fmi3ActivateModelPartition",
}

/// One variable of an FMI 3.0 model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable3 {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// The element name: `Float64`, `Int32`, `Boolean`, `String`.
    pub ty: String,
    /// `causality` (default `local`).
    pub causality: String,
    /// `variability`.
    pub variability: String,
    /// `min`, for numbers.
    pub min: Option<f64>,
    /// `max`, for numbers.
    pub max: Option<f64>,
}

/// What the suites read of an FMI 3.0 model description.
#[derive(Clone, Debug)]
pub struct Description3 {
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: String,
    /// `instantiationToken`.
    pub token: String,
    /// `DefaultExperiment`: start, stop, step.
    pub default_experiment: (f64, Option<f64>, Option<f64>),
    /// The variables, in document order.
    pub variables: Vec<Variable3>,
    /// A `<ModelExchange>` element is there.
    pub model_exchange: bool,
    /// `ModelStructure/ContinuousStateDerivative` elements: the number of continuous states.
    pub states: usize,
    /// `ModelStructure/EventIndicator` elements: the number of event indicators.
    pub event_indicators: usize,
}

impl Description3 {
    /// Parses a `modelDescription.xml` of FMI 3.0.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| e.to_string())?;
        let root = doc.root_element();
        if root.attribute("fmiVersion") != Some("3.0") {
            return Err("fmiVersion is not 3.0".into());
        }
        let child = |name: &str| root.children().find(|n| n.has_tag_name(name));
        let number =
            |n: roxmltree::Node, a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok());
        let cs = child("CoSimulation").ok_or("no CoSimulation")?;
        let count = |name: &str| {
            child("ModelStructure").map_or(0, |ms| {
                ms.children().filter(|n| n.has_tag_name(name)).count()
            })
        };
        let experiment = child("DefaultExperiment");
        let variables = child("ModelVariables")
            .ok_or("no ModelVariables")?
            .children()
            .filter(|n| n.is_element())
            .map(|n| {
                Ok(Variable3 {
                    name: n
                        .attribute("name")
                        .ok_or("a variable without name")?
                        .to_owned(),
                    vr: n
                        .attribute("valueReference")
                        .and_then(|v| v.parse().ok())
                        .ok_or("bad valueReference")?,
                    ty: n.tag_name().name().to_owned(),
                    causality: n.attribute("causality").unwrap_or("local").to_owned(),
                    variability: n.attribute("variability").unwrap_or("").to_owned(),
                    min: number(n, "min"),
                    max: number(n, "max"),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(Description3 {
            model_identifier: cs
                .attribute("modelIdentifier")
                .ok_or("no modelIdentifier")?
                .to_owned(),
            token: root
                .attribute("instantiationToken")
                .ok_or("no instantiationToken")?
                .to_owned(),
            default_experiment: (
                experiment
                    .and_then(|e| number(e, "startTime"))
                    .unwrap_or(0.0),
                experiment.and_then(|e| number(e, "stopTime")),
                experiment.and_then(|e| number(e, "stepSize")),
            ),
            variables,
            model_exchange: child("ModelExchange").is_some(),
            states: count("ContinuousStateDerivative"),
            event_indicators: count("EventIndicator"),
        })
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable3> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The first variable of this causality (`"input"`, `"output"`, `"independent"`, ...).
    pub fn first_of(&self, causality: &str) -> Option<&Variable3> {
        self.variables.iter().find(|v| v.causality == causality)
    }
}

/// `target/fmu3`, where the packager writes the FMI 3.0 FMUs.
pub fn fmu3_dir() -> PathBuf {
    target_dir().join("fmu3")
}

/// Every `.fmu` in [`fmu3_dir`], sorted.
///
/// # Panics
/// With the command to run when PamPlant.fmu or PamReference.fmu is missing.
pub fn packed_fmus3() -> Vec<PathBuf> {
    let dir = fmu3_dir();
    for required in ["PamPlant.fmu", "PamReference.fmu"] {
        assert!(
            dir.join(required).is_file(),
            "{} is missing: run `cargo run --release -p fmu-pack` before these tests",
            dir.join(required).display()
        );
    }
    let mut fmus: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    fmus.sort();
    fmus
}

/// Writes `<dir>/<modelIdentifier>.fmu` of FMI 3.0 holding `model_description` and `binary`.
pub fn pack_fmu3(binary: &Path, model_description: &str, dir: &Path) -> Result<PathBuf, LoadError> {
    let archive_err = |message: String| LoadError::Archive {
        path: binary.to_owned(),
        message,
    };
    let description =
        Description3::parse(model_description).map_err(|message| LoadError::Description {
            path: binary.into(),
            message,
        })?;
    let id = &description.model_identifier;
    let path = dir.join(format!("{id}.fmu"));
    let so = std::fs::read(binary).map_err(|e| archive_err(e.to_string()))?;
    let file = std::fs::File::create(&path).map_err(|e| archive_err(e.to_string()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default();
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), LoadError> {
        use std::io::Write;
        zip.start_file(name, options)
            .map_err(|e| archive_err(e.to_string()))?;
        zip.write_all(bytes).map_err(|e| archive_err(e.to_string()))
    };
    add("modelDescription.xml", model_description.as_bytes())?;
    add(&format!("binaries/x86_64-linux/{id}.so"), &so)?;
    zip.finish().map_err(|e| archive_err(e.to_string()))?;
    Ok(path)
}

/// One logged message: status, category and text.
pub type Message3 = (sys3::fmi3Status, String, String);

/// The messages of one instance; its address is the instance environment.
#[derive(Debug, Default)]
pub struct Capture3 {
    messages: Mutex<Vec<Message3>>,
}

impl Capture3 {
    /// Removes and returns the messages received so far.
    pub fn take(&self) -> Vec<Message3> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// The instance environment to pass at instantiation.
    pub fn environment(&self) -> sys3::fmi3InstanceEnvironment {
        std::ptr::from_ref(self).cast_mut().cast()
    }
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<null>".to_owned()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings that live across the call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The FMI 3.0 logger of every instance here: appends to the `Capture3` the environment names.
///
/// # Safety
/// `env` points to a live `Capture3`; the strings are null or NUL-terminated.
pub unsafe extern "C" fn log_message(
    env: sys3::fmi3InstanceEnvironment,
    status: sys3::fmi3Status,
    category: sys3::fmi3String,
    message: sys3::fmi3String,
) {
    // SAFETY: every instance of this importer is made with a boxed `Capture3` as its environment,
    // owned by the instance and outliving it.
    let capture = unsafe { &*env.cast::<Capture3>() };
    if let Ok(mut messages) = capture.messages.lock() {
        messages.push((status, text(category), text(message)));
    }
}

/// One unpacked and loaded FMI 3.0 FMU.
pub struct Fmu3 {
    /// Its model description.
    pub description: Description3,
    /// Its fmi3 functions.
    pub api: Api3,
    token: CString,
    resources: CString,
    // Declared before `_dir`: the library is unloaded before its file is deleted.
    _library: Library,
    _dir: tempfile::TempDir,
}

impl Fmu3 {
    /// Unpacks `path` into a fresh temporary directory and loads its `x86_64-linux` binary.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let archive_err = |message: String| LoadError::Archive {
            path: path.to_owned(),
            message,
        };
        let dir = tempfile::tempdir().map_err(|e| archive_err(e.to_string()))?;
        let file = std::fs::File::open(path).map_err(|e| archive_err(e.to_string()))?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| archive_err(e.to_string()))?;
        zip.extract(dir.path())
            .map_err(|e| archive_err(e.to_string()))?;
        let xml =
            std::fs::read_to_string(dir.path().join("modelDescription.xml")).map_err(|e| {
                LoadError::Description {
                    path: path.to_owned(),
                    message: e.to_string(),
                }
            })?;
        let description = Description3::parse(&xml).map_err(|message| LoadError::Description {
            path: path.to_owned(),
            message,
        })?;
        let binary = dir.path().join(format!(
            "binaries/x86_64-linux/{}.so",
            description.model_identifier
        ));
        let lib_err = |message: String| LoadError::Library {
            path: binary.clone(),
            message,
        };
        // SAFETY: loading runs the binary's initializers; an FMU binary has none beyond what its
        // toolchain emits (Rust cdylibs: none), and FMI 3.0 requires it to be loadable this way.
        let library = unsafe { Library::new(&binary) }.map_err(|e| lib_err(e.to_string()))?;
        // SAFETY: an FMI 3.0 binary exports the fmi3 functions with the standard's signatures.
        let api = unsafe { Api3::load(&library) }.map_err(lib_err)?;
        let token =
            CString::new(description.token.clone()).map_err(|e| archive_err(e.to_string()))?;
        let mut resources = dir.path().join("resources").into_os_string();
        resources.push("/");
        let resources =
            CString::new(resources.into_encoded_bytes()).map_err(|e| archive_err(e.to_string()))?;
        Ok(Fmu3 {
            description,
            api,
            token,
            resources,
            _library: library,
            _dir: dir,
        })
    }

    /// The model identifier.
    pub fn id(&self) -> &str {
        &self.description.model_identifier
    }

    /// The instantiation token of the model description.
    pub fn token(&self) -> &CStr {
        &self.token
    }

    /// `fmi3InstantiateModelExchange` with valid arguments; on failure, the messages logged.
    pub fn instantiate_me(&self, name: &str) -> Result<Instance3<'_>, Vec<Message3>> {
        let name = CString::new(name).expect("an instance name without NUL");
        let capture = Box::<Capture3>::default();
        // SAFETY: valid NUL-terminated strings; the capture is boxed and owned by the returned
        // instance, so it outlives it.
        let c = unsafe {
            (self.api.instantiate_model_exchange)(
                name.as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                false,
                false,
                capture.environment(),
                Some(log_message),
            )
        };
        if c.is_null() {
            return Err(capture.take());
        }
        Ok(Instance3 {
            fmu: self,
            c,
            capture,
            freed: false,
        })
    }

    /// `fmi3InstantiateCoSimulation` with valid arguments; on failure, the messages logged.
    pub fn instantiate(
        &self,
        name: &str,
        event_mode_used: bool,
    ) -> Result<Instance3<'_>, Vec<Message3>> {
        let name = CString::new(name).expect("an instance name without NUL");
        let capture = Box::<Capture3>::default();
        // SAFETY: valid NUL-terminated strings, no required intermediate variable; the capture is
        // boxed and owned by the returned instance, so it outlives it.
        let c = unsafe {
            (self.api.instantiate_co_simulation)(
                name.as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                false,
                false,
                event_mode_used,
                false,
                null(),
                0,
                capture.environment(),
                Some(log_message),
                None,
            )
        };
        if c.is_null() {
            return Err(capture.take());
        }
        Ok(Instance3 {
            fmu: self,
            c,
            capture,
            freed: false,
        })
    }
}

/// An FMU state of an FMI 3.0 instance.
#[derive(Debug)]
pub struct State3(pub sys3::fmi3FMUState);

// SAFETY: a state is plain data owned by the FMU, usable from the thread that holds it.
unsafe impl Send for State3 {}

/// One FMI 3.0 instance with its own message list; freed on drop.
pub struct Instance3<'a> {
    /// The FMU it belongs to.
    pub fmu: &'a Fmu3,
    c: sys3::fmi3Instance,
    capture: Box<Capture3>,
    freed: bool,
}

// SAFETY: FMI 3.0 lets an instance be called from any thread as long as its calls are serialized;
// `Instance3` is not `Sync`, so safe code cannot call it from two threads at once.
unsafe impl Send for Instance3<'_> {}

impl Instance3<'_> {
    /// The `fmi3Instance` handle, for tests that call [`Api3`] directly.
    pub fn raw(&self) -> sys3::fmi3Instance {
        self.c
    }

    /// The messages this instance logged.
    pub fn capture(&self) -> &Capture3 {
        &self.capture
    }

    /// `fmi3EnterInitializationMode` without tolerance.
    pub fn enter(&self, start: f64, stop: Option<f64>) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe {
            (self.fmu.api.enter_initialization_mode)(
                self.c,
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit(&self) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.exit_initialization_mode)(self.c) }
    }

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&self) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.enter_event_mode)(self.c) }
    }

    /// `fmi3UpdateDiscreteStates`, its six answers discarded.
    pub fn update_discrete_states(&self) -> sys3::fmi3Status {
        let (mut a, mut b, mut c, mut d, mut e, mut t) = (false, false, false, false, false, 0.0);
        // SAFETY: a live instance and six writable answers.
        unsafe {
            (self.fmu.api.update_discrete_states)(
                self.c, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t,
            )
        }
    }

    /// `fmi3EnterStepMode`.
    pub fn enter_step_mode(&self) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.enter_step_mode)(self.c) }
    }

    /// `fmi3Terminate`.
    pub fn terminate(&self) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.terminate)(self.c) }
    }

    /// `fmi3Reset`.
    pub fn reset(&self) -> sys3::fmi3Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.reset)(self.c) }
    }

    /// `fmi3DoStep`; on success the last successful time.
    pub fn step(&self, t: f64, h: f64) -> Result<f64, sys3::fmi3Status> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        // SAFETY: a live instance and four writable answers.
        match unsafe {
            (self.fmu.api.do_step)(
                self.c,
                t,
                h,
                false,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        } {
            OK3 => Ok(last),
            s => Err(s),
        }
    }

    /// `fmi3SetFloat64`.
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> sys3::fmi3Status {
        // SAFETY: `vrs` and `values` hold the lengths passed.
        unsafe {
            (self.fmu.api.set_float64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    /// `fmi3GetFloat64` into `out`.
    pub fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> sys3::fmi3Status {
        // SAFETY: `vrs` and `out` hold the lengths passed.
        unsafe {
            (self.fmu.api.get_float64)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        }
    }

    /// `fmi3GetFloat64` of one variable.
    pub fn get_real(&self, vr: u32) -> Result<f64, sys3::fmi3Status> {
        let mut x = [f64::NAN];
        match self.get_reals(&[vr], &mut x) {
            OK3 => Ok(x[0]),
            s => Err(s),
        }
    }

    /// `fmi3GetFMUState` into a fresh state.
    pub fn get_state(&self) -> Result<State3, sys3::fmi3Status> {
        let mut state: sys3::fmi3FMUState = null_mut();
        // SAFETY: a writable state slot holding null.
        match unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut state) } {
            OK3 => Ok(State3(state)),
            s => Err(s),
        }
    }

    /// `fmi3SetFMUState`.
    pub fn set_state(&self, state: &State3) -> sys3::fmi3Status {
        // SAFETY: a state returned by this FMU (a foreign one is the FMU's to refuse).
        unsafe { (self.fmu.api.set_fmu_state)(self.c, state.0) }
    }

    /// `fmi3FreeFMUState`.
    pub fn free_state(&self, mut state: State3) -> sys3::fmi3Status {
        // SAFETY: a writable slot holding a live state.
        unsafe { (self.fmu.api.free_fmu_state)(self.c, &mut state.0) }
    }

    /// `fmi3SerializedFMUStateSize` then `fmi3SerializeFMUState`.
    pub fn serialize(&self, state: &State3) -> Result<Vec<u8>, sys3::fmi3Status> {
        let mut size = 0usize;
        // SAFETY: a live state and a writable size.
        let s = unsafe { (self.fmu.api.serialized_fmu_state_size)(self.c, state.0, &mut size) };
        if s != OK3 {
            return Err(s);
        }
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` holds `size` writable bytes.
        match unsafe { (self.fmu.api.serialize_fmu_state)(self.c, state.0, buf.as_mut_ptr(), size) }
        {
            OK3 => Ok(buf),
            s => Err(s),
        }
    }

    /// `fmi3DeserializeFMUState` into a fresh state.
    pub fn deserialize(&self, blob: &[u8]) -> Result<State3, sys3::fmi3Status> {
        let mut state: sys3::fmi3FMUState = null_mut();
        let ptr = if blob.is_empty() {
            null()
        } else {
            blob.as_ptr()
        };
        // SAFETY: `ptr` is null for an empty blob or points to `blob.len()` readable bytes.
        match unsafe { (self.fmu.api.deserialize_fmu_state)(self.c, ptr, blob.len(), &mut state) } {
            OK3 => Ok(State3(state)),
            s => Err(s),
        }
    }

    /// Whether a message with `status` containing every fragment was logged; consumes them.
    pub fn logged(&self, status: sys3::fmi3Status, fragments: &[&str]) -> Result<(), String> {
        let messages = self.capture.take();
        if messages
            .iter()
            .any(|(s, _, t)| *s == status && fragments.iter().all(|f| t.contains(f)))
        {
            Ok(())
        } else {
            Err(format!(
                "no message of status {status} containing {fragments:?} among {messages:#?}"
            ))
        }
    }

    /// `fmi3FreeInstance`, now rather than on drop.
    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.freed {
            self.freed = true;
            // SAFETY: a live instance, freed exactly once.
            unsafe { (self.fmu.api.free_instance)(self.c) }
        }
    }
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        self.free_now();
    }
}
