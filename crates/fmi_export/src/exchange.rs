//! What a model offers for FMI 2.0 Model Exchange, beyond [`Model`]: the
//! master owns the time and the continuous states and integrates them with
//! its own solver; the model computes their derivatives and its event
//! indicators, and handles its events. The glue keeps the ME state machine
//! and the C functions; the model knows nothing of either.

use crate::{Model, ParamError};

/// What one fmi2NewDiscreteStates found at the current event (whether the
/// states jumped, the glue finds by comparing them).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventUpdate {
    /// the next time event, strictly after the current time
    /// (nextEventTimeDefined, nextEventTime)
    pub next_time: Option<f64>,
    /// the model asks the master to stop (terminateSimulation)
    pub terminate: bool,
}

/// A model that the glue can also serve as Model Exchange.
///
/// Call order, as the glue makes it:
/// - fmi2ExitInitializationMode: [`Exchange::start_exchange`] (instead of
///   [`Model::start`]); the instance is then in event mode;
/// - fmi2NewDiscreteStates: [`Exchange::update_discrete_states`] (once per
///   call; the glue reports newDiscreteStatesNeeded = false, finds
///   valuesOfContinuousStatesChanged and nominalsOfContinuousStatesChanged
///   by comparing [`Exchange::states`] and [`Exchange::nominals`] before and
///   after the call, and refuses a `next_time` that is
///   not after the current time);
/// - fmi2SetTime, fmi2SetContinuousStates, fmi2GetContinuousStates,
///   fmi2GetDerivatives, fmi2GetEventIndicators,
///   fmi2GetNominalsOfContinuousStates: the functions of the same name,
///   with slices of exactly [`Exchange::N_STATES`] or
///   [`Exchange::N_INDICATORS`] values (the glue checks the lengths, NULL
///   pointers and that the states and time it is given are finite; a
///   non-finite derivative or indicator becomes fmi2Discard). Before
///   fmi2ExitInitializationMode (fmi2GetContinuousStates and
///   fmi2GetEventIndicators in InitializationMode,
///   fmi2GetNominalsOfContinuousStates in Instantiated) they run on a copy
///   started with [`Exchange::start_exchange`]: every method here sees a
///   started model;
/// - fmi2CompletedIntegratorStep, fmi2EnterEventMode and
///   fmi2EnterContinuousTimeMode: [`Exchange::completed_step`], so that
///   statistics see the states the master hands over at each accepted
///   step and on both sides of each event;
/// - inputs set by the master reach the model at once through
///   [`Model::set_inputs`] (ramps without slope: input derivatives do not
///   apply in ME); outputs come from [`Model::snapshot`] as in
///   co-simulation, at the time and states last set.
///
/// The glue exports it with [`crate::export_fmi2_me!`] and describes it with
/// [`crate::describe_exchange`]; the table's derivative rows
/// ([`crate::Var::derivative`], [`crate::Var::derivative_of`]) are the state
/// vector, in table order, and must number [`Exchange::N_STATES`].
pub trait Exchange: Model {
    /// The number of continuous states (numberOfContinuousStates).
    const N_STATES: usize;
    /// The number of event indicators (numberOfEventIndicators).
    const N_INDICATORS: usize;

    /// Starts a model-exchange run at `t0` with the states given by the
    /// parameters (fmi2ExitInitializationMode); refuses bad parameters as
    /// [`Model::start`] does.
    fn start_exchange(&mut self, t0: f64) -> Result<(), ParamError>;
    fn set_time(&mut self, t: f64);
    fn set_states(&mut self, x: &[f64]);
    fn states(&self, x: &mut [f64]);
    /// Typical magnitudes of the states, for the master's error control.
    fn nominals(&self, x: &mut [f64]);
    fn derivatives(&self, dx: &mut [f64]);
    fn event_indicators(&self, z: &mut [f64]);
    /// Handles the event at the current time and states (road edges, the
    /// opening of a statistics window, ...).
    fn update_discrete_states(&mut self) -> EventUpdate;
    /// The current time and states are a point of the trajectory.
    fn completed_step(&mut self);
}
