//! [`export_fmi2!`](crate::export_fmi2): the exported symbols, each a thin `extern "C"` shell
//! over the generic function of [`abi`](crate::abi) with the same arguments.

/// Exports every FMI 2.0 common and Co-Simulation function for the model type `$model` (which
/// implements [`Model`](crate::Model)), under the C names and with exactly the signatures of
/// [`fmi2_sys`](crate::sys), and defines `pub const FUNCTIONS: Fmi2Functions` listing them,
/// for a master in the same process. Invoke it once per binary (the symbols are global), in
/// the module that should hold the functions:
///
/// ```ignore
/// fmi2_export::export_fmi2!(MyModel);
/// ```
///
/// A [`ContinuousModel`](crate::ContinuousModel) also exports the Model Exchange functions, and
/// `pub const ME_FUNCTIONS: Fmi2ModelExchangeFunctions`:
///
/// ```ignore
/// fmi2_export::export_fmi2!(MyModel, model_exchange);
/// ```
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty, model_exchange) => {
        $crate::export_fmi2!($model);
        $crate::__export_fmi2_model_exchange! { $model;
            fmi2EnterEventMode = enter_event_mode(c: $crate::sys::fmi2Component);
            fmi2NewDiscreteStates = new_discrete_states(
                c: $crate::sys::fmi2Component,
                event_info: *mut $crate::sys::fmi2EventInfo,
            );
            fmi2EnterContinuousTimeMode = enter_continuous_time_mode(c: $crate::sys::fmi2Component);
            fmi2CompletedIntegratorStep = completed_integrator_step(
                c: $crate::sys::fmi2Component,
                no_set_fmu_state_prior_to_current_point: $crate::sys::fmi2Boolean,
                enter_event_mode: *mut $crate::sys::fmi2Boolean,
                terminate_simulation: *mut $crate::sys::fmi2Boolean,
            );
            fmi2SetTime = set_time(c: $crate::sys::fmi2Component, time: $crate::sys::fmi2Real);
            fmi2SetContinuousStates = set_continuous_states(
                c: $crate::sys::fmi2Component,
                x: *const $crate::sys::fmi2Real,
                nx: usize,
            );
            fmi2GetDerivatives = get_derivatives(
                c: $crate::sys::fmi2Component,
                derivatives: *mut $crate::sys::fmi2Real,
                nx: usize,
            );
            fmi2GetEventIndicators = get_event_indicators(
                c: $crate::sys::fmi2Component,
                event_indicators: *mut $crate::sys::fmi2Real,
                ni: usize,
            );
            fmi2GetContinuousStates = get_continuous_states(
                c: $crate::sys::fmi2Component,
                x: *mut $crate::sys::fmi2Real,
                nx: usize,
            );
            fmi2GetNominalsOfContinuousStates = get_nominals_of_continuous_states(
                c: $crate::sys::fmi2Component,
                x_nominal: *mut $crate::sys::fmi2Real,
                nx: usize,
            );
        }
        const _: () = assert!(
            <$model as $crate::Model>::MODEL_EXCHANGE,
            "a model exported with model_exchange must set Model::MODEL_EXCHANGE = true"
        );
    };
    ($model:ty) => {
        /// `fmi2GetTypesPlatform` of FMI 2.0.
        ///
        /// # Safety
        /// None needed; `unsafe` as every FMI function pointer type.
        #[allow(non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::abi::get_types_platform()
        }

        /// `fmi2GetVersion` of FMI 2.0.
        ///
        /// # Safety
        /// None needed; `unsafe` as every FMI function pointer type.
        #[allow(non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::abi::get_version()
        }

        $crate::__export_fmi2_functions! { $model;
            fmi2SetDebugLogging = set_debug_logging(
                c: $crate::sys::fmi2Component,
                logging_on: $crate::sys::fmi2Boolean,
                n_categories: usize,
                categories: *const $crate::sys::fmi2String,
            ) -> $crate::sys::fmi2Status;
            fmi2Instantiate = instantiate(
                instance_name: $crate::sys::fmi2String,
                fmu_type: $crate::sys::fmi2Type,
                fmu_guid: $crate::sys::fmi2String,
                fmu_resource_location: $crate::sys::fmi2String,
                functions: *const $crate::sys::fmi2CallbackFunctions,
                visible: $crate::sys::fmi2Boolean,
                logging_on: $crate::sys::fmi2Boolean,
            ) -> $crate::sys::fmi2Component;
            fmi2FreeInstance = free_instance(c: $crate::sys::fmi2Component);
            fmi2SetupExperiment = setup_experiment(
                c: $crate::sys::fmi2Component,
                tolerance_defined: $crate::sys::fmi2Boolean,
                tolerance: $crate::sys::fmi2Real,
                start_time: $crate::sys::fmi2Real,
                stop_time_defined: $crate::sys::fmi2Boolean,
                stop_time: $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2EnterInitializationMode = enter_initialization_mode(
                c: $crate::sys::fmi2Component,
            ) -> $crate::sys::fmi2Status;
            fmi2ExitInitializationMode = exit_initialization_mode(
                c: $crate::sys::fmi2Component,
            ) -> $crate::sys::fmi2Status;
            fmi2Terminate = terminate(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2Reset = reset(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2GetReal = get_real(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2GetInteger = get_integer(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::sys::fmi2Integer,
            ) -> $crate::sys::fmi2Status;
            fmi2GetBoolean = get_boolean(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::sys::fmi2Boolean,
            ) -> $crate::sys::fmi2Status;
            fmi2GetString = get_string(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::sys::fmi2String,
            ) -> $crate::sys::fmi2Status;
            fmi2SetReal = set_real(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2SetInteger = set_integer(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::sys::fmi2Integer,
            ) -> $crate::sys::fmi2Status;
            fmi2SetBoolean = set_boolean(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::sys::fmi2Boolean,
            ) -> $crate::sys::fmi2Status;
            fmi2SetString = set_string(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::sys::fmi2String,
            ) -> $crate::sys::fmi2Status;
            fmi2GetFMUstate = get_fmu_state(
                c: $crate::sys::fmi2Component,
                state: *mut $crate::sys::fmi2FMUstate,
            ) -> $crate::sys::fmi2Status;
            fmi2SetFMUstate = set_fmu_state(
                c: $crate::sys::fmi2Component,
                state: $crate::sys::fmi2FMUstate,
            ) -> $crate::sys::fmi2Status;
            fmi2FreeFMUstate = free_fmu_state(
                c: $crate::sys::fmi2Component,
                state: *mut $crate::sys::fmi2FMUstate,
            ) -> $crate::sys::fmi2Status;
            fmi2SerializedFMUstateSize = serialized_fmu_state_size(
                c: $crate::sys::fmi2Component,
                state: $crate::sys::fmi2FMUstate,
                size: *mut usize,
            ) -> $crate::sys::fmi2Status;
            fmi2SerializeFMUstate = serialize_fmu_state(
                c: $crate::sys::fmi2Component,
                state: $crate::sys::fmi2FMUstate,
                bytes: *mut $crate::sys::fmi2Byte,
                size: usize,
            ) -> $crate::sys::fmi2Status;
            fmi2DeSerializeFMUstate = deserialize_fmu_state(
                c: $crate::sys::fmi2Component,
                bytes: *const $crate::sys::fmi2Byte,
                size: usize,
                state: *mut $crate::sys::fmi2FMUstate,
            ) -> $crate::sys::fmi2Status;
            fmi2GetDirectionalDerivative = get_directional_derivative(
                c: $crate::sys::fmi2Component,
                unknown: *const $crate::sys::fmi2ValueReference,
                n_unknown: usize,
                known: *const $crate::sys::fmi2ValueReference,
                n_known: usize,
                dv_known: *const $crate::sys::fmi2Real,
                dv_unknown: *mut $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2SetRealInputDerivatives = set_real_input_derivatives(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::sys::fmi2Integer,
                value: *const $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2GetRealOutputDerivatives = get_real_output_derivatives(
                c: $crate::sys::fmi2Component,
                vr: *const $crate::sys::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::sys::fmi2Integer,
                value: *mut $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2DoStep = do_step(
                c: $crate::sys::fmi2Component,
                current_communication_point: $crate::sys::fmi2Real,
                communication_step_size: $crate::sys::fmi2Real,
                no_set_fmu_state_prior_to_current_point: $crate::sys::fmi2Boolean,
            ) -> $crate::sys::fmi2Status;
            fmi2CancelStep = cancel_step(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2GetStatus = get_status(
                c: $crate::sys::fmi2Component,
                kind: $crate::sys::fmi2StatusKind,
                value: *mut $crate::sys::fmi2Status,
            ) -> $crate::sys::fmi2Status;
            fmi2GetRealStatus = get_real_status(
                c: $crate::sys::fmi2Component,
                kind: $crate::sys::fmi2StatusKind,
                value: *mut $crate::sys::fmi2Real,
            ) -> $crate::sys::fmi2Status;
            fmi2GetIntegerStatus = get_integer_status(
                c: $crate::sys::fmi2Component,
                kind: $crate::sys::fmi2StatusKind,
                value: *mut $crate::sys::fmi2Integer,
            ) -> $crate::sys::fmi2Status;
            fmi2GetBooleanStatus = get_boolean_status(
                c: $crate::sys::fmi2Component,
                kind: $crate::sys::fmi2StatusKind,
                value: *mut $crate::sys::fmi2Boolean,
            ) -> $crate::sys::fmi2Status;
            fmi2GetStringStatus = get_string_status(
                c: $crate::sys::fmi2Component,
                kind: $crate::sys::fmi2StatusKind,
                value: *mut $crate::sys::fmi2String,
            ) -> $crate::sys::fmi2Status;
        }
    };
}

/// The part of [`export_fmi2!`] that repeats: one shell per `C name = generic function(args)`,
/// then the table of all of them.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_functions {
    ($model:ty; $($cname:ident = $fname:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("`", stringify!($cname), "` of FMI 2.0, for the model.")]
            ///
            /// # Safety
            /// The FMI 2.0 contract of this function (see `fmi2_export::abi`).
            #[allow(non_snake_case)]
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $cname($($arg: $ty),*) $(-> $ret)? {
                unsafe { $crate::abi::$fname::<$model>($($arg),*) }
            }
        )*

        /// Every exported function, for a master in the same process.
        pub const FUNCTIONS: $crate::sys::Fmi2Functions = $crate::sys::Fmi2Functions {
            fmi2GetTypesPlatform,
            fmi2GetVersion,
            $($cname,)*
        };
    };
}

/// The Model Exchange shells of [`export_fmi2!`](crate::export_fmi2) and `ME_FUNCTIONS`.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_model_exchange {
    ($model:ty; $($cname:ident = $fname:ident($($arg:ident: $ty:ty),* $(,)?);)*) => {
        $(
            #[doc = concat!("`", stringify!($cname), "` of FMI 2.0 (Model Exchange), for the model.")]
            ///
            /// # Safety
            /// The FMI 2.0 contract of this function (see `fmi2_export::abi`).
            #[allow(non_snake_case)]
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $cname($($arg: $ty),*) -> $crate::sys::fmi2Status {
                unsafe { $crate::abi::exchange::$fname::<$model>($($arg),*) }
            }
        )*

        /// Every exported Model Exchange function, for a master in the same process.
        pub const ME_FUNCTIONS: $crate::sys::Fmi2ModelExchangeFunctions =
            $crate::sys::Fmi2ModelExchangeFunctions { $($cname,)* };
    };
}
