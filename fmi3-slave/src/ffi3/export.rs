//! [`export_fmu3!`](crate::export_fmu3): the `#[no_mangle]` functions of fmi3Functions.h
//! over this module's generic functions.

/// Expands to every function of fmi3Functions.h for model `$m`: the Co-Simulation ones
/// over [`crate::ffi3`], the rest (Model Exchange, Scheduled Execution, event mode,
/// clocks, derivatives, configuration mode) as logged `fmi3Error`s. Use once, in the
/// model's FMI 3.0 `cdylib` crate.
#[macro_export]
macro_rules! export_fmu3 {
    ($m:ty) => {
        #[allow(non_snake_case, clippy::too_many_arguments)]
        mod __fmi3_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::ffi3::*;
            type M = $m;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                get_version()
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_debug_logging`, which this forwards to.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_debug_logging::<M>(c, on, n, cats) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_refused`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _logging: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { instantiate_refused::<M>("fmi3InstantiateModelExchange", "ModelExchange", env, log) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_co_simulation`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                res: fmi3String,
                visible: fmi3Boolean,
                logging: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required: *const fmi3ValueReference,
                n_required: usize,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
                update: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe {
                    instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible,
                        logging,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        env,
                        log,
                        update,
                    )
                }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_refused`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _logging: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
                _clock_update: Option<fmi3ClockUpdateCallback>,
                _lock: Option<fmi3PreemptionCallback>,
                _unlock: Option<fmi3PreemptionCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe {
                    instantiate_refused::<M>("fmi3InstantiateScheduledExecution", "ScheduledExecution", env, log)
                }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::free_instance`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_instance::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::enter_initialization_mode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                tol_defined: fmi3Boolean,
                tol: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::exit_initialization_mode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { exit_initialization_mode::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::terminate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { terminate::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::reset`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { reset::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_float64`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_float64::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_int32`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_int32::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_boolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_string`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3String,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_string::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_float64`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_float64::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_int32`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_int32::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_boolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_string`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3String,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_string::<M>(c, vr, nvr, v, nv) }
            }
            $crate::__fmi3_no_variable!(M, get, fmi3GetFloat32, "Float32", fmi3Float32);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt8, "Int8", fmi3Int8);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt8, "UInt8", fmi3UInt8);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt16, "Int16", fmi3Int16);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt16, "UInt16", fmi3UInt16);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt32, "UInt32", fmi3UInt32);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt64, "Int64", fmi3Int64);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt64, "UInt64", fmi3UInt64);
            $crate::__fmi3_no_variable!(M, set, fmi3SetFloat32, "Float32", fmi3Float32);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt8, "Int8", fmi3Int8);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt8, "UInt8", fmi3UInt8);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt16, "Int16", fmi3Int16);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt16, "UInt16", fmi3UInt16);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt32, "UInt32", fmi3UInt32);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt64, "Int64", fmi3Int64);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt64, "UInt64", fmi3UInt64);
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _v: *mut fmi3Binary,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3GetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _v: *const fmi3Binary,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3SetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *mut fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3GetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *const fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3SetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_number_of_variable_dependencies`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                n: *mut usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_number_of_variable_dependencies(c, vr, n) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_variable_dependencies`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                elem_dep: *mut usize,
                indep: *mut fmi3ValueReference,
                elem_indep: *mut usize,
                kinds: *mut fmi3DependencyKind,
                n: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_variable_dependencies(c, vr, elem_dep, indep, elem_indep, kinds, n) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::free_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::serialized_fmu_state_size`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { serialized_fmu_state_size::<M>(c, s, size) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::serialize_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                buf: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { serialize_fmu_state::<M>(c, s, buf, size) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::deserialize_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                buf: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::do_step`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                no_prior: fmi3Boolean,
                event: *mut fmi3Boolean,
                term: *mut fmi3Boolean,
                early: *mut fmi3Boolean,
                last: *mut fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { do_step::<M>(c, t, h, no_prior, event, term, early, last) }
            }

            const DERIV: &str = "providesDirectionalDerivatives=\"false\" and providesAdjointDerivatives=\"false\"";
            const EVENT: &str = "hasEventMode=\"false\": this FMU has no event mode";
            const CLOCKS: &str = "this FMU has no clocks";
            const CONFIG: &str = "this FMU has no structural parameters (no configuration mode)";
            const ME: &str = "this is a Co-Simulation FMU only (no <ModelExchange> element)";
            const SE: &str = "this is a Co-Simulation FMU only (no <ScheduledExecution> element)";

            $crate::__fmi3_unsupported!(M, fmi3EnterEventMode, EVENT, ());
            $crate::__fmi3_unsupported!(M, fmi3EnterStepMode, EVENT, ());
            $crate::__fmi3_unsupported!(M, fmi3EvaluateDiscreteStates, EVENT, ());
            $crate::__fmi3_unsupported!(
                M, fmi3UpdateDiscreteStates, EVENT,
                (_a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _c3: *mut fmi3Boolean, _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _f: *mut fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetDirectionalDerivative, DERIV,
                (_u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize, _o: *mut fmi3Float64, _no: usize)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetAdjointDerivative, DERIV,
                (_u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize, _o: *mut fmi3Float64, _no: usize)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetOutputDerivatives, "maxOutputDerivativeOrder=\"0\"",
                (_vr: *const fmi3ValueReference, _n: usize, _o: *const fmi3Int32, _v: *mut fmi3Float64, _nv: usize)
            );
            $crate::__fmi3_unsupported!(M, fmi3EnterConfigurationMode, CONFIG, ());
            $crate::__fmi3_unsupported!(M, fmi3ExitConfigurationMode, CONFIG, ());
            $crate::__fmi3_unsupported!(
                M, fmi3GetIntervalDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _i: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetIntervalFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(M, fmi3ActivateModelPartition, SE, (_clock: fmi3ValueReference, _t: fmi3Float64));
            $crate::__fmi3_unsupported!(M, fmi3EnterContinuousTimeMode, ME, ());
            $crate::__fmi3_unsupported!(
                M, fmi3CompletedIntegratorStep, ME,
                (_no_prior: fmi3Boolean, _enter: *mut fmi3Boolean, _term: *mut fmi3Boolean)
            );
            $crate::__fmi3_unsupported!(M, fmi3SetTime, ME, (_t: fmi3Float64));
            $crate::__fmi3_unsupported!(M, fmi3SetContinuousStates, ME, (_x: *const fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetContinuousStateDerivatives, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetEventIndicators, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetContinuousStates, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNominalsOfContinuousStates, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNumberOfEventIndicators, ME, (_n: *mut usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNumberOfContinuousStates, ME, (_n: *mut usize));
        }
    };
}

/// One export of a function this FMU does not provide (see [`export_fmu3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($m:ty, $name:ident, $why:expr, ($($arg:ident: $t:ty),*)) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::unsupported`: `c` is NULL or a live instance.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: $crate::ffi3::fmi3Instance $(, $arg: $t)*) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's instance, unchanged (the callee's contract).
            unsafe { $crate::ffi3::unsupported::<$m>(c, stringify!($name), $why) }
        }
    };
}

/// One getter or setter of a type without variables (see [`export_fmu3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_variable {
    ($m:ty, get, $name:ident, $ty:expr, $t:ty) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *mut $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
    ($m:ty, set, $name:ident, $ty:expr, $t:ty) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *const $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
}
