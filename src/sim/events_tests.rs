//! Unit tests of the state-event mechanism ([`super::events::Indicators`]).
//!
//! A synthetic system with indicators of known roots: y' = (cos t, -sin t,
//! 1, 2) from y(0) = (0, 1, -0.37, -0.74), so that g = y is (sin t, cos t,
//! t - 0.37, 2 (t - 0.37)), with roots at pi, pi/2 and 0.37 (twice).

use super::events::Indicators;
use crate::solver::{newton_root, quartic, Dopri5, Rhs, StepEnd};
use sim_base::blob::{BlobError, Reader, Writer};
use std::f64::consts::{FRAC_PI_2, PI};

struct Clock;

impl Rhs<4> for Clock {
    fn rhs(&self, t: f64, _y: &[f64; 4], dy: &mut [f64; 4]) {
        *dy = [t.cos(), -t.sin(), 1.0, 2.0];
    }
}

fn exact(t: f64) -> [f64; 4] {
    [t.sin(), t.cos(), t - 0.37, 2.0 * (t - 0.37)]
}

/// The root of g_j = y_j in the last step of `ode`, in its normalised time,
/// from its dense output (as the damper reversals find theirs).
fn dense_root(ode: &Dopri5<4>, ind: &Indicators<4>, j: usize) -> f64 {
    let (t0, h) = ode.last_step();
    let c = ode.dense_poly(j);
    let s_tol = 4.0 * f64::EPSILON * (t0 + h).abs().max(1.0) / h;
    newton_root(|s| quartic(&c, s), 0.0, 1.0, !ind.sign[j], s_tol)
}

/// A solver that accepts any step, at (t, y).
fn forced(t: f64, y: [f64; 4]) -> Dopri5<4> {
    let mut ode = Dopri5::new(1e6, [1e6; 4], [1.0; 4]);
    ode.restart(t, y);
    ode
}

/// The largest error of component `j`'s dense output over the last step.
fn dense_error(ode: &Dopri5<4>, j: usize) -> f64 {
    let (t0, h) = ode.last_step();
    (0..=1000)
        .map(|k| {
            let t = t0 + h * k as f64 / 1000.0;
            (ode.dense_component(j, t) - exact(t)[j]).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn indicators_find_each_root_in_turn_to_the_solver_accuracy() {
    let tol = 1e-10;
    let mut ode = Dopri5::new(tol, [tol; 4], [1.0; 4]);
    ode.restart(0.0, exact(0.0));
    let mut ind = Indicators::of(ode.y());
    let mut found = Vec::new();
    loop {
        let end = ode.step(&Clock, 4.0).unwrap().end;
        let g = *ode.y();
        if let Some((t, which)) =
            ind.first_root(&ode, &g, &[false; 4], |j| dense_root(&ode, &ind, j))
        {
            found.push((t, which));
        }
        ind.update([false; 4], &g);
        if end == StepEnd::OnLimit {
            break;
        }
    }
    let want = [
        (0.37, [false, false, true, true]),
        (FRAC_PI_2, [false, true, false, false]),
        (PI, [true, false, false, false]),
    ];
    assert_eq!(found.len(), want.len(), "roots found: {found:?}");
    for ((t, which), (t_want, which_want)) in found.iter().zip(want) {
        assert_eq!(*which, which_want, "at t = {t}");
        let err = (t - t_want).abs();
        assert!(
            err < 1e-9,
            "root {t} for {t_want}: error {err:e} at tol {tol:e}"
        );
    }
}

#[test]
fn first_root_is_the_earliest_of_the_indicators_that_changed_sign() {
    // one long step over [0.3, 1.7]: roots 0.37 (g2, g3) and pi/2 (g1)
    let mut ode = forced(0.3, exact(0.3));
    let ind = Indicators::of(ode.y());
    ode.step_to(&Clock, 1.7).unwrap();
    let g = *ode.y();
    let (t, which) = ind
        .first_root(&ode, &g, &[false; 4], |j| dense_root(&ode, &ind, j))
        .expect("a root in [0.3, 1.7]");
    assert_eq!(which, [false, false, true, true], "at t = {t}");
    // g2 and g3 are linear, integrated exactly: their roots to round-off
    assert!((t - 0.37).abs() < 1e-14, "first root {t}, want 0.37");

    // one long step over [1.5, 3.3]: roots pi/2 (g1) and pi (g0); the
    // first to the accuracy of this step's dense output
    let mut ode = forced(1.5, exact(1.5));
    let ind = Indicators::of(ode.y());
    ode.step_to(&Clock, 3.3).unwrap();
    let g = *ode.y();
    let (t, which) = ind
        .first_root(&ode, &g, &[false; 4], |j| dense_root(&ode, &ind, j))
        .expect("a root in [1.5, 3.3]");
    assert_eq!(which, [false, true, false, false], "at t = {t}");
    // |g1'| = sin t is near 1 at the root: the root errs by about the value
    let bound = 2.0 * dense_error(&ode, 1);
    let err = (t - FRAC_PI_2).abs();
    assert!(
        err <= bound && bound < 1e-2,
        "first root {t}: error {err:e}, dense-output error bound {bound:e}"
    );
}

#[test]
fn first_root_reports_every_indicator_within_round_off_of_the_first() {
    // g2 = t - 0.37 and g3 = 2 (t - 0.37) share their root; a synthetic
    // g0 root 1e-12 h later also counts, one 1e-6 h later does not
    let mut ode = forced(0.3, exact(0.3));
    ode.step_to(&Clock, 0.5).unwrap();
    let g = *ode.y();
    let s2 = 0.35;
    for (offset, with_g0) in [(1e-12, true), (1e-6, false)] {
        let mut ind = Indicators::of(&exact(0.3));
        ind.sign[0] = !ind.sign[0]; // g0 on record with the other sign
        let (t, which) = ind
            .first_root(&ode, &g, &[false; 4], |j| match j {
                0 => s2 + offset,
                2 | 3 => dense_root(&ode, &ind, j),
                _ => unreachable!("g{j} has not changed sign"),
            })
            .expect("a root in [0.3, 0.5]");
        assert!((t - 0.37).abs() < 1e-14, "first root {t}");
        assert_eq!(which, [with_g0, false, true, true], "g0 {offset:e} later");
    }
}

#[test]
fn first_root_ignores_the_indicators_in_skip() {
    let mut ode = forced(0.3, exact(0.3));
    let mut ind = Indicators::of(ode.y());
    ode.step_to(&Clock, 1.7).unwrap();
    let g = *ode.y();
    let root = |ind: &Indicators<4>, j| dense_root(&ode, ind, j);
    // skipped by the caller: g2 and g3 (0.37), then g1 (pi/2) too
    let skip = [false, false, true, true];
    let (t, which) = ind
        .first_root(&ode, &g, &skip, |j| root(&ind, j))
        .expect("pi/2");
    assert_eq!(which, [false, true, false, false], "at t = {t}");
    let (err, bound) = ((t - FRAC_PI_2).abs(), 2.0 * dense_error(&ode, 1));
    assert!(
        err <= bound,
        "root {t} for pi/2: error {err:e}, bound {bound:e}"
    );
    let all = [false, true, true, true];
    let none = ind.first_root(&ode, &g, &all, |j| root(&ind, j));
    assert_eq!(none, None, "every crossing indicator skipped");
    // skipped on record (fresh at the last update): the same
    ind.skip = [false, false, true, true];
    let (_, which) = ind
        .first_root(&ode, &g, &[false; 4], |j| root(&ind, j))
        .expect("pi/2");
    assert_eq!(which, [false, true, false, false]);
}

#[test]
fn first_root_ignores_a_root_within_round_off_of_the_step_ends() {
    // from t0 = 0.37 - d (g2 = -d) to t0 + 0.13: h = 0.13 and the round-off
    // band 1e-9 h + 4e-12 (1 + |t|) is 1.4e-10 wide at either end
    for (d, inside) in [(0.0, false), (1e-11, false), (1e-9, true), (1e-3, true)] {
        let t0 = 0.37 - d;
        let mut y = exact(0.37);
        y[2] = -d;
        y[3] = -2.0 * d;
        let mut ode = forced(t0, y);
        let mut ind = Indicators::of(&y);
        ind.sign[2] = false; // recorded before the root, as on a landing
        ind.sign[3] = false;
        ode.step_to(&Clock, t0 + 0.13).unwrap();
        let g = *ode.y();
        let found = ind.first_root(&ode, &g, &[false; 4], |j| dense_root(&ode, &ind, j));
        match found {
            Some((t, which)) => {
                assert!(inside, "d = {d:e}: root at t0 + {:e} reported", t - t0);
                assert_eq!(which, [false, false, true, true]);
                assert!((t - 0.37).abs() < 1e-14, "d = {d:e}: root {t}");
            }
            None => assert!(!inside, "d = {d:e}: root at t0 + {d:e} missed"),
        }
    }
    // and at the step's end: a root closure that says s = 1 - 1e-12, or
    // no root before the end (s >= 1)
    let mut ode = forced(0.3, exact(0.3));
    let ind = Indicators::of(ode.y());
    ode.step_to(&Clock, 0.5).unwrap();
    let g = *ode.y();
    for s in [1.0 - 1e-12, 1.0, 1.5] {
        let found = ind.first_root(&ode, &g, &[false; 4], |_| s);
        assert_eq!(found, None, "a root at s = {s} reported");
    }
    let found = ind.first_root(&ode, &g, &[false; 4], |_| 1.0 - 1e-6);
    assert!(found.is_some(), "a root at s = 1 - 1e-6 missed");
}

#[test]
fn update_keeps_the_sign_of_a_fresh_indicator_and_skips_it_once() {
    let mut ind = Indicators::of(&[-1.0, -1.0, -1.0, 1.0]);
    // g2 has just been landed on (a round-off value of either sign)
    ind.update([false, false, true, false], &[1.0, -1.0, 1e-17, 1.0]);
    assert_eq!(
        ind.sign,
        [true, false, false, true],
        "signs after a landing"
    );
    assert_eq!(ind.skip, [false, false, true, false]);
    assert!(
        !ind.crossed(2, 0.5),
        "a fresh indicator tested for a sign change"
    );
    assert!(ind.crossed(0, -0.5) && !ind.crossed(1, -0.5));
    // the next step's end reads g2's sign and tests it again
    ind.update([false; 4], &[1.0, -1.0, 0.5, 1.0]);
    assert_eq!(ind.sign, [true, false, true, true], "signs a step later");
    assert_eq!(ind.skip, [false; 4]);
    assert!(ind.crossed(2, -0.5) && !ind.crossed(2, 0.5));
}

#[test]
fn of_reads_the_signs_and_crossed_compares_with_them() {
    let ind = Indicators::of(&[-0.5, 0.0, 2.0, -1e-300]);
    assert_eq!(ind.sign, [false, true, true, false], "zero counts as >= 0");
    assert_eq!(ind.skip, [false; 4]);
    let crossings: Vec<bool> = [1.0, -1e-300, 0.0, 0.0]
        .iter()
        .enumerate()
        .map(|(j, &g)| ind.crossed(j, g))
        .collect();
    assert_eq!(crossings, [true, true, false, true]);
    let still: Vec<bool> = [-2.0, 3.0, 1e-300, -7.0]
        .iter()
        .enumerate()
        .map(|(j, &g)| ind.crossed(j, g))
        .collect();
    assert_eq!(still, [false; 4]);
}

#[test]
fn indicators_survive_a_save_and_load() {
    const TAG: u64 = 0x1d1c_a705;
    let ind = Indicators {
        sign: [true, false, true, false, false],
        skip: [false, false, true, true, false],
    };
    let mut w = Writer::default();
    ind.save(&mut w);
    let blob = w.finish(TAG);
    let mut r = Reader::open(&blob, TAG).unwrap();
    let back = Indicators::<5>::load(&mut r).unwrap();
    r.done().unwrap();
    assert_eq!(back, ind);
    // a sixth indicator is not in the blob
    let mut r = Reader::open(&blob, TAG).unwrap();
    let more = Indicators::<6>::load(&mut r);
    assert!(matches!(more, Err(BlobError::TooShort { .. })), "{more:?}");
    // a flag other than 0 or 1 is refused
    let mut w = Writer::default();
    w.bool(true);
    w.u64(2);
    let blob = w.finish(TAG);
    let mut r = Reader::open(&blob, TAG).unwrap();
    let bad = Indicators::<1>::load(&mut r);
    assert_eq!(bad, Err(BlobError::Invalid("boolean")));
}
