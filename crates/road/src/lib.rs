//! Road-profile generator for the FullCar model (issue 4). The profiles
//! know nothing of FMI; [`fmu`] is the Road FMU's variable table and its
//! adapter to the FMI glue, exported by the cdylib crate `road_fmu`.
//!
//! Three profiles, chosen by [`Kind`]:
//! - [`Kind::SquareWave`]: MODEL.md §4 / paper Eq. 10, a function of TIME:
//!   z_j(t) = h sq(2 pi f t + psi_j), psi = (0, alpha, beta, alpha + beta)
//!   for (fl, fr, rl, rr), right continuous (z_fl(0) = +h). As in the paper
//!   the rear phase is beta, not a wheelbase delay, so `v` and `wheelbase`
//!   do not enter. Edges in closed form: [`Road::edges_between`].
//! - [`Kind::Bump`]: a 1 - cos bump of height H and length L starting at
//!   distance x0, on both tracks or one ([`BumpSide`]).
//! - [`Kind::Iso8608`]: an ISO 8608 class A..H random road, a deterministic
//!   sum of cosines with phases from a seed; the left and right tracks have
//!   independent phases.
//!
//! For the bump and the random road the front axle is at x_front = v t and
//! the rear axle at x_front - (a + b), so the rear wheels see the front
//! profile delayed by (a + b) / v; the road starts at x = 0 (height 0 for
//! x < 0). [`Road::heights_at_distance`] takes x_front directly, for a
//! caller that integrates a variable speed itself.
//!
//! Same parameters and seed, same profile, bit for bit: nothing here depends
//! on anything but the parameters (own PRNG, no dependencies).

mod bump;
pub mod fmu;
pub mod iso;
mod params;
mod rng;

pub use params::{BumpSide, Kind, RoadParams, MAX_HARMONICS};
pub use rng::SplitMix64;
use sim_base::square;
pub use sim_base::square::Edge;
pub use sim_base::ParamError;

use std::f64::consts::PI;

/// Corner order of every `\[f64; 4\]`: front-left, front-right, rear-left, rear-right.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

#[derive(Debug, Clone, PartialEq)]
enum Profile {
    Square(square::Square),
    Bump(bump::Bump),
    Iso([iso::Track; 2]),
}

/// A road, built once from its parameters; evaluation is read-only.
#[derive(Debug, Clone, PartialEq)]
pub struct Road {
    params: RoadParams,
    profile: Profile,
}

impl Road {
    /// Validates the parameters and precomputes the profile (for ISO 8608:
    /// amplitudes, wavenumbers and phases of both tracks).
    pub fn new(params: RoadParams) -> Result<Road, ParamError> {
        params.validate()?;
        let profile = match params.kind {
            Kind::SquareWave => Profile::Square(square::Square::new(
                params.h,
                params.f,
                params.alpha_deg,
                params.beta_deg,
            )),
            Kind::Bump => Profile::Bump(bump::Bump {
                height: params.bump_height,
                length: params.bump_length,
                x0: params.bump_x0,
            }),
            Kind::Iso8608 => Profile::Iso(iso::tracks(
                params.iso_class,
                params.n_min,
                params.n_max,
                params.harmonics,
                params.seed,
            )),
        };
        Ok(Road { params, profile })
    }

    pub fn params(&self) -> &RoadParams {
        &self.params
    }

    /// Left and right track heights at distance x \[m\] (0 for x < 0).
    /// For the square wave, which is a function of time, this is (0, 0).
    pub fn tracks_at(&self, x: f64) -> [f64; 2] {
        if x < 0.0 || x.is_nan() {
            return [0.0, 0.0];
        }
        match &self.profile {
            Profile::Square(_) => [0.0, 0.0],
            Profile::Bump(b) => {
                let z = b.height_at(x);
                match self.params.bump_side {
                    BumpSide::Both => [z, z],
                    BumpSide::Left => [z, 0.0],
                    BumpSide::Right => [0.0, z],
                }
            }
            Profile::Iso(tr) => {
                let fade = self.params.fade_in;
                let w = if x < fade {
                    0.5 * (1.0 - (PI * x / fade).cos())
                } else {
                    1.0
                };
                [w * tr[0].height_at(x), w * tr[1].height_at(x)]
            }
        }
    }

    /// Slopes dz/dx of the left and right tracks at distance x (0 for x < 0),
    /// the derivative of [`Road::tracks_at`] (fade-in by the product rule).
    pub fn track_slopes_at(&self, x: f64) -> [f64; 2] {
        if x < 0.0 || x.is_nan() {
            return [0.0, 0.0];
        }
        match &self.profile {
            Profile::Square(_) => [0.0, 0.0],
            Profile::Bump(b) => {
                let s = b.slope_at(x);
                match self.params.bump_side {
                    BumpSide::Both => [s, s],
                    BumpSide::Left => [s, 0.0],
                    BumpSide::Right => [0.0, s],
                }
            }
            Profile::Iso(tr) => {
                let fade = self.params.fade_in;
                let (w, dw) = if x < fade {
                    let a = PI * x / fade;
                    (0.5 * (1.0 - a.cos()), 0.5 * PI / fade * a.sin())
                } else {
                    (1.0, 0.0)
                };
                [0, 1].map(|j| w * tr[j].slope_at(x) + dw * tr[j].height_at(x))
            }
        }
    }

    /// Time derivatives (fl, fr, rl, rr) \[m/s\] of [`Road::heights`]: v dz/dx
    /// for the bump and the random road; 0 for the square wave between its
    /// edges (at an edge the height jumps and has no derivative).
    pub fn rates(&self, t: f64) -> [f64; 4] {
        match &self.profile {
            Profile::Square(_) => [0.0; 4],
            _ => {
                let v = self.params.v;
                let x = v * t;
                let [fl, fr] = self.track_slopes_at(x);
                let [rl, rr] = self.track_slopes_at(x - self.params.wheelbase);
                [fl, fr, rl, rr].map(|s| v * s)
            }
        }
    }

    /// Heights (fl, fr, rl, rr) \[m\] with the front axle at distance
    /// `x_front` and the rear axle at `x_front - wheelbase` (bump and random
    /// road only; the square wave is a function of time, use [`Road::heights`]).
    pub fn heights_at_distance(&self, x_front: f64) -> [f64; 4] {
        let [fl, fr] = self.tracks_at(x_front);
        let [rl, rr] = self.tracks_at(x_front - self.params.wheelbase);
        [fl, fr, rl, rr]
    }

    /// Heights (fl, fr, rl, rr) \[m\] at time t \[s\].
    pub fn heights(&self, t: f64) -> [f64; 4] {
        match &self.profile {
            Profile::Square(s) => s.heights(t),
            _ => self.heights_at_distance(self.params.v * t),
        }
    }

    /// Discontinuities of the road in (t0, t1\], sorted by time then corner:
    /// the square-wave edges, at (n - psi_j / pi) / (2 f). At an edge time
    /// `heights` already gives the `value` after the edge. Empty for the bump
    /// (continuous) and the random road (continuous when `fade_in` > 0; with
    /// `fade_in` = 0 it jumps at x = 0, which is not reported).
    pub fn edges_between(&self, t0: f64, t1: f64) -> Vec<Edge> {
        match &self.profile {
            Profile::Square(s) => s.edges_between(t0, t1),
            _ => Vec::new(),
        }
    }

    /// Variance \[m^2\] of each random-road track without the fade-in (the
    /// sum of A_i^2 / 2, equal to the PSD integral over the band); 0 for the
    /// other kinds.
    pub fn variance(&self) -> f64 {
        match &self.profile {
            Profile::Iso(tr) => tr[0].variance(),
            _ => 0.0,
        }
    }
}
