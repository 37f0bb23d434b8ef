//! Road excitation (SPEC 1.4, paper Eq. 10).
//!
//! The square wave is tracked by counting half periods per corner instead of
//! evaluating sgn(sin) at a floating-point time: at an edge the solver stops,
//! and the road takes the value of the following interval exactly, with no
//! round-off deciding on which side of the edge a time lies.

use crate::blob::{BlobError, Reader, Writer};
use crate::model::ParamError;

/// Square-wave road parameters: z_road,j(t) = h sq(2 pi f t + psi_j).
#[derive(Debug, Clone, PartialEq)]
pub struct SquareWave {
    /// amplitude h \[m\]
    pub h: f64,
    /// frequency f \[Hz\]
    pub f: f64,
    /// phase of the right wheels alpha \[deg\]
    pub alpha_deg: f64,
    /// phase of the rear wheels beta \[deg\]
    pub beta_deg: f64,
}

impl Default for SquareWave {
    fn default() -> Self {
        SquareWave {
            h: 0.08,
            f: 9.67,
            alpha_deg: 0.0,
            beta_deg: 180.0,
        }
    }
}

/// Relative width within which edges of different corners count as one.
const EDGE_MERGE: f64 = 1e-12;

impl SquareWave {
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::model::check("road_h", self.h, true, "must be finite")?;
        crate::model::check("road_f", self.f, self.f > 0.0, "must be finite and > 0")?;
        crate::model::check("road_alpha", self.alpha_deg, true, "must be finite")?;
        crate::model::check("road_beta", self.beta_deg, true, "must be finite")?;
        Ok(())
    }

    /// Phase offsets psi_j / pi: 0, alpha, beta, alpha + beta (in half turns).
    fn offsets(&self) -> [f64; 4] {
        let (a, b) = (self.alpha_deg / 180.0, self.beta_deg / 180.0);
        [0.0, a, b, a + b]
    }

    /// Index of the half period in which `t` lies for each corner:
    /// n_j = floor(2 f t + psi_j / pi); the road is +h for even n, -h for odd.
    pub fn half_periods_at(&self, t: f64) -> [i64; 4] {
        self.offsets()
            .map(|d| (2.0 * self.f * t + d).floor() as i64)
    }

    /// Time of the edge that starts half period `n` of a corner.
    pub fn edge_time(&self, corner: usize, n: i64) -> f64 {
        (n as f64 - self.offsets()[corner]) / (2.0 * self.f)
    }

    /// Road heights for the given half-period indices.
    pub fn heights(&self, n: &[i64; 4]) -> [f64; 4] {
        n.map(|k| {
            if k.rem_euclid(2) == 0 {
                self.h
            } else {
                -self.h
            }
        })
    }
}

/// Where the solver stands on the square wave: the current half period of
/// each corner and the time of the next edge.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeTracker {
    n: [i64; 4],
    next: [f64; 4],
}

impl EdgeTracker {
    /// Tracker for a start at `t0`; the value at t0 is that of the interval that follows.
    pub fn new(w: &SquareWave, t0: f64) -> EdgeTracker {
        let mut n = w.half_periods_at(t0);
        // guard the floor against round-off right at an edge
        for (j, k) in n.iter_mut().enumerate() {
            if w.edge_time(j, *k + 1) <= t0 {
                *k += 1;
            }
            if w.edge_time(j, *k) > t0 {
                *k -= 1;
            }
        }
        let next = std::array::from_fn(|j| w.edge_time(j, n[j] + 1));
        EdgeTracker { n, next }
    }

    pub fn heights(&self, w: &SquareWave) -> [f64; 4] {
        w.heights(&self.n)
    }

    pub fn save(&self, w: &mut Writer) {
        for (&n, &t) in self.n.iter().zip(&self.next) {
            w.i64(n);
            w.f64(t);
        }
    }

    pub fn load(r: &mut Reader) -> Result<EdgeTracker, BlobError> {
        let mut e = EdgeTracker {
            n: [0; 4],
            next: [0.0; 4],
        };
        for j in 0..4 {
            e.n[j] = r.i64()?;
            e.next[j] = r.f64()?;
            if !e.next[j].is_finite() {
                return Err(BlobError::Invalid("road edge time"));
            }
        }
        Ok(e)
    }

    /// Time of the next edge of any corner.
    pub fn next_edge(&self) -> f64 {
        self.next.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Crosses the next edge: every corner whose edge lies within round-off of
    /// it moves to its following half period. Returns the edge time.
    pub fn cross(&mut self, w: &SquareWave) -> f64 {
        let t = self.next_edge();
        let width = EDGE_MERGE * (1.0 + t.abs());
        for j in 0..4 {
            if self.next[j] <= t + width {
                self.n[j] += 1;
                self.next[j] = w.edge_time(j, self.n[j] + 1);
            }
        }
        t
    }
}

/// Input interpolation lives with the FMI glue; re-exported for the run.
pub use fmi2_export::Ramp;
