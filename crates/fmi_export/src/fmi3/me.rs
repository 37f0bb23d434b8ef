//! The FMI 3.0 model-exchange functions (FMI 3.0, 3.2) and
//! fmi3EnterEventMode and fmi3UpdateDiscreteStates, on the same
//! [`Instance`] calls as FMI 2.0's (`instance_me.rs`). Lengths are checked
//! against [`Exchange::N_STATES`] and [`Exchange::N_INDICATORS`] before any
//! array is touched. The safety contract is the one of [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{call, put_bool, Bool, Status};
use crate::ffi::me::check_len;
use crate::ffi::{out_ptr, slice, slice_mut, Component};
use crate::instance::{allowed3, FmiError, FmiResult, Instance, Kind};
use crate::Exchange;

const ME: Option<Kind> = Some(Kind::ModelExchange);

/// In model exchange from ContinuousTimeMode. A co-simulation instance has
/// no event mode (hasEventMode = false, eventModeUsed = false): refused.
pub unsafe fn enter_event_mode<M: Exchange>(c: Component) -> Status {
    const FUNC: &str = "fmi3EnterEventMode";
    call::<M>(c, FUNC, None, allowed3::NUMBER_OF, |inst| {
        match inst.kind() {
            Kind::ModelExchange => {
                inst.check_mode(allowed3::ENTER_EVENT_MODE)?;
                inst.enter_event_mode()
            }
            Kind::CoSimulation => Err(FmiError::Invalid(
                "a co-simulation instance of this FMU has no event mode (hasEventMode = false)"
                    .into(),
            )),
        }
    })
}

pub unsafe fn update_discrete_states<M: Exchange>(
    c: Component,
    discrete_states_need_update: *mut Bool,
    terminate_simulation: *mut Bool,
    nominals_changed: *mut Bool,
    values_changed: *mut Bool,
    next_event_time_defined: *mut Bool,
    next_event_time: *mut f64,
) -> Status {
    const FUNC: &str = "fmi3UpdateDiscreteStates";
    call::<M>(c, FUNC, ME, allowed3::UPDATE_DISCRETE_STATES, |inst| {
        let next = out_ptr(next_event_time, "nextEventTime")?;
        let flags = [
            (discrete_states_need_update, "discreteStatesNeedUpdate"),
            (terminate_simulation, "terminateSimulation"),
            (nominals_changed, "nominalsOfContinuousStatesChanged"),
            (values_changed, "valuesOfContinuousStatesChanged"),
            (next_event_time_defined, "nextEventTimeDefined"),
        ];
        for (p, arg) in flags {
            out_ptr(p, arg)?;
        }
        let e = inst.new_discrete_states()?;
        let values = [
            e.new_discrete_states_needed,
            e.terminate_simulation,
            e.nominals_changed,
            e.values_changed,
            e.next_event_time.is_some(),
        ];
        for ((p, arg), v) in flags.into_iter().zip(values) {
            put_bool(p, arg, v)?;
        }
        *next = e.next_event_time.unwrap_or(0.0);
        Ok(())
    })
}

pub unsafe fn enter_continuous_time_mode<M: Exchange>(c: Component) -> Status {
    const FUNC: &str = "fmi3EnterContinuousTimeMode";
    call::<M>(c, FUNC, ME, allowed3::ENTER_CONTINUOUS_TIME_MODE, |inst| {
        inst.enter_continuous_time_mode()
    })
}

pub unsafe fn completed_integrator_step<M: Exchange>(
    c: Component,
    _no_set_fmu_state_prior: Bool,
    enter_event_mode: *mut Bool,
    terminate_simulation: *mut Bool,
) -> Status {
    const FUNC: &str = "fmi3CompletedIntegratorStep";
    call::<M>(c, FUNC, ME, allowed3::COMPLETED_INTEGRATOR_STEP, |inst| {
        out_ptr(enter_event_mode, "enterEventMode")?;
        out_ptr(terminate_simulation, "terminateSimulation")?;
        let (event, stop) = inst.completed_integrator_step()?;
        put_bool(enter_event_mode, "enterEventMode", event)?;
        put_bool(terminate_simulation, "terminateSimulation", stop)
    })
}

pub unsafe fn set_time<M: Exchange>(c: Component, time: f64) -> Status {
    call::<M>(c, "fmi3SetTime", ME, allowed3::SET_TIME, |inst| {
        inst.set_time(time)
    })
}

pub unsafe fn set_continuous_states<M: Exchange>(c: Component, x: *const f64, nx: usize) -> Status {
    const FUNC: &str = "fmi3SetContinuousStates";
    call::<M>(c, FUNC, ME, allowed3::SET_CONTINUOUS_STATES, |inst| {
        check_len("nContinuousStates", nx, M::N_STATES)?;
        inst.set_continuous_states(slice(x, nx, "continuousStates")?)
    })
}

/// The getters of arrays: the length against the declared one, then the
/// pointer, then the values.
fn get_array<M: Exchange>(
    (c, func): (Component, &str),
    (n_name, want): (&'static str, usize),
    (arg, p, n): (&'static str, *mut f64, usize),
    get: impl FnOnce(&Instance<M>, &mut [f64]) -> FmiResult,
) -> Status {
    call::<M>(c, func, ME, allowed3::GET_STATE_ARRAYS, |inst| {
        check_len(n_name, n, want)?;
        get(inst, slice_mut(p, n, arg)?)
    })
}

const N_STATES: &str = "nContinuousStates";

pub unsafe fn get_continuous_state_derivatives<M: Exchange>(
    c: Component,
    dx: *mut f64,
    nx: usize,
) -> Status {
    get_array::<M>(
        (c, "fmi3GetContinuousStateDerivatives"),
        (N_STATES, M::N_STATES),
        ("derivatives", dx, nx),
        |i, v| i.get_derivatives(v),
    )
}

pub unsafe fn get_event_indicators<M: Exchange>(c: Component, z: *mut f64, ni: usize) -> Status {
    get_array::<M>(
        (c, "fmi3GetEventIndicators"),
        ("nEventIndicators", M::N_INDICATORS),
        ("eventIndicators", z, ni),
        |i, v| i.get_event_indicators(v),
    )
}

pub unsafe fn get_continuous_states<M: Exchange>(c: Component, x: *mut f64, nx: usize) -> Status {
    get_array::<M>(
        (c, "fmi3GetContinuousStates"),
        (N_STATES, M::N_STATES),
        ("continuousStates", x, nx),
        |i, v| i.get_continuous_states(v),
    )
}

pub unsafe fn get_nominals_of_continuous_states<M: Exchange>(
    c: Component,
    nominals: *mut f64,
    nx: usize,
) -> Status {
    get_array::<M>(
        (c, "fmi3GetNominalsOfContinuousStates"),
        (N_STATES, M::N_STATES),
        ("nominals", nominals, nx),
        |i, v| i.get_nominals(v),
    )
}

/// In any state, for either kind of instance: the model's numbers, which
/// modelDescription.xml declares.
fn number_of<M: Exchange>(c: Component, func: &str, out: *mut usize, n: usize) -> Status {
    call::<M>(c, func, None, allowed3::NUMBER_OF, |_| {
        *out_ptr(out, "n")? = n;
        Ok(())
    })
}

pub unsafe fn get_number_of_event_indicators<M: Exchange>(c: Component, n: *mut usize) -> Status {
    number_of::<M>(c, "fmi3GetNumberOfEventIndicators", n, M::N_INDICATORS)
}

pub unsafe fn get_number_of_continuous_states<M: Exchange>(c: Component, n: *mut usize) -> Status {
    number_of::<M>(c, "fmi3GetNumberOfContinuousStates", n, M::N_STATES)
}
