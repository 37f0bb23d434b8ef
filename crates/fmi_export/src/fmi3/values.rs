//! fmi3Get{VariableType} and fmi3Set{VariableType}: the table's Float64,
//! Int32 and Boolean rows through the same [`Instance`] getters and setters
//! as FMI 2.0 (all-or-nothing sets, range checks, no NaN returned). Every
//! variable of these models is a scalar, so `nValues` must equal
//! `nValueReferences`. The other types (Float32, Int8 ... UInt64, String,
//! Binary, Clock) have no variables here: any value reference given to them
//! is refused, naming its row's type if it has one. The safety contract is
//! the one of [`super`].
#![allow(clippy::missing_safety_doc)]

use super::{call, Bool, Status};
use crate::ffi::{slice, slice_mut, Component};
use crate::instance::{allowed3, FmiError, FmiResult, Instance, Standard};
use crate::{Model, VarType};
use std::ffi::c_char;

/// Scalars only: one value per value reference.
fn check_n_values(n_vr: usize, n_values: usize) -> FmiResult {
    if n_values == n_vr {
        Ok(())
    } else {
        Err(FmiError::Invalid(format!(
            "nValues = {n_values}, but the {n_vr} value references are scalars (nValues must be {n_vr})"
        )))
    }
}

/// The FMI 3.0 name of a table type.
fn get_as<M: Model, T: Copy>(
    (c, func, ty): (Component, &str, VarType),
    (vr, n_vr): (*const u32, usize),
    (values, n_values): (*mut T, usize),
    conv: impl Fn(f64) -> T,
) -> Status {
    call::<M>(c, func, None, allowed3::GET, |inst| {
        check_n_values(n_vr, n_values)?;
        let vrs = slice(vr, n_vr, "valueReferences")?;
        let out = slice_mut(values, n_values, "values")?;
        inst.get_values_with(ty, vrs, |i, x| out[i] = conv(x))
    })
}

fn set_as<M: Model, T: Copy>(
    (c, func, ty): (Component, &str, VarType),
    (vr, n_vr): (*const u32, usize),
    (values, n_values): (*const T, usize),
    conv: impl Fn(T) -> f64,
) -> Status {
    let mask = match ty {
        VarType::Real => allowed3::SET_FLOAT,
        _ => allowed3::SET_DISCRETE,
    };
    call::<M>(c, func, None, mask, |inst| {
        check_n_values(n_vr, n_values)?;
        let vrs = slice(vr, n_vr, "valueReferences")?;
        let vals = slice(values, n_values, "values")?;
        inst.set_values_with(ty, vrs, |i| conv(vals[i]))
    })
}

/// A type of which the model has no variables: the first value reference
/// is refused, as unknown or as a row of another type.
fn none_of<M: Model>(c: Component, func: &str, mask: u32, vr: *const u32, n_vr: usize) -> Status {
    let ty = func
        .trim_start_matches("fmi3Get")
        .trim_start_matches("fmi3Set");
    call::<M>(c, func, None, mask, |_: &mut Instance<M>| {
        match slice(vr, n_vr, "valueReferences")?.first() {
            None => Ok(()),
            Some(&vr) => Err(match M::vars().get(vr as usize) {
                Some(v) => FmiError::Invalid(format!(
                    "value reference {vr} ({}) is of type {}, not {ty}",
                    v.name,
                    Standard::Fmi3.type_name(v.ty)
                )),
                None => FmiError::UnknownVr { vr },
            }),
        }
    })
}

pub unsafe fn get_float64<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *mut f64,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3GetFloat64", VarType::Real);
    get_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| v)
}

pub unsafe fn get_int32<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *mut i32,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3GetInt32", VarType::Integer);
    get_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| v as i32)
}

pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *mut Bool,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3GetBoolean", VarType::Boolean);
    get_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| (v != 0.0) as Bool)
}

pub unsafe fn set_float64<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *const f64,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3SetFloat64", VarType::Real);
    set_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| v)
}

pub unsafe fn set_int32<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *const i32,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3SetInt32", VarType::Integer);
    set_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| v as f64)
}

pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    values: *const Bool,
    n_values: usize,
) -> Status {
    let call = (c, "fmi3SetBoolean", VarType::Boolean);
    set_as::<M, _>(call, (vr, n_vr), (values, n_values), |v| {
        (v != 0) as u8 as f64
    })
}

/// The getters and setters of the types without variables, one pair per
/// type: `(get name, set name, get fn, set fn, element type)`.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $get_name:literal, $set_name:literal, $t:ty;)*) => {
        $(
            pub unsafe fn $get<M: Model>(
                c: Component,
                vr: *const u32,
                n_vr: usize,
                _values: *mut $t,
                _n_values: usize,
            ) -> Status {
                none_of::<M>(c, $get_name, allowed3::GET, vr, n_vr)
            }

            pub unsafe fn $set<M: Model>(
                c: Component,
                vr: *const u32,
                n_vr: usize,
                _values: *const $t,
                _n_values: usize,
            ) -> Status {
                none_of::<M>(c, $set_name, allowed3::SET_DISCRETE, vr, n_vr)
            }
        )*
    };
}

no_variables! {
    get_float32, set_float32, "fmi3GetFloat32", "fmi3SetFloat32", f32;
    get_int8, set_int8, "fmi3GetInt8", "fmi3SetInt8", i8;
    get_uint8, set_uint8, "fmi3GetUInt8", "fmi3SetUInt8", u8;
    get_int16, set_int16, "fmi3GetInt16", "fmi3SetInt16", i16;
    get_uint16, set_uint16, "fmi3GetUInt16", "fmi3SetUInt16", u16;
    get_uint32, set_uint32, "fmi3GetUInt32", "fmi3SetUInt32", u32;
    get_int64, set_int64, "fmi3GetInt64", "fmi3SetInt64", i64;
    get_uint64, set_uint64, "fmi3GetUInt64", "fmi3SetUInt64", u64;
    get_string, set_string, "fmi3GetString", "fmi3SetString", *const c_char;
}

pub unsafe fn get_binary<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    _value_sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Status {
    none_of::<M>(c, "fmi3GetBinary", allowed3::GET, vr, n_vr)
}

pub unsafe fn set_binary<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    _value_sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Status {
    none_of::<M>(c, "fmi3SetBinary", allowed3::SET_DISCRETE, vr, n_vr)
}

pub unsafe fn get_clock<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    _values: *mut Bool,
) -> Status {
    none_of::<M>(c, "fmi3GetClock", allowed3::GET, vr, n_vr)
}

pub unsafe fn set_clock<M: Model>(
    c: Component,
    vr: *const u32,
    n_vr: usize,
    _values: *const Bool,
) -> Status {
    none_of::<M>(c, "fmi3SetClock", allowed3::SET_DISCRETE, vr, n_vr)
}
