//! The variable table a model hands to the glue: one row per variable, in
//! value-reference order (the row index is the value reference). The same
//! rows drive fmi2Get*/fmi2Set* ([`crate::instance`]) and generate the
//! ModelVariables of modelDescription.xml ([`variables`]), so no value
//! reference, unit or start value is written twice.
//!
//! `C` is the model's parameter set (its start values are `C::default()`),
//! `S` what its outputs read (a snapshot computed once after each change).

use crate::blob::{BlobError, Reader, Writer};
use crate::ParamError;
use model_description::{Causality, Initial, VarType, Variability, Variable};

/// How the glue reaches a variable.
pub enum Access<C, S> {
    /// the independent variable
    Time,
    /// a parameter; Integer and Boolean values pass as f64
    Param {
        get: fn(&C) -> f64,
        set: fn(&mut C, f64),
    },
    /// a value computed from the parameters
    Calculated(fn(&C) -> f64),
    /// a value computed from the parameters when the model starts
    /// (fmi2ExitInitializationMode), too costly to compute per read: read
    /// from the snapshot
    CalculatedAtStart(fn(&S) -> f64),
    /// input slot k of the model (0, 1, ... in the order the model reads them)
    Input(usize),
    /// an output read from the snapshot
    Output(fn(&S) -> f64),
    /// a local variable read from the snapshot: a continuous state that is
    /// not an output, or a state derivative (Model Exchange)
    Local(fn(&S) -> f64),
}

// Manual impls: fn pointers are Copy whatever C and S are.
impl<C, S> Clone for Access<C, S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C, S> Copy for Access<C, S> {}

/// One row of the table.
pub struct Var<C, S> {
    pub name: &'static str,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: &'static str,
    pub display_unit: &'static str,
    pub description: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub access: Access<C, S>,
    /// For a state derivative: the name of its state's row. The rows that
    /// have one, in table order, are the continuous-state vector of Model
    /// Exchange (fmi2GetContinuousStates, fmi2GetDerivatives).
    pub derivative_of: Option<&'static str>,
    /// An event indicator of Model Exchange: the rows marked so, in table
    /// order, are the indicator vector (fmi3GetEventIndicators; FMI 3.0
    /// lists them in ModelStructure `<EventIndicator>`).
    pub event_indicator: bool,
}

impl<C, S> Clone for Var<C, S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C, S> Copy for Var<C, S> {}

impl<C, S> Var<C, S> {
    /// Finite and within the row's min/max.
    pub fn admits(&self, x: f64) -> bool {
        x.is_finite() && self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m)
    }

    /// The rule `admits` checks, for error messages.
    pub fn range_rule(&self) -> String {
        match (self.min, self.max) {
            (Some(l), Some(h)) => format!("must be finite and in [{l:?}, {h:?}]"),
            (Some(l), None) => format!("must be finite and >= {l:?}"),
            (None, Some(h)) => format!("must be finite and <= {h:?}"),
            (None, None) => "must be finite".into(),
        }
    }

    /// The row with `display_unit` set (e.g. deg for a variable in rad).
    pub fn shown_in(mut self, display_unit: &'static str) -> Self {
        self.display_unit = display_unit;
        self
    }

    /// The row as the derivative of the state in row `state` (for an
    /// output that is a state derivative, e.g. a velocity of a position).
    pub const fn derivative_of(mut self, state: &'static str) -> Self {
        self.derivative_of = Some(state);
        self
    }

    /// The row as a discrete Integer (e.g. a counter output).
    pub fn integer(mut self) -> Self {
        self.ty = VarType::Integer;
        if self.variability == Variability::Continuous {
            self.variability = Variability::Discrete;
        }
        self
    }

    /// The independent variable `time`.
    pub const fn time() -> Self {
        Var {
            name: "time",
            ty: VarType::Real,
            causality: Causality::Independent,
            variability: Variability::Continuous,
            unit: "s",
            display_unit: "",
            description: "Simulation time",
            min: None,
            max: None,
            derivative_of: None,
            event_indicator: false,
            access: Access::Time,
        }
    }

    /// A Real parameter (fixed, initial exact, start from `C::default()`).
    pub const fn param(
        name: &'static str,
        unit: &'static str,
        min: Option<f64>,
        max: Option<f64>,
        description: &'static str,
        get: fn(&C) -> f64,
        set: fn(&mut C, f64),
    ) -> Self {
        Var {
            name,
            ty: VarType::Real,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            unit,
            display_unit: "",
            description,
            min,
            max,
            derivative_of: None,
            event_indicator: false,
            access: Access::Param { get, set },
        }
    }

    /// A calculated parameter.
    pub const fn calculated(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&C) -> f64,
    ) -> Self {
        Var {
            name,
            ty: VarType::Real,
            causality: Causality::CalculatedParameter,
            variability: Variability::Fixed,
            unit,
            display_unit: "",
            description,
            min: None,
            max: None,
            derivative_of: None,
            event_indicator: false,
            access: Access::Calculated(get),
        }
    }

    /// A calculated parameter that the model computes when it starts and
    /// its snapshot carries ([`Access::CalculatedAtStart`]).
    pub const fn calculated_at_start(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&S) -> f64,
    ) -> Self {
        Var {
            access: Access::CalculatedAtStart(get),
            ..Self::calculated(name, unit, description, |_| 0.0)
        }
    }

    /// A continuous Real input, model input slot `k`, start 0.
    pub const fn input(
        name: &'static str,
        unit: &'static str,
        k: usize,
        description: &'static str,
    ) -> Self {
        Var {
            name,
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            unit,
            display_unit: "",
            description,
            min: None,
            max: None,
            derivative_of: None,
            event_indicator: false,
            access: Access::Input(k),
        }
    }

    /// A continuous Real output.
    pub const fn output(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&S) -> f64,
    ) -> Self {
        Var {
            name,
            ty: VarType::Real,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit,
            display_unit: "",
            description,
            min: None,
            max: None,
            derivative_of: None,
            event_indicator: false,
            access: Access::Output(get),
        }
    }
}

impl<C, S> Var<C, S> {
    /// A continuous state that is not an output: local, continuous, initial
    /// calculated, read from the snapshot (Model Exchange lists it through
    /// the derivative row that names it).
    pub const fn state(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&S) -> f64,
    ) -> Self {
        Var {
            causality: Causality::Local,
            access: Access::Local(get),
            ..Self::output(name, unit, description, get)
        }
    }

    /// An event indicator (a sign change is a state event): local,
    /// continuous, initial calculated, read from the snapshot, so that it
    /// can be read in both kinds of instance; FMI 3.0 lists it in
    /// ModelStructure `<EventIndicator>`.
    pub const fn indicator(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&S) -> f64,
    ) -> Self {
        Var {
            event_indicator: true,
            ..Self::state(name, unit, description, get)
        }
    }

    /// The time derivative of the state in row `of`: local, continuous,
    /// initial calculated, read from the snapshot; written with
    /// `derivative="<index of row of>"` and listed in ModelStructure
    /// `<Derivatives>`.
    pub const fn derivative(
        name: &'static str,
        of: &'static str,
        unit: &'static str,
        description: &'static str,
        get: fn(&S) -> f64,
    ) -> Self {
        Self::state(name, unit, description, get).derivative_of(of)
    }
}

/// A Real parameter row for a field path of the parameter type `$cfg`:
/// `real_param!(Config, "m_s", "kg", Some(0.0), None, "Sprung mass", car.m_s)`.
#[macro_export]
macro_rules! real_param {
    ($cfg:ty, $name:literal, $unit:literal, $min:expr, $max:expr, $desc:literal, $($field:tt)+) => {
        $crate::vars::Var::param(
            $name,
            $unit,
            $min,
            $max,
            $desc,
            |c: &$cfg| c.$($field)+,
            |c: &mut $cfg, v: f64| c.$($field)+ = v,
        )
    };
}

/// An Integer parameter row (an enumeration or a count) for an integer
/// field of `$cfg`; the field's type is whatever `as` converts to.
#[macro_export]
macro_rules! int_param {
    ($cfg:ty, $name:literal, $min:expr, $max:expr, $desc:literal, $($field:tt)+) => {
        $crate::vars::Var {
            ty: $crate::VarType::Integer,
            ..$crate::vars::Var::param(
                $name,
                "",
                Some($min),
                Some($max),
                $desc,
                |c: &$cfg| c.$($field)+ as f64,
                |c: &mut $cfg, v: f64| c.$($field)+ = v as _,
            )
        }
    };
}

/// An Integer parameter row for a field of `$cfg` whose type is an
/// enumeration with `i32` codes (`From<E> for i32`, `TryFrom<i32> for E`).
/// The row's range `[$min, $max]` must hold exactly the valid codes: the
/// glue refuses any other value before it reaches the setter, so the
/// setter's parse cannot fail.
#[macro_export]
macro_rules! enum_param {
    ($cfg:ty, $name:literal, $min:expr, $max:expr, $desc:literal, $($field:tt)+) => {
        $crate::vars::Var {
            ty: $crate::VarType::Integer,
            ..$crate::vars::Var::param(
                $name,
                "",
                Some($min),
                Some($max),
                $desc,
                |c: &$cfg| i32::from(c.$($field)+) as f64,
                |c: &mut $cfg, v: f64| {
                    if let Ok(e) = (v as i32).try_into() {
                        c.$($field)+ = e;
                    }
                },
            )
        }
    };
}

/// A Boolean parameter row for a `bool` field of `$cfg`.
#[macro_export]
macro_rules! flag_param {
    ($cfg:ty, $name:literal, $desc:literal, $($field:tt)+) => {
        $crate::vars::Var {
            ty: $crate::VarType::Boolean,
            ..$crate::vars::Var::param(
                $name,
                "",
                None,
                None,
                $desc,
                |c: &$cfg| if c.$($field)+ { 1.0 } else { 0.0 },
                |c: &mut $cfg, v: f64| c.$($field)+ = v != 0.0,
            )
        }
    };
}

/// The ModelVariables of modelDescription.xml, from the table: value
/// reference = row index, start values of parameters from `defaults`,
/// inputs start at 0, a derivative's state by its 1-based index.
///
/// # Panics
/// If a row's `derivative_of` names no row (a bug of the table, found by
/// any test that writes the model description).
pub fn variables<C, S>(table: &[Var<C, S>], defaults: &C) -> Vec<Variable> {
    table
        .iter()
        .enumerate()
        .map(|(i, v)| Variable {
            derivative: v.derivative_of.map(|state| {
                1 + table
                    .iter()
                    .position(|r| r.name == state)
                    .unwrap_or_else(|| {
                        panic!("row {}: derivative of {state}, which is no row", v.name)
                    })
            }),
            name: v.name,
            value_reference: i as u32,
            ty: v.ty,
            causality: v.causality,
            variability: v.variability,
            initial: match v.causality {
                Causality::Parameter => Some(Initial::Exact),
                Causality::CalculatedParameter | Causality::Output | Causality::Local => {
                    Some(Initial::Calculated)
                }
                _ => None,
            },
            start: match v.access {
                Access::Param { get, .. } => Some(get(defaults)),
                Access::Input(_) => Some(0.0),
                _ => None,
            },
            unit: v.unit,
            display_unit: v.display_unit,
            description: v.description,
            min: v.min,
            max: v.max,
            event_indicator: v.event_indicator,
        })
        .collect()
}

/// The rows that are state derivatives, in table order (the state vector of
/// Model Exchange), with the row of each one's state.
pub fn derivatives<C, S>(table: &[Var<C, S>]) -> Vec<(usize, Option<usize>)> {
    table
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let state = v.derivative_of?;
            Some((i, table.iter().position(|r| r.name == state)))
        })
        .collect()
}

/// Checks the table against a model with `n_states` continuous states:
/// exactly that many derivative rows, each naming an existing continuous
/// Real row other than itself, each state once.
pub fn check_states<C, S>(table: &[Var<C, S>], n_states: usize) -> Result<(), String> {
    let rows = derivatives(table);
    if rows.len() != n_states {
        return Err(format!(
            "the table has {} derivative rows, and the model {n_states} continuous states",
            rows.len()
        ));
    }
    let mut seen = Vec::with_capacity(rows.len());
    for (i, state) in rows {
        let d = &table[i];
        let continuous_real =
            |v: &Var<C, S>| v.ty == VarType::Real && v.variability == Variability::Continuous;
        let Some(k) = state else {
            return Err(format!(
                "row {}: derivative of {}, which is no row",
                d.name,
                d.derivative_of.unwrap_or("")
            ));
        };
        let s = &table[k];
        if k == i || !continuous_real(s) || !continuous_real(d) {
            return Err(format!(
                "row {}: derivative of {}: both must be distinct continuous Real rows",
                d.name, s.name
            ));
        }
        if seen.contains(&k) {
            return Err(format!(
                "row {}: state {} has two derivatives",
                d.name, s.name
            ));
        }
        seen.push(k);
    }
    Ok(())
}

/// Checks the table against a model with `n_indicators` event
/// indicators: exactly that many indicator rows, each a continuous Real.
pub fn check_indicators<C, S>(table: &[Var<C, S>], n_indicators: usize) -> Result<(), String> {
    let rows: Vec<_> = table.iter().filter(|v| v.event_indicator).collect();
    if rows.len() != n_indicators {
        return Err(format!(
            "the table has {} event-indicator rows, and the model {n_indicators} event indicators",
            rows.len()
        ));
    }
    match rows
        .iter()
        .find(|v| v.ty != VarType::Real || v.variability != Variability::Continuous)
    {
        Some(v) => Err(format!(
            "row {}: an event indicator must be a continuous Real",
            v.name
        )),
        None => Ok(()),
    }
}

/// Value reference of a variable by name.
pub fn vr_of<C, S>(table: &[Var<C, S>], name: &str) -> Option<u32> {
    table.iter().position(|v| v.name == name).map(|i| i as u32)
}

/// Number of input slots the table uses (highest `Input(k)` + 1).
pub fn n_inputs<C, S>(table: &[Var<C, S>]) -> usize {
    table
        .iter()
        .filter_map(|v| match v.access {
            Access::Input(k) => Some(k + 1),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

/// Writes every parameter, in table order.
pub fn save_params<C, S>(table: &[Var<C, S>], cfg: &C, w: &mut Writer) {
    for v in table {
        if let Access::Param { get, .. } = v.access {
            w.f64(get(cfg));
        }
    }
}

/// The inverse of [`save_params`], starting from `C::default()`; a value
/// outside its row's range is refused (a forged blob).
pub fn load_params<C: Default, S>(table: &[Var<C, S>], r: &mut Reader) -> Result<C, BlobError> {
    let mut cfg = C::default();
    for v in table {
        if let Access::Param { set, .. } = v.access {
            let x = r.f64()?;
            if !v.admits(x) {
                return Err(BlobError::Invalid("parameter (out of its declared range)"));
            }
            set(&mut cfg, x);
        }
    }
    Ok(cfg)
}

/// Every parameter within the min/max its row declares.
pub fn check_ranges<C, S>(table: &[Var<C, S>], cfg: &C) -> Result<(), ParamError> {
    for v in table {
        if let Access::Param { get, .. } = v.access {
            let x = get(cfg);
            if !v.admits(x) {
                return Err(ParamError {
                    name: v.name,
                    value: x,
                    rule: v.range_rule(),
                });
            }
        }
    }
    Ok(())
}
