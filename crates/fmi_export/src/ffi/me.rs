//! The FMI 2.0 model-exchange C functions, generic over an [`Exchange`]
//! model; [`crate::export_fmi2_me!`] exports them with the common and
//! co-simulation ones. Each checks that the instance is a model-exchange
//! one, its state, the lengths against [`Exchange::N_STATES`] and
//! [`Exchange::N_INDICATORS`] (before any array is read) and NULL
//! pointers. The safety contract is the one of [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{
    call_checked, call_only, instantiate_with, out_ptr, slice, slice_mut, Component, Status,
};
use crate::instance::{allowed, FmiError, FmiResult, Instance, Kind, StartFn};
use crate::instance_me::EventInfo;
use crate::log::{CallbackFunctions, OK};
use crate::Exchange;
use std::ffi::{c_char, c_int};

/// fmi2EventInfo, field for field (fmi2FunctionTypes.h).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct EventInfoC {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

impl From<EventInfo> for EventInfoC {
    fn from(e: EventInfo) -> Self {
        EventInfoC {
            new_discrete_states_needed: e.new_discrete_states_needed as c_int,
            terminate_simulation: e.terminate_simulation as c_int,
            nominals_of_continuous_states_changed: e.nominals_changed as c_int,
            values_of_continuous_states_changed: e.values_changed as c_int,
            next_event_time_defined: e.next_event_time.is_some() as c_int,
            next_event_time: e.next_event_time.unwrap_or(0.0),
        }
    }
}

const ME: Kind = Kind::ModelExchange;

/// A length argument must be the declared number (numberOfContinuousStates,
/// numberOfEventIndicators): checked before the array is touched.
pub(crate) fn check_len(arg: &'static str, n: usize, want: usize) -> FmiResult {
    if n == want {
        Ok(())
    } else {
        Err(FmiError::Invalid(format!(
            "{arg} = {n}, but the model has {want} (as modelDescription.xml declares)"
        )))
    }
}

/// fmi2Instantiate of a model that serves both interfaces.
pub unsafe fn instantiate<M: Exchange>(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    visible: c_int,
    logging_on: c_int,
) -> Component {
    let args = (instance_name, fmu_type, fmu_guid, resource_location);
    let start: StartFn<M> = M::start_exchange;
    instantiate_with::<M>(args, functions, visible, logging_on, Some(start))
}

pub unsafe fn enter_event_mode<M: Exchange>(c: Component) -> Status {
    call_only::<M>(
        c,
        "fmi2EnterEventMode",
        ME,
        allowed::ENTER_EVENT_MODE,
        |h| h.inst.enter_event_mode(),
    )
}

pub unsafe fn new_discrete_states<M: Exchange>(c: Component, info: *mut EventInfoC) -> Status {
    call_only::<M>(
        c,
        "fmi2NewDiscreteStates",
        ME,
        allowed::NEW_DISCRETE_STATES,
        |h| {
            let out = out_ptr(info, "fmi2eventInfo")?;
            *out = h.inst.new_discrete_states()?.into();
            Ok(())
        },
    )
}

pub unsafe fn enter_continuous_time_mode<M: Exchange>(c: Component) -> Status {
    call_only::<M>(
        c,
        "fmi2EnterContinuousTimeMode",
        ME,
        allowed::ENTER_CONTINUOUS_TIME_MODE,
        |h| h.inst.enter_continuous_time_mode(),
    )
}

pub unsafe fn completed_integrator_step<M: Exchange>(
    c: Component,
    _no_set_fmu_state_prior: c_int,
    enter_event_mode: *mut c_int,
    terminate_simulation: *mut c_int,
) -> Status {
    call_only::<M>(
        c,
        "fmi2CompletedIntegratorStep",
        ME,
        allowed::COMPLETED_INTEGRATOR_STEP,
        |h| {
            let event = out_ptr(enter_event_mode, "enterEventMode")?;
            let stop = out_ptr(terminate_simulation, "terminateSimulation")?;
            let (e, t) = h.inst.completed_integrator_step()?;
            *event = e as c_int;
            *stop = t as c_int;
            Ok(())
        },
    )
}

pub unsafe fn set_time<M: Exchange>(c: Component, time: f64) -> Status {
    call_only::<M>(c, "fmi2SetTime", ME, allowed::SET_TIME, |h| {
        h.inst.set_time(time)
    })
}

pub unsafe fn set_continuous_states<M: Exchange>(c: Component, x: *const f64, nx: usize) -> Status {
    call_only::<M>(
        c,
        "fmi2SetContinuousStates",
        ME,
        allowed::SET_CONTINUOUS_STATES,
        |h| {
            check_len("nx", nx, M::N_STATES)?;
            h.inst.set_continuous_states(slice(x, nx, "x")?)
        },
    )
}

/// The getters of arrays share this: the length `n` against the declared
/// one (named `n_name`), then the pointer `arg`, then the values.
fn get_array<M: Exchange>(
    c: Component,
    func: &str,
    mask: u32,
    (n_name, want): (&'static str, usize),
    (arg, p, n): (&'static str, *mut f64, usize),
    get: impl FnOnce(&Instance<M>, &mut [f64]) -> FmiResult,
) -> Status {
    call_checked::<M>(c, func, Some(ME), mask, |h| {
        check_len(n_name, n, want)?;
        get(&h.inst, slice_mut(p, n, arg)?)?;
        Ok(OK)
    })
}

/// [`get_array`] of the `nx` continuous states.
fn get_states_array<M: Exchange>(
    c: Component,
    func: &str,
    mask: u32,
    arg: (&'static str, *mut f64, usize),
    get: impl FnOnce(&Instance<M>, &mut [f64]) -> FmiResult,
) -> Status {
    get_array::<M>(c, func, mask, ("nx", M::N_STATES), arg, get)
}

pub unsafe fn get_derivatives<M: Exchange>(c: Component, dx: *mut f64, nx: usize) -> Status {
    get_states_array::<M>(
        c,
        "fmi2GetDerivatives",
        allowed::GET_DERIVATIVES,
        ("derivatives", dx, nx),
        |i, v| i.get_derivatives(v),
    )
}

pub unsafe fn get_event_indicators<M: Exchange>(c: Component, z: *mut f64, ni: usize) -> Status {
    get_array::<M>(
        c,
        "fmi2GetEventIndicators",
        allowed::GET_EVENT_INDICATORS,
        ("ni", M::N_INDICATORS),
        ("eventIndicators", z, ni),
        |i, v| i.get_event_indicators(v),
    )
}

pub unsafe fn get_continuous_states<M: Exchange>(c: Component, x: *mut f64, nx: usize) -> Status {
    get_states_array::<M>(
        c,
        "fmi2GetContinuousStates",
        allowed::GET_CONTINUOUS_STATES,
        ("x", x, nx),
        |i, v| i.get_continuous_states(v),
    )
}

pub unsafe fn get_nominals_of_continuous_states<M: Exchange>(
    c: Component,
    x_nominal: *mut f64,
    nx: usize,
) -> Status {
    get_states_array::<M>(
        c,
        "fmi2GetNominalsOfContinuousStates",
        allowed::GET_NOMINALS,
        ("x_nominal", x_nominal, nx),
        |i, v| i.get_nominals(v),
    )
}
