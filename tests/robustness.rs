//! Robustness of FullCar through its C ABI (issue 5, and the FMU-state
//! serialization of issue 4 item 1): every misuse a master or a user can make
//! must end in a status the FMI 2.0 standard allows, a log message that says
//! what was wrong, and an instance that is still in a defined, usable state.
//!
//! - the call-order table: every exported function in every instance state,
//!   against the allowed-state masks of the standard (as the Reference-FMUs'
//!   `src/fmi2Functions.c` spells them out);
//! - numerical failure: a step the solver cannot complete is discarded with
//!   the time and the reason, the status functions tell the master what
//!   happened, and no call blocks the master for long;
//! - bad parameters and inputs: the ranges of modelDescription.xml, NaN, inf;
//! - FMU-state serialization: bit-exact round trips, and every corrupt blob
//!   refused;
//! - eight instances on eight threads, bit-identical to sequential runs.
//!
//! Run: `cargo test --release --test robustness`. Memory is in `tests/memory.rs`,
//! random call sequences in `tests/fuzz_abi.rs`, panics in `tests/panic_probe.rs`.

mod common;

use common::helpers::*;
use common::*;
use std::ffi::c_int;
use std::time::{Duration, Instant};

// ------------------------------------------------------------------ instance states

/// The FMI 2.0 co-simulation states an instance can be brought to from outside
/// (StepInProgress and StepCanceled need an asynchronous doStep, which FullCar has not).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
}
use Phase::*;

impl Phase {
    /// The name FullCar uses in "illegal call in state ..." messages.
    fn name(self) -> &'static str {
        match self {
            Instantiated => "Instantiated",
            InitializationMode => "InitializationMode",
            StepComplete => "StepComplete",
            StepFailed => "StepFailed",
            Terminated => "Terminated",
        }
    }
}

/// Where a table row starts: a state reached directly, or Instantiated reached by fmi2Reset.
#[derive(Clone, Copy, Debug)]
enum Start {
    In(Phase),
    ResetFrom(Phase),
}

impl Start {
    fn phase(self) -> Phase {
        match self {
            Start::In(p) => p,
            Start::ResetFrom(_) => Instantiated,
        }
    }
    fn label(self) -> String {
        match self {
            Start::In(p) => p.name().to_string(),
            Start::ResetFrom(p) => format!("Reset({})", p.name()),
        }
    }
}

const STARTS: &[Start] = &[
    Start::In(Instantiated),
    Start::In(InitializationMode),
    Start::In(StepComplete),
    Start::In(StepFailed),
    Start::In(Terminated),
    Start::ResetFrom(StepComplete),
    Start::ResetFrom(StepFailed),
    Start::ResetFrom(Terminated),
];

/// Parameters with which the first doStep of 10 ms fails: RK4 at its default step of 1 ms
/// on a front tire mode of about 160 kHz (far beyond its stability limit).
const UNSTABLE: &[(&str, f64)] = &[("k_tire_front", 1e9), ("m_u_front", 1e-3)];

/// A step that really makes fmi2DoStep return fmi2Discard (asserted).
#[track_caller]
fn provoke_step_failed(fmu: &Fmu) {
    fmu.set_int("solver", 1);
    for &(p, v) in UNSTABLE {
        fmu.set(p, v);
    }
    initialize(fmu);
    let s = fmu.do_step(0.0, 0.01);
    assert_eq!(
        s,
        DISCARD,
        "the unstable RK4 run must make fmi2DoStep return fmi2Discard; log: {:#?}",
        fmu.sink().messages()
    );
}

/// A new instance brought to `phase` by the legal calls that lead there.
#[track_caller]
fn reach_phase(name: &str, phase: Phase) -> Fmu {
    let fmu = Fmu::new(name);
    match phase {
        Instantiated => {}
        InitializationMode => {
            ok(
                &fmu,
                fmu.setup_experiment(Some(1e-6), 0.0, Some(20.0)),
                "fmi2SetupExperiment",
            );
            ok(&fmu, fmu.enter_init(), "fmi2EnterInitializationMode");
        }
        StepComplete => {
            initialize(&fmu);
            run(&fmu, 0.0, 5);
        }
        StepFailed => provoke_step_failed(&fmu),
        Terminated => {
            initialize(&fmu);
            run(&fmu, 0.0, 5);
            ok(&fmu, fmu.terminate(), "fmi2Terminate");
        }
    }
    fmu
}

#[track_caller]
fn reach(start: Start) -> Fmu {
    let fmu = match start {
        Start::In(p) => reach_phase("table", p),
        Start::ResetFrom(p) => {
            let fmu = reach_phase("table", p);
            ok(&fmu, fmu.reset(), "fmi2Reset");
            fmu
        }
    };
    fmu.sink().clear();
    fmu
}

/// The state an instance is in, told from outside by calls that change nothing: GetReal
/// (nvr = 0) is legal from InitializationMode on, SetReal (nvr = 0) up to StepComplete,
/// GetRealStatus from StepComplete on, and fmi2Terminated separates StepFailed from
/// Terminated.
fn observe(fmu: &Fmu) -> Result<Phase, String> {
    let g = fmu.get_real(&[]).0;
    let s = fmu.set_real(&[], &[]);
    let r = fmu.get_real_status(LAST_SUCCESSFUL_TIME).0;
    let (b, terminated) = fmu.get_boolean_status(TERMINATED);
    fmu.sink().clear();
    match (g, s, r, b, terminated) {
        (ERROR, OK, ERROR, ..) => Ok(Instantiated),
        (OK, OK, ERROR, ..) => Ok(InitializationMode),
        (OK, OK, OK, ..) => Ok(StepComplete),
        (OK, ERROR, OK, OK, 1) => Ok(StepFailed),
        (OK, ERROR, OK, OK, 0) => Ok(Terminated),
        other => Err(format!(
            "no defined state: GetReal {}, SetReal {}, GetRealStatus {}, GetBooleanStatus {} = {}",
            other.0, other.1, other.2, other.3, other.4
        )),
    }
}

/// A later legal call still works: drives the instance from `phase` through a complete
/// run (resetting where needed), asserting fmi2OK and finite outputs.
#[track_caller]
fn finish(fmu: &Fmu, phase: Phase) {
    match phase {
        Instantiated => {
            initialize(fmu);
            finish(fmu, StepComplete);
        }
        InitializationMode => {
            ok(fmu, fmu.exit_init(), "fmi2ExitInitializationMode");
            finish(fmu, StepComplete);
        }
        StepComplete => {
            let t = fmu.real("time");
            run(fmu, t, 3);
            let (s, nan) = nan_reals(fmu);
            ok(fmu, s, "fmi2GetReal(all)");
            assert!(nan.is_empty(), "NaN outputs with fmi2OK: {nan:?}");
            ok(fmu, fmu.terminate(), "fmi2Terminate");
        }
        StepFailed | Terminated => {
            if phase == StepFailed {
                ok(fmu, fmu.terminate(), "fmi2Terminate after a failed step");
            }
            ok(fmu, fmu.reset(), "fmi2Reset");
            finish(fmu, Instantiated);
        }
    }
}

// ------------------------------------------------------------------ the call-order table

/// What the standard prescribes for a call in a state where it is legal.
#[derive(Clone, Copy, Debug)]
enum Legal {
    /// fmi2OK
    Ok,
    /// legal, but FullCar must refuse it all the same (a capability it does not claim, a
    /// status kind it never has): fmi2Error with a message mentioning these words
    Refused(&'static [&'static str]),
}

struct Call {
    name: &'static str,
    /// the states in which the standard allows the call (FMI 2.0, 4.2.4)
    legal: &'static [Phase],
    when_legal: Legal,
    /// the state after a legal call that returned fmi2OK (None: unchanged)
    next: Option<Phase>,
    call: fn(&Fmu) -> Status,
}

const ANY: &[Phase] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
];
/// fmi2Get*, fmi2GetDirectionalDerivative (MASK_fmi2GetReal of the Reference-FMUs)
const GETTERS: &[Phase] = &[InitializationMode, StepComplete, StepFailed, Terminated];
/// fmi2Set*, fmi2SetRealInputDerivatives (MASK_fmi2SetReal)
const SETTERS: &[Phase] = &[Instantiated, InitializationMode, StepComplete];
/// fmi2Get*Status, fmi2GetRealOutputDerivatives (MASK_fmi2GetStatus)
const AFTER_INIT: &[Phase] = &[StepComplete, StepFailed, Terminated];

/// GetFMUstate into a fresh slot; the state (NULL if refused).
fn take_state(fmu: &Fmu) -> FmuState {
    let mut s: FmuState = std::ptr::null_mut();
    fmu.get_fmu_state(&mut s);
    s
}

fn drop_state(fmu: &Fmu, mut s: FmuState) {
    if !s.is_null() {
        fmu.free_fmu_state(&mut s);
    }
}

fn time_or_zero(fmu: &Fmu) -> f64 {
    match fmu.get_real(&[vr("time")]) {
        (OK, v) => v[0],
        _ => 0.0,
    }
}

fn calls() -> Vec<Call> {
    vec![
        Call {
            name: "fmi2SetDebugLogging",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_debug_logging(true, &["logEvents"]),
        },
        Call {
            name: "fmi2SetupExperiment",
            legal: &[Instantiated],
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.setup_experiment(Some(1e-6), 0.0, Some(20.0)),
        },
        Call {
            name: "fmi2EnterInitializationMode",
            legal: &[Instantiated],
            when_legal: Legal::Ok,
            next: Some(InitializationMode),
            call: |f| f.enter_init(),
        },
        Call {
            name: "fmi2ExitInitializationMode",
            legal: &[InitializationMode],
            when_legal: Legal::Ok,
            next: Some(StepComplete),
            call: |f| f.exit_init(),
        },
        Call {
            name: "fmi2Terminate",
            legal: &[StepComplete, StepFailed],
            when_legal: Legal::Ok,
            next: Some(Terminated),
            call: |f| f.terminate(),
        },
        Call {
            name: "fmi2Reset",
            legal: ANY,
            when_legal: Legal::Ok,
            next: Some(Instantiated),
            call: |f| f.reset(),
        },
        Call {
            name: "fmi2GetReal",
            legal: GETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_real(&[vr("z_s")]).0,
        },
        Call {
            name: "fmi2GetInteger",
            legal: GETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_integer(&[vr("solver_steps")]).0,
        },
        Call {
            name: "fmi2GetBoolean",
            legal: GETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_boolean(&[vr("damper_events")]).0,
        },
        Call {
            name: "fmi2GetString",
            legal: GETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_string(&[]),
        },
        Call {
            name: "fmi2SetReal",
            legal: SETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_real(&[vr("road_in_fl")], &[0.0]),
        },
        // Integer, Boolean and String: FullCar has no such inputs (its Integer and Boolean
        // parameters are fixed), so nvr = 0 tests the state mask alone.
        Call {
            name: "fmi2SetInteger",
            legal: SETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_integer(&[], &[]),
        },
        Call {
            name: "fmi2SetBoolean",
            legal: SETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_boolean(&[], &[]),
        },
        Call {
            name: "fmi2SetString",
            legal: SETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_string(&[], &[]),
        },
        Call {
            name: "fmi2GetFMUstate",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let mut s: FmuState = std::ptr::null_mut();
                let status = f.get_fmu_state(&mut s);
                drop_state(f, s);
                status
            },
        },
        Call {
            name: "fmi2SetFMUstate",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let s = take_state(f);
                let status = f.set_fmu_state(s);
                drop_state(f, s);
                status
            },
        },
        Call {
            name: "fmi2FreeFMUstate",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let mut s = take_state(f);
                f.free_fmu_state(&mut s)
            },
        },
        Call {
            name: "fmi2SerializedFMUstateSize",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let s = take_state(f);
                let status = f.serialized_size(s).0;
                drop_state(f, s);
                status
            },
        },
        Call {
            name: "fmi2SerializeFMUstate",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let s = take_state(f);
                let (_, n) = f.serialized_size(s);
                let mut buf = vec![0u8; n.min(1 << 20)];
                let status = f.serialize_into(s, &mut buf);
                drop_state(f, s);
                status
            },
        },
        Call {
            name: "fmi2DeSerializeFMUstate",
            legal: ANY,
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let s = take_state(f);
                let blob = f.serialize(s).unwrap_or_default();
                drop_state(f, s);
                let mut d: FmuState = std::ptr::null_mut();
                let status = f.deserialize(&blob, &mut d);
                drop_state(f, d);
                status
            },
        },
        Call {
            name: "fmi2GetDirectionalDerivative",
            legal: GETTERS,
            when_legal: Legal::Refused(&["fmi2GetDirectionalDerivative", "not provided"]),
            next: None,
            call: |f| {
                f.get_directional_derivative(&[vr("z_s")], &[vr("road_in_fl")], &[1.0])
                    .0
            },
        },
        Call {
            name: "fmi2SetRealInputDerivatives",
            legal: SETTERS,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.set_input_derivatives(&[vr("road_in_fl")], &[1], &[0.0]),
        },
        Call {
            name: "fmi2GetRealOutputDerivatives",
            legal: AFTER_INIT,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_output_derivatives(&[vr("z_s")], &[1]).0,
        },
        Call {
            name: "fmi2DoStep",
            legal: &[StepComplete],
            when_legal: Legal::Ok,
            next: None,
            call: |f| {
                let t = time_or_zero(f);
                f.sink().clear();
                f.do_step(t, H)
            },
        },
        // only legal in StepInProgress, which an FMU without asynchronous doStep never enters
        Call {
            name: "fmi2CancelStep",
            legal: &[],
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.cancel_step(),
        },
        Call {
            name: "fmi2GetStatus",
            legal: AFTER_INIT,
            when_legal: Legal::Refused(&["fmi2GetStatus", "fmi2Pending"]),
            next: None,
            call: |f| f.get_status(DO_STEP_STATUS).0,
        },
        Call {
            name: "fmi2GetRealStatus",
            legal: AFTER_INIT,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_real_status(LAST_SUCCESSFUL_TIME).0,
        },
        Call {
            name: "fmi2GetIntegerStatus",
            legal: AFTER_INIT,
            when_legal: Legal::Refused(&["fmi2GetIntegerStatus", "status kind"]),
            next: None,
            call: |f| f.get_integer_status(DO_STEP_STATUS).0,
        },
        Call {
            name: "fmi2GetBooleanStatus",
            legal: AFTER_INIT,
            when_legal: Legal::Ok,
            next: None,
            call: |f| f.get_boolean_status(TERMINATED).0,
        },
        Call {
            name: "fmi2GetStringStatus",
            legal: AFTER_INIT,
            when_legal: Legal::Refused(&["fmi2GetStringStatus", "fmi2Pending"]),
            next: None,
            call: |f| f.get_string_status(PENDING_STATUS),
        },
    ]
}

/// One cell: the call in one state. Returns the short result for the printed table and the
/// problems found.
fn cell(call: &Call, start: Start) -> (String, Vec<String>) {
    let fmu = reach(start);
    let phase = start.phase();
    assert_eq!(
        observe(&fmu),
        Ok(phase),
        "{} is not where the table starts",
        start.label()
    );
    let legal = call.legal.contains(&phase);
    let status = (call.call)(&fmu);
    let msgs = fmu.sink().take();
    let mut problems = Vec::new();
    let errors: Vec<&LogMsg> = msgs.iter().filter(|m| m.status != OK).collect();
    let illegal_text = format!("{}: illegal call in state {}", call.name, phase.name());
    let short;
    match (legal, call.when_legal) {
        (true, Legal::Ok) => {
            short = "ok";
            if status != OK {
                problems.push(format!(
                    "returned {status} where the standard prescribes fmi2OK: {errors:#?}"
                ));
            } else if !errors.is_empty() {
                problems.push(format!("fmi2OK but logged {errors:#?}"));
            }
        }
        (true, Legal::Refused(words)) => {
            short = "err";
            let found = errors
                .iter()
                .any(|m| m.status == ERROR && m.mentions(words) && !m.mentions(&["illegal call"]));
            if status != ERROR || !found {
                problems.push(format!(
                    "want fmi2Error with a message mentioning {words:?} (not an illegal-call \
                     message), got {status}: {errors:#?}"
                ));
            }
        }
        (false, _) => {
            short = "ILL";
            let found = errors.iter().any(|m| {
                m.status == ERROR
                    && m.category == "logStatusError"
                    && m.message.contains(&illegal_text)
            });
            if status != ERROR || !found {
                problems.push(format!(
                    "illegal: want fmi2Error and \"{illegal_text}\", got {status}: {errors:#?}"
                ));
            }
        }
    }
    // the instance stays in a defined state: the one the standard says
    let expected = match (legal, status, call.next) {
        (true, OK, Some(next)) => next,
        _ => phase,
    };
    match observe(&fmu) {
        Ok(p) if p == expected => {}
        Ok(p) => problems.push(format!("now in {p:?}, expected {expected:?}")),
        Err(e) => problems.push(e),
    }
    // and a later legal call still works
    let after = observe(&fmu).unwrap_or(expected);
    if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| finish(&fmu, after))) {
        let text = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        problems.push(format!("the instance is not usable afterwards: {text}"));
    }
    let short = if problems.is_empty() {
        short.to_string()
    } else {
        format!("{short}!")
    };
    (
        short,
        problems
            .into_iter()
            .map(|p| format!("{} in {}: {p}", call.name, start.label()))
            .collect(),
    )
}

/// FMI 2.0, section 4.2.4 (state machine of the co-simulation slave) with the masks of the
/// Reference-FMUs (`MASK_fmi2*` in src/fmi2Functions.c): every exported function that takes
/// an instance, called in every state. A legal call gives what the standard prescribes; an
/// illegal one gives fmi2Error and logs "<function>: illegal call in state <state>", and
/// the instance stays in its state and is usable afterwards.
#[test]
fn call_order_table() {
    let calls = calls();
    // the table covers every function of the library but the four that take no instance
    let mut covered: Vec<&str> = calls.iter().map(|c| c.name).collect();
    covered.extend([
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2Instantiate",
        "fmi2FreeInstance",
    ]);
    covered.sort_unstable();
    let mut all = FUNCTION_NAMES.to_vec();
    all.sort_unstable();
    assert_eq!(
        covered, all,
        "the table must cover every FMI 2.0 CS function"
    );

    let mut problems = Vec::new();
    let mut table = format!("{:<30}", "function \\ state");
    for s in STARTS {
        table += &format!(" {:>20}", s.label());
    }
    for call in &calls {
        table += &format!("\n{:<30}", call.name);
        for &start in STARTS {
            let (short, p) = cell(call, start);
            table += &format!(" {short:>20}");
            problems.extend(p);
        }
    }
    println!("{table}\n(ok = fmi2OK, err = legal but refused, ILL = illegal call; ! = wrong)");
    assert!(
        problems.is_empty(),
        "{} cells differ from the standard:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// The functions without an instance work in every state, and fmi2FreeInstance frees an
/// instance in any state, with FMU states still allocated, without a crash.
#[test]
fn version_platform_and_free_instance_in_every_state() {
    for &start in STARTS {
        let fmu = reach(start);
        // SAFETY: both take no argument and return a static C string.
        let (v, p) = unsafe {
            (
                (lib().fns.fmi2GetVersion)(),
                (lib().fns.fmi2GetTypesPlatform)(),
            )
        };
        assert_eq!(static_str(v), "2.0");
        assert_eq!(static_str(p), "default");
        let mut kept: FmuState = std::ptr::null_mut();
        ok(&fmu, fmu.get_fmu_state(&mut kept), "fmi2GetFMUstate");
        let blob = fmu.serialize(kept).expect("serialize");
        let mut copy: FmuState = std::ptr::null_mut();
        ok(
            &fmu,
            fmu.deserialize(&blob, &mut copy),
            "fmi2DeSerializeFMUstate",
        );
        drop(fmu); // fmi2FreeInstance with two FMU states that were never freed
    }
    // the library is still fine
    let fmu = Fmu::new("after");
    initialize(&fmu);
    run(&fmu, 0.0, 10);
}

// ------------------------------------------------------------------ numerical failure

/// RK4 at 1 ms on a front tire mode just beyond its stability limit (omega h = 2.9 > 2.83):
/// the first communication steps succeed, the one from 0.03 s blows up.
const SLOW_BLOWUP: &[(&str, f64)] = &[("k_tire_front", 3.3e8)];

/// A run the solver cannot complete: the step ends with fmi2Discard (or fmi2Error), a log
/// message with the time and the reason, fmi2LastSuccessfulTime is the last good
/// communication point, fmi2Terminated is true, and no NaN is ever returned with fmi2OK.
#[test]
fn failing_run_is_discarded_with_time_and_reason() {
    let h = 0.01;
    let clock = Instant::now();
    let fmu = Fmu::new("blowup");
    fmu.set_int("solver", 1);
    for &(p, v) in SLOW_BLOWUP {
        fmu.set(p, v);
    }
    initialize_with(&fmu, 1e-6, None);
    let mut failed = None;
    let mut last_good = all_values(&fmu);
    for i in 0..2000 {
        let t = i as f64 * h;
        let s = fmu.do_step(t, h);
        let (gs, nan) = nan_reals(&fmu);
        assert!(
            gs != OK || nan.is_empty(),
            "fmi2GetReal returned NaN with fmi2OK after the step at {t}: {nan:?}"
        );
        if s != OK {
            failed = Some((t, s));
            break;
        }
        last_good = all_values(&fmu);
        assert!(
            clock.elapsed() < Duration::from_secs(30),
            "the run never ends"
        );
    }
    let (t_fail, status) = failed.expect("the unstable RK4 run must fail within 20 s");
    println!(
        "RK4 blow-up: doStep at t = {t_fail} returned {status} after {:?}",
        clock.elapsed()
    );
    assert!(t_fail > 0.0, "some steps succeed before the blow-up");
    assert!(
        status == DISCARD || status == ERROR,
        "a step that cannot be completed is fmi2Discard or fmi2Error, not {status}"
    );
    let msgs = fmu.sink().take();
    let m = msgs
        .iter()
        .find(|m| m.status == status)
        .unwrap_or_else(|| panic!("no message with status {status}: {msgs:#?}"));
    if status == DISCARD {
        assert_eq!(m.category, "logStatusDiscard", "{m:?}");
    }
    assert!(m.mentions(&["fmi2DoStep"]), "{m:?}");
    assert!(
        m.message.contains(&format!("{t_fail:?}")),
        "the message gives the time of the failed step ({t_fail:?}): {m:?}"
    );
    assert!(
        ["not finite", "no longer finite", "underflow", "gave up"]
            .iter()
            .any(|r| m.mentions(&[r])),
        "the message gives the reason: {m:?}"
    );
    let (s, last) = fmu.get_real_status(LAST_SUCCESSFUL_TIME);
    ok(&fmu, s, "fmi2GetRealStatus(fmi2LastSuccessfulTime)");
    assert!(
        (last - t_fail).abs() <= 1e-12,
        "fmi2LastSuccessfulTime = {last:?}, the last good communication point is {t_fail:?}"
    );
    let (s, terminated) = fmu.get_boolean_status(TERMINATED);
    ok(&fmu, s, "fmi2GetBooleanStatus(fmi2Terminated)");
    assert_eq!(terminated, 1, "fmi2Terminated after a failed step");
    // the values the master reads are those of the last successful time (the solver's
    // counters aside, which count the failed attempt too)
    let counters = ["solver_steps", "solver_rejected", "solver_nfev"];
    let keep = |v: Vec<(&'static str, u64)>| -> Vec<(&'static str, u64)> {
        v.into_iter().filter(|x| !counters.contains(&x.0)).collect()
    };
    assert_same(
        &keep(last_good),
        &keep(all_values(&fmu)),
        "values after the failed step vs at the last successful time",
    );
    // no further step; the master terminates (or resets) and can start again
    expect_error(
        &fmu,
        &["fmi2DoStep", "illegal call in state StepFailed"],
        || fmu.do_step(t_fail, h),
    );
    ok(&fmu, fmu.terminate(), "fmi2Terminate after the failed step");
    ok(&fmu, fmu.reset(), "fmi2Reset");
    finish(&fmu, Instantiated);
}

/// Whatever way a step fails, the master is left at the last successful time: fmi2GetReal
/// gives time = fmi2LastSuccessfulTime and the values of that time, never NaN with fmi2OK.
/// (Step sizes chosen so that both ways FullCar detects a failure occur: the solver's own
/// non-finite check, and a finite state whose accelerations are not.)
#[test]
fn discarded_step_leaves_the_instance_at_the_last_successful_time() {
    let counters = ["solver_steps", "solver_rejected", "solver_nfev"];
    let keep = |v: Vec<(&'static str, u64)>| -> Vec<(&'static str, u64)> {
        v.into_iter().filter(|x| !counters.contains(&x.0)).collect()
    };
    let mut problems = Vec::new();
    for h in [1.1e-3, 1.5e-3, 2e-3, 2.5e-3, 1e-2] {
        let fmu = Fmu::new("discard");
        fmu.set_int("solver", 1);
        for &(p, v) in UNSTABLE {
            fmu.set(p, v);
        }
        initialize_with(&fmu, 1e-6, None);
        let before = keep(all_values(&fmu));
        let s = fmu.do_step(0.0, h);
        let log = fmu.sink().take();
        assert!(s == DISCARD || s == ERROR, "h = {h}: status {s}: {log:#?}");
        let (_, last) = fmu.get_real_status(LAST_SUCCESSFUL_TIME);
        let (gs, time) = fmu.get_real(&[vr("time")]);
        if gs == OK && time[0] != last {
            problems.push(format!(
                "h = {h}: after \"{}\", fmi2GetReal(time) = {:?} but fmi2LastSuccessfulTime = {last:?}",
                log.last().map_or("", |m| m.message.as_str()),
                time[0]
            ));
        }
        let (gs, nan) = nan_reals(&fmu);
        if gs == OK && !nan.is_empty() {
            problems.push(format!(
                "h = {h}: fmi2GetReal gives NaN with fmi2OK for {nan:?}"
            ));
        }
        let reals = vrs_of("Real", None);
        if let (OK, now) = fmu.get_real(&reals) {
            let changed: Vec<String> = before
                .iter()
                .filter_map(|(n, bits)| {
                    let k = reals.iter().position(|&v| name_of(v) == *n)?;
                    (now[k].to_bits() != *bits)
                        .then(|| format!("{n}: {:?} -> {:?}", f64::from_bits(*bits), now[k]))
                })
                .take(6)
                .collect();
            if !changed.is_empty() {
                problems.push(format!(
                    "h = {h}: the values are not those of the last successful time: {changed:?}"
                ));
            }
        }
        ok(&fmu, fmu.terminate(), "fmi2Terminate");
    }
    assert!(
        problems.is_empty(),
        "a discarded step leaves the failed state visible:\n{}",
        problems.join("\n")
    );
}

/// The adaptive solver's failure (a wheel hop at about 5e9 Hz: the step budget of one
/// doStep runs out) is discarded at once, with the reason.
#[test]
fn adaptive_solver_failure_is_discarded() {
    let fmu = Fmu::new("dopri");
    fmu.set("k_tire_front", 1e15);
    fmu.set("m_u_front", 1e-6);
    initialize(&fmu);
    let clock = Instant::now();
    let s = fmu.do_step(0.0, H);
    assert!(s == DISCARD || s == ERROR, "status {s}");
    assert!(clock.elapsed() < Duration::from_secs(5));
    let msgs = fmu.sink().take();
    assert!(
        msgs.iter()
            .any(|m| m.status == s && m.mentions(&["fmi2DoStep", "0.0"])),
        "{msgs:#?}"
    );
    assert_eq!(fmu.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 0.0));
    assert_eq!(fmu.get_boolean_status(TERMINATED), (OK, 1));
    let (gs, nan) = nan_reals(&fmu);
    assert!(gs != OK || nan.is_empty(), "NaN with fmi2OK: {nan:?}");
    ok(&fmu, fmu.terminate(), "fmi2Terminate");
}

/// One doStep that the FMU accepts (every value within the ranges of modelDescription.xml,
/// or no range declared) but whose run cannot be computed.
struct BoundedCase {
    name: &'static str,
    reals: &'static [(&'static str, f64)],
    ints: &'static [(&'static str, c_int)],
    stop: Option<f64>,
    h: f64,
}

const BOUNDED: &[BoundedCase] = &[
    BoundedCase {
        name: "unstable RK4 (k_tire_front = 1e9, m_u_front = 1e-3)",
        reals: UNSTABLE,
        ints: &[("solver", 1)],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "road_f = 1e300 Hz",
        reals: &[("road_f", 1e300)],
        ints: &[],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "a step of 1e300 s without a stop time",
        reals: &[],
        ints: &[],
        stop: None,
        h: 1e300,
    },
    BoundedCase {
        name: "rk4_step = 1e-300 s (solver = 1)",
        reals: &[("rk4_step", 1e-300)],
        ints: &[("solver", 1)],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "c_lin_front = 1e12 N.s/m",
        reals: &[("c_lin_front", 1e12)],
        ints: &[],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "a = 1e6 m",
        reals: &[("a", 1e6)],
        ints: &[],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "dtheta_0 = 1e12 rad/s",
        reals: &[("dtheta_0", 1e12)],
        ints: &[],
        stop: Some(20.0),
        h: 0.01,
    },
    BoundedCase {
        name: "road_alpha = 1e300 deg",
        reals: &[("road_alpha", 1e300)],
        ints: &[],
        stop: Some(20.0),
        h: 0.01,
    },
];

/// How long one doStep may keep the master waiting before it returns: 1000 times what
/// the whole default 20 s run may cost (MODEL.md §7: 5 ms), in the release build the suite
/// runs in; an unoptimised build (plain `cargo test`) is some 20 times slower.
const STEP_BOUND: Duration = Duration::from_secs(if cfg!(debug_assertions) { 100 } else { 5 });
const CASE_ENV: &str = "FULLCAR_BOUNDED_CASE";

/// Not a test on its own: the child process of [`no_step_blocks_the_master`] (does nothing
/// unless FULLCAR_BOUNDED_CASE names a case). Prints one RESULT line.
#[test]
fn bounded_step_child() {
    let Ok(name) = std::env::var(CASE_ENV) else {
        return;
    };
    let case = BOUNDED
        .iter()
        .find(|c| c.name == name)
        .expect("a known case");
    let fmu = Fmu::new("bounded");
    // a value outside its declared range is refused when it is set: that is a pass too
    // (status 3 from fmi2SetReal, the step is never tried)
    for &(p, v) in case.reals {
        if fmu.set_real(&[vr(p)], &[v]) != OK {
            println!("RESULT status=3 ms=0 nan_with_ok=false message=refused by fmi2SetReal");
            return;
        }
    }
    for &(p, v) in case.ints {
        if fmu.set_integer(&[vr(p)], &[v]) != OK {
            println!("RESULT status=3 ms=0 nan_with_ok=false message=refused by fmi2SetInteger");
            return;
        }
    }
    ok(
        &fmu,
        fmu.setup_experiment(Some(1e-6), 0.0, case.stop),
        "fmi2SetupExperiment",
    );
    ok(&fmu, fmu.enter_init(), "fmi2EnterInitializationMode");
    // extreme parameters may leave the linear modes undefined (real
    // eigenvalues, MODEL.md §10): fmi2Warning, and the run goes on
    let init = fmu.exit_init();
    assert!(
        init == OK || init == WARNING,
        "fmi2ExitInitializationMode returned {init}: {:#?}",
        fmu.sink().messages()
    );
    fmu.sink().clear();
    let clock = Instant::now();
    let s = fmu.do_step(0.0, case.h);
    let elapsed = clock.elapsed();
    let (gs, nan) = nan_reals(&fmu);
    let last = fmu
        .sink()
        .take()
        .into_iter()
        .rfind(|m| m.status != OK)
        .map(|m| m.message)
        .unwrap_or_default();
    println!(
        "RESULT status={s} ms={} nan_with_ok={} message={last}",
        elapsed.as_millis(),
        gs == OK && !nan.is_empty()
    );
}

/// "It never loops forever": a step that cannot be computed must come back within
/// [`STEP_BOUND`], with fmi2Discard or fmi2Error (or fmi2OK and finite outputs). Each case
/// runs in a child process (this test binary, filtered to [`bounded_step_child`]) that is
/// killed at the bound, so that a hanging step fails the test instead of hanging it.
#[test]
fn no_step_blocks_the_master() {
    let exe = std::env::current_exe().expect("the test executable");
    let mut problems = Vec::new();
    for case in BOUNDED {
        let mut child = std::process::Command::new(&exe)
            .args(["--exact", "bounded_step_child", "--nocapture"])
            .args(["--test-threads", "1"])
            .env(CASE_ENV, case.name)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("spawn the child");
        let clock = Instant::now();
        let finished = loop {
            if child.try_wait().expect("wait for the child").is_some() {
                break true;
            }
            if clock.elapsed() > STEP_BOUND {
                // our own child, by its handle
                let _ = child.kill();
                let _ = child.wait();
                break false;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut out = String::new();
        if let Some(mut o) = child.stdout.take() {
            let _ = std::io::Read::read_to_string(&mut o, &mut out);
        }
        // the line may follow the harness's "test bounded_step_child ... " on the same line
        let result = out
            .find("RESULT ")
            .and_then(|i| out[i..].lines().next())
            .unwrap_or("");
        println!(
            "{:<55} {:>8.2?} {}",
            case.name,
            clock.elapsed(),
            if finished { result } else { "KILLED" }
        );
        if !finished {
            problems.push(format!(
                "{}: fmi2DoStep(0, {:e}) had not returned after {STEP_BOUND:?}",
                case.name, case.h
            ));
            continue;
        }
        let field = |k: &str| {
            result
                .split_whitespace()
                .find_map(|w| w.strip_prefix(k))
                .unwrap_or("?")
                .to_string()
        };
        let status = field("status=");
        if !["0", "2", "3"].contains(&status.as_str()) {
            problems.push(format!("{}: status {status} ({result})", case.name));
        }
        if field("nan_with_ok=") != "false" {
            problems.push(format!("{}: NaN outputs with fmi2OK ({result})", case.name));
        }
        // every time the message gives ("at t = X s") lies within the step [0, h]
        let message = result.split_once("message=").map_or("", |m| m.1);
        for (_, rest) in message
            .match_indices("t = ")
            .map(|(i, _)| message.split_at(i + 4))
        {
            let x: f64 = rest
                .split([' ', ';', ')'])
                .next()
                .and_then(|v| v.parse().ok())
                .unwrap_or(f64::NAN);
            if !(0.0..=case.h).contains(&x) {
                problems.push(format!(
                    "{}: the message gives a time outside the step [0, {:e}]: {message}",
                    case.name, case.h
                ));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "steps that block the master or misreport:\n{}",
        problems.join("\n")
    );
}

// ------------------------------------------------------------------ bad parameters and inputs

fn real_parameters() -> Vec<&'static fullcar::fmi::Var> {
    fullcar::fmi::VARS
        .iter()
        .filter(|v| matches!(v.access, fullcar::fmi::Access::Param { .. }))
        .filter(|v| format!("{:?}", v.ty) == "Real")
        .collect()
}

fn range_text(min: Option<f64>, max: Option<f64>) -> String {
    format!(
        "[{}, {}]",
        min.map_or("-inf".into(), |m| format!("{m:?}")),
        max.map_or("inf".into(), |m| format!("{m:?}"))
    )
}

/// What modelDescription.xml declares must be what the FMU enforces: a value that passes
/// fmi2SetReal (within the declared min/max) must not be refused at
/// fmi2ExitInitializationMode for being out of range, or a master (or a user reading the
/// XML) cannot know the valid range. Probes clearly non-physical values away from 0 (a
/// strict bound > 0 cannot be said with the inclusive min of FMI, and 0 is tested at exit
/// initialization elsewhere); the damper asymmetry, whose bound depends on c_lin, is left out.
#[test]
fn model_description_declares_every_range_the_fmu_enforces() {
    let md = fullcar::model_description();
    let mut holes = Vec::new();
    for v in real_parameters() {
        if v.name.starts_with("c_asym") {
            continue;
        }
        let declared = md
            .variables
            .iter()
            .find(|x| x.name == v.name)
            .map(|x| (x.min, x.max))
            .expect("every table row is in the model description");
        for probe in [-1e9, -2.0, 2.0, 1e9] {
            let fmu = Fmu::new("ranges");
            let inside =
                declared.0.is_none_or(|m| probe >= m) && declared.1.is_none_or(|m| probe <= m);
            let s = fmu.set_real(&[vr(v.name)], &[probe]);
            if !inside {
                // outside: refused right away (checked with its message in the next test)
                assert_eq!(s, ERROR, "{} = {probe} is outside {declared:?}", v.name);
                continue;
            }
            ok(&fmu, s, &format!("fmi2SetReal({} = {probe})", v.name));
            ok(
                &fmu,
                fmu.setup_experiment(Some(1e-6), 0.0, Some(20.0)),
                "setup",
            );
            ok(&fmu, fmu.enter_init(), "enter");
            fmu.sink().clear();
            if fmu.exit_init() != OK {
                let why = fmu
                    .sink()
                    .take()
                    .into_iter()
                    .find(|m| m.status == ERROR)
                    .map(|m| m.message)
                    .unwrap_or_default();
                // only a refusal of this very variable (not of a relation it takes part in)
                if why.starts_with(&format!("fmi2ExitInitializationMode: {} =", v.name)) {
                    holes.push(format!(
                        "{} = {probe:?} is within the declared range {} but refused: {why}",
                        v.name,
                        range_text(declared.0, declared.1)
                    ));
                }
            }
        }
    }
    assert!(
        holes.is_empty(),
        "modelDescription.xml lacks min/max that the FMU enforces:\n{}",
        holes.join("\n")
    );
}

/// Below min or above max: fmi2Error at once, with a message naming the variable, the value
/// and the range; the old value stays.
#[test]
fn out_of_range_values_are_refused_with_name_value_and_range() {
    let mut checked = 0;
    for (i, v) in fullcar::fmi::VARS.iter().enumerate() {
        if !matches!(v.access, fullcar::fmi::Access::Param { .. }) {
            continue;
        }
        let vr = i as Vr;
        let integer = format!("{:?}", v.ty) == "Integer";
        for (bound, bad) in [
            (v.min, v.min.map(|m| m - 1.0)),
            (v.max, v.max.map(|m| m + 1.0)),
            (v.min, v.min.map(|m| m - 1e-9 * m.abs().max(1.0))),
        ] {
            let (Some(bound), Some(bad)) = (bound, bad) else {
                continue;
            };
            if integer && bad.fract() != 0.0 {
                continue;
            }
            let fmu = Fmu::new("range");
            let (fname, status) = if integer {
                ("fmi2SetInteger", fmu.set_integer(&[vr], &[bad as c_int]))
            } else {
                ("fmi2SetReal", fmu.set_real(&[vr], &[bad]))
            };
            let msgs = fmu.sink().take();
            assert_eq!(
                status, ERROR,
                "{} = {bad:?} outside its range: {msgs:#?}",
                v.name
            );
            let value = if integer {
                format!("{}", bad as i64)
            } else {
                format!("{bad:?}")
            };
            let bound = if integer {
                format!("{}", bound as i64)
            } else {
                format!("{bound:?}")
            };
            assert!(
                msgs.iter().any(|m| m.status == ERROR
                    && m.mentions(&[fname, v.name])
                    && m.message.contains(&value)
                    && m.message.contains(&bound)),
                "the message names {}, the value {value} and the bound {bound}: {msgs:#?}",
                v.name
            );
            checked += 1;
            // nothing applied
            ok(&fmu, fmu.enter_init(), "enter");
            let default = if integer {
                fmu.get_integer(&[vr]).1[0] as f64
            } else {
                fmu.real(v.name)
            };
            assert_ne!(default, bad, "the refused value of {} was applied", v.name);
        }
    }
    println!("{checked} out-of-range values refused");
    assert!(checked >= 30, "only {checked} ranges checked");
}

/// NaN and infinities are refused for every Real parameter and input, in every state that
/// accepts the variable, with a message naming the variable and the value.
#[test]
fn non_finite_values_are_refused_for_every_real_parameter_and_input() {
    let inputs = vrs_of("Real", Some("Input"));
    let params: Vec<Vr> = real_parameters().iter().map(|v| vr(v.name)).collect();
    for phase in [Instantiated, InitializationMode, StepComplete] {
        let fmu = reach_phase("nonfinite", phase);
        let targets: Vec<Vr> = if phase == StepComplete {
            inputs.clone()
        } else {
            params.iter().chain(&inputs).copied().collect()
        };
        for &v in &targets {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let text = format!("{bad:?}");
                let m = expect_error(&fmu, &["fmi2SetReal", name_of(v)], || {
                    fmu.set_real(&[v], &[bad])
                });
                assert!(m.message.contains(&text), "names the value {text}: {m:?}");
            }
        }
        for &v in &inputs {
            expect_error(&fmu, &["fmi2SetRealInputDerivatives", name_of(v)], || {
                fmu.set_input_derivatives(&[v], &[1], &[f64::NAN])
            });
        }
        if phase != Instantiated {
            let (s, nan) = nan_reals(&fmu);
            ok(&fmu, s, "GetReal");
            assert!(
                nan.is_empty(),
                "{phase:?}: NaN values after refused sets: {nan:?}"
            );
        }
        finish(&fmu, phase);
    }
}

/// A NaN input is refused in every state and the run goes on with the last good value.
#[test]
fn nan_input_keeps_the_last_good_value() {
    let fmu = Fmu::new("nan-input");
    fmu.set_int("road_mode", 0);
    initialize(&fmu);
    fmu.set("road_in_fl", 0.02);
    let t = run(&fmu, 0.0, 50);
    expect_error(&fmu, &["fmi2SetReal", "road_in_fl", "NaN"], || {
        fmu.set_real(&[vr("road_in_fl"), vr("road_in_fr")], &[f64::NAN, 0.01])
    });
    assert_eq!(fmu.real("road_in_fl"), 0.02);
    assert_eq!(fmu.real("road_in_fr"), 0.0, "all or nothing");
    run(&fmu, t, 50);
    assert_eq!(fmu.real("road_fl"), 0.02);
    let (s, nan) = nan_reals(&fmu);
    ok(&fmu, s, "GetReal");
    assert!(nan.is_empty(), "{nan:?}");
}

// ------------------------------------------------------------------ serialization (issue 4)

const BLOB_HEADER: usize = 8 + 4 + 8 + 8;

/// The reference run: parameters, inputs and an input ramp, serialized at t = 0.5 s.
struct Reference {
    blob: Vec<u8>,
    at_half: Vec<(&'static str, u64)>,
    at_end: Vec<(&'static str, u64)>,
}

fn setup_reference(fmu: &Fmu) {
    fmu.set("road_alpha", 60.0);
    fmu.set("sigma", 0.7);
    fmu.set("stats_t_start", 0.25);
    fmu.set("z_s_0", 0.01);
    initialize(fmu);
    fmu.set("f_act_rl", -80.0);
}

/// Runs the reference from 0 to 0.5 s (the inputs change on the way); leaves the instance at
/// 0.5 s.
fn reference_first_half(fmu: &Fmu) {
    setup_reference(fmu);
    let t = run(fmu, 0.0, 300);
    ok(
        fmu,
        fmu.set_input_derivatives(&[vr("f_act_fl")], &[1], &[400.0]),
        "fmi2SetRealInputDerivatives",
    );
    run(fmu, t, 200);
}

fn reference() -> Reference {
    let fmu = Fmu::new("reference");
    reference_first_half(&fmu);
    let at_half = all_values(&fmu);
    let mut s: FmuState = std::ptr::null_mut();
    ok(&fmu, fmu.get_fmu_state(&mut s), "fmi2GetFMUstate");
    let blob = fmu.serialize(s).expect("serialize");
    ok(&fmu, fmu.free_fmu_state(&mut s), "fmi2FreeFMUstate");
    run(&fmu, 0.5, 500);
    Reference {
        blob,
        at_half,
        at_end: all_values(&fmu),
    }
}

/// Deserialize `blob` in `fmu` (into `slot`), set it, check the values at 0.5 s, run to
/// 1 s and check the values there, bit for bit.
#[track_caller]
fn resume(fmu: &Fmu, r: &Reference, slot: &mut FmuState, what: &str) {
    ok(
        fmu,
        fmu.deserialize(&r.blob, slot),
        &format!("{what}: fmi2DeSerializeFMUstate"),
    );
    assert!(!slot.is_null());
    ok(
        fmu,
        fmu.set_fmu_state(*slot),
        &format!("{what}: fmi2SetFMUstate"),
    );
    assert_same(&r.at_half, &all_values(fmu), &format!("{what}: at 0.5 s"));
    // the deserialized state serializes to the same bytes
    assert_eq!(
        fmu.serialize(*slot).as_ref(),
        Ok(&r.blob),
        "{what}: re-serialized"
    );
    run(fmu, 0.5, 500);
    assert_same(&r.at_end, &all_values(fmu), &format!("{what}: at 1 s"));
}

#[test]
fn serialized_state_round_trip_is_bit_exact() {
    let r = reference();
    println!("serialized state: {} bytes", r.blob.len());
    // the same instance, into a fresh state
    let fmu = Fmu::new("same");
    reference_first_half(&fmu);
    run(&fmu, 0.5, 500);
    assert_same(&r.at_end, &all_values(&fmu), "a repeated reference run");
    let mut fresh: FmuState = std::ptr::null_mut();
    resume(&fmu, &r, &mut fresh, "same instance, fresh state");
    // into the existing state (overwritten in place)
    let before = fresh;
    resume(&fmu, &r, &mut fresh, "same instance, existing state");
    assert_eq!(fresh, before, "an existing state is reused");
    // the same instance after fmi2Reset
    ok(&fmu, fmu.reset(), "fmi2Reset");
    let mut after_reset: FmuState = std::ptr::null_mut();
    resume(&fmu, &r, &mut after_reset, "same instance after Reset");
    ok(&fmu, fmu.free_fmu_state(&mut fresh), "free");
    ok(&fmu, fmu.free_fmu_state(&mut after_reset), "free");
    // another, fresh instance (still Instantiated)
    let other = Fmu::new("other");
    let mut s: FmuState = std::ptr::null_mut();
    resume(&other, &r, &mut s, "another instance, Instantiated");
    // another instance in the middle of a different run
    let busy = Fmu::new("busy");
    busy.set("sigma", 1.5);
    busy.set("m_s", 1200.0);
    initialize(&busy);
    run(&busy, 0.0, 77);
    let mut s2: FmuState = std::ptr::null_mut();
    resume(
        &busy,
        &r,
        &mut s2,
        "another instance, StepComplete with other parameters",
    );
    ok(&busy, busy.terminate(), "fmi2Terminate");
}

#[test]
fn serialized_size_and_buffer_checks() {
    let fmu = reach_phase("size", StepComplete);
    let mut s: FmuState = std::ptr::null_mut();
    ok(&fmu, fmu.get_fmu_state(&mut s), "get");
    let (st, n) = fmu.serialized_size(s);
    ok(&fmu, st, "fmi2SerializedFMUstateSize");
    assert!(n > BLOB_HEADER + 8);
    let blob = fmu.serialize(s).expect("serialize");
    assert_eq!(blob.len(), n);
    // a buffer that is too small
    let mut small = vec![0u8; n - 1];
    expect_error(&fmu, &["fmi2SerializeFMUstate", "size"], || {
        fmu.serialize_into(s, &mut small)
    });
    // a larger one is fine; the bytes are the same
    let mut big = vec![0xAAu8; n + 16];
    ok(
        &fmu,
        fmu.serialize_into(s, &mut big),
        "serialize into a larger buffer",
    );
    assert_eq!(&big[..n], &blob[..]);
    // NULL buffer with a size, NULL size, and states that are not this instance's
    expect_error(&fmu, &["fmi2SerializeFMUstate", "NULL"], || {
        // SAFETY: live instance and state; the NULL buffer must be refused before use.
        unsafe { (lib().fns.fmi2SerializeFMUstate)(fmu.raw(), s, std::ptr::null_mut(), n) }
    });
    expect_error(&fmu, &["fmi2SerializedFMUstateSize", "NULL"], || {
        // SAFETY: live instance and state; the NULL size pointer must be refused.
        unsafe { (lib().fns.fmi2SerializedFMUstateSize)(fmu.raw(), s, std::ptr::null_mut()) }
    });
    let mut local = 0u64;
    for bogus in [std::ptr::null_mut(), &mut local as *mut u64 as FmuState] {
        expect_error(&fmu, &["fmi2SerializedFMUstateSize", "FMUstate"], || {
            fmu.serialized_size(bogus).0
        });
        expect_error(&fmu, &["fmi2SerializeFMUstate", "FMUstate"], || {
            fmu.serialize_into(bogus, &mut big)
        });
    }
    ok(&fmu, fmu.free_fmu_state(&mut s), "free");
    finish(&fmu, StepComplete);
}

/// Deserializes `bad`, expecting fmi2Error and a message mentioning one of `reasons`; the
/// slot must stay as it was. Returns the message.
#[track_caller]
fn refuse_blob(fmu: &Fmu, bad: &[u8], reasons: &[&str], what: &str) -> String {
    let mut slot: FmuState = std::ptr::null_mut();
    fmu.sink().clear();
    let s = fmu.deserialize(bad, &mut slot);
    let msgs = fmu.sink().take();
    assert_eq!(s, ERROR, "{what}: accepted ({msgs:#?})");
    assert!(slot.is_null(), "{what}: a refused blob gave a state");
    let m = msgs
        .iter()
        .find(|m| m.status == ERROR && m.mentions(&["fmi2DeSerializeFMUstate"]))
        .unwrap_or_else(|| panic!("{what}: no error message: {msgs:#?}"));
    assert!(
        reasons.iter().any(|r| m.mentions(&[r])),
        "{what}: the message gives none of the reasons {reasons:?}: {m:?}"
    );
    m.message.clone()
}

/// The instance that refused blobs still works: the good blob resumes the reference.
#[track_caller]
fn still_usable(fmu: &Fmu, r: &Reference) {
    let mut s: FmuState = std::ptr::null_mut();
    resume(fmu, r, &mut s, "after refused blobs");
    ok(fmu, fmu.free_fmu_state(&mut s), "free");
}

#[test]
fn truncated_blobs_are_refused() {
    let r = reference();
    let fmu = reach_phase("truncated", StepComplete);
    for n in 0..r.blob.len() {
        refuse_blob(
            &fmu,
            &r.blob[..n],
            &["truncated", "payload bytes"],
            &format!("the first {n} bytes"),
        );
    }
    // and one byte too many
    let mut longer = r.blob.clone();
    longer.push(0);
    refuse_blob(&fmu, &longer, &["payload bytes"], "one extra byte");
    still_usable(&fmu, &r);
}

#[test]
fn empty_and_null_blobs_are_refused() {
    let r = reference();
    let fmu = reach_phase("empty", StepComplete);
    // size 0 with NULL
    refuse_blob(&fmu, &[], &["truncated"], "size 0, NULL");
    let f = &lib().fns;
    let mut slot: FmuState = std::ptr::null_mut();
    expect_error(&fmu, &["fmi2DeSerializeFMUstate", "truncated"], || {
        // SAFETY: live instance; a valid pointer with size 0 (nothing may be read).
        unsafe { (f.fmi2DeSerializeFMUstate)(fmu.raw(), r.blob.as_ptr().cast(), 0, &mut slot) }
    });
    expect_error(&fmu, &["fmi2DeSerializeFMUstate", "NULL"], || {
        // SAFETY: live instance; the NULL bytes with a size must be refused before use.
        unsafe { (f.fmi2DeSerializeFMUstate)(fmu.raw(), std::ptr::null(), 100, &mut slot) }
    });
    expect_error(&fmu, &["fmi2DeSerializeFMUstate", "NULL"], || {
        // SAFETY: live instance and blob; the NULL state slot must be refused before use.
        unsafe {
            (f.fmi2DeSerializeFMUstate)(
                fmu.raw(),
                r.blob.as_ptr().cast(),
                r.blob.len(),
                std::ptr::null_mut(),
            )
        }
    });
    assert!(slot.is_null());
    still_usable(&fmu, &r);
}

/// One flipped byte anywhere in the blob (every position, three masks): refused, with the
/// reason of the part of the frame it hit; a slot that held a good state keeps it.
#[test]
fn every_flipped_byte_is_refused() {
    let r = reference();
    let fmu = reach_phase("flipped", StepComplete);
    let n = r.blob.len();
    let mut count = 0;
    for pos in 0..n {
        for mask in [0x01u8, 0x80, 0xFF] {
            let mut bad = r.blob.clone();
            bad[pos] ^= mask;
            let reasons: &[&str] = match pos {
                0..8 => &["magic"],
                8..12 => &["format"],
                12..20 => &["interface"],
                20..28 => &["payload bytes"],
                // the payload, and the checksum itself
                _ => &["checksum", "corrupted"],
            };
            refuse_blob(&fmu, &bad, reasons, &format!("byte {pos} ^ {mask:#04x}"));
            count += 1;
        }
    }
    println!("{count} corrupted blobs of {n} bytes refused");
    // a corrupt blob into a slot that holds a good state: refused, the state unchanged
    let mut good: FmuState = std::ptr::null_mut();
    ok(&fmu, fmu.deserialize(&r.blob, &mut good), "deserialize");
    let kept = good;
    let mut bad = r.blob.clone();
    bad[n / 2] ^= 0x10;
    assert_eq!(fmu.deserialize(&bad, &mut good), ERROR);
    assert_eq!(good, kept, "the slot still holds its state");
    ok(&fmu, fmu.set_fmu_state(good), "fmi2SetFMUstate");
    assert_same(&r.at_half, &all_values(&fmu), "the kept state");
    ok(&fmu, fmu.free_fmu_state(&mut good), "free");
    still_usable(&fmu, &r);
}

fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[test]
fn foreign_blobs_are_refused() {
    let r = reference();
    let fmu = reach_phase("foreign", StepComplete);
    let mut magic = r.blob.clone();
    magic[..8].copy_from_slice(b"FMUSTATE");
    refuse_blob(&fmu, &magic, &["magic"], "wrong magic");
    for version in [0u32, fullcar::blob::FORMAT + 1, u32::MAX] {
        let mut v = r.blob.clone();
        v[8..12].copy_from_slice(&version.to_le_bytes());
        let m = refuse_blob(&fmu, &v, &["format"], &format!("format {version}"));
        assert!(m.contains(&version.to_string()), "names the version: {m}");
    }
    let mut tag = r.blob.clone();
    tag[12..20].copy_from_slice(&fullcar::blob::fnv1a(b"{another FMU}").to_le_bytes());
    refuse_blob(
        &fmu,
        &tag,
        &["interface", "GUID"],
        "another FMU's interface",
    );
    refuse_blob(&fmu, &vec![0u8; r.blob.len()], &["magic"], "all zeros");
    // random bytes of many lengths, with and without our magic in front
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    for len in (0..3 * r.blob.len()).step_by(7) {
        let mut junk: Vec<u8> = (0..len).map(|_| xorshift(&mut seed) as u8).collect();
        refuse_blob(
            &fmu,
            &junk,
            &["serialized state", "serialized FullCar state"],
            &format!("{len} random bytes"),
        );
        if len >= 8 {
            junk[..8].copy_from_slice(&r.blob[..8]);
            refuse_blob(
                &fmu,
                &junk,
                &["serialized state"],
                "random bytes after our magic",
            );
        }
    }
    still_usable(&fmu, &r);
}

/// Rewrites the payload checksum so that the frame is valid again.
fn fix_checksum(blob: &mut [u8]) {
    let n = blob.len();
    let sum = fullcar::blob::fnv1a(&blob[BLOB_HEADER..n - 8]);
    blob[n - 8..].copy_from_slice(&sum.to_le_bytes());
}

/// A blob whose frame is intact (the checksum fixed up) but whose content is not a state
/// the FMU can have: NaN or an infinity written over 8 payload bytes at every offset. The
/// FMU must refuse it, or at least never hand out NaN with fmi2OK after setting it.
#[test]
fn forged_blobs_with_a_valid_checksum_never_yield_nan() {
    let r = reference();
    let fmu = reach_phase("forged", StepComplete);
    let payload_end = r.blob.len() - 8;
    let (mut refused, mut accepted) = (0, 0);
    let mut violations = Vec::new();
    for (what, word) in [
        ("NaN", f64::NAN.to_bits()),
        ("inf", f64::INFINITY.to_bits()),
    ] {
        for pos in BLOB_HEADER..payload_end - 7 {
            let mut bad = r.blob.clone();
            bad[pos..pos + 8].copy_from_slice(&word.to_le_bytes());
            fix_checksum(&mut bad);
            let mut slot: FmuState = std::ptr::null_mut();
            if fmu.deserialize(&bad, &mut slot) != OK {
                refused += 1;
                continue;
            }
            accepted += 1;
            let set = fmu.set_fmu_state(slot);
            if set == FATAL {
                violations.push(format!(
                    "offset {}: fmi2SetFMUstate panicked",
                    pos - BLOB_HEADER
                ));
            }
            if set == OK {
                let (s, nan) = nan_reals(&fmu);
                if s == FATAL {
                    violations.push(format!(
                        "offset {}: fmi2GetReal panicked",
                        pos - BLOB_HEADER
                    ));
                }
                if s == OK && !nan.is_empty() {
                    violations.push(format!(
                        "{what} at payload offset {}: accepted, then fmi2GetReal gives NaN \
                         with fmi2OK for {nan:?}",
                        pos - BLOB_HEADER
                    ));
                }
            }
            fmu.free_fmu_state(&mut slot);
        }
    }
    println!("forged blobs: {refused} refused, {accepted} accepted");
    fmu.sink().clear();
    still_usable(&fmu, &r);
    assert!(
        violations.is_empty(),
        "{} forged states give NaN outputs with fmi2OK:\n{}",
        violations.len(),
        violations.join("\n")
    );
}

// ------------------------------------------------------------------ threads

/// Parameters of run k: every instance its own car and road.
fn thread_params(k: usize) -> Vec<(&'static str, f64)> {
    let k = k as f64;
    vec![
        ("sigma", 0.25 * k),
        ("road_alpha", 45.0 * k),
        ("road_beta", 180.0 - 20.0 * k),
        ("m_s", 1400.0 + 25.0 * k),
        ("road_f", 8.0 + 0.5 * k),
        ("stats_t_start", 0.1 * k),
    ]
}

/// Run k: 2 s in steps of 1 ms; every z_s, phi and m_bar on the way and all values at the end.
fn thread_run(k: usize) -> (Vec<u64>, Vec<(&'static str, u64)>) {
    let fmu = Fmu::new(&format!("thread-{k}"));
    for (p, v) in thread_params(k) {
        fmu.set(p, v);
    }
    initialize(&fmu);
    let watch = [vr("z_s"), vr("phi"), vr("m_bar")];
    let mut trace = Vec::with_capacity(3 * 2000);
    for i in 0..2000 {
        ok(&fmu, fmu.do_step(i as f64 * H, H), "fmi2DoStep");
        let (s, v) = fmu.get_real(&watch);
        ok(&fmu, s, "fmi2GetReal");
        trace.extend(v.iter().map(|x| x.to_bits()));
    }
    (trace, all_values(&fmu))
}

/// 8 instances on 8 threads at once, each with its own parameters, give results
/// bit-identical to the same 8 runs one after another.
#[test]
fn eight_threads_match_sequential_runs_bit_for_bit() {
    let clock = Instant::now();
    let sequential: Vec<_> = (0..8).map(thread_run).collect();
    let t_seq = clock.elapsed();
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(8));
    let clock = Instant::now();
    let handles: Vec<_> = (0..8)
        .map(|k| {
            let b = barrier.clone();
            std::thread::spawn(move || {
                b.wait();
                thread_run(k)
            })
        })
        .collect();
    let parallel: Vec<_> = handles
        .into_iter()
        .map(|h| h.join().expect("a thread panicked"))
        .collect();
    println!(
        "8 runs of 2 s: sequential {t_seq:?}, on 8 threads {:?}",
        clock.elapsed()
    );
    for (k, (s, p)) in sequential.iter().zip(&parallel).enumerate() {
        assert!(s.0 == p.0, "run {k}: the trajectories differ");
        assert_same(&s.1, &p.1, &format!("run {k}: threads vs sequential"));
    }
    // and the runs really differ from each other
    for k in 1..8 {
        assert!(sequential[k].0 != sequential[0].0, "run {k} equals run 0");
    }
}

/// Masters that accumulate t += h (ecos) reach 9.999999999999897 s instead of
/// 10 s: the next communication step may be a sliver (1e-13 s), and a break
/// of the run (the statistics window at 10 s, a road edge) may lie within
/// round-off of a communication point. Such steps are taken, not refused:
/// a landing step that short is exact to far below the tolerance.
#[test]
fn accumulated_time_and_sliver_steps_are_taken() {
    for (road_mode, t_start, edge_case) in [
        (0, 10.0, "external road, stats_t_start = 10"),
        (1, 10.0, "square wave, stats_t_start = 10"),
        (0, 0.0, "external road, no window"),
    ] {
        let fmu = Fmu::new("sliver");
        fmu.set("stats_t_start", t_start);
        fmu.set_int("road_mode", road_mode);
        initialize(&fmu);
        let mut t = 0.0f64;
        for k in 0..10_000 {
            // an input set at every point, as a coupled Road does: a square
            // wave that flips every 52 points (unused by the square-wave road)
            let z = 0.05 * if (k / 52) % 2 == 0 { 1.0 } else { -1.0 };
            fmu.set("road_in_fl", z);
            ok(
                &fmu,
                fmu.do_step(t, H),
                &format!("doStep({t:?}, {H}) ({edge_case})"),
            );
            t += H;
        }
        assert!(t < 10.0 && 10.0 - t < 1e-12, "accumulated time {t:?}");
        for h in [10.0 - t, 1e-13, 2.4e-13, 1e-15] {
            ok(
                &fmu,
                fmu.do_step(t, h),
                &format!("doStep({t:?}, {h:e}) ({edge_case})"),
            );
            t += h;
        }
        let after = run_h(&fmu, t, H, 100);
        let (s, v) = fmu.get_real(&[vr("time"), vr("z_s"), vr("z_s_max")]);
        ok(&fmu, s, "fmi2GetReal");
        assert!((v[0] - after).abs() < 1e-12, "time {} vs {after}", v[0]);
        assert!(v[1].is_finite() && v[2] > 0.0, "run goes on: {v:?}");
    }
}
