//! Classical 4th-order Runge-Kutta, for users who want a fixed step.

use super::Rhs;

/// One RK4 step of size `h` from (t, y); `nfev` counts the 4 evaluations.
pub fn rk4_step<const N: usize>(
    sys: &impl Rhs<N>,
    t: f64,
    y: &[f64; N],
    h: f64,
    nfev: &mut u64,
) -> [f64; N] {
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut yt = [0.0; N];
    sys.rhs(t, y, &mut k1);
    for i in 0..N {
        yt[i] = y[i] + 0.5 * h * k1[i];
    }
    sys.rhs(t + 0.5 * h, &yt, &mut k2);
    for i in 0..N {
        yt[i] = y[i] + 0.5 * h * k2[i];
    }
    sys.rhs(t + 0.5 * h, &yt, &mut k3);
    for i in 0..N {
        yt[i] = y[i] + h * k3[i];
    }
    sys.rhs(t + h, &yt, &mut k4);
    *nfev += 4;
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}
