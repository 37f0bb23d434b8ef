//! The ride metrics and wheel statistics (docs/MODEL.md §11-12) against
//! checks that do not use their own code: exact across step patterns (one
//! call of 20 s against 20 000 of 1 ms), the maxima and minima against a
//! fine sampling of the run's own outputs, the W_k RMS of the run against
//! the filter driven by the run's sampled acceleration in an integration of
//! its own, and nothing computed when `ride_metrics` is false.

use fullcar::model::{PHI, THETA, VEL, Z_S, Z_U};
use fullcar::ride::{Wk, N_WK};
use fullcar::sim::{Config, Sim, Stats};

fn run(cfg: &Config, t_end: f64, step: f64) -> Sim {
    let mut sim = Sim::new(cfg.clone());
    sim.start(0.0).expect("valid configuration");
    let n = (t_end / step).round() as usize;
    for k in 1..=n {
        sim.advance(k as f64 * step).expect("run");
    }
    sim
}

fn all_stats(s: &Stats) -> Vec<(String, f64)> {
    let mut v = vec![
        ("a_z_s_rms".into(), s.a_z_s_rms),
        ("a_z_s_wrms".into(), s.a_z_s_wrms),
    ];
    for j in 0..4 {
        v.push((format!("tire_load_min_{j}"), s.tire_load_min[j]));
        v.push((format!("airborne_time_{j}"), s.airborne_time[j]));
        v.push((format!("f_tire_dyn_rms_{j}"), s.f_tire_dyn_rms[j]));
        v.push((format!("defl_max_{j}"), s.defl_max[j]));
    }
    v
}

/// One 20 s call and 20 000 calls of 1 ms give the same statistics to the
/// tolerance: they come from the solver's steps and dense output, not
/// from the communication points.
#[test]
fn ride_statistics_do_not_depend_on_the_step_pattern() {
    for alpha in [0.0, 90.0] {
        let mut cfg = Config {
            tolerance: 1e-8,
            ..Config::default()
        };
        cfg.wave.alpha_deg = alpha;
        let (one, fine) = (run(&cfg, 20.0, 20.0).stats(), run(&cfg, 20.0, 1e-3).stats());
        for ((name, a), (_, b)) in all_stats(&one).into_iter().zip(all_stats(&fine)) {
            let rel = (a - b).abs() / a.abs().max(1e-9);
            assert!(rel < 1e-7, "alpha {alpha}: {name} {a} vs {b}: {rel:e}");
        }
        assert!(one.a_z_s_wrms > 0.5 && one.defl_max[0] > 0.01, "{one:?}");
    }
}

/// The extrema come from the dense output: no sample of the run's states
/// beats them, and the finest samples come within the sampling's reach.
#[test]
fn extrema_bound_every_sample() {
    let cfg = Config {
        tolerance: 1e-9,
        stats_t_start: 2.0,
        ..Config::default()
    };
    let l0 = cfg.car.static_loads();
    let mut sim = Sim::new(cfg.clone());
    sim.start(0.0).unwrap();
    let (mut load_min, mut defl_max) = ([f64::INFINITY; 4], [0.0f64; 4]);
    let h = 2e-5;
    for k in 1..=(5.0 / h) as usize {
        let t = k as f64 * h;
        sim.advance(t).unwrap();
        if t >= 2.0 {
            let (f, _) = sim.forces();
            for j in 0..4 {
                load_min[j] = load_min[j].min(l0[j] - f.f_tire[j]);
                defl_max[j] = defl_max[j].max(f.u[j].abs());
            }
        }
    }
    let s = sim.stats();
    for j in 0..4 {
        // the sampled extremum is at most h/2 from the true one, where the
        // value is flat: within a curvature times (h/2)^2
        let (lm, dm) = (s.tire_load_min[j], s.defl_max[j]);
        assert!(
            lm <= load_min[j] + 1e-6,
            "corner {j}: {lm} > sampled {}",
            load_min[j]
        );
        // the load's extremum follows a road edge (the tire stretches at
        // once): the samples see it up to h later, at |dz_u| < 3 m/s
        let reach = 190000.0 * 3.0 * h;
        assert!(
            lm > load_min[j] - reach,
            "corner {j}: {lm} far below {}",
            load_min[j]
        );
        assert!(
            dm >= defl_max[j] - 1e-12,
            "corner {j}: {dm} < sampled {}",
            defl_max[j]
        );
        assert!(
            dm < defl_max[j] + 1e-5,
            "corner {j}: {dm} far above {}",
            defl_max[j]
        );
        assert_eq!(s.airborne_time[j], 0.0, "linear tire: never airborne");
    }
}

/// The W_k RMS of the run equals the RMS of the filter's output when the
/// filter is driven by the run's own body acceleration, sampled every
/// 20 us and integrated apart (RK4 on that grid, trapezoidal RMS).
#[test]
fn weighted_rms_matches_the_filter_driven_by_the_sampled_acceleration() {
    let cfg = Config {
        tolerance: 1e-9,
        stats_t_start: 3.0,
        ..Config::default()
    };
    let t_end = 5.0;
    let h = 2e-5;
    let mut sim = Sim::new(cfg.clone());
    sim.start(0.0).unwrap();
    // the body acceleration at every point, then RK4 with it held linear
    let n = (t_end / h) as usize;
    let mut acc = Vec::with_capacity(n + 1);
    acc.push(sim.forces().1[Z_S + VEL]);
    for k in 1..=n {
        sim.advance(k as f64 * h).unwrap();
        acc.push(sim.forces().1[Z_S + VEL]);
    }
    let wk = Wk::new();
    let mut x = [0.0; N_WK];
    let f = |x: &[f64; N_WK], u: f64| {
        let mut dx = [0.0; N_WK];
        let y = wk.eval(x, u, &mut dx);
        (dx, y)
    };
    let mut sum = 0.0;
    for k in 0..n {
        let (u0, u1) = (acc[k], acc[k + 1]);
        let um = 0.5 * (u0 + u1);
        let add = |a: &[f64; N_WK], d: &[f64; N_WK], c: f64| -> [f64; N_WK] {
            std::array::from_fn(|i| a[i] + c * d[i])
        };
        let (k1, y0) = f(&x, u0);
        let (k2, _) = f(&add(&x, &k1, h / 2.0), um);
        let (k3, _) = f(&add(&x, &k2, h / 2.0), um);
        let (k4, _) = f(&add(&x, &k3, h), u1);
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        let (_, y1) = f(&x, u1);
        let t = (k + 1) as f64 * h;
        if t > 3.0 + 1e-12 {
            // trapezoid of y^2
            sum += 0.5 * h * (y0 * y0 + y1 * y1);
        }
    }
    let want = (sum / 2.0).sqrt();
    let got = sim.stats().a_z_s_wrms;
    // the sampled acceleration has kinks between samples (damper
    // reversals): the independent integration is good to about 1e-5
    assert!(
        (got - want).abs() / want < 1e-4,
        "a_z_s_wrms {got} vs filter of the samples {want}"
    );
}

/// ride_metrics = false: the three ride statistics read 0, the car moves
/// as with them to the tolerance, and the wheel statistics of both modes
/// are still there.
#[test]
fn without_ride_metrics_they_read_zero() {
    let on = Config {
        tolerance: 1e-8,
        ..Config::default()
    };
    let off = Config {
        ride_metrics: false,
        ..on.clone()
    };
    let (a, b) = (run(&on, 12.0, 12.0), run(&off, 12.0, 12.0));
    let (sa, sb) = (a.stats(), b.stats());
    assert_eq!(sb.a_z_s_wrms, 0.0);
    assert_eq!(sb.f_tire_dyn_rms, [0.0; 4]);
    assert_eq!(sb.defl_max, [0.0; 4]);
    for j in 0..4 {
        let d = (sa.tire_load_min[j] - sb.tire_load_min[j]).abs();
        assert!(d < 1e-3, "tire_load_min {j}: {d}");
    }
    let (xa, xb) = (a.x(), b.x());
    for i in [Z_S, PHI, THETA, Z_U, Z_U + 3] {
        assert!(
            (xa[i] - xb[i]).abs() < 1e-6,
            "state {i}: {} vs {}",
            xa[i],
            xb[i]
        );
    }
}

/// Just before a road edge, the statistics of a run on a 1 ms grid (whose
/// solver has reached the edge already, looking ahead) are those of a run
/// stopped there: the edge's values count only from the edge on.
#[test]
fn statistics_before_an_edge_do_not_see_it() {
    let cfg = Config {
        tolerance: 1e-8,
        ..Config::default()
    };
    let mut fine = Sim::new(cfg.clone());
    fine.start(0.0).unwrap();
    // edges of the default road at k / (2 f): 10.03102 s and 10.08273 s
    let points = [10.031, 10.032, 10.082, 10.083];
    for k in 1..=10_083 {
        let t = k as f64 * 1e-3;
        fine.advance(t).unwrap();
        if points.iter().any(|&p| (p - t).abs() < 1e-9) {
            let mut one = Sim::new(cfg.clone());
            one.start(0.0).unwrap();
            one.advance(t).unwrap();
            let (a, b) = (fine.stats(), one.stats());
            for ((name, x), (_, y)) in all_stats(&a).into_iter().zip(all_stats(&b)) {
                assert!(
                    (x - y).abs() <= 1e-6 * x.abs().max(1.0),
                    "t = {t}: {name} {x} on the grid, {y} in one call"
                );
            }
        }
    }
}
