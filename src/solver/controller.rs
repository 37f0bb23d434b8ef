//! The PI step-size controller's constants and its fast powers.

// Step-size controller (Hairer's defaults, PI with beta = 0.04).
pub(super) const SAFE: f64 = 0.9;
pub(super) const FAC_MIN: f64 = 0.2;
pub(super) const FAC_MAX: f64 = 10.0;
pub(super) const BETA: f64 = 0.04;
pub(super) const EXPO1: f64 = 0.2 - BETA * 0.75;

/// log2(1e-4): the floor of the previous error in the PI controller.
pub(super) const LOG2_1E_4: f64 = -13.287_712_379_549_449;

/// Smallest step relative to |t| before the solver gives up.
pub(super) const H_MIN_REL: f64 = 1e-12;

/// The smallest first step, in smallest steps: the controller grows a
/// step tenfold per accepted step, so a start this low costs a few steps.
pub(super) const INITIAL_H_FLOOR: f64 = 100.0;

/// x^p for finite x > 0 and |p| <= 1, to about 2e-5 relative: the
/// step-size controller's factors need no more (they are heuristics with a
/// safety factor of 0.9), and the library `powf`, or a series accurate to
/// 1e-6, sits on the critical path of every step.
#[inline]
pub fn pow_approx(x: f64, p: f64) -> f64 {
    exp2_approx(p * log2_approx(x))
}

/// log2 x for finite x >= 0 (-inf for 0), to 1.5e-5 absolute: the exponent,
/// plus log2 of the mantissa m in [1/sqrt 2, sqrt 2) from a degree-5
/// least-squares polynomial in m - 1, evaluated in Estrin's scheme (short
/// dependency chains, no division). Subnormals behave as 1e-300.
#[inline]
pub(super) fn log2_approx(x: f64) -> f64 {
    if x <= 0.0 {
        return f64::NEG_INFINITY;
    }
    const L: [f64; 6] = [
        -7.860_567_243_133_825e-6,
        1.442_532_189_544_846_6,
        -0.720_063_735_624_933_9,
        0.487_638_928_197_454_9,
        -0.395_413_117_485_494_46,
        0.248_497_845_115_963_46,
    ];
    let bits = x.max(1e-300).to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = m - 1.0;
    let t2 = t * t;
    let p = (L[0] + L[1] * t) + t2 * ((L[2] + L[3] * t) + t2 * (L[4] + L[5] * t));
    e as f64 + p
}

/// 2^y to 3e-6 relative (0 below 2^-1000, capped at 2^1000): the nearest
/// integer n into the exponent, 2^f for f = y - n in [-1/2, 1/2] from a
/// degree-4 least-squares polynomial (relative weights), in Estrin's scheme.
#[inline]
pub(super) fn exp2_approx(y: f64) -> f64 {
    if y < -1000.0 {
        return 0.0;
    }
    const P: [f64; 5] = [
        0.999_999_190_856_583_3,
        0.693_121_967_696_061_2,
        0.240_249_811_095_373_16,
        0.055_917_039_174_868_7,
        0.009_560_510_206_481_44,
    ];
    let y = y.min(1000.0);
    // round to nearest without a library call: adding 1.5 * 2^52 leaves
    // no fraction bits (|y| <= 1000 here)
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let n = (y + ROUND) - ROUND;
    let f = y - n;
    let f2 = f * f;
    let p = (P[0] + P[1] * f) + f2 * ((P[2] + P[3] * f) + f2 * P[4]);
    f64::from_bits(((n as i64 + 1023) as u64) << 52) * p
}

#[cfg(test)]
mod tests {
    use super::pow_approx;

    /// The controller's power agrees with the library's to 2e-5 relative
    /// over the range of scaled errors it sees.
    #[test]
    fn pow_approx_is_close() {
        let mut worst: f64 = 0.0;
        for k in -3000..=3000 {
            let x = 10f64.powf(k as f64 / 100.0);
            for p in [0.04, 0.17, 0.2, 1.0, -0.17] {
                let rel = (pow_approx(x, p) / x.powf(p) - 1.0).abs();
                worst = worst.max(rel);
            }
        }
        assert!(worst < 2e-5, "worst relative error {worst:e}");
        assert_eq!(pow_approx(0.0, 0.17), 0.0);
        assert!((super::LOG2_1E_4 - 1e-4f64.log2()).abs() < 1e-14);
    }
}
