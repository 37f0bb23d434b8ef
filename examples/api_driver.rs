//! Drives the whole FMI 2.0 co-simulation API of the built FullCar library
//! through dlopen, as a C master would: normal runs, every kind of refused call,
//! a failed step, FMU states (kept, freed, serialized, corrupted), reset,
//! several instances and threads, and a Model Exchange run with its events,
//! refused calls and FMU states; then the same through the FMI 3.0 functions
//! (examples/api_driver/fmi3.rs). Meant for `tools/valgrind.sh` (memcheck),
//! so it is short: a few seconds of simulated time.
//!
//! cargo build --release --lib --example api_driver
//! FULLCAR_LIB=target/release/libfullcar.so target/release/examples/api_driver

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "api_driver/fmi3.rs"]
mod fmi3_part;

use common::helpers::*;
use common::*;
use std::ptr::{null, null_mut};

fn main() {
    let clock = std::time::Instant::now();
    let mut calls = 0usize;
    normal_run(&mut calls);
    refused_calls(&mut calls);
    failed_step(&mut calls);
    fmu_states(&mut calls);
    instantiate_failures(&mut calls);
    threads(&mut calls);
    model_exchange(&mut calls);
    fmi3_part::all(&mut calls);
    println!(
        "api_driver: {} ({} FMI functions), {calls} doSteps and instantiations checked, {:.2?}",
        lib().path.display(),
        FUNCTION_NAMES.len(),
        clock.elapsed()
    );
}

/// 3 s with logging on, terminate, reset, 0.5 s more with inputs and ramps.
fn normal_run(calls: &mut usize) {
    let fmu = Fmu::with_logging("normal", true);
    ok(
        &fmu,
        fmu.set_debug_logging(true, &[]),
        "fmi2SetDebugLogging",
    );
    fmu.set("road_alpha", 30.0);
    fmu.set_int("road_mode", 1);
    initialize(&fmu);
    let t = run(&fmu, 0.0, 3000);
    *calls += 3000;
    let _ = all_values(&fmu);
    let (s, d) = fmu.get_output_derivatives(&[vr("z_s"), vr("dz_s")], &[1, 1]);
    ok(&fmu, s, "fmi2GetRealOutputDerivatives");
    assert!(d.iter().all(|x| x.is_finite()));
    ok(&fmu, fmu.get_real_status(LAST_SUCCESSFUL_TIME).0, "status");
    ok(&fmu, fmu.get_boolean_status(TERMINATED).0, "status");
    ok(&fmu, fmu.terminate(), "fmi2Terminate");
    assert!(t > 2.9);
    ok(&fmu, fmu.reset(), "fmi2Reset");
    fmu.set_int("road_mode", 0);
    fmu.set_int("solver", 1);
    initialize(&fmu);
    fmu.set("road_in_fl", 0.01);
    ok(
        &fmu,
        fmu.set_input_derivatives(&[vr("road_in_fr")], &[1], &[0.2]),
        "fmi2SetRealInputDerivatives",
    );
    run(&fmu, 0.0, 500);
    *calls += 500;
    ok(&fmu, fmu.terminate(), "fmi2Terminate");
}

/// Illegal calls, NULL arrays, unknown references, NaN, bad categories, unsupported
/// functions: all refused; the instance runs on.
fn refused_calls(calls: &mut usize) {
    let fmu = Fmu::new("refused");
    assert_eq!(fmu.do_step(0.0, H), ERROR);
    assert_eq!(fmu.get_real(&[vr("z_s")]).0, ERROR);
    assert_eq!(fmu.set_real(&[vr("m_s")], &[f64::NAN]), ERROR);
    assert_eq!(fmu.set_real(&[vr("m_s")], &[-1.0]), ERROR);
    assert_eq!(fmu.set_real(&[100_000], &[1.0]), ERROR);
    assert_eq!(fmu.set_integer(&[vr("road_mode")], &[7]), ERROR);
    assert_eq!(fmu.set_string(&[0], &["x"]), ERROR);
    assert_eq!(fmu.set_debug_logging(true, &["logNothing"]), ERROR);
    assert_eq!(fmu.exit_init(), ERROR);
    initialize(&fmu);
    let f = &lib().fns;
    // SAFETY: live instance; NULL arrays with nvr > 0 must be refused before use.
    unsafe {
        assert_eq!((f.fmi2GetReal)(fmu.raw(), null(), 3, null_mut()), ERROR);
        assert_eq!((f.fmi2SetReal)(fmu.raw(), null(), 3, null()), ERROR);
        assert_eq!(
            (f.fmi2GetBooleanStatus)(fmu.raw(), TERMINATED, null_mut()),
            ERROR
        );
    }
    assert_eq!(fmu.do_step(5.0, H), ERROR);
    assert_eq!(fmu.do_step(0.0, -H), ERROR);
    assert_eq!(fmu.do_step(0.0, f64::NAN), ERROR);
    assert_eq!(fmu.get_string(&[1]), ERROR);
    assert_eq!(fmu.cancel_step(), ERROR);
    assert_eq!(fmu.get_status(DO_STEP_STATUS).0, ERROR);
    assert_eq!(fmu.get_integer_status(DO_STEP_STATUS).0, ERROR);
    assert_eq!(fmu.get_string_status(PENDING_STATUS), ERROR);
    assert_eq!(
        fmu.get_directional_derivative(&[vr("z_s")], &[vr("road_in_fl")], &[1.0])
            .0,
        ERROR
    );
    assert_eq!(fmu.set_real(&[vr("road_in_fl")], &[f64::INFINITY]), ERROR);
    run(&fmu, 0.0, 200);
    *calls += 200;
    assert!(fmu.sink().messages().len() >= 20);
}

/// RK4 beyond its stability limit: fmi2Discard, status functions, terminate, reset, run.
fn failed_step(calls: &mut usize) {
    let fmu = Fmu::new("failed");
    fmu.set_int("solver", 1);
    fmu.set("k_tire_front", 1e9);
    fmu.set("m_u_front", 1e-3);
    initialize(&fmu);
    assert_eq!(fmu.do_step(0.0, 0.01), DISCARD);
    assert_eq!(fmu.get_boolean_status(TERMINATED), (OK, 1));
    assert_eq!(fmu.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 0.0));
    let _ = nan_reals(&fmu);
    ok(&fmu, fmu.terminate(), "fmi2Terminate");
    ok(&fmu, fmu.reset(), "fmi2Reset");
    initialize(&fmu);
    run(&fmu, 0.0, 100);
    *calls += 101;
}

/// States got, set, updated in place, serialized, deserialized (also into another
/// instance), corrupted, freed, and some left for fmi2FreeInstance.
fn fmu_states(calls: &mut usize) {
    let a = Fmu::new("a");
    let b = Fmu::new("b");
    initialize(&a);
    let t = run(&a, 0.0, 250);
    *calls += 250;
    let mut s: FmuState = null_mut();
    ok(&a, a.get_fmu_state(&mut s), "get");
    ok(&a, a.get_fmu_state(&mut s), "get in place");
    let blob = a.serialize(s).expect("serialize");
    let mut kept: FmuState = null_mut();
    ok(
        &a,
        a.deserialize(&blob, &mut kept),
        "deserialize (kept until free instance)",
    );
    let mut into_b: FmuState = null_mut();
    ok(&b, b.deserialize(&blob, &mut into_b), "deserialize into b");
    ok(&b, b.set_fmu_state(into_b), "set in b");
    run(&b, t, 250);
    *calls += 250;
    ok(&b, b.free_fmu_state(&mut into_b), "free in b");
    for n in [0, 10, 28, 36, blob.len() / 2, blob.len() - 1] {
        let mut x: FmuState = null_mut();
        assert_eq!(a.deserialize(&blob[..n], &mut x), ERROR);
    }
    for pos in (0..blob.len()).step_by(97) {
        let mut bad = blob.clone();
        bad[pos] ^= 0x40;
        let mut x: FmuState = null_mut();
        assert_eq!(a.deserialize(&bad, &mut x), ERROR);
    }
    let mut x: FmuState = null_mut();
    assert_eq!(a.deserialize(&[], &mut x), ERROR);
    assert_eq!(a.set_fmu_state(into_b), ERROR, "a freed state");
    let mut local = 0u64;
    assert_eq!(a.set_fmu_state(&mut local as *mut u64 as FmuState), ERROR);
    ok(&a, a.set_fmu_state(s), "set");
    run(&a, t, 250);
    *calls += 250;
    ok(&a, a.free_fmu_state(&mut s), "free");
    for _ in 0..200 {
        let mut y: FmuState = null_mut();
        ok(&a, a.get_fmu_state(&mut y), "get");
        ok(&a, a.free_fmu_state(&mut y), "free");
    }
    let mut left: FmuState = null_mut();
    ok(
        &b,
        b.get_fmu_state(&mut left),
        "a state left for fmi2FreeInstance",
    );
    // `kept` and `left` are freed by fmi2FreeInstance when a and b are dropped
}

fn instantiate_failures(calls: &mut usize) {
    for args in [
        InstantiateArgs {
            name: Some(""),
            ..Default::default()
        },
        InstantiateArgs {
            guid: Some("{wrong}".into()),
            ..Default::default()
        },
        InstantiateArgs {
            fmu_type: 2,
            ..Default::default()
        },
        InstantiateArgs {
            name: None,
            guid: None,
            ..Default::default()
        },
    ] {
        assert!(try_instantiate(args).is_err());
        *calls += 1;
    }
    // SAFETY: NULL instances are refused before use.
    unsafe {
        (lib().fns.fmi2FreeInstance)(null_mut());
        assert_eq!((lib().fns.fmi2Reset)(null_mut()), ERROR);
    }
}

/// Four instances on four threads.
fn threads(calls: &mut usize) {
    let handles: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || {
                let fmu = Fmu::new(&format!("thread-{k}"));
                fmu.set("sigma", 0.5 * k as f64);
                initialize(&fmu);
                run(&fmu, 0.0, 500);
                fmu.real("z_s")
            })
        })
        .collect();
    for h in handles {
        assert!(h.join().expect("thread").is_finite());
        *calls += 500;
    }
}

/// 0.2 s of Model Exchange with explicit Euler steps of 1e-4 s that land on
/// the time events, event iterations, refused calls and an FMU state.
fn model_exchange(calls: &mut usize) {
    use common::me::EventInfo;
    let (nx, nz) = (fullcar::sim::N_STATES, fullcar::sim::N_INDICATORS);
    let fmu = Fmu::new_me("exchange");
    fmu.set_int("tire_contact", 1);
    fmu.set("stats_t_start", 0.1);
    initialize(&fmu);
    let iterate = |fmu: &Fmu| -> EventInfo {
        let (s, info) = fmu.new_discrete_states();
        ok(fmu, s, "fmi2NewDiscreteStates");
        info
    };
    let mut info = iterate(&fmu);
    ok(
        &fmu,
        fmu.enter_continuous_time_mode(),
        "fmi2EnterContinuousTimeMode",
    );
    let mut x = fmu.get_states(nx).1;
    let mut t: f64 = 0.0;
    while t < 0.2 {
        let next = if info.next_event_time_defined != 0 {
            info.next_event_time
        } else {
            f64::INFINITY
        };
        let t_next = (t + 1e-4).min(next);
        let (s, dx) = fmu.get_derivatives(nx);
        ok(&fmu, s, "fmi2GetDerivatives");
        for (xi, d) in x.iter_mut().zip(&dx) {
            *xi += (t_next - t) * d;
        }
        t = t_next;
        ok(&fmu, fmu.set_time(t), "fmi2SetTime");
        ok(&fmu, fmu.set_states(&x), "fmi2SetContinuousStates");
        ok(
            &fmu,
            fmu.get_event_indicators(nz).0,
            "fmi2GetEventIndicators",
        );
        ok(
            &fmu,
            fmu.completed_integrator_step().0,
            "fmi2CompletedIntegratorStep",
        );
        if t == next {
            ok(&fmu, fmu.enter_event_mode(), "fmi2EnterEventMode");
            info = iterate(&fmu);
            ok(
                &fmu,
                fmu.enter_continuous_time_mode(),
                "fmi2EnterContinuousTimeMode",
            );
            x = fmu.get_states(nx).1;
        }
        *calls += 1;
    }
    ok(
        &fmu,
        fmu.get_nominals(nx).0,
        "fmi2GetNominalsOfContinuousStates",
    );
    let _ = all_values(&fmu);
    let mut state = null_mut();
    ok(&fmu, fmu.get_fmu_state(&mut state), "fmi2GetFMUstate");
    let blob = fmu.serialize(state).expect("serialize");
    let mut copy = null_mut();
    ok(
        &fmu,
        fmu.deserialize(&blob, &mut copy),
        "fmi2DeSerializeFMUstate",
    );
    ok(&fmu, fmu.set_fmu_state(copy), "fmi2SetFMUstate");
    for s in [&mut state, &mut copy] {
        ok(&fmu, fmu.free_fmu_state(s), "fmi2FreeFMUstate");
    }
    // refused: a co-simulation call, wrong sizes, a NaN state
    expect_error(&fmu, &["fmi2DoStep"], || fmu.do_step(t, 1e-3));
    expect_error(&fmu, &["fmi2GetDerivatives"], || {
        fmu.get_derivatives(nx + 1).0
    });
    x[0] = f64::NAN;
    expect_error(&fmu, &["fmi2SetContinuousStates"], || fmu.set_states(&x));
    ok(&fmu, fmu.terminate(), "fmi2Terminate");
}
