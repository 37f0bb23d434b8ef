//! Linear modes of the car (docs/MODEL.md §10): the eigenvalues
//! of the equations of motion linearized about the static equilibrium.
//! Nothing here knows about FMI or about the solver.
//!
//! With q = (Z_s, phi, theta, Z_u,fl, Z_u,fr, Z_u,rl, Z_u,rr) and the linear
//! terms M q'' + C q' + K q = 0 of [`Car::linear_terms`], the system matrix
//! of the 14 states (q, q') is
//!
//! ```text
//!     A = [     0         I     ]
//!         [ -M^-1 K   -M^-1 C   ]
//! ```
//!
//! Its eigenvalues come from nalgebra's real Schur form of A balanced by a
//! diagonal similarity ([`Balanced`]). Each complex pair lambda,
//! conj(lambda) is a mode: f = |lambda| / 2 pi, zeta = -Re lambda / |lambda|.
//! nalgebra gives no eigenvectors of a general real matrix: the eigenvector
//! of lambda is found by inverse iteration on the complex matrix
//! B - lambda I at the computed lambda, and checked; its first seven
//! entries, scaled back, are the position part x (the other seven are
//! lambda x). The mode's coordinate is the one with the
//! largest share of its kinetic energy m_k |lambda x_k|^2; the factor
//! |lambda|^2 is common to all seven, so the shares are those of m_k |x_k|^2.
//! A tie within [`TIE`] relative goes to the lower coordinate (the left and
//! right wheels of a symmetric car tie exactly).

use crate::model::{Car, LinearTerms};
use nalgebra::linalg::balancing::balance_parlett_reinsch;
use nalgebra::{Complex, SMatrix, SVector, Schur};

/// Number of mechanical coordinates, and of modes.
pub const N_DOF: usize = 7;

/// The coordinates by their FMU names, numbered 1..=7 in `mode_dof_*`.
pub const DOF_NAMES: [&str; N_DOF] = [
    "z_s", "phi", "theta", "z_u_fl", "z_u_fr", "z_u_rl", "z_u_rr",
];

/// Relative margin within which two energy shares tie (MODEL.md §10).
pub const TIE: f64 = 1e-6;

/// The 14 x 14 system matrix.
pub type SystemMatrix = SMatrix<f64, 14, 14>;
type C64 = Complex<f64>;

/// One mode: an eigenvalue with Im lambda > 0 and what it means.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Mode {
    pub lambda: C64,
    /// natural frequency |lambda| / 2 pi (Hz)
    pub f: f64,
    /// damping ratio -Re lambda / |lambda|
    pub zeta: f64,
    /// the coordinate with the largest kinetic-energy share, 1..=7
    pub dof: u8,
    /// each coordinate's share of the mode's kinetic energy (sum 1)
    pub share: [f64; N_DOF],
}

/// The seven modes of a car, or why there are none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Modes {
    /// ascending in frequency; `None` before a start, or when an
    /// eigenvalue is real (then `why_none` says so)
    modes: Option<[Mode; N_DOF]>,
    why_none: Option<String>,
}

impl Modes {
    /// The linear modes of `car` (MODEL.md §10).
    pub fn of(car: &Car) -> Modes {
        match solve(&car.linear_terms()) {
            Ok(modes) => Modes {
                modes: Some(modes),
                why_none: None,
            },
            Err(why) => Modes {
                modes: None,
                why_none: Some(why),
            },
        }
    }

    /// The modes, ascending in frequency, if all seven are oscillatory.
    pub fn modes(&self) -> Option<&[Mode; N_DOF]> {
        self.modes.as_ref()
    }

    /// Why the mode outputs read 0 after a start, if they do.
    pub fn warning(&self) -> Option<&str> {
        self.why_none.as_deref()
    }

    /// `mode_f_{k+1}` (Hz; 0 without modes).
    pub fn f(&self, k: usize) -> f64 {
        self.modes.map_or(0.0, |m| m[k].f)
    }

    /// `mode_zeta_{k+1}` (0 without modes).
    pub fn zeta(&self, k: usize) -> f64 {
        self.modes.map_or(0.0, |m| m[k].zeta)
    }

    /// `mode_dof_{k+1}`: 1 z_s, 2 phi, 3 theta, 4-7 z_u_fl..rr (0 without modes).
    pub fn dof(&self, k: usize) -> u8 {
        self.modes.map_or(0, |m| m[k].dof)
    }
}

/// A = [0 I; -M^-1 K, -M^-1 C], each row of the lower blocks scaled by
/// 1/m as [`Car::rhs`] scales its forces.
pub fn system_matrix(lin: &LinearTerms) -> SystemMatrix {
    let mut a = SystemMatrix::zeros();
    for r in 0..N_DOF {
        a[(r, N_DOF + r)] = 1.0;
        for c in 0..N_DOF {
            a[(N_DOF + r, c)] = -lin.stiffness[r][c] * lin.inv_mass[r];
            a[(N_DOF + r, N_DOF + c)] = -lin.damping[r][c] * lin.inv_mass[r];
        }
    }
    a
}

/// A balanced by a diagonal similarity B = D^-1 A D (Parlett-Reinsch,
/// powers of 2, so without round-off): the wheel rows of A are thousands
/// of times larger than the body rows, and the eigenvalues of B are those
/// of A, with errors of the size of round-off times the norm of B, not A.
#[derive(Debug, Clone, PartialEq)]
pub struct Balanced {
    pub b: SystemMatrix,
    pub d: SVector<f64, 14>,
}

impl Balanced {
    pub fn of(a: &SystemMatrix) -> Result<Balanced, String> {
        if !a.iter().all(|v| v.is_finite()) {
            return Err("linear modes: the linearization at rest is not finite".into());
        }
        let mut b = *a;
        let d = balance_parlett_reinsch(&mut b);
        Ok(Balanced { b, d })
    }

    /// The eigenvalues, from the real Schur form of B: a real eigenvalue has
    /// an imaginary part of exactly 0, a complex pair is exactly conjugate.
    pub fn eigenvalues(&self) -> Result<[C64; 14], String> {
        let schur = Schur::try_new(self.b, f64::EPSILON, 10_000)
            .ok_or("linear modes: the eigenvalue iteration (real Schur form) did not converge")?;
        let ev = schur.complex_eigenvalues();
        if ev.iter().any(|l| !(l.re.is_finite() && l.im.is_finite())) {
            return Err("linear modes: an eigenvalue of the linearization is not finite".into());
        }
        Ok(std::array::from_fn(|i| ev[i]))
    }

    /// The position part x (unit norm) of the eigenvector v = D w of A for
    /// the eigenvalue `lambda`: w by inverse iteration on B - lambda I (at
    /// the computed lambda, singular only to round-off), checked,
    /// ||B w - lambda w|| <= 1e-10 ||B|| ||w||.
    pub fn eigenvector(&self, lambda: C64) -> Result<SVector<C64, N_DOF>, String> {
        let b = self.b.map(C64::from);
        let shifted = |mu: C64| b - SMatrix::<C64, 14, 14>::identity() * mu;
        let mut lu = shifted(lambda).lu();
        if !lu.is_invertible() {
            // an exactly vanishing pivot: a shift of a few ulps leaves the
            // eigenvector where it is
            let shift = C64::new(1.0, 1.0) * (16.0 * f64::EPSILON * lambda.norm().max(1.0));
            lu = shifted(lambda + shift).lu();
        }
        let mut w = SVector::<C64, 14>::from_element(C64::new(1.0, 0.5));
        for _ in 0..3 {
            let y = lu
                .solve(&w)
                .ok_or("linear modes: the eigenvector system is singular")?;
            w = y.unscale(y.norm());
        }
        let residual = (b * w - w * lambda).norm() / self.b.norm();
        if residual.is_nan() || residual > 1e-10 {
            return Err(format!(
                "linear modes: the eigenvector of {lambda} 1/s does not check: \
                 ||B w - lambda w|| / (||B|| ||w||) = {residual:e}"
            ));
        }
        let x = SVector::<C64, N_DOF>::from_fn(|k, _| w[k] * self.d[k]);
        Ok(x.unscale(x.norm()))
    }
}

/// Each coordinate's share of the kinetic energy m_k |lambda x_k|^2 of a
/// mode with position part `x` (the |lambda|^2 cancels).
pub fn energy_shares(inv_mass: &[f64; N_DOF], x: &SVector<C64, N_DOF>) -> [f64; N_DOF] {
    let e: [f64; N_DOF] = std::array::from_fn(|k| x[k].norm_sqr() / inv_mass[k]);
    let total: f64 = e.iter().sum();
    e.map(|v| v / total)
}

/// The coordinate (1..=7) with the largest share; a share within [`TIE`]
/// relative of the largest counts as a tie, and a tie goes to the lower one.
pub fn dominant(share: &[f64; N_DOF]) -> u8 {
    let max = share.iter().copied().fold(0.0, f64::max);
    let k = share
        .iter()
        .position(|&s| s >= max * (1.0 - TIE))
        .unwrap_or(0);
    k as u8 + 1
}

/// The seven modes ascending in frequency, or why there are not seven.
fn solve(lin: &LinearTerms) -> Result<[Mode; N_DOF], String> {
    let a = Balanced::of(&system_matrix(lin))?;
    let ev = a.eigenvalues()?;
    let real: Vec<C64> = ev.iter().copied().filter(|l| l.im == 0.0).collect();
    if !real.is_empty() {
        let mut list = Vec::with_capacity(real.len());
        for &l in &real {
            let x = a.eigenvector(l)?;
            let dof = dominant(&energy_shares(&lin.inv_mass, &x));
            list.push(format!(
                "{:.6e} 1/s ({})",
                l.re,
                DOF_NAMES[dof as usize - 1]
            ));
        }
        return Err(format!(
            "linear modes: {} of the 14 eigenvalues of the linearization at rest are real \
             (overdamped or non-oscillating motion): {}; mode_f_*, mode_zeta_* and mode_dof_* read 0",
            real.len(),
            list.join(", ")
        ));
    }
    let mut modes = Vec::with_capacity(N_DOF);
    for &lambda in ev.iter().filter(|l| l.im > 0.0) {
        let x = a.eigenvector(lambda)?;
        let share = energy_shares(&lin.inv_mass, &x);
        let r = lambda.norm();
        modes.push(Mode {
            lambda,
            f: r / (2.0 * std::f64::consts::PI),
            zeta: -lambda.re / r,
            dof: dominant(&share),
            share,
        });
    }
    modes.sort_by(|p, q| p.f.total_cmp(&q.f).then(p.zeta.total_cmp(&q.zeta)));
    modes
        .try_into()
        .map_err(|m: Vec<Mode>| format!("linear modes: {} complex pairs, not 7", m.len()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::CarParams;
    use std::f64::consts::PI;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// A left/right and front/rear symmetric car (a = b, equal axles)
    /// without dampers and bar: the heave, pitch and roll motions are each
    /// a quarter car of body mass M = m_s/4, I_theta/(4 a^2), I_phi/s^2 on
    /// the spring k and the wheel m on the tire k_t, with
    /// M m w^4 - (M (k + k_t) + m k) w^2 + k k_t = 0, and the warp motion
    /// (fl, rr up; fr, rl down) moves the wheels alone, w^2 = (k + k_t)/m.
    #[test]
    fn undamped_symmetric_car_is_four_quarter_cars() {
        let (k, kt, m) = (23500.0, 190000.0, 40.0);
        let p = CarParams {
            a: 1.5,
            b: 1.5,
            k_lin_front: k,
            k_lin_rear: k,
            k_tire_front: kt,
            k_tire_rear: kt,
            m_u_front: m,
            m_u_rear: m,
            c_lin_front: 0.0,
            c_lin_rear: 0.0,
            sigma: 0.0,
            ..CarParams::default()
        };
        let modes = Modes::of(&Car::new(&p));
        let got = modes.modes().expect("seven oscillating modes");
        // (f, dof) expected: the body frequency of each quarter car goes
        // with its body coordinate, the wheel frequency with the wheels
        // (four equal shares: the lowest, z_u_fl = 4)
        let mut want = vec![((k + kt) / m, 4u8)];
        for (body, dof) in [
            (p.m_s / 4.0, 1u8),
            (p.i_theta / (4.0 * p.a * p.a), 3),
            (p.i_phi / (p.s * p.s), 2),
        ] {
            let (qa, qb, qc) = (body * m, -(body * (k + kt) + m * k), k * kt);
            let disc = (qb * qb - 4.0 * qa * qc).sqrt();
            // the low root without cancellation, then the high one
            want.push((2.0 * qc / (-qb + disc), dof));
            want.push(((-qb + disc) / (2.0 * qa), 4));
        }
        let mut want: Vec<(f64, u8)> = want
            .iter()
            .map(|&(w2, d)| (w2.sqrt() / (2.0 * PI), d))
            .collect();
        want.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (g, w) in got.iter().zip(&want) {
            assert!(rel(g.f, w.0) < 1e-12, "f {} vs closed form {}", g.f, w.0);
            assert!(g.zeta.abs() < 1e-12, "zeta {} of an undamped car", g.zeta);
            assert_eq!(g.dof, w.1, "mode at {} Hz", g.f);
        }
    }

    /// A body a million million times heavier than the wheels stays put:
    /// each wheel is a damped oscillator m x'' + c x' + (k + k_t) x = 0,
    /// f = sqrt((k + k_t)/m)/2 pi, zeta = c / (2 sqrt((k + k_t) m)).
    #[test]
    fn heavy_body_leaves_damped_wheel_oscillators() {
        let big = 1e12;
        let p = CarParams {
            m_s: 1500.0 * big,
            i_phi: 460.0 * big,
            i_theta: 2160.0 * big,
            m_u_rear: 55.0,
            k_tire_rear: 150000.0,
            c_lin_rear: 900.0,
            sigma: 0.0,
            ..CarParams::default()
        };
        let modes = Modes::of(&Car::new(&p));
        let got = modes.modes().expect("seven oscillating modes");
        // the damped oscillator: |lambda| = sqrt((k + k_t)/m) exactly
        let front = (
            ((p.k_lin_front + p.k_tire_front) / p.m_u_front).sqrt() / (2.0 * PI),
            p.c_lin_front / (2.0 * ((p.k_lin_front + p.k_tire_front) * p.m_u_front).sqrt()),
        );
        let rear = (
            ((p.k_lin_rear + p.k_tire_rear) / p.m_u_rear).sqrt() / (2.0 * PI),
            p.c_lin_rear / (2.0 * ((p.k_lin_rear + p.k_tire_rear) * p.m_u_rear).sqrt()),
        );
        let mut want = [rear, rear, front, front];
        want.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (g, w) in got[3..].iter().zip(&want) {
            assert!(rel(g.f, w.0) < 1e-9, "wheel f {} vs {}", g.f, w.0);
            assert!(rel(g.zeta, w.1) < 1e-9, "wheel zeta {} vs {}", g.zeta, w.1);
            assert!(g.dof >= 4, "a wheel mode in coordinate {}", g.dof);
        }
    }

    /// On the default car, left and right are mirror images: every mode
    /// moves the left and right wheels alike (equal energy shares), so
    /// the tie goes to the left wheel (4 or 6) and never to the right one.
    /// Heave, pitch and roll are the three lowest modes.
    #[test]
    fn symmetric_car_ties_go_to_the_left_wheel() {
        let modes = Modes::of(&Car::new(&CarParams::default()));
        let got = modes.modes().expect("seven oscillating modes");
        for m in got {
            for (l, r) in [(3, 4), (5, 6)] {
                assert!(
                    (m.share[l] - m.share[r]).abs() <= 1e-12 * m.share[l].max(1e-300),
                    "mode at {} Hz: shares {:?}",
                    m.f,
                    m.share
                );
            }
            assert!(m.dof != 5 && m.dof != 7, "mode at {} Hz in {}", m.f, m.dof);
            assert!((m.share.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
        let dofs: Vec<u8> = got.iter().map(|m| m.dof).collect();
        assert_eq!(dofs[..3], [1, 3, 2], "heave, pitch, roll: {dofs:?}");
        assert!(dofs[3..].iter().all(|&d| d == 4 || d == 6), "{dofs:?}");
        assert!(got.windows(2).all(|w| w[0].f <= w[1].f));
    }

    /// The bar stiffens roll alone: heave and pitch stay, the roll
    /// frequency grows with sigma.
    #[test]
    fn bar_raises_the_roll_frequency() {
        let at = |sigma: f64| {
            let m = Modes::of(&Car::new(&CarParams {
                sigma,
                ..CarParams::default()
            }));
            *m.modes().expect("modes")
        };
        let (m0, m1, m2) = (at(0.0), at(1.0), at(2.0));
        for k in 0..2 {
            assert!(rel(m0[k].f, m1[k].f) < 1e-12 && rel(m2[k].f, m1[k].f) < 1e-12);
        }
        let roll = |m: &[Mode; 7]| m.iter().find(|x| x.dof == 2).expect("a roll mode").f;
        assert!(roll(&m0) < roll(&m1) && roll(&m1) < roll(&m2));
    }

    /// Seven uncoupled oscillators: the eigenvector of each is its own
    /// coordinate, whatever the masses, so its share is 1 there.
    #[test]
    fn uncoupled_oscillators_are_their_own_coordinates() {
        let mut lin = LinearTerms {
            inv_mass: [
                1.0 / 1500.0,
                1.0 / 460.0,
                1.0 / 2160.0,
                0.025,
                0.02,
                1.0 / 30.0,
                0.01,
            ],
            damping: [[0.0; 7]; 7],
            stiffness: [[0.0; 7]; 7],
        };
        for k in 0..7 {
            // distinct frequencies, not in coordinate order
            let w = 2.0 * PI * [3.0, 1.0, 7.0, 2.0, 5.0, 4.0, 6.0][k];
            lin.stiffness[k][k] = w * w / lin.inv_mass[k];
            lin.damping[k][k] = 0.2 * w / lin.inv_mass[k];
        }
        let a = system_matrix(&lin);
        let balanced = Balanced::of(&a).expect("finite");
        let modes = solve(&lin).expect("modes");
        for m in &modes {
            let k = (m.dof - 1) as usize;
            let w = m.f * 2.0 * PI;
            assert!(rel(w * w, lin.stiffness[k][k] * lin.inv_mass[k]) < 1e-12);
            assert!(rel(m.zeta, 0.1) < 1e-12, "zeta {}", m.zeta);
            assert!(rel(m.share[k], 1.0) < 1e-12, "shares {:?}", m.share);
            // the eigenvector itself, checked here against A
            let x = balanced.eigenvector(m.lambda).expect("eigenvector");
            let v =
                SVector::<C64, 14>::from_fn(|i, _| if i < 7 { x[i] } else { m.lambda * x[i - 7] });
            let r = a.map(C64::from) * v - v * m.lambda;
            assert!(
                r.norm() < 1e-12 * a.norm() * v.norm(),
                "residual {}",
                r.norm()
            );
            assert!(rel(x[k].norm(), 1.0) < 1e-12, "x = {x:?}");
        }
        let f: Vec<f64> = modes.iter().map(|m| (m.f + 0.5).floor()).collect();
        assert_eq!(f, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    }

    /// Shares within 1e-6 relative tie, and the tie goes to the lower
    /// coordinate; a lead of more than that wins.
    #[test]
    fn energy_ties_go_to_the_lower_coordinate() {
        let s = |v: [f64; 7]| dominant(&v);
        assert_eq!(s([0.1, 0.0, 0.0, 0.45, 0.45, 0.0, 0.0]), 4);
        assert_eq!(s([0.1, 0.0, 0.0, 0.45 * (1.0 - 0.5e-6), 0.45, 0.0, 0.0]), 4);
        assert_eq!(s([0.1, 0.0, 0.0, 0.45 * (1.0 - 2e-6), 0.45, 0.0, 0.0]), 5);
        assert_eq!(s([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), 7);
        assert_eq!(s([0.3, 0.3, 0.4, 0.0, 0.0, 0.0, 0.0]), 3);
        // the share weighs by the mass: equal motion, the heavier wins
        let x = SVector::<C64, 7>::from_element(C64::new(0.3, -0.4));
        let share = energy_shares(&[1.0, 0.5, 0.25, 1.0, 1.0, 1.0, 1.0], &x);
        assert!(rel(share[2], 4.0 / 11.0) < 1e-15 && rel(share[0], 1.0 / 11.0) < 1e-15);
        assert_eq!(dominant(&share), 3);
    }

    /// Dampers far stiffer than critical make real eigenvalues: no modes,
    /// every output 0, and a warning that names them.
    #[test]
    fn overdamped_car_has_no_modes_and_says_why() {
        let p = CarParams {
            c_lin_front: 2.0e5,
            c_lin_rear: 2.0e5,
            ..CarParams::default()
        };
        p.validate().expect("valid parameters");
        let modes = Modes::of(&Car::new(&p));
        assert!(modes.modes().is_none());
        for k in 0..N_DOF {
            assert_eq!((modes.f(k), modes.zeta(k), modes.dof(k)), (0.0, 0.0, 0));
        }
        let why = modes.warning().expect("a warning");
        assert!(why.contains("real") && why.contains("read 0"), "{why}");
        assert!(Modes::of(&Car::new(&CarParams::default()))
            .warning()
            .is_none());
    }
}
