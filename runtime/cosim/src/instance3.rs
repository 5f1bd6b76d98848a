//! FMI 3.0 co-simulation instances created with this library's own log callback.
//!
//! The `fmi` crate's FMI 3.0 instances panic inside an `extern "C"` function when an FMU logs or
//! returns a status outside `fmi3Status`, and give the FMU no instance environment. An
//! [`Instance3`] is made through the same binding (the `fmi` crate's `dlopen` of the library,
//! [`fmi::fmi3::binding::Fmi3Binding`]) with the callback `log_message`, whose instance
//! environment is the instance's name: any status is accepted and the message reaches the `log`
//! facade as an FMI 2.0 instance's does (`crate::instance::deliver`).
//!
//! The FMI 3.0 co-simulation state machine, as the master drives it (FMI 3.0, section 4.2):
//! `fmi3InstantiateCoSimulation` -> Instantiated -> `fmi3EnterInitializationMode` -> `fmi3ExitInitializationMode`
//! -> Step Mode, or Event Mode when the instance was made with `eventModeUsed`. In Step Mode a
//! get after a set needs `fmi3DoStep` in between, so a component the master reads after setting
//! its inputs (an output that depends on them at the same instant, see [`crate::master`]) is
//! made with `eventModeUsed` and does that in Event Mode, at the communication points where it
//! is read so: `fmi3EnterEventMode` (not at the first point, where it is in Event Mode
//! already), set, get, `fmi3UpdateDiscreteStates` until no discrete state needs an update,
//! `fmi3EnterStepMode`, then `fmi3DoStep`. Every other component is made without Event Mode and
//! never leaves Step Mode. Booleans go through a byte buffer, so a
//! value other than 0 or 1 written by an FMU is read as true rather than as an invalid `bool`.

use std::ffi::{CStr, CString, c_char};
use std::path::Path;

use fmi::fmi3::binding::{self, Fmi3Binding};

use crate::component::{Called, Component, Failed};
use crate::instance::{EventInfo, InstantiateFailure, deliver, not_exported, same_length};

/// Most `fmi3UpdateDiscreteStates` calls at one instant before the master gives up: an FMU
/// that keeps asking for another update iterates forever (FMI 3.0 leaves the bound to the
/// importer).
const MAX_DISCRETE_UPDATES: usize = 100;

/// Opens the library at `path` through the `fmi` crate's FMI 3.0 binding (`dlopen` with
/// `RTLD_LAZY | RTLD_LOCAL`), with the dynamic loader's message on failure. The loader calls it
/// only after checking the archive and the library's ELF headers.
pub(crate) fn open(path: &Path) -> Result<Fmi3Binding, String> {
    // SAFETY: opening a library runs its constructors; the loader opens only libraries of an
    // FMU whose archive and ELF headers it checked, as it does for FMI 2.0 through the `fmi`
    // crate's importer, and FMI 3.0 binaries are meant to be loaded this way.
    unsafe { Fmi3Binding::new(path) }.map_err(|e| e.to_string())
}

/// The log callback given to every FMI 3.0 instance. `environment` is the instance's name (a
/// NUL-terminated string kept alive by the instance). Never unwinds ([`deliver`]).
unsafe extern "C" fn log_message(
    environment: binding::fmi3InstanceEnvironment,
    status: binding::fmi3Status,
    category: binding::fmi3String,
    message: binding::fmi3String,
) {
    let text = |p: *const c_char| -> String {
        if p.is_null() {
            return String::new();
        }
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the call
        // (FMI 3.0, fmi3LogMessageCallback), and `p` was checked to be non-null.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    };
    let _ = category;
    let message = text(message);
    // The instance environment is the instance's name: every instance of this module passes
    // the pointer of its own `CString`, which lives until after fmi3FreeInstance, and FMI 3.0
    // hands it back unchanged.
    let name = text(environment as *const c_char);
    deliver(&name, log_level(status), &message);
}

/// The log level of a message of status `status`, as for FMI 2.0 messages.
fn log_level(status: binding::fmi3Status) -> (log::Level, String) {
    match status {
        binding::fmi3Status_fmi3OK => (log::Level::Info, String::new()),
        binding::fmi3Status_fmi3Warning => (log::Level::Warn, String::new()),
        binding::fmi3Status_fmi3Discard => (log::Level::Trace, String::new()),
        binding::fmi3Status_fmi3Error | binding::fmi3Status_fmi3Fatal => {
            (log::Level::Error, String::new())
        }
        _ => (
            log::Level::Warn,
            " (logged with a status outside fmi3Status)".into(),
        ),
    }
}

/// Maps a status returned by the FMU function `call`; OK and Warning succeed.
#[inline]
fn status(call: &'static str, raw: binding::fmi3Status) -> Called {
    match raw {
        binding::fmi3Status_fmi3OK | binding::fmi3Status_fmi3Warning => Ok(()),
        _ => Err(Failed {
            call,
            status: status_name(raw),
        }),
    }
}

#[cold]
fn status_name(raw: binding::fmi3Status) -> &'static str {
    match raw {
        binding::fmi3Status_fmi3OK => "fmi3OK",
        binding::fmi3Status_fmi3Warning => "fmi3Warning",
        binding::fmi3Status_fmi3Discard => "fmi3Discard",
        binding::fmi3Status_fmi3Error => "fmi3Error",
        binding::fmi3Status_fmi3Fatal => "fmi3Fatal",
        _ => "a status outside fmi3Status",
    }
}

/// The status [`same_length`] reports for FMI 3.0 calls.
const ERROR: &str = "fmi3Error";

/// One FMI 3.0 co-simulation instance; `fmi3FreeInstance` runs on drop.
pub struct Instance3 {
    /// Boxed: its table of every function is large, and the hot ones are in `hot`.
    binding: Box<Fmi3Binding>,
    instance: binding::fmi3Instance,
    hot: Hot,
    /// `eventModeUsed` of `fmi3InstantiateCoSimulation`: the instance exchanges in Event Mode.
    event_mode: bool,
    /// In Event Mode now (after `fmi3ExitInitializationMode` with Event Mode, or
    /// [`Component::begin_exchange`]).
    in_event_mode: bool,
    /// Bytes of the last Boolean get or set.
    booleans: Vec<u8>,
    /// The instance name.
    name: String,
    /// The instance name once more, NUL-terminated: the instance environment of the log
    /// callback, on the heap, so that it does not move while the FMU holds the pointer.
    _environment: CString,
}

/// The functions called at every communication point, taken from the binding once, as in
/// [`crate::instance`]; `None` where the library does not export one (`fmi3DoStep` of a Model
/// Exchange library, say).
struct Hot {
    get_float64: binding::fmi3GetFloat64TYPE,
    set_float64: binding::fmi3SetFloat64TYPE,
    do_step: binding::fmi3DoStepTYPE,
    enter_event_mode: binding::fmi3EnterEventModeTYPE,
    update_discrete_states: binding::fmi3UpdateDiscreteStatesTYPE,
    enter_step_mode: binding::fmi3EnterStepModeTYPE,
}

impl Hot {
    fn of(binding: &Fmi3Binding) -> Hot {
        Hot {
            get_float64: binding.fmi3GetFloat64.as_ref().ok().copied(),
            set_float64: binding.fmi3SetFloat64.as_ref().ok().copied(),
            do_step: binding.fmi3DoStep.as_ref().ok().copied(),
            enter_event_mode: binding.fmi3EnterEventMode.as_ref().ok().copied(),
            update_discrete_states: binding.fmi3UpdateDiscreteStates.as_ref().ok().copied(),
            enter_step_mode: binding.fmi3EnterStepMode.as_ref().ok().copied(),
        }
    }
}

impl std::fmt::Debug for Instance3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance3")
            .field("name", &self.name)
            .field("event_mode", &self.event_mode)
            .finish_non_exhaustive()
    }
}

impl Instance3 {
    /// Calls `fmi3InstantiateCoSimulation` through `binding`, whose library exports every
    /// function this type calls (the loader checks that before it hands a binding out).
    /// `resource_path` is the absolute path of `resources/` with a trailing separator.
    /// `event_mode`: `None` instantiates for Model Exchange (`fmi3InstantiateModelExchange`,
    /// for [`crate::me`]), `Some(eventModeUsed)` for co-simulation.
    pub(crate) fn new(
        binding: Fmi3Binding,
        name: &str,
        token: &str,
        resource_path: &str,
        logging_on: bool,
        event_mode: Option<bool>,
    ) -> Result<Instance3, InstantiateFailure> {
        let c = |s: &str| CString::new(s).map_err(|_| InstantiateFailure::Nul);
        let (c_name, c_token, c_resources) = (c(name)?, c(token)?, c(resource_path)?);
        let environment = c_name.as_ptr() as binding::fmi3InstanceEnvironment;
        // SAFETY: the strings are NUL-terminated and outlive the call; `environment` points to
        // the heap buffer of `c_name`, kept in the returned instance until after
        // fmi3FreeInstance (moving a `CString` does not move its buffer); no
        // intermediate variables are requested (null pointer, count 0); the binding exports
        // the instantiate function called (checked by the loader for the interface asked).
        let instance = unsafe {
            match event_mode {
                Some(event_mode) => binding.fmi3InstantiateCoSimulation(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    c_resources.as_ptr(),
                    false,
                    logging_on,
                    event_mode,
                    false,
                    std::ptr::null(),
                    0,
                    environment,
                    Some(log_message),
                    None,
                ),
                None => binding.fmi3InstantiateModelExchange(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    c_resources.as_ptr(),
                    false,
                    logging_on,
                    environment,
                    Some(log_message),
                ),
            }
        };
        if instance.is_null() {
            return Err(InstantiateFailure::Null);
        }
        Ok(Instance3 {
            hot: Hot::of(&binding),
            binding: Box::new(binding),
            instance,
            event_mode: event_mode.unwrap_or(false),
            in_event_mode: false,
            booleans: Vec::new(),
            name: name.to_owned(),
            _environment: c_name,
        })
    }

    /// `fmi3UpdateDiscreteStates` until no discrete state needs another update, then
    /// `fmi3EnterStepMode`.
    fn leave_event_mode(&mut self) -> Called {
        const CALL: &str = "fmi3UpdateDiscreteStates";
        let Some(update) = self.hot.update_discrete_states else {
            return not_exported(CALL);
        };
        let Some(enter_step_mode) = self.hot.enter_step_mode else {
            return not_exported("fmi3EnterStepMode");
        };
        for _ in 0..MAX_DISCRETE_UPDATES {
            let (mut again, mut terminate, mut nominals, mut values, mut defined) =
                (0u8, 0u8, 0u8, 0u8, 0u8);
            let mut next_time = 0.0;
            let flag = |b: &mut u8| b as *mut u8 as *mut bool;
            // SAFETY: every out-argument points to a local that outlives the call (a byte in
            // place of an `fmi3Boolean`, so that any value the FMU writes is read as a byte);
            // `update` is this binding's fmi3UpdateDiscreteStates and `instance` a live
            // instance of it.
            status(CALL, unsafe {
                update(
                    self.instance,
                    flag(&mut again),
                    flag(&mut terminate),
                    flag(&mut nominals),
                    flag(&mut values),
                    flag(&mut defined),
                    &mut next_time,
                )
            })?;
            if terminate != 0 {
                return Err(Failed {
                    call: CALL,
                    status: "terminateSimulation = true",
                });
            }
            if again == 0 {
                self.in_event_mode = false;
                // SAFETY: `enter_step_mode` is this binding's fmi3EnterStepMode and `instance`
                // a live instance of it.
                return status("fmi3EnterStepMode", unsafe {
                    enter_step_mode(self.instance)
                });
            }
        }
        Err(Failed {
            call: CALL,
            status: "discreteStatesNeedUpdate = true after 100 calls",
        })
    }
}

/// The Model Exchange functions (FMI 3.0, section 3.2), for an instance made for Model Exchange
/// (`event_mode` `None` in `Instance3::new`): the loader hands such a binding out only when
/// it exports all of them. Slices are passed with their lengths, which [`crate::me`] makes the
/// FMU's counts. Booleans come back through bytes, as in `leave_event_mode`.
impl crate::me::MeCalls for Instance3 {
    const UPDATE_DISCRETE_STATES: &'static str = "fmi3UpdateDiscreteStates";
    const GET_CONTINUOUS_STATES: &'static str = "fmi3GetContinuousStates";
    const GET_DERIVATIVES: &'static str = "fmi3GetContinuousStateDerivatives";
    const COMPLETED_INTEGRATOR_STEP: &'static str = "fmi3CompletedIntegratorStep";

    /// `fmi3EnterEventMode` (FMI 3.0: no arguments).
    fn enter_event_mode(&mut self) -> Called {
        // SAFETY: `instance` is live.
        status("fmi3EnterEventMode", unsafe {
            self.binding.fmi3EnterEventMode(self.instance)
        })
    }

    /// `fmi3UpdateDiscreteStates`; fills `info`.
    fn update_discrete_states(&mut self, info: &mut EventInfo) -> Called {
        let (mut again, mut terminate, mut nominals, mut values, mut defined) =
            (0u8, 0u8, 0u8, 0u8, 0u8);
        let mut next_time = 0.0;
        let flag = |b: &mut u8| b as *mut u8 as *mut bool;
        // SAFETY: every out-argument points to a local that outlives the call (a byte in place
        // of an `fmi3Boolean`); `instance` is live.
        let result = status(Self::UPDATE_DISCRETE_STATES, unsafe {
            self.binding.fmi3UpdateDiscreteStates(
                self.instance,
                flag(&mut again),
                flag(&mut terminate),
                flag(&mut nominals),
                flag(&mut values),
                flag(&mut defined),
                &mut next_time,
            )
        });
        *info = EventInfo {
            new_discrete_states_needed: again != 0,
            terminate_simulation: terminate != 0,
            nominals_changed: nominals != 0,
            values_changed: values != 0,
            next_event_time: (defined != 0).then_some(next_time),
        };
        result
    }

    /// `fmi3EnterContinuousTimeMode`.
    fn enter_continuous_time_mode(&mut self) -> Called {
        // SAFETY: `instance` is live.
        status("fmi3EnterContinuousTimeMode", unsafe {
            self.binding.fmi3EnterContinuousTimeMode(self.instance)
        })
    }

    /// `fmi3CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`: whether the FMU
    /// asks for Event Mode (a step event) and whether it asks to terminate.
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), Failed> {
        let (mut enter, mut terminate) = (0u8, 0u8);
        let flag = |b: &mut u8| b as *mut u8 as *mut bool;
        // SAFETY: both out-pointers point at live bytes; `instance` is live.
        status(Self::COMPLETED_INTEGRATOR_STEP, unsafe {
            self.binding.fmi3CompletedIntegratorStep(
                self.instance,
                true,
                flag(&mut enter),
                flag(&mut terminate),
            )
        })?;
        Ok((enter != 0, terminate != 0))
    }

    /// `fmi3SetTime`.
    fn set_time(&mut self, time: f64) -> Called {
        // SAFETY: `instance` is live.
        status("fmi3SetTime", unsafe {
            self.binding.fmi3SetTime(self.instance, time)
        })
    }

    /// `fmi3SetContinuousStates` with `x.len()` states.
    fn set_continuous_states(&mut self, x: &[f64]) -> Called {
        // SAFETY: `x` holds `x.len()` elements; `instance` is live.
        status("fmi3SetContinuousStates", unsafe {
            self.binding
                .fmi3SetContinuousStates(self.instance, x.as_ptr(), x.len())
        })
    }

    /// `fmi3GetContinuousStates` into `x`.
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Called {
        // SAFETY: `x` holds `x.len()` writable elements; `instance` is live.
        status(Self::GET_CONTINUOUS_STATES, unsafe {
            self.binding
                .fmi3GetContinuousStates(self.instance, x.as_mut_ptr(), x.len())
        })
    }

    /// `fmi3GetContinuousStateDerivatives` into `dx`.
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Called {
        // SAFETY: `dx` holds `dx.len()` writable elements; `instance` is live.
        status(Self::GET_DERIVATIVES, unsafe {
            self.binding
                .fmi3GetContinuousStateDerivatives(self.instance, dx.as_mut_ptr(), dx.len())
        })
    }

    /// `fmi3GetEventIndicators` into `z`.
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Called {
        // SAFETY: `z` holds `z.len()` writable elements; `instance` is live.
        status("fmi3GetEventIndicators", unsafe {
            self.binding
                .fmi3GetEventIndicators(self.instance, z.as_mut_ptr(), z.len())
        })
    }

    /// `fmi3GetNominalsOfContinuousStates` into `nominals`.
    fn get_nominals(&mut self, nominals: &mut [f64]) -> Called {
        // SAFETY: `nominals` holds `nominals.len()` writable elements; `instance` is live.
        status("fmi3GetNominalsOfContinuousStates", unsafe {
            self.binding.fmi3GetNominalsOfContinuousStates(
                self.instance,
                nominals.as_mut_ptr(),
                nominals.len(),
            )
        })
    }

    /// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators` (called in
    /// Initialization Mode, which every reading of FMI 3.0 allows), compared with the model
    /// description's counts.
    fn check_numbers(&mut self, nx: usize, nz: usize) -> Called {
        let (mut fmu_nx, mut fmu_nz) = (0usize, 0usize);
        // SAFETY: the out-pointer points at a live local; `instance` is live.
        status("fmi3GetNumberOfContinuousStates", unsafe {
            self.binding
                .fmi3GetNumberOfContinuousStates(self.instance, &mut fmu_nx)
        })?;
        // SAFETY: as above.
        status("fmi3GetNumberOfEventIndicators", unsafe {
            self.binding
                .fmi3GetNumberOfEventIndicators(self.instance, &mut fmu_nz)
        })?;
        let differs = |call| {
            Err(Failed {
                call,
                status: "a number other than the model description's",
            })
        };
        if fmu_nx != nx {
            return differs("fmi3GetNumberOfContinuousStates");
        }
        if fmu_nz != nz {
            return differs("fmi3GetNumberOfEventIndicators");
        }
        Ok(())
    }
}

impl Component for Instance3 {
    fn name(&self) -> &str {
        &self.name
    }

    fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Called {
        // SAFETY: `instance` is a live instance of this binding (freed only on drop).
        status("fmi3EnterInitializationMode", unsafe {
            self.binding.fmi3EnterInitializationMode(
                self.instance,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        })
    }

    fn exit_initialization(&mut self) -> Called {
        // SAFETY: `instance` is live.
        status("fmi3ExitInitializationMode", unsafe {
            self.binding.fmi3ExitInitializationMode(self.instance)
        })?;
        self.in_event_mode = self.event_mode;
        Ok(())
    }

    #[inline]
    fn begin_exchange(&mut self, _t: f64) -> Called {
        if !self.event_mode || self.in_event_mode {
            return Ok(());
        }
        let Some(enter_event_mode) = self.hot.enter_event_mode else {
            return not_exported("fmi3EnterEventMode");
        };
        // SAFETY: `enter_event_mode` is this binding's fmi3EnterEventMode and `instance` a live
        // instance of it.
        status("fmi3EnterEventMode", unsafe {
            enter_event_mode(self.instance)
        })?;
        self.in_event_mode = true;
        Ok(())
    }

    #[inline]
    fn end_exchange(&mut self, _t: f64) -> Called {
        if self.in_event_mode {
            self.leave_event_mode()
        } else {
            Ok(())
        }
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`. Early return is not
    /// allowed (the instance is made with `earlyReturnAllowed = false`); a step that ends
    /// elsewhere than `t + h`, asks for event handling without Event Mode or asks to terminate
    /// is refused.
    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Called {
        const CALL: &str = "fmi3DoStep";
        let (mut event, mut terminate, mut early) = (0u8, 0u8, 0u8);
        let mut last = t;
        let flag = |b: &mut u8| b as *mut u8 as *mut bool;
        let Some(do_step) = self.hot.do_step else {
            return not_exported(CALL);
        };
        // SAFETY: the out-arguments point to locals that outlive the call (bytes in place of
        // `fmi3Boolean`s, as in `leave_event_mode`); `do_step` is this binding's fmi3DoStep and
        // `instance` a live instance of it.
        status(CALL, unsafe {
            do_step(
                self.instance,
                t,
                h,
                true,
                flag(&mut event),
                flag(&mut terminate),
                flag(&mut early),
                &mut last,
            )
        })?;
        let refused = |status| Err(Failed { call: CALL, status });
        if terminate != 0 {
            return refused("terminateSimulation = true");
        }
        if early != 0 {
            return refused("earlyReturn = true, which was not allowed");
        }
        if event != 0 && !self.event_mode {
            return refused("eventHandlingNeeded = true without Event Mode");
        }
        Ok(())
    }

    fn terminate(&mut self) -> Called {
        // SAFETY: `instance` is live.
        status("fmi3Terminate", unsafe {
            self.binding.fmi3Terminate(self.instance)
        })
    }

    fn reset(&mut self) -> Called {
        self.in_event_mode = false;
        // SAFETY: `instance` is live.
        status("fmi3Reset", unsafe {
            self.binding.fmi3Reset(self.instance)
        })
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Called {
        same_length("fmi3GetFloat64", vrs, values, ERROR)?;
        let Some(get_float64) = self.hot.get_float64 else {
            return not_exported("fmi3GetFloat64");
        };
        // SAFETY: both slices hold `vrs.len()` elements (nValues = nValueReferences: scalars),
        // checked above; `get_float64` is this binding's fmi3GetFloat64 and `instance` a live
        // instance of it.
        status("fmi3GetFloat64", unsafe {
            get_float64(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        })
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Called {
        same_length("fmi3GetInt32", vrs, values, ERROR)?;
        // SAFETY: as in `get_real`.
        status("fmi3GetInt32", unsafe {
            self.binding.fmi3GetInt32(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        })
    }

    /// `fmi3GetBoolean` through the instance's byte buffer (it grows on the first call only).
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Called {
        same_length("fmi3GetBoolean", vrs, values, ERROR)?;
        self.booleans.resize(vrs.len(), 0);
        // SAFETY: `vrs` and `booleans` hold `vrs.len()` elements (checked and resized above);
        // the FMU writes one byte per value, read back as bytes; `instance` is live.
        status("fmi3GetBoolean", unsafe {
            self.binding.fmi3GetBoolean(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                self.booleans.as_mut_ptr() as *mut bool,
                vrs.len(),
            )
        })?;
        for (v, &b) in values.iter_mut().zip(&self.booleans) {
            *v = b != 0;
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Called {
        same_length("fmi3SetFloat64", vrs, values, ERROR)?;
        let Some(set_float64) = self.hot.set_float64 else {
            return not_exported("fmi3SetFloat64");
        };
        // SAFETY: as in `get_real`, with `set_float64` this binding's fmi3SetFloat64.
        status("fmi3SetFloat64", unsafe {
            set_float64(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        })
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Called {
        same_length("fmi3SetInt32", vrs, values, ERROR)?;
        // SAFETY: as in `get_real`.
        status("fmi3SetInt32", unsafe {
            self.binding.fmi3SetInt32(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        })
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Called {
        same_length("fmi3SetBoolean", vrs, values, ERROR)?;
        // SAFETY: as in `get_real`; `values` are valid `bool`s.
        status("fmi3SetBoolean", unsafe {
            self.binding.fmi3SetBoolean(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        })
    }

    /// `fmi3SetString` (start values only: it allocates the array of pointers).
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Called {
        same_length("fmi3SetString", vrs, values, ERROR)?;
        let pointers: Vec<*const c_char> = values.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: `vrs` and `pointers` hold `vrs.len()` elements, checked above; each pointer is
        // a NUL-terminated string that `values` keeps alive for the call; `instance` is live.
        status("fmi3SetString", unsafe {
            self.binding.fmi3SetString(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_ptr(),
                pointers.len(),
            )
        })
    }
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        // SAFETY: `instance` came from fmi3InstantiateCoSimulation of this binding and is freed
        // once, here; the log environment (`_environment`) is dropped after this call.
        unsafe { self.binding.fmi3FreeInstance(self.instance) }
    }
}
