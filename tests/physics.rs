//! Physics tests: every equation of docs/MODEL.md §1-6 against checks that do not
//! use the crate's own formulas (an independent transcription of the model's contract in
//! `physics/spec.rs`, hand-computed values, a linearised system matrix with
//! its matrix exponential and modes, an energy balance, symmetry, closed-form
//! road edges, and the convergence order of RK4).

#[path = "physics/spec.rs"]
mod spec;

use fullcar::model::{Car, CarParams, FL, FR, NX, PHI, RL, RR, THETA, VEL, Z_S, Z_U};
use fullcar::road::{Ramp, SquareWave};
use fullcar::sim::{Config, Inputs, Method, RoadMode, Sim};
use spec::{Lcg, Vec14};
use std::f64::consts::PI;

// ---------------------------------------------------------------- helpers

fn started(cfg: Config) -> Sim {
    let mut sim = Sim::new(cfg);
    sim.start(0.0).expect("valid configuration");
    sim
}

fn state(sim: &Sim) -> [f64; NX] {
    sim.x()
}

/// States at the given communication points (after `inputs` are set at t = 0).
fn trajectory(cfg: Config, inputs: Option<Inputs>, times: &[f64]) -> Vec<[f64; NX]> {
    let mut sim = started(cfg);
    if let Some(i) = inputs {
        sim.set_inputs(i);
    }
    times
        .iter()
        .map(|&t| {
            sim.advance(t).expect("advance");
            state(&sim)
        })
        .collect()
}

fn grid(t_end: f64, n: usize) -> Vec<f64> {
    (1..=n).map(|k| t_end * k as f64 / n as f64).collect()
}

/// External road (road_mode 0) with zero inputs unless set.
fn external(car: CarParams) -> Config {
    Config {
        car,
        road_mode: RoadMode::External,
        ..Config::default()
    }
}

fn square(car: CarParams, h: f64, alpha_deg: f64, beta_deg: f64) -> Config {
    Config {
        car,
        road_mode: RoadMode::SquareWave,
        wave: SquareWave {
            h,
            f: 9.67,
            alpha_deg,
            beta_deg,
        },
        ..Config::default()
    }
}

/// Parameters whose only nonlinearity is the exact trigonometry.
fn linear_car(c_lin: f64, sigma: f64) -> CarParams {
    CarParams {
        k_nl_front: 0.0,
        k_nl_rear: 0.0,
        c_nl_front: 0.0,
        c_nl_rear: 0.0,
        c_asym_front: 0.0,
        c_asym_rear: 0.0,
        c_lin_front: c_lin,
        c_lin_rear: c_lin,
        sigma,
        ..CarParams::default()
    }
}

fn road_inputs(road: [f64; 4]) -> Inputs {
    Inputs {
        road: road.map(Ramp::constant),
        ..Inputs::default()
    }
}

fn to_vec(x: &[f64; NX]) -> Vec14 {
    Vec14::from_column_slice(x)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn random_state(rng: &mut Lcg, pos: f64, ang: f64, vel: f64, ang_vel: f64) -> [f64; NX] {
    let mut x = [0.0; NX];
    for (i, v) in x.iter_mut().enumerate() {
        let angle = i % VEL == PHI || i % VEL == THETA;
        *v = match (i >= VEL, angle) {
            (false, false) => rng.sym(pos),
            (false, true) => rng.sym(ang),
            (true, false) => rng.sym(vel),
            (true, true) => rng.sym(ang_vel),
        };
    }
    x
}

/// Square-wave value of MODEL.md §4 away from an edge: h sgn(sin(2 pi f t + psi)).
fn sq_road(w: &SquareWave, t: f64) -> [f64; 4] {
    let (a, b) = (w.alpha_deg.to_radians(), w.beta_deg.to_radians());
    [0.0, a, b, a + b].map(|psi| w.h * spec::sgn((2.0 * PI * w.f * t + psi).sin()))
}

/// Edge times of MODEL.md §4 in (0, t_end], closed form t = (n - psi/pi) / (2 f), sorted.
fn edge_times(w: &SquareWave, t_end: f64) -> Vec<(f64, usize)> {
    let psi_over_pi = [0.0, w.alpha_deg, w.beta_deg, w.alpha_deg + w.beta_deg].map(|d| d / 180.0);
    let mut edges = vec![];
    for (j, d) in psi_over_pi.iter().enumerate() {
        let mut n = (*d).floor() as i64 - 1;
        loop {
            let t = (n as f64 - d) / (2.0 * w.f);
            if t > t_end {
                break;
            }
            if t > 0.0 {
                edges.push((t, j));
            }
            n += 1;
        }
    }
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    edges
}

// ------------------------------------------------ 0. layout of the state

#[test]
fn state_layout_is_the_spec_table_order() {
    assert_eq!(
        (Z_S, PHI, THETA, Z_U, VEL, NX),
        (spec::ZS, spec::PH, spec::TH, spec::ZU, spec::V, 14)
    );
    assert_eq!((FL, FR, RL, RR), (0, 1, 2, 3));
}

// ------------------------------------------------ 1. at rest stays at rest

#[test]
fn rest_stays_at_rest_external_road() {
    let times = grid(5.0, 500);
    for solver in [Method::Dopri5, Method::Rk4] {
        let cfg = Config {
            solver,
            ..external(CarParams::default())
        };
        for (t, x) in times.iter().zip(trajectory(cfg, None, &times)) {
            assert!(
                x.iter().all(|&v| v == 0.0),
                "solver {solver:?}: moved at t = {t}: {x:?}"
            );
        }
    }
}

#[test]
fn rest_stays_at_rest_flat_square_wave() {
    let times = grid(5.0, 500);
    for (alpha, beta) in [(0.0, 180.0), (37.0, 123.0)] {
        let cfg = square(CarParams::default(), 0.0, alpha, beta);
        let mut sim = started(cfg);
        for &t in &times {
            sim.advance(t).unwrap();
            assert!(
                sim.x().iter().all(|&v| v == 0.0),
                "moved at t = {t}: {:?}",
                sim.x()
            );
            assert_eq!(sim.road_now(), [0.0; 4]);
        }
        assert!(sim.stats().max.iter().all(|&m| m == 0.0));
        assert_eq!(sim.stats().a_z_s_rms, 0.0);
    }
}

// ------------------------------------------------ 2. left-right symmetry

#[test]
fn alpha_zero_keeps_left_and_right_equal() {
    let times = grid(5.0, 250);
    for beta in [0.0, 60.0, 100.0, 180.0, 300.0] {
        let mut by_sigma = vec![];
        for sigma in [0.0, 0.3, 1.0, 2.0] {
            let car = CarParams {
                sigma,
                ..CarParams::default()
            };
            let traj = trajectory(square(car, 0.08, 0.0, beta), None, &times);
            let mut moved = 0.0f64;
            for (t, x) in times.iter().zip(&traj) {
                let ctx = format!("beta {beta} sigma {sigma} t {t}");
                assert_eq!(x[PHI], 0.0, "{ctx}: phi");
                assert_eq!(x[PHI + VEL], 0.0, "{ctx}: phi dot");
                assert_eq!(x[Z_U + FL], x[Z_U + FR], "{ctx}: front wheels");
                assert_eq!(x[Z_U + RL], x[Z_U + RR], "{ctx}: rear wheels");
                assert_eq!(
                    x[Z_U + FL + VEL],
                    x[Z_U + FR + VEL],
                    "{ctx}: front wheel velocities"
                );
                assert_eq!(
                    x[Z_U + RL + VEL],
                    x[Z_U + RR + VEL],
                    "{ctx}: rear wheel velocities"
                );
                moved = moved.max(x[Z_U + FL].abs());
            }
            assert!(
                moved > 1e-3,
                "beta {beta} sigma {sigma}: the wheels did not move"
            );
            by_sigma.push((sigma, traj));
        }
        // the bar does nothing at alpha = 0: bit-identical trajectories
        let (_, reference) = &by_sigma[0];
        for (sigma, traj) in &by_sigma[1..] {
            for (k, (a, b)) in reference.iter().zip(traj).enumerate() {
                for i in 0..NX {
                    assert_eq!(
                        a[i].to_bits(),
                        b[i].to_bits(),
                        "beta {beta}: sigma 0 vs {sigma} differ at t = {}, state {i}: {} vs {}",
                        times[k],
                        a[i],
                        b[i]
                    );
                }
            }
        }
    }
}

// ------------------------------------------------ 3. sigma = 0 is no bar

#[test]
fn sigma_zero_equals_no_bar_bit_for_bit() {
    let times = grid(5.0, 250);
    let run = |sigma: f64, k_bar_ref: f64| {
        let car = CarParams {
            sigma,
            k_bar_ref,
            ..CarParams::default()
        };
        trajectory(square(car, 0.08, 90.0, 180.0), None, &times)
    };
    let sigma0 = run(0.0, 245000.0);
    let no_bar = run(1.0, 0.0);
    let with_bar = run(1.0, 245000.0);
    for (k, (a, b)) in sigma0.iter().zip(&no_bar).enumerate() {
        for i in 0..NX {
            assert_eq!(
                a[i].to_bits(),
                b[i].to_bits(),
                "t = {}, state {i}",
                times[k]
            );
        }
    }
    // the comparison has teeth: at alpha = 90 deg the bar changes the roll
    let d = sigma0
        .iter()
        .zip(&with_bar)
        .map(|(a, b)| (a[PHI] - b[PHI]).abs())
        .fold(0.0, f64::max);
    assert!(
        d > 1e-3,
        "the bar should change phi at alpha = 90 deg (max diff {d})"
    );
}

// ------------------------------------------------ 4. linearised free vibration

#[test]
fn linear_model_is_consistent() {
    // K from the equations of motion is symmetric (virtual work), the
    // eigenvalues of A are +-i omega of the undamped modes, and the own
    // matrix exponential agrees with nalgebra's Pade one.
    let lin = spec::linearise(&linear_car(1e-6, 1.0));
    let asym = (lin.k - lin.k.transpose()).abs().max();
    assert!(asym < 1e-9 * lin.k.abs().max(), "K not symmetric: {asym}");
    let modes = lin.undamped_modes();
    let lin0 = spec::linearise(&CarParams {
        c_lin_front: 0.0,
        c_lin_rear: 0.0,
        ..linear_car(1e-6, 1.0)
    });
    let eig = lin0.a().complex_eigenvalues();
    let mut im: Vec<f64> = eig.iter().filter(|z| z.im > 0.0).map(|z| z.im).collect();
    im.sort_by(f64::total_cmp);
    assert_eq!(im.len(), 7);
    for ((omega, _), w) in modes.iter().zip(&im) {
        assert!((omega - w).abs() < 1e-8 * omega, "omega {omega} vs eig {w}");
    }
    for z in eig.iter() {
        assert!(z.re.abs() < 1e-6, "undamped eigenvalue with real part: {z}");
    }
    // realistic damping: all modes decay
    let a = spec::linearise(&linear_car(700.0, 1.0)).a();
    for z in a.complex_eigenvalues().iter() {
        assert!(z.re < 0.0, "unstable eigenvalue {z}");
    }
    let e1 = spec::expm(&(a * 0.37));
    let e2 = (a * 0.37).exp();
    assert!((e1 - e2).abs().max() < 1e-10 * e2.abs().max());
    // frequencies in the expected ranges: body ~1-2 Hz, wheel hop ~11-12 Hz
    let hz: Vec<f64> = modes.iter().map(|m| m.0 / (2.0 * PI)).collect();
    // (heave ~1.2 Hz, pitch ~1.6 Hz, roll ~4.3 Hz with the bar)
    assert!(hz[..3].iter().all(|f| (0.5..6.0).contains(f)), "{hz:?}");
    assert!(hz[3..].iter().all(|f| (10.0..14.0).contains(f)), "{hz:?}");
}

#[test]
fn undamped_modes_oscillate_at_the_predicted_frequency() {
    // tiny c_lin: each mode started from rest keeps its shape and its
    // period; the period is measured from zero crossings.
    let amp = 1e-6;
    for sigma in [0.0, 1.0] {
        let car = linear_car(1e-6, sigma);
        let lin = spec::linearise(&car);
        for (k, (omega, shape)) in lin.undamped_modes().iter().enumerate() {
            let period = 2.0 * PI / omega;
            let mut x0 = [0.0; NX];
            let scale = amp / shape.abs().max();
            for i in 0..7 {
                x0[i] = shape[i] * scale;
            }
            // the coordinate with the most modal energy
            let probe = (0..7)
                .max_by(|&a, &b| {
                    let e = |i: usize| shape[i].abs() * lin.mass[i].sqrt();
                    e(a).total_cmp(&e(b))
                })
                .unwrap();
            let cfg = Config {
                x0,
                tolerance: 1e-10,
                ..external(car.clone())
            };
            let n_out = 1200;
            let times = grid(6.0 * period, n_out);
            let traj = trajectory(cfg, None, &times);
            let mut crossings = vec![];
            let mut prev = (0.0, x0[probe]);
            for (t, x) in times.iter().zip(&traj) {
                let v = x[probe];
                if (prev.1 > 0.0) != (v > 0.0) {
                    crossings.push(prev.0 + (t - prev.0) * prev.1 / (prev.1 - v));
                }
                prev = (*t, v);
            }
            assert_eq!(
                crossings.len(),
                12,
                "sigma {sigma} mode {k}: crossings {crossings:?}"
            );
            let measured = 2.0 * (crossings[11] - crossings[0]) / 11.0;
            let rel = (measured / period - 1.0).abs();
            eprintln!(
                "sigma {sigma} mode {k}: {:.6} Hz, period rel error {rel:.1e}",
                omega / (2.0 * PI)
            );
            assert!(
                rel < 1e-8,
                "sigma {sigma} mode {k}: period {measured} s, predicted {period} s (rel {rel:e})"
            );
            // and the shape stays the mode: x(t) = x0 cos(omega t)
            let mut shape_err = 0.0f64;
            for (t, x) in times.iter().zip(&traj) {
                for i in 0..7 {
                    shape_err = shape_err.max((x[i] - x0[i] * (omega * t).cos()).abs());
                }
            }
            eprintln!("  shape error {:.1e} of the amplitude", shape_err / amp);
            assert!(
                shape_err < 1e-5 * amp,
                "sigma {sigma} mode {k}: shape error {shape_err:e}"
            );
        }
    }
}

/// Max abs error of the simulated free or constant-road response against
/// x_eq + exp(A t) (x0 - x_eq) over 2 s.
fn linear_response_error(car: &CarParams, x0: [f64; NX], road: [f64; 4], tol: f64) -> f64 {
    let lin = spec::linearise(car);
    let a = lin.a();
    let x_eq = lin.equilibrium(&road);
    let dt = 0.02;
    let times = grid(2.0, 100);
    let cfg = Config {
        x0,
        tolerance: tol,
        ..external(car.clone())
    };
    let traj = trajectory(cfg, Some(road_inputs(road)), &times);
    let step = spec::expm(&(a * dt));
    let mut xa = to_vec(&x0);
    let mut err = 0.0f64;
    for x in &traj {
        xa = x_eq + step * (xa - x_eq);
        for i in 0..7 {
            err = err.max((x[i] - xa[i]).abs());
        }
    }
    err
}

#[test]
fn free_vibration_matches_matrix_exponential() {
    // positions 1e-5 (m, rad): the neglected sin/cos terms are ~1e-10
    // relative, ~1e-15 absolute, so the bound is the accuracy MODEL.md §7 promises,
    // 10 tol (a wrong coefficient anywhere shows at >= 1e-3 of the amplitude).
    let tol = 1e-12;
    let mut rng = Lcg(0x5eed_0004);
    for (c_lin, sigma) in [(1e-6, 1.0), (700.0, 1.0), (700.0, 0.0), (3000.0, 2.0)] {
        let car = linear_car(c_lin, sigma);
        for _ in 0..2 {
            let x0 = random_state(&mut rng, 1e-5, 1e-5, 1e-4, 1e-4);
            let err = linear_response_error(&car, x0, [0.0; 4], tol);
            eprintln!("free response c_lin {c_lin} sigma {sigma}: error {err:.1e}");
            assert!(
                err < 10.0 * tol,
                "c_lin {c_lin} sigma {sigma}: error {err:e}"
            );
        }
    }
}

#[test]
fn constant_road_response_matches_matrix_exponential() {
    // road offsets enter through the tire force k_t (Z_u - z_road)
    let tol = 1e-12;
    let road = [1e-5, -0.4e-5, 0.7e-5, 0.2e-5];
    for sigma in [0.0, 1.0] {
        let err = linear_response_error(&linear_car(700.0, sigma), [0.0; NX], road, tol);
        eprintln!("constant road sigma {sigma}: error {err:.1e}");
        assert!(err < 10.0 * tol, "sigma {sigma}: error {err:e}");
    }
}

#[test]
fn square_wave_response_matches_piecewise_matrix_exponential() {
    // linear car on the square wave: between the closed-form edges the road
    // is constant, so x(t) = x_eq + exp(A (t - t_e)) (x(t_e) - x_eq). This
    // checks the edge times, the values after each edge and the forcing.
    let h = 1e-5;
    let t_end = 1.0;
    let car = linear_car(700.0, 1.0);
    let lin = spec::linearise(&car);
    let a = lin.a();
    let tol = 1e-12;
    let cfg = Config {
        tolerance: tol,
        ..square(car, h, 37.0, 123.0)
    };
    let w = cfg.wave.clone();
    let times = grid(t_end, 50);
    let traj = trajectory(cfg, None, &times);

    // analytic solution at the output times, piecewise between edges
    let mut breaks: Vec<f64> = edge_times(&w, t_end).iter().map(|e| e.0).collect();
    breaks.extend(&times);
    breaks.sort_by(f64::total_cmp);
    let mut xa = Vec14::zeros();
    let mut t = 0.0;
    let mut at_times = vec![];
    for &tb in &breaks {
        if tb > t {
            let road = sq_road(&w, 0.5 * (t + tb));
            let x_eq = lin.equilibrium(&road);
            xa = x_eq + spec::expm(&(a * (tb - t))) * (xa - x_eq);
            t = tb;
        }
        if times.contains(&tb) && at_times.len() < times.len() && times[at_times.len()] == tb {
            at_times.push(xa);
        }
    }
    assert_eq!(at_times.len(), times.len());
    let mut err = 0.0f64;
    for (x, xa) in traj.iter().zip(&at_times) {
        for i in 0..7 {
            err = err.max((x[i] - xa[i]).abs());
        }
    }
    eprintln!("square wave: error {err:.1e} (h = {h})");
    assert!(err < 10.0 * tol, "error {err:e}");
}

// ------------------------------------------------ 5. energy

#[test]
fn own_energy_agrees_with_car_energy() {
    let mut rng = Lcg(0xe4e7_0001);
    for k in 0..50 {
        let p = CarParams {
            sigma: 2.0 * rng.unit(),
            ..CarParams::default()
        };
        let car = Car::new(&p);
        let x = random_state(&mut rng, 0.1, 0.2, 1.0, 1.0);
        let road = [rng.sym(0.1), rng.sym(0.1), rng.sym(0.1), rng.sym(0.1)];
        let (mine, theirs) = (spec::energy(&p, &x, &road), car.energy(&p, &x, &road));
        assert!(
            (mine - theirs).abs() <= 1e-12 * mine,
            "case {k}: {mine} vs {theirs}"
        );
    }
}

#[test]
fn energy_decreases_by_the_damper_dissipation() {
    // zero road, no actuator, nonlinear default car: dE/dt = -sum F_c u-dot <= 0.
    // The dissipated work is integrated by the trapezoid rule on the output
    // grid and on every other point, then Richardson-extrapolated (the
    // trapezoid alone is off by ~1e-5 E0 at this grid, purely O(dt^2); the
    // extrapolation leaves ~1e-7 E0, from the sqrt kinks at damper reversals).
    let t_end = 2.0;
    let n = 10_000;
    let dt = t_end / n as f64;
    let times = grid(t_end, n);
    let mut rng = Lcg(0xe4e7_0005);
    for (seed, sigma) in [0.0, 1.0, 2.0].into_iter().enumerate() {
        let p = CarParams {
            sigma,
            ..CarParams::default()
        };
        let car = Car::new(&p);
        let x0 = random_state(&mut rng, 0.05, 0.05, 0.5, 0.5);
        let cfg = Config {
            x0,
            tolerance: 1e-10,
            ..external(p.clone())
        };
        let traj = trajectory(cfg, None, &times);
        let e0 = spec::energy(&p, &x0, &[0.0; 4]);
        let mut energies = vec![e0];
        let mut power = vec![spec::dissipation(&p, &x0)];
        let mut e_car_prev = car.energy(&p, &x0, &[0.0; 4]);
        for (t, x) in times.iter().zip(&traj) {
            let e = spec::energy(&p, x, &[0.0; 4]);
            let e_prev = *energies.last().unwrap();
            assert!(
                e <= e_prev * (1.0 + 1e-12),
                "seed {seed} t {t}: E rose {e_prev} -> {e}"
            );
            let e_car = car.energy(&p, x, &[0.0; 4]);
            assert!(
                e_car <= e_car_prev * (1.0 + 1e-12),
                "seed {seed} t {t}: Car::energy rose {e_car_prev} -> {e_car}"
            );
            let d = spec::dissipation(&p, x);
            assert!(d >= 0.0, "seed {seed} t {t}: damper power {d} < 0");
            energies.push(e);
            power.push(d);
            e_car_prev = e_car;
        }
        let (mut fine, mut coarse) = (0.0, 0.0);
        let mut worst = 0.0f64;
        for k in (2..=n).step_by(2) {
            fine += 0.5 * dt * (power[k - 2] + 2.0 * power[k - 1] + power[k]);
            coarse += dt * (power[k - 2] + power[k]);
            let dissipated = (4.0 * fine - coarse) / 3.0;
            worst = worst.max((e0 - energies[k] - dissipated).abs());
        }
        let e_end = energies[n];
        eprintln!(
            "energy seed {seed}: E {e0:.3} -> {e_end:.3} J, balance {:.1e} E0",
            worst / e0
        );
        assert!(
            e_end < 0.5 * e0,
            "seed {seed}: too little damping to test ({e0} -> {e_end})"
        );
        assert!(
            worst < 1e-6 * e0,
            "seed {seed}: energy balance off by {:e} E0 (E0 = {e0} J)",
            worst / e0
        );
    }
}

// ------------------------------------------------ 6. the bar

#[test]
fn bar_moment_sign_axle_and_rate() {
    let zero = [0.0; 4];
    let accel = |p: &CarParams, x: &[f64; NX]| {
        let mut dx = [0.0; NX];
        Car::new(p).rhs(x, &zero, &zero, &mut dx);
        dx
    };
    let base = CarParams::default();
    // phi > 0 with level wheels: M < 0, roll acceleration from the bar < 0
    let mut x = [0.0; NX];
    x[PHI] = 0.02;
    let f = Car::new(&base).forces(&x, &zero, &zero);
    assert!(f.m_bar < 0.0, "M = {}", f.m_bar);
    assert_eq!(f.m_bar, -245000.0 * 0.02);
    let no_bar = CarParams {
        sigma: 0.0,
        ..base.clone()
    };
    let d_bar = accel(&base, &x)[PHI + VEL] - accel(&no_bar, &x)[PHI + VEL];
    assert!(d_bar < 0.0, "the bar pushes phi further: {d_bar}");
    assert!((d_bar - (-245000.0 * 0.02 / 460.0)).abs() < 1e-9, "{d_bar}");

    // generic states: the bar changes phi'' by M/I_phi, Z_u,fl'' by -M/(s m_u),
    // Z_u,fr'' by +M/(s m_u), and nothing else, with M = -sigma k_ref tw.
    let mut rng = Lcg(0xba7_0006);
    for _ in 0..20 {
        let x = random_state(&mut rng, 0.05, 0.1, 0.5, 1.0);
        let k_ref = 1e5 + 3e5 * rng.unit();
        let sigma = 2.0 * rng.unit();
        let p = CarParams {
            sigma,
            k_bar_ref: k_ref,
            ..base.clone()
        };
        let p0 = CarParams {
            sigma: 0.0,
            ..p.clone()
        };
        assert_eq!(p.k_bar(), sigma * k_ref);
        let twist = x[PHI] - (x[Z_U + FL] - x[Z_U + FR]) / p.s;
        let m = -sigma * k_ref * twist;
        let got_m = Car::new(&p).forces(&x, &zero, &zero).m_bar;
        assert!((got_m - m).abs() <= 1e-12 * m.abs(), "M {got_m} vs {m}");
        let (a1, a0) = (accel(&p, &x), accel(&p0, &x));
        let d: Vec<f64> = (0..NX).map(|i| a1[i] - a0[i]).collect();
        let scale = m.abs() / p.m_u_front;
        let near = |got: f64, want: f64| (got - want).abs() <= 1e-9 * scale;
        assert!(
            near(d[PHI + VEL], m / p.i_phi),
            "phi'': {} vs {}",
            d[PHI + VEL],
            m / p.i_phi
        );
        let b_fl = -m / p.s / p.m_u_front;
        assert!(
            near(d[Z_U + FL + VEL], b_fl),
            "fl: {} vs {b_fl}",
            d[Z_U + FL + VEL]
        );
        assert!(
            near(d[Z_U + FR + VEL], -b_fl),
            "fr: {} vs {}",
            d[Z_U + FR + VEL],
            -b_fl
        );
        // rear wheels, heave and pitch do not see the bar at all
        for i in [Z_S + VEL, THETA + VEL, Z_U + RL + VEL, Z_U + RR + VEL] {
            assert_eq!(a1[i], a0[i], "state {i} depends on sigma");
        }
        for i in 0..VEL {
            assert_eq!(a1[i], a0[i]);
        }
    }
}

// ------------------------------------------------ 7. kinematics and equations

#[test]
fn exact_trigonometry_in_the_deflections() {
    let p = CarParams::default();
    let car = Car::new(&p);
    let mut x = [0.0; NX];
    x[Z_S] = 0.01;
    x[PHI] = 0.3;
    x[THETA] = -0.2;
    x[Z_U..Z_U + 4].copy_from_slice(&[0.004, -0.003, 0.002, -0.001]);
    x[Z_S + VEL] = 0.1;
    x[PHI + VEL] = 0.5;
    x[THETA + VEL] = -0.4;
    x[Z_U + VEL..Z_U + VEL + 4].copy_from_slice(&[0.2, -0.1, 0.05, 0.3]);
    let f = car.forces(&x, &[0.0; 4], &[0.0; 4]);
    // MODEL.md §1 by hand: lambda = (-a, -a, b, b), rho = (+1, -1, +1, -1)
    let lam = [-1.4, -1.4, 1.7, 1.7];
    let rho = [1.0, -1.0, 1.0, -1.0];
    for j in 0..4 {
        let u = 0.01 + lam[j] * (-0.2f64).sin() + rho[j] * 1.5 * 0.3f64.sin() - x[Z_U + j];
        let du = 0.1 + lam[j] * (-0.2f64).cos() * -0.4 + rho[j] * 1.5 * 0.3f64.cos() * 0.5
            - x[Z_U + VEL + j];
        assert!((f.u[j] - u).abs() < 1e-15, "u[{j}] {} vs {u}", f.u[j]);
        assert!((f.du[j] - du).abs() < 1e-15, "du[{j}] {} vs {du}", f.du[j]);
        let u_small = 0.01 + lam[j] * -0.2 + rho[j] * 1.5 * 0.3 - x[Z_U + j];
        let du_small = 0.1 + lam[j] * -0.4 + rho[j] * 1.5 * 0.5 - x[Z_U + VEL + j];
        assert!((f.u[j] - u_small).abs() > 1e-3, "u[{j}] looks small-angle");
        assert!(
            (f.du[j] - du_small).abs() > 1e-3,
            "du[{j}] looks small-angle"
        );
    }
    // the same over the whole angle range (the model may evaluate sin/cos
    // its own way, but must give them to round-off at every angle)
    for k in 0..=560 {
        let angle = -1.4 + 2.8 * k as f64 / 560.0;
        let mut x = [0.0; NX];
        x[PHI] = angle;
        x[THETA] = -0.7 * angle;
        x[PHI + VEL] = 1.0;
        x[THETA + VEL] = 1.0;
        let f = car.forces(&x, &[0.0; 4], &[0.0; 4]);
        for j in 0..4 {
            let u = lam[j] * x[THETA].sin() + rho[j] * 1.5 * x[PHI].sin();
            let du = lam[j] * x[THETA].cos() + rho[j] * 1.5 * x[PHI].cos();
            assert!(
                (f.u[j] - u).abs() < 1e-15,
                "angle {angle}: u[{j}] {} vs {u}",
                f.u[j]
            );
            assert!(
                (f.du[j] - du).abs() < 1e-15,
                "angle {angle}: du[{j}] {} vs {du}",
                f.du[j]
            );
        }
        let mut dx = [0.0; NX];
        car.rhs(&x, &[0.0; 4], &[0.0; 4], &mut dx);
        let want = spec::rhs(&p, &x, &[0.0; 4], &[0.0; 4]);
        for i in 0..NX {
            let tol = 1e-13 * (1.0 + want[i].abs());
            assert!(
                (dx[i] - want[i]).abs() < tol,
                "angle {angle} state {i}: {} vs {}",
                dx[i],
                want[i]
            );
        }
    }
    // forces and moments of that state against the independent transcription
    let s = spec::forces(&p, &x, &[0.0; 4], &[0.0; 4]);
    for j in 0..4 {
        assert!((f.f_spring[j] - s.fs[j]).abs() <= 1e-12 * s.fs[j].abs().max(1.0));
        assert!((f.f_damper[j] - s.fc[j]).abs() <= 1e-12 * s.fc[j].abs().max(1.0));
    }
}

#[test]
fn pitch_equation_sign_uses_plus_for_the_rear_damper() {
    // only the rear-left corner is loaded: spring extended (wheel below the
    // body), wheel moving down (extension rate > 0): F_s > 0, F_c > 0.
    let p = CarParams::default();
    let car = Car::new(&p);
    for theta in [0.0f64, 0.25] {
        let mut x = [0.0; NX];
        x[THETA] = theta;
        // level the front and the right-rear so only rl deflects
        let lift = p.b * theta.sin();
        x[Z_U + RL] = lift - 0.02;
        x[Z_U + RR] = lift;
        x[Z_U + FL] = -p.a * theta.sin();
        x[Z_U + FR] = -p.a * theta.sin();
        x[Z_U + RL + VEL] = -0.3;
        let f = car.forces(&x, &[0.0; 4], &[0.0; 4]);
        for j in [FL, FR, RR] {
            assert!(f.u[j].abs() < 1e-15 && f.du[j] == 0.0, "corner {j} loaded");
        }
        let u = 0.02;
        let fs = 23800.0 * u + 2.38e6 * u * u * u;
        let fc = 700.0 * 0.3 - 200.0 * 0.3 + 400.0 * 0.3f64.sqrt();
        assert!((f.f_spring[RL] - fs).abs() < 1e-9 && (f.f_damper[RL] - fc).abs() < 1e-9);
        let mut dx = [0.0; NX];
        car.rhs(&x, &[0.0; 4], &[0.0; 4], &mut dx);
        // MODEL.md §3: I_theta theta'' = -cos(theta) sum lambda_j P_j, lambda_rl = +b
        let right = -theta.cos() * p.b * (fs + fc) / p.i_theta;
        let typo = -theta.cos() * p.b * (fs - fc) / p.i_theta;
        assert!(right < 0.0, "a rear push lifts the rear: theta'' < 0");
        assert!(
            (dx[THETA + VEL] - right).abs() < 1e-12,
            "{} vs {right}",
            dx[THETA + VEL]
        );
        assert!(
            (dx[THETA + VEL] - typo).abs() > 0.1,
            "the paper's typo is used"
        );
        // heave and the loaded wheel
        assert!((dx[Z_S + VEL] + (fs + fc) / p.m_s).abs() < 1e-12);
        let tire = p.k_tire_rear * x[Z_U + RL];
        let want = (fs + fc - tire) / p.m_u_rear;
        assert!((dx[Z_U + RL + VEL] - want).abs() < 1e-9);
    }
}

#[test]
fn damper_law_and_its_parameter_range() {
    let p = CarParams::default();
    let car = Car::new(&p);
    for (du, want) in [
        (0.25, 175.0 - 50.0 + 200.0),
        (-0.25, -175.0 - 50.0 - 200.0),
        (0.0, 0.0),
    ] {
        let mut x = [0.0; NX];
        x[Z_U + FR + VEL] = -du; // u-dot_fr = -Z_u,fr-dot
        let f = car.forces(&x, &[0.0; 4], &[0.0; 4]);
        assert!(
            (f.f_damper[FR] - want).abs() < 1e-12,
            "du {du}: {} vs {want}",
            f.f_damper[FR]
        );
    }
    // rebound (extension) softer than compression
    let mut x = [0.0; NX];
    x[Z_U + FL + VEL] = -0.5;
    let reb = car.forces(&x, &[0.0; 4], &[0.0; 4]).f_damper[FL];
    x[Z_U + FL + VEL] = 0.5;
    let comp = car.forces(&x, &[0.0; 4], &[0.0; 4]).f_damper[FL];
    assert!(
        reb > 0.0 && comp < 0.0 && reb < -comp,
        "rebound {reb}, compression {comp}"
    );
    // non-monotone dampers are refused
    for (c_lin, c_asym) in [(700.0, 700.0), (700.0, -700.0), (700.0, 900.0), (0.0, 0.0)] {
        let bad = CarParams {
            c_lin_rear: c_lin,
            c_asym_rear: c_asym,
            ..CarParams::default()
        };
        assert!(
            bad.validate().is_err(),
            "c_lin {c_lin} c_asym {c_asym} accepted"
        );
    }
    let ok = CarParams {
        c_asym_front: -699.0,
        ..CarParams::default()
    };
    assert!(ok.validate().is_ok());
}

#[test]
fn rhs_matches_spec_transcription_at_random_states() {
    // all of MODEL.md §1-3 at once, with roads and actuator forces
    let mut rng = Lcg(0x0007_0007);
    for k in 0..200 {
        let p = CarParams {
            m_u_rear: 35.0 + 10.0 * rng.unit(),
            k_lin_front: 20000.0 + 5000.0 * rng.unit(),
            c_asym_rear: rng.sym(600.0),
            k_tire_rear: 150000.0 + 80000.0 * rng.unit(),
            a: 1.2 + 0.4 * rng.unit(),
            s: 2.5 + rng.unit(),
            sigma: 2.0 * rng.unit(),
            ..CarParams::default()
        };
        let x = random_state(&mut rng, 0.1, 0.4, 1.0, 2.0);
        let road = [rng.sym(0.1), rng.sym(0.1), rng.sym(0.1), rng.sym(0.1)];
        let f_act = [rng.sym(2e3), rng.sym(2e3), rng.sym(2e3), rng.sym(2e3)];
        let want = spec::rhs(&p, &x, &road, &f_act);
        let mut got = [0.0; NX];
        Car::new(&p).rhs(&x, &road, &f_act, &mut got);
        for i in 0..NX {
            let tol = 1e-12 * (1.0 + want[i].abs()) + 1e-9;
            assert!(
                (got[i] - want[i]).abs() <= tol,
                "case {k} state {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
        let f = Car::new(&p).forces(&x, &road, &f_act);
        let s = spec::forces(&p, &x, &road, &f_act);
        for j in 0..4 {
            assert!((f.f_tire[j] - s.ft[j]).abs() <= 1e-9, "tire {j}");
            assert!((f.p[j] - s.p[j]).abs() <= 1e-9, "P {j}");
        }
    }
    // actuator: pushes the body up and the wheel down
    let p = CarParams::default();
    let mut dx = [0.0; NX];
    Car::new(&p).rhs(&[0.0; NX], &[0.0; 4], &[1000.0, 0.0, 0.0, 0.0], &mut dx);
    assert!((dx[Z_S + VEL] - 1000.0 / 1500.0).abs() < 1e-12);
    assert!((dx[Z_U + FL + VEL] + 1000.0 / 40.0).abs() < 1e-12);
    assert!(
        (dx[PHI + VEL] - 1.5 * 1000.0 / 460.0).abs() < 1e-12,
        "left push raises the left"
    );
    assert!(
        (dx[THETA + VEL] - (-1.4 * 1000.0 / 2160.0)).abs() < 1e-12,
        "front push lifts the front"
    );
}

// ------------------------------------------------ 8. road

#[test]
fn square_wave_is_right_continuous_with_closed_form_edges() {
    let h = 0.08;
    // at t = 0 every corner with an edge there takes the following interval
    for (alpha, beta, want) in [
        (0.0, 180.0, [h, h, -h, -h]),
        (180.0, 180.0, [h, -h, -h, h]),
        (37.0, 123.0, [h, h, h, h]),
        (270.0, 0.0, [h, -h, h, -h]),
    ] {
        let sim = started(square(CarParams::default(), h, alpha, beta));
        assert_eq!(sim.road_now(), want, "alpha {alpha} beta {beta} at t = 0");
    }
    for (alpha, beta) in [(37.0, 123.0), (90.0, 180.0)] {
        let cfg = square(CarParams::default(), h, alpha, beta);
        let w = cfg.wave.clone();
        let k_t = cfg.car.k_tire_front;
        let mut sim = started(cfg);
        // edges of several corners at the same instant form one group
        let mut groups: Vec<(f64, Vec<usize>)> = vec![];
        for (t_e, j) in edge_times(&w, 1.5) {
            match groups.last_mut() {
                Some((t, js)) if (t_e - *t).abs() < 1e-12 => js.push(j),
                _ => groups.push((t_e, vec![j])),
            }
        }
        assert!(groups.len() > 50);
        for (t_e, js) in groups {
            // just before the edge: the value of the interval that ends
            sim.advance(t_e - 1e-10).unwrap();
            let before = sim.road_now();
            assert_eq!(
                before,
                sq_road(&w, t_e - 1e-6),
                "corners {js:?} before edge {t_e}"
            );
            // on the edge: the value of the interval that follows
            sim.advance(t_e).unwrap();
            let after = sim.road_now();
            assert_eq!(
                after,
                sq_road(&w, t_e + 1e-6),
                "corners {js:?} at edge {t_e}"
            );
            for j in 0..4 {
                let flips = js.contains(&j);
                assert_eq!(after[j] == -before[j], flips, "corner {j} at {t_e}");
            }
            // outputs that depend on the road take the value after the jump
            let (f, _) = sim.forces();
            for j in js {
                let z_u = sim.x()[Z_U + j];
                assert!((f.f_tire[j] - k_t * (z_u - after[j])).abs() < 1e-9);
            }
        }
        // in one long call the road also ends on the right interval
        let mut sim = started(square(CarParams::default(), h, alpha, beta));
        sim.advance(1.2345).unwrap();
        assert_eq!(sim.road_now(), sq_road(&w, 1.2345));
    }
}

// ------------------------------------------------ 9. RK4 order

#[test]
fn rk4_converges_at_fourth_order() {
    // smooth right-hand side: no square wave, c_nl = c_asym = 0 (no kinks at
    // damper reversals); k_nl stays, so the problem is nonlinear.
    let car = CarParams {
        c_nl_front: 0.0,
        c_nl_rear: 0.0,
        c_asym_front: 0.0,
        c_asym_rear: 0.0,
        sigma: 1.0,
        ..CarParams::default()
    };
    let mut x0 = [0.0; NX];
    x0[PHI + VEL] = 0.2;
    x0[THETA] = 0.01;
    let road = road_inputs([0.02, -0.01, 0.015, 0.0]);
    let times = grid(1.0, 10);
    let reference = trajectory(
        Config {
            x0,
            tolerance: 1e-13,
            ..external(car.clone())
        },
        Some(road),
        &times,
    );
    let err = |h: f64| {
        let cfg = Config {
            x0,
            solver: Method::Rk4,
            rk4_step: h,
            ..external(car.clone())
        };
        let traj = trajectory(cfg, Some(road), &times);
        traj.iter()
            .zip(&reference)
            .map(|(a, b)| max_abs_diff(&a[..], &b[..]))
            .fold(0.0, f64::max)
    };
    let hs = [4e-3, 2e-3, 1e-3, 5e-4];
    let errs: Vec<f64> = hs.iter().map(|&h| err(h)).collect();
    eprintln!("rk4 errors {errs:?}");
    for k in 0..3 {
        let ratio = errs[k] / errs[k + 1];
        assert!(
            (13.0..19.5).contains(&ratio),
            "h {} -> {}: error {:e} -> {:e}, ratio {ratio} (want ~16)",
            hs[k],
            hs[k + 1],
            errs[k],
            errs[k + 1]
        );
    }
    assert!(errs[3] > 1e-11, "reference not accurate enough to measure");
}
