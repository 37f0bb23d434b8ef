//! The FMI 3.0 functions of capabilities these FMUs do not declare:
//! partial derivatives (providesDirectionalDerivatives and
//! providesAdjointDerivatives are false), variable dependencies
//! (providesPerElementDependencies is false), configuration mode (no
//! structural parameters), clocks (none declared), discrete-state
//! evaluation without event mode (only for clocked partitions) and
//! scheduled execution (no ScheduledExecution element). Each is exported,
//! so that every importer finds every symbol, and each returns fmi3Error
//! with a message saying why (an instance then is in state Terminated, as
//! after any fmi3Error). The safety contract is the one of [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{call, Bool, Status};
use crate::ffi::Component;
use crate::instance::{allowed3, FmiError};
use crate::log::{Category, LogMessageFn, Logger};
use crate::Model;
use std::ffi::{c_char, c_int, c_void};

fn refuse<M: Model>(c: Component, func: &str, why: &'static str) -> Status {
    call::<M>(c, func, None, allowed3::UNSUPPORTED, |_| {
        Err(FmiError::Unsupported(why))
    })
}

const NO_DERIVATIVES: &str = "partial derivatives are not provided \
    (providesDirectionalDerivatives = providesAdjointDerivatives = false)";
const NO_DEPENDENCIES: &str =
    "variable dependencies are not provided (providesPerElementDependencies = false)";
const NO_CONFIGURATION: &str = "this FMU has no structural parameters, so no configuration mode";
const NO_CLOCKS: &str = "this FMU has no clocks";

pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: Component,
    _vr: u32,
    _n: *mut usize,
) -> Status {
    refuse::<M>(c, "fmi3GetNumberOfVariableDependencies", NO_DEPENDENCIES)
}

pub unsafe fn get_variable_dependencies<M: Model>(
    c: Component,
    _dependent: u32,
    _element_indices_of_dependent: *mut usize,
    _independents: *mut u32,
    _element_indices_of_independents: *mut usize,
    _dependency_kinds: *mut c_int,
    _n: usize,
) -> Status {
    refuse::<M>(c, "fmi3GetVariableDependencies", NO_DEPENDENCIES)
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(
    c: Component,
    _unknowns: *const u32,
    _n_unknowns: usize,
    _knowns: *const u32,
    _n_knowns: usize,
    _seed: *const f64,
    _n_seed: usize,
    _sensitivity: *mut f64,
    _n_sensitivity: usize,
) -> Status {
    refuse::<M>(c, "fmi3GetDirectionalDerivative", NO_DERIVATIVES)
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Model>(
    c: Component,
    _unknowns: *const u32,
    _n_unknowns: usize,
    _knowns: *const u32,
    _n_knowns: usize,
    _seed: *const f64,
    _n_seed: usize,
    _sensitivity: *mut f64,
    _n_sensitivity: usize,
) -> Status {
    refuse::<M>(c, "fmi3GetAdjointDerivative", NO_DERIVATIVES)
}

pub unsafe fn enter_configuration_mode<M: Model>(c: Component) -> Status {
    refuse::<M>(c, "fmi3EnterConfigurationMode", NO_CONFIGURATION)
}

pub unsafe fn exit_configuration_mode<M: Model>(c: Component) -> Status {
    refuse::<M>(c, "fmi3ExitConfigurationMode", NO_CONFIGURATION)
}

pub unsafe fn get_interval_decimal<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _intervals: *mut f64,
    _qualifiers: *mut c_int,
) -> Status {
    refuse::<M>(c, "fmi3GetIntervalDecimal", NO_CLOCKS)
}

pub unsafe fn get_interval_fraction<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _counters: *mut u64,
    _resolutions: *mut u64,
    _qualifiers: *mut c_int,
) -> Status {
    refuse::<M>(c, "fmi3GetIntervalFraction", NO_CLOCKS)
}

pub unsafe fn get_shift_decimal<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _shifts: *mut f64,
) -> Status {
    refuse::<M>(c, "fmi3GetShiftDecimal", NO_CLOCKS)
}

pub unsafe fn get_shift_fraction<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _counters: *mut u64,
    _resolutions: *mut u64,
) -> Status {
    refuse::<M>(c, "fmi3GetShiftFraction", NO_CLOCKS)
}

pub unsafe fn set_interval_decimal<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _intervals: *const f64,
) -> Status {
    refuse::<M>(c, "fmi3SetIntervalDecimal", NO_CLOCKS)
}

pub unsafe fn set_interval_fraction<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _counters: *const u64,
    _resolutions: *const u64,
) -> Status {
    refuse::<M>(c, "fmi3SetIntervalFraction", NO_CLOCKS)
}

pub unsafe fn set_shift_decimal<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _shifts: *const f64,
) -> Status {
    refuse::<M>(c, "fmi3SetShiftDecimal", NO_CLOCKS)
}

pub unsafe fn set_shift_fraction<M: Model>(
    c: Component,
    _vr: *const u32,
    _n_vr: usize,
    _counters: *const u64,
    _resolutions: *const u64,
) -> Status {
    refuse::<M>(c, "fmi3SetShiftFraction", NO_CLOCKS)
}

pub unsafe fn evaluate_discrete_states<M: Model>(c: Component) -> Status {
    refuse::<M>(
        c,
        "fmi3EvaluateDiscreteStates",
        "this FMU has no clocked partitions, so no discrete states to evaluate outside event mode",
    )
}

pub unsafe fn activate_model_partition<M: Model>(
    c: Component,
    _clock_reference: u32,
    _activation_time: f64,
) -> Status {
    refuse::<M>(
        c,
        "fmi3ActivateModelPartition",
        "this FMU does not support scheduled execution",
    )
}

pub type ClockUpdateFn = Option<unsafe extern "C" fn(*mut c_void)>;
pub type PreemptionFn = Option<unsafe extern "C" fn()>;

/// No ScheduledExecution element: NULL, with the reason logged to the
/// importer's callback.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    _logging_on: Bool,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageFn>,
    _clock_update: ClockUpdateFn,
    _lock_preemption: PreemptionFn,
    _unlock_preemption: PreemptionFn,
) -> Component {
    let _ = std::panic::catch_unwind(|| {
        Logger::new_fmi3(instance_environment, log_message, M::NAME, false).log(
            Category::Error,
            format_args!(
                "fmi3InstantiateScheduledExecution: this FMU does not support scheduled \
                 execution (its modelDescription.xml has no ScheduledExecution element)"
            ),
        )
    });
    std::ptr::null_mut()
}
