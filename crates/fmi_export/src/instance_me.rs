//! The model-exchange calls of an instance (FMI 2.0, chapter 3): the master
//! owns time and states, the glue hands them to the model ([`Exchange`])
//! and keeps the modes. Lengths and pointers are checked in `ffi_me.rs`;
//! here the values.

use crate::instance::{FmiError, FmiResult, Instance, Phase};
use crate::log::{Category, Logger};
use crate::Exchange;

/// What fmi2NewDiscreteStates reports (fmi2EventInfo, field for field).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

impl<M: Exchange> Instance<M> {
    /// A model-exchange instance (fmi2Instantiate with fmi2ModelExchange).
    pub fn new_exchange(logger: Logger) -> Instance<M> {
        let mut inst = Instance::new(logger);
        inst.start_exchange = Some(M::start_exchange);
        inst
    }

    /// `f` on the model if it runs; before fmi2ExitInitializationMode (or
    /// if it never started) on a copy started from the current parameters,
    /// so that every [`Exchange`] method sees a started model.
    fn with_started<T>(&self, f: impl FnOnce(&M) -> T) -> FmiResult<T> {
        if self.core.model.is_started() {
            return Ok(f(&self.core.model));
        }
        let mut trial = self.core.model.clone();
        trial.start_exchange(self.core.start_time)?;
        trial.set_inputs(&self.core.inputs);
        Ok(f(&trial))
    }

    pub fn get_continuous_states(&self, x: &mut [f64]) -> FmiResult {
        self.with_started(|m| m.states(x))
    }

    /// fmi2Discard when a value is not finite: FMI 2.0 asks the integrator
    /// to retry with a smaller step then (the state left the model's domain).
    pub fn get_derivatives(&self, dx: &mut [f64]) -> FmiResult {
        self.with_started(|m| m.derivatives(dx))?;
        self.check_finite("derivative", dx)
    }

    pub fn get_event_indicators(&self, z: &mut [f64]) -> FmiResult {
        self.with_started(|m| m.event_indicators(z))?;
        self.check_finite("event indicator", z)
    }

    /// Nominals must be finite and positive: the master scales its error
    /// control by them.
    pub fn get_nominals(&self, x: &mut [f64]) -> FmiResult {
        self.with_started(|m| m.nominals(x))?;
        match x.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            Some(i) => Err(FmiError::Invalid(format!(
                "the model's nominal of state {i} is {:?}, not finite and > 0",
                x[i]
            ))),
            None => Ok(()),
        }
    }

    fn check_finite(&self, what: &str, v: &[f64]) -> FmiResult {
        match v.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(FmiError::Discard(format!(
                "{what} {i} is {:?} at t = {:?} s (the states are outside the model's domain)",
                v[i],
                self.core.model.t()
            ))),
            None => Ok(()),
        }
    }

    pub fn set_time(&mut self, t: f64) -> FmiResult {
        if !t.is_finite() {
            return Err(FmiError::BadValue {
                name: "time",
                value: t,
                rule: "must be finite".into(),
            });
        }
        self.core.model.set_time(t);
        // inputs set from now on are anchored here
        self.core.t_comm = t;
        self.core.dirty = true;
        Ok(())
    }

    /// All states or none: each is checked before the model sees them.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> FmiResult {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(FmiError::Invalid(format!(
                "x[{i}] = {:?} is not finite; the states are unchanged",
                x[i]
            )));
        }
        self.core.model.set_states(x);
        self.core.dirty = true;
        Ok(())
    }

    /// fmi2EnterEventMode: the states before the event are a point of the
    /// trajectory.
    pub fn enter_event_mode(&mut self) -> FmiResult {
        self.core.model.completed_step();
        self.core.mode = Phase::EventMode;
        self.core.dirty = true;
        Ok(())
    }

    /// fmi2NewDiscreteStates: the model handles the event once; the glue
    /// finds whether its states or nominals changed by comparing them, and
    /// checks that a next time event lies ahead.
    pub fn new_discrete_states(&mut self) -> FmiResult<EventInfo> {
        let m = &mut self.core.model;
        let t = m.t();
        let mut before = vec![0.0; 2 * M::N_STATES];
        let mut after = vec![0.0; 2 * M::N_STATES];
        let (x0, n0) = before.split_at_mut(M::N_STATES);
        m.states(x0);
        m.nominals(n0);
        let update = m.update_discrete_states();
        let (x1, n1) = after.split_at_mut(M::N_STATES);
        m.states(x1);
        m.nominals(n1);
        self.core.dirty = true;
        if let Some(next) = update.next_time {
            if !(next.is_finite() && next > t) {
                return Err(FmiError::Invalid(format!(
                    "the model's next time event {next:?} s is not after the current time {t:?} s"
                )));
            }
        }
        let changed =
            |a: &[f64], b: &[f64]| a.iter().zip(b).any(|(p, q)| p.to_bits() != q.to_bits());
        let info = EventInfo {
            new_discrete_states_needed: false,
            terminate_simulation: update.terminate,
            nominals_changed: changed(n0, n1),
            values_changed: changed(x0, x1),
            next_event_time: update.next_time,
        };
        self.logger.log(
            Category::Events,
            format_args!(
                "event at t = {t:?} s: states changed {}, next time event {}",
                info.values_changed,
                info.next_event_time
                    .map_or("none".into(), |n| format!("at {n:?} s"))
            ),
        );
        Ok(info)
    }

    /// fmi2EnterContinuousTimeMode: the states after the event are a point
    /// of the trajectory too.
    pub fn enter_continuous_time_mode(&mut self) -> FmiResult {
        self.core.model.completed_step();
        self.core.mode = Phase::ContinuousTimeMode;
        self.core.dirty = true;
        Ok(())
    }

    /// fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation).
    /// No step events: the models of this glue need none.
    pub fn completed_integrator_step(&mut self) -> FmiResult<(bool, bool)> {
        self.core.model.completed_step();
        self.core.dirty = true;
        if !self.core.model.is_finite() {
            return Err(FmiError::Invalid(format!(
                "the run is not finite at t = {:?} s",
                self.core.model.t()
            )));
        }
        Ok((false, false))
    }
}
