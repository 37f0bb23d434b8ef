//! Physics of the nonlinear full-car model with a front stabilizer bar
//! (docs/MODEL.md §1-3, paper Eqs. 1-9). Nothing here knows about FMI or about
//! the solver: it maps a state, a road and actuator forces to derivatives.

pub use sim_base::ParamError;

mod params;

/// Number of mechanical states: 7 positions followed by 7 velocities.
pub const NX: usize = 14;

/// Index of each position in the state vector; the matching velocity is at `+ 7`.
pub const Z_S: usize = 0;
pub const PHI: usize = 1;
pub const THETA: usize = 2;
/// First wheel heave; wheels are `Z_U + j` for j in [`FL`, `FR`, `RL`, `RR`].
pub const Z_U: usize = 3;
/// Offset from a position to its velocity.
pub const VEL: usize = 7;

/// The largest body roll and pitch |phi|, |theta| (rad) the model takes
/// (about 86 degrees; the lever arms scale with their cosines).
pub const ANGLE_BOUND: f64 = 1.5;

/// Corner indices, in the order fl, fr, rl, rr used everywhere.
pub const FL: usize = 0;
pub const FR: usize = 1;
pub const RL: usize = 2;
pub const RR: usize = 3;
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// Roll sign rho_j of each corner (+1 left, -1 right), MODEL.md §1.
const RHO: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Exact sine and cosine (to an ulp or two), fast for the small body
/// angles the car actually reaches: Taylor series through x^17 / x^18 for
/// |x| <= 0.8 (truncation below 1e-19), the library functions beyond.
/// Not the small-angle approximation: MODEL.md §1 wants the exact trigonometry.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax > 0.8 {
        return x.sin_cos();
    }
    let x2 = x * x;
    // sin x = x (1 - x^2/3! + x^4/5! - ...), cos x = 1 - x^2/2! + x^4/4! - ...
    const S: [f64; 9] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362880.0,
        -1.0 / 39916800.0,
        1.0 / 6227020800.0,
        -1.0 / 1307674368000.0,
        1.0 / 355687428096000.0,
        -1.0 / 121645100408832000.0,
    ];
    const C: [f64; 9] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3628800.0,
        1.0 / 479001600.0,
        -1.0 / 87178291200.0,
        1.0 / 20922789888000.0,
        -1.0 / 6402373705728000.0,
    ];
    // the body angles stay below 0.125 rad: six terms leave < 1e-20 there,
    // and below 1/32 rad, where they mostly are, four leave < 3e-22
    let (ps, pc) = if ax <= 0.03125 {
        (horner::<4>(x2, &S), horner::<4>(x2, &C))
    } else if ax <= 0.125 {
        (horner::<6>(x2, &S), horner::<6>(x2, &C))
    } else {
        (horner::<9>(x2, &S), horner::<9>(x2, &C))
    };
    (x + x * x2 * ps, 1.0 + x2 * pc)
}

/// c[0] + c[1] y + ... + c[N-1] y^(N-1), unrolled.
#[inline(always)]
fn horner<const N: usize>(y: f64, c: &[f64; 9]) -> f64 {
    let mut p = c[N - 1];
    let mut k = N - 1;
    while k > 0 {
        k -= 1;
        p = p * y + c[k];
    }
    p
}

pub use params::{CarParams, TireContact};

/// Everything the right-hand side needs, laid out per corner for speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    k_lin: [f64; 4],
    k_nl: [f64; 4],
    c_lin: [f64; 4],
    c_nl: [f64; 4],
    c_asym: [f64; 4],
    k_tire: [f64; 4],
    /// the static wheel loads L0_j
    l0: [f64; 4],
    /// the largest tire tension: L0_j with the unilateral tire, else infinite
    cap: [f64; 4],
    /// the unilateral tire (`tire_contact` = 1)
    unilateral: bool,
    inv_m_u: [f64; 4],
    /// pitch lever lambda_j: -a front, +b rear (MODEL.md §1)
    lambda: [f64; 4],
    /// rho_j * s / 2
    rho_half_s: [f64; 4],
    inv_m_s: f64,
    inv_i_phi: f64,
    inv_i_theta: f64,
    k_bar: f64,
    inv_s: f64,
}

/// The linearized equations of motion M q'' + C q' + K q = 0 in the seven
/// coordinates q = (Z_s, phi, theta, Z_u,fl, Z_u,fr, Z_u,rl, Z_u,rr)
/// ([`Car::linear_terms`]). M is diagonal and kept as its inverse, the
/// factor [`Car::rhs`] multiplies by; C and K are symmetric.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearTerms {
    /// 1/m_s, 1/I_phi, 1/I_theta, 1/m_u,j
    pub inv_mass: [f64; 7],
    /// C = sum_j c_lin,j G_j G_j^T, G_j = du_j/dq
    pub damping: [[f64; 7]; 7],
    /// K = sum_j (k_lin,j G_j G_j^T + k_tire,j e_j e_j^T) + k_bar h h^T
    pub stiffness: [[f64; 7]; 7],
}

/// Forces and kinematics at one instant, for outputs and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// suspension deflection u_j (positive = extension)
    pub u: [f64; 4],
    /// deflection rate u-dot_j
    pub du: [f64; 4],
    /// spring force F_s,j (Eq. 1)
    pub f_spring: [f64; 4],
    /// damper force F_c,j (Eq. 2)
    pub f_damper: [f64; 4],
    /// tire force F_t,j = k_tire v_j (Eq. 3)
    pub f_tire: [f64; 4],
    /// net suspension force P_j = F_s + F_c - F_act
    pub p: [f64; 4],
    /// bar moment M (Eq. 4/9)
    pub m_bar: f64,
    /// cos(theta), cos(phi): the lever factors of Eqs. 5
    pub cos_theta: f64,
    pub cos_phi: f64,
}

/// The deflection rates and the lever cosines at one state: what
/// [`Car::rhs`] computes on its way and hands back, because the solver needs
/// them again between steps at the state its last stage was evaluated at
/// (the reversal tests and predictions), and they cost two cosines there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// deflection rate u-dot_j (MODEL.md §1)
    pub du: [f64; 4],
    pub cos_theta: f64,
    pub cos_phi: f64,
}

impl Car {
    pub fn new(p: &CarParams) -> Car {
        let fr = |front: f64, rear: f64| [front, front, rear, rear];
        Car {
            k_lin: fr(p.k_lin_front, p.k_lin_rear),
            k_nl: fr(p.k_nl_front, p.k_nl_rear),
            c_lin: fr(p.c_lin_front, p.c_lin_rear),
            c_nl: fr(p.c_nl_front, p.c_nl_rear),
            c_asym: fr(p.c_asym_front, p.c_asym_rear),
            k_tire: fr(p.k_tire_front, p.k_tire_rear),
            l0: p.static_loads(),
            cap: match p.tire_contact {
                TireContact::Linear => [f64::INFINITY; 4],
                TireContact::Unilateral => p.static_loads(),
            },
            unilateral: p.tire_contact == TireContact::Unilateral,
            inv_m_u: fr(1.0 / p.m_u_front, 1.0 / p.m_u_rear),
            lambda: fr(-p.a, p.b),
            rho_half_s: RHO.map(|r| r * 0.5 * p.s),
            inv_m_s: 1.0 / p.m_s,
            inv_i_phi: 1.0 / p.i_phi,
            inv_i_theta: 1.0 / p.i_theta,
            k_bar: p.k_bar(),
            inv_s: 1.0 / p.s,
        }
    }

    /// The tire force F_t,j at tire extension v (MODEL.md §2, §11): k_tire v,
    /// capped at the static load with the unilateral tire (the wheel flies
    /// once the tire would pull harder than the load that compresses it).
    /// The comparison keeps a NaN.
    #[inline(always)]
    pub fn tire_force(&self, j: usize, v: f64) -> f64 {
        let f = self.k_tire[j] * v;
        if f > self.cap[j] {
            self.cap[j]
        } else {
            f
        }
    }

    /// The static wheel loads L0_j (MODEL.md §11).
    pub fn static_loads(&self) -> [f64; 4] {
        self.l0
    }

    /// The tire stiffness of corner j.
    #[inline]
    pub fn k_tire(&self, j: usize) -> f64 {
        self.k_tire[j]
    }

    /// Whether the tires can leave the road (`tire_contact` = 1).
    #[inline]
    pub fn unilateral(&self) -> bool {
        self.unilateral
    }

    /// The lift-off indicator of corner j at tire extension v (MODEL.md §11):
    /// k_tire v - L0_j, >= 0 while the wheel flies.
    #[inline]
    pub fn lift_indicator(&self, j: usize, v: f64) -> f64 {
        self.k_tire[j] * v - self.l0[j]
    }

    /// The tire's potential energy at extension v: the integral of F_t,j.
    fn tire_energy(&self, j: usize, v: f64) -> f64 {
        let (k, cap) = (self.k_tire[j], self.cap[j]);
        if k * v > cap {
            // linear up to the cap, then the constant force L0
            cap * v - 0.5 * cap * cap / k
        } else {
            0.5 * k * v * v
        }
    }

    /// Suspension deflection rates u-dot_j (MODEL.md §1): the damper reversals are their roots.
    #[inline]
    pub fn deflection_rates(&self, x: &[f64], du: &mut [f64; 4]) {
        *du = self.kinematics(x).du;
    }

    /// Suspension deflections u_j of the four corners (MODEL.md §1).
    pub fn deflections(&self, x: &[f64; NX]) -> [f64; 4] {
        let (s_th, s_ph) = (sin_cos(x[THETA]).0, sin_cos(x[PHI]).0);
        std::array::from_fn(|j| {
            x[Z_S] + self.lambda[j] * s_th + self.rho_half_s[j] * s_ph - x[Z_U + j]
        })
    }

    /// The weights of the body rates in u-dot_j at the angles whose cosines
    /// are given (MODEL.md §1): u-dot_j = Z_s' + w_j0 theta' + w_j1 phi' - Z_u,j'
    /// with w_j = (lambda_j cos theta, rho_j s/2 cos phi). Linear in the
    /// velocities, so a caller can combine polynomials of them into one.
    #[inline]
    pub fn rate_weights(&self, cos_theta: f64, cos_phi: f64) -> [[f64; 2]; 4] {
        std::array::from_fn(|j| [self.lambda[j] * cos_theta, self.rho_half_s[j] * cos_phi])
    }

    /// The deflection rates and lever cosines at the state `x`, as
    /// [`Car::rhs`] hands them back.
    #[inline]
    pub fn kinematics(&self, x: &[f64]) -> Kinematics {
        let (cos_theta, cos_phi) = (sin_cos(x[THETA]).1, sin_cos(x[PHI]).1);
        let w = self.rate_weights(cos_theta, cos_phi);
        let du = std::array::from_fn(|j| {
            x[Z_S + VEL] + w[j][0] * x[THETA + VEL] + w[j][1] * x[PHI + VEL] - x[Z_U + j + VEL]
        });
        Kinematics {
            du,
            cos_theta,
            cos_phi,
        }
    }

    /// u-dot_j of one corner (MODEL.md §1).
    #[inline]
    pub fn deflection_rate(&self, x: &[f64; NX], j: usize) -> f64 {
        let mut du = [0.0; 4];
        self.deflection_rates(x, &mut du);
        du[j]
    }

    /// Time derivatives of the deflection rates, d(u-dot_j)/dt, from the state
    /// and its derivative: used to refine the time of a damper reversal.
    pub fn deflection_accels(&self, x: &[f64], dx: &[f64]) -> [f64; 4] {
        let (s_th, c_th) = sin_cos(x[THETA]);
        let (s_ph, c_ph) = sin_cos(x[PHI]);
        let (w_th, w_ph) = (x[THETA + VEL], x[PHI + VEL]);
        std::array::from_fn(|j| {
            dx[Z_S + VEL]
                + self.lambda[j] * (c_th * dx[THETA + VEL] - s_th * w_th * w_th)
                + self.rho_half_s[j] * (c_ph * dx[PHI + VEL] - s_ph * w_ph * w_ph)
                - dx[Z_U + j + VEL]
        })
    }

    /// Size of the square-root damper term's effect on corner j's wheel
    /// acceleration near a reversal where u-dot changes at the rate `ddu`:
    /// c_nl sqrt(|ddu|) / m_u, the coefficient of |t - t*|^(1/2).
    pub fn reversal_strength(&self, j: usize, ddu: f64) -> f64 {
        self.c_nl[j] * ddu.abs().sqrt() * self.inv_m_u[j]
    }

    /// Whether corners `a` and `b` have the same square-root damper term
    /// (c_nl and m_u: what [`Car::reversal_strength`] depends on).
    pub fn same_reversal_law(&self, a: usize, b: usize) -> bool {
        self.c_nl[a] == self.c_nl[b] && self.inv_m_u[a] == self.inv_m_u[b]
    }

    /// Deflection u_j and its rate of corner j (MODEL.md §1) from the state and
    /// the sines and cosines of theta and phi.
    #[inline(always)]
    fn corner(&self, x: &[f64; NX], j: usize, th: (f64, f64), ph: (f64, f64)) -> (f64, f64) {
        let u = x[Z_S] + self.lambda[j] * th.0 + self.rho_half_s[j] * ph.0 - x[Z_U + j];
        let du = x[Z_S + VEL]
            + self.lambda[j] * th.1 * x[THETA + VEL]
            + self.rho_half_s[j] * ph.1 * x[PHI + VEL]
            - x[Z_U + j + VEL];
        (u, du)
    }

    /// Spring force F_s,j = k_lin u + k_nl u^3 (paper Eq. 1).
    #[inline(always)]
    fn spring(&self, j: usize, u: f64) -> f64 {
        u * (self.k_lin[j] + self.k_nl[j] * u * u)
    }

    /// Damper force F_c,j = c_lin u' - c_asym |u'| + c_nl sqrt|u'| sgn u' (paper Eq. 2).
    #[inline(always)]
    fn damper(&self, j: usize, du: f64) -> f64 {
        let abs_du = du.abs();
        self.c_lin[j] * du - self.c_asym[j] * abs_du + self.c_nl[j] * abs_du.sqrt().copysign(du)
    }

    /// Bar moment M = -k_bar (phi - (Z_u,fl - Z_u,fr)/s) (paper Eq. 4/9).
    #[inline(always)]
    fn bar_moment(&self, x: &[f64; NX]) -> f64 {
        -self.k_bar * (x[PHI] - (x[Z_U + FL] - x[Z_U + FR]) * self.inv_s)
    }

    /// Corner kinematics and force laws (MODEL.md §1-2, paper Eqs. 1-4, 9).
    pub fn forces(&self, x: &[f64], road: &[f64; 4], f_act: &[f64; 4]) -> Forces {
        let x: &[f64; NX] = x.try_into().expect("14 states");
        let (s_th, c_th) = sin_cos(x[THETA]);
        let (s_ph, c_ph) = sin_cos(x[PHI]);
        let mut f = Forces::default();
        for j in 0..4 {
            let z_u = x[Z_U + j];
            let (u, du) = self.corner(x, j, (s_th, c_th), (s_ph, c_ph));
            f.u[j] = u;
            f.du[j] = du;
            f.f_spring[j] = self.spring(j, u);
            f.f_damper[j] = self.damper(j, du);
            f.f_tire[j] = self.tire_force(j, z_u - road[j]);
            f.p[j] = f.f_spring[j] + f.f_damper[j] - f_act[j];
        }
        f.cos_theta = c_th;
        f.cos_phi = c_ph;
        f.m_bar = self.bar_moment(x);
        f
    }

    /// Equations of motion (MODEL.md §3, paper Eqs. 5-7 with the pitch typo fixed):
    /// writes dx = (velocities, accelerations), and returns the kinematics
    /// it used. The hot path of the solver: the same laws as
    /// [`Car::forces`], without filling its record.
    #[inline]
    pub fn rhs(&self, x: &[f64], road: &[f64; 4], f_act: &[f64; 4], dx: &mut [f64]) -> Kinematics {
        // the tire law chosen once per call, not per corner
        if self.unilateral() {
            self.rhs_of::<true>(x, road, f_act, dx)
        } else {
            self.rhs_of::<false>(x, road, f_act, dx)
        }
    }

    /// [`Car::rhs`] with the unilateral tire (`CAP`) or the linear one
    /// (one out-of-line body each: the solver's stages call it 7 times a
    /// step, and inlined into them it ran slower).
    #[inline(never)]
    fn rhs_of<const CAP: bool>(
        &self,
        x: &[f64],
        road: &[f64; 4],
        f_act: &[f64; 4],
        dx: &mut [f64],
    ) -> Kinematics {
        let x: &[f64; NX] = x.try_into().expect("14 states");
        let dx: &mut [f64; NX] = dx.try_into().expect("14 derivatives");
        let (s_th, c_th) = sin_cos(x[THETA]);
        let (s_ph, c_ph) = sin_cos(x[PHI]);
        let m_bar = self.bar_moment(x);
        let b_bar = m_bar * self.inv_s;
        // bar reaction on the front wheels: B_fl = -M/s, B_fr = +M/s
        let bar = [-b_bar, b_bar, 0.0, 0.0];
        let (mut sum_p, mut sum_roll, mut sum_pitch) = (0.0, 0.0, 0.0);
        let mut rates = [0.0; 4];
        for j in 0..4 {
            let z_u = x[Z_U + j];
            let (u, du) = self.corner(x, j, (s_th, c_th), (s_ph, c_ph));
            rates[j] = du;
            let p = self.spring(j, u) + self.damper(j, du) - f_act[j];
            let v = z_u - road[j];
            let f_tire = if CAP {
                self.tire_force(j, v)
            } else {
                self.k_tire[j] * v
            };
            sum_p += p;
            sum_roll += self.rho_half_s[j] * p;
            sum_pitch += self.lambda[j] * p;
            dx[Z_U + j + VEL] = (p - f_tire + bar[j]) * self.inv_m_u[j];
        }
        dx[..VEL].copy_from_slice(&x[VEL..NX]);
        dx[Z_S + VEL] = -sum_p * self.inv_m_s;
        dx[PHI + VEL] = (-c_ph * sum_roll + m_bar) * self.inv_i_phi;
        dx[THETA + VEL] = -c_th * sum_pitch * self.inv_i_theta;
        Kinematics {
            du: rates,
            cos_theta: c_th,
            cos_phi: c_ph,
        }
    }

    /// The equations of motion linearized about the static equilibrium
    /// (state 0, road 0, no actuator force; MODEL.md §10): springs k_lin,
    /// tires k_tire, the bar k_bar, the dampers by c_lin alone. Exact, not
    /// a difference quotient: at rest every lever cosine is 1 and every sine
    /// has slope 1, so the Jacobian of [`Car::rhs`] with the cubic spring
    /// and the square-root and asymmetric damper terms removed is
    /// M q'' + C q' + K q = 0 with C, K assembled below.
    pub fn linear_terms(&self) -> LinearTerms {
        let mut t = LinearTerms {
            inv_mass: [
                self.inv_m_s,
                self.inv_i_phi,
                self.inv_i_theta,
                self.inv_m_u[FL],
                self.inv_m_u[FR],
                self.inv_m_u[RL],
                self.inv_m_u[RR],
            ],
            damping: [[0.0; 7]; 7],
            stiffness: [[0.0; 7]; 7],
        };
        for j in 0..4 {
            // u_j = G_j . q: du_j/dq of MODEL.md §1 at rest
            let mut g = [0.0; 7];
            g[Z_S] = 1.0;
            g[PHI] = self.rho_half_s[j];
            g[THETA] = self.lambda[j];
            g[Z_U + j] = -1.0;
            for r in 0..7 {
                for c in 0..7 {
                    t.stiffness[r][c] += self.k_lin[j] * g[r] * g[c];
                    t.damping[r][c] += self.c_lin[j] * g[r] * g[c];
                }
            }
            t.stiffness[Z_U + j][Z_U + j] += self.k_tire[j];
        }
        // the bar's twist phi - (Z_u,fl - Z_u,fr)/s = h . q
        let mut h = [0.0; 7];
        h[PHI] = 1.0;
        h[Z_U + FL] = -self.inv_s;
        h[Z_U + FR] = self.inv_s;
        for r in 0..7 {
            for c in 0..7 {
                t.stiffness[r][c] += self.k_bar * h[r] * h[c];
            }
        }
        t
    }

    /// Mechanical energy: kinetic + springs + tires + bar. With zero road and
    /// no actuators its rate is minus the damper power, so it never increases.
    pub fn energy(&self, p: &CarParams, x: &[f64], road: &[f64; 4]) -> f64 {
        let f = self.forces(x, road, &[0.0; 4]);
        let m_u = [p.m_u_front, p.m_u_front, p.m_u_rear, p.m_u_rear];
        let mut e = 0.5
            * (p.m_s * x[Z_S + VEL].powi(2)
                + p.i_phi * x[PHI + VEL].powi(2)
                + p.i_theta * x[THETA + VEL].powi(2));
        for j in 0..4 {
            let (u, v) = (f.u[j], x[Z_U + j] - road[j]);
            e += 0.5 * m_u[j] * x[Z_U + j + VEL].powi(2)
                + 0.5 * self.k_lin[j] * u * u
                + 0.25 * self.k_nl[j] * u.powi(4)
                + self.tire_energy(j, v);
        }
        let twist = x[PHI] - (x[Z_U + FL] - x[Z_U + FR]) * self.inv_s;
        e + 0.5 * self.k_bar * twist * twist
    }
}

#[cfg(test)]
mod tests {
    use super::{sin_cos, Car, CarParams, NX, VEL};

    /// The kinematics the equations of motion hand back are those of the
    /// state they were evaluated at, to the bit (the solver reuses them
    /// instead of computing them again), at small and large angles.
    #[test]
    fn rhs_hands_back_the_kinematics_of_its_state() {
        let car = Car::new(&CarParams::default());
        for k in 0..200 {
            let f = k as f64;
            let x: [f64; NX] = std::array::from_fn(|i| {
                let scale = if k % 2 == 0 { 0.05 } else { 1.5 };
                scale * (0.37 * f + 1.3 * i as f64).sin()
            });
            let mut dx = [0.0; NX];
            let got = car.rhs(&x, &[0.01, -0.02, 0.0, 0.03], &[0.0; 4], &mut dx);
            let want = car.kinematics(&x);
            assert_eq!(got, want, "state {x:?}");
            let mut du = [0.0; 4];
            car.deflection_rates(&x, &mut du);
            assert_eq!(got.du, du);
        }
    }

    /// The linear terms are the Jacobian of the equations of motion at
    /// rest, once the cubic spring and the square-root and asymmetric
    /// damper terms are removed: in the velocities exactly (the lever
    /// cosines are 1), in the positions to the h^2 of sin h = h - h^3/6.
    #[test]
    fn linear_terms_are_the_jacobian_of_rhs_at_rest() {
        let p = CarParams {
            k_nl_front: 0.0,
            k_nl_rear: 0.0,
            c_nl_front: 0.0,
            c_nl_rear: 0.0,
            c_asym_front: 0.0,
            c_asym_rear: 0.0,
            k_lin_rear: 31000.0,
            c_lin_front: 650.0,
            m_u_rear: 45.0,
            ..CarParams::default()
        };
        let car = Car::new(&p);
        let lin = car.linear_terms();
        let h = 2f64.powi(-20);
        for i in 0..NX {
            let mut x = [0.0; NX];
            x[i] = h;
            let mut dx = [0.0; NX];
            car.rhs(&x, &[0.0; 4], &[0.0; 4], &mut dx);
            let (matrix, col) = if i < VEL {
                (&lin.stiffness, i)
            } else {
                (&lin.damping, i - VEL)
            };
            for r in 0..7 {
                let want = -matrix[r][col] * lin.inv_mass[r];
                let got = dx[VEL + r] / h;
                let tol = if i < VEL { 1e-11 } else { 1e-14 };
                assert!(
                    (got - want).abs() <= tol * want.abs().max(1.0),
                    "row {r}, state {i}: rhs {got}, linear terms {want}"
                );
            }
        }
        for r in 0..7 {
            for c in 0..7 {
                assert_eq!(lin.stiffness[r][c], lin.stiffness[c][r]);
                assert_eq!(lin.damping[r][c], lin.damping[c][r]);
            }
        }
    }

    /// The fast path agrees with the library to an ulp or two over its range.
    #[test]
    fn sin_cos_is_exact() {
        let mut worst: f64 = 0.0;
        for k in -100_000..=100_000 {
            let x = 0.8 * k as f64 / 100_000.0;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let ulp = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
            worst = worst
                .max((s - s0).abs() / ulp(s0))
                .max((c - c0).abs() / ulp(c0));
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(sin_cos(1.2), 1.2f64.sin_cos());
    }
}
