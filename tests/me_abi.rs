//! FullCar as Model Exchange through its C ABI (issue 14): a master of this
//! test's own drives the ME functions and must get, to the bit, what the
//! same master gets from the Rust run (`sim::ExchangeRun`, checked against
//! the co-simulation run in tests/exchange.rs and against the scipy
//! reference in tests/python/test_exchange.py); the calls a Model Exchange
//! instance refuses, each with its message; FMU states of an ME instance;
//! instances on threads; and random call sequences, which must never crash
//! and never leave an instance unusable. The glue's own call-order table of
//! every ME phase is in crates/fmi_export/tests/me_mock.rs.
//!
//! Run: `cargo test --release --test me_abi`.

mod common;

use common::helpers::*;
use common::me::EventInfo;
use common::*;
use fullcar::sim::{Config, Sim, N_INDICATORS, N_STATES};

const H_ME: f64 = 1e-4;

/// RK4 with steps of at most `H_ME` that land on every time event, as a
/// master with fixed steps does; `f` gives the derivatives at (t, x).
fn rk4(t: f64, x: &[f64], dt: f64, mut f: impl FnMut(f64, &[f64]) -> Vec<f64>) -> Vec<f64> {
    let add = |a: &[f64], k: &[f64], c: f64| -> Vec<f64> {
        a.iter().zip(k).map(|(a, k)| a + c * k).collect()
    };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * dt, &add(x, &k1, 0.5 * dt));
    let k3 = f(t + 0.5 * dt, &add(x, &k2, 0.5 * dt));
    let k4 = f(t + dt, &add(x, &k3, dt));
    (0..x.len())
        .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
        .collect()
}

/// Initialized (in event mode) with `params` set.
fn me_instance(name: &str, params: &[(&str, f64)]) -> Fmu {
    let fmu = Fmu::new_me(name);
    for &(n, v) in params {
        if n == "tire_contact" || n == "road_mode" {
            fmu.set_int(n, v as i32);
        } else {
            fmu.set(n, v);
        }
    }
    initialize(&fmu);
    fmu
}

/// The event iteration: new discrete states until none are needed.
fn event_iteration(fmu: &Fmu) -> EventInfo {
    let (s, info) = fmu.new_discrete_states();
    ok(fmu, s, "fmi2NewDiscreteStates");
    assert_eq!(info.new_discrete_states_needed, 0);
    info
}

/// An ME run to `t_end` through the C functions; returns the states at the
/// end and the number of time events.
fn run_c(fmu: &Fmu, t_end: f64) -> (Vec<f64>, usize) {
    let mut info = event_iteration(fmu);
    ok(
        fmu,
        fmu.enter_continuous_time_mode(),
        "fmi2EnterContinuousTimeMode",
    );
    let (s, mut x) = fmu.get_states(N_STATES);
    ok(fmu, s, "fmi2GetContinuousStates");
    let (mut t, mut events) = (0.0, 0);
    while t < t_end {
        let next = if info.next_event_time_defined != 0 {
            info.next_event_time
        } else {
            f64::INFINITY
        };
        let t_next = (t + H_ME).min(next).min(t_end);
        x = rk4(t, &x, t_next - t, |t, x| {
            ok(fmu, fmu.set_time(t), "fmi2SetTime");
            ok(fmu, fmu.set_states(x), "fmi2SetContinuousStates");
            let (s, dx) = fmu.get_derivatives(N_STATES);
            ok(fmu, s, "fmi2GetDerivatives");
            dx
        });
        t = t_next;
        ok(fmu, fmu.set_time(t), "fmi2SetTime");
        ok(fmu, fmu.set_states(&x), "fmi2SetContinuousStates");
        let (s, event, stop) = fmu.completed_integrator_step();
        ok(fmu, s, "fmi2CompletedIntegratorStep");
        assert!(!event && !stop);
        if t == next {
            ok(fmu, fmu.enter_event_mode(), "fmi2EnterEventMode");
            info = event_iteration(fmu);
            ok(
                fmu,
                fmu.enter_continuous_time_mode(),
                "fmi2EnterContinuousTimeMode",
            );
            if info.values_of_continuous_states_changed != 0 {
                x = fmu.get_states(N_STATES).1;
            }
            events += 1;
        }
    }
    (x, events)
}

/// The same master on the Rust run.
fn run_native(cfg: Config, t_end: f64) -> (Sim, usize) {
    let mut sim = Sim::new(cfg);
    sim.start_exchange(0.0).expect("valid configuration");
    let m = sim.exchange_mut().unwrap();
    let mut next = m.update().next_time;
    let mut x = m.states().to_vec();
    let (mut t, mut events) = (0.0, 0);
    while t < t_end {
        let n = next.unwrap_or(f64::INFINITY);
        let t_next = (t + H_ME).min(n).min(t_end);
        x = rk4(t, &x, t_next - t, |t, x| {
            m.set_time(t);
            m.set_states(x);
            m.derivatives().to_vec()
        });
        t = t_next;
        m.set_time(t);
        m.set_states(&x);
        m.completed_step();
        if t == n {
            m.completed_step();
            let c = m.update();
            m.completed_step();
            next = c.next_time;
            // the glue reports a jump; reading the states always is the same
            x = m.states().to_vec();
            events += 1;
        }
    }
    (sim, events)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_run_through_the_c_functions_is_the_native_run_to_the_bit() {
    for (what, params) in [
        ("default road", vec![("stats_t_start", 0.5)]),
        (
            "asymmetric road, unilateral tire",
            vec![
                ("stats_t_start", 0.5),
                ("road_alpha", 90.0),
                ("road_beta", 45.0),
                ("tire_contact", 1.0),
            ],
        ),
    ] {
        let fmu = me_instance("me", &params);
        let (x, events) = run_c(&fmu, 1.0);
        let mut cfg = Config {
            stats_t_start: 0.5,
            ..Config::default()
        };
        for &(n, v) in &params {
            fullcar::fmi::set_parameter(&mut cfg, n, v).unwrap();
        }
        let (sim, native_events) = run_native(cfg, 1.0);
        assert_eq!(events, native_events, "{what}");
        assert!(events > 10, "{what}: {events} time events");
        let m = sim.exchange().unwrap();
        assert_eq!(bits(&x), bits(m.states()), "{what}: states");
        // the outputs read the same run: statistics included
        let names = [
            "z_s",
            "a_z_s",
            "z_s_max",
            "a_z_s_rms",
            "a_z_s_wrms",
            "tire_load_min_fl",
        ];
        let (s, got) = fmu.get_real(&names.map(vr));
        ok(&fmu, s, "fmi2GetReal");
        let st = sim.stats();
        let want = [
            m.states()[0],
            m.derivatives()[7],
            st.max[0],
            st.a_z_s_rms,
            st.a_z_s_wrms,
            st.tire_load_min[0],
        ];
        assert_eq!(bits(&got), bits(&want), "{what}: outputs {names:?}");
        let (s, z) = fmu.get_event_indicators(N_INDICATORS);
        ok(&fmu, s, "fmi2GetEventIndicators");
        assert_eq!(bits(&z), bits(&m.event_indicators()), "{what}: indicators");
        // the indicator rows (FMI 3.0's <EventIndicator> variables) read the same values
        let rows: Vec<u32> = fullcar::fmi::VARS
            .iter()
            .enumerate()
            .filter(|(_, v)| v.event_indicator)
            .map(|(i, _)| i as u32)
            .collect();
        let (s, zr) = fmu.get_real(&rows);
        ok(&fmu, s, "fmi2GetReal");
        assert_eq!(bits(&zr), bits(&z), "{what}: indicator rows");
    }
}

#[test]
fn the_calls_a_model_exchange_instance_refuses_name_themselves() {
    let fmu = Fmu::new_me("refusals");
    expect_error(&fmu, &["fmi2GetDerivatives"], || {
        fmu.get_derivatives(N_STATES).0
    });
    initialize(&fmu);
    // co-simulation only
    expect_error(&fmu, &["fmi2DoStep", "Model Exchange"], || {
        fmu.do_step(0.0, 1e-3)
    });
    // the sizes are the declared ones
    expect_error(&fmu, &["fmi2GetContinuousStates", "27"], || {
        fmu.get_states(N_STATES - 1).0
    });
    expect_error(&fmu, &["fmi2GetEventIndicators", "9"], || {
        fmu.get_event_indicators(N_INDICATORS + 1).0
    });
    event_iteration(&fmu);
    ok(
        &fmu,
        fmu.enter_continuous_time_mode(),
        "fmi2EnterContinuousTimeMode",
    );
    let mut x = fmu.get_states(N_STATES).1;
    x[3] = f64::NAN;
    expect_error(&fmu, &["fmi2SetContinuousStates"], || fmu.set_states(&x));
    expect_error(&fmu, &["fmi2SetTime"], || fmu.set_time(f64::INFINITY));
    // parameters are fixed once initialized
    expect_error(&fmu, &["sigma"], || fmu.set_real(&[vr("sigma")], &[2.0]));
    // and after all that the instance runs on
    x[3] = 0.0;
    ok(&fmu, fmu.set_states(&x), "fmi2SetContinuousStates");
    let (s, dx) = fmu.get_derivatives(N_STATES);
    ok(&fmu, s, "fmi2GetDerivatives");
    assert!(dx.iter().all(|v| v.is_finite()));
    let (s, nominals) = fmu.get_nominals(N_STATES);
    ok(&fmu, s, "fmi2GetNominalsOfContinuousStates");
    assert!(nominals.iter().all(|&v| v > 0.0));
}

#[test]
fn an_fmu_state_of_a_model_exchange_run_restores_it_to_the_bit() {
    let fmu = me_instance("state", &[("stats_t_start", 0.2)]);
    run_c(&fmu, 0.3);
    let mut state = std::ptr::null_mut();
    ok(&fmu, fmu.get_fmu_state(&mut state), "fmi2GetFMUstate");
    let blob = fmu.serialize(state).expect("serialize");
    let before = all_values(&fmu);
    // move on, then back
    let x: Vec<f64> = fmu
        .get_states(N_STATES)
        .1
        .iter()
        .map(|v| v * 1.01)
        .collect();
    ok(&fmu, fmu.set_time(0.31), "fmi2SetTime");
    ok(&fmu, fmu.set_states(&x), "fmi2SetContinuousStates");
    ok(
        &fmu,
        fmu.completed_integrator_step().0,
        "fmi2CompletedIntegratorStep",
    );
    ok(&fmu, fmu.set_fmu_state(state), "fmi2SetFMUstate");
    assert_same(&before, &all_values(&fmu), "after fmi2SetFMUstate");
    let mut copy = std::ptr::null_mut();
    ok(
        &fmu,
        fmu.deserialize(&blob, &mut copy),
        "fmi2DeSerializeFMUstate",
    );
    ok(&fmu, fmu.set_fmu_state(copy), "fmi2SetFMUstate");
    assert_same(&before, &all_values(&fmu), "after a serialized state");
    // a co-simulation instance refuses the blob of a model-exchange one
    let cs = Fmu::new("cs");
    let mut foreign = std::ptr::null_mut();
    expect_error(&cs, &["fmi2DeSerializeFMUstate"], || {
        cs.deserialize(&blob, &mut foreign)
    });
    for s in [&mut state, &mut copy] {
        ok(&fmu, fmu.free_fmu_state(s), "fmi2FreeFMUstate");
    }
}

#[test]
fn instances_on_threads_run_as_they_do_alone() {
    let alone = run_c(&me_instance("alone", &[]), 0.3).0;
    let handles: Vec<_> = (0..4)
        .map(|k| std::thread::spawn(move || run_c(&me_instance(&format!("t{k}"), &[]), 0.3).0))
        .collect();
    for h in handles {
        assert_eq!(bits(&h.join().unwrap()), bits(&alone));
    }
}

/// Random ME and CS calls in random order with random sizes and values:
/// every status is one the standard allows, nothing crashes, and the
/// instance can always be freed (the random generator is a fixed LCG, so
/// a failure repeats).
#[test]
fn random_call_sequences_on_a_model_exchange_instance() {
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move |n: u64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 33) % n
    };
    let mut statuses = [0usize; 5];
    for _ in 0..200 {
        let fmu = Fmu::new_me("fuzz");
        for _ in 0..40 {
            let n = [0, N_STATES - 1, N_STATES, N_STATES + 1][next(4) as usize];
            let value = [0.0, 1e-3, -2.0, f64::NAN, 1e300][next(5) as usize];
            let s = match next(14) {
                0 => fmu.setup_experiment(Some(1e-6), 0.0, None),
                1 => fmu.enter_init(),
                2 => fmu.exit_init(),
                3 => fmu.enter_event_mode(),
                4 => fmu.new_discrete_states().0,
                5 => fmu.enter_continuous_time_mode(),
                6 => fmu.completed_integrator_step().0,
                7 => fmu.set_time(value),
                8 => fmu.set_states(&vec![value; n]),
                9 => fmu.get_derivatives(n).0,
                10 => fmu.get_event_indicators(n.min(N_INDICATORS + 1)).0,
                11 => fmu.get_states(n).0,
                12 => fmu.do_step(0.0, 1e-3),
                _ => fmu.terminate(),
            };
            assert!((OK..=ERROR).contains(&s), "status {s}");
            statuses[s as usize] += 1;
            if s == OK && next(10) == 0 {
                let _ = fmu.reset();
            }
        }
    }
    println!("random ME calls: statuses OK/Warning/Discard/Error {statuses:?}");
    assert!(statuses[OK as usize] > 100 && statuses[ERROR as usize] > 100);
}
