//! FullCar through its FMI 3.0 C functions, against its FMI 2.0 ones in the
//! same library: every one of the 75 symbols resolves, co-simulation and
//! model exchange give the FMI 2.0 runs to the bit (same Model, same
//! Instance underneath), and FMU states roll back and serialize to the bit.
//! The state machine and refused input are in tests/fmi3/machine.rs, Road's
//! library in tests/fmi3/road.rs, random call sequences in
//! tests/fmi3/fuzz.rs; the test master is tests/common/fmi3.rs.
//!
//! Run: `cargo test --release --test fmi3 -- abi::`.

use crate::common::fmi3::*;
use crate::common::helpers::*;
use crate::common::*;
use fullcar::sim::{N_INDICATORS, N_STATES};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Every Real as bits through fmi2GetReal (FMI 2.0) or fmi3GetFloat64 (FMI 3.0).
fn reals2(fmu: &Fmu) -> Vec<(&'static str, u64)> {
    let vrs = vrs_of("Real", None);
    let (s, v) = fmu.get_real(&vrs);
    ok(fmu, s, "fmi2GetReal(all)");
    vrs.iter().map(|&r| name_of(r)).zip(bits(&v)).collect()
}

fn reals3(fmu: &Fmu3) -> Vec<(&'static str, u64)> {
    let vrs = vrs_of("Real", None);
    let (s, v) = fmu.get_f64(&vrs);
    ok3(fmu, s, "fmi3GetFloat64(all)");
    vrs.iter().map(|&r| name_of(r)).zip(bits(&v)).collect()
}

/// The Integer and Boolean variables, through either standard, as numbers.
fn discrete2(fmu: &Fmu) -> Vec<i64> {
    let (s, i) = fmu.get_integer(&vrs_of("Integer", None));
    ok(fmu, s, "fmi2GetInteger");
    let (s, b) = fmu.get_boolean(&vrs_of("Boolean", None));
    ok(fmu, s, "fmi2GetBoolean");
    i.iter().chain(&b).map(|&x| x as i64).collect()
}

fn discrete3(fmu: &Fmu3) -> Vec<i64> {
    let (s, i) = fmu.get_i32(&vrs_of("Integer", None));
    ok3(fmu, s, "fmi3GetInt32");
    let (s, b) = fmu.get_bool(&vrs_of("Boolean", None));
    ok3(fmu, s, "fmi3GetBoolean");
    i.iter()
        .map(|&x| x as i64)
        .chain(b.iter().map(|&x| x as i64))
        .collect()
}

/// A parameter of FullCar's table by name: Integer rows through SetInt32/SetInteger.
fn is_int(name: &str) -> bool {
    vrs_of("Integer", None).contains(&vr(name))
}

#[test]
fn all_75_fmi3_symbols_resolve_and_the_version_is_3_0() {
    assert_eq!(FUNCTION_NAMES_3.len(), 75);
    let missing: Vec<_> = FUNCTION_NAMES_3
        .iter()
        .filter(|n| resolve(n).is_err())
        .collect();
    assert!(missing.is_empty(), "not exported: {missing:?}");
    // SAFETY: fmi3GetVersion takes no argument and returns a static string.
    assert_eq!(static_str(unsafe { (fns3().fmi3GetVersion)() }), "3.0");
    // the FMI 2.0 functions are still there, next to them
    assert!(FUNCTION_NAMES.iter().all(|n| resolve(n).is_ok()));
}

/// The same co-simulation run through both standards: `params`, then the
/// experiment (tolerance 1e-6, 0..20 s), then `n` steps of `h`.
fn cs_both(params: &[(&str, f64)], h: f64, n: usize) {
    let f2 = Fmu::new("cs2");
    let f3 = Fmu3::cs("cs3");
    for &(name, v) in params {
        if is_int(name) {
            f2.set_int(name, v as i32);
            f3.set_int(name, v as i32);
        } else {
            f2.set(name, v);
            f3.set(name, v);
        }
    }
    initialize(&f2);
    f3.initialize();
    let what = format!("{params:?}, {n} steps of {h} s");
    assert_same(
        &reals2(&f2),
        &reals3(&f3),
        &format!("{what}: after initialization"),
    );
    run_h(&f2, 0.0, h, n);
    let t = f3.run_h(0.0, h, n);
    assert!((t - 20.0).abs() < 1e-9, "{what}: reached {t}");
    let (r2, r3) = (reals2(&f2), reals3(&f3));
    assert_same(&r2, &r3, &what);
    assert_eq!(
        discrete2(&f2),
        discrete3(&f3),
        "{what}: Integers and Booleans"
    );
    // the outputs moved, so the comparison is not of two untouched tables
    let z_max = f3.real("z_s_max");
    assert!(
        z_max > 0.0 && z_max.is_finite(),
        "{what}: z_s_max = {z_max}"
    );
    // first-order output derivatives through fmi3GetOutputDerivatives
    let outs = [vr("z_s"), vr("dz_s"), vr("phi")];
    let (s, d3) = f3.get_output_derivatives(&outs, &[1, 1, 1]);
    ok3(&f3, s, "fmi3GetOutputDerivatives");
    let (s, d2) = f2.get_output_derivatives(&outs, &[1, 1, 1]);
    ok(&f2, s, "fmi2GetRealOutputDerivatives");
    assert_eq!(bits(&d2), bits(&d3), "{what}: output derivatives");
    ok3(&f3, f3.terminate(), "fmi3Terminate");
}

#[test]
fn co_simulation_of_the_default_experiment_in_one_20_s_step_is_fmi2_to_the_bit() {
    cs_both(&[], 20.0, 1);
}

#[test]
fn co_simulation_of_the_default_experiment_in_1_ms_steps_is_fmi2_to_the_bit() {
    cs_both(&[], 1e-3, 20_000);
}

#[test]
fn co_simulation_of_an_asymmetric_road_with_unilateral_tires_is_fmi2_to_the_bit() {
    let params = [
        ("road_alpha", 90.0),
        ("road_beta", 45.0),
        ("sigma", 2.0),
        ("tire_contact", 1.0),
    ];
    cs_both(&params, 1e-3, 20_000);
}

// ------------------------------------------------------------------ model exchange

const H_ME: f64 = 1e-4;

/// What the fixed-step master needs of a model-exchange instance, in either standard.
trait Me {
    fn set_time(&self, t: f64);
    fn set_states(&self, x: &[f64]);
    fn derivatives(&self) -> Vec<f64>;
    fn states(&self) -> Vec<f64>;
    fn indicators(&self) -> Vec<f64>;
    /// completedIntegratorStep's enterEventMode
    fn completed(&self) -> bool;
    fn enter_event_mode(&self);
    fn enter_continuous_time_mode(&self);
    /// one fmi2NewDiscreteStates / fmi3UpdateDiscreteStates: (needs another, values
    /// changed, next event time)
    fn update(&self) -> (bool, bool, Option<f64>);
}

impl Me for Fmu {
    fn set_time(&self, t: f64) {
        ok(self, Fmu::set_time(self, t), "fmi2SetTime");
    }
    fn set_states(&self, x: &[f64]) {
        ok(self, Fmu::set_states(self, x), "fmi2SetContinuousStates");
    }
    fn derivatives(&self) -> Vec<f64> {
        let (s, v) = self.get_derivatives(N_STATES);
        ok(self, s, "fmi2GetDerivatives");
        v
    }
    fn states(&self) -> Vec<f64> {
        let (s, v) = self.get_states(N_STATES);
        ok(self, s, "fmi2GetContinuousStates");
        v
    }
    fn indicators(&self) -> Vec<f64> {
        let (s, v) = self.get_event_indicators(N_INDICATORS);
        ok(self, s, "fmi2GetEventIndicators");
        v
    }
    fn completed(&self) -> bool {
        let (s, event, stop) = self.completed_integrator_step();
        ok(self, s, "fmi2CompletedIntegratorStep");
        assert!(!stop);
        event
    }
    fn enter_event_mode(&self) {
        ok(self, Fmu::enter_event_mode(self), "fmi2EnterEventMode");
    }
    fn enter_continuous_time_mode(&self) {
        let s = Fmu::enter_continuous_time_mode(self);
        ok(self, s, "fmi2EnterContinuousTimeMode");
    }
    fn update(&self) -> (bool, bool, Option<f64>) {
        let (s, i) = self.new_discrete_states();
        ok(self, s, "fmi2NewDiscreteStates");
        assert_eq!(i.terminate_simulation, 0);
        let next = (i.next_event_time_defined != 0).then_some(i.next_event_time);
        let changed = i.values_of_continuous_states_changed != 0;
        (i.new_discrete_states_needed != 0, changed, next)
    }
}

impl Me for Fmu3 {
    fn set_time(&self, t: f64) {
        ok3(self, Fmu3::set_time(self, t), "fmi3SetTime");
    }
    fn set_states(&self, x: &[f64]) {
        ok3(self, Fmu3::set_states(self, x), "fmi3SetContinuousStates");
    }
    fn derivatives(&self) -> Vec<f64> {
        let (s, v) = self.get_derivatives(N_STATES);
        ok3(self, s, "fmi3GetContinuousStateDerivatives");
        v
    }
    fn states(&self) -> Vec<f64> {
        let (s, v) = self.get_states(N_STATES);
        ok3(self, s, "fmi3GetContinuousStates");
        v
    }
    fn indicators(&self) -> Vec<f64> {
        let (s, v) = self.get_event_indicators(N_INDICATORS);
        ok3(self, s, "fmi3GetEventIndicators");
        v
    }
    fn completed(&self) -> bool {
        let (s, event, stop) = self.completed_integrator_step();
        ok3(self, s, "fmi3CompletedIntegratorStep");
        assert!(!stop);
        event
    }
    fn enter_event_mode(&self) {
        ok3(self, Fmu3::enter_event_mode(self), "fmi3EnterEventMode");
    }
    fn enter_continuous_time_mode(&self) {
        let s = Fmu3::enter_continuous_time_mode(self);
        ok3(self, s, "fmi3EnterContinuousTimeMode");
    }
    fn update(&self) -> (bool, bool, Option<f64>) {
        let (s, u) = self.update_discrete_states();
        ok3(self, s, "fmi3UpdateDiscreteStates");
        assert!(!u.terminate_simulation);
        let next = u.next_event_time_defined.then_some(u.next_event_time);
        (u.discrete_states_need_update, u.values_changed, next)
    }
}

/// The event iteration: updates until no more are needed; the next event time.
fn event_iteration(m: &dyn Me) -> Option<f64> {
    for _ in 0..10 {
        let (again, _, next) = m.update();
        if !again {
            return next;
        }
    }
    panic!("the event iteration does not converge");
}

/// RK4 with steps of at most `H_ME` that land on every time event, from the
/// event mode after initialization to `t_end`. The trace: the states and
/// derivatives after every step, the indicators after every event, as bits.
fn run_me(m: &dyn Me, t_end: f64) -> (Vec<u64>, usize) {
    let mut trace = Vec::new();
    let mut next = event_iteration(m);
    m.enter_continuous_time_mode();
    let mut x = m.states();
    let (mut t, mut events) = (0.0, 0);
    let f = |t: f64, x: &[f64]| {
        m.set_time(t);
        m.set_states(x);
        m.derivatives()
    };
    while t < t_end {
        let te = next.unwrap_or(f64::INFINITY);
        let t_next = (t + H_ME).min(te).min(t_end);
        let dt = t_next - t;
        let add = |a: &[f64], k: &[f64], c: f64| -> Vec<f64> {
            a.iter().zip(k).map(|(a, k)| a + c * k).collect()
        };
        let k1 = f(t, &x);
        let k2 = f(t + 0.5 * dt, &add(&x, &k1, 0.5 * dt));
        let k3 = f(t + 0.5 * dt, &add(&x, &k2, 0.5 * dt));
        let k4 = f(t + dt, &add(&x, &k3, dt));
        x = (0..x.len())
            .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
            .collect();
        t = t_next;
        m.set_time(t);
        m.set_states(&x);
        trace.extend(bits(&m.derivatives()));
        let state_event = m.completed();
        if t == te || state_event {
            m.enter_event_mode();
            next = event_iteration(m);
            m.enter_continuous_time_mode();
            x = m.states();
            trace.extend(bits(&m.indicators()));
            events += 1;
        }
        trace.extend(bits(&x));
    }
    (trace, events)
}

#[test]
fn model_exchange_through_fmi3_is_the_fmi2_run_to_the_bit() {
    for params in [
        vec![("stats_t_start", 0.5)],
        vec![
            ("road_alpha", 90.0),
            ("road_beta", 45.0),
            ("sigma", 2.0),
            ("tire_contact", 1.0),
        ],
    ] {
        let f2 = Fmu::new_me("me2");
        let f3 = Fmu3::me("me3");
        for &(name, v) in &params {
            if is_int(name) {
                f2.set_int(name, v as i32);
                f3.set_int(name, v as i32);
            } else {
                f2.set(name, v);
                f3.set(name, v);
            }
        }
        assert_eq!(f3.n_states(), (OK, 28));
        assert_eq!(f3.n_indicators(), (OK, 8));
        initialize(&f2);
        f3.initialize();
        let (trace2, events2) = run_me(&f2, 1.0);
        let (trace3, events3) = run_me(&f3, 1.0);
        assert!(events3 > 10, "{params:?}: {events3} events");
        assert_eq!(events2, events3, "{params:?}: events");
        assert_eq!(trace2.len(), trace3.len());
        let first = trace2.iter().zip(&trace3).position(|(a, b)| a != b);
        assert_eq!(
            first, None,
            "{params:?}: the traces differ first at {first:?}"
        );
        assert_eq!(bits(&f2.states()), bits(&f3.states()), "{params:?}");
        assert_eq!(bits(&f2.indicators()), bits(&f3.indicators()));
        let (s, n2) = f2.get_nominals(N_STATES);
        ok(&f2, s, "fmi2GetNominalsOfContinuousStates");
        let (s, n3) = f3.get_nominals(N_STATES);
        ok3(&f3, s, "fmi3GetNominalsOfContinuousStates");
        assert_eq!(bits(&n2), bits(&n3));
        assert_same(
            &reals2(&f2),
            &reals3(&f3),
            &format!("{params:?}: every Real"),
        );
        assert_eq!(discrete2(&f2), discrete3(&f3));
        ok3(&f3, f3.terminate(), "fmi3Terminate");
    }
}

// ------------------------------------------------------------------ FMU states

/// `n` steps of 1 ms from `t0` and every Real after them.
fn steps3(fmu: &Fmu3, t0: f64, n: usize) -> Vec<(&'static str, u64)> {
    fmu.run_h(t0, H, n);
    reals3(fmu)
}

fn sigma_run(name: &str) -> Fmu3 {
    let fmu = Fmu3::cs(name);
    fmu.set("sigma", 0.5);
    fmu.set("road_alpha", 30.0);
    fmu.initialize();
    fmu
}

#[test]
fn rollback_and_a_serialized_state_rerun_the_run_to_the_bit() {
    let fmu = sigma_run("rollback");
    let t1 = fmu.run_h(0.0, H, 500);
    let mut state = std::ptr::null_mut();
    ok3(&fmu, fmu.get_fmu_state(&mut state), "fmi3GetFMUState");
    let blob = fmu.serialize(state).expect("fmi3SerializeFMUState");
    let first = steps3(&fmu, t1, 500);
    ok3(&fmu, fmu.set_fmu_state(state), "fmi3SetFMUState");
    assert_same(
        &first,
        &steps3(&fmu, t1, 500),
        "rerun after fmi3SetFMUState",
    );
    // the blob into another instance, fresh (state Instantiated): it takes the run over
    let other = Fmu3::cs("other");
    let mut copy = std::ptr::null_mut();
    ok3(
        &other,
        other.deserialize(&blob, &mut copy),
        "fmi3DeserializeFMUState",
    );
    ok3(&other, other.set_fmu_state(copy), "fmi3SetFMUState");
    assert_same(&first, &steps3(&other, t1, 500), "rerun from the blob");
    // and the blob of the copy is the blob
    assert_eq!(other.serialize(copy).expect("serialize the copy"), blob);
    ok3(&other, other.free_fmu_state(&mut copy), "fmi3FreeFMUState");
    assert!(copy.is_null(), "fmi3FreeFMUState sets the slot to NULL");
    ok3(&fmu, fmu.free_fmu_state(&mut state), "fmi3FreeFMUState");
}

#[test]
fn a_model_exchange_state_rolls_back_to_the_bit() {
    let fmu = Fmu3::me("me-state");
    fmu.initialize();
    event_iteration(&fmu);
    Me::enter_continuous_time_mode(&fmu);
    let x = Me::states(&fmu);
    let mut state = std::ptr::null_mut();
    ok3(&fmu, fmu.get_fmu_state(&mut state), "fmi3GetFMUState");
    let before = reals3(&fmu);
    Me::set_time(&fmu, 0.01);
    Me::set_states(&fmu, &x.iter().map(|v| v * 1.01 + 1e-3).collect::<Vec<_>>());
    assert!(!Me::completed(&fmu));
    assert_ne!(before, reals3(&fmu));
    ok3(&fmu, fmu.set_fmu_state(state), "fmi3SetFMUState");
    assert_same(&before, &reals3(&fmu), "after fmi3SetFMUState");
    let blob = fmu.serialize(state).expect("serialize");
    // a co-simulation instance refuses a model-exchange blob (and ends Terminated)
    let cs = Fmu3::cs("cs");
    let mut foreign = std::ptr::null_mut();
    expect_error3(&cs, &["fmi3DeserializeFMUState"], || {
        cs.deserialize(&blob, &mut foreign)
    });
    assert!(foreign.is_null());
    assert_terminated(&cs);
    ok3(&fmu, fmu.free_fmu_state(&mut state), "fmi3FreeFMUState");
}

#[test]
fn a_corrupted_blob_is_refused_the_instance_terminates_and_reset_revives_it() {
    let fmu = sigma_run("corrupt");
    let t1 = fmu.run_h(0.0, H, 100);
    let mut state = std::ptr::null_mut();
    ok3(&fmu, fmu.get_fmu_state(&mut state), "fmi3GetFMUState");
    let blob = fmu.serialize(state).expect("serialize");
    let mut flipped = blob.clone();
    flipped[blob.len() / 2] ^= 0x10;
    let truncated = &blob[..blob.len() - 9];
    for (what, bad) in [("a flipped byte", &flipped[..]), ("truncated", truncated)] {
        let victim = sigma_run("victim");
        victim.run_h(0.0, H, 10);
        let mut slot = std::ptr::null_mut();
        let m = expect_error3(&victim, &["fmi3DeserializeFMUState"], || {
            victim.deserialize(bad, &mut slot)
        });
        assert!(slot.is_null(), "{what}: no state for a refused blob");
        assert!(m.message.len() > "fmi3DeserializeFMUState: ".len(), "{m:?}");
        // FMI 3.0: after fmi3Error only reading, FMU states, reset and free remain
        assert_terminated(&victim);
        let (s, out) = victim.do_step(t1, H);
        assert_eq!(s, ERROR, "{what}: fmi3DoStep after the refusal");
        assert!(
            out.last_successful_time.is_nan(),
            "outputs untouched when refused"
        );
        ok3(&victim, victim.reset(), "fmi3Reset");
        victim.set("sigma", 0.5);
        victim.set("road_alpha", 30.0);
        victim.initialize();
        victim.run_h(0.0, H, 100);
        assert_same(
            &reals3(&fmu),
            &reals3(&victim),
            &format!("{what}: after fmi3Reset"),
        );
        // the good blob still loads into it
        let mut good = std::ptr::null_mut();
        ok3(
            &victim,
            victim.deserialize(&blob, &mut good),
            "fmi3DeserializeFMUState",
        );
        ok3(
            &victim,
            victim.free_fmu_state(&mut good),
            "fmi3FreeFMUState",
        );
    }
    ok3(&fmu, fmu.free_fmu_state(&mut state), "fmi3FreeFMUState");
}

/// Both standards serialize the same Core (tagged with the model's interface and
/// the kind of instance, not with the standard): an FMI 2.0 co-simulation blob
/// loads into an FMI 3.0 co-simulation instance and the other way round, and
/// the run goes on as in the standard it came from. A model-exchange blob into a
/// co-simulation instance is refused in both.
#[test]
fn blobs_cross_the_standards_within_one_kind_of_instance() {
    let f2 = Fmu::new("fmi2");
    f2.set("sigma", 0.5);
    f2.set("road_alpha", 30.0);
    initialize(&f2);
    let t1 = run(&f2, 0.0, 500);
    let mut s2 = std::ptr::null_mut();
    ok(&f2, f2.get_fmu_state(&mut s2), "fmi2GetFMUstate");
    let blob2 = f2.serialize(s2).expect("fmi2SerializeFMUstate");

    let f3 = sigma_run("fmi3");
    f3.run_h(0.0, H, 500);
    let mut s3 = std::ptr::null_mut();
    ok3(&f3, f3.get_fmu_state(&mut s3), "fmi3GetFMUState");
    let blob3 = f3.serialize(s3).expect("fmi3SerializeFMUState");
    assert_eq!(
        blob2, blob3,
        "the same run gives the same blob in both standards"
    );

    let into3 = Fmu3::cs("into3");
    let mut c = std::ptr::null_mut();
    ok3(
        &into3,
        into3.deserialize(&blob2, &mut c),
        "fmi3DeserializeFMUState(FMI 2.0 blob)",
    );
    ok3(&into3, into3.set_fmu_state(c), "fmi3SetFMUState");
    let into2 = Fmu::new("into2");
    let mut c2 = std::ptr::null_mut();
    ok(
        &into2,
        into2.deserialize(&blob3, &mut c2),
        "fmi2DeSerializeFMUstate(FMI 3.0 blob)",
    );
    ok(&into2, into2.set_fmu_state(c2), "fmi2SetFMUstate");
    run(&f2, t1, 300);
    run(&into2, t1, 300);
    let want = reals2(&f2);
    assert_same(&want, &reals2(&into2), "FMI 3.0 blob, run on in FMI 2.0");
    assert_same(
        &want,
        &steps3(&into3, t1, 300),
        "FMI 2.0 blob, run on in FMI 3.0",
    );
    // FMU states themselves are per instance: one of FMI 2.0 is foreign to FMI 3.0
    expect_error3(&into3, &["fmi3SetFMUState"], || into3.set_fmu_state(s2));
    ok(&f2, f2.free_fmu_state(&mut s2), "fmi2FreeFMUstate");

    // a model-exchange blob of FMI 2.0 into an FMI 3.0 co-simulation instance
    let me2 = Fmu::new_me("me2");
    initialize(&me2);
    let mut sm = std::ptr::null_mut();
    ok(&me2, me2.get_fmu_state(&mut sm), "fmi2GetFMUstate");
    let blob_me = me2.serialize(sm).expect("serialize");
    let cs3 = Fmu3::cs("cs3");
    let mut none = std::ptr::null_mut();
    expect_error3(&cs3, &["fmi3DeserializeFMUState"], || {
        cs3.deserialize(&blob_me, &mut none)
    });
    ok(&me2, me2.free_fmu_state(&mut sm), "fmi2FreeFMUstate");
    ok3(&f3, f3.free_fmu_state(&mut s3), "fmi3FreeFMUState");
}
