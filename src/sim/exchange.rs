//! The run as Model Exchange (SPEC 2.1, docs/MODEL.md §13): the master owns
//! the time and the 28 continuous states and integrates them with its own
//! solver; this part gives their derivatives (the same `Plant` as the
//! co-simulation solver, in the layout with the ride metrics), the event
//! indicators (damper reversals, tire lift-off and touchdown), the time
//! events (road edges, the opening of the statistics window), and the
//! statistics of the points the master hands over.

use super::*;

/// Continuous states in Model Exchange: always the layout with the ride
/// metrics (modelDescription.xml declares a fixed number); with
/// `ride_metrics = false` the filter's and its statistics' derivatives are 0.
pub const N_STATES: usize = NY_RIDE;

/// Event indicators: u-dot_j (damper reversals), then k_tire v_j - L0_j
/// (lift-off and touchdown with the unilateral tire; 1 with the linear one).
pub const N_INDICATORS: usize = 8;

/// The event indicators at the car's state `x` on road heights `road`:
/// u-dot_j, then the lift indicators k_tire v_j - L0_j (1 with the linear
/// tire, which never lifts off). The run and the output snapshot both use it.
pub fn indicators(car: &Car, x: &[f64; NX], road: &[f64; 4]) -> [f64; N_INDICATORS] {
    let du = car.kinematics(x).du;
    std::array::from_fn(|i| match i {
        0..4 => du[i],
        _ if car.unilateral() => {
            let j = i - 4;
            car.lift_indicator(j, x[Z_U + j] - road[j])
        }
        _ => 1.0,
    })
}

/// A run whose states a master integrates.
#[derive(Debug, Clone)]
pub struct ExchangeRun {
    cfg: Config,
    inputs: Inputs,
    car: Arc<Car>,
    modes: Arc<Modes>,
    t: f64,
    y: [f64; N_STATES],
    /// the square wave's edges; the road changes only at its time events
    edges: Option<EdgeTracker>,
    /// the statistics window: maxima and wheels over the points handed over
    stats: Window,
    /// the last point handed over: its time and lift indicators
    last: Option<(f64, [f64; 4])>,
    /// derivative evaluations (a Cell: `derivatives` takes `&self`)
    nfev: Cell<u64>,
    points: u64,
    events: u64,
}

/// Which parts of the state vector move: the ride metrics' (`ride_metrics`)
/// and the quadratures' (the statistics window is open).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Switches {
    pub ride: bool,
    pub window: bool,
}

/// dy/dt of the model-exchange states `y` (the layout with the ride
/// metrics) on road heights `road` and actuator forces `f_act`: the
/// co-simulation solver's right-hand side (`Plant`), with the ride
/// metrics' part at 0 when they are off.
pub fn derivatives(
    car: &Car,
    on: Switches,
    y: &[f64; N_STATES],
    road: &[f64; 4],
    f_act: &[f64; 4],
) -> [f64; N_STATES] {
    let plant = Plant::<N_STATES> {
        car,
        road: road.map(Ramp::constant),
        f_act: f_act.map(Ramp::constant),
        ramps: false,
        road_value: *road,
        f_act_value: *f_act,
        quadrature: on.window,
        last: Cell::new(None),
    };
    let mut dy = [0.0; N_STATES];
    // the time only enters through ramps, which there are none of
    plant.rhs(0.0, y, &mut dy);
    if !on.ride {
        dy[WK..WK + N_WK].fill(0.0);
        dy[QW..].fill(0.0);
    }
    dy
}

/// What one event leaves (the model side of fmi2NewDiscreteStates; the
/// glue finds by itself whether the states changed).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventChange {
    pub next_time: Option<f64>,
}

impl ExchangeRun {
    /// A run of `cfg` at (t0, x0), the filter and the quadratures at 0;
    /// refuses a configuration the co-simulation run would refuse.
    pub fn started(cfg: Config, inputs: Inputs, t0: f64) -> Result<ExchangeRun, ParamError> {
        cfg.validate()?;
        sim_base::check("start time", t0, true, "must be finite")?;
        let car = Arc::new(Car::new(&cfg.car));
        let mut y = [0.0; N_STATES];
        y[..NX].copy_from_slice(&cfg.x0);
        let mut run = ExchangeRun {
            modes: Arc::new(Modes::of(&car)),
            car,
            inputs,
            t: t0,
            y,
            edges: match cfg.road_mode {
                RoadMode::SquareWave => Some(EdgeTracker::new(&cfg.wave, t0)),
                RoadMode::External => None,
            },
            stats: Window::starting_at(t0),
            last: None,
            nfev: Cell::new(0),
            points: 0,
            events: 0,
            cfg,
        };
        if t0 >= run.cfg.stats_t_start {
            run.open_window();
        }
        Ok(run)
    }

    /// Starts again at (t0, x0) with the configuration it has.
    pub fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        *self = ExchangeRun::started(self.cfg.clone(), self.inputs, t0)?;
        Ok(())
    }

    pub fn t(&self) -> f64 {
        self.t
    }

    pub fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    pub fn states(&self) -> &[f64; N_STATES] {
        &self.y
    }

    pub fn set_states(&mut self, y: &[f64]) {
        self.y.copy_from_slice(y);
    }

    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Inputs hold their value (input derivatives do not apply in ME).
    pub fn set_inputs(&mut self, inputs: Inputs) {
        self.inputs = inputs;
    }

    /// Typical magnitudes, for the master's error control: 0.1 m and 0.1
    /// rad of travel, 1 m/s and 1 rad/s; the W_k states are accelerations
    /// (10 m/s2); the quadratures grow with the window to about 20 s times
    /// a_z_s^2 (10 m2/s4) and F_t^2 (1e6 N2).
    pub fn nominals() -> [f64; N_STATES] {
        std::array::from_fn(|i| match i {
            _ if i < NX / 2 => 0.1,
            _ if i < NX => 1.0,
            _ if i < WK + N_WK => 10.0,
            _ if i < QT => 200.0,
            _ => 2e7,
        })
    }

    /// The road heights now (the square wave's of the current half periods).
    pub fn road_now(&self) -> [f64; 4] {
        match &self.edges {
            Some(e) => e.heights(),
            None => self.inputs.road.map(|r| r.value),
        }
    }

    pub fn f_act(&self) -> [f64; 4] {
        self.inputs.f_act.map(|r| r.value)
    }

    /// dy/dt at the current time and states (Eqs. 1-9, MODEL.md §12).
    pub fn derivatives(&self) -> [f64; N_STATES] {
        self.nfev.set(self.nfev.get() + 1);
        derivatives(
            &self.car,
            self.switches(),
            &self.y,
            &self.road_now(),
            &self.f_act(),
        )
    }

    /// What the derivatives depend on besides the state.
    pub fn switches(&self) -> Switches {
        Switches {
            ride: self.cfg.ride_metrics,
            window: self.stats.open,
        }
    }

    /// u-dot_j, then the lift indicators (positive in flight).
    pub fn event_indicators(&self) -> [f64; N_INDICATORS] {
        let x: &[f64; NX] = self.y[..NX].try_into().expect("14 states");
        indicators(&self.car, x, &self.road_now())
    }

    /// The time events after now: the next road edge, the window's opening.
    fn next_time(&self) -> Option<f64> {
        let edge = self.edges.as_ref().map_or(f64::INFINITY, |e| e.next_edge());
        let window = if self.stats.open {
            f64::INFINITY
        } else {
            self.cfg.stats_t_start
        };
        let t = edge.min(window);
        t.is_finite().then_some(t)
    }

    /// The event at the current time: crosses the road edges due, opens the
    /// statistics window when its time has come.
    pub fn update(&mut self) -> EventChange {
        self.events += 1;
        let due = |t_event: f64, t: f64| t_event <= t + 1e-12 * (1.0 + t.abs());
        if let Some(e) = &mut self.edges {
            // a master that moved the time far on (or set it anywhere) gets
            // the half periods of that time at once, not edge by edge
            // (within the times whose half periods an i64 counts exactly)
            let far = due(e.next_edge(), self.t - 0.5 / self.cfg.wave.f);
            if far && (2.0 * self.cfg.wave.f * self.t).abs() < 2f64.powi(52) {
                *e = EdgeTracker::new(&self.cfg.wave, self.t - 1e-9 * (1.0 + self.t.abs()));
            }
            // the edges of the four corners at this time, each once
            for _ in 0..8 {
                if !due(e.next_edge(), self.t) {
                    break;
                }
                e.cross();
            }
        }
        if !self.stats.open && due(self.cfg.stats_t_start, self.t) {
            // the quadratures start from 0 (their derivatives were 0 until
            // now, so they are 0 unless the master's solver drifted)
            self.y[q(N_STATES)..].fill(0.0);
            self.open_window();
        }
        EventChange {
            next_time: self.next_time(),
        }
    }

    /// The window opens at the current point.
    fn open_window(&mut self) {
        self.stats = Window::starting_at(self.t);
        self.stats.open = true;
        self.last = None;
        self.take_point();
    }

    /// The current point is one of the trajectory: the maxima, the wheels'
    /// extremes and their time in flight take it.
    pub fn completed_step(&mut self) {
        self.points += 1;
        if self.stats.open {
            self.take_point();
        }
    }

    fn take_point(&mut self) {
        let x: [f64; NX] = self.y[..NX].try_into().expect("14 states");
        for (m, &i) in self.stats.max.iter_mut().zip(&MAX_INDEX) {
            *m = m.max(x[i].abs());
        }
        let road = self.road_now();
        let w = &mut self.stats.wheels;
        w.take(&self.car, &x, &road, self.cfg.ride_metrics);
        let lift: [f64; 4] =
            std::array::from_fn(|j| self.car.lift_indicator(j, x[Z_U + j] - road[j]));
        if let Some((t_last, lift_last)) = self.last {
            // between two points the master stops on every lift-off and
            // touchdown, so a wheel flies throughout or not at all: the end
            // farther from an event (the larger |indicator|) tells which
            for j in 0..4 {
                let z = if lift_last[j].abs() > lift[j].abs() {
                    lift_last[j]
                } else {
                    lift[j]
                };
                if self.car.unilateral() && z > 0.0 {
                    w.airborne[j] += self.t - t_last;
                }
            }
        }
        self.stats.tracked_to = self.t;
        self.last = Some((self.t, lift));
    }

    /// The statistics over the window so far (MODEL.md §13: the maxima of
    /// the points handed over, the RMS from the quadrature states).
    pub fn stats(&self) -> Stats {
        let span = self.t - self.cfg.stats_t_start;
        if !self.stats.open || span < 0.0 {
            return Stats::default();
        }
        let quad = &self.y[q(N_STATES)..];
        window_stats(
            &self.car,
            span,
            self.stats.max,
            &self.stats.wheels,
            quad,
            self.cfg.ride_metrics,
        )
    }

    pub fn x(&self) -> [f64; NX] {
        self.y[..NX].try_into().expect("14 states")
    }

    pub fn state_and_stats(&self) -> ([f64; N_STATES], Switches, Stats) {
        (self.y, self.switches(), self.stats())
    }

    /// Forces and accelerations at the current state (for outputs).
    pub fn forces(&self) -> (Forces, [f64; NX]) {
        forces_at(&self.car, &self.x(), &self.road_now(), &self.f_act())
    }

    pub fn is_started(&self) -> bool {
        true
    }

    /// A model-exchange run is integrated by its master.
    pub fn advance(&mut self, _t_end: f64) -> Result<(), SimError> {
        Err(SimError::NotCoSimulation)
    }

    pub fn car(&self) -> &Arc<Car> {
        &self.car
    }

    pub fn modes(&self) -> &Arc<Modes> {
        &self.modes
    }

    /// Derivative evaluations, and the points handed over as steps.
    pub fn counters(&self) -> Counters {
        Counters {
            nfev: self.nfev.get(),
            accepted: self.points,
            rejected: 0,
        }
    }

    pub fn events(&self) -> u64 {
        self.events
    }

    pub fn is_finite(&self) -> bool {
        self.t.is_finite() && all_finite(&self.y)
    }

    pub fn save(&self, w: &mut Writer) {
        self.inputs.save(w);
        w.f64(self.t);
        w.f64s(&self.y);
        w.bool(self.edges.is_some());
        if let Some(e) = &self.edges {
            e.save(w);
        }
        self.stats.save(w);
        w.bool(self.last.is_some());
        let (t_last, lift) = self.last.unwrap_or((0.0, [0.0; 4]));
        w.f64(t_last);
        w.f64s(&lift);
        w.u64(self.nfev.get());
        w.u64(self.points);
        w.u64(self.events);
    }

    /// The inverse of [`ExchangeRun::save`], for a configuration read before it.
    pub fn load(cfg: Config, r: &mut Reader) -> Result<ExchangeRun, BlobError> {
        let inputs = Inputs::load(r)?;
        let t = r.f64()?;
        let mut run = ExchangeRun::started(cfg, inputs, t).map_err(BlobError::Parameter)?;
        run.y = r.f64s()?;
        let has_edges = r.bool()?;
        run.edges = if has_edges {
            Some(EdgeTracker::load(&run.cfg.wave, r)?)
        } else {
            None
        };
        run.stats = Window::load(r)?;
        let has_last = r.bool()?;
        let t_last = r.f64()?;
        let lift: [f64; 4] = r.f64s()?;
        run.last = has_last.then_some((t_last, lift));
        run.nfev = Cell::new(r.u64()?);
        run.points = r.u64()?;
        run.events = r.u64()?;
        let square = run.cfg.road_mode == RoadMode::SquareWave;
        if !run.is_finite() || has_edges != square || !all_finite(&[t_last]) || !all_finite(&lift) {
            return Err(BlobError::Invalid("model-exchange state"));
        }
        Ok(run)
    }
}
