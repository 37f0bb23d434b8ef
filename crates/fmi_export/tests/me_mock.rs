//! The model-exchange glue on a mock model: x' = -k x + u with a time
//! event at t = 1 s (x doubles) and an event indicator x - 1/2. Driven
//! through the generic C functions of `ffi` and `ffi::me` (no dlopen), as
//! a master would: a whole ME run with explicit Euler, the allowed-state
//! table, argument checks and FMU states of both kinds.

mod me_mock_model;

use fmi_export::ffi::{self, me, FmuState};
use fmi_export::phase::{allowed, Phase};
use me_mock_model::*;
use std::ffi::c_int;

const X0: u32 = 1;
const U: u32 = 3;
const X: u32 = 4;
const DER_X: u32 = 5;
const Y: u32 = 6;

#[test]
fn the_table_declares_the_state_and_its_derivative() {
    let xml = md().to_xml("").unwrap();
    assert!(xml.contains("<ModelExchange"), "{xml}");
    assert!(xml.contains(r#"numberOfEventIndicators="1""#));
    assert!(xml.contains(r#"derivative="5""#), "der_x names row 5 (x)");
    assert!(
        xml.contains("<Derivatives>\n      <Unknown index=\"6\"/>"),
        "{xml}"
    );
    // InitialUnknowns: the output y, the state x and its derivative
    assert_eq!(md().initial_unknown_indices(), vec![5, 6, 7]);
    assert!(fmi_export::vars::check_states(&VARS, 1).is_ok());
    assert!(fmi_export::vars::check_states(&VARS, 2)
        .unwrap_err()
        .contains("1 derivative rows"));
}

/// A whole run with explicit Euler (h = 1 ms): x' = -x + u from x0 = 1,
/// the state event at x = 1/2 (t = ln 2), the time event at t = 1 s.
#[test]
fn a_whole_model_exchange_run() {
    let f = instantiate("i1", 0).expect("a model-exchange instance");
    assert_eq!(f.set_real(X0, 1.0), OK);
    assert_eq!(f.set_real(2, 1.0), OK);
    assert_eq!(f.setup(), OK);
    assert_eq!(f.enter_init(), OK);
    // initialization mode: states and indicators of the start values
    assert_eq!(f.x(), (OK, 1.0));
    assert_eq!(f.z(), (OK, 0.5));
    assert_eq!(
        f.dx().0,
        ERROR,
        "not in InitializationMode (Reference-FMUs' mask)"
    );
    assert_eq!(f.exit_init(), OK);
    let (s, e) = f.new_discrete_states();
    assert_eq!(s, OK);
    assert_eq!((e.next_event_time_defined, e.next_event_time), (1, 1.0));
    assert_eq!(e.values_of_continuous_states_changed, 0);
    assert_eq!(f.enter_ct(), OK);
    let h: f64 = 1e-3;
    let (mut t, mut x): (f64, f64) = (0.0, f.x().1);
    let mut z_prev = f.z().1;
    let mut state_event_at = None;
    let mut time_events = 0;
    while t < 2.0 - 1e-12 {
        let next_time = if time_events == 0 { 1.0 } else { f64::INFINITY };
        let dx = f.dx().1;
        t = (t + h).min(next_time);
        x += h * dx;
        assert_eq!(f.set_time(t), OK);
        assert_eq!(f.set_x(&[x]), OK);
        assert_eq!(f.completed(), (OK, 0, 0));
        let z = f.z().1;
        let state_event = (z_prev > 0.0) != (z > 0.0);
        if state_event {
            state_event_at.get_or_insert(t);
        }
        z_prev = z;
        if state_event || t == next_time {
            assert_eq!(f.enter_event(), OK);
            let (s, e) = f.new_discrete_states();
            assert_eq!(s, OK);
            assert_eq!(e.new_discrete_states_needed, 0);
            if t == next_time {
                time_events += 1;
                assert_eq!(
                    e.values_of_continuous_states_changed, 1,
                    "x doubles at t = 1"
                );
                assert_eq!(e.next_event_time_defined, 0);
                x = f.x().1;
                z_prev = f.z().1;
            }
            assert_eq!(f.enter_ct(), OK);
        }
    }
    let te = state_event_at.unwrap();
    assert!((te - 2f64.ln()).abs() < 2e-3, "state event at {te}");
    assert_eq!(time_events, 1);
    // x(2) = 2 e^-1 e^-1 (Euler: within 1e-3)
    let exact = 2.0 * (-2.0f64).exp();
    assert!((x - exact).abs() < 1e-3, "{x} vs {exact}");
    // outputs read the snapshot at the states set last
    assert_eq!(f.get_real(X), (OK, x));
    assert_eq!(f.get_real(Y), (OK, 2.0 * x));
    assert_eq!(f.get_real(DER_X), (OK, -x));
    assert_eq!(f.get_real(0), (OK, t));
    // an input reaches the model at once, in continuous-time mode too
    assert_eq!(f.set_real(U, 3.0), OK);
    assert_eq!(f.dx(), (OK, 3.0 - x));
    assert_eq!(f.get_real(DER_X), (OK, 3.0 - x));
    // a parameter cannot change after initialization
    assert_eq!(f.set_real(2, 2.0), ERROR);
    assert!(
        f.logged("fmi2SetReal").contains("fixed parameter"),
        "{}",
        f.logged("fmi2SetReal")
    );
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.x(), (OK, x), "states are readable after terminate");
}

#[test]
fn bad_arguments_are_refused_and_the_instance_is_unchanged() {
    let f = instantiate("i2", 0).unwrap();
    f.init();
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(
        unsafe { me::new_discrete_states::<Mock>(f.0, std::ptr::null_mut()) },
        ERROR
    );
    assert!(f.logged("fmi2NewDiscreteStates").contains("fmi2eventInfo"));
    assert_eq!(f.enter_ct(), OK);
    assert_eq!(f.set_x(&[0.25]), OK);
    // wrong nx, NULL, non-finite
    assert_eq!(f.set_x(&[1.0, 2.0]), ERROR);
    assert!(
        f.logged("fmi2SetContinuousStates").contains("nx = 2"),
        "{}",
        f.logged("fmi2SetContinuous")
    );
    assert_eq!(
        unsafe { me::set_continuous_states::<Mock>(f.0, std::ptr::null(), 1) },
        ERROR
    );
    assert!(f
        .logged("fmi2SetContinuousStates")
        .contains("argument x is NULL"));
    assert_eq!(f.set_x(&[f64::NAN]), ERROR);
    assert!(f.logged("fmi2SetContinuousStates").contains("x[0] = NaN"));
    assert_eq!(f.set_time(f64::INFINITY), ERROR);
    assert!(f.logged("fmi2SetTime").contains("time = inf"));
    let mut z = [0.0; 2];
    assert_eq!(
        unsafe { me::get_event_indicators::<Mock>(f.0, z.as_mut_ptr(), 2) },
        ERROR
    );
    assert!(f.logged("fmi2GetEventIndicators").contains("ni = 2"));
    assert_eq!(
        unsafe { me::get_derivatives::<Mock>(f.0, std::ptr::null_mut(), 1) },
        ERROR
    );
    assert!(f
        .logged("fmi2GetDerivatives")
        .contains("derivatives is NULL"));
    let (mut e, mut t) = (0, 0);
    let s = unsafe { me::completed_integrator_step::<Mock>(f.0, 1, std::ptr::null_mut(), &mut t) };
    assert_eq!(s, ERROR);
    let s = unsafe { me::completed_integrator_step::<Mock>(f.0, 1, &mut e, std::ptr::null_mut()) };
    assert_eq!(s, ERROR);
    // nothing of that reached the model
    assert_eq!(f.x(), (OK, 0.25));
    assert_eq!(f.completed(), (OK, 0, 0));
}

#[test]
fn nan_derivatives_are_a_discard() {
    let f = instantiate("i3", 0).unwrap();
    assert_eq!(f.set_real(2, 1e308), OK);
    f.init();
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(f.enter_ct(), OK);
    assert_eq!(f.set_x(&[-1e308]), OK);
    assert_eq!(f.dx().0, DISCARD);
    assert!(
        f.logged("fmi2GetDerivatives")
            .contains("derivative 0 is inf"),
        "{}",
        f.logged("fmi2GetDerivatives")
    );
}

#[test]
fn functions_of_the_other_kind_are_refused_by_name() {
    let me_inst = instantiate("i4", 0).unwrap();
    me_inst.init();
    assert_eq!(me_inst.do_step(), ERROR);
    let m = me_inst.logged("fmi2DoStep");
    assert!(
        m.contains("Co-Simulation function") && m.contains("Model Exchange"),
        "{m}"
    );
    // the instance is still usable
    assert_eq!(me_inst.new_discrete_states().0, OK);
    let cs = instantiate("i5", 1).unwrap();
    cs.init();
    assert_eq!(cs.set_time(0.5), ERROR);
    let m = cs.logged("fmi2SetTime");
    assert!(
        m.contains("Model Exchange function") && m.contains("Co-Simulation"),
        "{m}"
    );
    assert_eq!(cs.do_step(), OK);
    assert!(instantiate("bad-type", 2).is_none());
    assert!(last("bad-type", "fmi2Instantiate").contains("fmuType = 2"));
}

#[test]
fn fmu_states_keep_the_phase_and_refuse_the_other_kind() {
    let f = instantiate("i7", 0).unwrap();
    f.init();
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(f.enter_ct(), OK);
    assert_eq!(f.set_time(0.5), OK);
    assert_eq!(f.set_x(&[0.75]), OK);
    let mut s: FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    let blob = f.serialize(s);
    assert_eq!(f.set_time(0.9), OK);
    assert_eq!(f.set_x(&[0.1]), OK);
    assert_eq!(f.enter_event(), OK);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.x(), (OK, 0.75));
    assert_eq!(f.get_real(0), (OK, 0.5));
    assert_eq!(f.completed().0, OK, "back in ContinuousTimeMode");
    let mut s2: FmuState = std::ptr::null_mut();
    assert_eq!(f.deserialize(&blob, &mut s2), OK);
    assert_eq!(f.set_state(s2), OK);
    assert_eq!(f.x(), (OK, 0.75));
    // a co-simulation instance refuses it, and the reverse
    let cs = instantiate("i8", 1).unwrap();
    let mut s3: FmuState = std::ptr::null_mut();
    assert_eq!(cs.deserialize(&blob, &mut s3), ERROR);
    let m = cs.logged("fmi2DeSerializeFMUstate");
    assert!(
        m.contains("Model Exchange instance") && m.contains("Co-Simulation"),
        "{m}"
    );
    cs.init();
    assert_eq!(cs.get_state(&mut s3), OK);
    let cs_blob = cs.serialize(s3);
    let mut s4: FmuState = std::ptr::null_mut();
    assert_eq!(f.deserialize(&cs_blob, &mut s4), ERROR);
    assert!(f
        .logged("fmi2DeSerializeFMUstate")
        .contains("of a Co-Simulation instance"));
}

/// Every model-exchange function, and the common ones, in every phase of a
/// model-exchange instance: fmi2OK where the standard's mask allows the
/// call (and its arguments are fine), fmi2Error with "illegal call" where not.
#[test]
fn call_order_table() {
    type Call = fn(&Inst) -> c_int;
    let table: &[(&str, u32, Call)] = &[
        ("fmi2EnterEventMode", allowed::ENTER_EVENT_MODE, |f| {
            f.enter_event()
        }),
        ("fmi2NewDiscreteStates", allowed::NEW_DISCRETE_STATES, |f| {
            f.new_discrete_states().0
        }),
        (
            "fmi2EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME_MODE,
            |f| f.enter_ct(),
        ),
        (
            "fmi2CompletedIntegratorStep",
            allowed::COMPLETED_INTEGRATOR_STEP,
            |f| f.completed().0,
        ),
        ("fmi2SetTime", allowed::SET_TIME, |f| f.set_time(0.25)),
        (
            "fmi2SetContinuousStates",
            allowed::SET_CONTINUOUS_STATES,
            |f| f.set_x(&[0.5]),
        ),
        ("fmi2GetDerivatives", allowed::GET_DERIVATIVES, |f| f.dx().0),
        (
            "fmi2GetEventIndicators",
            allowed::GET_EVENT_INDICATORS,
            |f| f.z().0,
        ),
        (
            "fmi2GetContinuousStates",
            allowed::GET_CONTINUOUS_STATES,
            |f| f.x().0,
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            allowed::GET_NOMINALS,
            |f| f.nominal().0,
        ),
        ("fmi2GetReal", allowed::GET, |f| f.get_real(Y).0),
        ("fmi2SetReal", allowed::SET_REAL, |f| f.set_real(U, 0.5)),
        ("fmi2SetupExperiment", allowed::SETUP_EXPERIMENT, |f| {
            f.setup()
        }),
        ("fmi2EnterInitializationMode", allowed::ENTER_INIT, |f| {
            f.enter_init()
        }),
        ("fmi2ExitInitializationMode", allowed::EXIT_INIT, |f| {
            f.exit_init()
        }),
        ("fmi2Terminate", allowed::TERMINATE, |f| f.terminate()),
    ];
    // a fresh instance driven into each phase
    type Reach = fn(&Inst);
    let phases: &[(Phase, Reach)] = &[
        (Phase::Instantiated, |_| {}),
        (Phase::InitializationMode, |f| {
            assert_eq!(f.enter_init(), OK);
        }),
        (Phase::EventMode, |f| f.init()),
        (Phase::ContinuousTimeMode, |f| {
            f.init();
            assert_eq!(f.enter_ct(), OK);
        }),
        (Phase::Terminated, |f| {
            f.init();
            assert_eq!(f.terminate(), OK);
        }),
    ];
    for &(phase, reach) in phases {
        for &(name, mask, call) in table {
            let f = instantiate("i9", 0).unwrap();
            reach(&f);
            let want_ok = mask & phase as u32 != 0;
            let s = call(&f);
            if want_ok {
                assert_eq!(s, OK, "{name} in {phase:?}: {}", f.logged(name));
            } else {
                assert_eq!(s, ERROR, "{name} in {phase:?}");
                let m = f.logged(name);
                assert!(
                    m.contains(&format!("illegal call in state {}", phase.name())),
                    "{name}: {m}"
                );
            }
        }
    }
    // the co-simulation-only functions on a model-exchange instance, in any phase
    let f = instantiate("i10", 0).unwrap();
    f.init();
    let mut v = 0.0;
    let mut i = 0;
    let vr = Y;
    let order = 1;
    let statuses = unsafe {
        [
            ("fmi2DoStep", ffi::do_step::<Mock>(f.0, 0.0, 0.1, 1)),
            ("fmi2CancelStep", ffi::cancel_step::<Mock>(f.0)),
            ("fmi2GetStatus", ffi::get_status::<Mock>(f.0, 0, &mut i)),
            (
                "fmi2GetRealStatus",
                ffi::get_real_status::<Mock>(f.0, 2, &mut v),
            ),
            (
                "fmi2GetIntegerStatus",
                ffi::get_integer_status::<Mock>(f.0, 0, &mut i),
            ),
            (
                "fmi2GetBooleanStatus",
                ffi::get_boolean_status::<Mock>(f.0, 3, &mut i),
            ),
            (
                "fmi2SetRealInputDerivatives",
                ffi::set_real_input_derivatives::<Mock>(f.0, &vr, 1, &order, &v),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                ffi::get_real_output_derivatives::<Mock>(f.0, &vr, 1, &order, &mut v),
            ),
        ]
    };
    for (name, s) in statuses {
        assert_eq!(s, ERROR, "{name}");
        assert!(
            f.logged(name).contains("a Co-Simulation function"),
            "{name}: {}",
            f.logged(name)
        );
    }
}
