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

use super::sliver;
use crate::solver::Dopri5;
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
