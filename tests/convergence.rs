//! Convergence study (issue 3): the error of a 20 s run falls in proportion
//! to the tolerance for the adaptive solver, and as h^4 for RK4, measured
//! against a run at tolerance 1e-12 of the same model. (The independent check
//! of the model itself is the scipy reference in tests/python.)

use fullcar::sim::{Config, Method, RoadMode, Sim};

/// Positions z_s, phi, theta, z_u_* every 10 ms over `t_end`.
fn positions(cfg: Config, t_end: f64) -> Vec<f64> {
    let mut sim = Sim::new(cfg);
    sim.start(0.0).expect("valid configuration");
    let n = (t_end / 0.01).round() as usize;
    let mut out = Vec::with_capacity(7 * (n + 1));
    for k in 0..=n {
        if k > 0 {
            sim.advance(0.01 * k as f64).expect("run completes");
        }
        out.extend_from_slice(&sim.x()[..7]);
    }
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = x.iter().zip(y).map(|(a, b)| (a.ln(), b.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn adaptive_error_is_proportional_to_tolerance() {
    for (alpha, beta, sigma) in [(0.0, 180.0, 1.0), (90.0, 45.0, 2.0)] {
        let cfg = |tol: f64| Config {
            tolerance: tol,
            wave: fullcar::road::SquareWave {
                alpha_deg: alpha,
                beta_deg: beta,
                ..Default::default()
            },
            car: fullcar::model::CarParams {
                sigma,
                ..Default::default()
            },
            ..Config::default()
        };
        let reference = positions(cfg(1e-12), 20.0);
        let tols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
        let errs: Vec<f64> = tols
            .iter()
            .map(|&t| max_diff(&positions(cfg(t), 20.0), &reference))
            .collect();
        for (t, e) in tols.iter().zip(&errs) {
            eprintln!(
                "alpha {alpha} beta {beta} sigma {sigma}: tol {t:e} error {e:.3e} ({:.2} tol)",
                e / t
            );
            assert!(*e <= 10.0 * t, "tol {t:e}: error {e:e} exceeds 10 tol");
        }
        let p = slope(&tols, &errs);
        assert!(
            (0.75..=1.25).contains(&p),
            "error ~ tol^{p:.2}, expected ~ tol^1"
        );
    }
}

#[test]
fn rk4_converges_at_fourth_order() {
    // a smooth case: external constant road offset (no edges) and no
    // square-root or |u'| damper terms, from an initial displacement
    let cfg = |h: f64| {
        let mut c = Config {
            solver: Method::Rk4,
            rk4_step: h,
            road_mode: RoadMode::External,
            ..Config::default()
        };
        c.car.c_nl_front = 0.0;
        c.car.c_nl_rear = 0.0;
        c.car.c_asym_front = 0.0;
        c.car.c_asym_rear = 0.0;
        c.x0[0] = 0.05;
        c.x0[1] = 0.02;
        c.x0[3] = -0.03;
        c
    };
    let mut reference = cfg(1.0);
    reference.solver = Method::Dopri5;
    reference.tolerance = 1e-13;
    let reference = positions(reference, 2.0);
    let steps = [2e-3, 1e-3, 5e-4, 2.5e-4];
    let errs: Vec<f64> = steps
        .iter()
        .map(|&h| max_diff(&positions(cfg(h), 2.0), &reference))
        .collect();
    for (h, e) in steps.iter().zip(&errs) {
        eprintln!("rk4 h {h:e}: error {e:.3e}");
    }
    let p = slope(&steps, &errs);
    assert!(
        (3.7..=4.3).contains(&p),
        "RK4 error ~ h^{p:.2}, expected h^4"
    );
}

/// Issue 3 item 1 and 4: a master's grid of communication points costs the
/// solver nothing. With the square-wave road, 20 000 doSteps of 1 ms and one
/// doStep of 20 s are the same solver run (the same steps, rejections and
/// right-hand-side evaluations), so the final state and the statistics are
/// the same to the last bit, at both tolerances of the speed targets.
#[test]
fn communication_grid_changes_neither_work_nor_result() {
    for tol in [1e-6, 1e-8] {
        let cfg = Config {
            tolerance: tol,
            ..Config::default()
        };
        let mut one = Sim::new(cfg.clone());
        one.start(0.0).expect("valid configuration");
        one.advance(20.0).expect("run completes");
        let mut grid = Sim::new(cfg);
        grid.start(0.0).expect("valid configuration");
        for k in 1..=20_000 {
            grid.advance(k as f64 * 1e-3).expect("run completes");
        }
        assert_eq!(grid.counters(), one.counters(), "tol {tol}");
        assert_eq!(grid.x(), one.x(), "tol {tol}");
        assert_eq!(grid.stats(), one.stats(), "tol {tol}");
    }
}
