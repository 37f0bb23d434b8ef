//! Benchmark of the model and its solver: prints a table, asserts nothing.
//!
//! cargo bench --bench fullcar [-- quick]
//!
//! Rows: the cost of one right-hand-side evaluation, and of one default 20 s
//! run (square wave, sigma 1, alpha 0, beta 180) at several tolerances, with
//! one 20 s step and with 20 000 steps of 1 ms, as an FMU master would take
//! them; with damper-reversal events (the default) and without (plain DOPRI5).

use fullcar::model::{Car, CarParams, NX};
use fullcar::sim::{Config, Sim};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    rhs_cost();
    println!();
    println!(
        "{:<24} {:>8} {:>10} {:>10} {:>9} {:>9} {:>10}",
        "run", "tol", "steps/run", "ms/run", "accepted", "rejected", "nfev"
    );
    let tols: &[f64] = if quick {
        &[1e-6]
    } else {
        &[1e-4, 1e-6, 1e-8, 1e-10]
    };
    for &events in &[true, false] {
        for &tol in tols {
            for &(label, n) in &[("1 x 20 s", 1u64), ("20000 x 1 ms", 20_000)] {
                let mut cfg = Config {
                    tolerance: tol,
                    damper_events: events,
                    ..Config::default()
                };
                cfg.stats_t_start = 10.0;
                let (ms, sim) = time_run(&cfg, n, if quick { 3 } else { 10 });
                let c = sim.counters();
                let name = format!("{} {}", if events { "events" } else { "plain " }, label);
                println!(
                    "{:<24} {:>8.0e} {:>10} {:>10.3} {:>9} {:>9} {:>10}",
                    name, tol, n, ms, c.accepted, c.rejected, c.nfev
                );
            }
        }
    }
}

/// Median wall time of `reps` runs of 20 s in `n` equal steps.
fn time_run(cfg: &Config, n: u64, reps: usize) -> (f64, Sim) {
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let mut sim = Sim::new(cfg.clone());
        sim.start(0.0).expect("valid config");
        let t = Instant::now();
        for k in 1..=n {
            sim.advance(20.0 * k as f64 / n as f64)
                .expect("run completes");
        }
        times.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(sim);
    }
    times.sort_by(f64::total_cmp);
    (times[reps / 2], last.expect("reps > 0"))
}

fn rhs_cost() {
    let p = CarParams::default();
    let car = Car::new(&p);
    let mut x = [0.0; NX];
    for (i, v) in x.iter_mut().enumerate() {
        *v = 0.01 * (i as f64 + 1.0).sin();
    }
    let road = [0.08, -0.08, 0.08, -0.08];
    let mut dx = [0.0; NX];
    let n = 5_000_000;
    let t = Instant::now();
    for k in 0..n {
        x[0] = 1e-9 * k as f64;
        car.rhs(black_box(&x), black_box(&road), &[0.0; 4], &mut dx);
        black_box(&dx);
    }
    let ns = t.elapsed().as_secs_f64() * 1e9 / n as f64;
    println!("one right-hand-side evaluation: {ns:.1} ns");
}
