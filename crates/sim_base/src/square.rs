//! The square-wave road of paper Eq. 10 (docs/MODEL.md section 4), in time:
//! z_j(t) = h sq(2 pi f t + psi_j), psi = (0, alpha, beta, alpha + beta) for
//! (fl, fr, rl, rr), right continuous.
//!
//! The value is decided by the half-period index n_j(t), the largest n with
//! edge_time(j, n) <= t, where edge_time(j, n) = (n - psi_j / pi) / (2 f).
//! Heights and edge times use the same formula, so at an edge time returned
//! by `edges_between` the height is exactly the value that follows it.

/// One edge of one corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// time of the edge \[s\]
    pub t: f64,
    /// corner 0..4 = fl, fr, rl, rr
    pub corner: usize,
    /// half-period index that starts at this edge
    pub n: i64,
    /// road height from this edge on \[m\]
    pub value: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Square {
    h: f64,
    f: f64,
    /// psi_j / pi (half turns)
    offsets: [f64; 4],
}

impl Square {
    pub fn new(h: f64, f: f64, alpha_deg: f64, beta_deg: f64) -> Square {
        let (a, b) = (alpha_deg / 180.0, beta_deg / 180.0);
        Square {
            h,
            f,
            offsets: [0.0, a, b, a + b],
        }
    }

    pub fn edge_time(&self, corner: usize, n: i64) -> f64 {
        (n as f64 - self.offsets[corner]) / (2.0 * self.f)
    }

    /// Largest n with edge_time(corner, n) <= t.
    pub fn half_period(&self, corner: usize, t: f64) -> i64 {
        let mut n = (2.0 * self.f * t + self.offsets[corner]).floor() as i64;
        // guard the floor against round-off right at an edge
        while self.edge_time(corner, n + 1) <= t {
            n += 1;
        }
        while self.edge_time(corner, n) > t {
            n -= 1;
        }
        n
    }

    pub fn value(&self, n: i64) -> f64 {
        if n.rem_euclid(2) == 0 {
            self.h
        } else {
            -self.h
        }
    }

    pub fn heights(&self, t: f64) -> [f64; 4] {
        std::array::from_fn(|j| self.value(self.half_period(j, t)))
    }

    /// Edges in (t0, t1\], sorted by time, then corner.
    pub fn edges_between(&self, t0: f64, t1: f64) -> Vec<Edge> {
        let mut out = Vec::new();
        if !(t0.is_finite() && t1.is_finite()) || t1 <= t0 {
            return out;
        }
        for corner in 0..4 {
            let mut n = self.half_period(corner, t0) + 1;
            loop {
                let t = self.edge_time(corner, n);
                if t > t1 {
                    break;
                }
                out.push(Edge {
                    t,
                    corner,
                    n,
                    value: self.value(n),
                });
                n += 1;
            }
        }
        out.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.corner.cmp(&b.corner)));
        out
    }
}
