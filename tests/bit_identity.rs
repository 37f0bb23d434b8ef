//! Before/after check of refactors: every scenario below is run through the
//! C ABI and each Real output is hashed, bit for bit, at every communication
//! point. The hashes are kept in `tests/golden/bit_identity.txt`, written by
//! the code before a refactor; a change of any output bit in any scenario
//! fails here, and says which scenario changed first and where.
//!
//! Regenerate only for a deliberate change of results, and say why in the
//! commit: `FULLCAR_BLESS=1 cargo test --release --test bit_identity`.
//! To measure such a change, `FULLCAR_DUMP=DIR` writes every sampled value
//! of each scenario to `DIR/<scenario>.f64` (little-endian) before and
//! after, and `tools/compare_dumps.py OLD NEW` gives the largest difference.

mod common;

use common::helpers::{initialize_with, ok};
use common::{Fmu, FmuState};
use std::collections::BTreeMap;
use std::fmt::Write as _;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/bit_identity.txt");

/// The outputs hashed: those of the table when the golden file was written,
/// so that a new output added later does not change the hashes.
const OUTPUTS: &[&str] = &[
    "z_s",
    "phi",
    "theta",
    "z_u_fl",
    "z_u_fr",
    "z_u_rl",
    "z_u_rr",
    "dz_s",
    "dphi",
    "dtheta",
    "dz_u_fl",
    "dz_u_fr",
    "dz_u_rl",
    "dz_u_rr",
    "a_z_s",
    "a_phi",
    "a_theta",
    "road_fl",
    "road_fr",
    "road_rl",
    "road_rr",
    "defl_fl",
    "defl_fr",
    "defl_rl",
    "defl_rr",
    "f_tire_fl",
    "f_tire_fr",
    "f_tire_rl",
    "f_tire_rr",
    "m_bar",
    "z_s_max",
    "phi_max",
    "theta_max",
    "z_u_max_fl",
    "z_u_max_fr",
    "z_u_max_rl",
    "z_u_max_rr",
    "a_z_s_rms",
];
const COUNTERS: &[&str] = &["solver_steps", "solver_rejected", "solver_nfev"];

/// The outputs of tire contact and the ride metrics (issue 13), hashed as
/// well in the scenarios written with them (names `ride_*`, `contact_*`).
const OUTPUTS_13: &[&str] = &[
    "tire_load_fl",
    "tire_load_rl",
    "tire_load_min_fl",
    "tire_load_min_fr",
    "tire_load_min_rl",
    "tire_load_min_rr",
    "airborne_time_fl",
    "airborne_time_fr",
    "airborne_time_rl",
    "airborne_time_rr",
    "a_z_s_wrms",
    "f_tire_dyn_rms_fl",
    "f_tire_dyn_rms_rr",
    "defl_max_fl",
    "defl_max_rr",
];

/// FNV-1a over the output bits, and the last values read (for the message).
struct Trace {
    hash: u64,
    points: u64,
    last: Vec<f64>,
    counters: Vec<i32>,
    /// every value sampled, when FULLCAR_DUMP is set
    dump: Option<Vec<u8>>,
    /// hash OUTPUTS_13 too
    since_13: bool,
}

impl Trace {
    fn new(since_13: bool) -> Trace {
        Trace {
            since_13,
            hash: 0xcbf2_9ce4_8422_2325,
            points: 0,
            last: vec![],
            counters: vec![],
            dump: std::env::var_os("FULLCAR_DUMP").map(|_| Vec::new()),
        }
    }

    fn eat(&mut self, bits: u64) {
        for b in bits.to_le_bytes() {
            self.hash ^= b as u64;
            self.hash = self.hash.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// Reads every hashed output and counter of `fmu` at its current point.
    fn sample(&mut self, fmu: &Fmu) {
        let extra = if self.since_13 { OUTPUTS_13 } else { &[] };
        let vrs: Vec<_> = OUTPUTS.iter().chain(extra).map(|n| common::vr(n)).collect();
        let (s, v) = fmu.get_real(&vrs);
        ok(fmu, s, "fmi2GetReal(outputs)");
        let cvrs: Vec<_> = COUNTERS.iter().map(|n| common::vr(n)).collect();
        let (s, c) = fmu.get_integer(&cvrs);
        ok(fmu, s, "fmi2GetInteger(counters)");
        for x in &v {
            self.eat(x.to_bits());
        }
        if let Some(d) = &mut self.dump {
            for x in v.iter().copied().chain(c.iter().map(|&k| k as f64)) {
                d.extend_from_slice(&x.to_le_bytes());
            }
        }
        for &k in &c {
            self.eat(k as u64);
        }
        self.points += 1;
        self.last = v;
        self.counters = c;
    }

    fn line(&self, name: &str) -> String {
        format!(
            "{name} {:016x} {} z_s={:e} a_z_s_rms={:e} counters={:?}",
            self.hash, self.points, self.last[0], self.last[37], self.counters
        )
    }
}

/// A scenario: parameters, tolerance, and how it is stepped.
struct Scenario {
    name: &'static str,
    tol: f64,
    reals: &'static [(&'static str, f64)],
    ints: &'static [(&'static str, i32)],
    bools: &'static [(&'static str, bool)],
    drive: Drive,
}

enum Drive {
    /// `n` doSteps of `h`, sampled after each
    Grid { h: f64, n: usize },
    /// doSteps of the sizes given, cycled until `t_end`
    Irregular { sizes: &'static [f64], t_end: f64 },
    /// external road and actuator forces set before every step, some with
    /// slopes (fmi2SetRealInputDerivatives)
    Inputs { h: f64, n: usize },
    /// actuator forces changed now and then on the square-wave road
    Kicks { h: f64, n: usize },
    /// a run with an FMU state taken, restored and serialized on the way
    Rollback { h: f64, n: usize },
}

fn instance(sc: &Scenario) -> Fmu {
    let fmu = Fmu::new("bit_identity");
    // the golden hashes were written before the ride metrics existed; with
    // them (the default) the solver controls eight more states
    ok(
        &fmu,
        fmu.set_boolean(&[common::vr("ride_metrics")], &[0]),
        "ride_metrics",
    );
    for &(n, v) in sc.reals {
        fmu.set(n, v);
    }
    for &(n, v) in sc.ints {
        fmu.set_int(n, v);
    }
    for &(n, v) in sc.bools {
        let s = fmu.set_boolean(&[common::vr(n)], &[v as i32]);
        ok(&fmu, s, n);
    }
    initialize_with(&fmu, sc.tol, Some(100.0));
    fmu
}

fn step(fmu: &Fmu, t: f64, h: f64) {
    ok(fmu, fmu.do_step(t, h), &format!("fmi2DoStep({t}, {h})"));
}

fn run(sc: &Scenario) -> Trace {
    let fmu = instance(sc);
    let since_13 = sc.name.starts_with("ride_") || sc.name.starts_with("contact_");
    let mut tr = Trace::new(since_13);
    tr.sample(&fmu);
    match sc.drive {
        Drive::Grid { h, n } => {
            for i in 0..n {
                step(&fmu, i as f64 * h, h);
                tr.sample(&fmu);
            }
        }
        Drive::Irregular { sizes, t_end } => {
            let mut t = 0.0;
            let mut k = 0;
            while t < t_end {
                let h = sizes[k % sizes.len()];
                step(&fmu, t, h);
                t += h;
                k += 1;
                tr.sample(&fmu);
            }
        }
        Drive::Inputs { h, n } => {
            let road: Vec<_> = ["road_in_fl", "road_in_fr", "road_in_rl", "road_in_rr"]
                .map(common::vr)
                .to_vec();
            let act: Vec<_> = ["f_act_fl", "f_act_fr", "f_act_rl", "f_act_rr"]
                .map(common::vr)
                .to_vec();
            for i in 0..n {
                let t = i as f64 * h;
                let z: Vec<f64> = (0..4)
                    .map(|j| 0.03 * (7.0 * t + j as f64).sin() + 0.01 * ((i / 37 + j) % 2) as f64)
                    .collect();
                ok(&fmu, fmu.set_real(&road, &z), "road inputs");
                let f: Vec<f64> = (0..4).map(|j| 200.0 * (3.0 * t - j as f64).cos()).collect();
                ok(&fmu, fmu.set_real(&act, &f), "actuator inputs");
                if i % 3 == 0 {
                    let dz: Vec<f64> = (0..4).map(|j| 0.21 * (7.0 * t + j as f64).cos()).collect();
                    let s = fmu.set_input_derivatives(&road, &[1; 4], &dz);
                    ok(&fmu, s, "road input derivatives");
                }
                step(&fmu, t, h);
                tr.sample(&fmu);
            }
        }
        Drive::Kicks { h, n } => {
            let act = common::vr("f_act_fl");
            for i in 0..n {
                if i % 250 == 0 {
                    let f = if (i / 250) % 2 == 0 { 500.0 } else { 0.0 };
                    ok(&fmu, fmu.set_real(&[act], &[f]), "f_act_fl");
                }
                step(&fmu, i as f64 * h, h);
                tr.sample(&fmu);
            }
        }
        Drive::Rollback { h, n } => {
            let mut state: FmuState = std::ptr::null_mut();
            let half = n / 2;
            for i in 0..n {
                if i == half {
                    ok(&fmu, fmu.get_fmu_state(&mut state), "fmi2GetFMUstate");
                }
                step(&fmu, i as f64 * h, h);
                tr.sample(&fmu);
            }
            // back to the middle, and the second half again
            ok(&fmu, fmu.set_fmu_state(state), "fmi2SetFMUstate");
            tr.sample(&fmu);
            for i in half..n {
                step(&fmu, i as f64 * h, h);
                tr.sample(&fmu);
            }
            // through a serialized copy, and the second half once more
            let bytes = fmu.serialize(state).expect("fmi2SerializeFMUstate");
            let mut copy: FmuState = std::ptr::null_mut();
            ok(
                &fmu,
                fmu.deserialize(&bytes, &mut copy),
                "fmi2DeSerializeFMUstate",
            );
            ok(&fmu, fmu.set_fmu_state(copy), "fmi2SetFMUstate(copy)");
            tr.sample(&fmu);
            for i in half..n {
                step(&fmu, i as f64 * h, h);
                tr.sample(&fmu);
            }
            ok(&fmu, fmu.free_fmu_state(&mut state), "fmi2FreeFMUstate");
            ok(
                &fmu,
                fmu.free_fmu_state(&mut copy),
                "fmi2FreeFMUstate(copy)",
            );
        }
    }
    tr
}

const SHORT: &[(&str, f64)] = &[("stats_t_start", 1.0)];

fn scenarios() -> Vec<Scenario> {
    let grid = |h: f64, t: f64| Drive::Grid {
        h,
        n: (t / h).round() as usize,
    };
    let sc = |name, tol, reals, ints, bools, drive| Scenario {
        name,
        tol,
        reals,
        ints,
        bools,
        drive,
    };
    vec![
        sc("default_1ms_tol1e-6", 1e-6, &[], &[], &[], grid(1e-3, 20.0)),
        sc("default_20s_tol1e-6", 1e-6, &[], &[], &[], grid(20.0, 20.0)),
        sc("default_1ms_tol1e-8", 1e-8, &[], &[], &[], grid(1e-3, 20.0)),
        sc("default_20s_tol1e-8", 1e-8, &[], &[], &[], grid(20.0, 20.0)),
        sc(
            "default_10ms_tol1e-4",
            1e-4,
            &[],
            &[],
            &[],
            grid(1e-2, 20.0),
        ),
        sc(
            "default_1ms_tol1e-10",
            1e-10,
            SHORT,
            &[],
            &[],
            grid(1e-3, 3.0),
        ),
        sc(
            "alpha90_beta45_sigma2",
            1e-6,
            &[("road_alpha", 90.0), ("road_beta", 45.0), ("sigma", 2.0)],
            &[],
            &[],
            grid(1e-3, 20.0),
        ),
        sc(
            "alpha0_beta0_sigma0",
            1e-6,
            &[("road_alpha", 0.0), ("road_beta", 0.0), ("sigma", 0.0)],
            &[],
            &[],
            grid(2e-3, 20.0),
        ),
        sc(
            "alpha180_beta90_sigma1_20s",
            1e-7,
            &[("road_alpha", 180.0), ("road_beta", 90.0), ("sigma", 1.0)],
            &[],
            &[],
            grid(20.0, 20.0),
        ),
        sc(
            "initial_state",
            1e-6,
            &[
                ("z_s_0", 0.01),
                ("phi_0", 0.05),
                ("theta_0", -0.03),
                ("z_u_rl_0", 0.004),
                ("dz_s_0", -0.2),
                ("dphi_0", 0.3),
                ("dz_u_fr_0", 0.5),
                ("stats_t_start", 0.0),
            ],
            &[],
            &[],
            grid(1e-3, 3.0),
        ),
        sc(
            "rk4",
            1e-6,
            &[("rk4_step", 2.5e-4), ("stats_t_start", 1.0)],
            &[("solver", 1)],
            &[],
            grid(1e-3, 3.0),
        ),
        sc(
            "rk4_coarse_grid",
            1e-6,
            &[("rk4_step", 1e-4), ("stats_t_start", 0.5)],
            &[("solver", 1)],
            &[],
            grid(0.037, 3.0),
        ),
        sc(
            "no_damper_events",
            1e-6,
            SHORT,
            &[],
            &[("damper_events", false)],
            grid(1e-3, 3.0),
        ),
        sc(
            "sqrt_substitution",
            1e-6,
            &[("stats_t_start", 1.0), ("road_alpha", 30.0)],
            &[],
            &[("sqrt_substitution", true)],
            grid(1e-3, 4.0),
        ),
        sc(
            "sqrt_substitution_20s",
            1e-8,
            &[],
            &[],
            &[("sqrt_substitution", true)],
            grid(20.0, 20.0),
        ),
        sc(
            "no_look_ahead",
            1e-6,
            SHORT,
            &[],
            &[("look_ahead", false)],
            grid(1e-3, 3.0),
        ),
        sc(
            "irregular_steps",
            1e-6,
            SHORT,
            &[],
            &[],
            Drive::Irregular {
                sizes: &[7e-4, 3.1e-3, 1e-5, 0.05, 1.3e-3],
                t_end: 4.0,
            },
        ),
        sc(
            "external_road_inputs",
            1e-6,
            &[("stats_t_start", 0.5)],
            &[("road_mode", 0)],
            &[],
            Drive::Inputs { h: 2e-3, n: 1500 },
        ),
        sc(
            "actuator_kicks",
            1e-6,
            SHORT,
            &[],
            &[],
            Drive::Kicks { h: 1e-3, n: 3000 },
        ),
        sc(
            "rollback_and_serialize",
            1e-6,
            SHORT,
            &[],
            &[],
            Drive::Rollback { h: 1e-3, n: 3000 },
        ),
        sc(
            "stiff_car",
            1e-6,
            &[
                ("k_tire_front", 4e5),
                ("c_nl_rear", 900.0),
                ("c_asym_front", -300.0),
                ("stats_t_start", 1.0),
            ],
            &[],
            &[],
            grid(1e-3, 3.0),
        ),
        // written with issue 13: the ride metrics (their default) and the
        // unilateral tire
        sc("ride_1ms_tol1e-6", 1e-6, &[], &[], RIDE, grid(1e-3, 20.0)),
        sc("ride_20s_tol1e-8", 1e-8, &[], &[], RIDE, grid(20.0, 20.0)),
        sc(
            "contact_1ms_tol1e-6",
            1e-6,
            &[],
            CONTACT,
            &[],
            grid(1e-3, 20.0),
        ),
        sc(
            "contact_20s_tol1e-8",
            1e-8,
            &[],
            CONTACT,
            RIDE,
            grid(20.0, 20.0),
        ),
        sc(
            "contact_a90_irregular",
            1e-7,
            &[("road_alpha", 90.0), ("stats_t_start", 1.0)],
            CONTACT,
            RIDE,
            Drive::Irregular {
                sizes: &[1e-3, 7.3e-3, 2.5e-4, 0.05],
                t_end: 4.0,
            },
        ),
        sc(
            "contact_external_road",
            1e-6,
            SHORT,
            &[("road_mode", 0), ("tire_contact", 1)],
            RIDE,
            Drive::Inputs { h: 1e-3, n: 3000 },
        ),
        sc(
            "contact_rollback_and_serialize",
            1e-6,
            SHORT,
            CONTACT,
            RIDE,
            Drive::Rollback { h: 1e-3, n: 3000 },
        ),
    ]
}

const RIDE: &[(&str, bool)] = &[("ride_metrics", true)];
const CONTACT: &[(&str, i32)] = &[("tire_contact", 1)];

fn read_golden() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(GOLDEN).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| (l.split(' ').next().unwrap().to_string(), l.to_string()))
        .collect()
}

/// Every scenario's outputs are those of the golden file, to the bit.
#[test]
fn outputs_are_bit_identical_to_the_golden_file() {
    let lines: Vec<(&str, String)> = std::thread::scope(|s| {
        let handles: Vec<_> = scenarios()
            .into_iter()
            .map(|sc| {
                s.spawn(move || {
                    let tr = run(&sc);
                    if let (Some(dir), Some(d)) = (std::env::var_os("FULLCAR_DUMP"), &tr.dump) {
                        let path = std::path::Path::new(&dir).join(format!("{}.f64", sc.name));
                        std::fs::write(path, d).expect("write the dump");
                    }
                    (sc.name, tr.line(sc.name))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    if std::env::var_os("FULLCAR_BLESS").is_some() {
        let mut text =
            String::from("# scenario hash points last-values: see tests/bit_identity.rs\n");
        for (_, l) in &lines {
            writeln!(text, "{l}").unwrap();
        }
        std::fs::write(GOLDEN, text).expect("write the golden file");
        return;
    }
    let golden = read_golden();
    let changed: Vec<String> = lines
        .iter()
        .filter(|(name, l)| golden.get(*name) != Some(l))
        .map(|(name, l)| {
            format!(
                "{name}\n  now:    {l}\n  golden: {}",
                golden.get(*name).map_or("(none)", |s| s)
            )
        })
        .collect();
    assert!(
        changed.is_empty(),
        "outputs differ from tests/golden/bit_identity.txt:\n{}",
        changed.join("\n")
    );
}
