//! Work-precision benchmark of FullCar's solver: prints a table and writes
//! `out/work_precision.csv`; asserts nothing. Draw the diagram with
//! `.venv/bin/python tools/plot_work_precision.py`.
//!
//! cargo bench --bench fullcar [-- quick | fmu | fmu-min [name=value ...] | run-once ...]
//!
//! For the default run (square wave, sigma 1, alpha 0, beta 180, 20 s) it
//! measures, per method and tolerance (or RK4 step): the wall time of one run
//! as one 20 s step and as 20 000 steps of 1 ms (median of several runs), the
//! solver's work (accepted and rejected steps, RHS evaluations), the max
//! error of the positions on the 1 ms grid against a tolerance-1e-12 run,
//! and the largest relative difference of the statistics (MODEL.md §6) between
//! the two step patterns. Methods: damper reversals located with the steps
//! next to them in r = sqrt|t - t*| (`sqrt_substitution`), reversals located
//! and stepped in t (the default), plain DOPRI5 stepping over them, and
//! fixed-step RK4. The last table is the FMU time of the default run
//! through the FMI layer. The cost of one RHS evaluation is
//! printed first.

use fullcar::model::{Car, CarParams, NX};
use fullcar::sim::{self, Config, Sim};
use std::hint::black_box;
use std::io::Write;
use std::time::Instant;

const T_END: f64 = 20.0;
const N_FINE: u64 = 20_000;

#[derive(Clone, Copy)]
enum Method {
    Substituted,
    Located,
    Plain,
    Rk4(f64),
}

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Substituted => "dopri5+reversals(sqrt)",
            Method::Located => "dopri5+reversals(t)",
            Method::Plain => "dopri5 plain",
            Method::Rk4(_) => "rk4",
        }
    }

    fn config(self, tol: f64) -> Config {
        let mut c = Config {
            tolerance: tol,
            ..Config::default()
        };
        match self {
            Method::Substituted => c.sqrt_substitution = true,
            Method::Located => c.sqrt_substitution = false,
            Method::Plain => c.damper_events = false,
            Method::Rk4(h) => {
                c.solver = sim::Method::Rk4;
                c.rk4_step = h;
            }
        }
        c
    }
}

/// Positions on the 1 ms grid, or on every `every`-th point of it (so that a
/// fixed-step method is sampled where its own steps end).
fn trajectory(cfg: &Config, every: u64) -> Vec<[f64; 7]> {
    let mut sim = Sim::new(cfg.clone());
    sim.start(0.0).expect("valid config");
    let mut out = Vec::with_capacity(N_FINE as usize + 1);
    for k in (0..=N_FINE).step_by(every as usize) {
        if k > 0 {
            sim.advance(T_END * k as f64 / N_FINE as f64)
                .expect("run completes");
        }
        let x = sim.x();
        out.push(std::array::from_fn(|i| x[i]));
    }
    out
}

/// Median wall time [ms] of `reps` runs in `n` equal steps, and the last run.
fn time_run(cfg: &Config, n: u64, reps: usize) -> (f64, Sim) {
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let mut sim = Sim::new(cfg.clone());
        sim.start(0.0).expect("valid config");
        let t = Instant::now();
        for k in 1..=n {
            sim.advance(T_END * k as f64 / n as f64)
                .expect("run completes");
        }
        times.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(black_box(sim));
    }
    times.sort_by(f64::total_cmp);
    (times[reps / 2], last.expect("reps > 0"))
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let reps = if quick { 3 } else { 9 };
    if std::env::args().any(|a| a == "run-once") {
        // one default run of 20 s in one call, for instruction counts
        // under callgrind (the timing tables repeat every run)
        run_once();
        return;
    }
    if std::env::args().any(|a| a == "fmu-min") {
        // the default run alone, many times: for a side-by-side comparison
        // with another build on a noisy machine
        fmu_min(&args_after("fmu-min"));
        return;
    }
    if std::env::args().any(|a| a == "fmu") {
        // the FMU-time table alone
        fmu_time(9);
        return;
    }
    rhs_cost();
    let reference = trajectory(
        &Config {
            tolerance: 1e-12,
            ..Config::default()
        },
        1,
    );
    let tols: &[f64] = if quick {
        &[1e-6, 1e-8]
    } else {
        &[1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    };
    let mut rows: Vec<(Method, f64)> = Vec::new();
    for m in [Method::Substituted, Method::Located, Method::Plain] {
        rows.extend(tols.iter().map(|&t| (m, t)));
    }
    let rk4: &[f64] = if quick {
        &[1e-3]
    } else {
        &[4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4]
    };
    rows.extend(rk4.iter().map(|&h| (Method::Rk4(h), h)));

    std::fs::create_dir_all("out").ok();
    let mut csv = std::fs::File::create("out/work_precision.csv").expect("out/ is writable");
    writeln!(
        csv,
        "method,tol_or_step,max_error,ms_one_step,ms_1ms_steps,accepted,rejected,nfev,nfev_1ms,stats_rel_diff"
    )
    .ok();
    println!(
        "\n{:<24} {:>9} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "method",
        "tol/step",
        "max err",
        "ms 1x20s",
        "ms 20k x1ms",
        "accepted",
        "rejected",
        "nfev",
        "nfev 1ms",
        "stats diff"
    );
    for (m, p) in rows {
        let cfg = m.config(p);
        // RK4 is sampled where its steps end (steps of 1 ms or more)
        let every = match m {
            Method::Rk4(h) => ((h / (T_END / N_FINE as f64)).round() as u64).max(1),
            _ => 1,
        };
        let traj = trajectory(&cfg, every);
        let err = traj
            .iter()
            .zip(reference.iter().step_by(every as usize))
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        let (ms1, sim1) = time_run(&cfg, 1, reps);
        let (ms2, sim2) = time_run(&cfg, N_FINE, reps);
        let (c1, c2) = (sim1.counters(), sim2.counters());
        // the statistics of the two step patterns, largest relative difference
        let (s1, s2) = (sim1.stats(), sim2.stats());
        let stats_diff = s1
            .max
            .iter()
            .zip(&s2.max)
            .chain([(&s1.a_z_s_rms, &s2.a_z_s_rms)])
            .map(|(a, b)| (a - b).abs() / a.abs().max(1e-300))
            .fold(0.0, f64::max);
        println!(
            "{:<24} {:>9.1e} {:>10.2e} {:>10.3} {:>10.3} {:>9} {:>9} {:>9} {:>9} {:>10.1e}",
            m.name(),
            p,
            err,
            ms1,
            ms2,
            c1.accepted,
            c1.rejected,
            c1.nfev,
            c2.nfev,
            stats_diff
        );
        writeln!(
            csv,
            "{},{p:e},{err:e},{ms1},{ms2},{},{},{},{},{stats_diff:e}",
            m.name(),
            c1.accepted,
            c1.rejected,
            c1.nfev,
            c2.nfev
        )
        .ok();
    }
    println!("\nwrote out/work_precision.csv");
    fmu_time(reps);
}

/// FMU time of the default run through the FMI layer (the glue's instance,
/// as fmi2DoStep and fmi2GetReal reach it, less the C trampolines): doSteps
/// alone, and doSteps with the 7 positions read after each one, as a master
/// that records outputs does (each read after a step computes the outputs
/// once).
fn fmu_time(reps: usize) {
    use fmi_export::VarType;
    // the positions: the first 7 states
    let positions: Vec<u32> = fullcar::fmi::STATE_NAMES[..7]
        .iter()
        .map(|n| fullcar::fmi::vr(n).expect("position output"))
        .collect();
    // the paper's model (the run of before the ride metrics), the default
    // (with them), and the unilateral tire
    type Params = &'static [(&'static str, f64)];
    let variants: [(&str, Params); 3] = [
        ("ride_metrics=0", &[("ride_metrics", 0.0)]),
        ("default", &[]),
        ("tire_contact=1", &[("tire_contact", 1.0)]),
    ];
    println!(
        "\nFMU time through the FMI layer (default road, median of {reps}):\n{:>15} {:>7} {:>10} {:>12} {:>18} {:>8}",
        "run", "tol", "ms 1x20s", "ms 20k x1ms", "ms 20k x1ms+read", "steps"
    );
    for tol in [1e-6, 1e-8] {
        for (label, params) in variants {
            let started = || started(params, tol);
            let time = |n: u64, read: bool| {
                // one untimed run first, so that the timed ones do not pay for
                // cold caches and branch predictors
                let mut warm = started();
                warm.do_step(0.0, T_END).expect("doStep");
                black_box(&warm);
                let mut times = Vec::with_capacity(reps);
                for _ in 0..reps {
                    let mut inst = started();
                    let mut out = [0.0; 7];
                    let h = T_END / n as f64;
                    let t = Instant::now();
                    for k in 0..n {
                        inst.do_step(k as f64 * h, h).expect("doStep");
                        if read {
                            inst.get_values(VarType::Real, &positions, &mut out)
                                .expect("getReal");
                            black_box(&out);
                        }
                    }
                    times.push(t.elapsed().as_secs_f64() * 1e3);
                    black_box(&inst);
                }
                times.sort_by(f64::total_cmp);
                times[reps / 2]
            };
            let steps = {
                let mut inst = started();
                inst.do_step(0.0, T_END).expect("doStep");
                let vr = fullcar::fmi::vr("solver_steps").expect("output");
                let mut out = [0.0];
                inst.get_values(VarType::Integer, &[vr], &mut out)
                    .expect("getInteger");
                out[0]
            };
            println!(
                "{:>15} {:>7.0e} {:>10.3} {:>12.3} {:>18.3} {:>8}",
                label,
                tol,
                time(1, false),
                time(N_FINE, false),
                time(N_FINE, true),
                steps
            );
        }
    }
}

/// An instance of the run through the FMI layer, with the parameters
/// `params` (table names and values) set, initialized for tolerance `tol`.
fn started(params: &[(&str, f64)], tol: f64) -> fmi_export::instance::Instance<Sim> {
    use fmi_export::log::{CallbackFunctions, Logger};
    let logger = Logger::new(CallbackFunctions::none(), "bench", false);
    let mut inst = fmi_export::instance::Instance::new(logger);
    for &(name, v) in params {
        let row = fullcar::fmi::by_name(name).expect("a variable");
        let vr = fullcar::fmi::vr(name).expect("a variable");
        inst.set_values(row.ty, &[vr], &[v]).expect("parameter");
    }
    inst.setup_experiment(Some(tol), 0.0, Some(T_END))
        .expect("setup");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    inst
}

/// The `name=value` arguments after the mode `mode` (others, such as
/// cargo's `--bench`, are passed over).
fn args_after(mode: &str) -> Vec<(String, f64)> {
    std::env::args()
        .skip_while(|a| a != mode)
        .skip(1)
        .filter_map(|kv| {
            let (k, v) = kv.split_once('=')?;
            Some((k.to_string(), v.parse().expect("a number")))
        })
        .collect()
}

/// `fmu-min [name=value ...]`: the default run at tol 1e-6 (or the one
/// the table names give) as one 20 s doStep through the FMI layer, 60
/// times; prints the fastest, the first quartile and the median in ms.
/// The fastest of many runs is the figure least moved by other work on a
/// shared machine.
fn fmu_min(params: &[(String, f64)]) {
    let params: Vec<(&str, f64)> = params.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let mut times = Vec::new();
    for _ in 0..60 {
        let mut inst = started(&params, 1e-6);
        let t = Instant::now();
        inst.do_step(0.0, T_END).expect("doStep");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        black_box(&inst);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "fmu-min: min {:.3} q25 {:.3} median {:.3}",
        times[0], times[15], times[30]
    );
}

/// `run-once [tol=T] [name=value ...]`: one 20 s run in one call of the
/// configuration given by table names, and its step counts.
fn run_once() {
    let mut cfg = Config::default();
    for (k, v) in args_after("run-once") {
        if k == "tol" {
            cfg.tolerance = v;
        } else {
            fullcar::fmi::set_parameter(&mut cfg, &k, v).expect("a parameter");
        }
    }
    let mut sim = Sim::new(cfg);
    sim.start(0.0).expect("start");
    sim.advance(T_END).expect("run");
    let (c, s) = (sim.counters(), sim.stats());
    println!(
        "run-once: {} accepted, {} rejected steps, {} evaluations; a_z_s_rms {:.12e}, a_z_s_wrms {:.12e}",
        c.accepted, c.rejected, c.nfev, s.a_z_s_rms, s.a_z_s_wrms
    );
    // the other ride statistics, for their accuracy table (SOLVER.md §5.2)
    let e = |v: [f64; 4]| v.map(|x| format!("{x:.12e}")).join(" ");
    println!(
        "run-once: f_tire_dyn_rms {}; defl_max {}",
        e(s.f_tire_dyn_rms),
        e(s.defl_max)
    );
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
