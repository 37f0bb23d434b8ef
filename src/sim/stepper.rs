//! The solver as the run uses it: DOPRI5 (or fixed-step RK4) over the
//! plant's state, with the kinematics of its current state kept beside it.
//!
//! The kinematics (u-dot_j and the cosines, [`Kinematics`]) are handed back
//! by the right-hand side of each step's last stage, which DOPRI5 evaluates
//! at the new state (FSAL). The reversal tests between steps read them
//! there instead of computing them again. They are valid only while they
//! belong to the solver's state, so every operation that moves the state
//! goes through this type, which keeps or drops them itself.

use super::plant::{abs_tolerances, Plant};
use crate::model::{Car, Kinematics, NX};
use crate::solver::{rk4_step, Counters, Dopri5, Rhs, SolverError, Step};
use sim_base::blob::{BlobError, Reader, Writer};
use std::ops::Deref;

/// DOPRI5 with the kinematics of its state; reads go to the solver
/// ([`Deref`]), changes through the methods here.
#[derive(Debug, Clone)]
pub(super) struct Stepper<const N: usize> {
    ode: Dopri5<N>,
    /// the kinematics at `ode.y()`, when known
    kin: Option<Kinematics>,
    /// the kinematics at the start of the last step (`ode.step_start_state()`),
    /// when known: those of the state before it, which the tracking of
    /// `defl_max_*` reads at every step (`wheels.rs`)
    kin_start: Option<Kinematics>,
    /// work of the fixed-step RK4 (evaluations, steps)
    rk4: Counters,
}

impl<const N: usize> Deref for Stepper<N> {
    type Target = Dopri5<N>;

    #[inline]
    fn deref(&self) -> &Dopri5<N> {
        &self.ode
    }
}

impl<const N: usize> Stepper<N> {
    /// A solver for relative tolerance `tol` and the absolute tolerances of
    /// the layout ([`abs_tolerances`]); the components with `weight` 0 are
    /// integrated outside the error control.
    pub(super) fn new(tol: f64, weight: [f64; N]) -> Stepper<N> {
        Stepper {
            ode: Dopri5::new(tol, abs_tolerances::<N>(tol), weight),
            kin: None,
            kin_start: None,
            rk4: Counters::default(),
        }
    }

    /// The kinematics after a step with `plant`: those of its last stage, at
    /// the new state (unknown if the step failed; unchanged if it took none).
    #[inline]
    fn keep(&mut self, step: &Result<Step, SolverError>, plant: &Plant<N>) {
        match step {
            Ok(s) if s.h > 0.0 => {
                self.kin_start = std::mem::replace(&mut self.kin, plant.last.get())
            }
            Ok(_) => {}
            Err(_) => (self.kin, self.kin_start) = (None, None),
        }
    }

    /// One step towards `limit` (see [`Dopri5::step`]).
    #[inline]
    pub(super) fn step(&mut self, plant: &Plant<N>, limit: f64) -> Result<Step, SolverError> {
        let step = self.ode.step(plant, limit);
        self.keep(&step, plant);
        step
    }

    /// One step aimed at `t` (see [`Dopri5::step_to`]).
    pub(super) fn step_to(&mut self, plant: &Plant<N>, t: f64) -> Result<Step, SolverError> {
        let step = self.ode.step_to(plant, t);
        self.keep(&step, plant);
        step
    }

    /// A step that hands back a too-large trial that `probe` explains (see
    /// [`Dopri5::step_probed`]).
    #[inline]
    pub(super) fn step_probed(
        &mut self,
        plant: &Plant<N>,
        limit: f64,
        probe: impl Fn(&[f64; N]) -> bool,
    ) -> Result<Step, SolverError> {
        let step = self.ode.step_probed(plant, limit, probe);
        self.keep(&step, plant);
        step
    }

    /// Rolls the last step back (see [`Dopri5::undo_last_step`]).
    pub(super) fn undo(&mut self) {
        self.ode.undo_last_step();
        // back at the step's start, whose kinematics are known; the step
        // before it is not the last step any more
        self.kin = self.kin_start.take();
    }

    /// Restarts at (t, y).
    pub(super) fn restart(&mut self, t: f64, y: [f64; N]) {
        self.ode.restart(t, y);
        (self.kin, self.kin_start) = (None, None);
    }

    /// Restarts at (t, y) with f(t, y) known.
    pub(super) fn restart_with(&mut self, t: f64, y: [f64; N], f: [f64; N]) {
        self.ode.restart_with(t, y, f);
        (self.kin, self.kin_start) = (None, None);
    }

    /// Proposes the size of the next step.
    #[inline]
    pub(super) fn propose(&mut self, h: f64) {
        self.ode.propose(h);
    }

    /// The right-hand side changed (a road edge, new inputs): the FSAL
    /// stage is evaluated again. The kinematics do not read the road.
    pub(super) fn invalidate_rhs(&mut self) {
        self.ode.invalidate_rhs();
    }

    /// Sets a component the kinematics do not read (the quadrature).
    pub(super) fn set_quadrature(&mut self, i: usize, v: f64) {
        debug_assert!(i >= NX, "component {i} is mechanical");
        self.ode.set_component(i, v);
    }

    /// Counts the work of a twin solver (the sqrt-substitution steps).
    pub(super) fn add_work(&mut self, c: Counters) {
        self.ode.add_work(c);
    }

    /// The kinematics at the solver's state.
    #[inline]
    pub(super) fn kin(&self, car: &Car) -> Kinematics {
        debug_assert!(
            self.kin
                .is_none_or(|k| k == car.kinematics(&self.ode.y()[..NX])),
            "kinematics kept for a state the solver has left"
        );
        self.kin
            .unwrap_or_else(|| car.kinematics(&self.ode.y()[..NX]))
    }

    /// The kinematics at the start of the last step.
    #[inline]
    pub(super) fn kin_start(&self, car: &Car) -> Kinematics {
        let x = &self.ode.step_start_state()[..NX];
        debug_assert!(
            self.kin_start.is_none_or(|k| k == car.kinematics(x)),
            "kinematics kept for another step's start"
        );
        self.kin_start.unwrap_or_else(|| car.kinematics(x))
    }

    /// One fixed RK4 step of `h` towards `limit` (landing on it when within
    /// round-off), committed only if the new state and its derivative are
    /// finite: a fixed step cannot be retried smaller. Returns the state at
    /// the step's start and the step's size.
    pub(super) fn rk4(
        &mut self,
        plant: &Plant<N>,
        limit: f64,
        h: f64,
    ) -> Result<([f64; N], f64), SolverError> {
        let span = limit - self.ode.t();
        let lands = h >= span * (1.0 - 1e-9);
        let h = if lands { span } else { h };
        let (t0, y0) = (self.ode.t(), *self.ode.y());
        let y1 = rk4_step(plant, t0, &y0, h, &mut self.rk4.nfev);
        let t1 = if lands { limit } else { t0 + h };
        let mut f1 = [0.0; N];
        plant.rhs(t1, &y1, &mut f1);
        self.rk4.nfev += 1;
        if !y1.iter().chain(&f1).all(|v| v.is_finite()) {
            return Err(SolverError::NonFinite { t: t0 });
        }
        self.rk4.accepted += 1;
        self.restart(t1, y1);
        Ok((y0, h))
    }

    /// Work of both methods.
    pub(super) fn work(&self) -> Counters {
        let mut c = self.ode.counters();
        c.nfev += self.rk4.nfev;
        c.accepted += self.rk4.accepted;
        c
    }

    pub(super) fn save(&self, w: &mut Writer) {
        self.ode.save(w);
        w.u64(self.rk4.nfev);
        w.u64(self.rk4.accepted);
    }

    /// The inverse of [`Stepper::save`]; the kinematics are computed anew.
    pub(super) fn load(r: &mut Reader) -> Result<Stepper<N>, BlobError> {
        let ode = Dopri5::load(r)?;
        let rk4 = Counters {
            nfev: r.u64()?,
            accepted: r.u64()?,
            rejected: 0,
        };
        Ok(Stepper {
            ode,
            kin: None,
            kin_start: None,
            rk4,
        })
    }
}
