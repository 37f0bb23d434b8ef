//! What FullCar's FMI 3.0 functions refuse, each with fmi3Error (or a NULL
//! instance) and a message: NULL instances and arrays, NULL output
//! arguments, nValues != nValueReferences, unknown value references and
//! ones of another type, the types without variables, NaN, a bad parameter,
//! a wrong instantiationToken, event mode and intermediate variables in
//! co-simulation, scheduled execution, the functions of capabilities the FMU
//! does not declare, and instances of one standard passed to the functions
//! of the other. Nothing crashes; each refusal but the instantiation ones
//! leaves the instance Terminated, and fmi3Reset makes it usable again.
//!
//! Run: `cargo test --release --test fmi3 -- input::`.

use crate::common::fmi3::*;
use crate::common::helpers::*;
use crate::common::*;
use fullcar::sim::N_STATES;
use std::ptr::{null, null_mut};

/// `call` is refused with fmi3Error and a message with every word; the instance is then
/// Terminated; fmi3Reset and initialization bring it back to StepMode or EventMode.
#[track_caller]
fn refused(fmu: &Fmu3, words: &[&str], call: impl FnOnce() -> Status) {
    expect_error3(fmu, words, call);
    assert_terminated(fmu);
    ok3(fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
}

#[test]
fn a_null_instance_is_refused_by_every_function() {
    let f = fns3();
    // SAFETY: NULL instances must be refused before anything is read.
    unsafe {
        assert_eq!(
            (f.fmi3DoStep)(
                null_mut(),
                0.0,
                H,
                true,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut()
            ),
            ERROR
        );
        assert_eq!(
            (f.fmi3GetFloat64)(null_mut(), null(), 0, null_mut(), 0),
            ERROR
        );
        assert_eq!((f.fmi3SetFloat64)(null_mut(), null(), 0, null(), 0), ERROR);
        assert_eq!(
            (f.fmi3EnterInitializationMode)(null_mut(), false, 0.0, 0.0, false, 0.0),
            ERROR
        );
        assert_eq!((f.fmi3Reset)(null_mut()), ERROR);
        assert_eq!(
            (f.fmi3GetNumberOfContinuousStates)(null_mut(), &mut 0),
            ERROR
        );
        assert_eq!((f.fmi3EnterConfigurationMode)(null_mut()), ERROR);
        assert_eq!((f.fmi3GetFMUState)(null_mut(), &mut null_mut()), ERROR);
        (f.fmi3FreeInstance)(null_mut());
    }
}

#[test]
fn null_arrays_and_wrong_counts_are_refused() {
    let fmu = Fmu3::cs("arrays");
    fmu.initialize();
    let f = fmu.f();
    let (z, mut out) = ([vr("z_s"), vr("phi")], [0.0; 2]);
    // SAFETY: live instance; NULL arrays with n > 0 must be refused before use.
    refused(
        &fmu,
        &["fmi3GetFloat64", "valueReferences", "NULL"],
        || unsafe { (f.fmi3GetFloat64)(fmu.raw(), null(), 2, out.as_mut_ptr(), 2) },
    );
    refused(&fmu, &["fmi3GetFloat64", "values", "NULL"], || unsafe {
        (f.fmi3GetFloat64)(fmu.raw(), z.as_ptr(), 2, null_mut(), 2)
    });
    refused(&fmu, &["fmi3SetFloat64", "NULL"], || unsafe {
        (f.fmi3SetFloat64)(fmu.raw(), [vr("road_in_fl")].as_ptr(), 1, null(), 1)
    });
    refused(
        &fmu,
        &["fmi3GetFloat64", "nValues = 1", "must be 2"],
        || unsafe { (f.fmi3GetFloat64)(fmu.raw(), z.as_ptr(), 2, out.as_mut_ptr(), 1) },
    );
    refused(&fmu, &["fmi3SetInt32", "nValues = 3"], || unsafe {
        (f.fmi3SetInt32)(
            fmu.raw(),
            [vr("road_mode")].as_ptr(),
            1,
            [1, 1, 1].as_ptr(),
            3,
        )
    });
    refused(&fmu, &["fmi3GetOutputDerivatives", "nValues"], || unsafe {
        (f.fmi3GetOutputDerivatives)(
            fmu.raw(),
            z.as_ptr(),
            2,
            [1, 1].as_ptr(),
            out.as_mut_ptr(),
            1,
        )
    });
    refused(&fmu, &["fmi3SetDebugLogging", "categories"], || unsafe {
        (f.fmi3SetDebugLogging)(fmu.raw(), true, 2, null())
    });
    let me = Fmu3::me("arrays");
    me.initialize();
    ok3(
        &me,
        me.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    expect_error3(&me, &["fmi3GetContinuousStates", "28"], || {
        me.get_states(N_STATES - 1).0
    });
    assert_terminated(&me);
    let me = Fmu3::me("arrays");
    me.initialize();
    expect_error3(&me, &["fmi3GetEventIndicators", "NULL"], || unsafe {
        (me.f().fmi3GetEventIndicators)(me.raw(), null_mut(), 8)
    });
}

#[test]
fn null_output_arguments_are_refused_before_anything_happens() {
    let fmu = Fmu3::cs("outputs");
    fmu.initialize();
    let f = fmu.f();
    let (mut a, mut b, mut c, mut t) = (false, false, false, 0.0);
    // SAFETY: live instance; each call has exactly one NULL output.
    refused(
        &fmu,
        &["fmi3DoStep", "eventHandlingNeeded", "NULL"],
        || unsafe { (f.fmi3DoStep)(fmu.raw(), 0.0, H, true, null_mut(), &mut b, &mut c, &mut t) },
    );
    refused(&fmu, &["fmi3DoStep", "terminateSimulation"], || unsafe {
        (f.fmi3DoStep)(fmu.raw(), 0.0, H, true, &mut a, null_mut(), &mut c, &mut t)
    });
    refused(&fmu, &["fmi3DoStep", "earlyReturn"], || unsafe {
        (f.fmi3DoStep)(fmu.raw(), 0.0, H, true, &mut a, &mut b, null_mut(), &mut t)
    });
    refused(&fmu, &["fmi3DoStep", "lastSuccessfulTime"], || unsafe {
        (f.fmi3DoStep)(fmu.raw(), 0.0, H, true, &mut a, &mut b, &mut c, null_mut())
    });
    // the step was not taken: the run starts at 0 still
    fmu.run_h(0.0, H, 3);
    let me = Fmu3::me("outputs");
    me.initialize();
    let mut flags = [false; 5];
    let mut next = 0.0;
    for i in 0..6 {
        let [p0, p1, p2, p3, p4] = &mut flags;
        let mut ptrs: [*mut bool; 5] = [p0, p1, p2, p3, p4];
        let mut next_ptr: *mut f64 = &mut next;
        if i < 5 {
            ptrs[i] = null_mut();
        } else {
            next_ptr = null_mut();
        }
        expect_error3(&me, &["fmi3UpdateDiscreteStates", "NULL"], || unsafe {
            (me.f().fmi3UpdateDiscreteStates)(
                me.raw(),
                ptrs[0],
                ptrs[1],
                ptrs[2],
                ptrs[3],
                ptrs[4],
                next_ptr,
            )
        });
        ok3(&me, me.reset(), "fmi3Reset");
        me.initialize();
    }
    ok3(
        &me,
        me.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    let mut e = false;
    expect_error3(
        &me,
        &["fmi3CompletedIntegratorStep", "terminateSimulation", "NULL"],
        || unsafe { (me.f().fmi3CompletedIntegratorStep)(me.raw(), true, &mut e, null_mut()) },
    );
    ok3(&me, me.reset(), "fmi3Reset");
    me.initialize();
    ok3(
        &me,
        me.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    expect_error3(
        &me,
        &["fmi3CompletedIntegratorStep", "enterEventMode"],
        || unsafe { (me.f().fmi3CompletedIntegratorStep)(me.raw(), true, null_mut(), &mut e) },
    );
    expect_error3(
        &me,
        &["fmi3GetNumberOfContinuousStates", "NULL"],
        || unsafe { (me.f().fmi3GetNumberOfContinuousStates)(me.raw(), null_mut()) },
    );
}

#[test]
fn unknown_and_mistyped_value_references_are_refused_with_their_names() {
    let fmu = Fmu3::cs("vrs");
    fmu.initialize();
    refused(
        &fmu,
        &["fmi3GetFloat64", "unknown value reference 100000"],
        || fmu.get_f64(&[100_000]).0,
    );
    refused(&fmu, &["fmi3SetFloat64", "unknown value reference"], || {
        fmu.set_f64(&[vr("road_in_fl"), 99_999], &[0.0, 0.0])
    });
    // named with FMI 3.0's type names
    refused(
        &fmu,
        &["fmi3GetInt32", "(z_s) is not of type Int32"],
        || fmu.get_i32(&[vr("z_s")]).0,
    );
    refused(
        &fmu,
        &["fmi3GetFloat64", "(road_mode) is not of type Float64"],
        || fmu.get_f64(&[vr("road_mode")]).0,
    );
    refused(&fmu, &["fmi3SetBoolean", "z_s"], || {
        fmu.set_bool(&[vr("z_s")], &[true])
    });
    // the types without variables: a value reference of another type, or unknown
    let z = [vr("z_s")];
    let f = fmu.f();
    type Get = fn(&Fmu3, &[Vr]) -> Status;
    let gets: [(&str, Get); 12] = [
        ("fmi3GetFloat32", |m, v| unsafe {
            (m.f().fmi3GetFloat32)(m.raw(), v.as_ptr(), 1, &mut 0.0, 1)
        }),
        ("fmi3GetInt8", |m, v| unsafe {
            (m.f().fmi3GetInt8)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetUInt8", |m, v| unsafe {
            (m.f().fmi3GetUInt8)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetInt16", |m, v| unsafe {
            (m.f().fmi3GetInt16)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetUInt16", |m, v| unsafe {
            (m.f().fmi3GetUInt16)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetUInt32", |m, v| unsafe {
            (m.f().fmi3GetUInt32)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetInt64", |m, v| unsafe {
            (m.f().fmi3GetInt64)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetUInt64", |m, v| unsafe {
            (m.f().fmi3GetUInt64)(m.raw(), v.as_ptr(), 1, &mut 0, 1)
        }),
        ("fmi3GetString", |m, v| unsafe {
            (m.f().fmi3GetString)(m.raw(), v.as_ptr(), 1, &mut null(), 1)
        }),
        ("fmi3GetBinary", |m, v| unsafe {
            (m.f().fmi3GetBinary)(m.raw(), v.as_ptr(), 1, &mut 0, &mut null(), 1)
        }),
        ("fmi3GetClock", |m, v| unsafe {
            (m.f().fmi3GetClock)(m.raw(), v.as_ptr(), 1, &mut false)
        }),
        ("fmi3SetFloat32", |m, v| unsafe {
            (m.f().fmi3SetFloat32)(m.raw(), v.as_ptr(), 1, &0.0, 1)
        }),
    ];
    for (name, get) in gets {
        refused(&fmu, &[name, "z_s", "Float64"], || get(&fmu, &z));
        refused(&fmu, &[name, "unknown value reference 77777"], || {
            get(&fmu, &[77_777])
        });
    }
    // SAFETY: live instance; one value reference, one value.
    refused(&fmu, &["fmi3SetString", "z_s"], || unsafe {
        (f.fmi3SetString)(fmu.raw(), z.as_ptr(), 1, &c"x".as_ptr(), 1)
    });
    refused(&fmu, &["fmi3SetUInt64", "z_s"], || unsafe {
        (f.fmi3SetUInt64)(fmu.raw(), z.as_ptr(), 1, &7, 1)
    });
}

#[test]
fn nan_and_bad_parameters_are_refused_by_name() {
    let fmu = Fmu3::cs("values");
    expect_error3(&fmu, &["fmi3SetFloat64", "m_s"], || {
        fmu.set_f64(&[vr("m_s")], &[-1.0])
    });
    assert_terminated(&fmu);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    expect_error3(&fmu, &["fmi3SetFloat64", "m_s", "NaN"], || {
        fmu.set_f64(&[vr("m_s")], &[f64::NAN])
    });
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    expect_error3(&fmu, &["fmi3SetInt32", "road_mode"], || {
        fmu.set_i32(&[vr("road_mode")], &[7])
    });
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
    expect_error3(&fmu, &["fmi3SetFloat64", "road_in_fl"], || {
        fmu.set_f64(&[vr("road_in_fl")], &[f64::NAN])
    });
    // all or nothing: a refused set leaves every value as it was
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    let before = fmu.get_f64(&[vr("m_s"), vr("sigma")]).1;
    let s = fmu.set_f64(&[vr("sigma"), vr("m_s")], &[3.0, -1.0]);
    assert_eq!(s, ERROR);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    assert_eq!(fmu.get_f64(&[vr("m_s"), vr("sigma")]).1, before);
    // a bad time step
    fmu.initialize();
    expect_error3(&fmu, &["fmi3DoStep"], || fmu.do_step(0.0, f64::NAN).0);
    ok3(&fmu, fmu.reset(), "fmi3Reset");
    fmu.initialize();
    expect_error3(&fmu, &["fmi3DoStep"], || fmu.do_step(5.0, H).0);
}

#[test]
fn instantiation_refusals_return_null_and_log_why() {
    let token = |t: Option<&str>| Args3 {
        token: t.map(String::from),
        ..Default::default()
    };
    for kind in [Kind3::CoSimulation, Kind3::ModelExchange] {
        let msgs = try_instantiate3(fns3(), kind, token(Some("{not-the-guid}")))
            .err()
            .expect("a wrong instantiationToken must give NULL");
        assert!(
            msgs.iter().any(|m| m.status == ERROR
                && m.mentions(&["instantiationToken", "{not-the-guid}", &guid()])),
            "{msgs:#?}"
        );
        let msgs = try_instantiate3(fns3(), kind, token(None))
            .err()
            .expect("NULL token");
        assert!(
            msgs.iter()
                .any(|m| m.mentions(&["instantiationToken", "NULL"])),
            "{msgs:#?}"
        );
        let args = Args3 {
            name: None,
            ..Default::default()
        };
        let msgs = try_instantiate3(fns3(), kind, args)
            .err()
            .expect("NULL name");
        assert!(
            msgs.iter().any(|m| m.mentions(&["instanceName"])),
            "{msgs:#?}"
        );
    }
    let args = Args3 {
        event_mode_used: true,
        ..Default::default()
    };
    let msgs = try_instantiate3(fns3(), Kind3::CoSimulation, args)
        .err()
        .expect("eventModeUsed");
    assert!(msgs
        .iter()
        .any(|m| m.mentions(&["fmi3InstantiateCoSimulation", "eventModeUsed"])));
    let args = Args3 {
        required_intermediate: &[1, 2],
        ..Default::default()
    };
    let msgs = try_instantiate3(fns3(), Kind3::CoSimulation, args)
        .err()
        .expect("intermediate");
    assert!(msgs
        .iter()
        .any(|m| m.mentions(&["nRequiredIntermediateVariables = 2"])));
    // scheduled execution: NULL, with the reason at the callback
    let env = Env3::new();
    let token = std::ffi::CString::new(guid()).unwrap();
    // SAFETY: valid strings and an environment alive for the call.
    let c = unsafe {
        (fns3().fmi3InstantiateScheduledExecution)(
            c"sched".as_ptr(),
            token.as_ptr(),
            c"file:///".as_ptr(),
            false,
            false,
            env.ptr(),
            Env3::callback(),
            None,
            None,
            None,
        )
    };
    assert!(c.is_null());
    let msgs = env.sink.take();
    assert!(
        msgs.iter().any(|m| m.status == ERROR
            && m.mentions(&["fmi3InstantiateScheduledExecution", "scheduled execution"])),
        "{msgs:#?}"
    );
    assert!(
        stray3().lock().unwrap().is_empty(),
        "every message came with its environment"
    );
}

#[test]
fn every_unsupported_function_says_why() {
    let fmu = Fmu3::me("unsupported");
    fmu.initialize();
    let f = fmu.f();
    type Call = fn(&Fmu3) -> Status;
    // SAFETY (each): live instance; NULL arrays with zero counts, valid slots.
    let calls: [(&str, &str, Call); 16] = [
        (
            "fmi3GetNumberOfVariableDependencies",
            "dependencies",
            |m| unsafe { (m.f().fmi3GetNumberOfVariableDependencies)(m.raw(), 1, &mut 0) },
        ),
        ("fmi3GetVariableDependencies", "dependencies", |m| unsafe {
            (m.f().fmi3GetVariableDependencies)(
                m.raw(),
                1,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            )
        }),
        (
            "fmi3GetDirectionalDerivative",
            "providesDirectionalDerivatives",
            |m| unsafe {
                (m.f().fmi3GetDirectionalDerivative)(
                    m.raw(),
                    null(),
                    0,
                    null(),
                    0,
                    null(),
                    0,
                    null_mut(),
                    0,
                )
            },
        ),
        (
            "fmi3GetAdjointDerivative",
            "providesAdjointDerivatives",
            |m| unsafe {
                (m.f().fmi3GetAdjointDerivative)(
                    m.raw(),
                    null(),
                    0,
                    null(),
                    0,
                    null(),
                    0,
                    null_mut(),
                    0,
                )
            },
        ),
        ("fmi3EnterConfigurationMode", "configuration mode", |m| {
            m.plain(m.f().fmi3EnterConfigurationMode)
        }),
        ("fmi3ExitConfigurationMode", "configuration mode", |m| {
            m.plain(m.f().fmi3ExitConfigurationMode)
        }),
        ("fmi3GetIntervalDecimal", "clocks", |m| unsafe {
            (m.f().fmi3GetIntervalDecimal)(m.raw(), null(), 0, null_mut(), null_mut())
        }),
        ("fmi3GetIntervalFraction", "clocks", |m| unsafe {
            (m.f().fmi3GetIntervalFraction)(m.raw(), null(), 0, null_mut(), null_mut(), null_mut())
        }),
        ("fmi3GetShiftDecimal", "clocks", |m| unsafe {
            (m.f().fmi3GetShiftDecimal)(m.raw(), null(), 0, null_mut())
        }),
        ("fmi3GetShiftFraction", "clocks", |m| unsafe {
            (m.f().fmi3GetShiftFraction)(m.raw(), null(), 0, null_mut(), null_mut())
        }),
        ("fmi3SetIntervalDecimal", "clocks", |m| unsafe {
            (m.f().fmi3SetIntervalDecimal)(m.raw(), null(), 0, null())
        }),
        ("fmi3SetIntervalFraction", "clocks", |m| unsafe {
            (m.f().fmi3SetIntervalFraction)(m.raw(), null(), 0, null(), null())
        }),
        ("fmi3SetShiftDecimal", "clocks", |m| unsafe {
            (m.f().fmi3SetShiftDecimal)(m.raw(), null(), 0, null())
        }),
        ("fmi3SetShiftFraction", "clocks", |m| unsafe {
            (m.f().fmi3SetShiftFraction)(m.raw(), null(), 0, null(), null())
        }),
        ("fmi3EvaluateDiscreteStates", "clocked partitions", |m| {
            m.plain(m.f().fmi3EvaluateDiscreteStates)
        }),
        (
            "fmi3ActivateModelPartition",
            "scheduled execution",
            |m| unsafe { (m.f().fmi3ActivateModelPartition)(m.raw(), 0, 0.0) },
        ),
    ];
    let _ = f;
    for (name, why, call) in calls {
        refused(&fmu, &[name, why], || call(&fmu));
    }
    // and the co-simulation instance has no event mode and no step mode to enter
    let cs = Fmu3::cs("unsupported");
    cs.initialize();
    refused(&cs, &["fmi3EnterEventMode", "hasEventMode = false"], || {
        cs.enter_event_mode()
    });
    refused(&cs, &["fmi3EnterStepMode", "StepMode"], || {
        cs.plain(cs.f().fmi3EnterStepMode)
    });
    refused(
        &cs,
        &["fmi3SetTime", "Model Exchange", "Co-Simulation"],
        || cs.set_time(0.0),
    );
    refused(
        &fmu,
        &["fmi3DoStep", "Co-Simulation", "Model Exchange"],
        || fmu.do_step(0.0, H).0,
    );
}

/// The handles are tagged per standard: an FMI 2.0 instance passed to an fmi3
/// function is refused (fmi3Error, nothing read), and an FMI 3.0 one to fmi2.
#[test]
fn instances_of_the_other_standard_are_refused_without_harm() {
    let f2 = Fmu::new("fmi2");
    initialize(&f2);
    let f3 = Fmu3::cs("fmi3");
    f3.initialize();
    let (g2, g3) = (&lib().fns, fns3());
    let (mut v, mut t) = (0.0, 0.0);
    let (mut a, mut b, mut c) = (false, false, false);
    // SAFETY: both pointers are live instances of this library; the functions check the
    // standard's tag before anything else.
    unsafe {
        assert_eq!(
            (g3.fmi3DoStep)(f2.raw(), 0.0, H, true, &mut a, &mut b, &mut c, &mut t),
            ERROR
        );
        assert_eq!(
            (g3.fmi3GetFloat64)(f2.raw(), [vr("z_s")].as_ptr(), 1, &mut v, 1),
            ERROR
        );
        assert_eq!((g3.fmi3Reset)(f2.raw()), ERROR);
        assert_eq!((g3.fmi3GetFMUState)(f2.raw(), &mut null_mut()), ERROR);
        (g3.fmi3FreeInstance)(f2.raw()); // ignored: not an FMI 3.0 instance
        assert_eq!((g2.fmi2DoStep)(f3.raw(), 0.0, H, 1), ERROR);
        assert_eq!(
            (g2.fmi2GetReal)(f3.raw(), [vr("z_s")].as_ptr(), 1, &mut v),
            ERROR
        );
        assert_eq!((g2.fmi2Terminate)(f3.raw()), ERROR);
        (g2.fmi2FreeInstance)(f3.raw()); // ignored: not an FMI 2.0 instance
    }
    // both go on untouched
    run(&f2, 0.0, 10);
    f3.run_h(0.0, H, 10);
    assert_eq!(f2.real("z_s").to_bits(), f3.real("z_s").to_bits());
    assert!(f2.sink().messages().is_empty() && f3.sink().messages().is_empty());
}
