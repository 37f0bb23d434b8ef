//! How fast a small perturbation grows with the unilateral tire (docs/MODEL.md
//! section 11): for a few roads, the run from rest and the run with z_u_fl
//! started 1e-10 m higher, both at tol 1e-10, and their largest position
//! difference up to 1, 2, 5, 10 and 20 s.
//!
//! cargo run --release --example contact_chaos

use fullcar::model::TireContact;
use fullcar::sim::{Config, Sim};

fn main() {
    let marks = [1.0, 2.0, 5.0, 10.0, 20.0];
    println!("| road (alpha, beta) | 1 s | 2 s | 5 s | 10 s | 20 s | growth over 20 s |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (alpha, beta) in [
        (0.0, 180.0),
        (90.0, 180.0),
        (45.0, 100.0),
        (180.0, 180.0),
        (270.0, 30.0),
    ] {
        let mut cfg = Config {
            tolerance: 1e-10,
            ..Config::default()
        };
        cfg.car.tire_contact = TireContact::Unilateral;
        cfg.wave.alpha_deg = alpha;
        cfg.wave.beta_deg = beta;
        let mut moved = cfg.clone();
        moved.x0[3] = 1e-10;
        let (mut a, mut b) = (Sim::new(cfg), Sim::new(moved));
        a.start(0.0).expect("start");
        b.start(0.0).expect("start");
        let mut worst: f64 = 0.0;
        let mut cells = Vec::new();
        for k in 1..=20_000 {
            let t = k as f64 * 1e-3;
            a.advance(t).expect("run");
            b.advance(t).expect("run");
            let (xa, xb) = (a.x(), b.x());
            worst = (0..7).fold(worst, |m, i| m.max((xa[i] - xb[i]).abs()));
            if marks.iter().any(|&m| (m - t).abs() < 1e-9) {
                cells.push(format!("{worst:.1e}"));
            }
        }
        println!(
            "| {alpha}, {beta} | {} | {:.0} |",
            cells.join(" | "),
            worst / 1e-10
        );
    }
}
