//! `export_fmi3!`: the exported fmi3 symbols of one FMU, emitted by `export_fmu!` beside the fmi2
//! ones, and the drift test of its FMI 3.0 model description.

/// Exports the FMI 3.0 co-simulation API over a [`Model`](crate::Model) type; `export_fmu!`
/// invokes it, so an FMU crate does not.
#[doc(hidden)]
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        #[allow(non_snake_case, missing_docs, clippy::missing_safety_doc, clippy::too_many_arguments)]
        mod __fmi3_exports {
            use super::*;
            use $crate::__private::fmi3 as b;
            use $crate::__private::sys3 as sys;
            use ::std::ffi::c_void;
            type M = $model;
            type Vr = *const sys::fmi3ValueReference;
            type Log = Option<$crate::__private::Callback3>;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                b::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: sys::fmi3Instance, on: u8, n: usize, cats: *const sys::fmi3String,
            ) -> sys::fmi3Status {
                unsafe { b::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: sys::fmi3String, token: sys::fmi3String, res: sys::fmi3String, visible: u8, log_on: u8,
                event_mode_used: u8, early_return_allowed: u8, required: Vr, n_required: usize,
                env: sys::fmi3InstanceEnvironment, log: Log, intermediate: *const c_void,
            ) -> sys::fmi3Instance {
                unsafe {
                    b::instantiate_co_simulation::<M>(
                        name, token, res, visible, log_on, event_mode_used, early_return_allowed, required,
                        n_required, env, log, intermediate,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: sys::fmi3String, token: sys::fmi3String, res: sys::fmi3String, visible: u8, log_on: u8,
                env: sys::fmi3InstanceEnvironment, log: Log,
            ) -> sys::fmi3Instance {
                unsafe { b::instantiate_model_exchange::<M>(name, token, res, visible, log_on, env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: sys::fmi3String, _token: sys::fmi3String, _res: sys::fmi3String, _visible: u8, _log_on: u8,
                env: sys::fmi3InstanceEnvironment, log: Log, _clock_update: *const c_void,
                _lock: *const c_void, _unlock: *const c_void,
            ) -> sys::fmi3Instance {
                unsafe { b::instantiate_scheduled_execution::<M>(env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: sys::fmi3Instance) {
                unsafe { b::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: sys::fmi3Instance, tol_defined: u8, tol: f64, start: f64, stop_defined: u8, stop: f64,
            ) -> sys::fmi3Status {
                unsafe { b::enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::enter_event_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *mut f64, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::get_float64::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *mut i32, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::get_int32::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *mut u8, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::get_boolean::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *mut sys::fmi3String, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::get_string::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *const f64, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::set_float64::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *const i32, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::set_int32::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *const u8, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::set_boolean::<M>(c, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                c: sys::fmi3Instance, vr: Vr, n: usize, v: *const sys::fmi3String, nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::set_string::<M>(c, vr, n, v, nv) }
            }
            $crate::__fmi3_no_variable_of_type! {
                get: fmi3GetFloat32 Float32 f32, fmi3GetInt8 Int8 i8, fmi3GetUInt8 UInt8 u8, fmi3GetInt16 Int16 i16,
                fmi3GetUInt16 UInt16 u16, fmi3GetUInt32 UInt32 u32, fmi3GetInt64 Int64 i64, fmi3GetUInt64 UInt64 u64;
                set: fmi3SetFloat32 Float32 f32, fmi3SetInt8 Int8 i8, fmi3SetUInt8 UInt8 u8, fmi3SetInt16 Int16 i16,
                fmi3SetUInt16 UInt16 u16, fmi3SetUInt32 UInt32 u32, fmi3SetInt64 Int64 i64, fmi3SetUInt64 UInt64 u64
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: sys::fmi3Instance, vr: Vr, n: usize, _sizes: *mut usize, _v: *mut sys::fmi3Binary, _nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, "fmi3GetBinary", b::GET, "Binary", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: sys::fmi3Instance, vr: Vr, n: usize, _sizes: *const usize, _v: *const sys::fmi3Binary, _nv: usize,
            ) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, "fmi3SetBinary", b::SET, "Binary", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: sys::fmi3Instance, vr: Vr, n: usize, _v: *mut u8) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, "fmi3GetClock", b::GET, "Clock", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: sys::fmi3Instance, vr: Vr, n: usize, _v: *const u8) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, "fmi3SetClock", b::SET, "Clock", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: sys::fmi3Instance, s: *mut sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { b::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: sys::fmi3Instance, s: sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { b::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: sys::fmi3Instance, s: *mut sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { b::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: sys::fmi3Instance, s: sys::fmi3FMUState, size: *mut usize,
            ) -> sys::fmi3Status {
                unsafe { b::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: sys::fmi3Instance, s: sys::fmi3FMUState, buf: *mut sys::fmi3Byte, size: usize,
            ) -> sys::fmi3Status {
                unsafe { b::serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: sys::fmi3Instance, buf: *const sys::fmi3Byte, size: usize, s: *mut sys::fmi3FMUState,
            ) -> sys::fmi3Status {
                unsafe { b::deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::enter_step_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: sys::fmi3Instance, t: f64, h: f64, no_prior: u8, event: *mut u8, terminate: *mut u8,
                early: *mut u8, last: *mut f64,
            ) -> sys::fmi3Status {
                unsafe { b::do_step::<M>(c, t, h, no_prior, event, terminate, early, last) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: sys::fmi3Instance, need_update: *mut u8, terminate: *mut u8, nominals: *mut u8,
                values: *mut u8, next_defined: *mut u8, next: *mut f64,
            ) -> sys::fmi3Status {
                unsafe { b::update_discrete_states::<M>(c, need_update, terminate, nominals, values, next_defined, next) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { b::enter_continuous_time_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: sys::fmi3Instance, _no_prior: u8, enter_event: *mut u8, terminate: *mut u8,
            ) -> sys::fmi3Status {
                unsafe { b::completed_integrator_step::<M>(c, enter_event, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: sys::fmi3Instance, t: f64) -> sys::fmi3Status {
                unsafe { b::set_time::<M>(c, t) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: sys::fmi3Instance, x: *const f64, n: usize) -> sys::fmi3Status {
                unsafe { b::set_continuous_states::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: sys::fmi3Instance, dx: *mut f64, n: usize) -> sys::fmi3Status {
                unsafe { b::get_continuous_state_derivatives::<M>(c, dx, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: sys::fmi3Instance, z: *mut f64, n: usize) -> sys::fmi3Status {
                unsafe { b::get_event_indicators::<M>(c, z, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: sys::fmi3Instance, x: *mut f64, n: usize) -> sys::fmi3Status {
                unsafe { b::get_continuous_states::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: sys::fmi3Instance, x: *mut f64, n: usize) -> sys::fmi3Status {
                unsafe { b::get_nominals_of_continuous_states::<M>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: sys::fmi3Instance, n: *mut usize) -> sys::fmi3Status {
                unsafe { b::get_number_of_event_indicators::<M>(c, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: sys::fmi3Instance, n: *mut usize) -> sys::fmi3Status {
                unsafe { b::get_number_of_continuous_states::<M>(c, n) }
            }
            $crate::__fmi3_unsupported! {
                fmi3GetNumberOfVariableDependencies(_vr: u32, _n: *mut usize)
                    "per-element dependencies are not provided (providesPerElementDependencies=false)";
                fmi3GetVariableDependencies(_vr: u32, _ed: *mut usize, _i: *mut u32, _ei: *mut usize, _k: *mut u32, _n: usize)
                    "per-element dependencies are not provided (providesPerElementDependencies=false)";
                fmi3GetDirectionalDerivative(_u: Vr, _nu: usize, _k: Vr, _nk: usize, _s: *const f64, _ns: usize, _d: *mut f64, _nd: usize)
                    "directional derivatives are not provided (providesDirectionalDerivatives=false)";
                fmi3GetAdjointDerivative(_u: Vr, _nu: usize, _k: Vr, _nk: usize, _s: *const f64, _ns: usize, _d: *mut f64, _nd: usize)
                    "adjoint derivatives are not provided (providesAdjointDerivatives=false)";
                fmi3EnterConfigurationMode() "this FMU has no structural parameters";
                fmi3ExitConfigurationMode() "this FMU has no structural parameters";
                fmi3GetIntervalDecimal(_vr: Vr, _n: usize, _i: *mut f64, _q: *mut u32) "this FMU has no clocks";
                fmi3GetIntervalFraction(_vr: Vr, _n: usize, _counters: *mut u64, _r: *mut u64, _q: *mut u32) "this FMU has no clocks";
                fmi3GetShiftDecimal(_vr: Vr, _n: usize, _s: *mut f64) "this FMU has no clocks";
                fmi3GetShiftFraction(_vr: Vr, _n: usize, _counters: *mut u64, _r: *mut u64) "this FMU has no clocks";
                fmi3SetIntervalDecimal(_vr: Vr, _n: usize, _i: *const f64) "this FMU has no clocks";
                fmi3SetIntervalFraction(_vr: Vr, _n: usize, _counters: *const u64, _r: *const u64) "this FMU has no clocks";
                fmi3SetShiftDecimal(_vr: Vr, _n: usize, _s: *const f64) "this FMU has no clocks";
                fmi3SetShiftFraction(_vr: Vr, _n: usize, _counters: *const u64, _r: *const u64) "this FMU has no clocks";
                fmi3EvaluateDiscreteStates() "discrete states are not evaluated apart (providesEvaluateDiscreteStates=false)";
                fmi3GetOutputDerivatives(_vr: Vr, _n: usize, _o: *const i32, _v: *mut f64, _nv: usize)
                    "output derivatives are not provided (maxOutputDerivativeOrder=0)";
                fmi3ActivateModelPartition(_clock: u32, _t: f64) "this FMU does not offer Scheduled Execution";
            }
        }

        #[cfg(test)]
        mod __fmi3_model_description {
            use super::*;

            /// The FMI 3.0 model description kept in `modelDescription/fmi3/` is the one derived
            /// from the variable table (`FMI_BLESS=1` writes it).
            #[test]
            fn fmi3_model_description() {
                $crate::assert_kept_model_description3::<$model>(env!("CARGO_MANIFEST_DIR"));
            }
        }
    };
}

/// The get and set functions of the types no variable of an FMU has.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_variable_of_type {
    (get: $($g:ident $gt:ident $gty:ty),*; set: $($s:ident $st:ident $sty:ty),*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $g(c: sys::fmi3Instance, vr: Vr, n: usize, _v: *mut $gty, _nv: usize) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, stringify!($g), b::GET, stringify!($gt), vr, n) }
            }
        )*
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $s(c: sys::fmi3Instance, vr: Vr, n: usize, _v: *const $sty, _nv: usize) -> sys::fmi3Status {
                unsafe { b::no_variable_of_type::<M>(c, stringify!($s), b::SET, stringify!($st), vr, n) }
            }
        )*
    };
}

/// The functions an FMU does not support, each with the reason its message gives.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*) $reason:literal;)*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(c: sys::fmi3Instance, $($arg: $ty),*) -> sys::fmi3Status {
                unsafe { b::unsupported::<M>(c, stringify!($name), $reason) }
            }
        )*
    };
}
