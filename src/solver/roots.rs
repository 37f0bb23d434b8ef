//! Root finding on polynomials of a step's normalised time: the dense
//! output's quartics, and the quadratic of a cubic Hermite's slope.

/// The quartic c0 + c1 s + ... + c4 s^4 (a dense-output component, see
/// [`super::Dopri5::dense_poly`]) and its slope d/ds at s.
#[inline]
pub fn quartic(c: &[f64; 5], s: f64) -> (f64, f64) {
    let v = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * c[4])));
    let d = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * 4.0 * c[4]));
    (v, d)
}

/// Root in [a, b] of g (value and slope) where g changes sign, `rising` if
/// g goes from negative to positive: Newton's method kept inside a shrinking
/// bracket (regula falsi where a Newton step would leave it), until the
/// correction is below `s_tol`. Returns a or b if g has no sign change.
pub fn newton_root(g: impl Fn(f64) -> (f64, f64), a: f64, b: f64, rising: bool, s_tol: f64) -> f64 {
    let sgn = if rising { 1.0 } else { -1.0 };
    let (mut lo, mut hi) = (a, b);
    let (mut g_lo, mut g_hi) = (sgn * g(lo).0, sgn * g(hi).0);
    if g_lo >= 0.0 {
        return lo;
    }
    if g_hi <= 0.0 {
        return hi;
    }
    let mut s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    for _ in 0..100 {
        let (v, d) = g(s);
        let (v, d) = (sgn * v, sgn * d);
        if v == 0.0 {
            return s;
        }
        if v < 0.0 {
            lo = s;
            g_lo = v;
        } else {
            hi = s;
            g_hi = v;
        }
        let newton = s - v / d;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            let falsi = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
            if falsi > lo && falsi < hi {
                falsi
            } else {
                0.5 * (lo + hi)
            }
        };
        if (next - s).abs() <= s_tol || hi - lo <= s_tol {
            return next;
        }
        s = next;
    }
    s
}

pub fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a.abs() < 1e-300 {
        return if b.abs() > 1e-300 {
            vec![-c / b]
        } else {
            vec![]
        };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    let mut r = vec![q / a];
    if q != 0.0 {
        r.push(c / q);
    }
    r
}
