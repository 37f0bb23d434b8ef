//! The FMI 3.0 state machine of FullCar's C functions: every function of
//! fmi3Functions.h but the instantiate/free ones and fmi3GetVersion, called
//! with valid arguments in every state an instance of either kind can reach,
//! against a table written from the standard (FMI 3.0, 2.3, 3.2, 4.2; the
//! Reference-FMUs' fmi3Functions.c): fmi3OK where the state allows the call,
//! else fmi3Error with "<function>: illegal call in state <state>"; the
//! functions of the other kind of instance and of undeclared capabilities
//! are refused with their own message. After every fmi3Error the instance is
//! in state Terminated (FMI 3.0, 2.3.1).
//!
//! Where the glue chooses within what the standard leaves open, the table
//! says so: values (and output derivatives) can be read in StepDiscarded
//! too, and nothing but reading, FMU states, reset and free is legal after
//! termination (the Reference-FMUs also let fmi3Set* through in Terminated).
//!
//! Run: `cargo test --release --test fmi3 -- machine::`.

use crate::common::fmi3::*;
use crate::common::helpers::H;
use crate::common::*;
use fullcar::sim::{N_INDICATORS, N_STATES};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    InitializationMode,
    StepMode,
    StepDiscarded,
    EventMode,
    ContinuousTimeMode,
    Terminated,
}

use St::*;

impl St {
    fn name(self) -> String {
        format!("{self:?}")
    }
}

const CS_STATES: [St; 5] = [
    Instantiated,
    InitializationMode,
    StepMode,
    StepDiscarded,
    Terminated,
];
const ME_STATES: [St; 5] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];

/// The states of calls legal in every state.
const ANY: &[St] = &[
    Instantiated,
    InitializationMode,
    StepMode,
    StepDiscarded,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
const SET_FLOAT: &[St] = &[
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    ContinuousTimeMode,
];
const SET_DISCRETE: &[St] = &[Instantiated, InitializationMode, StepMode, EventMode];
const ARRAYS: &[St] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];

/// Who may call a function.
#[derive(Clone, Copy)]
enum Rule {
    /// either kind, in these states
    Both(&'static [St]),
    Cs(&'static [St]),
    Me(&'static [St]),
    /// a capability the FMU does not declare: refused everywhere
    Unsupported,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    Ok,
    Illegal,
    /// fmi3Error with a message of its own (other kind, no such capability)
    Refused,
}

impl Rule {
    fn want(self, kind: Kind3, s: St) -> Want {
        let states = match (self, kind) {
            (Rule::Unsupported, _) => return Want::Refused,
            (Rule::Both(st), _) => st,
            (Rule::Cs(st), Kind3::CoSimulation) | (Rule::Me(st), Kind3::ModelExchange) => st,
            _ => return Want::Refused,
        };
        if states.contains(&s) {
            Want::Ok
        } else {
            Want::Illegal
        }
    }
}

/// The continuous states right after initialization (state `x` for fmi3SetContinuousStates).
fn x0() -> &'static [f64] {
    static X: OnceLock<Vec<f64>> = OnceLock::new();
    X.get_or_init(|| {
        let fmu = Fmu3::me("x0");
        fmu.initialize();
        let (s, x) = fmu.get_states(N_STATES);
        ok3(&fmu, s, "fmi3GetContinuousStates");
        x
    })
}

type Call = fn(&Fmu3) -> Status;

/// A value getter or setter of FullCar's, or of a type without variables, with no value
/// references: only the state machine decides.
macro_rules! none {
    ($f:ident, $t:ty, get) => {
        |m: &Fmu3| {
            // SAFETY: live instance; zero value references, NULL arrays.
            unsafe { (m.f().$f)(m.raw(), null(), 0, null_mut::<$t>(), 0) }
        }
    };
    ($f:ident, $t:ty, set) => {
        |m: &Fmu3| {
            // SAFETY: live instance; zero value references, NULL arrays.
            unsafe { (m.f().$f)(m.raw(), null(), 0, null::<$t>(), 0) }
        }
    };
}

/// Every function with its rule and a call with valid arguments.
#[rustfmt::skip]
fn table() -> Vec<(&'static str, Rule, Call)> {
    use Rule::*;
    // SAFETY (every unsafe block below): `m` is a live instance; every pointer is NULL with
    // a zero count, or a valid slot or array of the stated length.
    vec![
        ("fmi3SetDebugLogging", Both(ANY), |m| m.set_debug_logging(true, &["logStatusError"])),
        ("fmi3EnterInitializationMode", Both(&[Instantiated]), |m| m.enter_init(Some(1e-6), 0.0, Some(20.0))),
        ("fmi3ExitInitializationMode", Both(&[InitializationMode]), |m| m.exit_init()),
        ("fmi3EnterEventMode", Me(&[ContinuousTimeMode]), |m| m.enter_event_mode()),
        ("fmi3Terminate", Both(&[StepMode, StepDiscarded, EventMode, ContinuousTimeMode]), |m| m.terminate()),
        ("fmi3Reset", Both(ANY), |m| m.reset()),
        ("fmi3GetFloat32", Both(ANY), none!(fmi3GetFloat32, f32, get)),
        ("fmi3GetFloat64", Both(ANY), |m| m.get_f64(&[vr("m_s")]).0),
        ("fmi3GetInt8", Both(ANY), none!(fmi3GetInt8, i8, get)),
        ("fmi3GetUInt8", Both(ANY), none!(fmi3GetUInt8, u8, get)),
        ("fmi3GetInt16", Both(ANY), none!(fmi3GetInt16, i16, get)),
        ("fmi3GetUInt16", Both(ANY), none!(fmi3GetUInt16, u16, get)),
        ("fmi3GetInt32", Both(ANY), |m| m.get_i32(&[vr("road_mode")]).0),
        ("fmi3GetUInt32", Both(ANY), none!(fmi3GetUInt32, u32, get)),
        ("fmi3GetInt64", Both(ANY), none!(fmi3GetInt64, i64, get)),
        ("fmi3GetUInt64", Both(ANY), none!(fmi3GetUInt64, u64, get)),
        ("fmi3GetBoolean", Both(ANY), |m| m.get_bool(&[]).0),
        ("fmi3GetString", Both(ANY), none!(fmi3GetString, *const std::ffi::c_char, get)),
        ("fmi3GetBinary", Both(ANY), |m| unsafe { (m.f().fmi3GetBinary)(m.raw(), null(), 0, null_mut(), null_mut(), 0) }),
        ("fmi3GetClock", Both(ANY), |m| unsafe { (m.f().fmi3GetClock)(m.raw(), null(), 0, null_mut()) }),
        ("fmi3SetFloat32", Both(SET_DISCRETE), none!(fmi3SetFloat32, f32, set)),
        ("fmi3SetFloat64", Both(SET_FLOAT), |m| m.set_f64(&[vr("road_in_fl")], &[0.0])),
        ("fmi3SetInt8", Both(SET_DISCRETE), none!(fmi3SetInt8, i8, set)),
        ("fmi3SetUInt8", Both(SET_DISCRETE), none!(fmi3SetUInt8, u8, set)),
        ("fmi3SetInt16", Both(SET_DISCRETE), none!(fmi3SetInt16, i16, set)),
        ("fmi3SetUInt16", Both(SET_DISCRETE), none!(fmi3SetUInt16, u16, set)),
        ("fmi3SetInt32", Both(SET_DISCRETE), |m| m.set_i32(&[], &[])),
        ("fmi3SetUInt32", Both(SET_DISCRETE), none!(fmi3SetUInt32, u32, set)),
        ("fmi3SetInt64", Both(SET_DISCRETE), none!(fmi3SetInt64, i64, set)),
        ("fmi3SetUInt64", Both(SET_DISCRETE), none!(fmi3SetUInt64, u64, set)),
        ("fmi3SetBoolean", Both(SET_DISCRETE), |m| m.set_bool(&[], &[])),
        ("fmi3SetString", Both(SET_DISCRETE), none!(fmi3SetString, *const std::ffi::c_char, set)),
        ("fmi3SetBinary", Both(SET_DISCRETE), |m| unsafe { (m.f().fmi3SetBinary)(m.raw(), null(), 0, null(), null(), 0) }),
        ("fmi3SetClock", Both(SET_DISCRETE), |m| unsafe { (m.f().fmi3SetClock)(m.raw(), null(), 0, null()) }),
        ("fmi3GetNumberOfVariableDependencies", Unsupported, |m| unsafe { (m.f().fmi3GetNumberOfVariableDependencies)(m.raw(), 0, &mut 0) }),
        ("fmi3GetVariableDependencies", Unsupported, |m| unsafe { (m.f().fmi3GetVariableDependencies)(m.raw(), 0, null_mut(), null_mut(), null_mut(), null_mut(), 0) }),
        ("fmi3GetFMUState", Both(ANY), |m| {
            let mut s = null_mut();
            let r = m.get_fmu_state(&mut s);
            m.free_fmu_state(&mut s).max(r)
        }),
        ("fmi3SetFMUState", Both(ANY), |m| {
            let mut s = null_mut();
            let r = m.get_fmu_state(&mut s).max(m.set_fmu_state(s));
            m.free_fmu_state(&mut s).max(r)
        }),
        ("fmi3FreeFMUState", Both(ANY), |m| m.free_fmu_state(&mut null_mut())),
        ("fmi3SerializedFMUStateSize", Both(ANY), |m| {
            let (mut s, mut n) = (null_mut(), 0);
            let r = m.get_fmu_state(&mut s);
            let r = r.max(unsafe { (m.f().fmi3SerializedFMUStateSize)(m.raw(), s, &mut n) });
            m.free_fmu_state(&mut s).max(r)
        }),
        ("fmi3SerializeFMUState", Both(ANY), |m| {
            let mut s = null_mut();
            let r = m.get_fmu_state(&mut s);
            let r = r.max(m.serialize(s).err().unwrap_or(OK));
            m.free_fmu_state(&mut s).max(r)
        }),
        ("fmi3DeserializeFMUState", Both(ANY), |m| {
            let mut s = null_mut();
            let r = m.get_fmu_state(&mut s);
            let blob = m.serialize(s).unwrap_or_default();
            let r = r.max(m.deserialize(&blob, &mut s));
            m.free_fmu_state(&mut s).max(r)
        }),
        ("fmi3GetDirectionalDerivative", Unsupported, |m| unsafe { (m.f().fmi3GetDirectionalDerivative)(m.raw(), null(), 0, null(), 0, null(), 0, null_mut(), 0) }),
        ("fmi3GetAdjointDerivative", Unsupported, |m| unsafe { (m.f().fmi3GetAdjointDerivative)(m.raw(), null(), 0, null(), 0, null(), 0, null_mut(), 0) }),
        ("fmi3EnterConfigurationMode", Unsupported, |m| m.plain(m.f().fmi3EnterConfigurationMode)),
        ("fmi3ExitConfigurationMode", Unsupported, |m| m.plain(m.f().fmi3ExitConfigurationMode)),
        ("fmi3GetIntervalDecimal", Unsupported, |m| unsafe { (m.f().fmi3GetIntervalDecimal)(m.raw(), null(), 0, null_mut(), null_mut()) }),
        ("fmi3GetIntervalFraction", Unsupported, |m| unsafe { (m.f().fmi3GetIntervalFraction)(m.raw(), null(), 0, null_mut(), null_mut(), null_mut()) }),
        ("fmi3GetShiftDecimal", Unsupported, |m| unsafe { (m.f().fmi3GetShiftDecimal)(m.raw(), null(), 0, null_mut()) }),
        ("fmi3GetShiftFraction", Unsupported, |m| unsafe { (m.f().fmi3GetShiftFraction)(m.raw(), null(), 0, null_mut(), null_mut()) }),
        ("fmi3SetIntervalDecimal", Unsupported, |m| unsafe { (m.f().fmi3SetIntervalDecimal)(m.raw(), null(), 0, null()) }),
        ("fmi3SetIntervalFraction", Unsupported, |m| unsafe { (m.f().fmi3SetIntervalFraction)(m.raw(), null(), 0, null(), null()) }),
        ("fmi3SetShiftDecimal", Unsupported, |m| unsafe { (m.f().fmi3SetShiftDecimal)(m.raw(), null(), 0, null()) }),
        ("fmi3SetShiftFraction", Unsupported, |m| unsafe { (m.f().fmi3SetShiftFraction)(m.raw(), null(), 0, null(), null()) }),
        ("fmi3EvaluateDiscreteStates", Unsupported, |m| m.plain(m.f().fmi3EvaluateDiscreteStates)),
        ("fmi3UpdateDiscreteStates", Me(&[EventMode]), |m| m.update_discrete_states().0),
        ("fmi3EnterContinuousTimeMode", Me(&[EventMode]), |m| m.enter_continuous_time_mode()),
        ("fmi3CompletedIntegratorStep", Me(&[ContinuousTimeMode]), |m| m.completed_integrator_step().0),
        ("fmi3SetTime", Me(&[EventMode, ContinuousTimeMode]), |m| m.set_time(0.0)),
        ("fmi3SetContinuousStates", Me(&[ContinuousTimeMode]), |m| m.set_states(x0())),
        ("fmi3GetContinuousStateDerivatives", Me(ARRAYS), |m| m.get_derivatives(N_STATES).0),
        ("fmi3GetEventIndicators", Me(ARRAYS), |m| m.get_event_indicators(N_INDICATORS).0),
        ("fmi3GetContinuousStates", Me(ARRAYS), |m| m.get_states(N_STATES).0),
        ("fmi3GetNominalsOfContinuousStates", Me(ARRAYS), |m| m.get_nominals(N_STATES).0),
        ("fmi3GetNumberOfEventIndicators", Both(ANY), |m| m.n_indicators().0),
        ("fmi3GetNumberOfContinuousStates", Both(ANY), |m| m.n_states().0),
        // only from EventMode, which a co-simulation instance without eventModeUsed never enters
        ("fmi3EnterStepMode", Cs(&[]), |m| m.plain(m.f().fmi3EnterStepMode)),
        ("fmi3GetOutputDerivatives", Cs(&[StepMode, StepDiscarded, Terminated]), |m| m.get_output_derivatives(&[vr("z_s")], &[1]).0),
        ("fmi3DoStep", Cs(&[StepMode]), |m| m.do_step(0.0, H).0),
        ("fmi3ActivateModelPartition", Unsupported, |m| unsafe { (m.f().fmi3ActivateModelPartition)(m.raw(), 0, 0.0) }),
    ]
}

/// A new instance of `kind`, brought to state `s`.
fn reach(kind: Kind3, s: St) -> Fmu3 {
    let fmu = match kind {
        Kind3::CoSimulation => Fmu3::cs("machine"),
        Kind3::ModelExchange => Fmu3::me("machine"),
    };
    if s == StepDiscarded {
        // RK4 beyond its stability limit: the step is discarded
        fmu.set_int("solver", 1);
        fmu.set("k_tire_front", 1e9);
        fmu.set("m_u_front", 1e-3);
    }
    if s == Instantiated {
        return fmu;
    }
    ok3(
        &fmu,
        fmu.enter_init(Some(1e-6), 0.0, Some(20.0)),
        "fmi3EnterInitializationMode",
    );
    if s == InitializationMode {
        return fmu;
    }
    ok3(&fmu, fmu.exit_init(), "fmi3ExitInitializationMode");
    match s {
        StepDiscarded => {
            let (st, out) = fmu.do_step(0.0, 0.01);
            assert_eq!(st, DISCARD, "{:#?}", fmu.sink().messages());
            assert!(out.terminate_simulation && !out.early_return && !out.event_handling_needed);
            assert_eq!(out.last_successful_time, 0.0);
        }
        ContinuousTimeMode => ok3(
            &fmu,
            fmu.enter_continuous_time_mode(),
            "fmi3EnterContinuousTimeMode",
        ),
        Terminated => ok3(&fmu, fmu.terminate(), "fmi3Terminate"),
        _ => {}
    }
    fmu.sink().clear();
    fmu
}

#[test]
fn every_function_in_every_state_follows_the_standard() {
    let table = table();
    assert_eq!(
        table.len(),
        FUNCTION_NAMES_3.len() - 5,
        "every function but the 5 others"
    );
    let mut cells = 0;
    for (kind, states) in [
        (Kind3::CoSimulation, CS_STATES),
        (Kind3::ModelExchange, ME_STATES),
    ] {
        for s in states {
            for &(func, rule, call) in &table {
                let fmu = reach(kind, s);
                let want = rule.want(kind, s);
                let status = call(&fmu);
                let msgs = fmu.sink().take();
                let cell = format!("{func} on {kind:?} in {s:?}");
                match want {
                    Want::Ok => assert_eq!(status, OK, "{cell}: fmi3OK expected; {msgs:#?}"),
                    Want::Illegal | Want::Refused => {
                        assert_eq!(status, ERROR, "{cell}: fmi3Error expected; {msgs:#?}");
                        let illegal = format!("{func}: illegal call in state {}", s.name());
                        let named = msgs.iter().any(|m| {
                            m.status == ERROR
                                && m.message.starts_with(&format!("{func}: "))
                                && (m.message == illegal) == (want == Want::Illegal)
                        });
                        assert!(named, "{cell}: a message {want:?} naming {func}: {msgs:#?}");
                        // FMI 3.0: an fmi3Error ends in state Terminated
                        assert_terminated(&fmu);
                    }
                }
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 2 * 5 * 70);
}

/// After an illegal call only reading, FMU states, fmi3Reset and fmi3FreeInstance
/// work; fmi3Reset brings back a usable instance, and an FMU state taken before
/// the error restores the run.
#[test]
fn after_an_illegal_call_the_instance_is_terminated_until_reset() {
    let fmu = Fmu3::cs("illegal");
    fmu.initialize();
    fmu.run_h(0.0, H, 10);
    let mut state = null_mut();
    ok3(&fmu, fmu.get_fmu_state(&mut state), "fmi3GetFMUState");
    let z = fmu.real("z_s");
    expect_error3(
        &fmu,
        &["fmi3EnterInitializationMode: illegal call in state StepMode"],
        || fmu.enter_init(None, 0.0, None),
    );
    assert_eq!(
        fmu.real("z_s").to_bits(),
        z.to_bits(),
        "reading still works"
    );
    expect_error3(
        &fmu,
        &["fmi3DoStep: illegal call in state Terminated"],
        || fmu.do_step(10.0 * H, H).0,
    );
    expect_error3(
        &fmu,
        &["fmi3Terminate: illegal call in state Terminated"],
        || fmu.terminate(),
    );
    // an FMU state taken before the error is a way back (it holds the state StepMode)
    ok3(&fmu, fmu.set_fmu_state(state), "fmi3SetFMUState");
    fmu.run_h(10.0 * H, H, 10);
    ok3(&fmu, fmu.free_fmu_state(&mut state), "fmi3FreeFMUState");
    // and fmi3Reset is the other
    let _ = fmu.enter_init(None, 0.0, None);
    assert_terminated(&fmu);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
    fmu.run_h(0.0, H, 10);
    assert_eq!(
        fmu.real("z_s").to_bits(),
        z.to_bits(),
        "the same run after fmi3Reset"
    );
}

/// The messages name the FMI 3.0 states: InitializationMode, StepMode, ContinuousTimeMode.
#[test]
fn illegal_call_messages_name_the_function_and_the_fmi3_state() {
    let cs = Fmu3::cs("names");
    ok3(
        &cs,
        cs.enter_init(None, 0.0, None),
        "fmi3EnterInitializationMode",
    );
    expect_error3(
        &cs,
        &["fmi3DoStep: illegal call in state InitializationMode"],
        || cs.do_step(0.0, H).0,
    );
    let me = Fmu3::me("names");
    me.initialize();
    ok3(
        &me,
        me.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    expect_error3(
        &me,
        &["fmi3UpdateDiscreteStates: illegal call in state ContinuousTimeMode"],
        || me.update_discrete_states().0,
    );
    let me = Fmu3::me("names");
    expect_error3(
        &me,
        &["fmi3GetContinuousStates: illegal call in state Instantiated"],
        || me.get_states(N_STATES).0,
    );
}
