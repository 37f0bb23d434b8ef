//! The right-hand side the solver sees: the car with its road and inputs
//! over one smooth stretch ([`Plant`]), the solver's state layout, and the
//! time map of the steps next to a reversal ([`Warp`]).

use super::*;

/// Solver state size without the ride metrics: the 14 mechanical states,
/// the quadrature of a_z_s^2 and one idle component (always 0, out of the
/// error control) that makes the solver's loops run over pairs, so that
/// they vectorise.
pub const NY: usize = NX + 2;

/// Solver state size with the ride metrics (MODEL.md §12): the mechanical
/// states, the eight W_k states (under the error control, MODEL.md §12),
/// the quadrature of a_z_s^2, that of the weighted a_z_s^2 and those of
/// the four F_t,j^2.
pub const NY_RIDE: usize = QT + 4;

/// The first W_k state (with the ride metrics)
pub(super) const WK: usize = NX;
/// int a_w^2 dt, a_w the weighted a_z_s (with the ride metrics)
pub(super) const QW: usize = WK + N_WK + 1;
/// int F_t,fl^2 dt, then fr, rl, rr (with the ride metrics)
pub(super) const QT: usize = QW + 1;

/// The components that the right-hand side reads come first in both
/// layouts, the quadratures after them: the solver forms no stage values
/// for those (`Rhs::READS`). This is the number of the first.
#[inline(always)]
pub(super) const fn reads(n: usize) -> usize {
    if rides(n) {
        WK + N_WK
    } else {
        NX
    }
}

/// int a_z_s^2 dt in the layout of `n` states: the first quadrature
#[inline(always)]
pub(super) const fn q(n: usize) -> usize {
    reads(n)
}

/// the idle component (without the ride metrics)
pub(super) const PAD: usize = NX + 1;

/// Whether the layout of `N` states carries the ride metrics.
#[inline(always)]
pub(super) const fn rides(n: usize) -> bool {
    n == NY_RIDE
}

/// The angular frequency (rad/s) that turns the position tolerance into
/// the absolute tolerance of the W_k states, which are accelerations
/// (m/s2): tol m of travel at 5 Hz, the middle of the car's band, is
/// tol (2 pi 5)^2 m/s2. Measured (docs/MODEL.md §12, docs/SOLVER.md
/// §5.2): with it the ride metrics cost 5 % more steps at tol 1e-6 and
/// a_z_s_wrms is within 10 tol from tol 1e-5 to 1e-9 (25 tol at 1e-4);
/// with tol m/s2 it would take 2.4 times the steps.
const OMEGA_REF: f64 = 2.0 * std::f64::consts::PI * 5.0;

/// The absolute tolerances of the layout of `N` states for tolerance
/// `tol`: tol for the mechanical states (m, rad, m/s, rad/s) and the
/// quadratures, tol OMEGA_REF^2 for the W_k states, divided by how far
/// each one's error reaches into a_w (`WK_REACH`, MODEL.md §12): a_w is
/// all the statistics read of the filter, and the 100 Hz low pass's
/// second state, which reaches it at 0.46, shortened 2 % of the steps.
pub(super) fn abs_tolerances<const N: usize>(tol: f64) -> [f64; N] {
    std::array::from_fn(|i| {
        if rides(N) && (WK..WK + N_WK).contains(&i) {
            tol * OMEGA_REF * OMEGA_REF / WK_REACH[i - WK]
        } else {
            tol
        }
    })
}

/// The error weights of the layout of `N` states: 1 for the mechanical and
/// the W_k states, 0 for the quadratures and the idle component (they are
/// integrated outside the error control).
pub(super) fn weights<const N: usize>() -> [f64; N] {
    debug_assert!(N == NY || N == NY_RIDE, "no layout of {N} states");
    std::array::from_fn(|i| {
        let filter = rides(N) && (WK..WK + N_WK).contains(&i);
        if i < NX || filter {
            1.0
        } else {
            0.0
        }
    })
}

/// The right-hand side seen by the solver over one smooth stretch: road and
/// actuator inputs fixed or ramped, statistics window open or not.
pub(super) struct Plant<'a, const N: usize> {
    pub(super) car: &'a Car,
    pub(super) road: [Ramp; 4],
    pub(super) f_act: [Ramp; 4],
    /// some input has a slope: evaluate the ramps at t
    pub(super) ramps: bool,
    /// the inputs' values, when none has a slope
    pub(super) road_value: [f64; 4],
    pub(super) f_act_value: [f64; 4],
    pub(super) quadrature: bool,
    /// what the evaluation at the last trial's new state handed back
    pub(super) last: Cell<Option<Kinematics>>,
}

impl<const N: usize> Plant<'_, N> {
    /// y' = f(t, y), and the kinematics it used.
    #[inline(always)]
    fn eval(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) -> Kinematics {
        let (kin, road) = if self.ramps {
            let (road, f_act) = (self.road.map(|r| r.at(t)), self.f_act.map(|r| r.at(t)));
            let kin = self.car.rhs(&y[..NX], &road, &f_act, &mut dy[..NX]);
            (kin, road)
        } else {
            let kin = self
                .car
                .rhs(&y[..NX], &self.road_value, &self.f_act_value, &mut dy[..NX]);
            (kin, self.road_value)
        };
        let a = dy[Z_S + VEL];
        dy[q(N)] = if self.quadrature { a * a } else { 0.0 };
        if rides(N) {
            self.ride(y, &road, a, dy);
        } else {
            dy[PAD] = 0.0;
        }
        kin
    }

    /// The ride metrics' part of y' (MODEL.md §12): the W_k filter driven
    /// by a_z_s, and the quadratures of its output and of F_t,j, squared.
    #[inline(always)]
    fn ride(&self, y: &[f64; N], road: &[f64; 4], a: f64, dy: &mut [f64; N]) {
        let (x, dx) = (&y[WK..WK + N_WK], &mut dy[WK..WK + N_WK]);
        let a_w = WK_FILTER.eval(x.try_into().unwrap(), a, dx.try_into().unwrap());
        // the four tire forces side by side, so that they vectorise
        let v: [f64; 4] = std::array::from_fn(|j| y[Z_U + j] - road[j]);
        let f: [f64; 4] = std::array::from_fn(|j| self.car.tire_force(j, v[j]));
        if self.quadrature {
            dy[QW] = a_w * a_w;
            for j in 0..4 {
                dy[QT + j] = f[j] * f[j];
            }
        } else {
            dy[QW..QT + 4].fill(0.0);
        }
    }
}

impl<const N: usize> Rhs<N> for Plant<'_, N> {
    const READS: usize = reads(N);

    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.eval(t, y, dy);
    }

    /// Keeps the kinematics of the new state (read by `Stepper::kin`).
    #[inline(always)]
    fn rhs_at_step_end(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.last.set(Some(self.eval(t, y, dy)));
    }
}

/// The plant seen through the time map of a step next to a damper reversal
/// at t*: t = t* - (sigma0 - r)^2 before it (`pre`), t = t* + r^2 after it.
pub(super) struct Warp<'a, const N: usize> {
    pub(super) plant: &'a Plant<'a, N>,
    pub(super) t_star: f64,
    pub(super) sigma0: f64,
    pub(super) pre: bool,
}

impl<const N: usize> Rhs<N> for Warp<'_, N> {
    const READS: usize = reads(N);

    #[inline]
    fn rhs(&self, r: f64, y: &[f64; N], dy: &mut [f64; N]) {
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

impl<const N: usize> Run<N> {
    /// The right-hand side for the current smooth stretch. Takes the fields
    /// it reads so that the solver can be borrowed mutably beside it.
    pub(super) fn plant<'a>(
        car: &'a Car,
        edges: &Option<EdgeTracker>,
        inputs: &Inputs,
        quadrature: bool,
    ) -> Plant<'a, N> {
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
}
