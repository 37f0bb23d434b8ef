//! Input interpolation: a value and a slope (what FMI 2.0 masters give with
//! fmi2SetRealInputDerivatives, order 1).

use crate::blob::{BlobError, Reader, Writer};

/// Value and slope of an external input, extrapolated linearly from the time
/// `t0` it was set (FMI 2.0 fmi2SetRealInputDerivatives, order 1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ramp {
    pub value: f64,
    pub slope: f64,
    pub t0: f64,
}

impl Ramp {
    pub fn save(&self, w: &mut Writer) {
        w.f64(self.value);
        w.f64(self.slope);
        w.f64(self.t0);
    }

    pub fn load(r: &mut Reader) -> Result<Ramp, BlobError> {
        let ramp = Ramp {
            value: r.f64()?,
            slope: r.f64()?,
            t0: r.f64()?,
        };
        if [ramp.value, ramp.slope, ramp.t0]
            .iter()
            .all(|v| v.is_finite())
        {
            Ok(ramp)
        } else {
            Err(BlobError::Invalid("input value"))
        }
    }

    pub fn constant(value: f64) -> Ramp {
        Ramp {
            value,
            slope: 0.0,
            t0: 0.0,
        }
    }

    /// The same signal for every t: a constant is the same whenever it was
    /// set (a master that sets an unchanged input at each step changes
    /// nothing).
    pub fn same_signal(&self, o: &Ramp) -> bool {
        self.value == o.value && self.slope == o.slope && (self.slope == 0.0 || self.t0 == o.t0)
    }

    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if self.slope == 0.0 {
            self.value
        } else {
            self.value + self.slope * (t - self.t0)
        }
    }
}
