//! Memory stays flat (issue 5, item 4): 10 000 instantiate/free cycles, and a
//! long run with many FMU-state get/free (and serialize/deserialize) pairs,
//! measured as the process's resident set size (VmRSS of /proc/self/status)
//! before and after, with a small slack for the allocator. The figures are
//! printed (`--nocapture`). A test binary of its own, so that no other test
//! allocates meanwhile; the two tests here take turns.
//!
//! Run: `cargo test --release --test memory -- --nocapture`. `tools/valgrind.sh`
//! checks the same for leaks byte by byte.

mod common;

use common::helpers::*;
use common::*;
use std::sync::Mutex;

/// The two tests must not run at the same time: each measures the whole process.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Growth allowed for the allocator's own bookkeeping. A leaked instance is several KiB,
/// so a leak per cycle would show as tens of MiB.
const SLACK_KIB: u64 = 1024;

/// One life of an instance: instantiate, set, initialize, step, an FMU state that is never
/// freed by the master (fmi2FreeInstance must free it), an error or two, free.
fn life(k: usize) {
    let fmu = Fmu::new(&format!("cycle {k}"));
    fmu.set("sigma", 0.5 + (k % 7) as f64 * 0.1);
    initialize(&fmu);
    run(&fmu, 0.0, 5);
    let mut s: FmuState = std::ptr::null_mut();
    ok(&fmu, fmu.get_fmu_state(&mut s), "fmi2GetFMUstate");
    let blob = fmu.serialize(s).expect("serialize");
    let mut d: FmuState = std::ptr::null_mut();
    ok(
        &fmu,
        fmu.deserialize(&blob, &mut d),
        "fmi2DeSerializeFMUstate",
    );
    assert_eq!(fmu.do_step(0.0, H), ERROR, "a refused step");
    assert_eq!(
        fmu.deserialize(&blob[..10], &mut d),
        ERROR,
        "a refused blob"
    );
    fmu.sink().clear();
}

#[test]
fn ten_thousand_instantiate_free_cycles_keep_memory_flat() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for k in 0..500 {
        life(k);
    }
    let before = vm_rss_kib();
    let mut samples = Vec::new();
    for k in 0..10_000 {
        life(k);
        if k % 2500 == 2499 {
            samples.push(vm_rss_kib());
        }
    }
    let after = vm_rss_kib();
    println!(
        "10000 instantiate/free cycles: VmRSS {before} KiB before, {after} KiB after \
         ({:+} KiB; every 2500 cycles: {samples:?} KiB)",
        after as i64 - before as i64
    );
    assert!(
        after <= before + SLACK_KIB,
        "memory grew by {} KiB over 10000 cycles (slack {SLACK_KIB} KiB)",
        after - before
    );
}

#[test]
fn many_fmu_state_pairs_in_a_long_run_keep_memory_flat() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let fmu = Fmu::new("states");
    fmu.set("road_alpha", 40.0);
    fmu.set("stats_t_start", 1.0);
    initialize(&fmu);
    let mut kept: FmuState = std::ptr::null_mut();
    let mut pairs = 0u64;
    let mut step = |t: f64, pairs: &mut u64| {
        ok(&fmu, fmu.do_step(t, H), "fmi2DoStep");
        for _ in 0..4 {
            let mut s: FmuState = std::ptr::null_mut();
            ok(&fmu, fmu.get_fmu_state(&mut s), "fmi2GetFMUstate");
            ok(&fmu, fmu.free_fmu_state(&mut s), "fmi2FreeFMUstate");
            *pairs += 1;
        }
        // a state updated in place, a serialized and deserialized one
        ok(
            &fmu,
            fmu.get_fmu_state(&mut kept),
            "fmi2GetFMUstate (in place)",
        );
        let blob = fmu.serialize(kept).expect("serialize");
        let mut d: FmuState = std::ptr::null_mut();
        ok(
            &fmu,
            fmu.deserialize(&blob, &mut d),
            "fmi2DeSerializeFMUstate",
        );
        ok(&fmu, fmu.set_fmu_state(d), "fmi2SetFMUstate");
        ok(&fmu, fmu.free_fmu_state(&mut d), "fmi2FreeFMUstate");
        *pairs += 1;
    };
    // warm-up: 2 s
    for i in 0..2000 {
        step(i as f64 * H, &mut pairs);
    }
    let before = vm_rss_kib();
    let mut samples = Vec::new();
    // 18 s more, to the stop time
    for i in 2000..20_000 {
        step(i as f64 * H, &mut pairs);
        if i % 4500 == 4499 {
            samples.push(vm_rss_kib());
        }
    }
    let after = vm_rss_kib();
    ok(&fmu, fmu.free_fmu_state(&mut kept), "fmi2FreeFMUstate");
    println!(
        "20 s run with {pairs} FMU-state get/free pairs (and 20000 serialize/deserialize): \
         VmRSS {before} KiB after 2 s, {after} KiB at 20 s ({:+} KiB; samples {samples:?} KiB)",
        after as i64 - before as i64
    );
    assert!(
        after <= before + SLACK_KIB,
        "memory grew by {} KiB over 18 s of FMU-state pairs (slack {SLACK_KIB} KiB)",
        after - before
    );
}
