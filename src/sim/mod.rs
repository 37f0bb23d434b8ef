//! A running simulation of the car: model + road + solver + permanent-regime
//! statistics (MODEL.md §4-6). This is what the FMI layer drives, and what the
//! native runner and the tests drive directly; it knows nothing of FMI.

use crate::model::{
    Car, CarParams, Forces, Kinematics, ParamError, TireContact, ANGLE_BOUND, NX, PHI, THETA, VEL,
    Z_S, Z_U,
};
use crate::modes::Modes;
use crate::ride::{N_WK, WK_FILTER, WK_REACH};
use crate::road::{EdgeTracker, Ramp, SquareWave};
use crate::solver::{pow_approx, Counters, Dopri5, Rhs, SolverError, Step, StepEnd};
use sim_base::blob::{BlobError, Reader, Writer};
use std::cell::Cell;
use std::sync::Arc;

mod config;
mod edges;
mod events;
#[cfg(test)]
mod events_tests;
mod exchange;
mod facade;
mod kink;
mod persist;
mod plant;
mod reversal;
mod sqrt_step;
mod stats;
mod step;
mod stepper;
mod tires;
mod wheels;

use crate::solver::{newton_root, quadratic_roots, quartic};
pub use config::{Config, Inputs, Method, RoadMode, X0_NAMES};
use edges::RoadEdges;
use events::Indicators;
pub use exchange::{
    derivatives, indicators, EventChange, ExchangeRun, Switches, N_INDICATORS, N_STATES,
};
pub use facade::Sim;
use kink::*;
use plant::*;
pub use plant::{NY, NY_RIDE};
use reversal::Reversals;
use stats::*;
pub use stats::{Stats, N_MAX};
use stepper::Stepper;
use wheels::Wheels;

/// How much tighter than the experiment's tolerance the solver runs with
/// the unilateral tire (MODEL.md §11).
const CONTACT_TOL_DIVISOR: f64 = 10.0;

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Solver(SolverError),
    /// more steps in one advance than any sane run needs
    TooManySteps {
        t: f64,
        steps: u64,
    },
    /// a model-exchange run was asked to integrate itself
    NotCoSimulation,
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Solver(e) => e.fmt(f),
            SimError::TooManySteps { t, steps } => {
                write!(
                    f,
                    "gave up at t = {t:?} s after {steps} solver steps in one call"
                )
            }
            SimError::NotCoSimulation => {
                f.write_str("a model-exchange run is integrated by the master, not by doStep")
            }
        }
    }
}

impl std::error::Error for SimError {}

impl From<SolverError> for SimError {
    fn from(e: SolverError) -> Self {
        SimError::Solver(e)
    }
}

/// The forces (Eqs. 1-4, 8-9) and the state derivative at `x` on the road
/// `road` with the actuator forces `f_act`, for outputs.
fn forces_at(car: &Car, x: &[f64; NX], road: &[f64; 4], f_act: &[f64; 4]) -> (Forces, [f64; NX]) {
    let mut dx = [0.0; NX];
    car.rhs(x, road, f_act, &mut dx);
    (car.forces(x, road, f_act), dx)
}

/// A time within round-off of `t` for a step of about `h`: a step ending
/// that close to a point ends on it, a root that close to one sits on it.
fn sliver(h: f64, t: f64) -> f64 {
    1e-9 * h + 4e-12 * (1.0 + t.abs())
}

/// Steps one `advance` may take before it gives up: a base, plus what the
/// tightest sane tolerance needs per simulated second (about 4000 here,
/// 20 000 with tire contact at 1e-12), many times over, capped so that no
/// single call blocks a master for long (a million steps with the ride
/// metrics take about a second).
fn max_steps(span: f64) -> u64 {
    (50_000.0 + 100_000.0 * span.max(0.0)).min(1_000_000.0) as u64
}

/// The current point: the last communication time, which the solver may
/// have passed, and the state there when known (otherwise it is read from
/// the dense output when asked for, see [`Sim::state_now`]; it is kept
/// when the solver is about to step on from a point it passed, so that a
/// failed step leaves it).
#[derive(Debug, Clone, Default)]
struct Now<const N: usize> {
    t: f64,
    x: Option<[f64; N]>,
}

impl<const N: usize> Now<N> {
    fn save(&self, w: &mut Writer, x: &[f64; N]) {
        w.f64(self.t);
        w.f64s(x);
    }

    fn load(r: &mut Reader) -> Result<Now<N>, BlobError> {
        let t = r.f64()?;
        let x: [f64; N] = r.f64s()?;
        if !t.is_finite() || !x.iter().all(|v| v.is_finite()) {
            return Err(BlobError::Invalid("current point"));
        }
        Ok(Now { t, x: Some(x) })
    }
}

/// A simulation run with `N` solver states (the layouts of `plant.rs`):
/// the driver of its parts, each of which owns its state.
#[derive(Debug, Clone)]
pub(crate) struct Run<const N: usize> {
    /// the configuration the run was started with
    cfg: Config,
    inputs: Inputs,
    /// shared with the output snapshots, which compute forces from it lazily
    car: Arc<Car>,
    /// the linear modes of `car`, computed at each start (MODEL.md §10)
    modes: Arc<Modes>,
    /// the solver, with the kinematics of its state
    stepper: Stepper<N>,
    /// the square wave's edges (time events) and the road of the last step
    road: RoadEdges,
    /// the statistics window and how far it has been taken
    stats: Window,
    /// damper reversals (state events) and the steps next to them
    reversals: Reversals,
    /// tire lift-off and touchdown (state events, with the unilateral tire)
    tires: Indicators<4>,
    now: Now<N>,
    /// the inputs changed at the current time: land on the next point
    inputs_changed: bool,
    started: bool,
}

impl<const N: usize> Run<N> {
    pub fn new(cfg: Config) -> Run<N> {
        let car = Arc::new(Car::new(&cfg.car));
        Run {
            car,
            modes: Arc::default(),
            stepper: Stepper::new(cfg.tolerance, [1.0; N]),
            road: RoadEdges::new(None),
            stats: Window::starting_at(0.0),
            reversals: Reversals::default(),
            tires: Indicators::default(),
            now: Now::default(),
            inputs_changed: false,
            started: false,
            inputs: Inputs::default(),
            cfg,
        }
    }

    /// Validates the configuration and puts the run at (t0, x0).
    pub fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        self.cfg.validate()?;
        sim_base::check("start time", t0, true, "must be finite")?;
        self.car = Arc::new(Car::new(&self.cfg.car));
        self.modes = Arc::new(Modes::of(&self.car));
        let tol = self.tol();
        self.stepper = Stepper::new(tol, weights::<N>());
        let mut y = [0.0; N];
        y[..NX].copy_from_slice(&self.cfg.x0);
        self.stepper.restart(t0, y);
        self.road = RoadEdges::new(match self.cfg.road_mode {
            RoadMode::SquareWave => Some(EdgeTracker::new(&self.cfg.wave, t0)),
            RoadMode::External => None,
        });
        self.stats = Window::starting_at(t0);
        self.reversals = Reversals::default();
        self.now = Now { t: t0, x: Some(y) };
        self.inputs_changed = false;
        self.road.seg = self.solver_road();
        self.started = true;
        if t0 >= self.cfg.stats_t_start {
            self.open_window();
        }
        self.reversals.du = Indicators::of(&self.du_now());
        self.tires = Indicators::of(&self.lift_now());
        Ok(())
    }

    /// The inputs in force.
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Current time (the last communication point).
    pub fn t(&self) -> f64 {
        self.now.t
    }

    /// The solver state at the current time: the step's end, or its dense
    /// output when the solver has looked ahead (a communication point inside
    /// a step costs nothing until something is read there).
    fn state_now(&self) -> [f64; N] {
        self.now.x.unwrap_or_else(|| self.state_at(self.now.t))
    }

    /// The solver state `y` in the model-exchange layout (`exchange.rs`):
    /// the mechanical states, the W_k states (0 without the ride metrics),
    /// the quadratures; and what moves them.
    fn full_of(&self, y: &[f64; N]) -> ([f64; N_STATES], Switches) {
        let mut full = [0.0; N_STATES];
        if rides(N) {
            full.copy_from_slice(&y[..N_STATES]);
        } else {
            full[..NX].copy_from_slice(&y[..NX]);
            full[q(N_STATES)] = y[q(N)];
        }
        let on = Switches {
            ride: rides(N),
            window: self.stats.open,
        };
        (full, on)
    }

    /// Mechanical state at the current time (positions, then velocities).
    pub fn x(&self) -> [f64; NX] {
        let y = self.state_now();
        std::array::from_fn(|i| y[i])
    }

    /// The state at `a` within the solver's last step: its start, its end,
    /// or its dense output between.
    fn state_at(&self, a: f64) -> [f64; N] {
        if a == self.stepper.last_step().0 {
            *self.stepper.step_start_state()
        } else if a == self.stepper.t() {
            *self.stepper.y()
        } else {
            self.stepper.dense(a)
        }
    }

    /// Whether the run is finite: the solver's state. Everything else
    /// follows from it: the state now and the statistics come from the
    /// dense output of accepted steps, whose stages are finite (a trial with
    /// a non-finite stage counts as rejected), and maxima of finite values.
    pub fn is_finite(&self) -> bool {
        all_finite(self.stepper.y())
    }

    /// The solver's tolerance: the experiment's, tighter with the
    /// unilateral tire, whose flights let small errors grow (MODEL.md §11).
    fn tol(&self) -> f64 {
        if self.car.unilateral() {
            self.cfg.tolerance / CONTACT_TOL_DIVISOR
        } else {
            self.cfg.tolerance
        }
    }

    pub fn counters(&self) -> Counters {
        self.stepper.work()
    }

    /// New inputs from the master at the current time; the solver keeps its
    /// step size, and its FSAL stage too if nothing changed.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        let same = |a: &[Ramp; 4], b: &[Ramp; 4]| a.iter().zip(b).all(|(x, y)| x.same_signal(y));
        // the road inputs count only when the road is external
        let road_used = self.cfg.road_mode == RoadMode::External;
        let road_same = !road_used || same(&inputs.road, &self.inputs.road);
        let changed = !(road_same && same(&inputs.f_act, &self.inputs.f_act));
        if changed {
            self.rewind();
            self.stepper.invalidate_rhs();
            self.inputs_changed = true;
            if self.stats.open && road_used {
                // the tire extensions before and after the road's jump
                self.note_tire_extension();
            }
        }
        self.inputs = inputs;
        if changed {
            if self.stats.open && road_used {
                self.note_tire_extension();
            }
            // the wheels on the new road
            self.tires = Indicators::of(&self.lift_now());
        }
    }

    /// Road heights at the current time (after the jump, at an edge).
    pub fn road_now(&self) -> [f64; 4] {
        if self.stepper.t() > self.now.t {
            // inside the solver's last step: the road of that step
            return self.road.seg;
        }
        self.solver_road()
    }

    fn f_act_now(&self) -> [f64; 4] {
        self.inputs.f_act.map(|r| r.at(self.now.t))
    }

    /// The car, shared (for output snapshots).
    pub fn car(&self) -> &Arc<Car> {
        &self.car
    }

    /// The linear modes of the car (MODEL.md §10), shared (for output
    /// snapshots); all zero before a start.
    pub fn modes(&self) -> &Arc<Modes> {
        &self.modes
    }

    /// Actuator forces applied now.
    pub fn f_act(&self) -> [f64; 4] {
        self.f_act_now()
    }

    /// Forces and accelerations at the current state (for outputs).
    pub fn forces(&self) -> (Forces, [f64; NX]) {
        forces_at(&self.car, &self.x(), &self.road_now(), &self.f_act_now())
    }

    /// The next time the right-hand side changes on its own: a road edge or
    /// the opening of the statistics window.
    fn next_break(&self) -> f64 {
        let mut t = f64::INFINITY;
        if let Some(e) = &self.road.edges {
            t = t.min(e.next_edge());
        }
        if !self.stats.open {
            t = t.min(self.cfg.stats_t_start);
        }
        t
    }

    /// Integrates to `t_end` and makes it the current time. With look-ahead
    /// (square-wave road, unchanged inputs) a point inside a solver step is
    /// read from its dense output; otherwise the solver lands on `t_end`.
    #[inline]
    pub fn advance(&mut self, t_end: f64) -> Result<(), SimError> {
        if t_end <= self.now.t {
            return Ok(());
        }
        if self.stepper.t() >= t_end {
            // inside the solver's last step already (a fine grid, mostly):
            // nothing to integrate
            self.inputs_changed = false;
            self.arrive(t_end);
            return Ok(());
        }
        self.advance_steps(t_end)
    }

    /// Makes `t_end`, inside the solver's last step or at its end, the
    /// current time: the state and the rest of the statistics are read
    /// there when asked for.
    #[inline]
    fn arrive(&mut self, t_end: f64) {
        self.now.t = t_end;
        self.now.x = None;
    }

    /// [`Sim::advance`] when the solver has to step.
    #[inline(never)]
    fn advance_steps(&mut self, t_end: f64) -> Result<(), SimError> {
        let look_ahead = self.cfg.look_ahead
            && self.cfg.solver == Method::Dopri5
            && self.road.edges.is_some()
            && !self.inputs_changed;
        self.inputs_changed = false;
        let mut steps = 0u64;
        // set at the first step (most calls on a fine grid take none)
        let mut budget = 0;
        loop {
            if self.stepper.t() >= t_end {
                self.arrive(t_end);
                return Ok(());
            }
            if self.now.x.is_none() && self.stepper.t() > self.now.t {
                // the step about to be taken replaces the dense output that
                // holds the current state: keep it, in case the step fails
                self.now.x = Some(self.state_now());
            }
            self.track_to(self.stepper.t());
            steps += 1;
            if steps == 1 {
                budget = max_steps(t_end - self.now.t);
            }
            if steps > budget {
                return Err(SimError::TooManySteps {
                    t: self.stepper.t(),
                    steps,
                });
            }
            let brk = self.next_break();
            let limit = if look_ahead { brk } else { t_end.min(brk) };
            self.road.seg = self.solver_road();
            match self.cfg.solver {
                Method::Dopri5 => self.dopri_step(limit, t_end)?,
                Method::Rk4 => self.rk4_step(limit)?,
            }
            if self.stepper.t() <= t_end {
                self.track_to(self.stepper.t());
            }
            if self.stepper.t() >= brk {
                self.cross_break(brk);
            }
        }
    }

    /// Road heights the solver is using now.
    fn solver_road(&self) -> [f64; 4] {
        match &self.road.edges {
            Some(e) => e.heights(),
            None => self.inputs.road.map(|r| r.at(self.stepper.t())),
        }
    }

    /// Back to the current time when the solver has looked ahead and the
    /// inputs have changed since.
    fn rewind(&mut self) {
        if self.stepper.t() == self.now.t {
            return;
        }
        let t = self.now.t;
        // the statistics up to now, then the solver back here
        let x = self.state_now();
        self.track_to_state(t, &x);
        self.stepper.restart(t, x);
        self.now.x = Some(x);
        self.stats.tracked_to = t;
        if self.road.edges.is_some() {
            self.road.edges = Some(EdgeTracker::new(&self.cfg.wave, t));
        }
        if self.stats.open && t < self.cfg.stats_t_start {
            self.stats.close();
        }
        self.reversals.du = Indicators::of(&self.du_now());
        self.reversals.kink = KinkGrowth::NONE;
        self.tires = Indicators::of(&self.lift_now());
    }

    fn cross_break(&mut self, brk: f64) {
        debug_assert_eq!(self.stepper.t(), brk, "a step never passes its limit");
        let edge = self
            .road
            .edges
            .as_ref()
            .is_some_and(|e| e.next_edge() <= brk);
        if edge && self.stats.open {
            // the tire extensions on the road before the edge
            self.note_tire_extension();
        }
        if let Some(e) = &mut self.road.edges {
            if e.next_edge() <= brk {
                e.cross();
                self.stepper.invalidate_rhs();
                // every edge kicks the wheels alike: start with the step that
                // worked after the last one instead of being rejected down to it
                if self.road.h_after > 0.0 {
                    self.stepper
                        .propose(self.stepper.step_proposal().min(self.road.h_after));
                }
                self.reversals.kink = KinkGrowth::NONE;
                self.road.pending = true;
                if self.stats.open {
                    self.note_tire_extension();
                }
                // the wheels on the new road: a touchdown at the edge
                self.tires = Indicators::of(&self.lift_now());
            }
        }
        if !self.stats.open && brk >= self.cfg.stats_t_start {
            self.open_window();
        }
    }
}

/// Whether every value is finite: x * 0 is 0 for a finite x and NaN
/// otherwise, summed in two lanes without an early exit (so that it
/// vectorises; this runs after every step).
#[inline]
fn all_finite<const K: usize>(v: &[f64; K]) -> bool {
    let mut lanes = [0.0f64; 2];
    for (i, x) in v.iter().enumerate() {
        lanes[i % 2] += x * 0.0;
    }
    lanes[0] + lanes[1] == 0.0
}

#[cfg(test)]
mod tests {
    use super::{Config, Inputs, Ramp, Sim};

    /// A master that sets an unchanged constant input at every step (new
    /// anchor time, same signal) changes neither the run nor its cost: the
    /// solver keeps its look-ahead and its FSAL stage. A changed value does
    /// restart it.
    #[test]
    fn unchanged_inputs_set_again_cost_nothing() {
        let run = |reset: Option<f64>| {
            let mut sim = Sim::new(Config::default());
            sim.start(0.0).unwrap();
            for k in 1..=2000 {
                let t = (k - 1) as f64 * 1e-3;
                if let Some(f) = reset {
                    // f = 0: the same constant each time; else alternating
                    let value = f * (k % 2) as f64;
                    let f_act = [Ramp {
                        value,
                        slope: 0.0,
                        t0: t,
                    }; 4];
                    sim.set_inputs(Inputs {
                        f_act,
                        ..*sim.inputs()
                    });
                }
                sim.advance(k as f64 * 1e-3).unwrap();
            }
            (sim.x().to_vec(), sim.counters())
        };
        let (x_free, c_free) = run(None);
        let (x_set, c_set) = run(Some(0.0));
        assert_eq!(x_set, x_free);
        assert_eq!(c_set, c_free);
        let (_, c_new) = run(Some(1e-9));
        assert!(c_new.nfev > c_free.nfev + 1000, "{c_new:?} vs {c_free:?}");
    }

    /// A start a hair away from rest (within the tolerance of 0) runs: the
    /// first step no longer falls below the smallest step the solver takes.
    #[test]
    fn a_start_within_the_tolerance_of_rest_runs() {
        for (i, v) in [(0, 1e-10), (1, 1e-10), (7, -1e-12), (3, 1e-9)] {
            let mut cfg = Config::default();
            cfg.x0[i] = v;
            let mut sim = Sim::new(cfg);
            sim.start(0.0).unwrap();
            sim.advance(0.5)
                .unwrap_or_else(|e| panic!("x0[{i}] = {v:e}: {e}"));
            assert!(sim.counters().accepted > 10, "x0[{i}] = {v:e}");
        }
    }

    /// With the square-wave road, the road inputs are not used: setting
    /// them, even to a new value at every step, changes neither the run nor
    /// its cost.
    #[test]
    fn unused_road_inputs_cost_nothing() {
        let run = |set: bool| {
            let mut sim = Sim::new(Config::default());
            sim.start(0.0).unwrap();
            for k in 1..=2000 {
                if set {
                    let value = 0.01 * (k % 2) as f64;
                    let road = [Ramp {
                        value,
                        slope: 0.0,
                        t0: (k - 1) as f64 * 1e-3,
                    }; 4];
                    sim.set_inputs(Inputs {
                        road,
                        ..*sim.inputs()
                    });
                }
                sim.advance(k as f64 * 1e-3).unwrap();
            }
            (sim.x(), sim.counters())
        };
        assert_eq!(run(true), run(false));
    }
}
