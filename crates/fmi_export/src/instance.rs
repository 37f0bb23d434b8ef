//! One FMU instance behind the C ABI: the FMI 2.0 state machine, get/set
//! through the model's variable table, and doStep (the model-exchange calls
//! are in `instance_me.rs`). Safe Rust with typed errors; `ffi.rs` turns
//! them into fmi2Status and log messages.

use crate::blob::{BlobError, Reader, Writer};
use crate::log::{Category, Logger};
use crate::vars::{self, Access, Var};
use crate::{Model, ParamError, Ramp};
use model_description::{Causality, VarType};

pub use crate::phase::{allowed, allowed3, Kind, Phase, Standard};

/// Everything that went wrong in a call, with what the log message needs.
#[derive(Debug, Clone, PartialEq)]
pub enum FmiError {
    IllegalCall {
        mode: Phase,
        standard: Standard,
    },
    Null {
        arg: &'static str,
    },
    UnknownVr {
        vr: u32,
    },
    WrongType {
        vr: u32,
        name: &'static str,
        want: VarType,
        /// whose type names the message uses
        standard: Standard,
    },
    NotSettable {
        name: &'static str,
        why: String,
    },
    BadValue {
        name: &'static str,
        value: f64,
        rule: String,
    },
    /// a function of the other kind of instance (fmi2DoStep on a
    /// model-exchange instance, fmi2SetTime on a co-simulation one)
    WrongKind {
        function: Kind,
        instance: Kind,
    },
    Invalid(String),
    /// a step that could not be completed: fmi2Discard
    Discard(String),
    Unsupported(&'static str),
}

impl std::fmt::Display for FmiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FmiError::IllegalCall { mode, standard } => {
                write!(f, "illegal call in state {}", mode.name_in(*standard))
            }
            FmiError::Null { arg } => write!(f, "argument {arg} is NULL"),
            FmiError::UnknownVr { vr } => write!(f, "unknown value reference {vr}"),
            FmiError::WrongType {
                vr,
                name,
                want,
                standard,
            } => write!(
                f,
                "value reference {vr} ({name}) is not of type {}",
                standard.type_name(*want)
            ),
            FmiError::NotSettable { name, why } => write!(f, "{name} cannot be set: {why}"),
            FmiError::BadValue { name, value, rule } => {
                write!(f, "{name} = {value:?} is invalid: {rule}")
            }
            FmiError::WrongKind { function, instance } => write!(
                f,
                "not available: a {} function, and this instance is {} (as it was instantiated)",
                function.name(),
                instance.name()
            ),
            FmiError::Invalid(m) | FmiError::Discard(m) => f.write_str(m),
            FmiError::Unsupported(m) => f.write_str(m),
        }
    }
}

pub type FmiResult<T = ()> = Result<T, FmiError>;

impl From<ParamError> for FmiError {
    fn from(e: ParamError) -> Self {
        FmiError::BadValue {
            name: e.name,
            value: e.value,
            rule: e.rule,
        }
    }
}

/// The part of an instance that an FMU state saves and restores.
#[derive(Clone)]
pub struct Core<M: Model> {
    pub mode: Phase,
    pub model: M,
    /// inputs as set by the master, applied at the next doStep
    pub inputs: Vec<Ramp>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// current communication point
    pub t_comm: f64,
    pub last_successful_time: f64,
    snapshot: M::Snapshot,
    pub(crate) dirty: bool,
    /// `inputs` changed since the model was last given them
    pub(crate) inputs_pending: bool,
}

impl<M: Model> Default for Core<M> {
    fn default() -> Self {
        Core {
            mode: Phase::Instantiated,
            model: M::new(M::Config::default()),
            inputs: vec![Ramp::default(); vars::n_inputs(M::vars())],
            start_time: 0.0,
            stop_time: None,
            t_comm: 0.0,
            last_successful_time: 0.0,
            snapshot: M::Snapshot::default(),
            dirty: true,
            inputs_pending: true,
        }
    }
}

impl<M: Model> Core<M> {
    /// The FMU state as bytes (fmi2SerializeFMUstate); `interface` tags the
    /// FMU interface so that another FMU's blob is refused. The first word
    /// is the phase, with [`ME_TAG`] added for a model-exchange instance: a
    /// co-simulation blob is what it was before Model Exchange existed, and
    /// an older FMU refuses a model-exchange blob for its unknown phase.
    pub fn serialize(&self, interface: u64, kind: Kind) -> Vec<u8> {
        let mut w = Writer::default();
        let tag = if kind == Kind::ModelExchange {
            ME_TAG
        } else {
            0
        };
        w.u64(self.mode as u64 | tag);
        vars::save_params(M::vars(), self.model.config(), &mut w);
        self.model.save(&mut w);
        for r in &self.inputs {
            r.save(&mut w);
        }
        w.f64(self.start_time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        w.f64(self.t_comm);
        w.f64(self.last_successful_time);
        w.finish(interface)
    }

    /// The inverse of [`Core::serialize`], checking the frame and the
    /// content; with the kind of instance the blob was saved from.
    pub fn deserialize(bytes: &[u8], interface: u64) -> Result<(Core<M>, Kind), BlobError> {
        let mut r = Reader::open(bytes, interface)?;
        let word = r.u64()?;
        let kind = if word & ME_TAG != 0 {
            Kind::ModelExchange
        } else {
            Kind::CoSimulation
        };
        let mode = Phase::from_bits(word & !ME_TAG)
            .filter(|&p| kind.phases() & p as u32 != 0)
            .ok_or(BlobError::Invalid("instance state"))?;
        let cfg = vars::load_params(M::vars(), &mut r)?;
        let model = M::load(cfg, &mut r)?;
        let inputs = (0..vars::n_inputs(M::vars()))
            .map(|_| Ramp::load(&mut r))
            .collect::<Result<Vec<_>, _>>()?;
        let start_time = r.f64()?;
        let has_stop = r.bool()?;
        let stop = r.f64()?;
        let t_comm = r.f64()?;
        let last_successful_time = r.f64()?;
        r.done()?;
        if ![start_time, stop, t_comm, last_successful_time]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(BlobError::Invalid("time"));
        }
        if model.is_started() && !M::snapshot_is_finite(&model.snapshot()) {
            return Err(BlobError::Invalid(
                "state (its outputs would not be finite)",
            ));
        }
        let core = Core {
            mode,
            model,
            inputs,
            start_time,
            stop_time: has_stop.then_some(stop),
            t_comm,
            last_successful_time,
            snapshot: M::Snapshot::default(),
            dirty: true,
            inputs_pending: true,
        };
        Ok((core, kind))
    }
}

/// Marks the phase word of a model-exchange instance's serialized state.
pub const ME_TAG: u64 = 1 << 32;

/// How a model-exchange run starts ([`crate::Exchange::start_exchange`]),
/// captured where the model type is known to implement
/// [`crate::Exchange`], so that the common functions, generic over any
/// [`Model`], can start either kind of run.
pub type StartFn<M> = fn(&mut M, f64) -> Result<(), ParamError>;

/// An FMU instance.
pub struct Instance<M: Model> {
    pub logger: Logger,
    pub core: Core<M>,
    /// `Some` for a model-exchange instance ([`Instance::new_exchange`])
    pub(crate) start_exchange: Option<StartFn<M>>,
    /// whose C functions made it (names in messages, handle tags)
    pub standard: Standard,
}

/// Relative slack for communication points that masters accumulate with round-off.
const T_SLACK: f64 = 1e-9;

impl<M: Model> Instance<M> {
    /// A co-simulation instance.
    pub fn new(logger: Logger) -> Instance<M> {
        Instance {
            logger,
            core: Core::default(),
            start_exchange: None,
            standard: Standard::Fmi2,
        }
    }

    pub fn kind(&self) -> Kind {
        match self.start_exchange {
            Some(_) => Kind::ModelExchange,
            None => Kind::CoSimulation,
        }
    }

    /// For a function of one kind of instance only: refused on the other
    /// kind (the instance stays in its state, as after any illegal call).
    pub fn check_kind(&self, function: Kind) -> FmiResult {
        if self.kind() == function {
            Ok(())
        } else {
            Err(FmiError::WrongKind {
                function,
                instance: self.kind(),
            })
        }
    }

    /// Starts `model` at `t0` as the kind of run `start_exchange` says.
    fn start_model(
        start_exchange: Option<StartFn<M>>,
        model: &mut M,
        t0: f64,
    ) -> Result<(), ParamError> {
        match start_exchange {
            Some(start) => start(model, t0),
            None => model.start(t0),
        }
    }

    /// A serialized FMU state for this instance: refused if another kind
    /// of instance saved it.
    pub fn load_state(&self, bytes: &[u8]) -> FmiResult<Core<M>> {
        let (core, kind) = Core::<M>::deserialize(bytes, M::interface().tag())
            .map_err(|e| FmiError::Invalid(e.to_string()))?;
        if kind != self.kind() {
            return Err(FmiError::Invalid(format!(
                "the serialized state is of a {} instance, and this instance is {}",
                kind.name(),
                self.kind().name()
            )));
        }
        Ok(core)
    }

    pub fn check_mode(&self, mask: u32) -> FmiResult {
        if self.core.mode as u32 & mask != 0 {
            Ok(())
        } else {
            Err(FmiError::IllegalCall {
                mode: self.core.mode,
                standard: self.standard,
            })
        }
    }

    /// The row of `vr`, if it is of type `want` (a mismatch is named in
    /// `standard`'s type names).
    fn var(
        standard: Standard,
        vr: u32,
        want: VarType,
    ) -> FmiResult<&'static Var<M::Config, M::Snapshot>> {
        let v = M::vars()
            .get(vr as usize)
            .ok_or(FmiError::UnknownVr { vr })?;
        if v.ty != want {
            return Err(FmiError::WrongType {
                vr,
                name: v.name,
                want,
                standard,
            });
        }
        Ok(v)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> FmiResult {
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && (1e-14..1.0).contains(&tol)) {
                return Err(FmiError::BadValue {
                    name: "tolerance",
                    value: tol,
                    rule: "must be in [1e-14, 1)".into(),
                });
            }
        }
        if !start.is_finite() {
            return Err(FmiError::BadValue {
                name: "startTime",
                value: start,
                rule: "must be finite".into(),
            });
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(FmiError::BadValue {
                    name: "stopTime",
                    value: stop,
                    rule: format!("must be finite and >= startTime = {start:?}"),
                });
            }
        }
        if let Some(tol) = tolerance {
            self.core.model.set_tolerance(tol);
        }
        self.core.start_time = start;
        self.core.stop_time = stop;
        // inputs set before initialization are anchored at the start time
        self.core.t_comm = start;
        self.core.dirty = true;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> FmiResult {
        self.core.mode = Phase::InitializationMode;
        self.core.dirty = true;
        Ok(())
    }

    /// Starts the run at the start time; the model checks the rules between
    /// parameters (each one is within its row's range already: sets and
    /// loaded blobs are checked against the table).
    /// A warning about the parameters ([`Model::start_warning`]) is handed
    /// back for the C layer to log and to return fmi2Warning with.
    /// A model-exchange instance then is in EventMode (FMI 2.0, 3.2.3).
    pub fn exit_initialization_mode(&mut self) -> FmiResult<Option<String>> {
        let t0 = self.core.start_time;
        Self::start_model(self.start_exchange, &mut self.core.model, t0)?;
        self.core.model.set_inputs(&self.core.inputs);
        self.core.inputs_pending = false;
        self.core.t_comm = t0;
        self.core.last_successful_time = t0;
        self.core.mode = match self.kind() {
            Kind::ModelExchange => Phase::EventMode,
            Kind::CoSimulation => Phase::StepComplete,
        };
        self.core.dirty = true;
        self.logger.log(
            Category::Events,
            format_args!("initialized at t = {t0:?} s"),
        );
        Ok(self.core.model.start_warning())
    }

    pub fn terminate(&mut self) -> FmiResult {
        if let Some(line) = self.core.model.summary() {
            self.logger.log(
                Category::Solver,
                format_args!("{line}, t = {:?} s", self.core.model.t()),
            );
        }
        self.core.mode = Phase::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) {
        self.core = Core::default();
        self.logger
            .log(Category::Events, format_args!("reset to the start values"));
    }

    /// Outputs are computed once after a change, then served from the snapshot.
    fn snapshot(&mut self) -> FmiResult<&M::Snapshot> {
        if self.core.dirty {
            if self.core.model.is_started() && self.core.inputs_pending {
                // inputs set since the last step: the outputs show them now
                // (the value after a jump), computed on a copy, so that the
                // model takes only the inputs doStep hands it and a read
                // between a set and a doStep changes nothing of the run
                let mut trial = self.core.model.clone();
                trial.set_inputs(&self.core.inputs);
                trial.refresh_snapshot(&mut self.core.snapshot);
            } else if self.core.model.is_started() {
                self.core.model.refresh_snapshot(&mut self.core.snapshot);
            } else {
                // initialization mode: outputs of the start values
                let mut trial = self.core.model.clone();
                Self::start_model(self.start_exchange, &mut trial, self.core.start_time)?;
                trial.set_inputs(&self.core.inputs);
                self.core.snapshot = trial.snapshot();
            }
            self.core.dirty = false;
        }
        Ok(&self.core.snapshot)
    }

    /// Value of one variable as f64 (Integer and Boolean too).
    fn get(&mut self, v: &Var<M::Config, M::Snapshot>) -> FmiResult<f64> {
        Ok(match v.access {
            Access::Time => {
                if self.core.model.is_started() {
                    self.core.model.t()
                } else {
                    self.core.start_time
                }
            }
            Access::Param { get, .. } => get(self.core.model.config()),
            Access::Calculated(get) => get(self.core.model.config()),
            Access::CalculatedAtStart(get) => get(self.snapshot()?),
            Access::Input(k) => self.core.inputs[k].at(self.core.t_comm),
            Access::Output(get) | Access::Local(get) => get(self.snapshot()?),
        })
    }

    pub fn get_values(&mut self, ty: VarType, vrs: &[u32], out: &mut [f64]) -> FmiResult {
        self.get_values_with(ty, vrs, |i, x| out[i] = x)
    }

    /// Hands value i of `vrs` to `put` (the C layer converts and stores it
    /// in the master's array, with no buffer in between).
    pub fn get_values_with(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        mut put: impl FnMut(usize, f64),
    ) -> FmiResult {
        for (i, &vr) in vrs.iter().enumerate() {
            let v = Self::var(self.standard, vr, ty)?;
            let o = self.get(v)?;
            if !o.is_finite() {
                // never a NaN or an infinity with fmi2OK
                return Err(FmiError::Invalid(format!(
                    "{} is not finite at t = {:?} s (the run has failed)",
                    v.name,
                    self.core.model.t()
                )));
            }
            put(i, o);
        }
        Ok(())
    }

    /// Checks one value against the table and the current state, without applying it.
    fn check_set(&self, v: &Var<M::Config, M::Snapshot>, value: f64) -> FmiResult {
        let mode = self.core.mode;
        let why = match v.access {
            Access::Param { .. } => {
                if matches!(mode, Phase::Instantiated | Phase::InitializationMode) {
                    None
                } else {
                    Some(format!(
                        "a fixed parameter can only be set in Instantiated or InitializationMode, not in state {}",
                        mode.name()
                    ))
                }
            }
            Access::Input(_) => None,
            Access::Time => Some("it is the independent variable".into()),
            Access::Calculated(_) | Access::CalculatedAtStart(_) => {
                Some("it is a calculated parameter".into())
            }
            Access::Output(_) => Some("it is an output".into()),
            Access::Local(_) => Some(
                "it is a local variable (a continuous state is set with SetContinuousStates)"
                    .into(),
            ),
        };
        if let Some(why) = why {
            return Err(FmiError::NotSettable { name: v.name, why });
        }
        if !v.admits(value) {
            return Err(FmiError::BadValue {
                name: v.name,
                value,
                rule: v.range_rule(),
            });
        }
        Ok(())
    }

    fn apply_set(&mut self, v: &Var<M::Config, M::Snapshot>, value: f64) {
        match v.access {
            Access::Param { set, .. } => set(self.core.model.config_mut(), value),
            Access::Input(k) => {
                self.core.inputs[k] = Ramp {
                    value,
                    slope: 0.0,
                    t0: self.core.t_comm,
                };
                self.core.inputs_pending = true;
            }
            _ => unreachable!("check_set refuses the other kinds"),
        }
        self.core.dirty = true;
    }

    /// Sets all values or none: every value is checked before any is applied.
    pub fn set_values(&mut self, ty: VarType, vrs: &[u32], values: &[f64]) -> FmiResult {
        self.set_values_with(ty, &vrs[..values.len().min(vrs.len())], |i| values[i])
    }

    /// [`Instance::set_values`] with value i of `vrs` from `value` (the C
    /// layer reads and converts it from the master's array, no buffer).
    pub fn set_values_with(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        value: impl Fn(usize) -> f64,
    ) -> FmiResult {
        for (i, &vr) in vrs.iter().enumerate() {
            self.check_set(Self::var(self.standard, vr, ty)?, value(i))?;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.apply_set(Self::var(self.standard, vr, ty)?, value(i));
        }
        // Model Exchange: the model sees its inputs at once (there is no
        // step to hand them over at)
        if self.kind() == Kind::ModelExchange
            && self.core.inputs_pending
            && self.core.model.is_started()
        {
            self.core.model.set_inputs(&self.core.inputs);
            self.core.inputs_pending = false;
        }
        Ok(())
    }

    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> FmiResult {
        let mut slots = Vec::with_capacity(vrs.len());
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let v = Self::var(self.standard, vr, VarType::Real)?;
            let Access::Input(k) = v.access else {
                return Err(FmiError::NotSettable {
                    name: v.name,
                    why: "input derivatives can only be set for inputs".into(),
                });
            };
            if order != 1 {
                return Err(FmiError::BadValue {
                    name: v.name,
                    value: order as f64,
                    rule: "derivative order must be 1 (the FMU interpolates inputs linearly)"
                        .into(),
                });
            }
            if !value.is_finite() {
                return Err(FmiError::BadValue {
                    name: v.name,
                    value,
                    rule: "the derivative must be finite".into(),
                });
            }
            slots.push((k, value));
        }
        let t = self.core.t_comm;
        for (k, slope) in slots {
            let r = &mut self.core.inputs[k];
            *r = Ramp {
                value: r.at(t),
                slope,
                t0: t,
            };
        }
        self.core.inputs_pending = true;
        self.core.dirty = true;
        Ok(())
    }

    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> FmiResult {
        let standard = self.standard;
        let snap = self.snapshot()?;
        for ((&vr, &order), o) in vrs.iter().zip(orders).zip(out.iter_mut()) {
            let v = Self::var(standard, vr, VarType::Real)?;
            if v.causality != Causality::Output {
                return Err(FmiError::Invalid(format!("{} is not an output", v.name)));
            }
            if order != 1 {
                return Err(FmiError::BadValue {
                    name: v.name,
                    value: order as f64,
                    rule: "only order 1 is provided (maxOutputDerivativeOrder = 1)".into(),
                });
            }
            *o = M::output_derivative(snap, vr as usize).ok_or_else(|| {
                FmiError::Invalid(format!(
                    "the derivative of {} is not known to the model",
                    v.name
                ))
            })?;
        }
        Ok(())
    }

    pub fn do_step(&mut self, current: f64, h: f64) -> FmiResult {
        let t = self.core.t_comm;
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::BadValue {
                name: "communicationStepSize",
                value: h,
                rule: "must be finite and > 0".into(),
            });
        }
        if !current.is_finite() || (current - t).abs() > T_SLACK * t.abs().max(1.0) {
            return Err(FmiError::BadValue {
                name: "currentCommunicationPoint",
                value: current,
                rule: format!("must equal the FMU time {t:?} s (last point + last step)"),
            });
        }
        let t_end = current + h;
        if let Some(stop) = self.core.stop_time {
            if t_end > stop + T_SLACK * stop.abs().max(1.0) {
                return Err(FmiError::BadValue {
                    name: "communicationStepSize",
                    value: h,
                    rule: format!("the step ends at {t_end:?} s, after the stop time {stop:?} s"),
                });
            }
        }
        // the model keeps the inputs it was given: hand them over only when
        // the master has set some since
        if self.core.inputs_pending {
            self.core.model.set_inputs(&self.core.inputs);
            self.core.inputs_pending = false;
        }
        self.core.dirty = true;
        match self.core.model.advance(t_end) {
            Ok(()) => {
                if !self.core.model.is_finite() {
                    self.core.mode = Phase::StepFailed;
                    return Err(FmiError::Discard(format!(
                        "the solution is not finite at t = {t_end:?} s"
                    )));
                }
                self.core.t_comm = t_end;
                self.core.last_successful_time = t_end;
                Ok(())
            }
            Err(e) => {
                self.core.mode = Phase::StepFailed;
                self.core.last_successful_time = self.core.model.t();
                Err(FmiError::Discard(format!(
                    "step from {current:?} s to {t_end:?} s failed: {e}; last successful time {:?} s",
                    self.core.model.t()
                )))
            }
        }
    }
}
