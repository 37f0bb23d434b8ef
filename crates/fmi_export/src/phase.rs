//! The states of an FMU instance and, per C function, the states it may be
//! called in (FMI 2.0, sections 3.2.3 and 4.2.4; FMI 3.0, sections 2.3,
//! 3.2 and 4.2; as the Reference-FMUs spell them out). The co-simulation
//! and model-exchange states are disjoint bits except Instantiated,
//! InitializationMode, Terminated and Error, so one mask per function
//! serves both kinds of instance. Both standards share the states: FMI
//! 3.0's Step Mode is FMI 2.0's StepComplete, its Step Discarded (the
//! Reference-FMUs' name for the state after a discarded fmi3DoStep) is
//! StepFailed; [`allowed`] holds the FMI 2.0 masks, [`allowed3`] the FMI
//! 3.0 ones.

/// The standard whose C functions made an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

impl Standard {
    /// Marks the instance handles of this standard, so that a component of
    /// one standard is refused by the functions of the other.
    pub(crate) fn salt(self) -> u64 {
        match self {
            Standard::Fmi2 => 0,
            Standard::Fmi3 => 0x3333_0000_0000_0003,
        }
    }

    /// The prefix of its C functions.
    pub fn prefix(self) -> &'static str {
        match self {
            Standard::Fmi2 => "fmi2",
            Standard::Fmi3 => "fmi3",
        }
    }

    /// The name of a variable type in this standard (for log messages):
    /// FMI 2.0's Real and Integer are FMI 3.0's Float64 and Int32.
    pub fn type_name(self, ty: model_description::VarType) -> &'static str {
        use model_description::VarType::*;
        match (self, ty) {
            (Standard::Fmi2, Real) => "Real",
            (Standard::Fmi2, Integer) => "Integer",
            (Standard::Fmi3, Real) => "Float64",
            (Standard::Fmi3, Integer) => "Int32",
            (_, Boolean) => "Boolean",
        }
    }
}

/// What an instance serves: fmi2Instantiate's fmuType.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    ModelExchange,
    CoSimulation,
}

impl Kind {
    /// fmi2Type: fmi2ModelExchange = 0, fmi2CoSimulation = 1.
    pub fn from_fmu_type(t: i32) -> Option<Kind> {
        match t {
            0 => Some(Kind::ModelExchange),
            1 => Some(Kind::CoSimulation),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Kind::ModelExchange => "Model Exchange",
            Kind::CoSimulation => "Co-Simulation",
        }
    }

    /// The phases an instance of this kind can be in.
    pub fn phases(self) -> u32 {
        use Phase::*;
        let both =
            Instantiated as u32 | InitializationMode as u32 | Terminated as u32 | Error as u32;
        both | match self {
            Kind::ModelExchange => EventMode as u32 | ContinuousTimeMode as u32,
            Kind::CoSimulation => StepComplete as u32 | StepFailed as u32,
        }
    }
}

/// FMI 2.0 states (a bit each, for the allowed-state masks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    Terminated = 16,
    Error = 32,
    EventMode = 64,
    ContinuousTimeMode = 128,
}

impl Phase {
    pub const ALL: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::StepComplete => "StepComplete",
            Phase::StepFailed => "StepFailed",
            Phase::Terminated => "Terminated",
            Phase::Error => "Error",
            Phase::EventMode => "EventMode",
            Phase::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// The state's name in `standard` (for log messages).
    pub fn name_in(self, standard: Standard) -> &'static str {
        match (standard, self) {
            (Standard::Fmi3, Phase::StepComplete) => "StepMode",
            (Standard::Fmi3, Phase::StepFailed) => "StepDiscarded",
            _ => self.name(),
        }
    }

    /// The phase of bit value `bits` (for loading a saved state).
    pub fn from_bits(bits: u64) -> Option<Phase> {
        Phase::ALL.into_iter().find(|&p| p as u64 == bits)
    }
}

/// Allowed-state masks, one per C function.
pub mod allowed {
    use super::Phase::*;
    const ANY: u32 = Instantiated as u32
        | InitializationMode as u32
        | StepComplete as u32
        | StepFailed as u32
        | Terminated as u32
        | Error as u32
        | EventMode as u32
        | ContinuousTimeMode as u32;
    const ME_RUNNING: u32 = EventMode as u32 | ContinuousTimeMode as u32;
    pub const SET_DEBUG_LOGGING: u32 = ANY;
    pub const SETUP_EXPERIMENT: u32 = Instantiated as u32;
    pub const ENTER_INIT: u32 = Instantiated as u32;
    pub const EXIT_INIT: u32 = InitializationMode as u32;
    pub const TERMINATE: u32 = StepComplete as u32 | StepFailed as u32 | ME_RUNNING;
    pub const RESET: u32 = ANY;
    pub const GET: u32 = ANY & !(Instantiated as u32);
    /// Reals: also in ContinuousTimeMode (continuous inputs only; all
    /// inputs of these models are continuous).
    pub const SET_REAL: u32 = Instantiated as u32
        | InitializationMode as u32
        | StepComplete as u32
        | EventMode as u32
        | ContinuousTimeMode as u32;
    /// Integers, Booleans and Strings are discrete: not in ContinuousTimeMode.
    pub const SET_INT: u32 =
        Instantiated as u32 | InitializationMode as u32 | StepComplete as u32 | EventMode as u32;
    pub const FMU_STATE: u32 = ANY;
    pub const DIRECTIONAL: u32 = GET;

    // co-simulation only
    pub const SET_INPUT_DERIVATIVES: u32 =
        Instantiated as u32 | InitializationMode as u32 | StepComplete as u32;
    pub const GET_OUTPUT_DERIVATIVES: u32 =
        StepComplete as u32 | StepFailed as u32 | Terminated as u32 | Error as u32;
    pub const DO_STEP: u32 = StepComplete as u32;
    pub const STATUS: u32 = StepComplete as u32 | StepFailed as u32 | Terminated as u32;
    /// CancelStep is only legal while an asynchronous step runs; this FMU has none.
    pub const CANCEL_STEP: u32 = 0;

    // model exchange only
    pub const ENTER_EVENT_MODE: u32 = ME_RUNNING;
    pub const NEW_DISCRETE_STATES: u32 = EventMode as u32;
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = EventMode as u32;
    pub const COMPLETED_INTEGRATOR_STEP: u32 = ContinuousTimeMode as u32;
    pub const SET_TIME: u32 = ME_RUNNING;
    pub const SET_CONTINUOUS_STATES: u32 = ContinuousTimeMode as u32;
    pub const GET_EVENT_INDICATORS: u32 =
        InitializationMode as u32 | ME_RUNNING | Terminated as u32 | Error as u32;
    pub const GET_CONTINUOUS_STATES: u32 = GET_EVENT_INDICATORS;
    pub const GET_DERIVATIVES: u32 = ME_RUNNING | Terminated as u32 | Error as u32;
    pub const GET_NOMINALS: u32 =
        Instantiated as u32 | ME_RUNNING | Terminated as u32 | Error as u32;
}

/// FMI 3.0 allowed-state masks, one per C function (FMI 3.0, 2.3, 3.2, 4.2;
/// the Reference-FMUs' fmi3Functions.c). Where the standard leaves it open
/// the masks follow FMI 2.0's: values can be read after a failure (Error,
/// StepDiscarded) for debugging.
pub mod allowed3 {
    use super::allowed;
    use super::Phase::*;
    const ANY: u32 = allowed::FMU_STATE;
    pub const SET_DEBUG_LOGGING: u32 = ANY;
    pub const ENTER_INIT: u32 = allowed::ENTER_INIT;
    pub const EXIT_INIT: u32 = allowed::EXIT_INIT;
    pub const TERMINATE: u32 = allowed::TERMINATE;
    pub const RESET: u32 = ANY;
    /// also in Instantiated: the values of the start values
    pub const GET: u32 = ANY;
    /// Float64 inputs are continuous: also in ContinuousTimeMode.
    pub const SET_FLOAT: u32 = allowed::SET_REAL;
    /// the discrete types: not in ContinuousTimeMode
    pub const SET_DISCRETE: u32 = allowed::SET_INT;
    pub const FMU_STATE: u32 = ANY;
    /// functions of capabilities this glue does not declare (directional
    /// and adjoint derivatives, clocks, configuration mode, variable
    /// dependencies): callable anywhere, and refused with a message
    pub const UNSUPPORTED: u32 = ANY;
    pub const NUMBER_OF: u32 = ANY;

    // co-simulation
    pub const ENTER_STEP_MODE: u32 = EventMode as u32;
    pub const GET_OUTPUT_DERIVATIVES: u32 = allowed::GET_OUTPUT_DERIVATIVES;
    pub const DO_STEP: u32 = allowed::DO_STEP;

    // model exchange (the same masks as FMI 2.0 but fmi3EnterEventMode's,
    // which FMI 3.0 allows from ContinuousTimeMode only)
    pub const ENTER_EVENT_MODE: u32 = ContinuousTimeMode as u32;
    pub const UPDATE_DISCRETE_STATES: u32 = allowed::NEW_DISCRETE_STATES;
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = allowed::ENTER_CONTINUOUS_TIME_MODE;
    pub const COMPLETED_INTEGRATOR_STEP: u32 = allowed::COMPLETED_INTEGRATOR_STEP;
    pub const SET_TIME: u32 = allowed::SET_TIME;
    pub const SET_CONTINUOUS_STATES: u32 = allowed::SET_CONTINUOUS_STATES;
    pub const GET_STATE_ARRAYS: u32 = allowed::GET_EVENT_INDICATORS;
}
