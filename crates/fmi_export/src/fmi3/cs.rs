//! The FMI 3.0 co-simulation functions (FMI 3.0, 4.2). fmi3DoStep runs the
//! same [`Instance::do_step`](crate::instance::Instance::do_step) as
//! fmi2DoStep, so one step gives the same bits in both standards. The
//! safety contract is the one of [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{call, put_bool, Bool, Status};
use crate::ffi::{call_in, out_ptr, slice, slice_mut, Component};
use crate::instance::{allowed3, FmiError, Kind, Phase, Standard};
use crate::log::OK;
use crate::Model;

const CS: Option<Kind> = Some(Kind::CoSimulation);

/// Only from EventMode, which a co-simulation instance of these FMUs never
/// enters (hasEventMode = false): always refused, with the state named.
pub unsafe fn enter_step_mode<M: Model>(c: Component) -> Status {
    call::<M>(
        c,
        "fmi3EnterStepMode",
        CS,
        allowed3::ENTER_STEP_MODE,
        |_| Ok(()),
    )
}

pub unsafe fn get_output_derivatives<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    orders: *const i32,
    values: *mut f64,
    n_values: usize,
) -> Status {
    const FUNC: &str = "fmi3GetOutputDerivatives";
    call::<M>(c, FUNC, CS, allowed3::GET_OUTPUT_DERIVATIVES, |inst| {
        if n_values != n_vr {
            return Err(FmiError::Invalid(format!(
                "nValues = {n_values}, but the {n_vr} outputs are scalars (nValues must be {n_vr})"
            )));
        }
        let vrs = slice(vr, n_vr, "valueReferences")?;
        let orders = slice(orders, n_vr, "orders")?;
        let out = slice_mut(values, n_values, "values")?;
        inst.get_output_derivatives(vrs, orders, out)
    })
}

/// The output arguments (FMI 3.0, 4.2.1): eventHandlingNeeded and
/// earlyReturn are always false (no event mode, no early return);
/// terminateSimulation is true after a discarded step (the run cannot go
/// on from where it stopped: roll back with fmi3SetFMUState or terminate);
/// lastSuccessfulTime is the time reached, also after a discarded step.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: Component,
    current: f64,
    step: f64,
    _no_set_fmu_state_prior: Bool,
    event_handling_needed: *mut Bool,
    terminate_simulation: *mut Bool,
    early_return: *mut Bool,
    last_successful_time: *mut f64,
) -> Status {
    const FUNC: &str = "fmi3DoStep";
    call_in::<M>(Standard::Fmi3, c, FUNC, CS, allowed3::DO_STEP, |h| {
        // every output pointer is checked before the step is taken
        out_ptr(event_handling_needed, "eventHandlingNeeded")?;
        out_ptr(terminate_simulation, "terminateSimulation")?;
        out_ptr(early_return, "earlyReturn")?;
        let reached = out_ptr(last_successful_time, "lastSuccessfulTime")?;
        #[cfg(feature = "panic-probe")]
        if h.inst.logger.instance_name() == "panic-probe" {
            panic!("panic-probe: a deliberate panic inside fmi3DoStep");
        }
        let result = h.inst.do_step(current, step);
        let discarded = h.inst.core.mode == Phase::StepFailed;
        put_bool(event_handling_needed, "eventHandlingNeeded", false)?;
        put_bool(early_return, "earlyReturn", false)?;
        put_bool(terminate_simulation, "terminateSimulation", discarded)?;
        *reached = h.inst.core.last_successful_time;
        // a discard is logged and returned by call_in, as any error
        result.map(|()| OK)
    })
}
