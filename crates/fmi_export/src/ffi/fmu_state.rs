//! The FMU-state functions (fmi2GetFMUstate ... fmi2DeSerializeFMUstate):
//! an FMU state is a boxed copy of the instance's [`Core`], handed out as
//! a pointer the instance remembers, so that foreign or freed pointers are
//! refused before they are read. The safety contract is the one of
//! [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{call_in, interface, out_ptr, slice, slice_mut, Component, FmuState, Handle, Status};
use crate::instance::{allowed, Core, FmiError, FmiResult, Standard};
use crate::log::OK;
use crate::Model;
use std::ffi::c_char;

/// [`call_in`] of a function that returns fmi2OK/fmi3OK when it succeeds.
fn call_as<M: Model>(
    (standard, func): (Standard, &str),
    c: Component,
    f: impl FnOnce(&mut Handle<M>) -> FmiResult,
) -> Status {
    call_in::<M>(standard, c, func, None, allowed::FMU_STATE, |h| {
        f(h).map(|()| OK)
    })
}

/// The FMI 2.0 names; the FMI 3.0 layer passes its own.
const GET: (Standard, &str) = (Standard::Fmi2, "fmi2GetFMUstate");
const SET: (Standard, &str) = (Standard::Fmi2, "fmi2SetFMUstate");
const FREE: (Standard, &str) = (Standard::Fmi2, "fmi2FreeFMUstate");
const SIZE: (Standard, &str) = (Standard::Fmi2, "fmi2SerializedFMUstateSize");
const SERIALIZE: (Standard, &str) = (Standard::Fmi2, "fmi2SerializeFMUstate");
const DESERIALIZE: (Standard, &str) = (Standard::Fmi2, "fmi2DeSerializeFMUstate");

pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    get_fmu_state_in::<M>(GET, c, state)
}

pub(crate) fn get_fmu_state_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    state: *mut FmuState,
) -> Status {
    call_as::<M>(names, c, |h| {
        let slot = out_ptr(state, "FMUstate")?;
        let existing = *slot as *mut Core<M>;
        if !existing.is_null() && h.states.contains(&existing) {
            // SAFETY: `existing` is a live Box<Core> this instance made (it is in `states`).
            unsafe { *existing = h.inst.core.clone() };
        } else {
            let p = Box::into_raw(Box::new(h.inst.core.clone()));
            h.states.push(p);
            *slot = p as FmuState;
        }
        Ok(())
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> Status {
    set_fmu_state_in::<M>(SET, c, state)
}

pub(crate) fn set_fmu_state_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    state: FmuState,
) -> Status {
    call_as::<M>(names, c, |h| {
        let p = state as *mut Core<M>;
        if !h.states.contains(&p) {
            return Err(FmiError::Invalid(
                "FMUstate was not made by GetFMUState of this instance (or is freed)".into(),
            ));
        }
        // SAFETY: `p` is a live Box<Core> this instance made (it is in `states`).
        h.inst.core = unsafe { (*p).clone() };
        Ok(())
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    free_fmu_state_in::<M>(FREE, c, state)
}

pub(crate) fn free_fmu_state_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    state: *mut FmuState,
) -> Status {
    call_as::<M>(names, c, |h| {
        let slot = out_ptr(state, "FMUstate")?;
        let p = *slot as *mut Core<M>;
        if p.is_null() {
            return Ok(());
        }
        let Some(i) = h.states.iter().position(|&s| s == p) else {
            return Err(FmiError::Invalid(
                "FMUstate was not made by GetFMUState of this instance (or is freed)".into(),
            ));
        };
        h.states.swap_remove(i);
        // SAFETY: `p` was a live Box<Core> of this instance and is now removed from `states`,
        // so it is freed exactly once.
        drop(unsafe { Box::from_raw(p) });
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

/// The FMU state behind `state`, if this instance made it.
fn own_state<M: Model>(h: &Handle<M>, state: FmuState) -> FmiResult<&Core<M>> {
    let p = state as *mut Core<M>;
    if p.is_null() || !h.states.contains(&p) {
        return Err(FmiError::Invalid(
            "FMUstate was not made by this instance (or is freed)".into(),
        ));
    }
    // SAFETY: `p` is a live Box<Core> this instance made (it is in `states`).
    Ok(unsafe { &*p })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    serialized_fmu_state_size_in::<M>(SIZE, c, state, size)
}

pub(crate) fn serialized_fmu_state_size_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    call_as::<M>(names, c, |h| {
        let n = own_state(h, state)?
            .serialize(interface::<M>(), h.inst.kind())
            .len();
        *out_ptr(size, "size")? = n;
        Ok(())
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Status {
    serialize_fmu_state_in::<M>(SERIALIZE, c, state, bytes, size)
}

pub(crate) fn serialize_fmu_state_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    state: FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Status {
    call_as::<M>(names, c, |h| {
        let blob = own_state(h, state)?.serialize(interface::<M>(), h.inst.kind());
        if size < blob.len() {
            return Err(FmiError::Invalid(format!(
                "size = {size} is too small: the state needs {} bytes (SerializedFMUStateSize)",
                blob.len()
            )));
        }
        let out = slice_mut(bytes as *mut u8, blob.len(), "serializedState")?;
        out.copy_from_slice(&blob);
        Ok(())
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const c_char,
    size: usize,
    state: *mut FmuState,
) -> Status {
    deserialize_fmu_state_in::<M>(DESERIALIZE, c, bytes, size, state)
}

pub(crate) fn deserialize_fmu_state_in<M: Model>(
    names: (Standard, &str),
    c: Component,
    bytes: *const c_char,
    size: usize,
    state: *mut FmuState,
) -> Status {
    call_as::<M>(names, c, |h| {
        let slot = out_ptr(state, "FMUstate")?;
        let blob = slice(bytes as *const u8, size, "serializedState")?;
        let core = h.inst.load_state(blob)?;
        let existing = *slot as *mut Core<M>;
        if !existing.is_null() && h.states.contains(&existing) {
            // SAFETY: `existing` is a live Box<Core> this instance made (it is in `states`).
            unsafe { *existing = core };
        } else {
            let p = Box::into_raw(Box::new(core));
            h.states.push(p);
            *slot = p as FmuState;
        }
        Ok(())
    })
}
