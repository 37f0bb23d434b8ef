//! Small helpers on top of [`Fmu`] shared by the robustness, fuzz, memory and
//! panic tests (and the valgrind driver): the normal call sequence, runs,
//! bit-exact snapshots of every variable, error expectations, and the
//! process's resident memory.

use super::*;

/// The default communication step of these tests (and of DefaultExperiment).
pub const H: f64 = 1e-3;

/// Value references of every variable of a type ("Real", "Integer", "Boolean"),
/// optionally only those of one causality ("Output", "Parameter", "Input", ...).
pub fn vrs_of(ty: &str, causality: Option<&str>) -> Vec<Vr> {
    fullcar::fmi::VARS
        .iter()
        .enumerate()
        .filter(|(_, v)| format!("{:?}", v.ty) == ty)
        .filter(|(_, v)| causality.is_none_or(|c| format!("{:?}", v.causality) == c))
        .map(|(i, _)| i as Vr)
        .collect()
}

pub fn name_of(vr: Vr) -> &'static str {
    fullcar::fmi::VARS[vr as usize].name
}

#[track_caller]
pub fn ok(fmu: &Fmu, status: Status, what: &str) {
    assert_eq!(
        status,
        OK,
        "{what} did not return fmi2OK; log: {:#?}",
        fmu.sink().messages()
    );
}

/// Clears the log, makes the call, and asserts fmi2Error plus an error message
/// (status fmi2Error, category logStatusError) that mentions every word.
#[track_caller]
pub fn expect_error(fmu: &Fmu, words: &[&str], call: impl FnOnce() -> Status) -> LogMsg {
    fmu.sink().clear();
    let status = call();
    let msgs = fmu.sink().take();
    assert_eq!(
        status, ERROR,
        "expected fmi2Error (3) with a message mentioning {words:?}; log: {msgs:#?}"
    );
    msgs.iter()
        .find(|m| m.status == ERROR && m.category == "logStatusError" && m.mentions(words))
        .cloned()
        .unwrap_or_else(|| {
            panic!("no fmi2Error message mentioning all of {words:?}; log: {msgs:#?}")
        })
}

/// SetupExperiment(tolerance, 0, stop), Enter and Exit InitializationMode.
#[track_caller]
pub fn initialize_with(fmu: &Fmu, tolerance: f64, stop: Option<f64>) {
    ok(
        fmu,
        fmu.setup_experiment(Some(tolerance), 0.0, stop),
        "fmi2SetupExperiment",
    );
    ok(fmu, fmu.enter_init(), "fmi2EnterInitializationMode");
    ok(fmu, fmu.exit_init(), "fmi2ExitInitializationMode");
}

/// SetupExperiment(tol 1e-6, 0..20), Enter and Exit InitializationMode.
#[track_caller]
pub fn initialize(fmu: &Fmu) {
    initialize_with(fmu, 1e-6, Some(20.0));
}

/// `n` doSteps of `h` from `t0` (points computed as t0 + i h); returns the time reached.
#[track_caller]
pub fn run_h(fmu: &Fmu, t0: f64, h: f64, n: usize) -> f64 {
    for i in 0..n {
        let t = t0 + i as f64 * h;
        ok(fmu, fmu.do_step(t, h), &format!("fmi2DoStep({t}, {h})"));
    }
    t0 + n as f64 * h
}

/// `n` doSteps of [`H`] from `t0`; returns the time reached.
#[track_caller]
pub fn run(fmu: &Fmu, t0: f64, n: usize) -> f64 {
    run_h(fmu, t0, H, n)
}

/// Every Real, Integer and Boolean variable, as bits (for bit-for-bit comparison).
#[track_caller]
pub fn all_values(fmu: &Fmu) -> Vec<(&'static str, u64)> {
    let mut out = Vec::new();
    let reals = vrs_of("Real", None);
    let (s, r) = fmu.get_real(&reals);
    ok(fmu, s, "fmi2GetReal(all Reals)");
    out.extend(reals.iter().zip(r).map(|(&v, x)| (name_of(v), x.to_bits())));
    let ints = vrs_of("Integer", None);
    let (s, i) = fmu.get_integer(&ints);
    ok(fmu, s, "fmi2GetInteger(all Integers)");
    out.extend(ints.iter().zip(i).map(|(&v, x)| (name_of(v), x as u64)));
    let bools = vrs_of("Boolean", None);
    let (s, b) = fmu.get_boolean(&bools);
    ok(fmu, s, "fmi2GetBoolean(all Booleans)");
    out.extend(bools.iter().zip(b).map(|(&v, x)| (name_of(v), x as u64)));
    out
}

#[track_caller]
pub fn assert_same(a: &[(&str, u64)], b: &[(&str, u64)], what: &str) {
    assert_eq!(a.len(), b.len());
    let diff: Vec<_> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, y)| {
            format!(
                "{}: {:?} vs {:?}",
                x.0,
                f64::from_bits(x.1),
                f64::from_bits(y.1)
            )
        })
        .collect();
    assert!(diff.is_empty(), "{what}: not bit-identical: {diff:#?}");
}

/// Every Real variable whose value is NaN (to check that no fmi2OK call returns one).
pub fn nan_reals(fmu: &Fmu) -> (Status, Vec<&'static str>) {
    let reals = vrs_of("Real", None);
    let (s, r) = fmu.get_real(&reals);
    let nan = reals
        .iter()
        .zip(r)
        .filter(|(_, x)| x.is_nan())
        .map(|(&v, _)| name_of(v))
        .collect();
    (s, nan)
}

/// Resident set size of this process in KiB (VmRSS of /proc/self/status).
pub fn vm_rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("a VmRSS line in /proc/self/status")
}
