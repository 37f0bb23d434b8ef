//! A running simulation of the car: model + road + solver + permanent-regime
//! statistics (SPEC 1.4-1.6). This is what the FMI layer drives, and what the
//! native runner and the tests drive directly; it knows nothing of FMI.

use crate::model::{Car, CarParams, Forces, Kinematics, ParamError, NX, PHI, THETA, VEL, Z_S, Z_U};
use crate::road::{EdgeTracker, Ramp, SquareWave};
use crate::solver::{pow_approx, rk4_step, Counters, Dopri5, Rhs, SolverError};
use sim_base::blob::{BlobError, Reader, Writer};
use std::cell::Cell;
use std::sync::Arc;

/// Solver state size: the 14 mechanical states, the quadrature of a_z_s^2
/// and one idle component (always 0, out of the error control) that makes
/// the solver's loops run over pairs: with it they vectorise, 8% fewer
/// instructions per run.
pub const NY: usize = NX + 2;
const Q: usize = NX;
const PAD: usize = NX + 1;

/// Positions whose maxima are tracked (SPEC 1.6): z_s, phi, theta, z_u_fl..rr.
pub const N_MAX: usize = 7;

/// Road source (Integer parameter `road_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadMode {
    /// inputs road_in_* held (or ramped) over a communication step
    External = 0,
    /// square wave of paper Eq. 10
    SquareWave = 1,
}

/// Integration method (Integer parameter `solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// adaptive Dormand-Prince 5(4), error controlled by the tolerance
    Dopri5 = 0,
    /// classical RK4 with the fixed step `rk4_step`
    Rk4 = 1,
}

/// Everything fixed before a run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub car: CarParams,
    /// 1 = square wave, 0 = external (stored as given, checked by `validate`)
    pub road_mode: i32,
    pub wave: SquareWave,
    pub stats_t_start: f64,
    /// 0 = DOPRI5, 1 = RK4
    pub solver: i32,
    pub rk4_step: f64,
    /// stop on every damper reversal (root of u-dot_j) instead of stepping over it
    pub damper_events: bool,
    /// take the steps next to a reversal in r = sqrt|t - t*| (with damper_events)
    pub sqrt_substitution: bool,
    /// with the square-wave road, let the solver step past communication
    /// points and read them from its dense output
    pub look_ahead: bool,
    /// initial positions and velocities, in state order
    pub x0: [f64; NX],
    /// relative and absolute tolerance (fmi2SetupExperiment)
    pub tolerance: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            car: CarParams::default(),
            road_mode: 1,
            wave: SquareWave::default(),
            stats_t_start: 10.0,
            solver: 0,
            rk4_step: 1e-3,
            damper_events: true,
            sqrt_substitution: false,
            look_ahead: true,
            x0: [0.0; NX],
            tolerance: 1e-6,
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<(), ParamError> {
        use sim_base::check;
        self.car.validate()?;
        let mode = self.road_mode as f64;
        check(
            "road_mode",
            mode,
            matches!(self.road_mode, 0 | 1),
            "must be 0 (external) or 1 (square wave)",
        )?;
        if self.road_mode == 1 {
            self.wave.validate()?;
        }
        check(
            "stats_t_start",
            self.stats_t_start,
            self.stats_t_start >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "solver",
            self.solver as f64,
            matches!(self.solver, 0 | 1),
            "must be 0 (DOPRI5) or 1 (RK4)",
        )?;
        // every range the variable table declares (min/max of modelDescription.xml),
        // finiteness included
        crate::vars::check_ranges(self)?;
        for (name, v) in [("phi_0", self.x0[PHI]), ("theta_0", self.x0[THETA])] {
            check(name, v, v.abs() < 1.5, "must be in (-1.5, 1.5) rad")?;
        }
        check(
            "tolerance",
            self.tolerance,
            self.tolerance > 0.0 && self.tolerance < 1.0,
            "must be in (0, 1)",
        )?;
        Ok(())
    }

    fn road_mode(&self) -> RoadMode {
        if self.road_mode == 0 {
            RoadMode::External
        } else {
            RoadMode::SquareWave
        }
    }

    fn method(&self) -> Method {
        if self.solver == 1 {
            Method::Rk4
        } else {
            Method::Dopri5
        }
    }
}

/// External inputs: road heights and actuator forces, each a value and a
/// slope from the time it was given.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    pub road: [Ramp; 4],
    pub f_act: [Ramp; 4],
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Param(ParamError),
    Solver(SolverError),
    /// more steps in one advance than any sane run needs
    TooManySteps {
        t: f64,
        steps: u64,
    },
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Param(e) => e.fmt(f),
            SimError::Solver(e) => e.fmt(f),
            SimError::TooManySteps { t, steps } => {
                write!(
                    f,
                    "gave up at t = {t:?} s after {steps} solver steps in one call"
                )
            }
        }
    }
}

impl From<ParamError> for SimError {
    fn from(e: ParamError) -> Self {
        SimError::Param(e)
    }
}
impl From<SolverError> for SimError {
    fn from(e: SolverError) -> Self {
        SimError::Solver(e)
    }
}

/// How far, in steps, the dense output of the last step is extrapolated to
/// predict a damper reversal. Six, not fewer: the first step after a
/// reversal is short (see [`kink_step`]), and when the other axle reverses
/// a few tenths of a millisecond later (as it does on the default road),
/// a shorter look misses it and the next step is thrown away across it.
const MAX_EXTRAPOLATION: f64 = 6.0;

/// How far past the proposed step, relative to it, a reversal is looked
/// for: a step that would end within the approach gap before a kink is cut
/// to end where the gap starts, instead of ending close to the kink and
/// being rejected by the error the kink adds to it. The gap of
/// [`approach_gap`] is at most the largest rho of [`APPROACH_RHO`] times a
/// step; where the last step before the kink is longer than that (a weak
/// kink), a kink farther out goes unseen until the next step.
const SEARCH_AHEAD: f64 = 1.0 + APPROACH_RHO[APPROACH_RHO.len() - 1];

/// Error constants of a DOPRI5 step next to a damper reversal, where the
/// acceleration has a term c |t - t*|^(1/2): the 5th-order weights
/// integrate (t* - t)^(1/2) over a step of size H that ends on t* with error
/// KINK_END c H^1.5 (2/3 - sum b_i (1 - c_i)^(1/2)), where the embedded
/// estimate sees only 0.0027 c H^1.5, six times less; and t^(1/2) over a
/// step that starts on t* with error KINK_START c H^1.5 (2/3 - sum b_i
/// c_i^(1/2)), where the estimate sees 0.0003 c H^1.5, 37 times less. So
/// the steps on both sides of a reversal are sized by these, not by the
/// estimate.
const KINK_END: f64 = 0.015_966_821_928_333;
const KINK_START: f64 = 0.011_287_238_931_706;

/// The error a step may make in a wheel velocity `v` next to a reversal:
/// the tolerance's scale of that component with the controller's safety
/// factor.
fn kink_allowance(tol: f64, v: f64) -> f64 {
    0.9 * tol * (1.0 + v.abs())
}

/// A time within round-off of `t` for a step of about `h`: a step ending
/// that close to a point ends on it, a root that close to one sits on it.
fn sliver(h: f64, t: f64) -> f64 {
    1e-9 * h + 4e-12 * (1.0 + t.abs())
}

/// The step of size H ending on (or starting at) a reversal of strength
/// `c` whose error `kappa` c H^1.5 in the wheel velocity `v` fits the
/// tolerance with the controller's safety factor.
fn kink_step(kappa: f64, c: f64, tol: f64, v: f64) -> f64 {
    if c > 0.0 {
        pow_approx(kink_allowance(tol, v) / (kappa * c), 2.0 / 3.0)
    } else {
        f64::INFINITY
    }
}

/// The steps after a damper reversal at t*, where the acceleration has a
/// term C (t - t*)^(1/2): a step of size h that starts at distance d = t -
/// t* errs by C h^1.5 T(d/h), T the quadrature error of the DOPRI5 weights
/// on (rho + s)^(1/2), s in [0, 1]. T(0) = KINK_START, and T falls as
/// rho^-4.5, so the steps may grow back fast; the embedded estimate, which
/// scales like the kink's error, not like h^5, would let them grow only
/// slowly. `c` is C over the error allowed (0: no reversal to mind),
/// `h_ref` the step in use before the reversal, to grow back to.
#[derive(Debug, Clone, Copy, PartialEq)]
struct KinkGrowth {
    t_star: f64,
    c: f64,
    h_ref: f64,
}

/// The share of the tolerance that the kink's error may take in the steps
/// that grow back after it (the rest is their smooth error's).
const KINK_GROWTH_SHARE: f64 = 0.3;

/// rho^-1.5 T(rho) at rho = 2^(k/2), k = -12..=8 (see [`KinkGrowth`]).
const KINK_GROWTH_V: [f64; 21] = [
    2.013_639_400_7,
    0.972_590_234_03,
    0.450_488_958_69,
    0.198_437_294_04,
    0.082_329_166_195,
    0.031_823_729_488,
    0.011_326_726_565,
    3.667_784_474e-3,
    1.068_556_492e-3,
    2.775_907_570e-4,
    6.397_478_997e-5,
    1.308_198_528e-5,
    2.388_313_078e-6,
    3.939_781_458e-7,
    5.969_323_622e-8,
    8.461_738_777e-9,
    1.142_614_725e-9,
    1.492_868_830e-10,
    1.910_286_354e-11,
    2.414_582_928e-12,
    3.031_186_413e-13,
];

impl KinkGrowth {
    const NONE: KinkGrowth = KinkGrowth {
        t_star: 0.0,
        c: 0.0,
        h_ref: 0.0,
    };

    /// The largest step from `t` (on the grid of [`KINK_GROWTH_V`]) whose
    /// error from the kink, c d^1.5 V(d/h), fits: d / rho for the smallest
    /// tabulated rho with V(rho) <= 1 / (c d^1.5).
    fn step(&self, t: f64) -> f64 {
        let d = t - self.t_star;
        if d <= 0.0 {
            return 0.0;
        }
        let bound = KINK_GROWTH_SHARE / (self.c * d * d.sqrt());
        let k = KINK_GROWTH_V
            .iter()
            .position(|&v| v <= bound)
            .unwrap_or(KINK_GROWTH_V.len() - 1);
        // d / rho with rho = 2^(e/2): whole powers of two, and 1/sqrt 2 for odd e
        let e = k as i32 - 12;
        let r = d * 0.5f64.powi(e.div_euclid(2));
        if e.rem_euclid(2) == 1 {
            r * std::f64::consts::FRAC_1_SQRT_2
        } else {
            r
        }
    }
}

/// The distance before a kink at which a step from distance `span` should
/// end: the smallest gap d = rho H (rho on a grid, H = span / (1 + rho))
/// whose step's kink error c H^1.5 T_pre(rho) takes no more than
/// KINK_GROWTH_SHARE of the error allowed (`c`: the strength over the error
/// allowed, as in [`KinkGrowth`]). A step that ends closer is rejected by the
/// embedded estimate, which sees part of that error, or, worse, accepted.
/// With H^1.5 = span^1.5 (1 + rho)^-1.5, one square root for the whole grid.
fn approach_gap(c: f64, span: f64) -> f64 {
    let bound = KINK_GROWTH_SHARE / (c * span * span.sqrt());
    let k = APPROACH_ERROR
        .iter()
        .position(|&e| e <= bound)
        .unwrap_or(APPROACH_ERROR.len() - 1);
    let rho = APPROACH_RHO[k];
    rho * span / (1.0 + rho)
}

/// The gaps before a kink that [`approach_gap`] tries, relative to the step.
const APPROACH_RHO: [f64; 10] = [0.03, 0.06, 0.1, 0.15, 0.22, 0.33, 0.5, 0.75, 1.1, 1.6];

/// T_pre(rho) (1 + rho)^-1.5 at [`APPROACH_RHO`], where T_pre(rho) is the
/// quadrature error of DOPRI5's 5th-order weights on (rho + 1 - s)^(1/2), s
/// in [0, 1]: a step of size H that ends rho H before a kink errs by C H^1.5
/// T_pre(rho) (C: the square-root term's strength; T_pre(0) = KINK_END). A
/// table, checked against the tableau in the tests: most steps near a
/// reversal ask for it, and each value costs eight square roots.
const APPROACH_ERROR: [f64; 10] = [
    3.142_985_211_4e-3,
    1.459_774_028_5e-3,
    6.601_146_733_4e-4,
    2.936_806_673_7e-4,
    1.144_837_671_1e-4,
    3.393_259_745_9e-5,
    7.461_626_922_5e-6,
    1.256_895_476_2e-6,
    1.660_940_061_0e-7,
    1.338_475_506_7e-8,
];

/// [`kink_step`] for a step that starts `miss` before the kink: the h with
/// c (KINK_START h^1.5 + b1 miss^(1/2) h) = the error allowed (Newton's
/// method from the h for miss = 0, from above: the left side is convex).
fn kink_step_missed(c: f64, tol: f64, v: f64, miss: f64) -> f64 {
    let h0 = kink_step(KINK_START, c, tol, v);
    if miss <= 0.0 || !h0.is_finite() {
        return h0;
    }
    let allowed = kink_allowance(tol, v) / c;
    let b = 35.0 / 384.0 * miss.sqrt();
    let mut h = h0;
    for _ in 0..4 {
        let g = KINK_START * h * h.sqrt() + b * h - allowed;
        let dg = 1.5 * KINK_START * h.sqrt() + b;
        h -= g / dg;
    }
    h.max(0.5 * h0)
}

/// Steps one `advance` may take before it gives up: a base, plus what the
/// tightest sane tolerance needs per simulated second (about 4000 here),
/// many times over, capped so that no single call blocks a master for long.
fn max_steps(span: f64) -> u64 {
    (50_000.0 + 100_000.0 * span.max(0.0)).min(2_000_000.0) as u64
}

/// The right-hand side seen by the solver over one smooth stretch: road and
/// actuator inputs fixed or ramped, statistics window open or not.
struct Plant<'a> {
    car: &'a Car,
    road: [Ramp; 4],
    f_act: [Ramp; 4],
    /// some input has a slope: evaluate the ramps at t
    ramps: bool,
    /// the inputs' values, when none has a slope
    road_value: [f64; 4],
    f_act_value: [f64; 4],
    quadrature: bool,
    /// what the evaluation at the last trial's new state handed back
    last: Cell<Option<Kinematics>>,
}

impl Plant<'_> {
    /// y' = f(t, y), and the kinematics it used.
    #[inline(always)]
    fn eval(&self, t: f64, y: &[f64; NY], dy: &mut [f64; NY]) -> Kinematics {
        let kin = if self.ramps {
            let (road, f_act) = (self.road.map(|r| r.at(t)), self.f_act.map(|r| r.at(t)));
            self.car.rhs(&y[..NX], &road, &f_act, &mut dy[..NX])
        } else {
            self.car
                .rhs(&y[..NX], &self.road_value, &self.f_act_value, &mut dy[..NX])
        };
        let a = dy[Z_S + VEL];
        dy[Q] = if self.quadrature { a * a } else { 0.0 };
        dy[PAD] = 0.0;
        kin
    }
}

impl Rhs<NY> for Plant<'_> {
    #[inline]
    fn rhs(&self, t: f64, y: &[f64; NY], dy: &mut [f64; NY]) {
        self.eval(t, y, dy);
    }

    /// Keeps the kinematics of the new state (see [`Sim::kin_now`]).
    #[inline]
    fn rhs_at_step_end(&self, t: f64, y: &[f64; NY], dy: &mut [f64; NY]) {
        self.last.set(Some(self.eval(t, y, dy)));
    }
}

/// Permanent-regime statistics (SPEC 1.6).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub open: bool,
    /// max |x| for z_s, phi, theta, z_u_fl..rr
    pub max: [f64; N_MAX],
    /// sqrt((1/T) int a_z_s^2 dt)
    pub a_z_s_rms: f64,
}

/// State index of each tracked maximum: the first N_MAX states, in order
/// (track_max_between relies on it).
const MAX_INDEX: [usize; N_MAX] = [Z_S, PHI, THETA, Z_U, Z_U + 1, Z_U + 2, Z_U + 3];
const _: () = {
    let mut k = 0;
    while k < N_MAX {
        assert!(MAX_INDEX[k] == k);
        k += 1;
    }
};

/// A simulation run.
#[derive(Debug, Clone)]
pub struct Sim {
    pub cfg: Config,
    pub inputs: Inputs,
    /// shared with the output snapshots, which compute forces from it lazily
    car: Arc<Car>,
    ode: Dopri5<NY>,
    edges: Option<EdgeTracker>,
    stats: Stats,
    /// sign of u-dot_j on the current smooth stretch (damper events)
    du_sign: [bool; 4],
    /// corners sitting on a reversal: no sign test until the next step ends
    du_skip: [bool; 4],
    rk4_nfev: u64,
    rk4_steps: u64,
    /// first step size accepted after the last road edge (0: none yet)
    h_after_edge: f64,
    edge_pending: bool,
    /// first r-steps accepted before and after the last reversal (0: none yet)
    h_pre: f64,
    h_post: f64,
    /// the last damper reversal stepped from, for the steps after it
    kink: KinkGrowth,
    /// the current time, which the solver may have passed: the state there
    /// is read from the dense output when asked for (see [`Sim::state_now`])
    t_now: f64,
    /// the state at t_now, when `x_now_valid` (kept when the solver is about
    /// to step on from a point it passed, so that a failed step leaves it)
    x_now: [f64; NY],
    x_now_valid: bool,
    /// the kinematics at the solver's state (ode.y), when known: handed back
    /// by the last right-hand side of its last step (the FSAL stage is
    /// evaluated at the new state); none after anything else moved it
    kin: Option<Kinematics>,
    /// road heights during the solver's last step
    road_seg: [f64; 4],
    /// statistics are taken up to this time
    tracked_to: f64,
    /// the inputs changed at the current time: land on the next point
    inputs_changed: bool,
    started: bool,
}

impl Sim {
    pub fn new(cfg: Config) -> Sim {
        let car = Arc::new(Car::new(&cfg.car));
        Sim {
            car,
            ode: Dopri5::new(cfg.tolerance, [cfg.tolerance; NY], [1.0; NY]),
            edges: None,
            stats: Stats::default(),
            du_sign: [true; 4],
            du_skip: [false; 4],
            rk4_nfev: 0,
            rk4_steps: 0,
            h_after_edge: 0.0,
            edge_pending: false,
            h_pre: 0.0,
            h_post: 0.0,
            kink: KinkGrowth::NONE,
            t_now: 0.0,
            x_now: [0.0; NY],
            x_now_valid: false,
            kin: None,
            road_seg: [0.0; 4],
            tracked_to: 0.0,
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
        let tol = self.tol();
        let mut weight = [1.0; NY];
        weight[Q] = 0.0;
        weight[PAD] = 0.0;
        self.ode = Dopri5::new(tol, [tol; NY], weight);
        let mut y = [0.0; NY];
        y[..NX].copy_from_slice(&self.cfg.x0);
        self.ode.reset(t0, y);
        self.kin = None;
        self.edges = match self.cfg.road_mode() {
            RoadMode::SquareWave => Some(EdgeTracker::new(&self.cfg.wave, t0)),
            RoadMode::External => None,
        };
        self.stats = Stats::default();
        self.rk4_nfev = 0;
        self.rk4_steps = 0;
        self.h_after_edge = 0.0;
        self.edge_pending = false;
        self.h_pre = 0.0;
        self.h_post = 0.0;
        self.kink = KinkGrowth::NONE;
        self.t_now = t0;
        self.x_now = y;
        self.x_now_valid = true;
        self.tracked_to = t0;
        self.inputs_changed = false;
        self.road_seg = self.solver_road();
        self.started = true;
        if t0 >= self.cfg.stats_t_start {
            self.open_window();
        }
        self.du_sign = self.du_signs();
        self.du_skip = [false; 4];
        Ok(())
    }

    /// Saves everything that affects the rest of the run (FMU state
    /// serialization); the configuration is saved by the caller's table.
    pub fn save(&self, w: &mut Writer) {
        for r in self.inputs.road.iter().chain(&self.inputs.f_act) {
            r.save(w);
        }
        self.ode.save(w);
        w.bool(self.edges.is_some());
        if let Some(e) = &self.edges {
            e.save(w);
        }
        w.bool(self.stats.open);
        w.f64s(&self.stats.max);
        for j in 0..4 {
            w.bool(self.du_sign[j]);
            w.bool(self.du_skip[j]);
        }
        w.u64(self.rk4_nfev);
        w.u64(self.rk4_steps);
        w.f64(self.h_after_edge);
        w.bool(self.edge_pending);
        w.f64(self.h_pre);
        w.f64(self.h_post);
        w.f64(self.kink.t_star);
        w.f64(self.kink.c);
        w.f64(self.kink.h_ref);
        w.f64(self.t_now);
        w.f64s(&self.state_now());
        w.f64s(&self.road_seg);
        w.f64(self.tracked_to);
        w.bool(self.inputs_changed);
        w.bool(self.started);
    }

    /// The inverse of [`Sim::save`], for a configuration read before it.
    pub fn load(cfg: Config, r: &mut Reader) -> Result<Sim, BlobError> {
        cfg.validate()
            .map_err(|_| BlobError::Invalid("parameter set"))?;
        let mut sim = Sim::new(cfg);
        for k in 0..8 {
            let ramp = Ramp::load(r)?;
            if k < 4 {
                sim.inputs.road[k] = ramp;
            } else {
                sim.inputs.f_act[k - 4] = ramp;
            }
        }
        sim.ode = Dopri5::load(r)?;
        sim.edges = if r.bool()? {
            Some(EdgeTracker::load(&sim.cfg.wave, r)?)
        } else {
            None
        };
        sim.stats.open = r.bool()?;
        sim.stats.max = r.f64s()?;
        for j in 0..4 {
            sim.du_sign[j] = r.bool()?;
            sim.du_skip[j] = r.bool()?;
        }
        sim.rk4_nfev = r.u64()?;
        sim.rk4_steps = r.u64()?;
        sim.h_after_edge = r.f64()?;
        sim.edge_pending = r.bool()?;
        sim.h_pre = r.f64()?;
        sim.h_post = r.f64()?;
        sim.kink = KinkGrowth {
            t_star: r.f64()?,
            c: r.f64()?,
            h_ref: r.f64()?,
        };
        sim.t_now = r.f64()?;
        sim.x_now = r.f64s()?;
        sim.x_now_valid = true;
        sim.road_seg = r.f64s()?;
        sim.tracked_to = r.f64()?;
        sim.inputs_changed = r.bool()?;
        sim.started = r.bool()?;
        let square = sim.cfg.road_mode == RoadMode::SquareWave as i32;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let scalars = [
            sim.h_after_edge,
            sim.h_pre,
            sim.h_post,
            sim.kink.c,
            sim.kink.h_ref,
            sim.t_now,
            sim.tracked_to,
            sim.kink.t_star,
        ];
        if sim.edges.is_some() != (square && sim.started)
            || !finite(&scalars)
            || scalars[..5].iter().any(|&h| h < 0.0)
            || !finite(&sim.x_now)
            || !finite(&sim.stats.max)
            || sim.stats.max.iter().any(|&m| m < 0.0)
            || !finite(&sim.road_seg)
            || sim.ode.t < sim.t_now
            || sim.tracked_to > sim.ode.t
        {
            return Err(BlobError::Invalid("run state"));
        }
        Ok(sim)
    }

    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Current time (the last communication point).
    pub fn t(&self) -> f64 {
        self.t_now
    }

    /// The solver state at the current time: the step's end, or its dense
    /// output when the solver has looked ahead (a communication point inside
    /// a step costs nothing until something is read there).
    fn state_now(&self) -> [f64; NY] {
        if self.x_now_valid {
            self.x_now
        } else {
            self.state_at(self.t_now)
        }
    }

    /// Mechanical state at the current time (positions, then velocities).
    pub fn x(&self) -> [f64; NX] {
        let y = self.state_now();
        std::array::from_fn(|i| y[i])
    }

    /// The statistics up to the current time: those taken up to the last
    /// step boundary, and the rest of the way from the dense output.
    pub fn stats(&self) -> Stats {
        self.stats_with(&self.state_now())
    }

    /// The state and the statistics at the current time (one interpolation
    /// for both, for output snapshots).
    pub fn x_and_stats(&self) -> ([f64; NX], Stats) {
        let y = self.state_now();
        (std::array::from_fn(|i| y[i]), self.stats_with(&y))
    }

    /// [`Sim::stats`] with the state now, `y`, known.
    fn stats_with(&self, y: &[f64; NY]) -> Stats {
        let span = self.t_now - self.cfg.stats_t_start;
        if !self.stats.open || span < 0.0 {
            return Stats::default();
        }
        let mut s = self.stats;
        let (a, b) = (self.tracked_to, self.t_now);
        if b > a && self.ode.last_step().1 > 0.0 {
            track_max_between(&mut s.max, &self.ode, a, &self.state_at(a), b, y);
        }
        s.a_z_s_rms = if span > 0.0 {
            (y[Q] / span).max(0.0).sqrt()
        } else {
            0.0
        };
        s
    }

    /// The state at `a` within the solver's last step: its start, its end,
    /// or its dense output between.
    fn state_at(&self, a: f64) -> [f64; NY] {
        if a == self.ode.last_step().0 {
            *self.ode.step_start_state()
        } else if a == self.ode.t {
            self.ode.y
        } else {
            self.ode.dense(a)
        }
    }

    /// Whether the run is finite: the solver's state. Everything else
    /// follows from it: the state now and the statistics come from the
    /// dense output of accepted steps, whose stages are finite (a trial with
    /// a non-finite stage counts as rejected), and maxima of finite values.
    pub fn is_finite(&self) -> bool {
        all_finite(&self.ode.y)
    }

    /// The solver's tolerance.
    fn tol(&self) -> f64 {
        self.cfg.tolerance * TOL_SAFETY
    }

    pub fn counters(&self) -> Counters {
        let mut c = self.ode.counters;
        c.nfev += self.rk4_nfev;
        c.accepted += self.rk4_steps;
        c
    }

    /// New inputs from the master at the current time; the solver keeps its
    /// step size, and its FSAL stage too if nothing changed.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        let same = |a: &[Ramp; 4], b: &[Ramp; 4]| a.iter().zip(b).all(|(x, y)| x.same_signal(y));
        // the road inputs count only when the road is external
        let road_used = self.cfg.road_mode() == RoadMode::External;
        let road_same = !road_used || same(&inputs.road, &self.inputs.road);
        if !(road_same && same(&inputs.f_act, &self.inputs.f_act)) {
            self.rewind();
            self.ode.invalidate_rhs();
            self.inputs_changed = true;
        }
        self.inputs = inputs;
    }

    /// Road heights at the current time (after the jump, at an edge).
    pub fn road_now(&self) -> [f64; 4] {
        if self.ode.t > self.t_now {
            // inside the solver's last step: the road of that step
            return self.road_seg;
        }
        self.solver_road()
    }

    fn f_act_now(&self) -> [f64; 4] {
        self.inputs.f_act.map(|r| r.at(self.t_now))
    }

    /// The car, shared (for output snapshots).
    pub fn car(&self) -> &Arc<Car> {
        &self.car
    }

    /// Actuator forces applied now.
    pub fn f_act(&self) -> [f64; 4] {
        self.f_act_now()
    }

    /// Forces and accelerations at the current state (for outputs).
    pub fn forces(&self) -> (Forces, [f64; NX]) {
        let (road, f_act) = (self.road_now(), self.f_act_now());
        let mut dx = [0.0; NX];
        let x = self.x();
        self.car.rhs(&x, &road, &f_act, &mut dx);
        (self.car.forces(&x, &road, &f_act), dx)
    }

    /// The right-hand side for the current smooth stretch. Takes the fields
    /// it reads so that the solver can be borrowed mutably beside it.
    fn plant<'a>(
        car: &'a Car,
        edges: &Option<EdgeTracker>,
        inputs: &Inputs,
        quadrature: bool,
    ) -> Plant<'a> {
        let road = match edges {
            Some(e) => e.heights().map(Ramp::constant),
            None => inputs.road,
        };
        let ramps = road.iter().chain(&inputs.f_act).any(|r| r.slope != 0.0);
        Plant {
            car,
            road,
            f_act: inputs.f_act,
            ramps,
            road_value: road.map(|r| r.value),
            f_act_value: inputs.f_act.map(|r| r.value),
            quadrature,
            last: Cell::new(None),
        }
    }

    /// A solver step that hands back a too-large trial if a damper reversal
    /// (sign change of u-dot_j) explains it.
    fn solver_step_probed(&mut self, limit: f64, probe: bool) -> Result<(f64, bool), SolverError> {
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
    fn kin_now(&self) -> Kinematics {
        debug_assert!(
            self.kin
                .is_none_or(|k| k == self.car.kinematics(&self.ode.y[..NX])),
            "kinematics kept for a state the solver has left"
        );
        self.kin
            .unwrap_or_else(|| self.car.kinematics(&self.ode.y[..NX]))
    }

    /// One solver step towards `limit` with the current right-hand side.
    fn solver_step(&mut self, limit: f64) -> Result<f64, SolverError> {
        let plant = Self::plant(&self.car, &self.edges, &self.inputs, self.stats.open);
        let step = self.ode.step(&plant, limit);
        self.kin = kin_after(step, &plant, self.kin);
        step
    }

    fn du_signs(&self) -> [bool; 4] {
        let mut du = [0.0; 4];
        self.car.deflection_rates(&self.ode.y[..NX], &mut du);
        du.map(|v| v >= 0.0)
    }

    fn open_window(&mut self) {
        self.stats.open = true;
        for (m, &i) in self.stats.max.iter_mut().zip(&MAX_INDEX) {
            *m = self.ode.y[i].abs();
        }
        self.ode.y[Q] = 0.0;
        self.ode.invalidate_rhs();
        // nothing before the window counts
        self.tracked_to = self.ode.t;
    }

    /// The next time the right-hand side changes on its own: a road edge or
    /// the opening of the statistics window.
    fn next_break(&self) -> f64 {
        let mut t = f64::INFINITY;
        if let Some(e) = &self.edges {
            t = t.min(e.next_edge());
        }
        if !self.stats.open {
            t = t.min(self.cfg.stats_t_start);
        }
        t
    }

    /// Integrates to `t_end` and makes it the current time.
    ///
    /// With the square-wave road and inputs that did not just change, the
    /// solver takes its own steps (stopping only on road edges, the window
    /// start and damper reversals) and a communication point inside a step is
    /// read from the dense output: a master's 1 ms grid then costs no extra
    /// steps. Otherwise the solver lands on `t_end`. Statistics are taken
    /// exactly up to `t_end` either way: up to the last step boundary here,
    /// the rest when they are read ([`Sim::stats`]).
    #[inline]
    pub fn advance(&mut self, t_end: f64) -> Result<(), SimError> {
        if t_end <= self.t_now {
            return Ok(());
        }
        if self.ode.t >= t_end {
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
        self.t_now = t_end;
        self.x_now_valid = false;
    }

    /// [`Sim::advance`] when the solver has to step.
    #[inline(never)]
    fn advance_steps(&mut self, t_end: f64) -> Result<(), SimError> {
        let look_ahead = self.cfg.look_ahead
            && self.cfg.method() == Method::Dopri5
            && self.edges.is_some()
            && !self.inputs_changed;
        self.inputs_changed = false;
        let mut steps = 0u64;
        // set at the first step (most calls on a fine grid take none)
        let mut budget = 0;
        loop {
            if self.ode.t >= t_end {
                self.arrive(t_end);
                return Ok(());
            }
            if !self.x_now_valid && self.ode.t > self.t_now {
                // the step about to be taken replaces the dense output that
                // holds the current state: keep it, in case the step fails
                self.x_now = self.state_now();
                self.x_now_valid = true;
            }
            self.track_to(self.ode.t);
            steps += 1;
            if steps == 1 {
                budget = max_steps(t_end - self.t_now);
            }
            if steps > budget {
                return Err(SimError::TooManySteps {
                    t: self.ode.t,
                    steps,
                });
            }
            let brk = self.next_break();
            let limit = if look_ahead { brk } else { t_end.min(brk) };
            self.road_seg = self.solver_road();
            match self.cfg.method() {
                Method::Dopri5 => self.dopri_step(limit, t_end)?,
                Method::Rk4 => self.rk4_step(limit)?,
            }
            if self.ode.t <= t_end {
                self.track_to(self.ode.t);
            }
            if self.ode.t >= brk {
                self.cross_break(brk);
            }
        }
    }

    /// Statistics over [tracked_to, b] within the last t-step of the solver.
    fn track_to(&mut self, b: f64) {
        if b > self.tracked_to && self.stats.open && self.ode.last_step().1 > 0.0 {
            let x_b = self.state_at(b.min(self.ode.t));
            self.track_to_state(b, &x_b);
        }
        self.tracked_to = self.tracked_to.max(b);
    }

    /// [`Sim::track_to`] with the state at b known.
    fn track_to_state(&mut self, b: f64, x_b: &[f64; NY]) {
        let a = self.tracked_to;
        if b > a {
            if self.stats.open && self.ode.last_step().1 > 0.0 {
                let x_a = self.state_at(a);
                track_max_between(&mut self.stats.max, &self.ode, a, &x_a, b, x_b);
            }
            self.tracked_to = b;
        }
    }

    /// Road heights the solver is using now.
    fn solver_road(&self) -> [f64; 4] {
        match &self.edges {
            Some(e) => e.heights(),
            None => self.inputs.road.map(|r| r.at(self.ode.t)),
        }
    }

    /// Back to the current time when the solver has looked ahead and the
    /// inputs have changed since.
    fn rewind(&mut self) {
        if self.ode.t == self.t_now {
            return;
        }
        let t = self.t_now;
        // the statistics up to now, then the solver back here
        let x = self.state_now();
        self.track_to_state(t, &x);
        self.ode.reset(t, x);
        self.kin = None;
        self.x_now = x;
        self.x_now_valid = true;
        self.tracked_to = t;
        if self.edges.is_some() {
            self.edges = Some(EdgeTracker::new(&self.cfg.wave, t));
        }
        if self.stats.open && t < self.cfg.stats_t_start {
            self.stats = Stats::default();
        }
        self.du_sign = self.du_signs();
        self.du_skip = [false; 4];
        self.kink = KinkGrowth::NONE;
    }

    fn cross_break(&mut self, brk: f64) {
        self.ode.t = brk;
        if let Some(e) = &mut self.edges {
            if e.next_edge() <= brk {
                e.cross();
                self.ode.invalidate_rhs();
                // every edge kicks the wheels alike: start with the step that
                // worked after the last one instead of being rejected down to it
                if self.h_after_edge > 0.0 {
                    self.ode.h = self.ode.h.min(self.h_after_edge);
                }
                self.kink = KinkGrowth::NONE;
                self.edge_pending = true;
            }
        }
        if !self.stats.open && brk >= self.cfg.stats_t_start {
            self.open_window();
        }
    }

    fn dopri_step(&mut self, limit: f64, t_end: f64) -> Result<(), SimError> {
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

    /// Damper reversals ahead, so that a step ends on one instead of
    /// crossing it (a step across a kink is thrown away and redone). From
    /// the current state, the Newton distance -u-dot_j / u-ddot_j when it is
    /// short; otherwise the root of the last step's dense output extrapolated
    /// over [`SEARCH_AHEAD`] times the next `h` (not past `limit`). Returns
    /// the time to aim the step at, with `true` if that is the reversal
    /// itself (an earlier point when the kink is farther than the last step
    /// before it may be, see [`kink_step`]), and the corners already on a
    /// reversal (within round-off). Nothing when the right-hand side changed
    /// since that step (edge, new inputs, restart).
    fn predict_reversal(&self, h: f64, limit: f64) -> (Option<(f64, bool)>, [bool; 4]) {
        let mut now = [false; 4];
        let (t_old, h_old) = self.ode.last_step();
        let t = self.ode.t;
        let reach = (h * SEARCH_AHEAD).min(limit - t);
        if self.ode.derivative().is_none()
            || h_old <= 0.0
            || reach <= 0.0
            || ((t - t_old) / h_old - 1.0).abs() > 1e-9
        {
            return (None, now);
        }
        // u-dot_j of the dense output as one quartic in s per corner, with
        // the cosines of the current angles (they hardly change over a step)
        let x = &self.ode.y;
        let kin = self.kin_now();
        let w = self.car.rate_weights(kin.cos_theta, kin.cos_phi);
        let (pz, pth, pph) = (
            self.ode.dense_poly(Z_S + VEL),
            self.ode.dense_poly(THETA + VEL),
            self.ode.dense_poly(PHI + VEL),
        );
        let tol = self.tol();
        // closer than a sliver of the next step: on it already
        let sliver = sliver(h, t);
        // an extrapolation much beyond the step says little
        let s_end = 1.0 + (reach / h_old).min(MAX_EXTRAPOLATION);
        // the four corners side by side, coefficient k of corner j at
        // c[k][j] (so the loops vectorise: 2.5 % fewer instructions per run
        // than corner by corner), then each corner's value and slope at the
        // step's end and value at the end of the extrapolation
        let pu: [[f64; 5]; 4] = std::array::from_fn(|j| self.ode.dense_poly(Z_U + j + VEL));
        let c: [[f64; 4]; 5] = std::array::from_fn(|k| {
            std::array::from_fn(|j| pz[k] + w[j][0] * pth[k] + w[j][1] * pph[k] - pu[j][k])
        });
        let corner = |j: usize| -> [f64; 5] { std::array::from_fn(|k| c[k][j]) };
        let mut du_1 = [0.0; 4];
        let mut slope_1 = [0.0; 4];
        let mut du_end = [0.0; 4];
        for j in 0..4 {
            let cj = corner(j);
            (du_1[j], slope_1[j]) = quartic(&cj, 1.0);
            du_end[j] = quartic(&cj, s_end).0;
        }
        let mut best: Option<(f64, bool)> = None;
        for j in 0..4 {
            if self.du_skip[j] {
                continue;
            }
            // the right corner of an axle whose left one is in the same
            // state, as on a road alike left and right: the same answer
            if j % 2 == 1 && self.twin_of_left(j, &corner) {
                now[j] = now[j - 1];
                continue;
            }
            let (du, slope) = (du_1[j], slope_1[j]);
            // the Newton distance in t
            let dt = -du / slope * h_old;
            if (0.0..=sliver).contains(&dt) {
                now[j] = true;
                continue;
            }
            let t_root = if dt > 0.0 && dt < 0.01 * h_old && dt <= reach {
                t + dt
            } else {
                if (du_end[j] >= 0.0) == self.du_sign[j] {
                    continue;
                }
                // the root of an extrapolation, to 1e-5 of the last step (a
                // thousandth of the 1 % of a step within which a landing counts
                // as on the kink, see `on_reversal`): to round-off, it cost
                // Newton iterations and changed the statistics by 1e-12
                let s_tol = (4.0 * f64::EPSILON * (t + reach).abs().max(1.0) / h_old).max(1e-5);
                let cj = corner(j);
                let g = |s| quartic(&cj, s);
                t_old + newton_root(g, 1.0, s_end, !self.du_sign[j], s_tol) * h_old
            };
            let strength = self.car.reversal_strength(j, slope / h_old);
            let h_last = kink_step(KINK_END, strength, tol, x[Z_U + j + VEL]);
            let aim = if t_root - t > 1.5 * h_last {
                // the step towards the kink ends where the kink's error over
                // it fits, and at least the last step's length before it
                let sc = kink_allowance(tol, x[Z_U + j + VEL]);
                let d = approach_gap(strength / sc, t_root - t).max(h_last);
                (t_root - d, false)
            } else {
                (t_root, true)
            };
            // past the step's end: only an approach that the step would overrun
            if t_root > t + h && (aim.1 || aim.0 >= t + h) {
                continue;
            }
            if aim.0 > t && best.is_none_or(|b| aim.0 < b.0) {
                best = Some(aim);
            }
        }
        (best, now)
    }

    /// Whether right corner `j` would get the same answer from
    /// [`Sim::predict_reversal`] as the left one of its axle: the same u-dot
    /// quartic, sign state, wheel velocity and damper law.
    fn twin_of_left(&self, j: usize, corner: &impl Fn(usize) -> [f64; 5]) -> bool {
        let i = j - 1;
        self.du_sign[j] == self.du_sign[i]
            && self.du_skip[j] == self.du_skip[i]
            && self.ode.y[Z_U + j + VEL] == self.ode.y[Z_U + i + VEL]
            && self.car.same_reversal_law(i, j)
            && corner(j) == corner(i)
    }

    /// The corners (of those not on a reversal already) whose reversal lies
    /// just ahead of the current point (the Newton distance dt = -u-dot /
    /// u-ddot from the state, within a hundredth of the step that would
    /// follow; or behind it by round-off), the size of that step, and the
    /// time of the kink. The step is at most `h`, and no more than the
    /// first step after a kink may be (see [`kink_step`]), less the cost
    /// of starting dt before the kink: its first stage sees the square-root
    /// term c sqrt(dt) (c: the term's strength) on the wrong side, weighted
    /// by b1 h, which adds b1 c sqrt(dt) h to the error.
    fn on_reversal(&self, h: f64) -> ([bool; 4], f64, f64) {
        let mut on = [false; 4];
        let t = self.ode.t;
        let Some(f) = self.ode.derivative() else {
            return (on, h, t);
        };
        let x = &self.ode.y[..NX];
        let mut du = [0.0; 4];
        self.car.deflection_rates(x, &mut du);
        let ddu = self.car.deflection_accels(x, &f[..NX]);
        let tol = self.tol();
        // a root just behind, within round-off of the step's end, was
        // passed over as sitting there (see `reversal_in`)
        let (_, h_last) = self.ode.last_step();
        let behind = sliver(h_last.max(h), t);
        let (mut h_next, mut t_star) = (h, t);
        for j in 0..4 {
            let dt = -du[j] / ddu[j];
            let c = self.car.reversal_strength(j, ddu[j]);
            let h_j = h.min(kink_step(KINK_START, c, tol, x[Z_U + j + VEL]));
            if !self.du_skip[j] && dt >= -behind && dt <= 0.01 * h_j {
                on[j] = true;
                let miss = dt.max(0.0);
                h_next = h_next.min(h_j.min(kink_step_missed(c, tol, x[Z_U + j + VEL], miss)));
                t_star = t_star.max(t + miss);
            }
        }
        (on, h_next, t_star)
    }

    /// What the steps after a reversal of `corners` at the current point
    /// need to know to grow back to `h_ref` (see [`KinkGrowth`]).
    fn kink_growth(&self, corners: [bool; 4], h_ref: f64, t_star: f64) -> KinkGrowth {
        let Some(f) = self.ode.derivative() else {
            return KinkGrowth::NONE;
        };
        let x = &self.ode.y[..NX];
        let ddu = self.car.deflection_accels(x, &f[..NX]);
        let tol = self.tol();
        let c = (0..4).filter(|&j| corners[j]).fold(0.0, |c: f64, j| {
            let sc = kink_allowance(tol, x[Z_U + j + VEL]);
            c.max(self.car.reversal_strength(j, ddu[j]) / sc)
        });
        KinkGrowth { t_star, c, h_ref }
    }

    /// The first step from a reversal of `corners` at the current point: at
    /// most `h`, and no more than [`kink_step`] with the error constant of a
    /// step that starts on a kink.
    fn first_step_after(&self, corners: [bool; 4], h: f64) -> f64 {
        let Some(f) = self.ode.derivative() else {
            return h;
        };
        let x = &self.ode.y[..NX];
        let ddu = self.car.deflection_accels(x, &f[..NX]);
        let tol = self.tol();
        (0..4).filter(|&j| corners[j]).fold(h, |h, j| {
            let c = self.car.reversal_strength(j, ddu[j]);
            h.min(kink_step(KINK_START, c, tol, x[Z_U + j + VEL]))
        })
    }

    /// Integrates across a damper reversal at about `t_root` without losing
    /// order: on both sides the square-root term makes the solution a series
    /// in |t - t*|^(1/2), so the steps next to t* are taken in r with
    /// t = t* - (sigma0 - r)^2 before and t = t* + r^2 after, where it is
    /// smooth. The root is refined by Newton on u-dot_j until the kink sits
    /// where the map puts it. Returns the corners that sit on a reversal at
    /// the end (no sign test for them until the next step ends).
    fn cross_reversal(
        &mut self,
        t_root: f64,
        corners: [bool; 4],
        h_tentative: f64,
        limit: f64,
    ) -> Result<[bool; 4], SimError> {
        let (t0, y0) = (self.ode.t, self.ode.y);
        let f0 = *self.ode.derivative().expect("undo keeps f(t0)");
        let j = corners.iter().position(|&c| c).expect("a reversing corner");
        let tol = self.tol();
        let plant = Self::plant(&self.car, &self.edges, &self.inputs, self.stats.open);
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
            let h_first = if self.h_pre > 0.0 {
                self.h_pre.min(sigma0)
            } else {
                sigma0
            };
            let mut w = self
                .ode
                .twin(0.0, y0, f0.map(|v| v * 2.0 * sigma0), h_first);
            let mut first = true;
            let mut max = self.stats.max;
            while w.t < sigma0 {
                let hh = w.step(&warp, sigma0)?;
                if first && w.t < sigma0 {
                    self.h_pre = hh;
                }
                first = false;
                if self.stats.open {
                    track_max(&mut max, &w);
                }
            }
            let mut f = [0.0; NY];
            plant.rhs(t_star, &w.y, &mut f);
            w.counters.nfev += 1;
            extra += w.counters;
            let mut du = [0.0; 4];
            self.car.deflection_rates(&w.y[..NX], &mut du);
            let ddu = self.car.deflection_accels(&w.y[..NX], &f[..NX]);
            let dt = -du[j] / ddu[j];
            let t_new = t_star + dt;
            // a kink missed by dt costs about C |dt|^1.5 (C: the square-root
            // term's strength at the reversal); refine only when that matters
            let strength = self.car.reversal_strength(j, ddu[j]);
            let matters = dt.is_finite() && strength * dt.abs().powf(1.5) > 0.1 * tol;
            let inside = t_new > t0 && t_new < t0 + 1.5 * h_tentative;
            if !matters || !inside || extra.accepted >= 64 {
                break (w.y, f, max, matters && !inside);
            }
            t_star = t_new;
        };
        self.stats.max = max_pre;
        if spurious {
            // the sign change came from an inaccurate trial: no reversal is
            // near; the stretch to t* was integrated all the same
            self.ode.restart_with(t_star, y_star, f_star);
            self.kin = None;
            self.ode.counters += extra;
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
            let h_first = if self.h_post > 0.0 {
                self.h_post.min(r_end)
            } else {
                r_end
            };
            let mut w = self.ode.twin(0.0, y_star, [0.0; NY], h_first);
            let mut first = true;
            let mut r_stop = r_end;
            while w.t < r_stop {
                let hh = w.step(&warp, r_stop)?;
                if first && w.t < r_stop {
                    self.h_post = hh;
                }
                first = false;
                // another corner reversing inside the step: end the stretch on its root
                let mut du = [0.0; 4];
                self.car.deflection_rates(&w.y[..NX], &mut du);
                if let Some((r_root, others)) = self.reversal_in(&w, &du, &corners) {
                    w.undo_last_step();
                    w.h = r_root - w.t;
                    r_stop = r_root;
                    w.step(&warp, r_stop)?;
                    if w.t == r_stop {
                        for k in 0..4 {
                            fresh[k] |= others[k];
                        }
                    }
                }
                if self.stats.open {
                    track_max(&mut self.stats.max, &w);
                }
            }
            let dtdr = 2.0 * w.t;
            let t_end = if w.t == r_end {
                t_star + span
            } else {
                t_star + w.t * w.t
            };
            let t_end = if span == limit - t_star && w.t == r_end {
                limit
            } else {
                t_end
            };
            let f_end = w.derivative().map(|f| f.map(|v| v / dtdr));
            extra += w.counters;
            match f_end {
                Some(f) if dtdr > 0.0 => self.ode.restart_with(t_end, w.y, f),
                _ => self.ode.reset(t_end, w.y),
            }
            self.kin = None;
            for k in 0..4 {
                if corners[k] {
                    fresh[k] = false;
                    self.du_sign[k] = !self.du_sign[k];
                }
            }
        } else {
            self.ode.restart_with(t_star, y_star, f_star);
            self.kin = None;
        }
        self.ode.counters += extra;
        Ok(fresh)
    }

    /// Earliest root of u-dot_j inside the last step of `ode` (in its own
    /// independent variable: t, or r next to a reversal), for the corners not
    /// in `skip` whose sign at the step's end (`du`) differs from the one on
    /// record; with the corners that reverse there.
    fn reversal_in(
        &self,
        ode: &Dopri5<NY>,
        du: &[f64; 4],
        skip: &[bool; 4],
    ) -> Option<(f64, [bool; 4])> {
        let (r0, h) = ode.last_step();
        let mut roots = [f64::INFINITY; 4];
        for j in 0..4 {
            if !skip[j] && !self.du_skip[j] && (du[j] >= 0.0) != self.du_sign[j] {
                let s = self.reversal_root(ode, j);
                let root = if s >= 1.0 { r0 + h } else { r0 + s * h };
                // a root at the very start or end of the step is where it
                // should be already (a step there would be all round-off)
                let sliver = sliver(h, r0);
                if root < r0 + h - sliver && root > r0 + sliver {
                    roots[j] = root;
                }
            }
        }
        let first = roots.iter().copied().fold(f64::INFINITY, f64::min);
        first
            .is_finite()
            .then(|| (first, roots.map(|r| r <= first + 1e-9 * h)))
    }

    /// The root of u-dot_j in the last step of `ode`, in its normalised time
    /// s. Apart from the sign test that calls it (most steps have no root):
    /// inlined, the dense polynomials it needs were computed on every step.
    #[inline(never)]
    fn reversal_root(&self, ode: &Dopri5<NY>, j: usize) -> f64 {
        let (r0, h) = ode.last_step();
        let p = DuPoly::new(ode);
        // in the step's normalised time s, to round-off in t
        let s_tol = 4.0 * f64::EPSILON * (r0 + h).abs().max(1.0) / h;
        newton_root(|s| p.du(&self.car, j, s), 0.0, 1.0, !self.du_sign[j], s_tol)
    }

    /// Signs of u-dot_j at the end of the step. A corner that has just
    /// reversed (`fresh`) sits on its root, so its sign is not read there but
    /// after the next step.
    fn update_du_signs(&mut self, fresh: [bool; 4], du: &[f64; 4]) {
        for j in 0..4 {
            self.du_skip[j] = fresh[j];
            if !fresh[j] {
                self.du_sign[j] = du[j] >= 0.0;
            }
        }
    }

    fn rk4_step(&mut self, limit: f64) -> Result<(), SimError> {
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

    /// Maxima over the last RK4 step from the cubic Hermite interpolant of
    /// position and velocity.
    fn update_max_hermite(&mut self, y0: &[f64; NY], h: f64) {
        let y1 = self.ode.y;
        for (k, &i) in MAX_INDEX.iter().enumerate() {
            let (p0, p1, v0, v1) = (y0[i], y1[i], y0[i + VEL] * h, y1[i + VEL] * h);
            let mut m = self.stats.max[k].max(p1.abs());
            // p(s) = h00 p0 + h10 v0 + h01 p1 + h11 v1; p'(s) = A s^2 + B s + C
            let a = 6.0 * p0 + 3.0 * v0 - 6.0 * p1 + 3.0 * v1;
            let b = -6.0 * p0 - 4.0 * v0 + 6.0 * p1 - 2.0 * v1;
            let c = v0;
            let herm = |s: f64| {
                let (s2, s3) = (s * s, s * s * s);
                (2.0 * s3 - 3.0 * s2 + 1.0) * p0
                    + (s3 - 2.0 * s2 + s) * v0
                    + (-2.0 * s3 + 3.0 * s2) * p1
                    + (s3 - s2) * v1
            };
            for s in quadratic_roots(a, b, c) {
                if s > 0.0 && s < 1.0 {
                    m = m.max(herm(s).abs());
                }
            }
            self.stats.max[k] = m;
        }
    }
}

/// The kinematics at the solver's state after a step with `plant`: those of
/// its last stage, the FSAL one at the new state (unknown if the step
/// failed; unchanged if it took none).
fn kin_after(
    step: Result<f64, SolverError>,
    plant: &Plant,
    before: Option<Kinematics>,
) -> Option<Kinematics> {
    match step {
        Ok(h) if h > 0.0 => plant.last.get(),
        Ok(_) => before,
        Err(_) => None,
    }
}

/// Whether every value is finite: x * 0 is 0 for a finite x and NaN
/// otherwise, summed in two lanes without an early exit (half the
/// instructions of an `all` over `is_finite` here).
#[inline]
fn all_finite<const K: usize>(v: &[f64; K]) -> bool {
    let mut lanes = [0.0f64; 2];
    for (i, x) in v.iter().enumerate() {
        lanes[i % 2] += x * 0.0;
    }
    lanes[0] + lanes[1] == 0.0
}

/// Maxima over the last step of `ode` (in its own independent variable):
/// the end value, and any interior extremum where the velocity of the dense
/// output changes sign (SPEC 1.6).
fn track_max(max: &mut [f64; N_MAX], ode: &Dopri5<NY>) {
    let (t0, h) = ode.last_step();
    if h > 0.0 {
        track_max_between(max, ode, t0, ode.step_start_state(), ode.t, &ode.y);
    }
}

/// State components that u-dot_j needs (SPEC 1.1): the body angles (for
/// their cosines), the body velocities and the wheel velocities.
const DU_INDEX: [usize; 9] = [
    PHI,
    THETA,
    Z_S + VEL,
    PHI + VEL,
    THETA + VEL,
    Z_U + VEL,
    Z_U + 1 + VEL,
    Z_U + 2 + VEL,
    Z_U + 3 + VEL,
];

/// The dense output of the last step, restricted to [`DU_INDEX`], as
/// polynomials in the step's normalised time s: the root function of the
/// reversal events, u-dot_j(s), and its slope cost a few multiply-adds each.
struct DuPoly {
    p: [[f64; 5]; 9],
}

impl DuPoly {
    fn new(ode: &Dopri5<NY>) -> DuPoly {
        DuPoly {
            p: DU_INDEX.map(|i| ode.dense_poly(i)),
        }
    }

    /// u-dot_j at s and its slope d/ds. The slope holds the cosines of the
    /// angles fixed (their rate is second order in the small angles): it
    /// only steers the Newton iteration, the value is exact.
    #[inline]
    fn du(&self, car: &Car, j: usize, s: f64) -> (f64, f64) {
        let mut x = [0.0; NX];
        let mut dx = [0.0; NX];
        for (c, &i) in self.p.iter().zip(&DU_INDEX) {
            (x[i], dx[i]) = quartic(c, s);
        }
        dx[PHI] = x[PHI];
        dx[THETA] = x[THETA];
        (car.deflection_rate(&x, j), car.deflection_rate(&dx, j))
    }
}

/// The quartic c0 + c1 s + ... + c4 s^4 (a dense-output component, see
/// [`Dopri5::dense_poly`]) and its slope d/ds at s.
#[inline]
fn quartic(c: &[f64; 5], s: f64) -> (f64, f64) {
    let v = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * c[4])));
    let d = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * 4.0 * c[4]));
    (v, d)
}

/// Root in [a, b] of g (value and slope) where g changes sign, `rising` if
/// g goes from negative to positive: Newton's method kept inside a shrinking
/// bracket (regula falsi where a Newton step would leave it), until the
/// correction is below `s_tol`. Returns a or b if g has no sign change.
fn newton_root(g: impl Fn(f64) -> (f64, f64), a: f64, b: f64, rising: bool, s_tol: f64) -> f64 {
    let sgn = if rising { 1.0 } else { -1.0 };
    let (mut lo, mut hi) = (a, b);
    let (mut g_lo, mut g_hi) = (sgn * g(lo).0, sgn * g(hi).0);
    if g_lo >= 0.0 {
        return lo;
    }
    if g_hi <= 0.0 {
        return hi;
    }
    let mut s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    for _ in 0..100 {
        let (v, d) = g(s);
        let (v, d) = (sgn * v, sgn * d);
        if v == 0.0 {
            return s;
        }
        if v < 0.0 {
            lo = s;
            g_lo = v;
        } else {
            hi = s;
            g_hi = v;
        }
        let newton = s - v / d;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            let falsi = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
            if falsi > lo && falsi < hi {
                falsi
            } else {
                0.5 * (lo + hi)
            }
        };
        if (next - s).abs() <= s_tol || hi - lo <= s_tol {
            return next;
        }
        s = next;
    }
    s
}

/// Maxima over [a, b] inside the last step of `ode` (in its own independent
/// variable, t or r), from the states `x_a`, `x_b` there: the value at b and
/// any extremum inside where the velocity changes sign (found on the dense
/// output).
fn track_max_between(
    max: &mut [f64; N_MAX],
    ode: &Dopri5<NY>,
    a: f64,
    x_a: &[f64; NY],
    b: f64,
    x_b: &[f64; NY],
) {
    // the tracked positions are the first N_MAX states (MAX_INDEX), their
    // velocities VEL later: the values and the sign tests side by side
    let mut turns = false;
    for k in 0..N_MAX {
        max[k] = max[k].max(x_b[k].abs());
        turns |= (x_a[k + VEL] > 0.0) != (x_b[k + VEL] > 0.0);
    }
    if !turns {
        return;
    }
    let (sa, sb) = (ode.normalised(a), ode.normalised(b));
    // the extremum found for the last position that turned
    let mut last: Option<(usize, f64)> = None;
    for (k, &i) in MAX_INDEX.iter().enumerate() {
        let (v0, v1) = (x_a[i + VEL], x_b[i + VEL]);
        if (v0 > 0.0) != (v1 > 0.0) {
            let value = match last {
                // a wheel moving exactly as the one before (the right wheel
                // on a road alike left and right): the same extremum
                Some((j, value))
                    if (v0, v1) == (x_a[j + VEL], x_b[j + VEL])
                        && ode.same_dense(i, j)
                        && ode.same_dense(i + VEL, j + VEL) =>
                {
                    value
                }
                _ => {
                    // the velocity's dense output as a quartic in s; the
                    // extremum's value is flat in the root, so 1e-9 in s is
                    // far below round-off in the position
                    let c = ode.dense_poly(i + VEL);
                    let root = newton_root(|s| quartic(&c, s), sa, sb, v1 > 0.0, 1e-9);
                    ode.dense_at_s(i, root).abs()
                }
            };
            max[k] = max[k].max(value);
            last = Some((i, value));
        } else {
            last = None;
        }
    }
}

/// The plant seen through the time map of a step next to a damper reversal
/// at t*: t = t* - (sigma0 - r)^2 before it (`pre`), t = t* + r^2 after it.
struct Warp<'a> {
    plant: &'a Plant<'a>,
    t_star: f64,
    sigma0: f64,
    pre: bool,
}

impl Rhs<NY> for Warp<'_> {
    #[inline]
    fn rhs(&self, r: f64, y: &[f64; NY], dy: &mut [f64; NY]) {
        let (t, dtdr) = if self.pre {
            let s = self.sigma0 - r;
            (self.t_star - s * s, 2.0 * s)
        } else {
            (self.t_star + r * r, 2.0 * r)
        };
        self.plant.rhs(t, y, dy);
        for v in dy.iter_mut() {
            *v *= dtdr;
        }
    }
}

/// How long after a reversal the steps stay in r, in tentative steps.
const POST_SPAN: f64 = 3.0;

/// Internal tolerance relative to the user's: what makes the global error of
/// a 20 s run stay within 10 x tol (SPEC section 3).
const TOL_SAFETY: f64 = 1.0;

fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a.abs() < 1e-300 {
        return if b.abs() > 1e-300 {
            vec![-c / b]
        } else {
            vec![]
        };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    let mut r = vec![q / a];
    if q != 0.0 {
        r.push(c / q);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::{
        approach_gap, Config, Inputs, Ramp, Sim, APPROACH_ERROR, APPROACH_RHO, KINK_END,
        KINK_GROWTH_SHARE, KINK_GROWTH_V, KINK_START,
    };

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
                        ..sim.inputs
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
                    sim.set_inputs(Inputs { road, ..sim.inputs });
                }
                sim.advance(k as f64 * 1e-3).unwrap();
            }
            (sim.x(), sim.counters())
        };
        assert_eq!(run(true), run(false));
    }

    /// DOPRI5's 5th-order weights and nodes (Hairer, Norsett, Wanner).
    const B: [f64; 7] = crate::solver::WEIGHTS;
    const C: [f64; 7] = crate::solver::NODES;

    /// The quadrature error of DOPRI5's 5th-order weights on (rho + 1 - s)^(1/2),
    /// s in [0, 1]: a step of size H that ends rho H before a kink errs by C
    /// H^1.5 T_pre(rho) (C: the square-root term's strength). T_pre(0) =
    /// KINK_END.
    fn kink_error_before(rho: f64) -> f64 {
        let exact = 2.0 / 3.0 * ((1.0 + rho) * (1.0 + rho).sqrt() - rho * rho.sqrt());
        let quad: f64 = B
            .iter()
            .zip(&C)
            .map(|(b, c)| b * (rho + 1.0 - c).sqrt())
            .sum();
        (exact - quad).abs()
    }

    /// Quadrature error of the weights on (rho + s)^(1/2), s in [0, 1].
    fn t(rho: f64) -> f64 {
        let exact = 2.0 / 3.0 * ((1.0 + rho).powf(1.5) - rho.powf(1.5));
        exact
            - B.iter()
                .zip(&C)
                .map(|(b, c)| b * (rho + c).sqrt())
                .sum::<f64>()
    }

    /// The error constants of the steps next to a kink are those of the tableau.
    #[test]
    fn kink_constants_follow_from_the_tableau() {
        let end = 2.0 / 3.0
            - B.iter()
                .zip(&C)
                .map(|(b, c)| b * (1.0 - c).sqrt())
                .sum::<f64>();
        assert!((end / KINK_END - 1.0).abs() < 1e-12, "{end}");
        assert!((t(0.0) / KINK_START - 1.0).abs() < 1e-12, "{}", t(0.0));
        // what the embedded estimate (5th- minus 4th-order weights) sees of
        // them: about 1/6 of the step onto a kink, 1/37 of the step off it
        const E: [f64; 7] = crate::solver::ERROR_WEIGHTS;
        let seen = |f: &dyn Fn(f64) -> f64| E.iter().zip(&C).map(|(e, &c)| e * f(c)).sum::<f64>();
        let end_ratio = KINK_END / seen(&|c| (1.0 - c).sqrt()).abs();
        let start_ratio = KINK_START / seen(&|c| c.sqrt()).abs();
        assert!((5.5..6.5).contains(&end_ratio), "{end_ratio}");
        assert!((36.0..38.0).contains(&start_ratio), "{start_ratio}");
        for (k, &v) in KINK_GROWTH_V.iter().enumerate() {
            let rho = 2f64.powf((k as f64 - 12.0) / 2.0);
            let want = t(rho) / rho.powf(1.5);
            assert!((v / want - 1.0).abs() < 1e-8, "k {k}: {v} vs {want}");
        }
        // before a kink: T_pre(0) is the constant of a step ending on it, and
        // the error falls as the step ends farther away (monotonely over the
        // grid approach_gap uses)
        assert!((kink_error_before(0.0) / KINK_END - 1.0).abs() < 1e-12);
        for (rho, e) in APPROACH_RHO.into_iter().zip(APPROACH_ERROR) {
            let want = kink_error_before(rho) * (1.0 + rho).powf(-1.5);
            assert!((e / want - 1.0).abs() < 1e-9, "rho {rho}: {e} vs {want}");
        }
        let mut last = f64::INFINITY;
        for k in 0..22 {
            let rho = 0.01 * 1.25f64.powi(k);
            let e = kink_error_before(rho);
            assert!(e < last, "rho {rho}: {e} !< {last}");
            last = e;
        }
    }

    /// The step towards a kink ends where its kink error fits the share, and
    /// a weaker kink or a shorter way lets it end closer.
    #[test]
    fn approach_steps_fit_their_kink_error() {
        for c in [1e3, 1e5, 1e7] {
            for span in [1e-4, 1e-3, 1e-2] {
                let d = approach_gap(c, span);
                let h = span - d;
                let rho = d / h;
                assert!(d > 0.0 && d < span, "c {c} span {span}: gap {d}");
                let err = c * h.powf(1.5) * kink_error_before(rho);
                assert!(
                    err <= KINK_GROWTH_SHARE * (1.0 + 1e-12)
                        || rho >= APPROACH_RHO[APPROACH_RHO.len() - 1] - 1e-12,
                    "{err}"
                );
                assert!(approach_gap(c / 10.0, span) <= d);
            }
        }
    }
}
