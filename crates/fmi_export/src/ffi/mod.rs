//! The FMI 2.0 common and co-simulation C functions, generic over the
//! model; [`crate::export_fmi2!`] exports them under their standard names.
//! All unsafe code of the glue (with [`crate::log`]) lives here: pointer
//! checks, slices from the master's arrays, and the instance and FMU-state
//! boxes. Every function catches panics, so none unwinds into the master.
//!
//! # Safety (every `pub unsafe fn` here)
//! The caller is an FMI master and passes what FMI 2.0 prescribes for the
//! function of the same name: a component from [`instantiate`] of the same
//! model, not yet freed, used from one thread at a time; arrays of at least
//! the stated length; NUL-terminated strings. NULL pointers, foreign
//! components and FMU states, and wrong lengths that can be seen are caught.
#![allow(clippy::missing_safety_doc)]

use crate::instance::{
    allowed, Core, FmiError, FmiResult, Instance, Kind, Phase, Standard, StartFn,
};
use crate::log::{CallbackFunctions, Category, Logger, DISCARD, ERROR, FATAL, OK, WARNING};
use crate::Model;
use model_description::VarType;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

mod fmu_state;
pub mod me;

pub use fmu_state::*;

pub type Component = *mut c_void;
pub type Status = c_int;
pub type FmuState = *mut c_void;

/// An instance as handed to the master: a tag to catch stray pointers (the
/// model's interface hash, so another model's component is refused too),
/// the instance, and the FMU states it has given out (so foreign ones are
/// refused).
pub(crate) struct Handle<M: Model> {
    magic: u64,
    pub(crate) inst: Instance<M>,
    pub(crate) states: Vec<*mut Core<M>>,
}

/// Tags handles and serialized states with this model's interface.
pub(crate) fn interface<M: Model>() -> u64 {
    M::interface().tag()
}

fn status_of(e: &FmiError) -> Status {
    match e {
        FmiError::Discard(_) => DISCARD,
        _ => ERROR,
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` on the instance behind `c` if its state allows `func`, and turns
/// the result into an fmi2Status with a log message on failure.
fn call<M: Model>(
    c: Component,
    func: &str,
    mask: u32,
    f: impl FnOnce(&mut Handle<M>) -> FmiResult,
) -> Status {
    call_checked(c, func, None, mask, |h| f(h).map(|()| OK))
}

/// [`call`] for a function of one kind of instance only (fmi2DoStep,
/// fmi2SetTime, ...): on the other kind it logs why and returns fmi2Error.
pub(crate) fn call_only<M: Model>(
    c: Component,
    func: &str,
    kind: Kind,
    mask: u32,
    f: impl FnOnce(&mut Handle<M>) -> FmiResult,
) -> Status {
    call_checked(c, func, Some(kind), mask, |h| f(h).map(|()| OK))
}

/// [`call_in`] for an FMI 2.0 function.
pub(crate) fn call_checked<M: Model>(
    c: Component,
    func: &str,
    only: Option<Kind>,
    mask: u32,
    f: impl FnOnce(&mut Handle<M>) -> FmiResult<Status>,
) -> Status {
    call_in(Standard::Fmi2, c, func, only, mask, f)
}

/// The one place where calls are checked (the instance belongs to
/// `standard`, is of the kind of the function, if it has one, and in a
/// state the mask allows) and their errors and panics become statuses and
/// log messages. In FMI 3.0 an fmi3Error ends in state Terminated (FMI 3.0,
/// 2.3.1: only reading values, FMU states, fmi3Reset and fmi3FreeInstance
/// remain); in FMI 2.0 the instance stays where it was.
pub(crate) fn call_in<M: Model>(
    standard: Standard,
    c: Component,
    func: &str,
    only: Option<Kind>,
    mask: u32,
    f: impl FnOnce(&mut Handle<M>) -> FmiResult<Status>,
) -> Status {
    let Some(h) = handle::<M>(c, standard) else {
        return ERROR;
    };
    match catch_unwind(AssertUnwindSafe(|| {
        if let Some(kind) = only {
            h.inst.check_kind(kind)?;
        }
        h.inst.check_mode(mask)?;
        f(h)
    })) {
        Ok(Ok(status)) => status,
        Ok(Err(e)) => {
            let cat = if matches!(e, FmiError::Discard(_)) {
                Category::Discard
            } else {
                Category::Error
            };
            h.inst.logger.log(cat, format_args!("{func}: {e}"));
            let status = status_of(&e);
            if standard == Standard::Fmi3 && status == ERROR {
                h.inst.core.mode = Phase::Terminated;
            }
            status
        }
        Err(p) => {
            h.inst.core.mode = Phase::Error;
            h.inst.logger.fatal(&format!(
                "{func}: internal error ({}); the instance is in state Error",
                panic_text(&*p)
            ));
            FATAL
        }
    }
}

/// The tag of the handles of `standard`'s instances of `M`.
pub(crate) fn magic<M: Model>(standard: Standard) -> u64 {
    interface::<M>() ^ standard.salt()
}

pub(crate) fn handle<'a, M: Model>(c: Component, standard: Standard) -> Option<&'a mut Handle<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: a non-NULL fmi2Component (fmi3Instance) is what fmi2Instantiate
    // (fmi3Instantiate...) returned (a leaked Box<Handle<M>>, M being the one model this binary
    // exports), not yet freed; the master calls an instance from one thread at a time (FMI 2.0,
    // 2.1.5; FMI 3.0, 2.2.2).
    let h = unsafe { &mut *(c as *mut Handle<M>) };
    (h.magic == magic::<M>(standard)).then_some(h)
}
/// A slice from a master's array; NULL is fine when n = 0.
pub(crate) fn slice<'a, T>(p: *const T, n: usize, arg: &'static str) -> FmiResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(FmiError::Null { arg });
    }
    // SAFETY: the master passes an array of at least n elements (FMI 2.0 calling convention);
    // p is non-NULL and n > 0.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

pub(crate) fn slice_mut<'a, T>(p: *mut T, n: usize, arg: &'static str) -> FmiResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(FmiError::Null { arg });
    }
    // SAFETY: as in `slice`; the master owns the array and lends it for this call only.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

pub(crate) fn c_str<'a>(p: *const c_char, arg: &'static str) -> FmiResult<&'a str> {
    if p.is_null() {
        return Err(FmiError::Null { arg });
    }
    // SAFETY: FMI strings are NUL-terminated and valid for the duration of the call.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| FmiError::Invalid(format!("{arg} is not valid UTF-8")))
}

pub(crate) fn out_ptr<'a, T>(p: *mut T, arg: &'static str) -> FmiResult<&'a mut T> {
    if p.is_null() {
        return Err(FmiError::Null { arg });
    }
    // SAFETY: the master passes a valid pointer to one writable T for this call.
    Ok(unsafe { &mut *p })
}

// ---------------------------------------------------------------- common

pub unsafe fn get_types_platform<M: Model>() -> *const c_char {
    c"default".as_ptr()
}

pub unsafe fn get_version<M: Model>() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    logging_on: c_int,
    n_categories: usize,
    categories: *const *const c_char,
) -> Status {
    call::<M>(c, "fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING, |h| {
        let ptrs = slice(categories, n_categories, "categories")?;
        let names = ptrs
            .iter()
            .map(|&p| c_str(p, "categories[i]"))
            .collect::<FmiResult<Vec<_>>>()?;
        h.inst
            .logger
            .set_debug_logging(logging_on != 0, &names)
            .map_err(FmiError::Invalid)
    })
}

/// fmi2Instantiate of a co-simulation-only model: fmi2ModelExchange is
/// refused.
pub unsafe fn instantiate<M: Model>(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    visible: c_int,
    logging_on: c_int,
) -> Component {
    let args = (instance_name, fmu_type, fmu_guid, resource_location);
    instantiate_with::<M>(args, functions, visible, logging_on, None)
}

/// The arguments of fmi2Instantiate that [`instantiate_with`] reads first:
/// instanceName, fmuType, fmuGUID, fmuResourceLocation.
pub(crate) type InstantiateArgs = (*const c_char, c_int, *const c_char, *const c_char);

/// fmi2Instantiate of either kind; a model-exchange instance only when the
/// model can start one (`start_exchange`, given by
/// [`crate::ffi_me::instantiate`]).
pub(crate) fn instantiate_with<M: Model>(
    (instance_name, fmu_type, fmu_guid, _resource_location): InstantiateArgs,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
    start_exchange: Option<StartFn<M>>,
) -> Component {
    catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, points to the master's fmi2CallbackFunctions; copied, since the
        // master may free its struct after this call.
        let callbacks = unsafe { *functions };
        let name = c_str(instance_name, "instanceName").unwrap_or("");
        let logger = Logger::new(
            callbacks,
            if name.is_empty() { M::NAME } else { name },
            logging_on != 0,
        );
        let fail = |msg: String| {
            logger.log(Category::Error, format_args!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        let kind = match Kind::from_fmu_type(fmu_type) {
            Some(Kind::ModelExchange) if start_exchange.is_none() => {
                return fail(format!(
                    "fmuType = {fmu_type}: {} is a co-simulation FMU (fmi2CoSimulation = 1)",
                    M::NAME
                ))
            }
            Some(kind) => kind,
            None => {
                return fail(format!(
                    "fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ))
            }
        };
        match c_str(fmu_guid, "fmuGUID") {
            Ok(g) if g == M::interface().guid() => {}
            Ok(g) => {
                return fail(format!(
                    "fmuGUID {g} does not match this binary's {}",
                    M::interface().guid()
                ))
            }
            Err(e) => return fail(e.to_string()),
        }
        let mut inst = Instance::new(logger);
        if kind == Kind::ModelExchange {
            inst.start_exchange = start_exchange;
        }
        into_component(inst)
    })
    .unwrap_or(std::ptr::null_mut())
}

/// The instance as a component handed to the master, tagged with its standard.
pub(crate) fn into_component<M: Model>(inst: Instance<M>) -> Component {
    let h = Box::new(Handle::<M> {
        magic: magic::<M>(inst.standard),
        inst,
        states: Vec::new(),
    });
    Box::into_raw(h) as Component
}

pub unsafe fn free_instance<M: Model>(c: Component) {
    free_in::<M>(Standard::Fmi2, c)
}

/// fmi2FreeInstance, fmi3FreeInstance.
pub(crate) fn free_in<M: Model>(standard: Standard, c: Component) {
    let _ = catch_unwind(|| {
        if handle::<M>(c, standard).is_none() {
            return;
        }
        // SAFETY: `handle` checked that c is a live Box<Handle<M>> from fmi2Instantiate; the
        // master gives it up with this call, so it is freed exactly once. The tag is cleared
        // first so that a second free of the same pointer is more likely to be caught.
        let mut h = unsafe { Box::from_raw(c as *mut Handle<M>) };
        h.magic = 0;
        for s in h.states.drain(..) {
            // SAFETY: every pointer in `states` is a live Box<Core> made by fmi2GetFMUstate.
            drop(unsafe { Box::from_raw(s) });
        }
    });
}

pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    tolerance_defined: c_int,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Status {
    call::<M>(c, "fmi2SetupExperiment", allowed::SETUP_EXPERIMENT, |h| {
        h.inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: Component) -> Status {
    call::<M>(c, "fmi2EnterInitializationMode", allowed::ENTER_INIT, |h| {
        h.inst.enter_initialization_mode()
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    let names = (Standard::Fmi2, "fmi2ExitInitializationMode");
    exit_initialization_mode_in::<M>(names, c, allowed::EXIT_INIT)
}

/// fmi2ExitInitializationMode and fmi3ExitInitializationMode: a warning
/// about the parameters is logged and returned as the warning status.
pub(crate) fn exit_initialization_mode_in<M: Model>(
    (standard, func): (Standard, &str),
    c: Component,
    mask: u32,
) -> Status {
    call_in::<M>(standard, c, func, None, mask, |h| {
        Ok(match h.inst.exit_initialization_mode()? {
            None => OK,
            Some(warning) => {
                h.inst
                    .logger
                    .log(Category::Warning, format_args!("{func}: {warning}"));
                WARNING
            }
        })
    })
}

pub unsafe fn terminate<M: Model>(c: Component) -> Status {
    call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |h| {
        h.inst.terminate()
    })
}

pub unsafe fn reset<M: Model>(c: Component) -> Status {
    call::<M>(c, "fmi2Reset", allowed::RESET, |h| {
        h.inst.reset();
        Ok(())
    })
}

// ---------------------------------------------------------------- get / set

fn get_as<M: Model, T: Copy>(
    c: Component,
    func: &str,
    ty: VarType,
    vr: *const c_uint,
    nvr: usize,
    value: *mut T,
    conv: impl Fn(f64) -> T,
) -> Status {
    call::<M>(c, func, allowed::GET, |h| {
        let vrs = slice(vr, nvr, "vr")?;
        let out = slice_mut(value, nvr, "value")?;
        h.inst.get_values_with(ty, vrs, |i, x| out[i] = conv(x))
    })
}

fn set_as<M: Model, T: Copy>(
    c: Component,
    func: &str,
    ty: VarType,
    vr: *const c_uint,
    nvr: usize,
    value: *const T,
    conv: impl Fn(T) -> f64,
) -> Status {
    // discrete types cannot change in ContinuousTimeMode
    let mask = match ty {
        VarType::Real => allowed::SET_REAL,
        _ => allowed::SET_INT,
    };
    call::<M>(c, func, mask, |h| {
        let vrs = slice(vr, nvr, "vr")?;
        let vals = slice(value, nvr, "value")?;
        h.inst.set_values_with(ty, vrs, |i| conv(vals[i]))
    })
}

pub unsafe fn get_real<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *mut f64,
) -> Status {
    get_as::<M, _>(c, "fmi2GetReal", VarType::Real, vr, nvr, value, |v| v)
}

pub unsafe fn get_integer<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *mut c_int,
) -> Status {
    get_as::<M, _>(c, "fmi2GetInteger", VarType::Integer, vr, nvr, value, |v| {
        v as c_int
    })
}

pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *mut c_int,
) -> Status {
    get_as::<M, _>(c, "fmi2GetBoolean", VarType::Boolean, vr, nvr, value, |v| {
        (v != 0.0) as c_int
    })
}

pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    _value: *mut *const c_char,
) -> Status {
    call::<M>(c, "fmi2GetString", allowed::GET, |_| {
        // the models of this glue have no String variables: any value reference is unknown
        match slice(vr, nvr, "vr")?.first() {
            Some(&vr) => Err(FmiError::UnknownVr { vr }),
            None => Ok(()),
        }
    })
}

pub unsafe fn set_real<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *const f64,
) -> Status {
    set_as::<M, _>(c, "fmi2SetReal", VarType::Real, vr, nvr, value, |v| v)
}

pub unsafe fn set_integer<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *const c_int,
) -> Status {
    set_as::<M, _>(c, "fmi2SetInteger", VarType::Integer, vr, nvr, value, |v| {
        v as f64
    })
}

pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    value: *const c_int,
) -> Status {
    set_as::<M, _>(c, "fmi2SetBoolean", VarType::Boolean, vr, nvr, value, |v| {
        (v != 0) as u8 as f64
    })
}

pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> Status {
    call::<M>(c, "fmi2SetString", allowed::SET_INT, |_| {
        match slice(vr, nvr, "vr")?.first() {
            Some(&vr) => Err(FmiError::UnknownVr { vr }),
            None => Ok(()),
        }
    })
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: Component,
    _unknown: *const c_uint,
    _n_unknown: usize,
    _known: *const c_uint,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Status {
    call::<M>(
        c,
        "fmi2GetDirectionalDerivative",
        allowed::DIRECTIONAL,
        |_| {
            Err(FmiError::Unsupported(
                "directional derivatives are not provided (providesDirectionalDerivative = false)",
            ))
        },
    )
}

// ---------------------------------------------------------------- co-simulation

const CS: Kind = Kind::CoSimulation;

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *const f64,
) -> Status {
    call_only::<M>(
        c,
        "fmi2SetRealInputDerivatives",
        Kind::CoSimulation,
        allowed::SET_INPUT_DERIVATIVES,
        |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let orders = slice(order, nvr, "order")?;
            let values = slice(value, nvr, "value")?;
            h.inst.set_input_derivatives(vrs, orders, values)
        },
    )
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Component,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *mut f64,
) -> Status {
    call_only::<M>(
        c,
        "fmi2GetRealOutputDerivatives",
        Kind::CoSimulation,
        allowed::GET_OUTPUT_DERIVATIVES,
        |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let orders = slice(order, nvr, "order")?;
            let out = slice_mut(value, nvr, "value")?;
            h.inst.get_output_derivatives(vrs, orders, out)
        },
    )
}

pub unsafe fn do_step<M: Model>(
    c: Component,
    current: f64,
    step: f64,
    _no_prior_state: c_int,
) -> Status {
    call_only::<M>(c, "fmi2DoStep", CS, allowed::DO_STEP, |h| {
        #[cfg(feature = "panic-probe")]
        if h.inst.logger.instance_name() == "panic-probe" {
            panic!("panic-probe: a deliberate panic inside fmi2DoStep");
        }
        h.inst.do_step(current, step)
    })
}

pub unsafe fn cancel_step<M: Model>(c: Component) -> Status {
    call_only::<M>(c, "fmi2CancelStep", CS, allowed::CANCEL_STEP, |_| Ok(()))
}

const DO_STEP_STATUS: c_int = 0;
const PENDING_STATUS: c_int = 1;
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

fn no_async(kind: c_int) -> FmiError {
    FmiError::Invalid(match kind {
        DO_STEP_STATUS | PENDING_STATUS => format!(
            "status kind {kind} is only defined after fmi2DoStep returned fmi2Pending, which \
             this FMU never does (canRunAsynchronuously = false)"
        ),
        _ => format!("status kind {kind} is not defined for this function"),
    })
}

pub unsafe fn get_status<M: Model>(c: Component, kind: c_int, _value: *mut c_int) -> Status {
    call_only::<M>(c, "fmi2GetStatus", CS, allowed::STATUS, |_| {
        Err(no_async(kind))
    })
}

pub unsafe fn get_real_status<M: Model>(c: Component, kind: c_int, value: *mut f64) -> Status {
    call_only::<M>(c, "fmi2GetRealStatus", CS, allowed::STATUS, |h| {
        if kind != LAST_SUCCESSFUL_TIME {
            return Err(no_async(kind));
        }
        *out_ptr(value, "value")? = h.inst.core.last_successful_time;
        Ok(())
    })
}

pub unsafe fn get_integer_status<M: Model>(
    c: Component,
    kind: c_int,
    _value: *mut c_int,
) -> Status {
    call_only::<M>(c, "fmi2GetIntegerStatus", CS, allowed::STATUS, |_| {
        Err(no_async(kind))
    })
}

pub unsafe fn get_boolean_status<M: Model>(c: Component, kind: c_int, value: *mut c_int) -> Status {
    call_only::<M>(c, "fmi2GetBooleanStatus", CS, allowed::STATUS, |h| {
        if kind != TERMINATED {
            return Err(no_async(kind));
        }
        // after a failed step the simulation cannot go on: the master should terminate
        *out_ptr(value, "value")? = (h.inst.core.mode == Phase::StepFailed) as c_int;
        Ok(())
    })
}

pub unsafe fn get_string_status<M: Model>(
    c: Component,
    kind: c_int,
    _value: *mut *const c_char,
) -> Status {
    call_only::<M>(c, "fmi2GetStringStatus", CS, allowed::STATUS, |_| {
        Err(no_async(kind))
    })
}
