//! Events: where the right-hand side is not smooth, so that a step must end
//! on them instead of crossing them.
//!
//! Two kinds, one mechanism each:
//! - time events, known in advance (square-wave road edges, the opening of
//!   the statistics window): the driver takes the earliest as the limit of
//!   the next step ([`super::Sim::next_break`]);
//! - state events, where an indicator function g_j of the state changes
//!   sign (a damper reversal: u-dot_j = 0). [`Indicators`] keeps the sign
//!   of each g_j on the current smooth stretch, finds the earliest root in a
//!   step that changed one, and updates the signs after a step. A kind of
//!   state event supplies only its indicator values at a state and their
//!   root inside the last step (see [`super::reversal`] for the dampers).
//!   A new kind, such as tire lift-off and touchdown (g_j: the tire's
//!   compression), is another `Indicators` with its own functions, not a
//!   new special case of the stepping.
//!
//! So that a step ends on a state event instead of being thrown away across
//! it, its root is predicted before the step from the last step's dense
//! output, extrapolated ([`Extrapolation::root_ahead`]).

use super::sliver;
use crate::solver::{newton_root, quartic, Dopri5};
use sim_base::blob::{BlobError, Reader, Writer};

/// The signs of `N` indicator functions on the current smooth stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Indicators<const N: usize> {
    /// sign of g_j (true: g_j >= 0)
    pub(super) sign: [bool; N],
    /// indicators sitting on a root: no sign test until the next step ends
    pub(super) skip: [bool; N],
}

impl<const N: usize> Default for Indicators<N> {
    fn default() -> Self {
        Indicators {
            sign: [true; N],
            skip: [false; N],
        }
    }
}

impl<const N: usize> Indicators<N> {
    /// Indicators whose signs are those of `g`.
    pub(super) fn of(g: &[f64; N]) -> Self {
        Indicators {
            sign: g.map(|v| v >= 0.0),
            skip: [false; N],
        }
    }

    /// Whether g_j, of value `g` at the end of a step, changed sign in it.
    #[inline]
    pub(super) fn crossed(&self, j: usize, g: f64) -> bool {
        !self.skip[j] && (g >= 0.0) != self.sign[j]
    }

    /// The earliest root inside the last step of `ode` (in its own
    /// independent variable) of the indicators not in `skip` whose sign at
    /// the step's end (`g`) differs from the one on record, and those that
    /// change sign there. `root(j)` is the root of g_j in the step's
    /// normalised time s (1 or more: at the end). Roots within round-off of
    /// either end of the step are where the step already is.
    pub(super) fn first_root<const M: usize>(
        &self,
        ode: &Dopri5<M>,
        g: &[f64; N],
        skip: &[bool; N],
        root: impl Fn(usize) -> f64,
    ) -> Option<(f64, [bool; N])> {
        let (r0, h) = ode.last_step();
        let mut roots = [f64::INFINITY; N];
        for j in 0..N {
            if !skip[j] && self.crossed(j, g[j]) {
                let s = root(j);
                let at = if s >= 1.0 { r0 + h } else { r0 + s * h };
                let sliver = sliver(h, r0);
                if at < r0 + h - sliver && at > r0 + sliver {
                    roots[j] = at;
                }
            }
        }
        let first = roots.iter().copied().fold(f64::INFINITY, f64::min);
        first
            .is_finite()
            .then(|| (first, roots.map(|r| r <= first + 1e-9 * h)))
    }

    /// The signs at the end of a step, from the values `g` there. An
    /// indicator that has just changed sign (`fresh`) sits on its root, so
    /// its sign is read after the next step instead.
    pub(super) fn update(&mut self, fresh: [bool; N], g: &[f64; N]) {
        for j in 0..N {
            self.skip[j] = fresh[j];
            if !fresh[j] {
                self.sign[j] = g[j] >= 0.0;
            }
        }
    }

    pub(super) fn save(&self, w: &mut Writer) {
        for j in 0..N {
            w.bool(self.sign[j]);
            w.bool(self.skip[j]);
        }
    }

    pub(super) fn load(r: &mut Reader) -> Result<Self, BlobError> {
        let mut e = Self::default();
        for j in 0..N {
            e.sign[j] = r.bool()?;
            e.skip[j] = r.bool()?;
        }
        Ok(e)
    }
}

/// A prediction of where an indicator crosses zero next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Ahead {
    /// on its root already (within round-off ahead)
    On,
    /// crossing at this time
    At(f64),
    /// no crossing within the reach
    Clear,
}

/// The last step's dense output continued past its end, to predict the
/// roots of indicators ahead of the current time `t`: the step started at
/// `t_old` with size `h_old` (s = (t - t_old) / h_old), a root within
/// `sliver` ahead counts as reached, and none is looked for past `reach`
/// from t (the extrapolation ends at s = `s_end`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Extrapolation {
    pub(super) t_old: f64,
    pub(super) h_old: f64,
    pub(super) t: f64,
    pub(super) reach: f64,
    pub(super) s_end: f64,
    pub(super) sliver: f64,
}

impl Extrapolation {
    /// The next root of an indicator g whose dense output over the last step
    /// is the quartic `c` in s, given g and dg/ds at s = 1 (`at_end`), g at
    /// s_end (`g_far`) and its sign on record (`sign`): the Newton distance
    /// from the step's end when it is short (within a hundredth of the last
    /// step), else the root of the extrapolated quartic when g's sign
    /// differs at s_end.
    #[inline]
    pub(super) fn root_ahead(
        &self,
        c: &[f64; 5],
        at_end: (f64, f64),
        g_far: f64,
        sign: bool,
    ) -> Ahead {
        let (g, slope) = at_end;
        let dt = -g / slope * self.h_old;
        if (0.0..=self.sliver).contains(&dt) {
            return Ahead::On;
        }
        if dt > 0.0 && dt < 0.01 * self.h_old && dt <= self.reach {
            return Ahead::At(self.t + dt);
        }
        if (g_far >= 0.0) == sign {
            return Ahead::Clear;
        }
        // to 1e-5 of the last step (a thousandth of the 1 % of a step within
        // which a landing counts as on the event): finer costs Newton
        // iterations and changes the results only by round-off
        let s_tol =
            (4.0 * f64::EPSILON * (self.t + self.reach).abs().max(1.0) / self.h_old).max(1e-5);
        let s = newton_root(|s| quartic(c, s), 1.0, self.s_end, !sign, s_tol);
        Ahead::At(self.t_old + s * self.h_old)
    }
}

#[cfg(test)]
mod tests {
    use super::{Ahead, Extrapolation};
    use crate::solver::quartic;

    /// The quartic (s - r) (s + 2) (s^2 + 1) = s^4 + (2 - r) s^3 + (1 - 2r) s^2
    /// + (2 - r) s - 2r, with its only positive root at r.
    fn with_root(r: f64) -> [f64; 5] {
        [-2.0 * r, 2.0 - r, 1.0 - 2.0 * r, 2.0 - r, 1.0]
    }

    fn ex(reach_steps: f64) -> Extrapolation {
        // last step [0.9, 1.0] s; now at its end
        Extrapolation {
            t_old: 0.9,
            h_old: 0.1,
            t: 1.0,
            reach: reach_steps * 0.1,
            s_end: 1.0 + reach_steps,
            sliver: 1e-12,
        }
    }

    fn predict(c: &[f64; 5], ex: &Extrapolation) -> Ahead {
        let sign = c[0] >= 0.0;
        ex.root_ahead(c, quartic(c, 1.0), quartic(c, ex.s_end).0, sign)
    }

    /// A root beyond the step's end, on the extrapolated quartic, is found
    /// at its known time to the requested 1e-5 of the step.
    #[test]
    fn a_root_ahead_is_predicted_at_its_time() {
        for r in [1.3, 2.0, 3.7, 5.9] {
            let c = with_root(r);
            let want = 0.9 + r * 0.1;
            match predict(&c, &ex(6.0)) {
                Ahead::At(t) => assert!((t - want).abs() < 2e-6, "root {r}: {t} vs {want}"),
                other => panic!("root {r}: {other:?}"),
            }
        }
    }

    /// A root just past the step's end is taken from the Newton distance:
    /// its error is second order in the distance, (r - 1)^2 h times the
    /// quartic's g''/2g' (here below 2).
    #[test]
    fn a_near_root_is_the_newton_distance() {
        let r = 1.004;
        let c = with_root(r);
        let want = 0.9 + r * 0.1;
        let bound = 2.0 * (r - 1.0f64).powi(2) * 0.1;
        match predict(&c, &ex(6.0)) {
            Ahead::At(t) => {
                let err = (t - want).abs();
                assert!(
                    err < bound && err > 0.0,
                    "{t} vs {want}: {err:e} >= {bound:e}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    /// No root within the reach: clear; a root beyond the reach is not
    /// reported either.
    #[test]
    fn no_root_within_the_reach_is_clear() {
        assert_eq!(predict(&with_root(8.0), &ex(6.0)), Ahead::Clear);
        assert_eq!(predict(&with_root(2.5), &ex(1.0)), Ahead::Clear);
        // no real positive root at all: (s + 2)(s^2 + 1) shifted up
        let c = [3.0, 1.0, 2.0, 1.0, 0.0];
        assert_eq!(predict(&c, &ex(6.0)), Ahead::Clear);
    }

    /// A root at the step's end, within the sliver, is reached already.
    #[test]
    fn a_root_at_the_end_is_on() {
        let c = with_root(1.0);
        assert_eq!(predict(&c, &ex(6.0)), Ahead::On);
    }

    /// A root the indicator's recorded sign says it has crossed already
    /// (the sign at s_end is the recorded one) is not predicted again.
    #[test]
    fn a_root_behind_the_recorded_sign_is_clear() {
        let c = with_root(3.0);
        let sign_after = quartic(&c, 7.0).0 >= 0.0;
        let e = ex(6.0);
        let got = e.root_ahead(&c, quartic(&c, 1.0), quartic(&c, e.s_end).0, sign_after);
        assert_eq!(got, Ahead::Clear);
    }
}
