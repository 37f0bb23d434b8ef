//! The FMI 3.0 part of api_driver: the same library through its fmi3
//! functions (tests/common/fmi3.rs): a co-simulation run, a model-exchange
//! run with its time events, FMU states and blobs (also corrupted, also left
//! for fmi3FreeInstance), refused calls and instantiations, and an FMI 2.0
//! instance passed to FMI 3.0 functions.

use crate::common::fmi3::*;
use crate::common::helpers::*;
use crate::common::*;
use std::ptr::{null, null_mut};

pub fn all(calls: &mut usize) {
    co_simulation(calls);
    model_exchange(calls);
    fmu_states(calls);
    refused(calls);
}

fn co_simulation(calls: &mut usize) {
    let fmu = Fmu3::cs("cs3");
    ok3(
        &fmu,
        fmu.set_debug_logging(true, &[]),
        "fmi3SetDebugLogging",
    );
    fmu.set("road_alpha", 90.0);
    fmu.set_int("tire_contact", 1);
    fmu.initialize();
    let t = fmu.run_h(0.0, H, 2000);
    let (s, v) = fmu.get_f64(&vrs_of("Real", None));
    ok3(&fmu, s, "fmi3GetFloat64");
    assert!(v.iter().all(|x| x.is_finite()));
    let (s, d) = fmu.get_output_derivatives(&[vr("z_s")], &[1]);
    ok3(&fmu, s, "fmi3GetOutputDerivatives");
    assert!(d[0].is_finite());
    let (s, _) = fmu.do_step(t, 1.0);
    ok3(&fmu, s, "fmi3DoStep(1 s)");
    ok3(&fmu, fmu.terminate(), "fmi3Terminate");
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
    fmu.run_h(0.0, H, 200);
    *calls += 2201;
}

fn model_exchange(calls: &mut usize) {
    let fmu = Fmu3::me("me3");
    fmu.initialize();
    let (s, u) = fmu.update_discrete_states();
    ok3(&fmu, s, "fmi3UpdateDiscreteStates");
    let mut next = u.next_event_time_defined.then_some(u.next_event_time);
    ok3(
        &fmu,
        fmu.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    let (s, mut x) = fmu.get_states(28);
    ok3(&fmu, s, "fmi3GetContinuousStates");
    let (mut t, h) = (0.0f64, 1e-4);
    while t < 0.2 {
        let te = next.unwrap_or(f64::INFINITY);
        let t1 = (t + h).min(te);
        let (s, dx) = fmu.get_derivatives(28);
        ok3(&fmu, s, "fmi3GetContinuousStateDerivatives");
        for (x, d) in x.iter_mut().zip(&dx) {
            *x += (t1 - t) * d;
        }
        t = t1;
        ok3(&fmu, fmu.set_time(t), "fmi3SetTime");
        ok3(&fmu, fmu.set_states(&x), "fmi3SetContinuousStates");
        let (s, _, _) = fmu.completed_integrator_step();
        ok3(&fmu, s, "fmi3CompletedIntegratorStep");
        if t == te {
            ok3(&fmu, fmu.enter_event_mode(), "fmi3EnterEventMode");
            let (s, u) = fmu.update_discrete_states();
            ok3(&fmu, s, "fmi3UpdateDiscreteStates");
            next = u.next_event_time_defined.then_some(u.next_event_time);
            ok3(
                &fmu,
                fmu.enter_continuous_time_mode(),
                "fmi3EnterContinuousTimeMode",
            );
            x = fmu.get_states(28).1;
        }
        *calls += 1;
    }
    let (s, z) = fmu.get_event_indicators(8);
    ok3(&fmu, s, "fmi3GetEventIndicators");
    assert!(z.iter().all(|v| v.is_finite()));
    ok3(
        &fmu,
        fmu.get_nominals(28).0,
        "fmi3GetNominalsOfContinuousStates",
    );
    let mut state = null_mut();
    ok3(&fmu, fmu.get_fmu_state(&mut state), "fmi3GetFMUState");
    ok3(&fmu, fmu.set_fmu_state(state), "fmi3SetFMUState");
    // left for fmi3FreeInstance
    ok3(&fmu, fmu.terminate(), "fmi3Terminate");
}

fn fmu_states(calls: &mut usize) {
    let fmu = Fmu3::cs("states3");
    fmu.initialize();
    let t = fmu.run_h(0.0, H, 300);
    let (mut a, mut b) = (null_mut(), null_mut());
    ok3(&fmu, fmu.get_fmu_state(&mut a), "fmi3GetFMUState");
    let blob = fmu.serialize(a).expect("serialize");
    fmu.run_h(t, H, 100);
    ok3(
        &fmu,
        fmu.get_fmu_state(&mut a),
        "fmi3GetFMUState (in place)",
    );
    ok3(
        &fmu,
        fmu.deserialize(&blob, &mut b),
        "fmi3DeserializeFMUState",
    );
    ok3(&fmu, fmu.set_fmu_state(b), "fmi3SetFMUState");
    fmu.run_h(t, H, 100);
    let mut bad = blob.clone();
    bad[blob.len() / 3] ^= 1;
    let mut c = null_mut();
    assert_eq!(fmu.deserialize(&bad, &mut c), ERROR);
    assert_eq!(fmu.deserialize(&blob[..blob.len() / 2], &mut c), ERROR);
    assert!(c.is_null());
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    ok3(&fmu, fmu.free_fmu_state(&mut a), "fmi3FreeFMUState");
    // b is left for fmi3FreeInstance; an FMI 2.0 blob into FMI 3.0
    let f2 = Fmu::new("fmi2-blob");
    initialize(&f2);
    let mut s2 = null_mut();
    ok(&f2, f2.get_fmu_state(&mut s2), "fmi2GetFMUstate");
    let blob2 = f2.serialize(s2).expect("fmi2SerializeFMUstate");
    ok3(
        &fmu,
        fmu.deserialize(&blob2, &mut b),
        "fmi3DeserializeFMUState(FMI 2.0 blob)",
    );
    *calls += 500;
}

fn refused(calls: &mut usize) {
    let fmu = Fmu3::cs("refused3");
    let f = fmu.f();
    assert_eq!(fmu.do_step(0.0, H).0, ERROR);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    assert_eq!(fmu.set_f64(&[vr("m_s")], &[f64::NAN]), ERROR);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    assert_eq!(fmu.set_f64(&[vr("m_s")], &[-1.0]), ERROR);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    assert_eq!(fmu.get_i32(&[vr("z_s")]).0, ERROR);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
    // SAFETY: live instance; NULL arrays and outputs must be refused before use.
    unsafe {
        assert_eq!(
            (f.fmi3GetFloat64)(fmu.raw(), null(), 3, null_mut(), 3),
            ERROR
        );
        ok3(&fmu, fmu.reset(), "fmi3Reset");
        fmu.initialize();
        let (mut a, mut t) = (false, 0.0);
        assert_eq!(
            (f.fmi3DoStep)(fmu.raw(), 0.0, H, true, &mut a, null_mut(), &mut a, &mut t),
            ERROR
        );
        assert_eq!(
            (f.fmi3GetFloat32)(fmu.raw(), [vr("z_s")].as_ptr(), 1, &mut 0.0, 1),
            ERROR
        );
        assert_eq!(
            (f.fmi3GetDirectionalDerivative)(
                fmu.raw(),
                null(),
                0,
                null(),
                0,
                null(),
                0,
                null_mut(),
                0
            ),
            ERROR
        );
        assert_eq!((f.fmi3EnterConfigurationMode)(fmu.raw()), ERROR);
        assert_eq!((f.fmi3SetClock)(fmu.raw(), [0].as_ptr(), 1, &true), ERROR);
    }
    let token = Args3 {
        token: Some("{wrong}".into()),
        ..Default::default()
    };
    assert!(try_instantiate3(fns3(), Kind3::ModelExchange, token).is_err());
    let ev = Args3 {
        event_mode_used: true,
        ..Default::default()
    };
    assert!(try_instantiate3(fns3(), Kind3::CoSimulation, ev).is_err());
    let f2 = Fmu::new("fmi2-foreign");
    // SAFETY: a live FMI 2.0 instance: refused by its tag.
    unsafe {
        assert_eq!((fns3().fmi3Reset)(f2.raw()), ERROR);
        (fns3().fmi3FreeInstance)(f2.raw());
    }
    assert!(fmu.sink().messages().len() >= 8);
    *calls += 20;
}
