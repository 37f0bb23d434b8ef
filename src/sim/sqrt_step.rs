//! Steps across a damper reversal in r = sqrt|t - t*| (the experimental
//! `sqrt_substitution`), where the solution is smooth again.
//!
//! On both sides of a reversal t* the square-root term makes the solution a
//! series in |t - t*|^(1/2), so the steps next to t* are taken in r, with
//! t = t* - (sigma0 - r)^2 before it and t = t* + r^2 after it ([`Warp`]).
//! The root is refined by Newton on u-dot_j until the kink sits where the
//! map puts it; the steps stay in r for [`POST_SPAN`] tentative steps.

use super::*;

/// How long after a reversal the steps stay in r, in tentative steps.
pub(super) const POST_SPAN: f64 = 3.0;

impl<const N: usize> Run<N> {
    /// Integrates across a reversal at about `t_root` in r (module doc);
    /// returns the corners that sit on a reversal at the end.
    pub(super) fn cross_reversal(
        &mut self,
        t_root: f64,
        corners: [bool; 4],
        h_tentative: f64,
        limit: f64,
    ) -> Result<[bool; 4], SimError> {
        let (t0, y0) = (self.stepper.t(), *self.stepper.y());
        let f0 = *self.stepper.derivative().expect("undo keeps f(t0)");
        let j = corners.iter().position(|&c| c).expect("a reversing corner");
        let tol = self.tol();
        let plant = Self::plant(&self.car, &self.road.edges, &self.inputs, self.stats.open);
        let mut t_star = t_root;
        let mut extra = Counters::default();
        let (y_star, f_star, max_pre, spurious) = loop {
            let sigma0 = (t_star - t0).sqrt();
            let warp = Warp {
                plant: &plant,
                t_star,
                sigma0,
                pre: true,
            };
            let h_first = if self.reversals.h_pre > 0.0 {
                self.reversals.h_pre.min(sigma0)
            } else {
                sigma0
            };
            let mut w = self
                .stepper
                .twin(0.0, y0, f0.map(|v| v * 2.0 * sigma0), h_first);
            let mut first = true;
            let mut max = self.stats.max;
            while w.t() < sigma0 {
                let hh = w.step(&warp, sigma0)?.h;
                if first && w.t() < sigma0 {
                    self.reversals.h_pre = hh;
                }
                first = false;
                if self.stats.open {
                    track_max(&mut max, &w);
                }
            }
            let mut f = [0.0; N];
            plant.rhs(t_star, w.y(), &mut f);
            w.add_work(Counters {
                nfev: 1,
                ..Counters::default()
            });
            extra += w.counters();
            let mut du = [0.0; 4];
            self.car.deflection_rates(&w.y()[..NX], &mut du);
            let ddu = self.car.deflection_accels(&w.y()[..NX], &f[..NX]);
            let dt = -du[j] / ddu[j];
            let t_new = t_star + dt;
            // a kink missed by dt costs about C |dt|^1.5 (C: the square-root
            // term's strength at the reversal); refine only when that matters
            let strength = self.car.reversal_strength(j, ddu[j]);
            let matters = dt.is_finite() && strength * dt.abs().powf(1.5) > 0.1 * tol;
            let inside = t_new > t0 && t_new < t0 + 1.5 * h_tentative;
            if !matters || !inside || extra.accepted >= 64 {
                break (*w.y(), f, max, matters && !inside);
            }
            t_star = t_new;
        };
        self.stats.max = max_pre;
        if spurious {
            // the sign change came from an inaccurate trial: no reversal is
            // near; the stretch to t* was integrated all the same
            self.stepper.restart_with(t_star, y_star, f_star);
            self.stepper.add_work(extra);
            return Ok([false; 4]);
        }
        let mut fresh = corners;
        // stay in r a while: the square-root terms keep t-steps short well after t*
        let span = (limit - t_star).min(POST_SPAN * h_tentative);
        if span > 0.0 {
            let r_end = span.sqrt();
            let warp = Warp {
                plant: &plant,
                t_star,
                sigma0: 0.0,
                pre: false,
            };
            let h_first = if self.reversals.h_post > 0.0 {
                self.reversals.h_post.min(r_end)
            } else {
                r_end
            };
            let mut w = self.stepper.twin(0.0, y_star, [0.0; N], h_first);
            let mut first = true;
            let mut r_stop = r_end;
            while w.t() < r_stop {
                let hh = w.step(&warp, r_stop)?.h;
                if first && w.t() < r_stop {
                    self.reversals.h_post = hh;
                }
                first = false;
                // another corner reversing inside the step: end the stretch on its root
                let mut du = [0.0; 4];
                self.car.deflection_rates(&w.y()[..NX], &mut du);
                if let Some((r_root, others)) = self.reversal_in(&w, &du, &corners) {
                    w.undo_last_step();
                    r_stop = r_root;
                    w.step_to(&warp, r_stop)?;
                    if w.t() == r_stop {
                        for k in 0..4 {
                            fresh[k] |= others[k];
                        }
                    }
                }
                if self.stats.open {
                    track_max(&mut self.stats.max, &w);
                }
            }
            let dtdr = 2.0 * w.t();
            let t_end = if w.t() == r_end {
                t_star + span
            } else {
                t_star + w.t() * w.t()
            };
            let t_end = if span == limit - t_star && w.t() == r_end {
                limit
            } else {
                t_end
            };
            let f_end = w.derivative().map(|f| f.map(|v| v / dtdr));
            extra += w.counters();
            match f_end {
                Some(f) if dtdr > 0.0 => self.stepper.restart_with(t_end, *w.y(), f),
                _ => self.stepper.restart(t_end, *w.y()),
            }
            for k in 0..4 {
                if corners[k] {
                    fresh[k] = false;
                    self.reversals.du.sign[k] = !self.reversals.du.sign[k];
                }
            }
        } else {
            self.stepper.restart_with(t_star, y_star, f_star);
        }
        self.stepper.add_work(extra);
        Ok(fresh)
    }
}
