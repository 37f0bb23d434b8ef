//! Road excitation (docs/MODEL.md section 4, paper Eq. 10): the parameters
//! of the square wave, and where the solver stands on it.
//!
//! The wave itself (edge times, heights) is `sim_base::square`, the one that
//! Road.fmu uses too. It is tracked by counting half periods per corner
//! instead of evaluating sgn(sin) at a floating-point time: at an edge the
//! solver stops, and the road takes the value of the following interval
//! exactly, with no round-off deciding on which side of the edge a time lies.

use sim_base::blob::{BlobError, Reader, Writer};
use sim_base::square::Square;
use sim_base::{check, ParamError};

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
        check("road_h", self.h, true, "must be finite")?;
        check("road_f", self.f, self.f > 0.0, "must be finite and > 0")?;
        check("road_alpha", self.alpha_deg, true, "must be finite")?;
        check("road_beta", self.beta_deg, true, "must be finite")?;
        Ok(())
    }

    /// The wave as a signal of time.
    pub fn signal(&self) -> Square {
        Square::new(self.h, self.f, self.alpha_deg, self.beta_deg)
    }
}

/// Where the solver stands on the square wave: the current half period of
/// each corner and the time of the next edge.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeTracker {
    wave: Square,
    n: [i64; 4],
    next: [f64; 4],
}

impl EdgeTracker {
    /// Tracker for a start at `t0`; the value at t0 is that of the interval that follows.
    pub fn new(w: &SquareWave, t0: f64) -> EdgeTracker {
        let wave = w.signal();
        let n = std::array::from_fn(|j| wave.half_period(j, t0));
        let next = std::array::from_fn(|j| wave.edge_time(j, n[j] + 1));
        EdgeTracker { wave, n, next }
    }

    /// Road heights of the current half periods.
    pub fn heights(&self) -> [f64; 4] {
        self.n.map(|k| self.wave.value(k))
    }

    pub fn save(&self, w: &mut Writer) {
        for (&n, &t) in self.n.iter().zip(&self.next) {
            w.i64(n);
            w.f64(t);
        }
    }

    /// The inverse of [`EdgeTracker::save`], on the wave of `w`.
    pub fn load(w: &SquareWave, r: &mut Reader) -> Result<EdgeTracker, BlobError> {
        let mut e = EdgeTracker {
            wave: w.signal(),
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
    pub fn cross(&mut self) -> f64 {
        let t = self.next_edge();
        let width = EDGE_MERGE * (1.0 + t.abs());
        for j in 0..4 {
            if self.next[j] <= t + width {
                self.n[j] += 1;
                self.next[j] = self.wave.edge_time(j, self.n[j] + 1);
            }
        }
        t
    }
}

/// Input interpolation (value and slope), shared with the FMI glue.
pub use sim_base::Ramp;
