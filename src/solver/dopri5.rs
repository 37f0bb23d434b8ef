//! Dormand-Prince 5(4) with FSAL, PI step-size control and the 4th-order
//! continuous extension (Hairer, Norsett, Wanner, "Solving ODEs I", II.4-5).
//!
//! The integrator only ever takes one step at a time and never passes the
//! limit its caller gives, so the caller can stop on road edges, damper
//! reversals and communication points; the step-size proposal and the FSAL
//! stage survive between calls. Its state changes only through its own
//! operations (step, land, restart, undo), which keep the state, the FSAL
//! stage, the dense output and the proposal consistent.

use super::{Counters, Rhs, SolverError};
use sim_base::blob::{BlobError, Reader, Writer};

// Butcher tableau of DOPRI5.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
/// The 5th-order weights b_i and nodes c_i of the seven stages (k7, the
/// FSAL stage, has weight 0): what the error laws at a damper reversal are
/// derived from.
pub const WEIGHTS: [f64; 7] = [A71, 0.0, A73, A74, A75, A76, 0.0];
pub const NODES: [f64; 7] = [0.0, C2, C3, C4, C5, 1.0, 1.0];
// Error coefficients: 5th- minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
/// The error estimate's weights (5th- minus 4th-order) of the seven stages.
pub const ERROR_WEIGHTS: [f64; 7] = [E1, 0.0, E3, E4, E5, E6, E7];
// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller (Hairer's defaults, PI with beta = 0.04).
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// log2(1e-4): the floor of the previous error in the PI controller.
const LOG2_1E_4: f64 = -13.287_712_379_549_449;

/// Smallest step relative to |t| before the solver gives up.
const H_MIN_REL: f64 = 1e-12;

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
fn log2_approx(x: f64) -> f64 {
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
fn exp2_approx(y: f64) -> f64 {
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

/// Why an accepted step ended where it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepEnd {
    /// where the error control put it
    Controlled,
    /// exactly on the limit it was given (or already there: no step)
    OnLimit,
    /// a trial the error control refused, kept because the caller's probe
    /// explained its error (an event inside): to be undone after use
    Probed,
}

/// An accepted step: its size and why it ended there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub h: f64,
    pub end: StepEnd,
}

/// Adaptive DOPRI5 state for an `N`-dimensional system.
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5<const N: usize> {
    t: f64,
    y: [f64; N],
    /// f(t, y), valid when `fsal` is true
    f: [f64; N],
    fsal: bool,
    /// step-size proposal for the next step
    h: f64,
    /// max(err_old, 1e-4)^beta of the PI controller
    facold_beta: f64,
    rtol: f64,
    /// absolute tolerance per component; a component with `err_weight` 0 is
    /// integrated but left out of the error control (quadratures)
    atol: [f64; N],
    err_weight: [f64; N],
    /// dense output of the last accepted step: t_old, h_old, coefficients
    t_old: f64,
    h_old: f64,
    cont: [[f64; N]; 5],
    f_old: [f64; N],
    /// stages and new state of the current trial step
    k: [[f64; N]; 7],
    y_new: [f64; N],
    counters: Counters,
}

impl<const N: usize> Dopri5<N> {
    /// `rtol` relative tolerance, `atol` per component, `err_weight` 1 to
    /// control a component's error, 0 to leave it out.
    pub fn new(rtol: f64, atol: [f64; N], err_weight: [f64; N]) -> Self {
        debug_assert!(err_weight.iter().all(|&w| w == 0.0 || w == 1.0));
        Dopri5 {
            t: 0.0,
            y: [0.0; N],
            f: [0.0; N],
            fsal: false,
            h: 0.0,
            facold_beta: pow_approx(1e-4, BETA),
            rtol,
            atol,
            err_weight,
            t_old: 0.0,
            h_old: 0.0,
            cont: [[0.0; N]; 5],
            f_old: [0.0; N],
            k: [[0.0; N]; 7],
            y_new: [0.0; N],
            counters: Counters::default(),
        }
    }

    /// Current time.
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    #[inline]
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }

    /// The size the next step will try.
    #[inline]
    pub fn step_proposal(&self) -> f64 {
        self.h
    }

    /// Proposes the size of the next step (the caller knows better, e.g.
    /// next to an event).
    #[inline]
    pub fn propose(&mut self, h: f64) {
        self.h = h;
    }

    /// Work done so far.
    #[inline]
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Counts work done on this solver's behalf by another (a twin).
    pub fn add_work(&mut self, c: Counters) {
        self.counters += c;
    }

    /// Sets component `i` of the current state (e.g. a quadrature that
    /// restarts); the FSAL stage is evaluated again, the dense output of the
    /// last step is left as it was.
    pub fn set_component(&mut self, i: usize, v: f64) {
        self.y[i] = v;
        self.fsal = false;
    }

    /// Restart at (t, y); keeps the step-size proposal unless it is zero.
    pub fn restart(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.y = y;
        self.fsal = false;
        self.t_old = t;
        self.h_old = 0.0;
        self.cont = [y, [0.0; N], [0.0; N], [0.0; N], [0.0; N]];
    }

    /// Restart at (t, y) where f(t, y) = `f` is already known (no evaluation).
    pub fn restart_with(&mut self, t: f64, y: [f64; N], f: [f64; N]) {
        self.restart(t, y);
        self.f = f;
        self.fsal = true;
    }

    /// A fresh solver with the same tolerances and error weights, at (t, y)
    /// with known f(t, y) and a first step `h`.
    pub fn twin(&self, t: f64, y: [f64; N], f: [f64; N], h: f64) -> Self {
        let mut s = Dopri5::new(self.rtol, self.atol, self.err_weight);
        s.restart_with(t, y, f);
        s.h = h;
        s
    }

    /// f(t, y) at the current point, if known.
    pub fn derivative(&self) -> Option<&[f64; N]> {
        self.fsal.then_some(&self.f)
    }

    /// The right-hand side has changed (a road edge, a new input): the FSAL
    /// stage must be evaluated again.
    pub fn invalidate_rhs(&mut self) {
        self.fsal = false;
    }

    fn ensure_f(&mut self, sys: &impl Rhs<N>) {
        if !self.fsal {
            sys.rhs(self.t, &self.y, &mut self.f);
            self.counters.nfev += 1;
            self.fsal = true;
        }
    }

    /// Initial step size (Hairer's HINIT).
    fn initial_h(&mut self, sys: &impl Rhs<N>, h_max: f64) -> f64 {
        let sc: [f64; N] = std::array::from_fn(|i| self.atol[i] + self.rtol * self.y[i].abs());
        let mut dnf: f64 = 0.0;
        let mut dny: f64 = 0.0;
        for (i, s) in sc.iter().enumerate() {
            if self.err_weight[i] > 0.0 {
                dnf = dnf.max((self.f[i] / s).abs());
                dny = dny.max((self.y[i] / s).abs());
            }
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * dny / dnf
        };
        h = h.min(h_max);
        let y1: [f64; N] = std::array::from_fn(|i| self.y[i] + h * self.f[i]);
        let mut f1 = [0.0; N];
        sys.rhs(self.t + h, &y1, &mut f1);
        self.counters.nfev += 1;
        let mut der2: f64 = 0.0;
        for (i, s) in sc.iter().enumerate() {
            if self.err_weight[i] > 0.0 {
                der2 = der2.max(((f1[i] - self.f[i]) / s).abs());
            }
        }
        der2 /= h;
        let der12 = der2.max(dnf);
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(h_max)
    }

    /// Takes one accepted step towards `t_limit`, landing on it exactly when
    /// it is within reach.
    pub fn step(&mut self, sys: &impl Rhs<N>, t_limit: f64) -> Result<Step, SolverError> {
        self.step_probed(sys, t_limit, |_| false)
    }

    /// One step aimed at `t`: it lands there unless the error control
    /// refuses a step that long (then [`StepEnd::Controlled`], short of t).
    pub fn step_to(&mut self, sys: &impl Rhs<N>, t: f64) -> Result<Step, SolverError> {
        self.h = t - self.t;
        self.step(sys, t)
    }

    /// Like [`Dopri5::step`], but a trial whose error is too large and whose
    /// end state makes `probe` true is handed back as it is ([`StepEnd::Probed`]),
    /// with its dense output, instead of being retried smaller: the caller
    /// knows something inside it (an event) that explains the error, and will
    /// undo the step after using its dense output to find the event.
    pub fn step_probed(
        &mut self,
        sys: &impl Rhs<N>,
        t_limit: f64,
        probe: impl Fn(&[f64; N]) -> bool,
    ) -> Result<Step, SolverError> {
        let span = t_limit - self.t;
        if span <= 0.0 {
            return Ok(Step {
                h: 0.0,
                end: StepEnd::OnLimit,
            });
        }
        self.ensure_f(sys);
        if self.h <= 0.0 || !self.h.is_finite() {
            self.h = self.initial_h(sys, span);
        }
        let h_proposal = self.h;
        let h_min = H_MIN_REL * self.t.abs().max(1.0);
        loop {
            // land on the limit when the step would reach it or leave a sliver
            let mut h = self.h;
            let lands = h >= span * 0.99;
            if lands {
                h = span;
            }
            // a landing sliver (a break within round-off of the current time,
            // as masters that accumulate t += h produce) is exact: take it
            if h < h_min && !lands {
                return Err(SolverError::StepSizeUnderflow { t: self.t, h });
            }
            let err = self.attempt(sys, h);
            if err <= 1.0 {
                // PI control: the previous accepted error damps the change,
                // h_next = h SAFE err_old^beta / err^expo1 within the factor
                // limits (one logarithm for both powers, no division)
                let log_err = log2_approx(err);
                let grow = SAFE * self.facold_beta * exp2_approx(-EXPO1 * log_err);
                let h_next = h * grow.clamp(FAC_MIN, FAC_MAX);
                self.facold_beta = exp2_approx(BETA * log_err.max(LOG2_1E_4));
                self.store_dense(h);
                self.t = if lands { t_limit } else { self.t + h };
                self.y = self.y_new;
                self.f = self.k[6];
                self.counters.accepted += 1;
                // a step cut short by the limit says little about the next one
                self.h = if lands {
                    h_next.max(h_proposal)
                } else {
                    h_next
                };
                let end = if lands {
                    StepEnd::OnLimit
                } else {
                    StepEnd::Controlled
                };
                return Ok(Step { h, end });
            }
            if !err.is_finite() {
                self.counters.rejected += 1;
                self.h = h * FAC_MIN;
                if !self.h.is_finite() || self.h < h_min {
                    return Err(SolverError::NonFinite { t: self.t });
                }
                continue;
            }
            if probe(&self.y_new) {
                self.store_dense(h);
                self.t = if lands { t_limit } else { self.t + h };
                self.y = self.y_new;
                self.f = self.k[6];
                self.counters.accepted += 1;
                self.h = h;
                return Ok(Step {
                    h,
                    end: StepEnd::Probed,
                });
            }
            self.counters.rejected += 1;
            self.h = h * (SAFE * pow_approx(err, -EXPO1)).max(FAC_MIN);
        }
    }

    /// One trial step of size h: leaves the stages in `self.k`, the new state
    /// in `self.y_new`, and returns the scaled error (infinite if not finite).
    fn attempt(&mut self, sys: &impl Rhs<N>, h: f64) -> f64 {
        let t = self.t;
        let y = &self.y;
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        *k1 = self.f;
        let mut yt = [0.0; N];
        for i in 0..N {
            yt[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, &yt, k2);
        for i in 0..N {
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, &yt, k3);
        for i in 0..N {
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, &yt, k4);
        for i in 0..N {
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, &yt, k5);
        for i in 0..N {
            yt[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, &yt, k6);
        let y_new = &mut self.y_new;
        for i in 0..N {
            y_new[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs_at_step_end(t + h, y_new, k7);
        self.counters.nfev += 6;
        // the error estimate in a loop of its own (it vectorises; inside the
        // norm's loop it did not)
        let mut e = [0.0; N];
        for i in 0..N {
            e[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        // the weight multiplies, without a branch, so the loop vectorises;
        // a component left out weighs 0, and a 0 x inf = NaN there is passed
        // over by max (a non-finite estimate itself is refused below)
        let mut err: f64 = 0.0;
        for i in 0..N {
            let sc = self.atol[i] + self.rtol * y[i].abs().max(y_new[i].abs());
            err = err.max(self.err_weight[i] * (e[i] / sc).abs());
        }
        // every stage but k2 enters the estimate with a nonzero weight, in
        // every component (k2 feeds the later stages): a non-finite stage
        // makes the sum non-finite, and the trial is refused; so is a
        // non-finite new state, whose sum is taken along (and one whose sum
        // overflows, with values near 1e308)
        let mut sums = [0.0; 2];
        for i in 0..N {
            sums[i % 2] += e[i] + y_new[i];
        }
        let finite = (sums[0] + sums[1]).is_finite();
        if finite && err.is_finite() {
            err
        } else {
            f64::INFINITY
        }
    }

    fn store_dense(&mut self, h: f64) {
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let y_new = &self.y_new;
        for i in 0..N {
            let ydiff = y_new[i] - self.y[i];
            let bspl = h * k1[i] - ydiff;
            self.cont[0][i] = self.y[i];
            self.cont[1][i] = ydiff;
            self.cont[2][i] = bspl;
            self.cont[3][i] = ydiff - h * k7[i] - bspl;
            self.cont[4][i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        self.f_old = *k1;
        self.t_old = self.t;
        self.h_old = h;
    }

    /// The state at the start of the last accepted step (its dense output at s = 0).
    #[inline]
    pub fn step_start_state(&self) -> &[f64; N] {
        &self.cont[0]
    }

    /// Start time and size of the last accepted step.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_old, self.h_old)
    }

    /// Component `i` of the dense output at time `t` within the last step.
    #[inline]
    pub fn dense_component(&self, i: usize, t: f64) -> f64 {
        self.dense_at_s(i, self.normalised(t))
    }

    /// The normalised time s = (t - t_old) / h_old of `t` in the last step.
    #[inline]
    pub fn normalised(&self, t: f64) -> f64 {
        if self.h_old > 0.0 {
            (t - self.t_old) / self.h_old
        } else {
            0.0
        }
    }

    /// Component `i` of the dense output at normalised time `s` (see
    /// [`Dopri5::normalised`]), for callers that read several components at
    /// one time.
    #[inline]
    pub fn dense_at_s(&self, i: usize, s: f64) -> f64 {
        let s1 = 1.0 - s;
        let c = &self.cont;
        c[0][i] + s * (c[1][i] + s1 * (c[2][i] + s * (c[3][i] + s1 * c[4][i])))
    }

    /// Component `i` of the last step's dense output as a polynomial in the
    /// normalised time s = (t - t_old) / h_old: the coefficients of s^0..s^4
    /// (Hairer's CONTD5 form c0 + s (c1 + (1-s) (c2 + s (c3 + (1-s) c4)))
    /// multiplied out once, for callers that evaluate it many times).
    #[inline]
    pub fn dense_poly(&self, i: usize) -> [f64; 5] {
        let c = &self.cont;
        [
            c[0][i],
            c[1][i] + c[2][i],
            c[3][i] + c[4][i] - c[2][i],
            -(c[3][i] + 2.0 * c[4][i]),
            c[4][i],
        ]
    }

    /// Whether components `i` and `j` have the same dense output over the
    /// last step, to the bit.
    #[inline]
    pub fn same_dense(&self, i: usize, j: usize) -> bool {
        self.cont.iter().all(|c| c[i] == c[j])
    }

    /// The whole dense-output state at time `t` within the last step.
    pub fn dense(&self, t: f64) -> [f64; N] {
        let s = self.normalised(t);
        std::array::from_fn(|i| self.dense_at_s(i, s))
    }

    /// Rolls the last accepted step back to its start (to redo it shorter,
    /// e.g. to stop on an event found inside it).
    pub fn undo_last_step(&mut self) {
        self.t = self.t_old;
        self.y = self.cont[0];
        self.f = self.f_old;
        self.fsal = true;
        self.counters.accepted -= 1;
        self.counters.rejected += 1;
    }

    /// Everything that affects the next steps (not the trial scratch).
    pub fn save(&self, w: &mut Writer) {
        w.f64(self.t);
        w.f64s(&self.y);
        w.f64s(&self.f);
        w.bool(self.fsal);
        w.f64(self.h);
        w.f64(self.facold_beta);
        w.f64(self.rtol);
        w.f64s(&self.atol);
        w.f64s(&self.err_weight);
        w.f64(self.t_old);
        w.f64(self.h_old);
        for c in &self.cont {
            w.f64s(c);
        }
        w.f64s(&self.f_old);
        w.u64(self.counters.nfev);
        w.u64(self.counters.accepted);
        w.u64(self.counters.rejected);
    }

    pub fn load(r: &mut Reader) -> Result<Self, BlobError> {
        let t = r.f64()?;
        let y = r.f64s()?;
        let f = r.f64s()?;
        let fsal = r.bool()?;
        let h = r.f64()?;
        let facold_beta = r.f64()?;
        let rtol = r.f64()?;
        let atol = r.f64s()?;
        let err_weight = r.f64s()?;
        let t_old = r.f64()?;
        let h_old = r.f64()?;
        let mut cont = [[0.0; N]; 5];
        for c in &mut cont {
            *c = r.f64s()?;
        }
        let f_old = r.f64s()?;
        let counters = Counters {
            nfev: r.u64()?,
            accepted: r.u64()?,
            rejected: r.u64()?,
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !t.is_finite()
            || !positive(rtol)
            || !atol.iter().all(|&a| positive(a))
            || !err_weight.iter().all(|&w| w == 0.0 || w == 1.0)
            || h.is_nan()
            || h < 0.0
        {
            return Err(BlobError::Invalid("solver state"));
        }
        Ok(Dopri5 {
            t,
            y,
            f,
            fsal,
            h,
            facold_beta,
            rtol,
            atol,
            err_weight,
            t_old,
            h_old,
            cont,
            f_old,
            k: [[0.0; N]; 7],
            y_new: [0.0; N],
            counters,
        })
    }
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
