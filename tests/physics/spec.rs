//! An independent reference of the model (docs/MODEL.md §1-6), written from its specification
//! alone (it does not call `fullcar::model`; it only reads the parameter
//! values out of `CarParams`). The physics tests compare the crate against it.
//!
//! State layout (MODEL.md §1 table order): Z_s, phi, theta, Z_u fl, fr, rl, rr,
//! then the seven velocities in the same order.

#![allow(dead_code)]

use fullcar::model::CarParams;
use nalgebra::{SMatrix, SVector};

pub const ZS: usize = 0;
pub const PH: usize = 1;
pub const TH: usize = 2;
pub const ZU: usize = 3;
pub const V: usize = 7;

pub type Mat7 = SMatrix<f64, 7, 7>;
pub type Mat14 = SMatrix<f64, 14, 14>;
pub type Vec14 = SVector<f64, 14>;

/// One corner's constants (MODEL.md §1, 1.2: front values at fl/fr, rear at rl/rr).
#[derive(Debug, Clone, Copy)]
pub struct Corner {
    pub k_lin: f64,
    pub k_nl: f64,
    pub c_lin: f64,
    pub c_nl: f64,
    pub c_asym: f64,
    pub k_tire: f64,
    pub m_u: f64,
    /// pitch lever lambda_j: -a front, +b rear
    pub lambda: f64,
    /// roll sign rho_j: +1 left, -1 right
    pub rho: f64,
}

pub fn corners(p: &CarParams) -> [Corner; 4] {
    let front = Corner {
        k_lin: p.k_lin_front,
        k_nl: p.k_nl_front,
        c_lin: p.c_lin_front,
        c_nl: p.c_nl_front,
        c_asym: p.c_asym_front,
        k_tire: p.k_tire_front,
        m_u: p.m_u_front,
        lambda: -p.a,
        rho: 1.0,
    };
    let rear = Corner {
        k_lin: p.k_lin_rear,
        k_nl: p.k_nl_rear,
        c_lin: p.c_lin_rear,
        c_nl: p.c_nl_rear,
        c_asym: p.c_asym_rear,
        k_tire: p.k_tire_rear,
        m_u: p.m_u_rear,
        lambda: p.b,
        rho: 1.0,
    };
    [
        front,
        Corner { rho: -1.0, ..front },
        rear,
        Corner { rho: -1.0, ..rear },
    ]
}

/// sgn with sgn(0) = 0.
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Damper law of MODEL.md §2.
pub fn damper(c: &Corner, du: f64) -> f64 {
    c.c_lin * du - c.c_asym * du.abs() + c.c_nl * du.abs().sqrt() * sgn(du)
}

/// Kinematics and forces of MODEL.md §1 / 1.2.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpecForces {
    pub z: [f64; 4],
    pub dz: [f64; 4],
    pub u: [f64; 4],
    pub du: [f64; 4],
    pub fs: [f64; 4],
    pub fc: [f64; 4],
    pub ft: [f64; 4],
    pub p: [f64; 4],
    pub m: f64,
}

pub fn k_bar(p: &CarParams) -> f64 {
    p.sigma * p.k_bar_ref
}

pub fn forces(p: &CarParams, x: &[f64], road: &[f64; 4], f_act: &[f64; 4]) -> SpecForces {
    let cs = corners(p);
    let mut f = SpecForces::default();
    for (j, c) in cs.iter().enumerate() {
        f.z[j] = x[ZS] + c.lambda * x[TH].sin() + c.rho * (p.s / 2.0) * x[PH].sin();
        f.dz[j] = x[ZS + V]
            + c.lambda * x[TH].cos() * x[TH + V]
            + c.rho * (p.s / 2.0) * x[PH].cos() * x[PH + V];
        f.u[j] = f.z[j] - x[ZU + j];
        f.du[j] = f.dz[j] - x[ZU + j + V];
        f.fs[j] = c.k_lin * f.u[j] + c.k_nl * f.u[j].powi(3);
        f.fc[j] = damper(c, f.du[j]);
        f.ft[j] = c.k_tire * (x[ZU + j] - road[j]);
        f.p[j] = f.fs[j] + f.fc[j] - f_act[j];
    }
    f.m = -k_bar(p) * (x[PH] - (x[ZU] - x[ZU + 1]) / p.s);
    f
}

/// Equations of motion of MODEL.md §3.
pub fn rhs(p: &CarParams, x: &[f64], road: &[f64; 4], f_act: &[f64; 4]) -> [f64; 14] {
    let cs = corners(p);
    let f = forces(p, x, road, f_act);
    let mut dx = [0.0; 14];
    dx[..7].copy_from_slice(&x[7..14]);
    let sum_p: f64 = f.p.iter().sum();
    let sum_rho: f64 = (0..4).map(|j| cs[j].rho * f.p[j]).sum();
    let sum_lambda: f64 = (0..4).map(|j| cs[j].lambda * f.p[j]).sum();
    dx[ZS + V] = -sum_p / p.m_s;
    dx[PH + V] = (-(p.s / 2.0) * x[PH].cos() * sum_rho + f.m) / p.i_phi;
    dx[TH + V] = -x[TH].cos() * sum_lambda / p.i_theta;
    let b = [-f.m / p.s, f.m / p.s, 0.0, 0.0];
    for j in 0..4 {
        dx[ZU + j + V] = (f.p[j] - f.ft[j] + b[j]) / cs[j].m_u;
    }
    dx
}

/// Mechanical energy: kinetic + spring + tire + bar potential. Its rate along
/// the equations of MODEL.md §3 (zero road, no actuator) is minus `dissipation`.
pub fn energy(p: &CarParams, x: &[f64], road: &[f64; 4]) -> f64 {
    let cs = corners(p);
    let f = forces(p, x, road, &[0.0; 4]);
    let mut e = 0.5 * p.m_s * x[ZS + V].powi(2)
        + 0.5 * p.i_phi * x[PH + V].powi(2)
        + 0.5 * p.i_theta * x[TH + V].powi(2);
    for (j, c) in cs.iter().enumerate() {
        let v = x[ZU + j] - road[j];
        e += 0.5 * c.m_u * x[ZU + j + V].powi(2)
            + 0.5 * c.k_lin * f.u[j].powi(2)
            + 0.25 * c.k_nl * f.u[j].powi(4)
            + 0.5 * c.k_tire * v * v;
    }
    let twist = x[PH] - (x[ZU] - x[ZU + 1]) / p.s;
    e + 0.5 * k_bar(p) * twist * twist
}

/// Damper power sum_j F_c,j u-dot_j (>= 0 while c_lin > |c_asym|).
pub fn dissipation(p: &CarParams, x: &[f64]) -> f64 {
    let f = forces(p, x, &[0.0; 4], &[0.0; 4]);
    (0..4).map(|j| f.fc[j] * f.du[j]).sum()
}

/// Linearisation of MODEL.md §3 about rest with k_nl = c_nl = c_asym = 0:
/// diag(mass) q'' = -K q - C q' + R road.
pub struct Linear {
    pub mass: [f64; 7],
    pub k: Mat7,
    pub c: Mat7,
    pub r: SMatrix<f64, 7, 4>,
}

/// Built row by row from the equations of MODEL.md §3 with
/// u_j = Z_s + lambda_j theta + rho_j (s/2) phi - Z_u,j (sin x = x, cos x = 1).
pub fn linearise(p: &CarParams) -> Linear {
    let cs = corners(p);
    let kb = k_bar(p);
    // u_j = g_j . q
    let g: Vec<SVector<f64, 7>> = (0..4)
        .map(|j| {
            let mut v = SVector::<f64, 7>::zeros();
            v[ZS] = 1.0;
            v[PH] = cs[j].rho * p.s / 2.0;
            v[TH] = cs[j].lambda;
            v[ZU + j] = -1.0;
            v
        })
        .collect();
    // bar twist phi - (Z_u,fl - Z_u,fr)/s = h . q; M = -k_bar h.q
    let mut h = SVector::<f64, 7>::zeros();
    h[PH] = 1.0;
    h[ZU] = -1.0 / p.s;
    h[ZU + 1] = 1.0 / p.s;

    let mut k = Mat7::zeros();
    let mut c = Mat7::zeros();
    let mut r = SMatrix::<f64, 7, 4>::zeros();
    for j in 0..4 {
        let (kj, cj) = (cs[j].k_lin, cs[j].c_lin);
        // m_s Z_s'' = -sum P_j
        add_row(&mut k, ZS, kj, &g[j]);
        add_row(&mut c, ZS, cj, &g[j]);
        // I_phi phi'' = -(s/2) sum rho_j P_j + M
        let lr = cs[j].rho * p.s / 2.0;
        add_row(&mut k, PH, lr * kj, &g[j]);
        add_row(&mut c, PH, lr * cj, &g[j]);
        // I_theta theta'' = -sum lambda_j P_j
        add_row(&mut k, TH, cs[j].lambda * kj, &g[j]);
        add_row(&mut c, TH, cs[j].lambda * cj, &g[j]);
        // m_u Z_u'' = P_j - k_t (Z_u - road) + B_j
        add_row(&mut k, ZU + j, -kj, &g[j]);
        add_row(&mut c, ZU + j, -cj, &g[j]);
        k[(ZU + j, ZU + j)] += cs[j].k_tire;
        r[(ZU + j, j)] = cs[j].k_tire;
    }
    // -M = k_bar h.q in the roll row
    add_row(&mut k, PH, kb, &h);
    // B_fl = -M/s = (k_bar/s) h.q, B_fr = +M/s = -(k_bar/s) h.q
    add_row(&mut k, ZU, -kb / p.s, &h);
    add_row(&mut k, ZU + 1, kb / p.s, &h);
    let mass = [
        p.m_s,
        p.i_phi,
        p.i_theta,
        p.m_u_front,
        p.m_u_front,
        p.m_u_rear,
        p.m_u_rear,
    ];
    Linear { mass, k, c, r }
}

/// m[row, :] += scale * v^T
fn add_row(m: &mut Mat7, row: usize, scale: f64, v: &SVector<f64, 7>) {
    for col in 0..7 {
        m[(row, col)] += scale * v[col];
    }
}

impl Linear {
    /// First-order system matrix A of x' = A x + B road.
    pub fn a(&self) -> Mat14 {
        let mut a = Mat14::zeros();
        for i in 0..7 {
            a[(i, i + 7)] = 1.0;
            for j in 0..7 {
                a[(i + 7, j)] = -self.k[(i, j)] / self.mass[i];
                a[(i + 7, j + 7)] = -self.c[(i, j)] / self.mass[i];
            }
        }
        a
    }

    /// Static equilibrium for a constant road: K q = R road, q' = 0.
    pub fn equilibrium(&self, road: &[f64; 4]) -> Vec14 {
        let rhs = self.r * SVector::<f64, 4>::from_column_slice(road);
        let q = self.k.lu().solve(&rhs).expect("K is regular");
        let mut x = Vec14::zeros();
        x.fixed_rows_mut::<7>(0).copy_from(&q);
        x
    }

    /// Undamped modes: (omega_k, mode shape q_k), from the symmetric problem
    /// M^-1/2 K M^-1/2 w = omega^2 w, q = M^-1/2 w.
    pub fn undamped_modes(&self) -> Vec<(f64, SVector<f64, 7>)> {
        let mut ks = Mat7::zeros();
        for i in 0..7 {
            for j in 0..7 {
                ks[(i, j)] = self.k[(i, j)] / (self.mass[i] * self.mass[j]).sqrt();
            }
        }
        let ks = 0.5 * (ks + ks.transpose());
        let eig = ks.symmetric_eigen();
        let mut modes: Vec<(f64, SVector<f64, 7>)> = (0..7)
            .map(|k| {
                let w = eig.eigenvectors.column(k);
                let q = SVector::<f64, 7>::from_fn(|i, _| w[i] / self.mass[i].sqrt());
                (eig.eigenvalues[k].sqrt(), q)
            })
            .collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        modes
    }
}

/// exp(A) by scaling and squaring of a 30-term Taylor series (own code, to
/// be independent of nalgebra's Pade `exp`, which a test compares it with).
pub fn expm(a: &Mat14) -> Mat14 {
    let norm = a.abs().row_sum().max();
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.25 {
        scale *= 0.5;
        squarings += 1;
    }
    let b = a * scale;
    let mut term = Mat14::identity();
    let mut sum = Mat14::identity();
    for n in 1..=30 {
        term = term * b / n as f64;
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// Deterministic pseudo-random numbers (Knuth's MMIX LCG).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-a, a).
    pub fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.unit() - 1.0)
    }
}
