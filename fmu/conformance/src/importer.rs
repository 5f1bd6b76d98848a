//! A minimal FMI 2.0 co-simulation importer: unzip, read the model description, `dlopen` the
//! binary (`RTLD_LOCAL`, one handle per unpacked copy) and call its functions through pointers.
//! This module holds the suites' `unsafe`: every call into the FMU goes through it, and the misuse
//! tests reach the raw function pointers through [`Fmu::api`].

use std::ffi::{CStr, CString};
use std::fmt;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use libloading::Library;

use crate::capture::{Capture, Message};
use crate::description::Description;
use crate::{ERROR, OK, sys};

/// The C function type behind one of fmi-sys's `Option<fn>` aliases.
#[doc(hidden)]
pub trait FnOf {
    /// The function pointer type.
    type F: Copy;
}

impl<F: Copy> FnOf for Option<F> {
    type F = F;
}

macro_rules! api {
    ($($field:ident: $ty:ident = $symbol:literal,)*) => {
        /// Every function of the FMI 2.0 co-simulation API, resolved from one binary.
        #[allow(missing_docs)]
        pub struct Api {
            $(pub $field: <sys::$ty as FnOf>::F,)*
        }

        impl Api {
            /// Resolves every function in `library` (an unpacked FMU's binary, or the running
            /// program when it links an FMU crate, as the fuzz targets do).
            ///
            /// # Safety
            /// `library` is an FMI 2.0 binary whose symbols have the standard's signatures.
            pub unsafe fn load(library: &Library) -> Result<Self, String> {
                Ok(Api {
                    $($field: {
                        // SAFETY: the symbol has the signature FMI 2.0 gives it (contract above);
                        // the pointer stays valid while `library` is loaded, which `Fmu` ensures
                        // by owning both.
                        let symbol = unsafe { library.get::<<sys::$ty as FnOf>::F>(concat!($symbol, "\0").as_bytes()) };
                        *symbol.map_err(|e| format!("{}: {e}", $symbol))?
                    },)*
                })
            }
        }
    };
}

api! {
    get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    enter_initialization_mode: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
    exit_initialization_mode: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
    terminate: fmi2TerminateTYPE = "fmi2Terminate",
    reset: fmi2ResetTYPE = "fmi2Reset",
    get_real: fmi2GetRealTYPE = "fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = "fmi2GetString",
    set_real: fmi2SetRealTYPE = "fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = "fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
    enter_event_mode: fmi2EnterEventModeTYPE = "fmi2EnterEventMode",
    new_discrete_states: fmi2NewDiscreteStatesTYPE = "fmi2NewDiscreteStates",
    enter_continuous_time_mode: fmi2EnterContinuousTimeModeTYPE = "fmi2EnterContinuousTimeMode",
    completed_integrator_step: fmi2CompletedIntegratorStepTYPE = "fmi2CompletedIntegratorStep",
    set_time: fmi2SetTimeTYPE = "fmi2SetTime",
    set_continuous_states: fmi2SetContinuousStatesTYPE = "fmi2SetContinuousStates",
    get_derivatives: fmi2GetDerivativesTYPE = "fmi2GetDerivatives",
    get_event_indicators: fmi2GetEventIndicatorsTYPE = "fmi2GetEventIndicators",
    get_continuous_states: fmi2GetContinuousStatesTYPE = "fmi2GetContinuousStates",
    get_nominals_of_continuous_states: fmi2GetNominalsOfContinuousStatesTYPE = "fmi2GetNominalsOfContinuousStates",
}

/// Why an `.fmu` could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// Reading or unpacking the archive failed.
    Archive {
        /// The `.fmu`.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The model description is missing or unreadable.
    Description {
        /// The `.fmu`.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The binary could not be loaded or lacks an fmi2 function.
    Library {
        /// The shared object.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Archive { path, message } => write!(f, "{}: {message}", path.display()),
            LoadError::Description { path, message } => {
                write!(f, "{}: modelDescription.xml: {message}", path.display())
            }
            LoadError::Library { path, message } => write!(f, "{}: {message}", path.display()),
        }
    }
}

impl std::error::Error for LoadError {}

/// The FMI 2.0 platform folder whose binaries this host loads.
pub const PLATFORM: &str = if cfg!(windows) { "win64" } else { "linux64" };

/// The path of an FMU's binary for this host inside the archive.
fn binary_entry(model_identifier: &str) -> String {
    format!(
        "binaries/{PLATFORM}/{model_identifier}{}",
        std::env::consts::DLL_SUFFIX
    )
}

/// A library of the workspace built with the tests, in the profile folder above this test
/// executable (`target/release`, or `target/win64/<target>/release` for the win64 build).
pub fn built_library(lib_name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the path of the test executable");
    let profile = exe
        .parent()
        .and_then(Path::parent)
        .expect("a test executable lives in <profile>/deps");
    profile.join(format!(
        "{}{lib_name}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

/// The workspace's target directory (`CARGO_TARGET_DIR` if set).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"))
}

/// `target/fmu`, where `cargo run --release -p fmu-pack` writes the packed FMUs.
pub fn fmu_dir() -> PathBuf {
    target_dir().join("fmu")
}

/// The FMUs of the project, by model identifier: every suite runs on all of them.
pub const PACKED: [&str; 6] = [
    "NdotsController",
    "PamPlant",
    "PamReference",
    "PamSensor",
    "PidController",
    "TsController",
];

/// What the packed binaries are built from, relative to the workspace root: a file here newer
/// than a `.fmu` means that the `.fmu` does not hold the code under test.
const FMU_SOURCES: &[&str] = &[
    "Cargo.lock",
    "fmu/model",
    "fmu/control",
    "fmu/export",
    "fmu/controller-fmu",
    "fmu/plant",
    "fmu/reference",
    "fmu/pid",
    "fmu/ts",
    "fmu/ndots",
    "fmu/sensor",
    "modelDescription",
];

/// The newest modification time of a file under `path` (itself if it is a file), skipping
/// `target` folders.
fn newest(path: &Path) -> Option<(std::time::SystemTime, PathBuf)> {
    let meta = std::fs::metadata(path).ok()?;
    if meta.is_file() {
        return meta.modified().ok().map(|t| (t, path.to_owned()));
    }
    std::fs::read_dir(path)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().is_none_or(|n| n != "target"))
        .filter_map(|p| newest(&p))
        .max()
}

/// The FMUs of [`PACKED`] in [`fmu_dir`], sorted by name.
///
/// # Panics
/// With the command to run when one is missing or older than a source it is built from
/// (`FMU_SOURCES`): the suites must neither pass on fewer FMUs nor test an older build.
pub fn packed_fmus() -> Vec<PathBuf> {
    let dir = fmu_dir();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let source = FMU_SOURCES
        .iter()
        .filter_map(|s| newest(&root.join(s)))
        .max();
    let fmus: Vec<PathBuf> = PACKED
        .iter()
        .map(|id| dir.join(format!("{id}.fmu")))
        .collect();
    for fmu in &fmus {
        let packed = std::fs::metadata(fmu)
            .and_then(|m| m.modified())
            .unwrap_or_else(|_| {
                panic!(
                    "{} is missing: run `cargo run --release -p fmu-pack` before these tests",
                    fmu.display()
                )
            });
        if let Some((changed, file)) = &source {
            assert!(
                packed >= *changed,
                "{} is older than {}: run `cargo run --release -p fmu-pack` before these tests",
                fmu.display(),
                file.display()
            );
        }
    }
    fmus
}

/// Writes `<dir>/<modelIdentifier>.fmu` holding `model_description` and `binary`, for FMUs the
/// packager does not know (the test-only panicking FMU).
pub fn pack_fmu(binary: &Path, model_description: &str, dir: &Path) -> Result<PathBuf, LoadError> {
    let archive_err = |message: String| LoadError::Archive {
        path: binary.to_owned(),
        message,
    };
    let description =
        Description::parse(model_description).map_err(|message| LoadError::Description {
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
    add(&binary_entry(id), &so)?;
    zip.finish().map_err(|e| archive_err(e.to_string()))?;
    Ok(path)
}

/// Resident set size of this process in bytes (`VmRSS` of `/proc/self/status`).
pub fn resident_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status");
    kb * 1024
}

/// `file://` URI of a directory, percent-encoded (RFC 3986), as FMI 2.0 section 2.1.5 asks for
/// `fmuResourceLocation`.
fn file_uri(dir: &Path) -> CString {
    #[cfg(unix)]
    let path = std::os::unix::ffi::OsStrExt::as_bytes(dir.as_os_str()).to_vec();
    // `C:\x` is the URI path `/C:/x` (RFC 8089, appendix E.2).
    #[cfg(windows)]
    let path = format!("/{}", dir.to_string_lossy().replace('\\', "/")).into_bytes();
    let mut uri = String::from("file://");
    for &b in &path {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) || (cfg!(windows) && b == b':') {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    CString::new(uri).expect("a path has no NUL byte")
}

/// One unpacked and loaded FMU.
pub struct Fmu {
    /// Its model description.
    pub description: Description,
    /// Its fmi2 functions.
    pub api: Api,
    /// The `.fmu` it was loaded from.
    pub path: PathBuf,
    guid: CString,
    resource_uri: CString,
    // Declared before `_dir`: the library is unloaded before its file is deleted.
    _library: Library,
    _dir: tempfile::TempDir,
}

impl fmt::Debug for Fmu {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Fmu({})", self.description.model_identifier)
    }
}

impl Fmu {
    /// Unpacks `path` into a fresh temporary directory and loads its binary for this host
    /// ([`PLATFORM`]).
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
        let description = Description::parse(&xml).map_err(|message| LoadError::Description {
            path: path.to_owned(),
            message,
        })?;
        let binary = dir.path().join(binary_entry(&description.model_identifier));
        let lib_err = |message: String| LoadError::Library {
            path: binary.clone(),
            message,
        };
        // SAFETY: loading runs the binary's initializers; an FMU binary has none beyond what its
        // toolchain emits (Rust cdylibs: none), and FMI 2.0 requires it to be loadable this way.
        let library = unsafe { Library::new(&binary) }.map_err(|e| lib_err(e.to_string()))?;
        // SAFETY: an FMI 2.0 binary exports the fmi2 functions with the standard's signatures.
        let api = unsafe { Api::load(&library) }.map_err(lib_err)?;
        let guid =
            CString::new(description.guid.clone()).map_err(|e| archive_err(e.to_string()))?;
        let resource_uri = file_uri(&dir.path().join("resources"));
        Ok(Fmu {
            description,
            api,
            path: path.to_owned(),
            guid,
            resource_uri,
            _library: library,
            _dir: dir,
        })
    }

    /// The GUID of the model description, as passed to `fmi2Instantiate`.
    pub fn guid(&self) -> &CStr {
        &self.guid
    }

    /// The `file://` URI of the unpacked `resources` directory.
    pub fn resource_uri(&self) -> &CStr {
        &self.resource_uri
    }

    /// `fmi2Instantiate` with valid arguments (co-simulation, this FMU's GUID and resources,
    /// debug logging off); on failure, the messages the FMU logged.
    pub fn instantiate(&self, name: &str) -> Result<Instance<'_>, Vec<Message>> {
        self.instantiate_as(name, sys::fmi2Type_fmi2CoSimulation)
    }

    /// `fmi2Instantiate` for Model Exchange.
    pub fn instantiate_me(&self, name: &str) -> Result<Instance<'_>, Vec<Message>> {
        self.instantiate_as(name, sys::fmi2Type_fmi2ModelExchange)
    }

    fn instantiate_as(&self, name: &str, ty: sys::fmi2Type) -> Result<Instance<'_>, Vec<Message>> {
        let name = CString::new(name).expect("an instance name without NUL");
        let capture = Capture::new();
        let callbacks = Box::new(capture.callbacks());
        // SAFETY: valid NUL-terminated strings; the callback structure and the capture it points
        // to are boxed and owned by the returned instance, so they outlive it.
        let c = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                ty,
                self.guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(capture.take());
        }
        Ok(Instance {
            fmu: self,
            c,
            capture,
            _callbacks: callbacks,
            freed: false,
        })
    }

    /// An instance through initialization: setup at the default start time without stop time,
    /// initialization mode entered and left.
    pub fn initialized(&self, name: &str) -> Instance<'_> {
        let inst = self
            .instantiate(name)
            .unwrap_or_else(|m| panic!("{}: instantiate: {m:?}", self.id()));
        for (what, status) in [
            (
                "fmi2SetupExperiment",
                inst.setup(self.description.default_experiment.0, None),
            ),
            ("fmi2EnterInitializationMode", inst.enter()),
            ("fmi2ExitInitializationMode", inst.exit()),
        ] {
            assert_eq!(
                status,
                OK,
                "{}: {what}: {:?}",
                self.id(),
                inst.capture().take()
            );
        }
        inst
    }

    /// The model identifier.
    pub fn id(&self) -> &str {
        &self.description.model_identifier
    }
}

/// An FMU state returned by `fmi2GetFMUstate` or `fmi2DeSerializeFMUstate`; free it with
/// [`Instance::free_state`] on an instance of the same FMU (or leave it to `fmi2FreeInstance`).
#[derive(Debug)]
pub struct State(sys::fmi2FMUstate);

impl State {
    /// The raw pointer, for misuse tests that call [`Api`] directly.
    pub fn raw(&self) -> sys::fmi2FMUstate {
        self.0
    }
}

// SAFETY: a state is plain data owned by the FMU, usable from the thread that holds it.
unsafe impl Send for State {}

/// One FMU instance with its own logger capture; freed on drop.
pub struct Instance<'a> {
    /// The FMU it belongs to.
    pub fmu: &'a Fmu,
    c: sys::fmi2Component,
    capture: Box<Capture>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    freed: bool,
}

// SAFETY: FMI 2.0 lets an instance be called from any thread as long as its calls are
// serialized; `Instance` is not `Sync`, so safe code cannot call it from two threads at once.
unsafe impl Send for Instance<'_> {}

impl Instance<'_> {
    /// The `fmi2Component` handle, for misuse tests that call [`Api`] directly.
    pub fn raw(&self) -> sys::fmi2Component {
        self.c
    }

    /// The messages this instance logged.
    pub fn capture(&self) -> &Capture {
        &self.capture
    }

    /// `fmi2SetupExperiment` without tolerance.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe {
            (self.fmu.api.setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter(&self) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.enter_initialization_mode)(self.c) }
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit(&self) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.exit_initialization_mode)(self.c) }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.terminate)(self.c) }
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.reset)(self.c) }
    }

    /// `fmi2DoStep` with `noSetFMUStatePriorToCurrentPoint = false`.
    pub fn step(&self, t: f64, h: f64) -> sys::fmi2Status {
        // SAFETY: a live instance of this FMU.
        unsafe { (self.fmu.api.do_step)(self.c, t, h, 0) }
    }

    /// `fmi2SetReal`; `vrs` and `values` must have the same length.
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { (self.fmu.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2SetReal` of one variable.
    pub fn set_real(&self, vr: u32, value: f64) -> sys::fmi2Status {
        self.set_reals(&[vr], &[value])
    }

    /// `fmi2SetInteger` of one variable.
    pub fn set_integer(&self, vr: u32, value: i32) -> sys::fmi2Status {
        // SAFETY: both arrays hold one element.
        unsafe { (self.fmu.api.set_integer)(self.c, &vr, 1, &value) }
    }

    /// `fmi2SetBoolean` of one variable.
    pub fn set_boolean(&self, vr: u32, value: bool) -> sys::fmi2Status {
        let value = i32::from(value);
        // SAFETY: both arrays hold one element.
        unsafe { (self.fmu.api.set_boolean)(self.c, &vr, 1, &value) }
    }

    /// `fmi2GetReal` into `out` (as long as `vrs`).
    pub fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { (self.fmu.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// `fmi2GetReal` of one variable.
    pub fn get_real(&self, vr: u32) -> Result<f64, sys::fmi2Status> {
        let mut x = [f64::NAN];
        match self.get_reals(&[vr], &mut x) {
            OK => Ok(x[0]),
            s => Err(s),
        }
    }

    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&self, vr: u32) -> Result<i32, sys::fmi2Status> {
        let mut x = 0;
        // SAFETY: both arrays hold one element.
        match unsafe { (self.fmu.api.get_integer)(self.c, &vr, 1, &mut x) } {
            OK => Ok(x),
            s => Err(s),
        }
    }

    /// `fmi2GetBoolean` of one variable.
    pub fn get_boolean(&self, vr: u32) -> Result<bool, sys::fmi2Status> {
        let mut x = 0;
        // SAFETY: both arrays hold one element.
        match unsafe { (self.fmu.api.get_boolean)(self.c, &vr, 1, &mut x) } {
            OK => Ok(x != 0),
            s => Err(s),
        }
    }

    /// `fmi2GetFMUstate` into a fresh state.
    pub fn get_state(&self) -> Result<State, sys::fmi2Status> {
        let mut state: sys::fmi2FMUstate = null_mut();
        // SAFETY: a writable state slot holding null.
        match unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut state) } {
            OK => Ok(State(state)),
            s => Err(s),
        }
    }

    /// `fmi2SetFMUstate`. A state of another FMU is the FMU's to refuse (misuse tests pass one on
    /// purpose).
    pub fn set_state(&self, state: &State) -> sys::fmi2Status {
        // SAFETY: a live state returned by an FMU.
        unsafe { (self.fmu.api.set_fmu_state)(self.c, state.0) }
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&self, mut state: State) -> sys::fmi2Status {
        // SAFETY: a writable slot holding a live state.
        unsafe { (self.fmu.api.free_fmu_state)(self.c, &mut state.0) }
    }

    /// `fmi2SerializedFMUstateSize` then `fmi2SerializeFMUstate`.
    pub fn serialize(&self, state: &State) -> Result<Vec<u8>, sys::fmi2Status> {
        let mut size = 0usize;
        // SAFETY: a live state and a writable size.
        let s = unsafe { (self.fmu.api.serialized_fmu_state_size)(self.c, state.0, &mut size) };
        if s != OK {
            return Err(s);
        }
        let mut buf = vec![0u8; size];
        // SAFETY: a live state; `buf` holds `size` writable bytes.
        match unsafe {
            (self.fmu.api.serialize_fmu_state)(self.c, state.0, buf.as_mut_ptr().cast(), size)
        } {
            OK => Ok(buf),
            s => Err(s),
        }
    }

    /// `fmi2DeSerializeFMUstate` into a fresh state.
    pub fn deserialize(&self, blob: &[u8]) -> Result<State, sys::fmi2Status> {
        let mut state: sys::fmi2FMUstate = null_mut();
        let ptr = if blob.is_empty() {
            null()
        } else {
            blob.as_ptr().cast()
        };
        // SAFETY: `ptr` is null for an empty blob or points to `blob.len()` readable bytes.
        match unsafe { (self.fmu.api.deserialize_fmu_state)(self.c, ptr, blob.len(), &mut state) } {
            OK => Ok(State(state)),
            s => Err(s),
        }
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> Result<f64, sys::fmi2Status> {
        let mut t = f64::NAN;
        // SAFETY: a writable value.
        match unsafe {
            (self.fmu.api.get_real_status)(
                self.c,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut t,
            )
        } {
            OK => Ok(t),
            s => Err(s),
        }
    }

    /// `fmi2FreeInstance`, now rather than on drop.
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

    /// Whether the last message logged has status `status` and contains every fragment; the
    /// messages are consumed.
    pub fn logged(&self, status: sys::fmi2Status, fragments: &[&str]) -> Result<(), String> {
        let messages = self.capture.take();
        let matches =
            |m: &Message| m.status == status && fragments.iter().all(|f| m.text.contains(f));
        if messages.iter().any(matches) {
            Ok(())
        } else {
            Err(format!(
                "no {} message containing {fragments:?} among {messages:#?}",
                crate::status_name(status)
            ))
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        self.free_now();
    }
}

/// Status of a call that must fail, for assertions: fmi2Error or fmi2Fatal are the only answers
/// FMI 2.0 (section 2.1.3) gives to an illegal call.
pub fn is_failure(status: sys::fmi2Status) -> bool {
    status == ERROR || status == sys::fmi2Status_fmi2Fatal
}
