//! What the outputs of one communication point read, taken from the run
//! once after each change.

use crate::model::{Car, NX, PHI, THETA, VEL, Z_S};
use crate::modes::Modes;
use crate::sim::{derivatives, indicators, Sim, Stats, Switches, N_INDICATORS, N_STATES};
use crate::solver::Counters;
use std::cell::OnceCell;
use std::sync::Arc;

/// What the outputs read: taken once after each change, not per get. The
/// state, road and statistics are copied; the forces and accelerations (a
/// right-hand-side evaluation and the force laws, Eqs. 1-9) are computed on
/// the first read of an output that needs them, so a master that reads only
/// positions does not pay for them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    pub t: f64,
    pub x: [f64; NX],
    /// the states after the mechanical ones in the model-exchange layout:
    /// W_k filter, then the quadratures (MODEL.md §13)
    pub ext: [f64; N_STATES - NX],
    /// what moves them
    pub on: Switches,
    pub road: [f64; 4],
    pub f_act: [f64; 4],
    pub stats: Stats,
    pub counters: Counters,
    /// the linear modes, computed at the start and shared with the run
    pub modes: Arc<Modes>,
    car: Option<Arc<Car>>,
    derived: OnceCell<Derived>,
    /// the derivatives of all the model-exchange states (computed once)
    dy: OnceCell<[f64; N_STATES]>,
}

/// The outputs that need the forces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derived {
    /// a_z_s, a_phi, a_theta
    pub acc: [f64; 3],
    pub defl: [f64; 4],
    pub f_tire: [f64; 4],
    /// L0_j - F_t,j, the total vertical tire load (MODEL.md §11)
    pub tire_load: [f64; 4],
    pub m_bar: f64,
    /// time derivative of the state (for fmi2GetRealOutputDerivatives)
    pub dx: [f64; NX],
}

impl Snapshot {
    /// Every value an output can show is finite.
    pub fn is_finite(&self) -> bool {
        let s = &self.stats;
        let d = self.derived();
        [self.t, d.m_bar, s.a_z_s_rms, s.a_z_s_wrms]
            .iter()
            .chain(&d.tire_load)
            .chain(&s.tire_load_min)
            .chain(&s.airborne_time)
            .chain(&s.f_tire_dyn_rms)
            .chain(&s.defl_max)
            .chain(&self.x)
            .chain(&d.acc)
            .chain(&self.road)
            .chain(&d.defl)
            .chain(&d.f_tire)
            .chain(&d.dx)
            .chain(&s.max)
            .chain(&self.ext)
            .all(|v| v.is_finite())
    }

    pub fn of(sim: &Sim) -> Snapshot {
        let mut s = Snapshot::default();
        s.refresh(sim);
        s
    }

    /// [`Snapshot::of`] into an existing snapshot: the car and its modes are
    /// shared again only if they are other ones (no reference-count traffic
    /// per step).
    pub fn refresh(&mut self, sim: &Sim) {
        self.t = sim.t();
        let (y, on, stats) = sim.state_and_stats();
        self.x.copy_from_slice(&y[..NX]);
        self.ext.copy_from_slice(&y[NX..]);
        (self.on, self.stats) = (on, stats);
        self.road = sim.road_now();
        self.f_act = sim.f_act();
        self.counters = sim.counters();
        if !self.car.as_ref().is_some_and(|c| Arc::ptr_eq(c, sim.car())) {
            self.car = Some(Arc::clone(sim.car()));
        }
        if !Arc::ptr_eq(&self.modes, sim.modes()) {
            self.modes = Arc::clone(sim.modes());
        }
        self.derived = OnceCell::new();
        self.dy = OnceCell::new();
    }

    /// The model-exchange state vector of the snapshot.
    pub fn state(&self) -> [f64; N_STATES] {
        std::array::from_fn(|i| if i < NX { self.x[i] } else { self.ext[i - NX] })
    }

    /// The derivatives of the model-exchange states (computed once).
    pub fn state_derivatives(&self) -> &[f64; N_STATES] {
        self.dy.get_or_init(|| match &self.car {
            Some(car) => derivatives(car, self.on, &self.state(), &self.road, &self.f_act),
            None => [0.0; N_STATES],
        })
    }

    /// The model-exchange event indicators at the snapshot's state (the
    /// run's own function, so both kinds of instance read the same values).
    pub fn indicators(&self) -> [f64; N_INDICATORS] {
        match &self.car {
            Some(car) => indicators(car, &self.x, &self.road),
            None => [0.0; N_INDICATORS],
        }
    }

    /// Forces and accelerations at the snapshot's state (computed once).
    pub fn derived(&self) -> &Derived {
        self.derived.get_or_init(|| {
            let Some(car) = &self.car else {
                return Derived::default();
            };
            let mut dx = [0.0; NX];
            car.rhs(&self.x, &self.road, &self.f_act, &mut dx);
            let f = car.forces(&self.x, &self.road, &self.f_act);
            Derived {
                acc: [dx[Z_S + VEL], dx[PHI + VEL], dx[THETA + VEL]],
                defl: f.u,
                f_tire: f.f_tire,
                tire_load: std::array::from_fn(|j| car.static_loads()[j] - f.f_tire[j]),
                m_bar: f.m_bar,
                dx,
            }
        })
    }
}
