//! One step of the run: DOPRI5 with damper events, or fixed-step RK4.

use super::*;

impl<const N: usize> Run<N> {
    /// A solver step that hands back a too-large trial if a damper reversal
    /// (sign change of u-dot_j) explains it.
    pub(super) fn solver_step_probed(
        &mut self,
        limit: f64,
        probe: bool,
    ) -> Result<Step, SolverError> {
        let plant = Self::plant(&self.car, &self.road.edges, &self.inputs, self.stats.open);
        let (car, sign, skip) = (&self.car, self.reversals.du.sign, self.reversals.du.skip);
        self.stepper.step_probed(&plant, limit, |y| {
            let mut du = [0.0; 4];
            probe && {
                car.deflection_rates(&y[..NX], &mut du);
                (0..4).any(|j| !skip[j] && (du[j] >= 0.0) != sign[j])
            }
        })
    }

    /// One solver step towards `limit` with the current right-hand side.
    pub(super) fn solver_step(&mut self, limit: f64) -> Result<Step, SolverError> {
        let plant = Self::plant(&self.car, &self.road.edges, &self.inputs, self.stats.open);
        self.stepper.step(&plant, limit)
    }

    /// One solver step aimed at `t`, with the current right-hand side.
    pub(super) fn solver_step_to(&mut self, t: f64) -> Result<Step, SolverError> {
        let plant = Self::plant(&self.car, &self.road.edges, &self.inputs, self.stats.open);
        self.stepper.step_to(&plant, t)
    }

    pub(super) fn dopri_step(&mut self, limit: f64, t_end: f64) -> Result<(), SimError> {
        // after a reversal, grow the steps as fast as its kink allows
        if self.reversals.kink.c > 0.0 {
            let h = self.reversals.kink.step(self.stepper.t());
            if h >= self.reversals.kink.h_ref {
                self.stepper
                    .propose(self.stepper.step_proposal().max(self.reversals.kink.h_ref));
                self.reversals.kink = KinkGrowth::NONE;
            } else {
                self.stepper.propose(self.stepper.step_proposal().max(h));
            }
        }
        let h_proposal = self.stepper.step_proposal();
        let probe = self.cfg.damper_events;
        let mut limit = limit;
        // a lift-off or touchdown ahead: end the step on it
        let tire_events = self.tire_events();
        let mut tire_landing = false;
        if tire_events {
            let (aim, now) = self.predict_lift(h_proposal, limit);
            for (skip, on) in self.tires.skip.iter_mut().zip(now) {
                *skip |= on;
            }
            if let Some(t_aim) = aim {
                if t_aim < limit - sliver(h_proposal, limit) {
                    limit = t_aim;
                    tire_landing = true;
                }
            }
        }
        // a reversal the step would cross: end the step on it instead
        let mut landing = false;
        if self.cfg.damper_events && !self.cfg.sqrt_substitution {
            let (aim, now) = self.predict_reversal(h_proposal, limit);
            for (skip, on) in self.reversals.du.skip.iter_mut().zip(now) {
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
                    tire_landing = false;
                }
            }
        }
        let step = self.solver_step_probed(limit, probe)?;
        let (mut h_taken, provisional) = (step.h, step.end == StepEnd::Probed);
        let mut du = [0.0; 4];
        let mut reversal = None;
        if self.cfg.damper_events {
            du = self.stepper.kin(&self.car).du;
            reversal = self.reversal_in(&self.stepper, &du, &[false; 4]);
        }
        if provisional && reversal.is_none() {
            // the large error was not a reversal after all: step as usual
            self.stepper.undo();
            self.stepper.propose(h_taken);
            h_taken = self.solver_step(limit)?.h;
            du = self.stepper.kin(&self.car).du;
            reversal = self.reversal_in(&self.stepper, &du, &[false; 4]);
        }
        if tire_events {
            // a lift-off or touchdown crossed before any reversal: redo the
            // step to end on it (the reversal, later, is met from there)
            let g = self.lift_now();
            let crossed = self.lift_in(&g);
            if let Some((t_root, wheels)) = crossed {
                if reversal.is_none_or(|(t_rev, _)| t_root < t_rev) {
                    self.stepper.undo();
                    self.solver_step_to(t_root)?;
                    let fresh = if self.stepper.t() == t_root {
                        wheels
                    } else {
                        [false; 4]
                    };
                    let du = self.stepper.kin(&self.car).du;
                    self.reversals.du.update([false; 4], &du);
                    self.tires.update(fresh, &self.lift_now());
                    return Ok(());
                }
            }
        }
        if self.road.pending && self.stepper.t() < limit {
            self.road.h_after = h_taken;
            self.road.pending = false;
        }
        let mut fresh = [false; 4];
        if landing && reversal.is_none() && self.stepper.t() == limit {
            let h_ref = self.stepper.step_proposal().max(h_proposal);
            let (on, h_next, t_star) = self.on_reversal(h_ref);
            if on.iter().any(|&f| f) {
                fresh = on;
                self.stepper.propose(h_next);
                self.reversals.kink = self.kink_growth(on, h_ref, t_star);
            }
        }
        if self.cfg.damper_events {
            if let Some((t_root, corners)) = reversal {
                let (_, h_tentative) = self.stepper.last_step();
                self.stepper.undo();
                if t_root > t_end && self.cfg.sqrt_substitution {
                    // past the communication point: stop there first, and
                    // meet the reversal in the next call (the r-steps end
                    // their stretch on the communication point; in t, the
                    // step is redone to end on the reversal below and the
                    // point read from its dense output)
                    self.solver_step_to(t_end)?;
                    du = self.stepper.kin(&self.car).du;
                    self.reversals.du.update(fresh, &du);
                    return Ok(());
                }
                if self.cfg.sqrt_substitution {
                    let limit = limit.min(t_end);
                    fresh = self.cross_reversal(t_root, corners, h_tentative, limit)?;
                    self.stats.tracked_to = self.stepper.t();
                    self.stepper.propose(h_proposal);
                    du = self.stepper.kin(&self.car).du;
                    self.reversals.du.update(fresh, &du);
                    return Ok(());
                }
                // redo the step so that it ends on the reversal
                self.solver_step_to(t_root)?;
                if self.stepper.t() == t_root {
                    fresh = corners;
                    let h_ref = self.stepper.step_proposal().max(h_proposal);
                    self.stepper.propose(self.first_step_after(corners, h_ref));
                    self.reversals.kink = self.kink_growth(corners, h_ref, self.stepper.t());
                }
                du = self.stepper.kin(&self.car).du;
            }
            self.reversals.du.update(fresh, &du);
        }
        if tire_events {
            // the step ended on the lift-off or touchdown it aimed at
            let on = if tire_landing && reversal.is_none() && self.stepper.t() == limit {
                self.on_lift()
            } else {
                [false; 4]
            };
            self.tires.update(on, &self.lift_now());
        }
        // an accepted DOPRI5 step is finite (a non-finite trial counts as
        // rejected); its statistics are taken by `advance` up to the point it commits
        Ok(())
    }

    pub(super) fn rk4_step(&mut self, limit: f64) -> Result<(), SimError> {
        let plant = Self::plant(&self.car, &self.road.edges, &self.inputs, self.stats.open);
        let (y0, h) = self.stepper.rk4(&plant, limit, self.cfg.rk4_step)?;
        if self.stats.open {
            self.update_max_hermite(&y0, h);
            self.track_wheels_rk4(h);
        }
        self.stats.tracked_to = self.stepper.t();
        Ok(())
    }
}
