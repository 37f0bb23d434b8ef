//! Smooth bump in distance: z(x) = H (1 - cos(2 pi (x - x0) / L)) / 2 on
//! \[x0, x0 + L\], 0 elsewhere. Continuous with a continuous slope; peak H at
//! x0 + L / 2.

#[derive(Debug, Clone, PartialEq)]
pub struct Bump {
    pub height: f64,
    pub length: f64,
    pub x0: f64,
}

impl Bump {
    pub fn height_at(&self, x: f64) -> f64 {
        let u = (x - self.x0) / self.length;
        if (0.0..=1.0).contains(&u) {
            0.5 * self.height * (1.0 - (2.0 * std::f64::consts::PI * u).cos())
        } else {
            0.0
        }
    }

    /// dz/dx \[m/m\]: pi H / L sin(2 pi u) on the bump, 0 elsewhere
    /// (continuous, 0 at both ends).
    pub fn slope_at(&self, x: f64) -> f64 {
        let u = (x - self.x0) / self.length;
        if (0.0..=1.0).contains(&u) {
            std::f64::consts::PI * self.height / self.length
                * (2.0 * std::f64::consts::PI * u).sin()
        } else {
            0.0
        }
    }
}
