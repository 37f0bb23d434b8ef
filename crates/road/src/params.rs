//! Road parameters and their validation.

use sim_base::{check, ParamError};

/// Which profile the road generates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Paper Eq. 10 / MODEL.md §4: h sq(2 pi f t + psi_j), in time.
    SquareWave,
    /// A smooth 1 - cos bump in distance.
    Bump,
    /// ISO 8608 random road in distance.
    Iso8608,
}

/// Which track(s) the bump lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BumpSide {
    Both,
    Left,
    Right,
}

/// All parameters of the road. Names in `ParamError` are the ones given in
/// the field comments (meant to become the FMU variable names).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadParams {
    pub kind: Kind,
    // --- square wave (MODEL.md §4) ---
    /// `road_h`: amplitude h \[m\]
    pub h: f64,
    /// `road_f`: frequency f \[Hz\]
    pub f: f64,
    /// `road_alpha`: phase of the right wheels alpha \[deg\]
    pub alpha_deg: f64,
    /// `road_beta`: phase of the rear wheels beta \[deg\]
    pub beta_deg: f64,
    // --- bump ---
    /// `bump_height` \[m\] (negative: a pothole)
    pub bump_height: f64,
    /// `bump_length` \[m\], > 0
    pub bump_length: f64,
    /// `bump_x0`: distance at which the bump starts \[m\], >= 0
    pub bump_x0: f64,
    /// tracks carrying the bump
    pub bump_side: BumpSide,
    // --- ISO 8608 ---
    /// `iso_class`: 0..=7 for A..H
    pub iso_class: u32,
    /// `seed` of the random phases
    pub seed: u64,
    /// `n_min`: lower end of the spatial band \[cycles/m\], > 0
    pub n_min: f64,
    /// `n_max`: upper end of the spatial band \[cycles/m\], > n_min
    pub n_max: f64,
    /// `harmonics`: number of cosines per track, 1..=MAX_HARMONICS
    pub harmonics: u32,
    /// `fade_in`: length over which the random road rises smoothly from 0
    /// (1 - cos ramp) \[m\], >= 0; 0 means a jump at x = 0
    pub fade_in: f64,
    // --- vehicle ---
    /// `v`: vehicle speed \[m/s\], > 0
    pub v: f64,
    /// `wheelbase`: a + b \[m\], > 0
    pub wheelbase: f64,
    /// `track`: s \[m\], > 0 (left/right distance; the two tracks are
    /// independent profiles, so it does not enter the heights)
    pub track: f64,
}

/// Upper limit on `harmonics` (memory and cost per evaluation).
pub const MAX_HARMONICS: u32 = 100_000;

impl Default for RoadParams {
    fn default() -> Self {
        RoadParams {
            kind: Kind::SquareWave,
            h: 0.08,
            f: 9.67,
            alpha_deg: 0.0,
            beta_deg: 180.0,
            bump_height: 0.05,
            bump_length: 0.5,
            bump_x0: 10.0,
            bump_side: BumpSide::Both,
            iso_class: 2,
            seed: 1,
            n_min: 0.011,
            n_max: 2.83,
            harmonics: 200,
            fade_in: 5.0,
            v: 20.0,
            wheelbase: 3.1,
            track: 3.0,
        }
    }
}

impl RoadParams {
    /// Checks every parameter, whatever the kind, so that a parameter set is
    /// valid or not independently of the mode chosen.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("road_h", self.h, true, "must be finite")?;
        check("road_f", self.f, self.f > 0.0, "must be finite and > 0")?;
        check("road_alpha", self.alpha_deg, true, "must be finite")?;
        check("road_beta", self.beta_deg, true, "must be finite")?;
        check("bump_height", self.bump_height, true, "must be finite")?;
        check(
            "bump_length",
            self.bump_length,
            self.bump_length > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "bump_x0",
            self.bump_x0,
            self.bump_x0 >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "iso_class",
            self.iso_class as f64,
            self.iso_class <= 7,
            "must be 0..=7 (A..H)",
        )?;
        check(
            "n_min",
            self.n_min,
            self.n_min > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "n_max",
            self.n_max,
            self.n_max > self.n_min,
            "must be finite and > n_min",
        )?;
        check(
            "harmonics",
            self.harmonics as f64,
            (1..=MAX_HARMONICS).contains(&self.harmonics),
            "must be 1..=100000",
        )?;
        check(
            "fade_in",
            self.fade_in,
            self.fade_in >= 0.0,
            "must be finite and >= 0",
        )?;
        check("v", self.v, self.v > 0.0, "must be finite and > 0")?;
        check(
            "wheelbase",
            self.wheelbase,
            self.wheelbase > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "track",
            self.track,
            self.track > 0.0,
            "must be finite and > 0",
        )?;
        Ok(())
    }
}
