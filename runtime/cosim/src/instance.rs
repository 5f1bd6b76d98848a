//! FMI 2.0 co-simulation instances created with this library's own callback functions.
//!
//! The `fmi` crate's instances hand every FMU a logger that aborts the host when an FMU logs
//! with the status `fmi2Pending` or a number outside `fmi2Status` (its Rust callback panics
//! inside an `extern "C"` function). An [`Instance`] is created through the same binding (the
//! `fmi` crate's `dlopen` of the FMU's library) but with the logger of `src/logger.c`, which
//! formats the message and gives it to `fmi_cosim_log`: any status is accepted, and the message
//! reaches the `log` facade as the `fmi` crate's would (target: the instance name, module path
//! [`FMU_MODULE`]), so [`crate::logging`] shows and keeps it. Every call that returns a status
//! maps a number outside the enum to a [`Failed`] that says so instead of panicking.
//!
//! This module, [`crate::instance3`] and the loader's `dlopen` are the library's only FFI.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi::fmi2::binding::{self, Fmi2Binding};

use crate::component::{Called, Component, Failed};

/// Module path under which FMU messages reach the `log` facade.
pub const FMU_MODULE: &str = "logger";

unsafe extern "C" {
    /// The variadic logger of `src/logger.c`.
    fn fmi_cosim_logger(
        environment: binding::fmi2ComponentEnvironment,
        instance: binding::fmi2String,
        status: binding::fmi2Status,
        category: binding::fmi2String,
        message: binding::fmi2String,
        ...
    );
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// Receives each formatted FMU message from `src/logger.c`. Never unwinds ([`deliver`]).
#[unsafe(no_mangle)]
extern "C" fn fmi_cosim_log(
    _environment: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| -> String {
        if p.is_null() {
            return String::new();
        }
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the call
        // (FMI 2.0, fmi2CallbackLogger), and `p` was checked to be non-null.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    };
    let instance = text(instance);
    let message = text(message);
    let _ = category;
    deliver(&instance, log_level(status), &message);
}

/// Hands the message `message` of instance `instance` to the `log` facade at `level`, with
/// `note` appended. Never unwinds: a panic of the installed `log` logger is dropped here.
pub(crate) fn deliver(instance: &str, (level, note): (log::Level, String), message: &str) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{message}{note}"))
                .level(level)
                .module_path(Some(FMU_MODULE))
                .target(instance)
                .build(),
        );
    }));
}

/// The log level of an FMU message of status `status`, and what to add to the message when the
/// status is not one a logger may receive. OK, Warning, Discard, Error and Fatal map as in the
/// `fmi` crate (info, warn, trace, error, error).
fn log_level(status: c_int) -> (log::Level, String) {
    let status = binding::fmi2Status::try_from(status).ok();
    match status {
        Some(binding::fmi2Status_fmi2OK) => (log::Level::Info, String::new()),
        Some(binding::fmi2Status_fmi2Warning) => (log::Level::Warn, String::new()),
        Some(binding::fmi2Status_fmi2Discard) => (log::Level::Trace, String::new()),
        Some(binding::fmi2Status_fmi2Error | binding::fmi2Status_fmi2Fatal) => {
            (log::Level::Error, String::new())
        }
        Some(binding::fmi2Status_fmi2Pending) => {
            (log::Level::Warn, " (logged with status fmi2Pending)".into())
        }
        _ => (
            log::Level::Warn,
            " (logged with a status outside fmi2Status)".into(),
        ),
    }
}

/// Maps a status returned by the FMU function `call`; a number outside the enum is a failure,
/// and so is `fmi2Pending`, which this master (it never runs steps asynchronously) does not
/// accept.
#[inline]
fn status(call: &'static str, raw: binding::fmi2Status) -> Called {
    match raw {
        binding::fmi2Status_fmi2OK | binding::fmi2Status_fmi2Warning => Ok(()),
        _ => Err(Failed {
            call,
            status: status_name(raw),
        }),
    }
}

#[cold]
fn status_name(raw: binding::fmi2Status) -> &'static str {
    match raw {
        binding::fmi2Status_fmi2OK => "fmi2OK",
        binding::fmi2Status_fmi2Warning => "fmi2Warning",
        binding::fmi2Status_fmi2Discard => "fmi2Discard",
        binding::fmi2Status_fmi2Error => "fmi2Error",
        binding::fmi2Status_fmi2Fatal => "fmi2Fatal",
        binding::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "a status outside fmi2Status",
    }
}

/// Which interface of an FMI 2.0 FMU an [`Instance`] was instantiated for (`fmi2Type`); in a
/// scenario `interface = "cs"` or `"me"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
pub enum Interface {
    /// `fmi2CoSimulation`: the FMU integrates itself in `fmi2DoStep`.
    #[serde(rename = "cs")]
    CoSimulation,
    /// `fmi2ModelExchange`: the importer integrates the FMU's states ([`crate::me`]).
    #[serde(rename = "me")]
    ModelExchange,
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventInfo {
    /// `newDiscreteStatesNeeded`: call `fmi2NewDiscreteStates` again.
    pub new_discrete_states_needed: bool,
    /// `terminateSimulation`.
    pub terminate_simulation: bool,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_changed: bool,
    /// `valuesOfContinuousStatesChanged`.
    pub values_changed: bool,
    /// `nextEventTime` when `nextEventTimeDefined`.
    pub next_event_time: Option<f64>,
}

/// One FMI 2.0 instance (co-simulation, or Model Exchange under [`crate::me`]);
/// `fmi2FreeInstance` runs on drop.
pub struct Instance {
    name: String,
    /// Boxed: its table of every function is large, and the hot ones are in `hot`.
    binding: Box<Fmi2Binding>,
    component: binding::fmi2Component,
    hot: Hot,
    /// `fmi2Boolean`s of the last Boolean get or set.
    booleans: Vec<binding::fmi2Boolean>,
    /// The FMU may keep the pointer to its callbacks until `fmi2FreeInstance` (FMI 2.0 lets it):
    /// boxed so that it does not move.
    _callbacks: Box<binding::fmi2CallbackFunctions>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// The functions called at every communication point, taken from the binding once: the
/// binding's own methods check at every call that the library exported the function. `None`
/// where it did not (`fmi2DoStep` of a Model Exchange library).
struct Hot {
    get_real: binding::fmi2GetRealTYPE,
    set_real: binding::fmi2SetRealTYPE,
    do_step: binding::fmi2DoStepTYPE,
}

impl Hot {
    fn of(binding: &Fmi2Binding) -> Hot {
        Hot {
            get_real: binding.fmi2GetReal.as_ref().ok().copied(),
            set_real: binding.fmi2SetReal.as_ref().ok().copied(),
            do_step: binding.fmi2DoStep.as_ref().ok().copied(),
        }
    }
}

/// The failure of a call whose function the library does not export.
#[cold]
pub(crate) fn not_exported(call: &'static str) -> Called {
    Err(Failed {
        call,
        status: "not exported by the library",
    })
}

/// Why [`Instance::new`] failed.
#[derive(Debug)]
pub(crate) enum InstantiateFailure {
    /// A name, GUID or resource location holds a NUL.
    Nul,
    /// `fmi2Instantiate` returned NULL.
    Null,
}

impl Instance {
    /// Calls `fmi2Instantiate` for `interface` through `binding`, whose library exports every
    /// function of that interface this type calls (the loader checks that before it hands a
    /// binding out).
    pub(crate) fn new(
        binding: Fmi2Binding,
        interface: Interface,
        name: &str,
        guid: &str,
        resource_location: &str,
        logging_on: bool,
    ) -> Result<Instance, InstantiateFailure> {
        let c = |s: &str| CString::new(s).map_err(|_| InstantiateFailure::Nul);
        let (c_name, c_guid, c_resources) = (c(name)?, c(guid)?, c(resource_location)?);
        let callbacks = Box::new(binding::fmi2CallbackFunctions {
            logger: Some(fmi_cosim_logger),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        // SAFETY: the strings are NUL-terminated and outlive the call; `callbacks` is boxed and
        // kept in the returned instance until after fmi2FreeInstance, as FMI 2.0 requires; the
        // binding exports fmi2Instantiate (checked by the loader).
        let component = unsafe {
            binding.fmi2Instantiate(
                c_name.as_ptr(),
                match interface {
                    Interface::CoSimulation => binding::fmi2Type_fmi2CoSimulation,
                    Interface::ModelExchange => binding::fmi2Type_fmi2ModelExchange,
                },
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                &*callbacks,
                binding::fmi2False as binding::fmi2Boolean,
                binding::fmi2Boolean::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(InstantiateFailure::Null);
        }
        Ok(Instance {
            name: name.to_owned(),
            hot: Hot::of(&binding),
            binding: Box::new(binding),
            component,
            booleans: Vec::new(),
            _callbacks: callbacks,
        })
    }
}

/// The Model Exchange functions (FMI 2.0, section 3.2), for an instance made with
/// [`Interface::ModelExchange`]: the loader hands such a binding out only when it exports all of
/// them. Slices are passed with their lengths, which [`crate::me`] makes the FMU's counts.
impl crate::me::MeCalls for Instance {
    const UPDATE_DISCRETE_STATES: &'static str = "fmi2NewDiscreteStates";
    const GET_CONTINUOUS_STATES: &'static str = "fmi2GetContinuousStates";
    const GET_DERIVATIVES: &'static str = "fmi2GetDerivatives";
    const COMPLETED_INTEGRATOR_STEP: &'static str = "fmi2CompletedIntegratorStep";

    /// `fmi2EnterEventMode`.
    fn enter_event_mode(&mut self) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2EnterEventMode", unsafe {
            self.binding.fmi2EnterEventMode(self.component)
        })
    }

    /// `fmi2NewDiscreteStates`; fills `info`.
    fn update_discrete_states(&mut self, info: &mut EventInfo) -> Called {
        let mut raw = binding::fmi2EventInfo::default();
        // SAFETY: `raw` is a valid fmi2EventInfo for the FMU to write; `component` is live.
        let result = status(Self::UPDATE_DISCRETE_STATES, unsafe {
            self.binding.fmi2NewDiscreteStates(self.component, &mut raw)
        });
        let yes = |b: binding::fmi2Boolean| b != binding::fmi2False as binding::fmi2Boolean;
        *info = EventInfo {
            new_discrete_states_needed: yes(raw.newDiscreteStatesNeeded),
            terminate_simulation: yes(raw.terminateSimulation),
            nominals_changed: yes(raw.nominalsOfContinuousStatesChanged),
            values_changed: yes(raw.valuesOfContinuousStatesChanged),
            next_event_time: yes(raw.nextEventTimeDefined).then_some(raw.nextEventTime),
        };
        result
    }

    /// `fmi2EnterContinuousTimeMode`.
    fn enter_continuous_time_mode(&mut self) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2EnterContinuousTimeMode", unsafe {
            self.binding.fmi2EnterContinuousTimeMode(self.component)
        })
    }

    /// `fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`: whether the FMU
    /// asks for Event Mode (a step event) and whether it asks to terminate.
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), Failed> {
        let (mut enter, mut terminate) = (0, 0);
        // SAFETY: both out-pointers point at live fmi2Booleans; `component` is live.
        status(Self::COMPLETED_INTEGRATOR_STEP, unsafe {
            self.binding.fmi2CompletedIntegratorStep(
                self.component,
                binding::fmi2True as binding::fmi2Boolean,
                &mut enter,
                &mut terminate,
            )
        })?;
        Ok((enter != 0, terminate != 0))
    }

    /// `fmi2SetTime`.
    fn set_time(&mut self, time: f64) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2SetTime", unsafe {
            self.binding.fmi2SetTime(self.component, time)
        })
    }

    /// `fmi2SetContinuousStates` with `x.len()` states.
    fn set_continuous_states(&mut self, x: &[f64]) -> Called {
        // SAFETY: `x` holds `x.len()` elements; `component` is live.
        status("fmi2SetContinuousStates", unsafe {
            self.binding
                .fmi2SetContinuousStates(self.component, x.as_ptr(), x.len())
        })
    }

    /// `fmi2GetContinuousStates` into `x` (`x.len()` states).
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Called {
        // SAFETY: `x` holds `x.len()` writable elements; `component` is live.
        status(Self::GET_CONTINUOUS_STATES, unsafe {
            self.binding
                .fmi2GetContinuousStates(self.component, x.as_mut_ptr(), x.len())
        })
    }

    /// `fmi2GetDerivatives` into `dx` (`dx.len()` states).
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Called {
        // SAFETY: `dx` holds `dx.len()` writable elements; `component` is live.
        status(Self::GET_DERIVATIVES, unsafe {
            self.binding
                .fmi2GetDerivatives(self.component, dx.as_mut_ptr(), dx.len())
        })
    }

    /// `fmi2GetEventIndicators` into `z` (`z.len()` indicators).
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Called {
        // SAFETY: `z` holds `z.len()` writable elements; `component` is live.
        status("fmi2GetEventIndicators", unsafe {
            self.binding
                .fmi2GetEventIndicators(self.component, z.as_mut_ptr(), z.len())
        })
    }

    /// `fmi2GetNominalsOfContinuousStates` into `nominals`.
    fn get_nominals(&mut self, nominals: &mut [f64]) -> Called {
        // SAFETY: `nominals` holds `nominals.len()` writable elements; `component` is live.
        status("fmi2GetNominalsOfContinuousStates", unsafe {
            self.binding.fmi2GetNominalsOfContinuousStates(
                self.component,
                nominals.as_mut_ptr(),
                nominals.len(),
            )
        })
    }
}

/// Fails `call` with `fmi2Error` when `a` and `b` differ in length (nothing is called).
#[inline]
pub(crate) fn same_length<A, B>(
    call: &'static str,
    a: &[A],
    b: &[B],
    error: &'static str,
) -> Called {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(Failed {
            call,
            status: error,
        })
    }
}

/// The FMI 2.0 Boolean of `b`.
fn fmi2_boolean(b: bool) -> binding::fmi2Boolean {
    binding::fmi2Boolean::from(b)
}

impl Component for Instance {
    fn name(&self) -> &str {
        &self.name
    }

    /// `fmi2SetupExperiment` and `fmi2EnterInitializationMode`.
    fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Called {
        // SAFETY: `component` is a live instance of this binding (freed only on drop).
        status("fmi2SetupExperiment", unsafe {
            self.binding.fmi2SetupExperiment(
                self.component,
                fmi2_boolean(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                fmi2_boolean(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })?;
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2EnterInitializationMode", unsafe {
            self.binding.fmi2EnterInitializationMode(self.component)
        })
    }

    fn exit_initialization(&mut self) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2ExitInitializationMode", unsafe {
            self.binding.fmi2ExitInitializationMode(self.component)
        })
    }

    fn terminate(&mut self) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2Terminate", unsafe {
            self.binding.fmi2Terminate(self.component)
        })
    }

    fn reset(&mut self) -> Called {
        // SAFETY: `component` is a live instance of this binding.
        status("fmi2Reset", unsafe {
            self.binding.fmi2Reset(self.component)
        })
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`: the master never goes back.
    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Called {
        let Some(do_step) = self.hot.do_step else {
            return not_exported("fmi2DoStep");
        };
        // SAFETY: `do_step` is this binding's fmi2DoStep and `component` a live instance of it.
        status("fmi2DoStep", unsafe {
            do_step(self.component, t, h, fmi2_boolean(true))
        })
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Called {
        same_length("fmi2GetReal", vrs, values, ERROR)?;
        let Some(get_real) = self.hot.get_real else {
            return not_exported("fmi2GetReal");
        };
        // SAFETY: both slices hold `vrs.len()` elements, checked above; `get_real` is this
        // binding's fmi2GetReal and `component` a live instance of it.
        status("fmi2GetReal", unsafe {
            get_real(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        })
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Called {
        same_length("fmi2GetInteger", vrs, values, ERROR)?;
        // SAFETY: both slices hold `vrs.len()` elements, checked above; `component` is live.
        status("fmi2GetInteger", unsafe {
            self.binding.fmi2GetInteger(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        })
    }

    /// `fmi2GetBoolean` through a buffer of `fmi2Boolean`s kept in the instance (it grows on
    /// the first call only); any non-zero value is true.
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Called {
        same_length("fmi2GetBoolean", vrs, values, ERROR)?;
        self.booleans.resize(vrs.len(), 0);
        // SAFETY: `vrs` and `booleans` hold `vrs.len()` elements (checked and resized above);
        // `component` is live.
        status("fmi2GetBoolean", unsafe {
            self.binding.fmi2GetBoolean(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.booleans.as_mut_ptr(),
            )
        })?;
        for (v, &b) in values.iter_mut().zip(&self.booleans) {
            *v = b != 0;
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Called {
        same_length("fmi2SetReal", vrs, values, ERROR)?;
        let Some(set_real) = self.hot.set_real else {
            return not_exported("fmi2SetReal");
        };
        // SAFETY: both slices hold `vrs.len()` elements, checked above; `set_real` is this
        // binding's fmi2SetReal and `component` a live instance of it.
        status("fmi2SetReal", unsafe {
            set_real(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Called {
        same_length("fmi2SetInteger", vrs, values, ERROR)?;
        // SAFETY: both slices hold `vrs.len()` elements, checked above; `component` is live.
        status("fmi2SetInteger", unsafe {
            self.binding
                .fmi2SetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    /// `fmi2SetBoolean` through the instance's buffer of `fmi2Boolean`s, as
    /// [`Component::get_boolean`].
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Called {
        same_length("fmi2SetBoolean", vrs, values, ERROR)?;
        self.booleans.clear();
        self.booleans
            .extend(values.iter().map(|&b| fmi2_boolean(b)));
        // SAFETY: `vrs` and `booleans` hold `vrs.len()` elements (checked and filled above);
        // `component` is live.
        status("fmi2SetBoolean", unsafe {
            self.binding.fmi2SetBoolean(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.booleans.as_ptr(),
            )
        })
    }

    /// `fmi2SetString` (start values only: it allocates the array of pointers).
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Called {
        same_length("fmi2SetString", vrs, values, ERROR)?;
        let pointers: Vec<*const c_char> = values.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: `vrs` and `pointers` hold `vrs.len()` elements, checked above; each pointer is
        // a NUL-terminated string that `values` keeps alive for the call; `component` is live.
        status("fmi2SetString", unsafe {
            self.binding
                .fmi2SetString(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr())
        })
    }
}

/// The status [`same_length`] reports for FMI 2.0 calls.
const ERROR: &str = "fmi2Error";

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `component` came from fmi2Instantiate of this binding and is freed once, here;
        // no call can follow (the instance is gone).
        unsafe { self.binding.fmi2FreeInstance(self.component) }
    }
}
