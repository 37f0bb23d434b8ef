//! Runs FullCar natively (no FMI) and writes every output at every
//! communication point to a CSV, for comparison with FMU runs; the
//! parameters computed at the start (the linear modes) go to stderr.
//!
//! cargo run --release --example native_run -- --out out/native.csv \
//!     [--tol 1e-6] [--t-end 20] [--step 0.001] [--set name=value ...]

use fullcar::fmi::{Access, Snapshot, VARS};
use fullcar::sim::{Config, Sim};
use std::io::Write;

fn main() {
    if let Err(e) = run() {
        eprintln!("native_run: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let mut out = String::from("out/native.csv");
    let (mut t_end, mut step) = (20.0, 1e-3);
    let mut cfg = Config::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--out" => out = val()?,
            "--tol" => cfg.tolerance = num(&val()?)?,
            "--t-end" => t_end = num(&val()?)?,
            "--step" => step = num(&val()?)?,
            "--set" => {
                let kv = val()?;
                let (k, v) = kv
                    .split_once('=')
                    .ok_or(format!("--set {kv}: want name=value"))?;
                fullcar::fmi::set_parameter(&mut cfg, k, num(v)?).map_err(|e| e.to_string())?;
            }
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    let outputs: Vec<_> = VARS
        .iter()
        .filter_map(|v| match v.access {
            Access::Output(get) => Some((v.name, get)),
            _ => None,
        })
        .collect();
    let mut sim = Sim::new(cfg);
    sim.start(0.0).map_err(|e| e.to_string())?;
    let at_start = Snapshot::of(&sim);
    let computed: Vec<String> = VARS
        .iter()
        .filter_map(|v| match v.access {
            Access::CalculatedAtStart(get) => {
                let x = get(&at_start);
                Some(match v.ty {
                    fmi_export::VarType::Integer => format!("{} = {x}", v.name),
                    _ => format!("{} = {x:.6}", v.name),
                })
            }
            _ => None,
        })
        .collect();
    if !computed.is_empty() {
        eprintln!("native_run: computed at the start: {}", computed.join(", "));
    }
    if let Some(dir) = std::path::Path::new(&out).parent() {
        std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    }
    let file = std::fs::File::create(&out).map_err(|e| format!("{out}: {e}"))?;
    let mut w = std::io::BufWriter::new(file);
    let names: Vec<_> = outputs.iter().map(|(n, _)| *n).collect();
    writeln!(w, "time,{}", names.join(",")).map_err(|e| e.to_string())?;
    let n = (t_end / step).round() as u64;
    let clock = std::time::Instant::now();
    let mut rows = Vec::with_capacity(n as usize + 1);
    for k in 0..=n {
        if k > 0 {
            sim.advance(k as f64 * step).map_err(|e| e.to_string())?;
        }
        rows.push(Snapshot::of(&sim));
    }
    let elapsed = clock.elapsed();
    for s in &rows {
        write!(w, "{:?}", s.t).map_err(|e| e.to_string())?;
        for (_, get) in &outputs {
            write!(w, ",{:?}", get(s)).map_err(|e| e.to_string())?;
        }
        writeln!(w).map_err(|e| e.to_string())?;
    }
    let c = sim.counters();
    eprintln!(
        "native_run: {t_end} s in {n} steps of {step} s: {:.3} ms ({} accepted, {} rejected, {} rhs)",
        elapsed.as_secs_f64() * 1e3,
        c.accepted,
        c.rejected,
        c.nfev
    );
    Ok(())
}

fn num(s: &str) -> Result<f64, String> {
    s.parse().map_err(|_| format!("not a number: {s}"))
}
