//! The FMI 3.0 C functions, generic over an [`Exchange`] model, on the
//! same [`Instance`] as FMI 2.0's: the state machine, get/set through the
//! table, doStep, the model-exchange calls and FMU states are the ones
//! [`crate::ffi`] serves; this layer only adapts the FMI 3.0 signatures
//! (sized types, `nValues`, output arguments of fmi3DoStep and
//! fmi3UpdateDiscreteStates), its masks ([`allowed3`]), its logger and its
//! rule that an fmi3Error ends in state Terminated.
//! [`crate::export_fmi3!`] exports them under their standard names:
//! - this file: version, logging, instantiation, initialization,
//!   termination and reset, FMU states;
//! - [`values`]: fmi3Get/fmi3Set of every variable type;
//! - [`cs`]: fmi3DoStep, fmi3EnterStepMode, fmi3GetOutputDerivatives;
//! - [`me`]: the model-exchange functions and fmi3UpdateDiscreteStates;
//! - [`unsupported`]: the capabilities these models do not declare
//!   (clocks, configuration mode, scheduled execution, partial derivatives,
//!   variable dependencies), each refused with fmi3Error and a message.
//!
//! # Safety (every `pub unsafe fn` here)
//! The caller is an FMI 3.0 importer and passes what FMI 3.0 prescribes for
//! the function of the same name: an instance from an fmi3Instantiate
//! function of the same model, not yet freed, used from one thread at a
//! time; arrays of at least the stated length; NUL-terminated strings.
//! NULL pointers, foreign instances (FMI 2.0 ones too) and FMU states, and
//! wrong lengths that can be seen are caught.
#![allow(clippy::missing_safety_doc)]

pub mod cs;
pub mod me;
pub mod unsupported;
pub mod values;

use crate::ffi::{self, c_str, call_in, into_component, out_ptr, slice, Component, FmuState};
use crate::instance::{allowed3, FmiError, FmiResult, Instance, Kind, Standard};
use crate::log::{Category, LogMessageFn, Logger, OK};
use crate::{Exchange, Model};
use std::ffi::{c_char, c_void};
use std::panic::catch_unwind;

pub type Status = ffi::Status;
/// fmi3Boolean is C `bool`; read as a byte, so that any value the master
/// passes is defined (non-zero is true).
pub type Bool = u8;

const FMI3: Standard = Standard::Fmi3;

/// [`call_in`] for an FMI 3.0 function that returns fmi3OK when it succeeds.
pub(crate) fn call<M: Model>(
    c: Component,
    func: &str,
    only: Option<Kind>,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> FmiResult,
) -> Status {
    call_in::<M>(FMI3, c, func, only, mask, |h| f(&mut h.inst).map(|()| OK))
}

/// An output argument: NULL is refused, a `bool` is written as 0 or 1.
pub(crate) fn put_bool(p: *mut Bool, arg: &'static str, v: bool) -> FmiResult {
    *out_ptr(p, arg)? = v as Bool;
    Ok(())
}

// ---------------------------------------------------------------- common

pub unsafe fn get_version<M: Model>() -> *const c_char {
    c"3.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    logging_on: Bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> Status {
    const FUNC: &str = "fmi3SetDebugLogging";
    call::<M>(c, FUNC, None, allowed3::SET_DEBUG_LOGGING, |inst| {
        let ptrs = slice(categories, n_categories, "categories")?;
        let names = ptrs
            .iter()
            .map(|&p| c_str(p, "categories[i]"))
            .collect::<FmiResult<Vec<_>>>()?;
        inst.logger
            .set_debug_logging(logging_on != 0, &names)
            .map_err(FmiError::Invalid)
    })
}

/// What the instantiation functions share: the logger (even before the
/// instance exists, so that a refusal is logged), the name and the token.
/// `refuse` is a reason of the caller's to return NULL (arguments of a
/// capability the FMU does not declare).
fn instantiate<M: Exchange>(
    (func, kind): (&str, Kind),
    (instance_name, token): (*const c_char, *const c_char),
    logging_on: Bool,
    (environment, log_message): (*mut c_void, Option<LogMessageFn>),
    refuse: Option<String>,
) -> Component {
    catch_unwind(|| {
        let name = c_str(instance_name, "instanceName").unwrap_or("");
        let logger = Logger::new_fmi3(
            environment,
            log_message,
            if name.is_empty() { M::NAME } else { name },
            logging_on != 0,
        );
        let fail = |msg: String| {
            logger.log(Category::Error, format_args!("{func}: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        match c_str(token, "instantiationToken") {
            Ok(t) if t == M::interface().guid() => {}
            Ok(t) => {
                return fail(format!(
                    "instantiationToken {t} does not match this binary's {}",
                    M::interface().guid()
                ))
            }
            Err(e) => return fail(e.to_string()),
        }
        if let Some(why) = refuse {
            return fail(why);
        }
        let mut inst = match kind {
            Kind::ModelExchange => Instance::<M>::new_exchange(logger),
            Kind::CoSimulation => Instance::<M>::new(logger),
        };
        inst.standard = FMI3;
        into_component(inst)
    })
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe fn instantiate_model_exchange<M: Exchange>(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    logging_on: Bool,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageFn>,
) -> Component {
    instantiate::<M>(
        ("fmi3InstantiateModelExchange", Kind::ModelExchange),
        (instance_name, instantiation_token),
        logging_on,
        (instance_environment, log_message),
        None,
    )
}

/// fmi3IntermediateUpdateCallback; never called (providesIntermediateUpdate
/// = false), so its signature is of no concern here.
pub type IntermediateUpdateFn = Option<unsafe extern "C" fn()>;

/// Event mode and intermediate variables belong to capabilities the FMU
/// does not declare (hasEventMode and providesIntermediateUpdate are
/// false): asking for them is refused. earlyReturnAllowed is harmless (the
/// FMU never returns early) and the callback is never called.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Exchange>(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    logging_on: Bool,
    event_mode_used: Bool,
    _early_return_allowed: Bool,
    _required_intermediate_variables: *const u32,
    n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageFn>,
    _intermediate_update: IntermediateUpdateFn,
) -> Component {
    let refuse = if event_mode_used != 0 {
        Some("eventModeUsed = true, but this FMU has no event mode in co-simulation (hasEventMode = false)".into())
    } else if n_required_intermediate_variables != 0 {
        Some(format!(
            "nRequiredIntermediateVariables = {n_required_intermediate_variables}, but this FMU \
             has no intermediate update (providesIntermediateUpdate = false)"
        ))
    } else {
        None
    };
    instantiate::<M>(
        ("fmi3InstantiateCoSimulation", Kind::CoSimulation),
        (instance_name, instantiation_token),
        logging_on,
        (instance_environment, log_message),
        refuse,
    )
}

pub unsafe fn free_instance<M: Model>(c: Component) {
    ffi::free_in::<M>(FMI3, c)
}

pub unsafe fn enter_initialization_mode<M: Model>(
    c: Component,
    tolerance_defined: Bool,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: Bool,
    stop_time: f64,
) -> Status {
    const FUNC: &str = "fmi3EnterInitializationMode";
    call::<M>(c, FUNC, None, allowed3::ENTER_INIT, |inst| {
        inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )?;
        inst.enter_initialization_mode()
    })
}

/// A model-exchange instance is then in EventMode, a co-simulation one in
/// Step Mode (eventModeUsed = false).
pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    let names = (FMI3, "fmi3ExitInitializationMode");
    ffi::exit_initialization_mode_in::<M>(names, c, allowed3::EXIT_INIT)
}

pub unsafe fn terminate<M: Model>(c: Component) -> Status {
    call::<M>(c, "fmi3Terminate", None, allowed3::TERMINATE, |inst| {
        inst.terminate()
    })
}

pub unsafe fn reset<M: Model>(c: Component) -> Status {
    call::<M>(c, "fmi3Reset", None, allowed3::RESET, |inst| {
        inst.reset();
        Ok(())
    })
}

// ---------------------------------------------------------------- FMU states

pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    ffi::get_fmu_state_in::<M>((FMI3, "fmi3GetFMUState"), c, state)
}

pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> Status {
    ffi::set_fmu_state_in::<M>((FMI3, "fmi3SetFMUState"), c, state)
}

pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    ffi::free_fmu_state_in::<M>((FMI3, "fmi3FreeFMUState"), c, state)
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    ffi::serialized_fmu_state_size_in::<M>((FMI3, "fmi3SerializedFMUStateSize"), c, state, size)
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    bytes: *mut u8,
    size: usize,
) -> Status {
    let names = (FMI3, "fmi3SerializeFMUState");
    ffi::serialize_fmu_state_in::<M>(names, c, state, bytes as *mut c_char, size)
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const u8,
    size: usize,
    state: *mut FmuState,
) -> Status {
    let names = (FMI3, "fmi3DeserializeFMUState");
    ffi::deserialize_fmu_state_in::<M>(names, c, bytes as *const c_char, size, state)
}
