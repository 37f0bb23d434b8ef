//! The wheels' statistics over the window (MODEL.md §11-12), exact to the
//! solver tolerance like the maxima of `stats.rs`: the largest tire
//! extension v_j (for `tire_load_min_*`), the suspension travel used
//! (`defl_max_*`, with the ride metrics) and the time each wheel flies
//! (`airborne_time_*`, with the unilateral tire). Between two points of a
//! step they come from its dense output; steps end on every lift-off and
//! touchdown, so a wheel flies over a whole step or not at all.

use super::*;

/// What the window keeps of the wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Wheels {
    /// max of v_j = Z_u,j - z_road,j over the window
    pub(super) v_max: [f64; 4],
    /// max |u_j| over the window (with the ride metrics; else 0)
    pub(super) defl_max: [f64; 4],
    /// seconds of the window with zero tire load
    pub(super) airborne: [f64; 4],
    /// the tire extensions at a road edge the solver has reached but the
    /// current time may not have (look-ahead), and the edge's time
    /// (infinite: none); they count once the statistics reach it
    pub(super) at_edge: [f64; 4],
    pub(super) edge_t: f64,
}

impl Default for Wheels {
    fn default() -> Self {
        Wheels {
            v_max: [0.0; 4],
            defl_max: [0.0; 4],
            airborne: [0.0; 4],
            at_edge: [f64::NEG_INFINITY; 4],
            edge_t: f64::INFINITY,
        }
    }
}

impl Wheels {
    /// The tire extensions and (with the ride metrics) the deflections of
    /// the state `x` on the road `road` enter the maxima.
    pub(super) fn take(&mut self, car: &Car, x: &[f64; NX], road: &[f64; 4], ride: bool) {
        for j in 0..4 {
            self.v_max[j] = self.v_max[j].max(x[Z_U + j] - road[j]);
        }
        if ride {
            let u = car.deflections(x);
            for (m, u) in self.defl_max.iter_mut().zip(u) {
                *m = m.max(u.abs());
            }
        }
    }

    pub(super) fn save(&self, w: &mut Writer) {
        w.f64s(&self.v_max);
        w.f64s(&self.defl_max);
        w.f64s(&self.airborne);
        w.f64s(&self.at_edge);
        w.f64(self.edge_t);
    }

    /// The extensions of a pending edge, once the statistics reach time `t`.
    #[inline]
    pub(super) fn reach(&mut self, t: f64) {
        if t >= self.edge_t {
            for (v, e) in self.v_max.iter_mut().zip(self.at_edge) {
                *v = v.max(e);
            }
            self.at_edge = [f64::NEG_INFINITY; 4];
            self.edge_t = f64::INFINITY;
        }
    }

    pub(super) fn load(r: &mut Reader) -> Result<Wheels, BlobError> {
        let wheels = Wheels {
            v_max: r.f64s()?,
            defl_max: r.f64s()?,
            airborne: r.f64s()?,
            at_edge: r.f64s()?,
            edge_t: r.f64()?,
        };
        let non_negative = wheels.defl_max.iter().chain(&wheels.airborne);
        let pending = wheels.edge_t.is_finite() == wheels.at_edge.iter().all(|v| v.is_finite());
        if !wheels.v_max.iter().all(|v| v.is_finite())
            || !pending
            || wheels.edge_t.is_nan()
            || !non_negative.into_iter().all(|v| v.is_finite() && *v >= 0.0)
        {
            return Err(BlobError::Invalid("wheel statistics"));
        }
        Ok(wheels)
    }
}

impl<const N: usize> Run<N> {
    /// The road under the solver's last step, as ramps in t (constant on
    /// the square wave, whose edges end steps).
    pub(super) fn step_road(&self) -> [Ramp; 4] {
        match &self.road.edges {
            Some(_) => self.road.seg.map(Ramp::constant),
            None => self.inputs.road,
        }
    }

    /// The wheels' statistics at the window's opening: the values now.
    pub(super) fn open_wheels(&mut self) {
        let y = *self.stepper.y();
        let road = self.solver_road();
        let mut w = Wheels {
            v_max: std::array::from_fn(|j| y[Z_U + j] - road[j]),
            ..Wheels::default()
        };
        if rides(N) {
            let x: &[f64; NX] = y[..NX].try_into().unwrap();
            w.defl_max = self.car.deflections(x).map(f64::abs);
        }
        self.stats.wheels = w;
    }

    /// Whether the wheels' statistics need every step, not only those where
    /// a position turned: with the ride metrics (the deflections), the
    /// unilateral tire (the flights) or a sloped road (the extensions).
    #[inline]
    pub(super) fn wheels_need_steps(&self) -> bool {
        rides(N)
            || self.car.unilateral()
            || (self.road.edges.is_none() && self.inputs.road.iter().any(|r| r.slope != 0.0))
    }

    /// The tire extensions at the solver's state on the road it uses now,
    /// at the end of a smooth stretch (a road edge, new inputs; before and
    /// after), where v_j can be largest without turning. They count once
    /// the statistics reach that time, which the current time may not have
    /// (the solver steps past communication points).
    pub(super) fn note_tire_extension(&mut self) {
        let (y, road) = (*self.stepper.y(), self.solver_road());
        let w = &mut self.stats.wheels;
        w.edge_t = self.stepper.t();
        for j in 0..4 {
            w.at_edge[j] = w.at_edge[j].max(y[Z_U + j] - road[j]);
        }
    }

    /// The wheels' statistics over [a, b] inside the solver's last step, in
    /// its time t, from the states `x_a` and `x_b` there, and the wheels'
    /// maxima inside that the position maxima found (`peaks`). On a level
    /// road the extension's maxima are the wheels' (`peaks`), and its value
    /// at b counts only where a stretch ends ([`Run::note_tire_extension`],
    /// and the current time in `stats_with`): no work per step.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn track_wheels(
        &self,
        w: &mut Wheels,
        peaks: &[f64; 4],
        a: f64,
        x_a: &[f64; N],
        b: f64,
        x_b: &[f64; N],
    ) {
        let ode = &*self.stepper;
        let road = self.step_road();
        let (sa, sb) = (ode.normalised(a), ode.normalised(b));
        let (t0, h) = ode.last_step();
        let level = road.iter().all(|r| r.slope == 0.0);
        for (j, road_j) in road.iter().enumerate() {
            let i = Z_U + j;
            if level {
                w.v_max[j] = w.v_max[j].max(peaks[j] - road_j.value);
            } else {
                // the value at b, and a maximum inside where the rate of
                // v_j turns from up to down
                let slope = road_j.slope;
                w.v_max[j] = w.v_max[j].max(x_b[i] - road_j.at(b));
                if x_a[i + VEL] - slope > 0.0 && x_b[i + VEL] - slope <= 0.0 {
                    let mut c = ode.dense_poly(i + VEL);
                    c[0] -= slope;
                    // the value is flat in the root: 1e-9 in s is plenty
                    let s = newton_root(|s| quartic(&c, s), sa, sb, false, 1e-9);
                    let v = ode.dense_at_s(i, s) - road_j.at(t0 + s * h);
                    w.v_max[j] = w.v_max[j].max(v);
                }
            }
            if self.car.unilateral() {
                // no lift-off or touchdown inside: the middle tells
                let s = 0.5 * (sa + sb);
                let v = ode.dense_at_s(i, s) - road_j.at(t0 + s * h);
                if self.car.lift_indicator(j, v) >= 0.0 {
                    w.airborne[j] += b - a;
                }
            }
        }
        if rides(N) {
            self.track_deflection(w, (sa, x_a), (sb, x_b), (a == t0, b == ode.t()));
        }
    }

    /// max |u_j| over [sa, sb] of the last step (normalised time): the
    /// value at the end and at any reversal inside (a root of u-dot_j).
    ///
    /// Its values at the ends of the window so far are noted there (the
    /// opening, and the current time in `stats_with`); inside, |u_j| peaks
    /// only where u-dot_j changes sign, which with damper events is mostly
    /// where a step ends on a reversal, within 1e-5 of a step (the value
    /// is flat there, so that end counts as the root).
    fn track_deflection(
        &self,
        w: &mut Wheels,
        a: (f64, &[f64; N]),
        b: (f64, &[f64; N]),
        (at_start, at_end): (bool, bool),
    ) {
        let ode = &*self.stepper;
        let (x_a, x_b): (&[f64; NX], &[f64; NX]) =
            (a.1[..NX].try_into().unwrap(), b.1[..NX].try_into().unwrap());
        // u-dot_j with the lever cosines at b held (they hardly change over
        // a step; the root only locates the extremum, whose value is flat);
        // at the step's end they are known
        let kin = if at_end {
            self.stepper.kin(&self.car)
        } else {
            self.car.kinematics(x_b)
        };
        let wt = self.car.rate_weights(kin.cos_theta, kin.cos_phi);
        // the signs at the ends from u-dot_j itself, with the cosines of
        // each end: a step's end and the next one's start must agree, or a
        // reversal on the boundary between them is lost (at the step's
        // start they are known too: the kinematics of the step before)
        let du_a = if at_start {
            self.stepper.kin_start(&self.car).du
        } else {
            self.car.kinematics(x_a).du
        };
        let mut polys = None;
        for (j, wt_j) in wt.iter().enumerate() {
            let (r_a, r_b) = (du_a[j], kin.du[j]);
            if (r_a > 0.0) == (r_b > 0.0) {
                continue;
            }
            let (pz, pth, pph) = *polys.get_or_insert_with(|| {
                (
                    ode.dense_poly(Z_S + VEL),
                    ode.dense_poly(THETA + VEL),
                    ode.dense_poly(PHI + VEL),
                )
            });
            let pu = ode.dense_poly(Z_U + j + VEL);
            let c: [f64; 5] =
                std::array::from_fn(|k| pz[k] + wt_j[0] * pth[k] + wt_j[1] * pph[k] - pu[k]);
            let s = newton_root(|s| quartic(&c, s), a.0, b.0, r_b > 0.0, 1e-9);
            let mut x = [0.0; NX];
            for i in [Z_S, PHI, THETA, Z_U + j] {
                x[i] = ode.dense_at_s(i, s);
            }
            w.defl_max[j] = w.defl_max[j].max(self.car.deflections(&x)[j].abs());
        }
    }

    /// The wheels' statistics at the end of an RK4 step of size `h` (no
    /// dense output: the values at the steps' ends).
    pub(super) fn track_wheels_rk4(&mut self, h: f64) {
        let y = *self.stepper.y();
        let road = self.solver_road();
        let u = self.car.deflections(y[..NX].try_into().unwrap());
        let w = &mut self.stats.wheels;
        for j in 0..4 {
            let v = y[Z_U + j] - road[j];
            w.v_max[j] = w.v_max[j].max(v);
            if self.car.unilateral() && self.car.lift_indicator(j, v) >= 0.0 {
                w.airborne[j] += h;
            }
            if rides(N) {
                w.defl_max[j] = w.defl_max[j].max(u[j].abs());
            }
        }
    }
}
