//! Error laws of DOPRI5 steps next to a damper reversal: what sizes the
//! steps towards, onto, off and after a kink.
//!
//! At a reversal t* of corner j, u-dot_j changes sign, and the damper's
//! square-root term c_nl sqrt|u-dot_j| (docs/MODEL.md §2) has an infinite
//! slope there. Near t* the wheel's acceleration carries a term
//! C |t - t*|^(1/2), C the reversal's strength (`Car::reversal_strength`),
//! so the solution is not smooth and a step next to t* does not err like
//! h^5. DOPRI5's 5th-order weights b_i at the nodes c_i integrate that term
//! over a step of size H with an error C H^1.5 T, where, for a step that
//! starts rho H after t* and one that ends rho H before it,
//!
//! ```text
//! T(rho)     = 2/3 ((1 + rho)^1.5 - rho^1.5) - sum_i b_i (rho + c_i)^(1/2)
//! T_pre(rho) = |2/3 ((1 + rho)^1.5 - rho^1.5) - sum_i b_i (rho + 1 - c_i)^(1/2)|
//! ```
//!
//! - On and off the kink (rho = 0): KINK_END = T_pre(0) for the step that
//!   ends on t*, KINK_START = T(0) for the one that starts there. The
//!   embedded error estimate (weights b_i - b*_i) sees only 1/6 and 1/37 of
//!   these, so these steps are sized by the law, not by the estimate:
//!   H = (allowed / (kappa C))^(2/3) ([`kink_step`]). A step that starts
//!   `miss` before t* adds b_1 C miss^(1/2) H ([`kink_step_missed`]).
//! - After the kink T falls as rho^-4.5, so the steps may grow back much
//!   faster than the estimate (which scales like the kink's error, not like
//!   h^5) would let them: [`KinkGrowth`], on a table of rho^-1.5 T(rho).
//! - Towards the kink, a step ends where its error C H^1.5 T_pre(rho) takes
//!   a share of the allowance ([`approach_gap`], on a table of T_pre).
//!
//! "Allowed" is [`kink_allowance`], the tolerance's scale of the wheel
//! velocity with the controller's safety factor. The tests compute every
//! constant again from the tableau.

use super::*;

/// T_pre(0): the error constant of a step that ends on a kink.
pub(super) const KINK_END: f64 = 0.015_966_821_928_333;

/// T(0): the error constant of a step that starts on a kink.
pub(super) const KINK_START: f64 = 0.011_287_238_931_706;

/// The error a step may make in a wheel velocity `v` next to a reversal:
/// the tolerance's scale of that component, with the safety factor 0.9.
pub(super) fn kink_allowance(tol: f64, v: f64) -> f64 {
    0.9 * tol * (1.0 + v.abs())
}

/// The step H onto (kappa = KINK_END) or off (KINK_START) a reversal of
/// strength `c` whose error kappa c H^1.5 fits [`kink_allowance`].
pub(super) fn kink_step(kappa: f64, c: f64, tol: f64, v: f64) -> f64 {
    if c > 0.0 {
        pow_approx(kink_allowance(tol, v) / (kappa * c), 2.0 / 3.0)
    } else {
        f64::INFINITY
    }
}

/// The steps after a reversal at `t_star`, growing back to `h_ref` (the
/// step before it) as fast as the error C h^1.5 T(d/h) allows; `c` is C
/// over the error allowed (0: no reversal to mind).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct KinkGrowth {
    pub(super) t_star: f64,
    pub(super) c: f64,
    pub(super) h_ref: f64,
}

/// The share of the tolerance that the kink's error may take in the steps
/// that grow back after it (the rest is their smooth error's).
pub(super) const KINK_GROWTH_SHARE: f64 = 0.3;

/// rho^-1.5 T(rho) at rho = 2^(k/2), k = -12..=8 (see [`KinkGrowth`]).
pub(super) const KINK_GROWTH_V: [f64; 21] = [
    2.013_639_400_7,
    0.972_590_234_03,
    0.450_488_958_69,
    0.198_437_294_04,
    0.082_329_166_195,
    0.031_823_729_488,
    0.011_326_726_565,
    3.667_784_474e-3,
    1.068_556_492e-3,
    2.775_907_570e-4,
    6.397_478_997e-5,
    1.308_198_528e-5,
    2.388_313_078e-6,
    3.939_781_458e-7,
    5.969_323_622e-8,
    8.461_738_777e-9,
    1.142_614_725e-9,
    1.492_868_830e-10,
    1.910_286_354e-11,
    2.414_582_928e-12,
    3.031_186_413e-13,
];

impl KinkGrowth {
    pub(super) fn save(&self, w: &mut Writer) {
        w.f64(self.t_star);
        w.f64(self.c);
        w.f64(self.h_ref);
    }

    pub(super) fn load(r: &mut Reader) -> Result<KinkGrowth, BlobError> {
        let k = KinkGrowth {
            t_star: r.f64()?,
            c: r.f64()?,
            h_ref: r.f64()?,
        };
        let ok = k.t_star.is_finite() && [k.c, k.h_ref].iter().all(|v| v.is_finite() && *v >= 0.0);
        if !ok {
            return Err(BlobError::Invalid("reversal kink"));
        }
        Ok(k)
    }

    pub(super) const NONE: KinkGrowth = KinkGrowth {
        t_star: 0.0,
        c: 0.0,
        h_ref: 0.0,
    };

    /// The largest step from `t` (on the grid of [`KINK_GROWTH_V`]) whose
    /// error from the kink, c d^1.5 V(d/h), fits: d / rho for the smallest
    /// tabulated rho with V(rho) <= 1 / (c d^1.5).
    pub(super) fn step(&self, t: f64) -> f64 {
        let d = t - self.t_star;
        if d <= 0.0 {
            return 0.0;
        }
        let bound = KINK_GROWTH_SHARE / (self.c * d * d.sqrt());
        let k = KINK_GROWTH_V
            .iter()
            .position(|&v| v <= bound)
            .unwrap_or(KINK_GROWTH_V.len() - 1);
        // d / rho with rho = 2^(e/2): whole powers of two, and 1/sqrt 2 for odd e
        let e = k as i32 - 12;
        let r = d * 0.5f64.powi(e.div_euclid(2));
        if e.rem_euclid(2) == 1 {
            r * std::f64::consts::FRAC_1_SQRT_2
        } else {
            r
        }
    }
}

/// How far before a kink a step from distance `span` should end: the
/// smallest gap rho H (H = span / (1 + rho)) whose error c H^1.5 T_pre(rho)
/// takes at most [`KINK_GROWTH_SHARE`] (`c` as in [`KinkGrowth`]). A step
/// that ends closer is rejected by the estimate, or, worse, accepted.
pub(super) fn approach_gap(c: f64, span: f64) -> f64 {
    let bound = KINK_GROWTH_SHARE / (c * span * span.sqrt());
    let k = APPROACH_ERROR
        .iter()
        .position(|&e| e <= bound)
        .unwrap_or(APPROACH_ERROR.len() - 1);
    let rho = APPROACH_RHO[k];
    rho * span / (1.0 + rho)
}

/// The gaps before a kink that [`approach_gap`] tries, relative to the step.
pub(super) const APPROACH_RHO: [f64; 10] = [0.03, 0.06, 0.1, 0.15, 0.22, 0.33, 0.5, 0.75, 1.1, 1.6];

/// T_pre(rho) (1 + rho)^-1.5 at [`APPROACH_RHO`]: a table, since most
/// steps near a reversal ask for it and each value costs eight square roots.
pub(super) const APPROACH_ERROR: [f64; 10] = [
    3.142_985_211_4e-3,
    1.459_774_028_5e-3,
    6.601_146_733_4e-4,
    2.936_806_673_7e-4,
    1.144_837_671_1e-4,
    3.393_259_745_9e-5,
    7.461_626_922_5e-6,
    1.256_895_476_2e-6,
    1.660_940_061_0e-7,
    1.338_475_506_7e-8,
];

/// [`kink_step`] for a step that starts `miss` before the kink: the h with
/// c (KINK_START h^1.5 + b1 miss^(1/2) h) = the error allowed (Newton's
/// method from the h for miss = 0, from above: the left side is convex).
pub(super) fn kink_step_missed(c: f64, tol: f64, v: f64, miss: f64) -> f64 {
    let h0 = kink_step(KINK_START, c, tol, v);
    if miss <= 0.0 || !h0.is_finite() {
        return h0;
    }
    let allowed = kink_allowance(tol, v) / c;
    let b = 35.0 / 384.0 * miss.sqrt();
    let mut h = h0;
    for _ in 0..4 {
        let g = KINK_START * h * h.sqrt() + b * h - allowed;
        let dg = 1.5 * KINK_START * h.sqrt() + b;
        h -= g / dg;
    }
    h.max(0.5 * h0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DOPRI5's 5th-order weights and nodes (Hairer, Norsett, Wanner).
    const B: [f64; 7] = crate::solver::WEIGHTS;
    const C: [f64; 7] = crate::solver::NODES;

    /// The quadrature error of DOPRI5's 5th-order weights on (rho + 1 - s)^(1/2),
    /// s in [0, 1]: a step of size H that ends rho H before a kink errs by C
    /// H^1.5 T_pre(rho) (C: the square-root term's strength). T_pre(0) =
    /// KINK_END.
    fn kink_error_before(rho: f64) -> f64 {
        let exact = 2.0 / 3.0 * ((1.0 + rho) * (1.0 + rho).sqrt() - rho * rho.sqrt());
        let quad: f64 = B
            .iter()
            .zip(&C)
            .map(|(b, c)| b * (rho + 1.0 - c).sqrt())
            .sum();
        (exact - quad).abs()
    }

    /// Quadrature error of the weights on (rho + s)^(1/2), s in [0, 1].
    fn t(rho: f64) -> f64 {
        let exact = 2.0 / 3.0 * ((1.0 + rho).powf(1.5) - rho.powf(1.5));
        exact
            - B.iter()
                .zip(&C)
                .map(|(b, c)| b * (rho + c).sqrt())
                .sum::<f64>()
    }

    /// The error constants of the steps next to a kink are those of the tableau.
    #[test]
    fn kink_constants_follow_from_the_tableau() {
        let end = 2.0 / 3.0
            - B.iter()
                .zip(&C)
                .map(|(b, c)| b * (1.0 - c).sqrt())
                .sum::<f64>();
        assert!((end / KINK_END - 1.0).abs() < 1e-12, "{end}");
        assert!((t(0.0) / KINK_START - 1.0).abs() < 1e-12, "{}", t(0.0));
        // what the embedded estimate (5th- minus 4th-order weights) sees of
        // them: about 1/6 of the step onto a kink, 1/37 of the step off it
        const E: [f64; 7] = crate::solver::ERROR_WEIGHTS;
        let seen = |f: &dyn Fn(f64) -> f64| E.iter().zip(&C).map(|(e, &c)| e * f(c)).sum::<f64>();
        let end_ratio = KINK_END / seen(&|c| (1.0 - c).sqrt()).abs();
        let start_ratio = KINK_START / seen(&|c| c.sqrt()).abs();
        assert!((5.5..6.5).contains(&end_ratio), "{end_ratio}");
        assert!((36.0..38.0).contains(&start_ratio), "{start_ratio}");
        for (k, &v) in KINK_GROWTH_V.iter().enumerate() {
            let rho = 2f64.powf((k as f64 - 12.0) / 2.0);
            let want = t(rho) / rho.powf(1.5);
            assert!((v / want - 1.0).abs() < 1e-8, "k {k}: {v} vs {want}");
        }
        // before a kink: T_pre(0) is the constant of a step ending on it, and
        // the error falls as the step ends farther away (monotonely over the
        // grid approach_gap uses)
        assert!((kink_error_before(0.0) / KINK_END - 1.0).abs() < 1e-12);
        for (rho, e) in APPROACH_RHO.into_iter().zip(APPROACH_ERROR) {
            let want = kink_error_before(rho) * (1.0 + rho).powf(-1.5);
            assert!((e / want - 1.0).abs() < 1e-9, "rho {rho}: {e} vs {want}");
        }
        let mut last = f64::INFINITY;
        for k in 0..22 {
            let rho = 0.01 * 1.25f64.powi(k);
            let e = kink_error_before(rho);
            assert!(e < last, "rho {rho}: {e} !< {last}");
            last = e;
        }
    }

    /// The step towards a kink ends where its kink error fits the share, and
    /// a weaker kink or a shorter way lets it end closer.
    #[test]
    fn approach_steps_fit_their_kink_error() {
        for c in [1e3, 1e5, 1e7] {
            for span in [1e-4, 1e-3, 1e-2] {
                let d = approach_gap(c, span);
                let h = span - d;
                let rho = d / h;
                assert!(d > 0.0 && d < span, "c {c} span {span}: gap {d}");
                let err = c * h.powf(1.5) * kink_error_before(rho);
                assert!(
                    err <= KINK_GROWTH_SHARE * (1.0 + 1e-12)
                        || rho >= APPROACH_RHO[APPROACH_RHO.len() - 1] - 1e-12,
                    "{err}"
                );
                assert!(approach_gap(c / 10.0, span) <= d);
            }
        }
    }
}
