//! One step of the run: DOPRI5 with damper events, or fixed-step RK4.

use super::*;

impl Sim {
    /// A solver step that hands back a too-large trial if a damper reversal
    /// (sign change of u-dot_j) explains it.
    pub(super) fn solver_step_probed(
        &mut self,
        limit: f64,
        probe: bool,
    ) -> Result<(f64, bool), SolverError> {
        let plant = Self::plant(&self.car, &self.edges, &self.inputs, self.stats.open);
        let (car, sign, skip) = (&self.car, self.du_sign, self.du_skip);
        let step = self.ode.step_probed(&plant, limit, |y| {
            let mut du = [0.0; 4];
            probe && {
                car.deflection_rates(&y[..NX], &mut du);
                (0..4).any(|j| !skip[j] && (du[j] >= 0.0) != sign[j])
            }
        });
        self.kin = kin_after(step.map(|(h, _)| h), &plant, self.kin);
        step
    }

    /// The kinematics at the solver's state.
    pub(super) fn kin_now(&self) -> Kinematics {
        debug_assert!(
            self.kin
                .is_none_or(|k| k == self.car.kinematics(&self.ode.y[..NX])),
            "kinematics kept for a state the solver has left"
        );
        self.kin
            .unwrap_or_else(|| self.car.kinematics(&self.ode.y[..NX]))
    }

    /// One solver step towards `limit` with the current right-hand side.
    pub(super) fn solver_step(&mut self, limit: f64) -> Result<f64, SolverError> {
        let plant = Self::plant(&self.car, &self.edges, &self.inputs, self.stats.open);
        let step = self.ode.step(&plant, limit);
        self.kin = kin_after(step, &plant, self.kin);
        step
    }

    pub(super) fn dopri_step(&mut self, limit: f64, t_end: f64) -> Result<(), SimError> {
        // after a reversal, grow the steps as fast as its kink allows
        if self.kink.c > 0.0 {
            let h = self.kink.step(self.ode.t);
            if h >= self.kink.h_ref {
                self.ode.h = self.ode.h.max(self.kink.h_ref);
                self.kink = KinkGrowth::NONE;
            } else {
                self.ode.h = self.ode.h.max(h);
            }
        }
        let t0 = self.ode.t;
        let h_proposal = self.ode.h;
        let probe = self.cfg.damper_events;
        // a reversal the step would cross: end the step on it instead
        let mut limit = limit;
        let mut landing = false;
        if self.cfg.damper_events && !self.cfg.sqrt_substitution {
            let (aim, now) = self.predict_reversal(h_proposal, limit);
            for (skip, on) in self.du_skip.iter_mut().zip(now) {
                *skip |= on;
            }
            if let Some((t_aim, on_kink)) = aim {
                // within a sliver of the point the step would end on anyway:
                // end there, the next step finds the reversal under its feet
                // (with look-ahead a communication point on the way does not
                // stop the step: it is read from the dense output)
                if t_aim < limit - sliver(h_proposal, limit) {
                    limit = t_aim;
                    landing = on_kink;
                }
            }
        }
        let (mut h_taken, provisional) = self.solver_step_probed(limit, probe)?;
        let mut du = [0.0; 4];
        let mut reversal = None;
        if self.cfg.damper_events {
            du = self.kin_now().du;
            reversal = self.reversal_in(&self.ode, &du, &[false; 4]);
        }
        if provisional && reversal.is_none() {
            // the large error was not a reversal after all: step as usual
            self.ode.undo_last_step();
            self.kin = None;
            self.ode.h = h_taken;
            h_taken = self.solver_step(limit)?;
            du = self.kin_now().du;
            reversal = self.reversal_in(&self.ode, &du, &[false; 4]);
        }
        if self.edge_pending && self.ode.t < limit {
            self.h_after_edge = h_taken;
            self.edge_pending = false;
        }
        let mut fresh = [false; 4];
        if landing && reversal.is_none() && self.ode.t == limit {
            let h_ref = self.ode.h.max(h_proposal);
            let (on, h_next, t_star) = self.on_reversal(h_ref);
            if on.iter().any(|&f| f) {
                fresh = on;
                self.ode.h = h_next;
                self.kink = self.kink_growth(on, h_ref, t_star);
            }
        }
        if self.cfg.damper_events {
            if let Some((t_root, corners)) = reversal {
                let (_, h_tentative) = self.ode.last_step();
                self.ode.undo_last_step();
                self.kin = None;
                if t_root > t_end && self.cfg.sqrt_substitution {
                    // past the communication point: stop there first, and
                    // meet the reversal in the next call (the r-steps end
                    // their stretch on the communication point; in t, the
                    // step is redone to end on the reversal below and the
                    // point read from its dense output)
                    self.ode.h = t_end - t0;
                    self.solver_step(t_end)?;
                    du = self.kin_now().du;
                    self.update_du_signs(fresh, &du);
                    return Ok(());
                }
                if self.cfg.sqrt_substitution {
                    let limit = limit.min(t_end);
                    fresh = self.cross_reversal(t_root, corners, h_tentative, limit)?;
                    self.tracked_to = self.ode.t;
                    self.ode.h = h_proposal;
                    du = self.kin_now().du;
                    self.update_du_signs(fresh, &du);
                    return Ok(());
                }
                // redo the step so that it ends on the reversal
                self.ode.h = t_root - t0;
                self.solver_step(t_root)?;
                if self.ode.t == t_root {
                    fresh = corners;
                    let h_ref = self.ode.h.max(h_proposal);
                    self.ode.h = self.first_step_after(corners, h_ref);
                    self.kink = self.kink_growth(corners, h_ref, self.ode.t);
                }
                du = self.kin_now().du;
            }
            self.update_du_signs(fresh, &du);
        }
        // an accepted DOPRI5 step is finite (a non-finite trial counts as
        // rejected); its statistics are taken by `advance` up to the point it commits
        Ok(())
    }

    pub(super) fn rk4_step(&mut self, limit: f64) -> Result<(), SimError> {
        let span = limit - self.ode.t;
        let mut h = self.cfg.rk4_step;
        let lands = h >= span * (1.0 - 1e-9);
        if lands {
            h = span;
        }
        let plant = Self::plant(&self.car, &self.edges, &self.inputs, self.stats.open);
        let (t0, y0) = (self.ode.t, self.ode.y);
        let y1 = rk4_step(&plant, t0, &y0, h, &mut self.rk4_nfev);
        let t1 = if lands { limit } else { t0 + h };
        // a fixed step cannot be retried smaller: refuse it before it is
        // committed if the state or its derivative (the outputs) is not finite
        let mut f1 = [0.0; NY];
        plant.rhs(t1, &y1, &mut f1);
        self.rk4_nfev += 1;
        if !y1.iter().chain(&f1).all(|v| v.is_finite()) {
            return Err(SolverError::NonFinite { t: t0 }.into());
        }
        self.rk4_steps += 1;
        self.ode.reset(t1, y1);
        self.kin = None;
        if self.stats.open {
            self.update_max_hermite(&y0, h);
        }
        self.tracked_to = t1;
        Ok(())
    }
}
