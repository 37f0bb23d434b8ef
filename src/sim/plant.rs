//! The right-hand side the solver sees: the car with its road and inputs
//! over one smooth stretch ([`Plant`]), the solver's state layout, and the
//! time map of the steps next to a reversal ([`Warp`]).

use super::*;

/// Solver state size: the 14 mechanical states, the quadrature of a_z_s^2
/// and one idle component (always 0, out of the error control) that makes
/// the solver's loops run over pairs, so that they vectorise.
pub const NY: usize = NX + 2;

pub(super) const Q: usize = NX;

pub(super) const PAD: usize = NX + 1;

/// The right-hand side seen by the solver over one smooth stretch: road and
/// actuator inputs fixed or ramped, statistics window open or not.
pub(super) struct Plant<'a> {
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

    /// Keeps the kinematics of the new state (read by `Stepper::kin`).
    #[inline]
    fn rhs_at_step_end(&self, t: f64, y: &[f64; NY], dy: &mut [f64; NY]) {
        self.last.set(Some(self.eval(t, y, dy)));
    }
}

/// The plant seen through the time map of a step next to a damper reversal
/// at t*: t = t* - (sigma0 - r)^2 before it (`pre`), t = t* + r^2 after it.
pub(super) struct Warp<'a> {
    pub(super) plant: &'a Plant<'a>,
    pub(super) t_star: f64,
    pub(super) sigma0: f64,
    pub(super) pre: bool,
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

impl Sim {
    /// The right-hand side for the current smooth stretch. Takes the fields
    /// it reads so that the solver can be borrowed mutably beside it.
    pub(super) fn plant<'a>(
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
}
