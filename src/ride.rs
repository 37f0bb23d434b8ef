//! The ISO 2631-1 W_k frequency weighting of the body acceleration (the
//! comfort metric of the ride statistics), as a linear system that the
//! solver can integrate with the car's states.
//!
//! W_k is the product of four analogue sections, with w_i = 2 pi f_i:
//!
//! ```text
//! high pass    s^2 / (s^2 + w1 s/Q1 + w1^2)                  f1 = 0.4 Hz, Q1 = 1/sqrt 2
//! low pass     w2^2 / (s^2 + w2 s/Q1 + w2^2)                 f2 = 100 Hz
//! transition   (s + w3) w4^2 / (w3 (s^2 + w4 s/Q4 + w4^2))   f3 = f4 = 12.5 Hz, Q4 = 0.63
//! upward step  (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)  f5 = 2.37, f6 = 3.35 Hz, Q5 = Q6 = 0.91
//! ```
//!
//! Each section is a second-order system with states scaled to the unit of
//! its input (so that one absolute tolerance suits all eight states when
//! the solver integrates them with the car's), driven by the output of the
//! one before; the cascade has eight states and no direct feedthrough (the
//! low pass has none). Its input is the body acceleration, its output the
//! weighted acceleration.

use std::f64::consts::{PI, SQRT_2};

/// States of the W_k cascade.
pub const N_WK: usize = 8;

/// The W_k filter of ISO 2631-1 (the one the run integrates).
pub const WK_FILTER: Wk = Wk::new();

/// How far an error of each state reaches into the output a_w, which is
/// all that `a_z_s_wrms` reads of the filter: the peak |a_w| after a unit
/// change of that state alone, with zero input (the 8 free responses of
/// the cascade; test `the_states_reach_the_output_as_tabled`). The last
/// section's first state is a_w itself (1); its second, a_w'/w2, reaches
/// it through the 100 Hz low pass at 0.456. The solver weighs each state's
/// error by this (docs/MODEL.md §12), so that an error that a_w does not
/// see does not shorten the steps.
pub const WK_REACH: [f64; N_WK] = [0.8246, 1.2051, 0.7746, 0.8481, 0.4910, 0.3480, 1.0, 0.4559];

/// One section d + (c1 w^2 + c2 w s) / (s^2 + (w/q) s + w^2): with
/// z1 = w^2 x1, z2 = w x2 of the controllable canonical form, the states
/// z1' = w z2, z2' = w (u - z1 - z2/q) and the output
/// y = c1 z1 + c2 z2 + d u.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    w: f64,
    inv_q: f64,
    c1: f64,
    c2: f64,
    d: f64,
}

impl Section {
    /// (b2 s^2 + b1 s + b0) / (s^2 + (w/q) s + w^2) in the scaled form.
    const fn new(w: f64, q: f64, b0: f64, b1: f64, b2: f64) -> Section {
        let inv_q = 1.0 / q;
        Section {
            w,
            inv_q,
            c1: b0 / (w * w) - b2,
            c2: b1 / w - b2 * inv_q,
            d: b2,
        }
    }

    /// The output and the two state derivatives for input `u`.
    #[inline(always)]
    fn eval(&self, z: &[f64], u: f64, dz: &mut [f64]) -> f64 {
        dz[0] = self.w * z[1];
        dz[1] = self.w * (u - z[0] - z[1] * self.inv_q);
        // the terms of a zero coefficient left out (they are known when the
        // filter is a constant): the output of a section without direct
        // feedthrough then waits for its states only, not for its input,
        // which shortens the chain from u through the cascade (the sum is
        // the same to the bit: x + 0 u = x for finite u)
        let mut y = if self.c1 == 1.0 { z[0] } else { self.c1 * z[0] };
        if self.c2 != 0.0 {
            y += self.c2 * z[1];
        }
        if self.d != 0.0 {
            y += self.d * u;
        }
        y
    }
}

/// The W_k weighting filter of ISO 2631-1 as an eight-state system.
#[derive(Debug, Clone, PartialEq)]
pub struct Wk {
    sections: [Section; 4],
}

impl Default for Wk {
    fn default() -> Self {
        Wk::new()
    }
}

/// 2 pi f
const fn omega(f: f64) -> f64 {
    2.0 * PI * f
}

impl Wk {
    /// The filter with the standard's frequencies and quality factors.
    pub const fn new() -> Wk {
        let (w1, w2, w3, w4, w5, w6) = (
            omega(0.4),
            omega(100.0),
            omega(12.5),
            omega(12.5),
            omega(2.37),
            omega(3.35),
        );
        let (q1, q4, q5, q6) = (1.0 / SQRT_2, 0.63, 0.91, 0.91);
        Wk {
            sections: [
                Section::new(w1, q1, 0.0, 0.0, 1.0),
                Section::new(w4, q4, w4 * w4, w4 * w4 / w3, 0.0),
                Section::new(w6, q6, w5 * w5, w5 / q5, 1.0),
                Section::new(w2, q1, w2 * w2, 0.0, 0.0),
            ],
        }
    }

    /// The state derivative for the input `u` (the body acceleration), and
    /// the weighted output.
    #[inline(always)]
    pub fn eval(&self, x: &[f64; N_WK], u: f64, dx: &mut [f64; N_WK]) -> f64 {
        let mut y = u;
        for (k, s) in self.sections.iter().enumerate() {
            y = s.eval(&x[2 * k..2 * k + 2], y, &mut dx[2 * k..2 * k + 2]);
        }
        y
    }

    /// The weighted output for the state `x` and the input `u`.
    pub fn output(&self, x: &[f64; N_WK], u: f64) -> f64 {
        let mut dx = [0.0; N_WK];
        self.eval(x, u, &mut dx)
    }

    /// |W_k(i 2 pi f)|, from the sections' transfer functions.
    pub fn gain(&self, f: f64) -> f64 {
        let s = 2.0 * PI * f;
        let mut g = 1.0;
        for sec in &self.sections {
            // d + (c1 w^2 + i c2 w s) / (w^2 - s^2 + i (w/q) s)
            let w = sec.w;
            let (nr, ni) = (sec.c1 * w * w, sec.c2 * w * s);
            let (dr, di) = (w * w - s * s, w * sec.inv_q * s);
            let n = (nr + sec.d * dr, ni + sec.d * di);
            g *= n.0.hypot(n.1) / dr.hypot(di);
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::{Wk, N_WK};

    /// The gain of the filter matches the W_k table of ISO 2631-1 (Table 3,
    /// weighting factors x 1000 rounded to three digits) at every one-third
    /// octave from 0.5 to 80 Hz.
    #[test]
    fn wk_gain_matches_the_iso_table() {
        let table = [
            (0.5, 0.418),
            (0.63, 0.459),
            (0.8, 0.477),
            (1.0, 0.482),
            (1.25, 0.484),
            (1.6, 0.494),
            (2.0, 0.531),
            (2.5, 0.631),
            (3.15, 0.804),
            (4.0, 0.967),
            (5.0, 1.039),
            (6.3, 1.054),
            (8.0, 1.036),
            (10.0, 0.988),
            (12.5, 0.902),
            (16.0, 0.768),
            (20.0, 0.636),
            (25.0, 0.513),
            (31.5, 0.405),
            (40.0, 0.314),
            (50.0, 0.246),
            (63.0, 0.186),
            (80.0, 0.132),
        ];
        let wk = Wk::new();
        for (f, want) in table {
            let g = wk.gain(f);
            assert!(
                (g - want).abs() <= 0.0015,
                "{f} Hz: gain {g:.4}, table {want}"
            );
        }
    }

    /// The state-space system has the gain of the transfer functions: a
    /// sine input, integrated long enough for the transient to die, comes
    /// out scaled by the gain (here at 1, 6.3 and 12.5 Hz, to 1e-4).
    #[test]
    fn the_state_space_system_has_the_filter_gain() {
        let wk = Wk::new();
        for f in [1.0, 6.3, 12.5] {
            let w = 2.0 * std::f64::consts::PI * f;
            let (mut x, mut t) = ([0.0; N_WK], 0.0);
            let h = 2e-5;
            let rhs = |t: f64, x: &[f64; N_WK]| {
                let mut dx = [0.0; N_WK];
                wk.eval(x, (w * t).sin(), &mut dx);
                dx
            };
            let mut peak: f64 = 0.0;
            // RK4 over 20 s (the 0.4 Hz high pass settles in a few seconds),
            // the peak output over the last 2 s
            while t < 20.0 {
                let k1 = rhs(t, &x);
                let add = |a: &[f64; N_WK], k: &[f64; N_WK], c: f64| -> [f64; N_WK] {
                    std::array::from_fn(|i| a[i] + c * k[i])
                };
                let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
                let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
                let k4 = rhs(t + h, &add(&x, &k3, h));
                x = std::array::from_fn(|i| {
                    x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
                t += h;
                if t > 18.0 {
                    peak = peak.max(wk.output(&x, (w * t).sin()).abs());
                }
            }
            let g = wk.gain(f);
            assert!(
                (peak / g - 1.0).abs() < 1e-4,
                "{f} Hz: peak {peak:.6}, gain {g:.6}"
            );
        }
    }

    /// The free responses of the cascade peak in a_w as `WK_REACH` says
    /// (RK4 at 1e-5 s over the 3 s in which they peak, to 1e-3).
    #[test]
    fn the_states_reach_the_output_as_tabled() {
        let wk = Wk::new();
        let h = 1e-5;
        let rhs = |x: &[f64; N_WK]| {
            let mut dx = [0.0; N_WK];
            wk.eval(x, 0.0, &mut dx);
            dx
        };
        let add = |a: &[f64; N_WK], k: &[f64; N_WK], c: f64| -> [f64; N_WK] {
            std::array::from_fn(|i| a[i] + c * k[i])
        };
        for (j, &want) in super::WK_REACH.iter().enumerate() {
            let mut x = [0.0; N_WK];
            x[j] = 1.0;
            let mut peak: f64 = wk.output(&x, 0.0).abs();
            for _ in 0..300_000 {
                let k1 = rhs(&x);
                let k2 = rhs(&add(&x, &k1, h / 2.0));
                let k3 = rhs(&add(&x, &k2, h / 2.0));
                let k4 = rhs(&add(&x, &k3, h));
                x = std::array::from_fn(|i| {
                    x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
                peak = peak.max(wk.output(&x, 0.0).abs());
            }
            assert!(
                (peak - want).abs() < 1e-3,
                "state {j}: peak {peak:.5}, tabled {want}"
            );
        }
    }

    /// A constant input is blocked (the high pass): the output decays to 0.
    #[test]
    fn a_constant_acceleration_is_not_felt() {
        let wk = Wk::new();
        assert!(wk.gain(1e-6) < 1e-10, "{}", wk.gain(1e-6));
    }
}
