//! `export_fmu!`: the exported fmi2 symbols of one FMU.

/// Exports the FMI 2.0 and the FMI 3.0 APIs (co-simulation, and Model Exchange where the model's
/// [`ModelInfo::model_exchange`](crate::ModelInfo::model_exchange) says so) over a [`Model`](crate::Model) type.
/// Invoke it once, in the FMU crate's `lib.rs`: `fmi2_export::export_fmu!(MyModel);`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::export_fmi3!($model);
        #[allow(non_snake_case, missing_docs, clippy::missing_safety_doc)]
        mod __fmi2_exports {
            use super::*;
            use $crate::__private as b;
            use $crate::__private::sys;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                b::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                b::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: sys::fmi2Component,
                on: sys::fmi2Boolean,
                n: usize,
                cats: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: sys::fmi2String,
                ty: sys::fmi2Type,
                guid: sys::fmi2String,
                res: sys::fmi2String,
                f: *const sys::fmi2CallbackFunctions,
                visible: sys::fmi2Boolean,
                log: sys::fmi2Boolean,
            ) -> sys::fmi2Component {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::instantiate::<M>(name, ty, guid, res, f, visible, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: sys::fmi2Component) {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: sys::fmi2Component,
                tol_defined: sys::fmi2Boolean,
                tol: f64,
                start: f64,
                stop_defined: sys::fmi2Boolean,
                stop: f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::enter_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: sys::fmi2Component) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: sys::fmi2Component) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut i32,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut i32,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const i32,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const i32,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: sys::fmi2Component,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: sys::fmi2Component,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
                size: *mut usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
                buf: *mut sys::fmi2Byte,
                size: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: sys::fmi2Component,
                buf: *const sys::fmi2Byte,
                size: usize,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: sys::fmi2Component,
                _u: *const u32,
                _nu: usize,
                _k: *const u32,
                _nk: usize,
                _dk: *const f64,
                _du: *mut f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_directional_derivative::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: sys::fmi2Component,
                _vr: *const u32,
                _n: usize,
                _order: *const i32,
                _v: *const f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_real_input_derivatives::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: sys::fmi2Component,
                _vr: *const u32,
                _n: usize,
                _order: *const i32,
                _v: *mut f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_real_output_derivatives::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: sys::fmi2Component,
                t: f64,
                h: f64,
                no_prior: sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::do_step::<M>(c, t, h, no_prior) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: sys::fmi2Component) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::cancel_step::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut sys::fmi2Status,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_real_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut i32,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_integer_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_boolean_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_string_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: sys::fmi2Component) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::enter_event_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: sys::fmi2Component,
                info: *mut sys::fmi2EventInfo,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::new_discrete_states::<M>(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::enter_continuous_time_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: sys::fmi2Component,
                _no_prior: sys::fmi2Boolean,
                enter_event: *mut sys::fmi2Boolean,
                terminate: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::completed_integrator_step::<M>(c, enter_event, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(
                c: sys::fmi2Component,
                time: f64,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: sys::fmi2Component,
                x: *const f64,
                nx: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: sys::fmi2Component,
                dx: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_derivatives::<M>(c, dx, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: sys::fmi2Component,
                z: *mut f64,
                ni: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_event_indicators::<M>(c, z, ni) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: sys::fmi2Component,
                x: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: sys::fmi2Component,
                x: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                // SAFETY: the importer keeps FMI 2.0's contract for this function, the contract of the callee.
                unsafe { b::get_nominals_of_continuous_states::<M>(c, x, nx) }
            }
        }
    };
}
