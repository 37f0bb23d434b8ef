//! FMI 2.0 export glue (co-simulation, and Model Exchange for a model that
//! implements [`Exchange`]), shared by the FMUs of this workspace (the idea
//! of the Reference-FMUs' one shared file of FMI glue, in Rust).
//!
//! A model implements [`Model`]: a parameter set, a variable table, start,
//! advance, a snapshot for its outputs, save and load. The glue gives it
//! everything else, and knows nothing of what the model computes:
//! - [`phase`]: the states of both kinds of instance and the allowed-state
//!   mask of every C function;
//! - [`instance`]: the state machine, get/set through the table
//!   (all-or-nothing, range-checked), input ramps, output derivatives, doStep
//!   with communication-point checks, FMU-state copies and serialization;
//!   [`instance_me`]: the model-exchange calls;
//! - [`ffi`]: the C functions, generic over the model ([`ffi::me`] the
//!   model-exchange ones); all unsafe code of the glue is there and in
//!   [`log`], each block with its SAFETY line, and every call is wrapped in
//!   `catch_unwind`;
//! - [`export_fmi2!`]: the 34 `#[no_mangle]` exports for one model type,
//!   invoked once in the model's cdylib; [`export_fmi2_me!`] instead: those
//!   and the 10 model-exchange ones;
//! - [`vars`]: the table rows and the ModelVariables generated from them.
//!
//! The serialized-state format ([`blob`]), the input [`Ramp`] and
//! [`ParamError`] come from `sim_base`, which the models share with the glue
//! without depending on it.

pub mod exchange;
pub mod ffi;
pub mod fmi3;
pub mod instance;
pub mod instance_me;
pub mod log;
pub mod phase;
pub mod vars;

pub use exchange::{EventUpdate, Exchange};
pub use model_description::{Causality, VarType, Variability};
use model_description::{CoSimulation, DefaultExperiment, Fmu, ModelExchange, Unit};
pub use sim_base::{blob, ParamError, Ramp};
pub use vars::{Access, Var};

use blob::{BlobError, Reader, Writer};

/// An FMU interface: its GUID and the tag derived from it, which marks
/// instances and serialized states (checked on every call, so computed once).
#[derive(Debug)]
pub struct Interface {
    guid: String,
    tag: u64,
}

impl Interface {
    pub fn new(guid: String) -> Interface {
        let tag = blob::fnv1a(guid.as_bytes());
        Interface { guid, tag }
    }

    pub fn guid(&self) -> &str {
        &self.guid
    }

    pub fn tag(&self) -> u64 {
        self.tag
    }
}

/// What the glue needs of a model. The model knows nothing of FMI calls,
/// states or pointers; the glue knows nothing of the model's physics.
pub trait Model: Clone + Sized + 'static {
    /// The parameters; `Default` gives the start values of the table.
    type Config: Clone + Default + 'static;
    /// What outputs read, computed once after each change ([`Model::snapshot`]).
    type Snapshot: Clone + Default + 'static;
    /// Why [`Model::advance`] failed; the glue logs its text.
    type Error: std::fmt::Display;

    /// The variable table, in value-reference order.
    fn vars() -> &'static [Var<Self::Config, Self::Snapshot>];
    /// The interface (GUID of its modelDescription.xml), computed once.
    fn interface() -> &'static Interface;
    /// Name used in log messages when the master gives no instance name.
    const NAME: &'static str;

    /// A model with these parameters, not yet started.
    fn new(cfg: Self::Config) -> Self;
    fn config(&self) -> &Self::Config;
    fn config_mut(&mut self) -> &mut Self::Config;
    /// The experiment tolerance (fmi2SetupExperiment); by default ignored.
    fn set_tolerance(&mut self, _tol: f64) {}

    /// Validates the parameters and starts at t0 (fmi2ExitInitializationMode).
    fn start(&mut self, t0: f64) -> Result<(), ParamError>;
    /// After a successful [`Model::start`]: a warning about the parameters
    /// the model accepted but cannot compute everything for, if any.
    /// fmi2ExitInitializationMode logs it under logStatusWarning and
    /// returns fmi2Warning; the instance is initialized all the same.
    fn start_warning(&self) -> Option<String> {
        None
    }
    fn is_started(&self) -> bool;
    /// Model time (the last completed communication point once started).
    fn t(&self) -> f64;
    /// The inputs for the coming step, one ramp per input slot.
    fn set_inputs(&mut self, inputs: &[Ramp]);
    /// Advances to `t_end`; on failure the model stays at its last good time,
    /// reported by [`Model::t`].
    fn advance(&mut self, t_end: f64) -> Result<(), Self::Error>;

    fn snapshot(&self) -> Self::Snapshot;
    /// Makes `s` the snapshot of now. The default builds a new one; a model
    /// whose snapshot holds shared data can update it in place instead (the
    /// glue refreshes after every step that outputs are read from).
    fn refresh_snapshot(&self, s: &mut Self::Snapshot) {
        *s = self.snapshot();
    }
    /// Every value an output can show is finite.
    fn snapshot_is_finite(s: &Self::Snapshot) -> bool;
    /// Whether the run is still finite after a step (checked by every
    /// doStep, before the master reads anything). The default builds the
    /// snapshot; a model with costly outputs checks its state instead (the
    /// outputs are checked again when read: no NaN is ever returned).
    fn is_finite(&self) -> bool {
        Self::snapshot_is_finite(&self.snapshot())
    }
    /// First time derivative of the output in row `vr`, where the model
    /// knows it (fmi2GetRealOutputDerivatives); `None` otherwise.
    fn output_derivative(s: &Self::Snapshot, vr: usize) -> Option<f64>;

    /// Writes the run's state beyond the parameters (which the glue saves).
    fn save(&self, w: &mut Writer);
    /// The inverse of [`Model::save`], for parameters `cfg`; checks what it reads.
    fn load(cfg: Self::Config, r: &mut Reader) -> Result<Self, BlobError>;

    /// A line for the log category logSolver at fmi2Terminate, if any.
    fn summary(&self) -> Option<String> {
        None
    }
}

/// The modelDescription of model `M` (modelName = modelIdentifier = `name`):
/// the variables from its table, the capabilities and log categories from
/// this glue (variable communication steps, FMU state and its
/// serialization, first-order output derivatives, input ramps when the
/// model has inputs).
pub fn describe<M: Model>(
    name: &'static str,
    description: &'static str,
    units: Vec<Unit>,
    default_experiment: DefaultExperiment,
) -> Fmu {
    Fmu {
        model_name: name,
        description,
        author: "FullCar developers",
        version: env!("CARGO_PKG_VERSION"),
        generation_tool: concat!("fullcar fmu_build ", env!("CARGO_PKG_VERSION")),
        model_exchange: None,
        co_simulation: CoSimulation {
            model_identifier: name,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: vars::n_inputs(M::vars()) > 0,
            max_output_derivative_order: 1,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
        },
        units,
        log_categories: log::LOG_CATEGORIES.to_vec(),
        default_experiment,
        variables: vars::variables(M::vars(), &M::Config::default()),
    }
}

/// [`describe`] for a model that serves Model Exchange too: the
/// ModelExchange element (same modelIdentifier, same binary, FMU state and
/// its serialization), numberOfEventIndicators, and the Derivatives of the
/// table's derivative rows.
///
/// # Panics
/// If the table's derivative rows do not match [`Exchange::N_STATES`] or
/// its indicator rows [`Exchange::N_INDICATORS`] (see [`vars::check_states`]
/// and [`vars::check_indicators`]): a bug of the table, found by any test or
/// `cargo xtask` run that writes the model description.
pub fn describe_exchange<M: Exchange>(
    name: &'static str,
    description: &'static str,
    units: Vec<Unit>,
    default_experiment: DefaultExperiment,
) -> Fmu {
    if let Err(e) = vars::check_states(M::vars(), M::N_STATES)
        .and_then(|()| vars::check_indicators(M::vars(), M::N_INDICATORS))
    {
        panic!("{name}: the variable table does not fit Model Exchange: {e}");
    }
    Fmu {
        model_exchange: Some(ModelExchange {
            model_identifier: name,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            number_of_event_indicators: M::N_INDICATORS,
        }),
        ..describe::<M>(name, description, units, default_experiment)
    }
}

/// Exports the FMI 2.0 common and co-simulation C functions for one model
/// type: `fmi_export::export_fmi2!(MyModel);` once, in the cdylib crate.
/// Each export forwards to the generic function of [`ffi`] of that name.
/// fmi2Instantiate refuses fmi2ModelExchange; a model that implements
/// [`Exchange`] uses [`export_fmi2_me!`] instead.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::__export_fmi2_common!($model, ffi);
    };
}

/// Exports every FMI 2.0 C function, common, co-simulation and model
/// exchange, for a model that implements [`Exchange`]:
/// `fmi_export::export_fmi2_me!(MyModel);` once, in the cdylib crate,
/// instead of [`export_fmi2!`]. fmi2Instantiate then makes either kind of
/// instance; each function refuses the other kind's instances.
#[macro_export]
macro_rules! export_fmi2_me {
    ($model:ty) => {
        $crate::__export_fmi2_common!($model, ffi::me);
        $crate::__export_c!($model, "FMI 2.0";
            fmi2EnterEventMode => ffi::me::enter_event_mode(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2NewDiscreteStates => ffi::me::new_discrete_states(c: $crate::ffi::Component, info: *mut $crate::ffi::me::EventInfoC) -> $crate::ffi::Status;
            fmi2EnterContinuousTimeMode => ffi::me::enter_continuous_time_mode(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2CompletedIntegratorStep => ffi::me::completed_integrator_step(c: $crate::ffi::Component, no_prior: ::std::ffi::c_int, enter_event_mode: *mut ::std::ffi::c_int, terminate: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2SetTime => ffi::me::set_time(c: $crate::ffi::Component, time: f64) -> $crate::ffi::Status;
            fmi2SetContinuousStates => ffi::me::set_continuous_states(c: $crate::ffi::Component, x: *const f64, nx: usize) -> $crate::ffi::Status;
            fmi2GetDerivatives => ffi::me::get_derivatives(c: $crate::ffi::Component, dx: *mut f64, nx: usize) -> $crate::ffi::Status;
            fmi2GetEventIndicators => ffi::me::get_event_indicators(c: $crate::ffi::Component, z: *mut f64, ni: usize) -> $crate::ffi::Status;
            fmi2GetContinuousStates => ffi::me::get_continuous_states(c: $crate::ffi::Component, x: *mut f64, nx: usize) -> $crate::ffi::Status;
            fmi2GetNominalsOfContinuousStates => ffi::me::get_nominals_of_continuous_states(c: $crate::ffi::Component, x: *mut f64, nx: usize) -> $crate::ffi::Status;
        );
    };
}

/// Exports every FMI 3.0 C function (FMI 3.0 fmi3Functions.h, 75 of
/// them) for a model that implements [`Exchange`]:
/// `fmi_export::export_fmi3!(MyModel);` once, in the cdylib crate, next to
/// [`export_fmi2_me!`]: the one binary serves both standards (the symbols
/// differ by prefix). Each export forwards to the generic function of
/// [`fmi3`] of that name; the functions of undeclared capabilities return
/// fmi3Error with a message ([`fmi3::unsupported`]).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__export_c!($model, "FMI 3.0";
            fmi3GetVersion => fmi3::get_version() -> *const ::std::ffi::c_char;
            fmi3SetDebugLogging => fmi3::set_debug_logging(c: $crate::ffi::Component, on: $crate::fmi3::Bool, n: usize, cats: *const *const ::std::ffi::c_char) -> $crate::fmi3::Status;
            fmi3InstantiateModelExchange => fmi3::instantiate_model_exchange(name: *const ::std::ffi::c_char, token: *const ::std::ffi::c_char, res: *const ::std::ffi::c_char, visible: $crate::fmi3::Bool, on: $crate::fmi3::Bool, env: *mut ::std::ffi::c_void, log: Option<$crate::log::LogMessageFn>) -> $crate::ffi::Component;
            fmi3InstantiateCoSimulation => fmi3::instantiate_co_simulation(name: *const ::std::ffi::c_char, token: *const ::std::ffi::c_char, res: *const ::std::ffi::c_char, visible: $crate::fmi3::Bool, on: $crate::fmi3::Bool, event_mode: $crate::fmi3::Bool, early: $crate::fmi3::Bool, req: *const u32, n_req: usize, env: *mut ::std::ffi::c_void, log: Option<$crate::log::LogMessageFn>, update: $crate::fmi3::IntermediateUpdateFn) -> $crate::ffi::Component;
            fmi3InstantiateScheduledExecution => fmi3::unsupported::instantiate_scheduled_execution(name: *const ::std::ffi::c_char, token: *const ::std::ffi::c_char, res: *const ::std::ffi::c_char, visible: $crate::fmi3::Bool, on: $crate::fmi3::Bool, env: *mut ::std::ffi::c_void, log: Option<$crate::log::LogMessageFn>, clock: $crate::fmi3::unsupported::ClockUpdateFn, lock: $crate::fmi3::unsupported::PreemptionFn, unlock: $crate::fmi3::unsupported::PreemptionFn) -> $crate::ffi::Component;
            fmi3FreeInstance => fmi3::free_instance(c: $crate::ffi::Component) -> ();
            fmi3EnterInitializationMode => fmi3::enter_initialization_mode(c: $crate::ffi::Component, tol_defined: $crate::fmi3::Bool, tol: f64, start: f64, stop_defined: $crate::fmi3::Bool, stop: f64) -> $crate::fmi3::Status;
            fmi3ExitInitializationMode => fmi3::exit_initialization_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3EnterEventMode => fmi3::me::enter_event_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3Terminate => fmi3::terminate(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3Reset => fmi3::reset(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3GetFloat32 => fmi3::values::get_float32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut f32, nv: usize) -> $crate::fmi3::Status;
            fmi3GetFloat64 => fmi3::values::get_float64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut f64, nv: usize) -> $crate::fmi3::Status;
            fmi3GetInt8 => fmi3::values::get_int8(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut i8, nv: usize) -> $crate::fmi3::Status;
            fmi3GetUInt8 => fmi3::values::get_uint8(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut u8, nv: usize) -> $crate::fmi3::Status;
            fmi3GetInt16 => fmi3::values::get_int16(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut i16, nv: usize) -> $crate::fmi3::Status;
            fmi3GetUInt16 => fmi3::values::get_uint16(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut u16, nv: usize) -> $crate::fmi3::Status;
            fmi3GetInt32 => fmi3::values::get_int32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut i32, nv: usize) -> $crate::fmi3::Status;
            fmi3GetUInt32 => fmi3::values::get_uint32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut u32, nv: usize) -> $crate::fmi3::Status;
            fmi3GetInt64 => fmi3::values::get_int64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut i64, nv: usize) -> $crate::fmi3::Status;
            fmi3GetUInt64 => fmi3::values::get_uint64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut u64, nv: usize) -> $crate::fmi3::Status;
            fmi3GetBoolean => fmi3::values::get_boolean(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut $crate::fmi3::Bool, nv: usize) -> $crate::fmi3::Status;
            fmi3GetString => fmi3::values::get_string(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut *const ::std::ffi::c_char, nv: usize) -> $crate::fmi3::Status;
            fmi3GetBinary => fmi3::values::get_binary(c: $crate::ffi::Component, vr: *const u32, nvr: usize, sizes: *mut usize, v: *mut *const u8, nv: usize) -> $crate::fmi3::Status;
            fmi3GetClock => fmi3::values::get_clock(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *mut $crate::fmi3::Bool) -> $crate::fmi3::Status;
            fmi3SetFloat32 => fmi3::values::set_float32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const f32, nv: usize) -> $crate::fmi3::Status;
            fmi3SetFloat64 => fmi3::values::set_float64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const f64, nv: usize) -> $crate::fmi3::Status;
            fmi3SetInt8 => fmi3::values::set_int8(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const i8, nv: usize) -> $crate::fmi3::Status;
            fmi3SetUInt8 => fmi3::values::set_uint8(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const u8, nv: usize) -> $crate::fmi3::Status;
            fmi3SetInt16 => fmi3::values::set_int16(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const i16, nv: usize) -> $crate::fmi3::Status;
            fmi3SetUInt16 => fmi3::values::set_uint16(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const u16, nv: usize) -> $crate::fmi3::Status;
            fmi3SetInt32 => fmi3::values::set_int32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const i32, nv: usize) -> $crate::fmi3::Status;
            fmi3SetUInt32 => fmi3::values::set_uint32(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const u32, nv: usize) -> $crate::fmi3::Status;
            fmi3SetInt64 => fmi3::values::set_int64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const i64, nv: usize) -> $crate::fmi3::Status;
            fmi3SetUInt64 => fmi3::values::set_uint64(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const u64, nv: usize) -> $crate::fmi3::Status;
            fmi3SetBoolean => fmi3::values::set_boolean(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const $crate::fmi3::Bool, nv: usize) -> $crate::fmi3::Status;
            fmi3SetString => fmi3::values::set_string(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const *const ::std::ffi::c_char, nv: usize) -> $crate::fmi3::Status;
            fmi3SetBinary => fmi3::values::set_binary(c: $crate::ffi::Component, vr: *const u32, nvr: usize, sizes: *const usize, v: *const *const u8, nv: usize) -> $crate::fmi3::Status;
            fmi3SetClock => fmi3::values::set_clock(c: $crate::ffi::Component, vr: *const u32, nvr: usize, v: *const $crate::fmi3::Bool) -> $crate::fmi3::Status;
            fmi3GetNumberOfVariableDependencies => fmi3::unsupported::get_number_of_variable_dependencies(c: $crate::ffi::Component, vr: u32, n: *mut usize) -> $crate::fmi3::Status;
            fmi3GetVariableDependencies => fmi3::unsupported::get_variable_dependencies(c: $crate::ffi::Component, dep: u32, ei_dep: *mut usize, ind: *mut u32, ei_ind: *mut usize, kinds: *mut ::std::ffi::c_int, n: usize) -> $crate::fmi3::Status;
            fmi3GetFMUState => fmi3::get_fmu_state(c: $crate::ffi::Component, s: *mut $crate::ffi::FmuState) -> $crate::fmi3::Status;
            fmi3SetFMUState => fmi3::set_fmu_state(c: $crate::ffi::Component, s: $crate::ffi::FmuState) -> $crate::fmi3::Status;
            fmi3FreeFMUState => fmi3::free_fmu_state(c: $crate::ffi::Component, s: *mut $crate::ffi::FmuState) -> $crate::fmi3::Status;
            fmi3SerializedFMUStateSize => fmi3::serialized_fmu_state_size(c: $crate::ffi::Component, s: $crate::ffi::FmuState, size: *mut usize) -> $crate::fmi3::Status;
            fmi3SerializeFMUState => fmi3::serialize_fmu_state(c: $crate::ffi::Component, s: $crate::ffi::FmuState, bytes: *mut u8, size: usize) -> $crate::fmi3::Status;
            fmi3DeserializeFMUState => fmi3::deserialize_fmu_state(c: $crate::ffi::Component, bytes: *const u8, size: usize, s: *mut $crate::ffi::FmuState) -> $crate::fmi3::Status;
            fmi3GetDirectionalDerivative => fmi3::unsupported::get_directional_derivative(c: $crate::ffi::Component, u: *const u32, nu: usize, k: *const u32, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) -> $crate::fmi3::Status;
            fmi3GetAdjointDerivative => fmi3::unsupported::get_adjoint_derivative(c: $crate::ffi::Component, u: *const u32, nu: usize, k: *const u32, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) -> $crate::fmi3::Status;
            fmi3EnterConfigurationMode => fmi3::unsupported::enter_configuration_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3ExitConfigurationMode => fmi3::unsupported::exit_configuration_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3GetIntervalDecimal => fmi3::unsupported::get_interval_decimal(c: $crate::ffi::Component, vr: *const u32, nvr: usize, iv: *mut f64, q: *mut ::std::ffi::c_int) -> $crate::fmi3::Status;
            fmi3GetIntervalFraction => fmi3::unsupported::get_interval_fraction(c: $crate::ffi::Component, vr: *const u32, nvr: usize, cn: *mut u64, rs: *mut u64, q: *mut ::std::ffi::c_int) -> $crate::fmi3::Status;
            fmi3GetShiftDecimal => fmi3::unsupported::get_shift_decimal(c: $crate::ffi::Component, vr: *const u32, nvr: usize, sh: *mut f64) -> $crate::fmi3::Status;
            fmi3GetShiftFraction => fmi3::unsupported::get_shift_fraction(c: $crate::ffi::Component, vr: *const u32, nvr: usize, cn: *mut u64, rs: *mut u64) -> $crate::fmi3::Status;
            fmi3SetIntervalDecimal => fmi3::unsupported::set_interval_decimal(c: $crate::ffi::Component, vr: *const u32, nvr: usize, iv: *const f64) -> $crate::fmi3::Status;
            fmi3SetIntervalFraction => fmi3::unsupported::set_interval_fraction(c: $crate::ffi::Component, vr: *const u32, nvr: usize, cn: *const u64, rs: *const u64) -> $crate::fmi3::Status;
            fmi3SetShiftDecimal => fmi3::unsupported::set_shift_decimal(c: $crate::ffi::Component, vr: *const u32, nvr: usize, sh: *const f64) -> $crate::fmi3::Status;
            fmi3SetShiftFraction => fmi3::unsupported::set_shift_fraction(c: $crate::ffi::Component, vr: *const u32, nvr: usize, cn: *const u64, rs: *const u64) -> $crate::fmi3::Status;
            fmi3EvaluateDiscreteStates => fmi3::unsupported::evaluate_discrete_states(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3UpdateDiscreteStates => fmi3::me::update_discrete_states(c: $crate::ffi::Component, need: *mut $crate::fmi3::Bool, term: *mut $crate::fmi3::Bool, nom: *mut $crate::fmi3::Bool, val: *mut $crate::fmi3::Bool, next_def: *mut $crate::fmi3::Bool, next: *mut f64) -> $crate::fmi3::Status;
            fmi3EnterContinuousTimeMode => fmi3::me::enter_continuous_time_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3CompletedIntegratorStep => fmi3::me::completed_integrator_step(c: $crate::ffi::Component, no_prior: $crate::fmi3::Bool, event: *mut $crate::fmi3::Bool, term: *mut $crate::fmi3::Bool) -> $crate::fmi3::Status;
            fmi3SetTime => fmi3::me::set_time(c: $crate::ffi::Component, t: f64) -> $crate::fmi3::Status;
            fmi3SetContinuousStates => fmi3::me::set_continuous_states(c: $crate::ffi::Component, x: *const f64, nx: usize) -> $crate::fmi3::Status;
            fmi3GetContinuousStateDerivatives => fmi3::me::get_continuous_state_derivatives(c: $crate::ffi::Component, dx: *mut f64, nx: usize) -> $crate::fmi3::Status;
            fmi3GetEventIndicators => fmi3::me::get_event_indicators(c: $crate::ffi::Component, z: *mut f64, nz: usize) -> $crate::fmi3::Status;
            fmi3GetContinuousStates => fmi3::me::get_continuous_states(c: $crate::ffi::Component, x: *mut f64, nx: usize) -> $crate::fmi3::Status;
            fmi3GetNominalsOfContinuousStates => fmi3::me::get_nominals_of_continuous_states(c: $crate::ffi::Component, x: *mut f64, nx: usize) -> $crate::fmi3::Status;
            fmi3GetNumberOfEventIndicators => fmi3::me::get_number_of_event_indicators(c: $crate::ffi::Component, n: *mut usize) -> $crate::fmi3::Status;
            fmi3GetNumberOfContinuousStates => fmi3::me::get_number_of_continuous_states(c: $crate::ffi::Component, n: *mut usize) -> $crate::fmi3::Status;
            fmi3EnterStepMode => fmi3::cs::enter_step_mode(c: $crate::ffi::Component) -> $crate::fmi3::Status;
            fmi3GetOutputDerivatives => fmi3::cs::get_output_derivatives(c: $crate::ffi::Component, vr: *const u32, nvr: usize, orders: *const i32, v: *mut f64, nv: usize) -> $crate::fmi3::Status;
            fmi3DoStep => fmi3::cs::do_step(c: $crate::ffi::Component, t: f64, h: f64, no_prior: $crate::fmi3::Bool, event: *mut $crate::fmi3::Bool, term: *mut $crate::fmi3::Bool, early: *mut $crate::fmi3::Bool, last: *mut f64) -> $crate::fmi3::Status;
            fmi3ActivateModelPartition => fmi3::unsupported::activate_model_partition(c: $crate::ffi::Component, clock: u32, t: f64) -> $crate::fmi3::Status;
        );
    };
}

/// The common and co-simulation exports, with fmi2Instantiate from the
/// module `$inst` of [`ffi`] (`ffi` refuses Model Exchange, `ffi::me`
/// serves it).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_common {
    ($model:ty, $($inst:ident)::+) => {
        $crate::__export_c!($model, "FMI 2.0";
            fmi2GetTypesPlatform => ffi::get_types_platform() -> *const ::std::ffi::c_char;
            fmi2GetVersion => ffi::get_version() -> *const ::std::ffi::c_char;
            fmi2SetDebugLogging => ffi::set_debug_logging(c: $crate::ffi::Component, on: ::std::ffi::c_int, n: usize, cats: *const *const ::std::ffi::c_char) -> $crate::ffi::Status;
            fmi2Instantiate => $($inst)::+::instantiate(name: *const ::std::ffi::c_char, ty: ::std::ffi::c_int, guid: *const ::std::ffi::c_char, res: *const ::std::ffi::c_char, f: *const $crate::log::CallbackFunctions, visible: ::std::ffi::c_int, on: ::std::ffi::c_int) -> $crate::ffi::Component;
            fmi2FreeInstance => ffi::free_instance(c: $crate::ffi::Component) -> ();
            fmi2SetupExperiment => ffi::setup_experiment(c: $crate::ffi::Component, tol_defined: ::std::ffi::c_int, tol: f64, start: f64, stop_defined: ::std::ffi::c_int, stop: f64) -> $crate::ffi::Status;
            fmi2EnterInitializationMode => ffi::enter_initialization_mode(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2ExitInitializationMode => ffi::exit_initialization_mode(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2Terminate => ffi::terminate(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2Reset => ffi::reset(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2GetReal => ffi::get_real(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *mut f64) -> $crate::ffi::Status;
            fmi2GetInteger => ffi::get_integer(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2GetBoolean => ffi::get_boolean(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2GetString => ffi::get_string(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *mut *const ::std::ffi::c_char) -> $crate::ffi::Status;
            fmi2SetReal => ffi::set_real(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *const f64) -> $crate::ffi::Status;
            fmi2SetInteger => ffi::set_integer(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *const ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2SetBoolean => ffi::set_boolean(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *const ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2SetString => ffi::set_string(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, v: *const *const ::std::ffi::c_char) -> $crate::ffi::Status;
            fmi2GetFMUstate => ffi::get_fmu_state(c: $crate::ffi::Component, s: *mut $crate::ffi::FmuState) -> $crate::ffi::Status;
            fmi2SetFMUstate => ffi::set_fmu_state(c: $crate::ffi::Component, s: $crate::ffi::FmuState) -> $crate::ffi::Status;
            fmi2FreeFMUstate => ffi::free_fmu_state(c: $crate::ffi::Component, s: *mut $crate::ffi::FmuState) -> $crate::ffi::Status;
            fmi2SerializedFMUstateSize => ffi::serialized_fmu_state_size(c: $crate::ffi::Component, s: $crate::ffi::FmuState, size: *mut usize) -> $crate::ffi::Status;
            fmi2SerializeFMUstate => ffi::serialize_fmu_state(c: $crate::ffi::Component, s: $crate::ffi::FmuState, bytes: *mut ::std::ffi::c_char, size: usize) -> $crate::ffi::Status;
            fmi2DeSerializeFMUstate => ffi::deserialize_fmu_state(c: $crate::ffi::Component, bytes: *const ::std::ffi::c_char, size: usize, s: *mut $crate::ffi::FmuState) -> $crate::ffi::Status;
            fmi2GetDirectionalDerivative => ffi::get_directional_derivative(c: $crate::ffi::Component, u: *const ::std::ffi::c_uint, nu: usize, k: *const ::std::ffi::c_uint, nk: usize, dk: *const f64, du: *mut f64) -> $crate::ffi::Status;
            fmi2SetRealInputDerivatives => ffi::set_real_input_derivatives(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, order: *const ::std::ffi::c_int, v: *const f64) -> $crate::ffi::Status;
            fmi2GetRealOutputDerivatives => ffi::get_real_output_derivatives(c: $crate::ffi::Component, vr: *const ::std::ffi::c_uint, nvr: usize, order: *const ::std::ffi::c_int, v: *mut f64) -> $crate::ffi::Status;
            fmi2DoStep => ffi::do_step(c: $crate::ffi::Component, t: f64, h: f64, no_prior: ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2CancelStep => ffi::cancel_step(c: $crate::ffi::Component) -> $crate::ffi::Status;
            fmi2GetStatus => ffi::get_status(c: $crate::ffi::Component, kind: ::std::ffi::c_int, v: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2GetRealStatus => ffi::get_real_status(c: $crate::ffi::Component, kind: ::std::ffi::c_int, v: *mut f64) -> $crate::ffi::Status;
            fmi2GetIntegerStatus => ffi::get_integer_status(c: $crate::ffi::Component, kind: ::std::ffi::c_int, v: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2GetBooleanStatus => ffi::get_boolean_status(c: $crate::ffi::Component, kind: ::std::ffi::c_int, v: *mut ::std::ffi::c_int) -> $crate::ffi::Status;
            fmi2GetStringStatus => ffi::get_string_status(c: $crate::ffi::Component, kind: ::std::ffi::c_int, v: *mut *const ::std::ffi::c_char) -> $crate::ffi::Status;
        );
    };
}

/// The expansion of [`export_fmi2!`], [`export_fmi2_me!`] and
/// [`export_fmi3!`]: one `#[no_mangle]` forwarder each, to the function at
/// that path of this crate.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_c {
    ($model:ty, $standard:literal; $($c_name:ident => $($glue:ident)::+($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        $(
            #[doc = concat!($standard, " function of the same name.")]
            ///
            /// # Safety
            /// Called by an FMI master with the arguments the standard
            /// prescribes for this function; the glue checks NULL pointers,
            /// value references and the state machine.
            #[no_mangle]
            pub unsafe extern "C" fn $c_name($($arg: $ty),*) -> $ret {
                $crate::$($glue)::+::<$model>($($arg),*)
            }
        )*
    };
}
