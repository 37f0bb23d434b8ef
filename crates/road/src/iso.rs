//! ISO 8608 random road by a deterministic sum of cosines.
//!
//! Displacement PSD (ISO 8608, waviness w = 2):
//!     Gd(n) = Gd(n0) (n / n0)^-2,  n0 = 0.1 cycles/m,
//!     Gd(n0) = 16e-6 * 4^k m^3 for class k = 0 (A) .. 7 (H).
//! The band \[n_min, n_max\] is cut into N bins of equal ratio; bin i carries
//! one cosine at its geometric centre n_i with the variance of the PSD over
//! the bin, A_i^2 / 2 = int Gd dn = Gd(n0) n0^2 (1/lo_i - 1/hi_i), so the
//! variances add up exactly to the integral of the PSD over the band. The
//! phases are uniform on \[0, 2 pi), drawn from SplitMix64(seed); the left
//! track takes the first N, the right track the next N.

use crate::rng::SplitMix64;
use std::f64::consts::PI;

/// Reference spatial frequency n0 \[cycles/m\].
pub const N0: f64 = 0.1;

/// Gd(n0) \[m^3\] of ISO 8608 class k (0 = A .. 7 = H): 16, 64, 256, 1024,
/// 4096, 16384, 65536, 262144 x 1e-6 m^3 (geometric means of the classes).
pub fn gd_n0(class: u32) -> f64 {
    16e-6 * 4f64.powi(class as i32)
}

/// Gd(n) \[m^3\] of class k at spatial frequency n \[cycles/m\].
pub fn psd(class: u32, n: f64) -> f64 {
    gd_n0(class) * (N0 / n).powi(2)
}

/// int_{n_min}^{n_max} Gd(n) dn \[m^2\]: the variance of a profile with that band.
pub fn band_variance(class: u32, n_min: f64, n_max: f64) -> f64 {
    gd_n0(class) * N0 * N0 * (1.0 / n_min - 1.0 / n_max)
}

/// One track: amplitudes \[m\], wavenumbers 2 pi n_i \[rad/m\], phases \[rad\].
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub amp: Vec<f64>,
    pub k: Vec<f64>,
    pub phase: Vec<f64>,
}

impl Track {
    pub fn height_at(&self, x: f64) -> f64 {
        self.amp
            .iter()
            .zip(&self.k)
            .zip(&self.phase)
            .map(|((a, k), p)| a * (k * x + p).cos())
            .sum()
    }

    /// dz/dx \[m/m\]: - sum A_i k_i sin(k_i x + phi_i).
    pub fn slope_at(&self, x: f64) -> f64 {
        -self
            .amp
            .iter()
            .zip(&self.k)
            .zip(&self.phase)
            .map(|((a, k), p)| a * k * (k * x + p).sin())
            .sum::<f64>()
    }

    /// Variance of the track, sum of A_i^2 / 2 \[m^2\].
    pub fn variance(&self) -> f64 {
        self.amp.iter().map(|a| 0.5 * a * a).sum()
    }
}

/// Left and right tracks for the given class, band, number of cosines and seed.
pub fn tracks(class: u32, n_min: f64, n_max: f64, harmonics: u32, seed: u64) -> [Track; 2] {
    let nh = harmonics as usize;
    let ratio = (n_max / n_min).powf(1.0 / nh as f64);
    let mut amp = Vec::with_capacity(nh);
    let mut k = Vec::with_capacity(nh);
    for i in 0..nh {
        let lo = n_min * ratio.powi(i as i32);
        let hi = if i + 1 == nh { n_max } else { lo * ratio };
        amp.push((2.0 * band_variance(class, lo, hi)).sqrt());
        k.push(2.0 * PI * (lo * hi).sqrt());
    }
    let mut rng = SplitMix64::new(seed);
    let mut track = || Track {
        amp: amp.clone(),
        k: k.clone(),
        phase: (0..nh).map(|_| 2.0 * PI * rng.next_f64()).collect(),
    };
    let left = track();
    let right = track();
    [left, right]
}
