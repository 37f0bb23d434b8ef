//! The unilateral tire (docs/MODEL.md §11) against checks of its own: the
//! load is never negative and is exactly 0 in flight, the airborne time is
//! the share of a fine sampling that flies, the run converges to a much
//! tighter run of itself within 10 tol (the independent scipy solution is
//! in tests/python/test_contact.py), and the linear tire never flies.

use fullcar::model::TireContact;
use fullcar::sim::{Config, Sim};

fn contact(tol: f64) -> Config {
    let mut cfg = Config {
        tolerance: tol,
        ..Config::default()
    };
    cfg.car.tire_contact = TireContact::Unilateral;
    cfg
}

fn started(cfg: Config) -> Sim {
    let mut sim = Sim::new(cfg);
    sim.start(0.0).expect("valid configuration");
    sim
}

/// Loads sampled every 10 us over the window: never below 0, 0 exactly
/// where the wheel flies, and the time at 0 is the airborne time to the
/// sampling's resolution.
#[test]
fn the_load_is_never_negative_and_the_flights_are_timed() {
    let mut cfg = contact(1e-8);
    cfg.stats_t_start = 2.0;
    let l0 = cfg.car.static_loads();
    let mut sim = started(cfg);
    let (h, t_end) = (1e-5, 4.0);
    let mut flying = [0usize; 4];
    let mut changes = 0;
    let mut last = [false; 4];
    for k in 1..=(t_end / h) as usize {
        let t = k as f64 * h;
        sim.advance(t).unwrap();
        let (f, _) = sim.forces();
        for j in 0..4 {
            let load = l0[j] - f.f_tire[j];
            assert!(load >= 0.0, "t = {t}: load {j} = {load}");
            let fly = load == 0.0;
            if t > 2.0 {
                flying[j] += fly as usize;
                changes += (fly != last[j]) as usize;
            }
            last[j] = fly;
        }
    }
    let s = sim.stats();
    for (j, &n) in flying.iter().enumerate() {
        let sampled = n as f64 * h;
        // each lift-off and touchdown puts a sample on the wrong side at most
        let slack = (changes as f64 + 2.0) * h;
        let got = s.airborne_time[j];
        assert!(
            (got - sampled).abs() <= slack,
            "wheel {j}: airborne {got} s, sampled {sampled} s (+- {slack})"
        );
        assert!(got > 0.3, "the default road lifts every wheel: {got}");
        assert_eq!(s.tire_load_min[j], 0.0);
    }
}

/// Against the same run at tol 1e-12: within 10 tol at every millisecond of
/// 20 s, for tol 1e-5 to 1e-8.
#[test]
fn contact_runs_converge_within_ten_tol() {
    let times: Vec<f64> = (1..=20_000).map(|k| k as f64 * 1e-3).collect();
    let trace = |tol: f64| {
        let mut sim = started(contact(tol));
        times
            .iter()
            .map(|&t| {
                sim.advance(t).unwrap();
                sim.x()
            })
            .collect::<Vec<_>>()
    };
    let reference = trace(1e-12);
    for tol in [1e-5, 1e-6, 1e-7, 1e-8] {
        let run = trace(tol);
        let err = run
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| (0..7).map(move |i| (a[i] - b[i]).abs()))
            .fold(0.0, f64::max);
        assert!(err <= 10.0 * tol, "tol {tol:e}: error {err:e}");
    }
}

/// The linear tire (the paper's) never flies and its load goes negative
/// on the default road (the tire pulls the wheel down).
#[test]
fn the_linear_tire_never_flies() {
    let mut sim = started(Config::default());
    sim.advance(20.0).unwrap();
    let s = sim.stats();
    assert_eq!(s.airborne_time, [0.0; 4]);
    assert!(s.tire_load_min.iter().all(|&l| l < -10_000.0), "{s:?}");
}

/// A run saved while wheels fly and loaded again goes on exactly as the
/// run that was never interrupted: the tire indicators, the flights timed
/// so far and the wheel statistics are part of the saved state.
#[test]
fn a_run_saved_in_flight_goes_on_identically() {
    use sim_base::blob::{Reader, Writer};
    let mut cfg = contact(1e-7);
    cfg.stats_t_start = 1.0;
    cfg.wave.alpha_deg = 90.0;
    let mut a = started(cfg.clone());
    // stop when some wheel flies
    let mut t = 1.5;
    loop {
        a.advance(t).unwrap();
        let (f, _) = a.forces();
        let l0 = cfg.car.static_loads();
        if (0..4).any(|j| l0[j] - f.f_tire[j] == 0.0) {
            break;
        }
        t += 1e-3;
    }
    let mut w = Writer::default();
    a.save(&mut w);
    let blob = w.finish(7);
    let mut r = Reader::open(&blob, 7).unwrap();
    let mut b = Sim::load(cfg, &mut r).unwrap();
    r.done().unwrap();
    for k in 1..=500 {
        let t_k = t + k as f64 * 2e-3;
        a.advance(t_k).unwrap();
        b.advance(t_k).unwrap();
        assert_eq!(a.x(), b.x(), "t = {t_k}");
    }
    assert_eq!(a.stats(), b.stats());
    assert!(a.stats().airborne_time.iter().any(|&s| s > 0.0));
}
