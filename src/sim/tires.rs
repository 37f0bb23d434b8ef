//! Tire lift-off and touchdown (docs/MODEL.md §11) as state events: with
//! the unilateral tire, F_t,j = min(k_tire v_j, L0_j) has a kink where
//! g_j = k_tire v_j - L0_j changes sign. The right-hand side is linear in
//! v_j on both sides, so a step that ends on the kink loses nothing (no
//! step-size law is needed, unlike at a damper reversal): each root is
//! predicted from the last step's dense output and the step ends on it,
//! and a step that crossed one anyway is redone to end on its root.
//! A touchdown caused by a road edge happens at the edge: the signs are
//! read again on the new road.

use super::events::Ahead;
use super::*;

impl<const N: usize> Run<N> {
    /// Whether the tire events are on (the unilateral tire, DOPRI5).
    #[inline]
    pub(super) fn tire_events(&self) -> bool {
        self.car.unilateral() && self.cfg.solver == Method::Dopri5
    }

    /// The lift-off indicators g_j at the solver's state, on the road the
    /// solver uses now.
    pub(super) fn lift_now(&self) -> [f64; 4] {
        let (y, road) = (self.stepper.y(), self.solver_road());
        std::array::from_fn(|j| self.car.lift_indicator(j, y[Z_U + j] - road[j]))
    }

    /// g_j over the last step as a quartic in its normalised time s.
    fn lift_poly(&self, j: usize) -> [f64; 5] {
        let (t0, h) = self.stepper.last_step();
        let road = self.step_road()[j];
        let p = self.stepper.dense_poly(Z_U + j);
        let k = self.car.k_tire(j);
        // v(s) = z_u(s) - road(t0 + s h), the road linear in s
        let mut c = p.map(|v| k * v);
        c[0] = self.car.lift_indicator(j, p[0] - road.at(t0));
        c[1] -= k * road.slope * h;
        c
    }

    /// Where the next step of proposed size `h`, not past `limit`, should
    /// end to land on a lift-off or touchdown ahead, and the wheels on one
    /// already (within round-off ahead).
    pub(super) fn predict_lift(&self, h: f64, limit: f64) -> (Option<f64>, [bool; 4]) {
        let mut now = [false; 4];
        let Some(ex) = self.extrapolation(h, limit) else {
            return (None, now);
        };
        let t = ex.t;
        let mut best: Option<f64> = None;
        for (j, on) in now.iter_mut().enumerate() {
            if self.tires.skip[j] {
                continue;
            }
            let c = self.lift_poly(j);
            let far = quartic(&c, ex.s_end).0;
            match ex.root_ahead(&c, quartic(&c, 1.0), far, self.tires.sign[j]) {
                Ahead::On => *on = true,
                Ahead::Clear => {}
                Ahead::At(t_root) => {
                    if t_root > t && t_root <= t + h && best.is_none_or(|b| t_root < b) {
                        best = Some(t_root);
                    }
                }
            }
        }
        (best, now)
    }

    /// The earliest lift-off or touchdown inside the last step, and the
    /// wheels there, from the indicators `g` at the step's end.
    pub(super) fn lift_in(&self, g: &[f64; 4]) -> Option<(f64, [bool; 4])> {
        let (r0, h) = self.stepper.last_step();
        let s_tol = 4.0 * f64::EPSILON * (r0 + h).abs().max(1.0) / h;
        self.tires.first_root(&self.stepper, g, &[false; 4], |j| {
            let c = self.lift_poly(j);
            newton_root(|s| quartic(&c, s), 0.0, 1.0, !self.tires.sign[j], s_tol)
        })
    }

    /// The wheels whose lift-off or touchdown the step that just ended on
    /// a predicted one sits on: the Newton distance to the root is within a
    /// ten-thousandth of the step (or round-off behind).
    pub(super) fn on_lift(&self) -> [bool; 4] {
        let (_, h) = self.stepper.last_step();
        let (y, road) = (self.stepper.y(), self.step_road());
        let g = self.lift_now();
        std::array::from_fn(|j| {
            let rate = self.car.k_tire(j) * (y[Z_U + j + VEL] - road[j].slope);
            let dt = -g[j] / rate;
            !self.tires.skip[j]
                && (g[j] >= 0.0) == self.tires.sign[j]
                && dt >= -sliver(h, self.stepper.t())
                && dt <= 1e-4 * h
        })
    }
}
