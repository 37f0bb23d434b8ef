//! Panic safety (issue 5, item 3), with the test-only cargo feature
//! `panic-probe`: an instance named "panic-probe" panics inside fmi2DoStep.
//! The panic must be caught at the C boundary: fmi2DoStep returns fmi2Fatal,
//! the host process survives, a log message names the function, and the other
//! instances of the process go on as if nothing had happened.
//!
//! Run: `cargo test --release --features panic-probe --test panic_probe`.

#![cfg(feature = "panic-probe")]

mod common;

use common::helpers::*;
use common::*;

/// The bystander's run without the panicking neighbour: the same calls (300 steps, then 700
/// from the time reached, so that the communication points are the same to the last bit).
fn lone_run() -> Vec<(&'static str, u64)> {
    let fmu = Fmu::new("lone");
    fmu.set("sigma", 0.5);
    initialize(&fmu);
    let t = run(&fmu, 0.0, 300);
    run(&fmu, t, 700);
    all_values(&fmu)
}

#[test]
fn panic_in_do_step_is_fatal_and_contained() {
    let bystander = Fmu::new("bystander");
    bystander.set("sigma", 0.5);
    initialize(&bystander);
    let t = run(&bystander, 0.0, 300);

    let probe = Fmu::new("panic-probe");
    initialize(&probe);
    probe.sink().clear();
    let s = probe.do_step(0.0, H);
    let msgs = probe.sink().take();
    assert_eq!(
        s, FATAL,
        "fmi2DoStep of the panic-probe instance must return fmi2Fatal (4); log: {msgs:#?}"
    );
    // the host survived (we are here), and the log names the function
    assert!(
        msgs.iter()
            .any(|m| m.status == FATAL && m.mentions(&["fmi2DoStep"])),
        "a fmi2Fatal message naming fmi2DoStep: {msgs:#?}"
    );
    // the broken instance refuses to go on, without crashing
    let again = probe.do_step(0.0, H);
    assert!(
        again == ERROR || again == FATAL,
        "a second doStep after the panic: {again}"
    );
    let (s, v) = probe.get_real(&[vr("z_s")]);
    assert!(
        s != OK || v[0].is_finite(),
        "GetReal after the panic: {s} {v:?}"
    );

    // the other instance goes on as if nothing happened: bit-identical to a lone run
    run(&bystander, t, 700);
    assert_same(
        &all_values(&bystander),
        &lone_run(),
        "the bystander vs a lone run",
    );
    // and new instances work
    let fresh = Fmu::new("fresh");
    initialize(&fresh);
    run(&fresh, 0.0, 10);
    drop(probe); // fmi2FreeInstance after the panic
    let after = Fmu::new("after");
    initialize(&after);
    run(&after, 0.0, 10);
}

/// Panics on several threads at once are each caught; the threads' other instances finish.
#[test]
fn panics_on_several_threads_are_each_caught() {
    let handles: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || {
                let probe = Fmu::new("panic-probe");
                initialize(&probe);
                let s = probe.do_step(0.0, H);
                let good = Fmu::new(&format!("good-{k}"));
                initialize(&good);
                run(&good, 0.0, 200);
                (s, good.real("z_s").is_finite())
            })
        })
        .collect();
    for h in handles {
        let (s, finite) = h.join().expect("a thread died");
        assert_eq!(s, FATAL);
        assert!(finite);
    }
}

/// The same probe in fmi3DoStep: fmi3Fatal, a message with that status at the
/// instance's logMessage callback, no unwind into the importer; the instance
/// refuses to go on and can be freed; the other FMI 3.0 instances run on.
#[test]
fn panic_in_fmi3_do_step_is_fatal_and_contained() {
    use common::fmi3::*;
    let bystander = Fmu3::cs("bystander3");
    bystander.initialize();
    let t = bystander.run_h(0.0, H, 100);

    let probe = Fmu3::cs("panic-probe");
    probe.initialize();
    probe.sink().clear();
    let (s, _) = probe.do_step(0.0, H);
    let msgs = probe.sink().take();
    assert_eq!(
        s, FATAL,
        "fmi3DoStep of the panic-probe instance: fmi3Fatal (4); {msgs:#?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.status == FATAL && m.mentions(&["fmi3DoStep", "panic-probe"])),
        "an fmi3Fatal message naming fmi3DoStep: {msgs:#?}"
    );
    let (again, _) = probe.do_step(0.0, H);
    assert!(
        again == ERROR || again == FATAL,
        "a second fmi3DoStep: {again}"
    );
    let (s, v) = probe.get_f64(&[vr("z_s")]);
    assert!(
        s != OK || v[0].is_finite(),
        "fmi3GetFloat64 after the panic: {s} {v:?}"
    );
    drop(probe); // fmi3FreeInstance after the panic

    bystander.run_h(t, H, 100);
    let lone = Fmu3::cs("lone3");
    lone.initialize();
    let t = lone.run_h(0.0, H, 100);
    lone.run_h(t, H, 100);
    assert_eq!(bystander.real("z_s").to_bits(), lone.real("z_s").to_bits());
    assert!(stray3().lock().unwrap().is_empty());
}
