"""Independent high-accuracy reference solution of the FullCar model.

Written from the model's specification only, never from the Rust sources
(the model that docs/MODEL.md sections 1-6 document): the nonlinear
seven-degree-of-freedom full car with a front stabilizer bar, the
square-wave road of section 4 or an external road, and the permanent-regime
statistics of section 6.

Accuracy strategy
-----------------
* The right-hand side is smooth except

  - at road edges (square wave) or where an external road value changes:
    these times are known in advance, the integration is restarted exactly
    there, so no step ever crosses one;
  - at every damper reversal ``u_dot_j = 0``, where ``sqrt(|u_dot_j|)`` has an
    infinite slope.  These are located as events (sign change of
    ``u_dot_j`` at the end of a step, root of the step's dense output), and
    the step that straddled the reversal is thrown away and recomputed with
    the reversal as its bound (the restarted step then never evaluates the
    right-hand side beyond the kink), then the integration restarts there.

* DOP853 (scipy) at rtol 1e-12, atol 1e-13 by default.
* Maxima of ``|x|`` over the statistics window come from the dense output of
  every step: the samples of the step plus every root of the velocity state
  inside it.
* ``int Z_s_ddot^2 dt`` is an extra quadrature state (switched on exactly at
  ``stats_t_start``, which is a restart point).

* The ISO 2631-1 W_k weighting of SPEC 1.8 (:func:`wk_state_space`), for the
  ride metrics: eight states scaled so that each has the size of the
  acceleration that drives it.

Public API: :func:`simulate`, :data:`DEFAULTS`, :func:`square_road_edges`,
:func:`square_road_value`, :func:`wk_state_space`, :func:`wk_gain`.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

CORNERS = ("fl", "fr", "rl", "rr")
POSITIONS = ("z_s", "phi", "theta", "z_u_fl", "z_u_fr", "z_u_rl", "z_u_rr")
VELOCITIES = ("dz_s", "dphi", "dtheta", "dz_u_fl", "dz_u_fr", "dz_u_rl", "dz_u_rr")
STATES = POSITIONS + VELOCITIES
STATS = ("z_s_max", "phi_max", "theta_max",
         "z_u_max_fl", "z_u_max_fr", "z_u_max_rl", "z_u_max_rr", "a_z_s_rms")

#: docs/MODEL.md section 5 defaults, by FMU name (angles in degrees).
DEFAULTS: dict[str, float] = {
    "m_s": 1500.0,
    "I_phi": 460.0,
    "I_theta": 2160.0,
    "m_u_front": 40.0,
    "m_u_rear": 40.0,
    "k_lin_front": 23500.0,
    "k_lin_rear": 23800.0,
    "k_nl_front": 2.35e6,
    "k_nl_rear": 2.38e6,
    "c_lin_front": 700.0,
    "c_lin_rear": 700.0,
    "c_nl_front": 400.0,
    "c_nl_rear": 400.0,
    "c_asym_front": 200.0,
    "c_asym_rear": 200.0,
    "k_tire_front": 190000.0,
    "k_tire_rear": 190000.0,
    "a": 1.4,
    "b": 1.7,
    "s": 3.0,
    "k_bar_ref": 245000.0,
    "sigma": 1.0,
    "road_h": 0.08,
    "road_f": 9.67,
    "road_alpha": 0.0,
    "road_beta": 180.0,
    "stats_t_start": 10.0,
    "road_mode": 1,
}
# initial-state parameters z_s_0 ... dz_u_rr_0 (all 0 by default)
for _n in STATES:
    DEFAULTS[_n + "_0"] = 0.0

# corner geometry: roll sign rho (+1 left) and pitch lever lambda (-a front, +b rear)
_RHO = (1.0, -1.0, 1.0, -1.0)
_FRONT = (True, True, False, False)


def _merged_params(params):
    p = dict(DEFAULTS)
    if params:
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise KeyError(f"unknown parameter(s): {sorted(unknown)}")
        p.update(params)
    for key in ("m_s", "I_phi", "I_theta", "m_u_front", "m_u_rear", "s"):
        if not p[key] > 0:
            raise ValueError(f"{key} must be > 0")
    for ax in ("front", "rear"):
        if not p[f"c_lin_{ax}"] > abs(p[f"c_asym_{ax}"]):
            raise ValueError(f"c_lin_{ax} must exceed |c_asym_{ax}| (damper law not monotone)")
    return p


# ---------------------------------------------------------------------------
# ISO 2631-1 W_k weighting (SPEC 1.8)
# ---------------------------------------------------------------------------

#: SPEC 1.8: corner frequencies (Hz) and quality factors of the four sections
WK_F = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "f5": 2.37, "f6": 3.35}
WK_Q = {"Q1": 1.0 / math.sqrt(2.0), "Q4": 0.63, "Q5": 0.91, "Q6": 0.91}


def wk_sections():
    """The four sections of SPEC 1.8 as (numerator, denominator) polynomials in s
    (highest power first), exactly as printed: high pass, low pass, transition,
    upward step."""
    w = {k: 2.0 * math.pi * v for k, v in WK_F.items()}
    Q1, Q4, Q5, Q6 = WK_Q["Q1"], WK_Q["Q4"], WK_Q["Q5"], WK_Q["Q6"]
    return [
        ([1.0, 0.0, 0.0], [1.0, w["f1"] / Q1, w["f1"] ** 2]),
        ([w["f2"] ** 2], [1.0, w["f2"] / Q1, w["f2"] ** 2]),
        ([w["f4"] ** 2 / w["f3"], w["f4"] ** 2], [1.0, w["f4"] / Q4, w["f4"] ** 2]),
        ([1.0, w["f5"] / Q5, w["f5"] ** 2], [1.0, w["f6"] / Q6, w["f6"] ** 2]),
    ]


def wk_gain(f):
    """|W_k(j 2 pi f)| from the section polynomials of SPEC 1.8 (f in Hz)."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for num, den in wk_sections():
        h = h * np.polyval(num, s) / np.polyval(den, s)
    return np.abs(h)


def _wk_normalized_sections():
    """Each section in the normalized variable sigma = s / omega:
    (omega, 1/Q, n2, n1, n0) with H = (n2 sigma^2 + n1 sigma + n0) / (sigma^2 + sigma/Q + 1)."""
    w = {k: 2.0 * math.pi * v for k, v in WK_F.items()}
    r56 = w["f5"] / w["f6"]
    return [
        (w["f1"], 1.0 / WK_Q["Q1"], 1.0, 0.0, 0.0),
        (w["f2"], 1.0 / WK_Q["Q1"], 0.0, 0.0, 1.0),
        (w["f4"], 1.0 / WK_Q["Q4"], 0.0, w["f4"] / w["f3"], 1.0),
        (w["f6"], 1.0 / WK_Q["Q6"], 1.0, r56 / WK_Q["Q5"], r56 * r56),
    ]


def wk_state_space():
    """(A, B, C) of the eight-state realization the integrator uses, a_w = C x,
    x' = A x + B Z_s_ddot (no feedthrough: the weighting is strictly proper).

    Each section has the states p, q with p' = omega q, q' = omega (u - p - q/Q):
    p is u low-passed with unit DC gain and q = p' / omega, so every state has
    the size of the acceleration that drives it (a controllable canonical form
    of the whole filter would have states of size a / omega^k, far below any
    useful atol). The section's output is n0 p + n1 q + n2 (u - p - q/Q)."""
    A = np.zeros((8, 8))
    B = np.zeros(8)
    cx = np.zeros(8)  # the current section's input as cx . x + du * u
    du = 1.0
    for k, (w, iq, n2, n1, n0) in enumerate(_wk_normalized_sections()):
        i = 2 * k
        A[i, i + 1] += w
        A[i + 1, :] += w * cx
        B[i + 1] += w * du
        A[i + 1, i] -= w
        A[i + 1, i + 1] -= w * iq
        cx_out = n2 * cx
        cx_out[i] += n0 - n2
        cx_out[i + 1] += n1 - n2 * iq
        cx, du = cx_out, n2 * du
    assert du == 0.0
    return A, B, cx


# ---------------------------------------------------------------------------
# road
# ---------------------------------------------------------------------------

def _phase_deg(p):
    al, be = float(p["road_alpha"]), float(p["road_beta"])
    return (0.0, al, be, al + be)


def square_road_edges(params=None, t_end=20.0, t_start=0.0):
    """Sorted edge times in (t_start, t_end) of the square-wave road (all corners).

    sq(2 pi f t + psi) changes sign where 2 pi f t + psi = n pi, i.e.
    t = (n - psi/pi) / (2 f) = (n - psi_deg/180) / (2 f).
    """
    p = _merged_params(params)
    f = float(p["road_f"])
    if f <= 0:
        return np.zeros(0)
    edges = []
    for psi_deg in _phase_deg(p):
        c = psi_deg / 180.0
        n0 = math.floor(2.0 * f * t_start + c) - 1
        n1 = math.ceil(2.0 * f * t_end + c) + 1
        for n in range(n0, n1 + 1):
            t = (n - c) / (2.0 * f)
            if t_start < t < t_end:
                edges.append(t)
    edges.sort()
    out = []
    for t in edges:  # merge edges of different corners that coincide
        if not out or t - out[-1] > 1e-13 * max(1.0, abs(t)):
            out.append(t)
    return np.asarray(out)


def square_road_value(params, t):
    """Right-continuous square-wave road at time(s) t, shape (..., 4)."""
    p = _merged_params(params)
    h, f = float(p["road_h"]), float(p["road_f"])
    t = np.asarray(t, dtype=float)
    edges = square_road_edges(p, t_end=float(np.max(t)) + 1.0, t_start=min(0.0, float(np.min(t))) - 1.0)
    # evaluate in the middle of the edge interval that starts at or before t
    idx = np.searchsorted(edges, t, side="right")
    lo = np.where(idx > 0, edges[np.maximum(idx - 1, 0)], t - 1.0 / (4 * f))
    hi = np.where(idx < len(edges), edges[np.minimum(idx, len(edges) - 1)], t + 1.0 / (4 * f))
    tm = 0.5 * (lo + hi)
    out = np.empty(t.shape + (4,))
    for j, psi_deg in enumerate(_phase_deg(p)):
        out[..., j] = h * np.sign(np.sin(2 * np.pi * f * tm + np.deg2rad(psi_deg)))
    return out


def _square_segments(p, t_end):
    """[(t0, t1, road_value(4), road_slope(4))] with the road constant on each."""
    edges = square_road_edges(p, t_end)
    bounds = [0.0] + [float(e) for e in edges] + [float(t_end)]
    h, f = float(p["road_h"]), float(p["road_f"])
    phases = [math.radians(d) for d in _phase_deg(p)]
    segs = []
    for t0, t1 in zip(bounds[:-1], bounds[1:]):
        if t1 <= t0:
            continue
        tm = 0.5 * (t0 + t1)
        val = tuple(h * float(np.sign(math.sin(2 * math.pi * f * tm + ph))) for ph in phases)
        segs.append((t0, t1, val, (0.0, 0.0, 0.0, 0.0)))
    return segs


def _table_segments(table, t_end, name):
    """Segments of a piecewise-constant (optionally linear) 4-channel table.

    ``table`` is a dict with ``time`` (n,), ``values`` (n, 4) and optionally
    ``derivatives`` (n, 4): over [time[i], time[i+1]) the signal is
    values[i] + derivatives[i] * (t - time[i]) (the last row holds to t_end).
    A tuple (time, values[, derivatives]) or a constant 4-vector is accepted.
    """
    if table is None:
        return [(0.0, float(t_end), (0.0,) * 4, (0.0,) * 4)]
    if isinstance(table, dict):
        tt = np.asarray(table["time"], dtype=float)
        vv = np.asarray(table["values"], dtype=float)
        dd = table.get("derivatives")
    elif isinstance(table, (tuple, list)) and len(table) in (2, 3) and np.ndim(table[0]) == 1 \
            and np.ndim(table[1]) == 2:
        tt = np.asarray(table[0], dtype=float)
        vv = np.asarray(table[1], dtype=float)
        dd = table[2] if len(table) == 3 else None
    else:
        c = np.broadcast_to(np.asarray(table, dtype=float), (4,))
        return [(0.0, float(t_end), tuple(map(float, c)), (0.0,) * 4)]
    dd = np.zeros_like(vv) if dd is None else np.asarray(dd, dtype=float)
    if vv.shape != (len(tt), 4) or dd.shape != vv.shape:
        raise ValueError(f"{name}: values/derivatives must have shape (len(time), 4)")
    if len(tt) == 0 or tt[0] > 0.0 or np.any(np.diff(tt) <= 0):
        raise ValueError(f"{name}: time must start at <= 0 and increase strictly")
    segs = []
    n = len(tt)
    for i in range(n):
        t0 = max(float(tt[i]), 0.0)
        t1 = float(tt[i + 1]) if i + 1 < n else float(t_end)
        t1 = min(t1, float(t_end))
        if t1 <= t0:
            continue
        v0 = vv[i] + dd[i] * (t0 - tt[i])
        segs.append((t0, t1, tuple(map(float, v0)), tuple(map(float, dd[i]))))
    # merge consecutive segments with identical constant values (fewer restarts)
    merged = []
    for s in segs:
        if merged and merged[-1][3] == (0.0,) * 4 and s[3] == (0.0,) * 4 and merged[-1][2] == s[2]:
            merged[-1] = (merged[-1][0], s[1], s[2], s[3])
        else:
            merged.append(s)
    return merged


def _table_at(table, t):
    """Right-continuous value of a road / actuator table (see _table_segments) at times t: (4, n)."""
    t = np.asarray(t, dtype=float)
    if table is None:
        return np.zeros((4, t.size))
    if isinstance(table, dict):
        tt, vv, dd = table["time"], table["values"], table.get("derivatives")
    elif isinstance(table, (tuple, list)) and len(table) in (2, 3) and np.ndim(table[0]) == 1 \
            and np.ndim(table[1]) == 2:
        tt, vv, dd = table[0], table[1], (table[2] if len(table) == 3 else None)
    else:
        c = np.broadcast_to(np.asarray(table, dtype=float), (4,))
        return np.repeat(c[:, None], t.size, axis=1)
    tt = np.asarray(tt, dtype=float)
    vv = np.asarray(vv, dtype=float)
    dd = np.zeros_like(vv) if dd is None else np.asarray(dd, dtype=float)
    i = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 1)
    return (vv[i] + dd[i] * (t - tt[i])[:, None]).T.copy()


def _combine(segs_a, segs_b, extra_breaks):
    """Common refinement of two segment lists plus extra break points."""
    cuts = sorted({s[0] for s in segs_a} | {s[0] for s in segs_b}
                  | {float(b) for b in extra_breaks} | {segs_a[-1][1]})
    t_end = segs_a[-1][1]
    cuts = [c for c in cuts if 0.0 <= c <= t_end]
    out = []
    ia = ib = 0
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        if t1 <= t0:
            continue
        while segs_a[ia][1] <= t0:
            ia += 1
        while segs_b[ib][1] <= t0:
            ib += 1
        a, b = segs_a[ia], segs_b[ib]
        va = tuple(a[2][j] + a[3][j] * (t0 - a[0]) for j in range(4))
        vb = tuple(b[2][j] + b[3][j] * (t0 - b[0]) for j in range(4))
        out.append((t0, t1, va, a[3], vb, b[3]))
    return out


# ---------------------------------------------------------------------------
# right-hand side
# ---------------------------------------------------------------------------

class _Model:
    def __init__(self, p):
        self.m_s = float(p["m_s"])
        self.I_phi = float(p["I_phi"])
        self.I_theta = float(p["I_theta"])
        self.hs = 0.5 * float(p["s"])
        self.s = float(p["s"])
        self.k_bar = float(p["sigma"]) * float(p["k_bar_ref"])
        a, b = float(p["a"]), float(p["b"])
        self.lam = (-a, -a, b, b)
        ax = ["front" if fr else "rear" for fr in _FRONT]
        self.m_u = tuple(float(p[f"m_u_{x}"]) for x in ax)
        self.k_lin = tuple(float(p[f"k_lin_{x}"]) for x in ax)
        self.k_nl = tuple(float(p[f"k_nl_{x}"]) for x in ax)
        self.c_lin = tuple(float(p[f"c_lin_{x}"]) for x in ax)
        self.c_nl = tuple(float(p[f"c_nl_{x}"]) for x in ax)
        self.c_asym = tuple(float(p[f"c_asym_{x}"]) for x in ax)
        self.k_tire = tuple(float(p[f"k_tire_{x}"]) for x in ax)

    def corner_velocity(self, y):
        """u_dot_j for the four corners (suspension extension rate)."""
        y = y.tolist() if isinstance(y, np.ndarray) else y
        cth = math.cos(y[2])
        cph = math.cos(y[1])
        out = []
        for j in range(4):
            zd = y[7] + self.lam[j] * cth * y[9] + _RHO[j] * self.hs * cph * y[8]
            out.append(zd - y[10 + j])
        return out

    def forces(self, y, road, f_act):
        """Everything docs/MODEL.md sections 1-3 define, at one state (a list of floats)."""
        zs, ph, th = y[0], y[1], y[2]
        sth, cth = math.sin(th), math.cos(th)
        sph, cph = math.sin(ph), math.cos(ph)
        hs = self.hs
        P = [0.0] * 4
        Ft = [0.0] * 4
        u_l = [0.0] * 4
        for j in range(4):
            lam, rho = self.lam[j], _RHO[j]
            z = zs + lam * sth + rho * hs * sph
            zd = y[7] + lam * cth * y[9] + rho * hs * cph * y[8]
            u = z - y[3 + j]
            ud = zd - y[10 + j]
            aud = abs(ud)
            Fs = self.k_lin[j] * u + self.k_nl[j] * u * u * u
            Fc = self.c_lin[j] * ud - self.c_asym[j] * aud + self.c_nl[j] * math.copysign(math.sqrt(aud), ud)
            Ft[j] = self.k_tire[j] * (y[3 + j] - road[j])
            P[j] = Fs + Fc - f_act[j]
            u_l[j] = u
        M = -self.k_bar * (ph - (y[3] - y[4]) / self.s)
        a_zs = -(P[0] + P[1] + P[2] + P[3]) / self.m_s
        a_ph = (-hs * cph * (P[0] - P[1] + P[2] - P[3]) + M) / self.I_phi
        a_th = -cth * (self.lam[0] * P[0] + self.lam[1] * P[1] + self.lam[2] * P[2]
                       + self.lam[3] * P[3]) / self.I_theta
        B = (-M / self.s, M / self.s, 0.0, 0.0)
        a_u = [(P[j] - Ft[j] + B[j]) / self.m_u[j] for j in range(4)]
        return a_zs, a_ph, a_th, a_u, M, Ft, u_l

    def make_rhs(self, t0, road0, droad, fa0, dfa, quad_on):
        """Right-hand side for one segment (road and actuator forces constant or
        linear in t): the same equations as :meth:`forces`, unrolled for speed
        (test_reference checks that both agree)."""
        sqrt, copysign, sin, cos = math.sqrt, math.copysign, math.sin, math.cos
        m_s, I_phi, I_theta, hs, s, k_bar = self.m_s, self.I_phi, self.I_theta, self.hs, self.s, self.k_bar
        lf, _, lr, _ = self.lam
        mu1, mu2, mu3, mu4 = self.m_u
        kl1, kl2, kl3, kl4 = self.k_lin
        kn1, kn2, kn3, kn4 = self.k_nl
        cl1, cl2, cl3, cl4 = self.c_lin
        cn1, cn2, cn3, cn4 = self.c_nl
        ca1, ca2, ca3, ca4 = self.c_asym
        kt1, kt2, kt3, kt4 = self.k_tire
        r1, r2, r3, r4 = road0
        dr1, dr2, dr3, dr4 = droad
        f1, f2, f3, f4 = fa0
        df1, df2, df3, df4 = dfa
        asarray = np.array

        def rhs(t, y):
            zs, ph, th, zu1, zu2, zu3, zu4, vs, vph, vth, vu1, vu2, vu3, vu4 = y.tolist()[:14]
            dt = t - t0
            sth, cth, sph, cph = sin(th), cos(th), sin(ph), cos(ph)
            zf = zs + lf * sth
            zr = zs + lr * sth
            rs = hs * sph
            vf = vs + lf * cth * vth
            vr = vs + lr * cth * vth
            rv = hs * cph * vph
            u1 = zf + rs - zu1
            u2 = zf - rs - zu2
            u3 = zr + rs - zu3
            u4 = zr - rs - zu4
            w1 = vf + rv - vu1
            w2 = vf - rv - vu2
            w3 = vr + rv - vu3
            w4 = vr - rv - vu4
            a1, a2, a3, a4 = abs(w1), abs(w2), abs(w3), abs(w4)
            P1 = kl1 * u1 + kn1 * u1 * u1 * u1 + cl1 * w1 - ca1 * a1 + cn1 * copysign(sqrt(a1), w1) - (f1 + df1 * dt)
            P2 = kl2 * u2 + kn2 * u2 * u2 * u2 + cl2 * w2 - ca2 * a2 + cn2 * copysign(sqrt(a2), w2) - (f2 + df2 * dt)
            P3 = kl3 * u3 + kn3 * u3 * u3 * u3 + cl3 * w3 - ca3 * a3 + cn3 * copysign(sqrt(a3), w3) - (f3 + df3 * dt)
            P4 = kl4 * u4 + kn4 * u4 * u4 * u4 + cl4 * w4 - ca4 * a4 + cn4 * copysign(sqrt(a4), w4) - (f4 + df4 * dt)
            M = -k_bar * (ph - (zu1 - zu2) / s)
            a_zs = -(P1 + P2 + P3 + P4) / m_s
            a_ph = (-hs * cph * (P1 - P2 + P3 - P4) + M) / I_phi
            a_th = -cth * (lf * P1 + lf * P2 + lr * P3 + lr * P4) / I_theta
            Ms = M / s
            return asarray((vs, vph, vth, vu1, vu2, vu3, vu4, a_zs, a_ph, a_th,
                            (P1 - kt1 * (zu1 - (r1 + dr1 * dt)) - Ms) / mu1,
                            (P2 - kt2 * (zu2 - (r2 + dr2 * dt)) + Ms) / mu2,
                            (P3 - kt3 * (zu3 - (r3 + dr3 * dt))) / mu3,
                            (P4 - kt4 * (zu4 - (r4 + dr4 * dt))) / mu4,
                            a_zs * a_zs if quad_on else 0.0))
        return rhs


# ---------------------------------------------------------------------------
# statistics helpers
# ---------------------------------------------------------------------------

_NSAMP = 6


def _interval_max(sol, ta, tb):
    """max |x| over [ta, tb] for the 7 positions, from one step's dense output."""
    ts = np.linspace(ta, tb, _NSAMP) if tb > ta else np.array([ta])
    Y = sol(ts)
    m = np.max(np.abs(Y[0:7]), axis=1)
    if tb > ta:
        V = Y[7:14]
        for i in range(7):
            v = V[i]
            for k in np.nonzero(v[:-1] * v[1:] < 0.0)[0]:
                tr = brentq(lambda t: sol(t)[7 + i], ts[k], ts[k + 1], xtol=1e-15, rtol=1e-15)
                m[i] = max(m[i], abs(sol(tr)[i]))
    return m


# ---------------------------------------------------------------------------
# main entry point
# ---------------------------------------------------------------------------

def _initial_state(p, y0):
    if y0 is None:
        return np.array([float(p[n + "_0"]) for n in STATES])
    if isinstance(y0, dict):
        out = np.array([float(p[n + "_0"]) for n in STATES])
        for k, v in y0.items():
            name = k[:-2] if k.endswith("_0") else k
            out[STATES.index(name)] = float(v)
        return out
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (14,):
        raise ValueError("y0 must have 14 entries (positions then velocities)")
    return y0.copy()


def simulate(params: dict | None = None, t_end: float = 20.0, t_out=None, y0=None, road=None,
             f_act=None, rtol: float = 1e-12, atol: float = 1e-13, redo_events: bool = True,
             max_step: float = np.inf) -> dict:
    """High-accuracy solution of the model of docs/MODEL.md sections 1-6.

    params   FMU parameter names -> values (docs/MODEL.md section 5 defaults otherwise);
             ``road_mode`` 1 = square wave, 0 = external road ``road``.
    t_out    output times (default: 0, 1 ms, ..., t_end).
    y0       initial state: dict by FMU name (``z_s`` or ``z_s_0``) or 14 values;
             default from the ``*_0`` parameters (0).
    road     external road for road_mode 0 (implies road_mode 0 when given):
             {"time": (n,), "values": (n,4)[, "derivatives": (n,4)]}: values held
             (or extrapolated linearly) from time[i] to time[i+1]; zero road if None.
    f_act    actuator forces, same format as ``road`` or a constant 4-vector.

    Returns a dict: ``time``; every state by FMU name; ``road_*``, ``defl_*``,
    ``f_tire_*``, ``m_bar``, ``a_z_s``, ``a_phi``, ``a_theta`` (values after a
    jump); the statistics of docs/MODEL.md section 6 at t_end as floats under their FMU
    names and as histories at t_out in ``stats_history``; ``info``.
    """
    wall0 = _time.perf_counter()
    p = _merged_params(params)
    if road is not None:
        p["road_mode"] = 0
    model = _Model(p)
    t_end = float(t_end)
    if t_out is None:
        n = int(round(t_end / 1e-3))
        t_out = np.arange(n + 1) * 1e-3
    t_out = np.asarray(t_out, dtype=float)
    if np.any(np.diff(t_out) < 0) or (t_out.size and (t_out[0] < 0 or t_out[-1] > t_end * (1 + 1e-15))):
        raise ValueError("t_out must be sorted and inside [0, t_end]")
    t_out = np.minimum(t_out, t_end)
    ts_start = float(p["stats_t_start"])

    if int(p["road_mode"]) == 1:
        road_segs = _square_segments(p, t_end)
    else:
        road_segs = _table_segments(road, t_end, "road")
    fa_segs = _table_segments(f_act, t_end, "f_act")
    breaks = [ts_start] if 0.0 < ts_start < t_end else []
    segs = _combine(road_segs, fa_segs, breaks)

    y = np.concatenate([_initial_state(p, y0), [0.0]])
    nout = len(t_out)
    Yout = np.full((15, nout), np.nan)
    road_out = np.zeros((4, nout))  # filled after the integration (right-continuous)
    fa_out = np.zeros((4, nout))
    stats_hist = np.zeros((8, nout))
    run_max = None  # running max over the window (7,)
    iout = 0
    n_steps = n_events = n_redo = 0
    first_hint: dict = {}

    def emit_outputs(sol, t_lo, t_hi, last_step_of_seg):
        """Fill outputs with t_lo <= t_out <= t_hi (t_out < t_hi unless last)."""
        nonlocal iout
        while iout < nout and (t_out[iout] < t_hi or (last_step_of_seg and t_out[iout] <= t_hi)):
            if t_out[iout] < t_lo:  # cannot happen except rounding at a segment start
                t_q = t_lo
            else:
                t_q = t_out[iout]
            Yout[:, iout] = sol(t_q)
            if t_q >= ts_start:
                lo = max(t_lo, ts_start)
                m = _interval_max(sol, lo, t_q)
                stats_hist[0:7, iout] = m if run_max is None else np.maximum(run_max, m)
                T = t_q - ts_start
                stats_hist[7, iout] = math.sqrt(max(Yout[14, iout], 0.0) / T) if T > 0 else 0.0
            iout += 1

    for seg in segs:
        t0, t1, r0, dr, f0, df = seg
        quad_on = t0 >= ts_start
        rhs = model.make_rhs(t0, r0, dr, f0, df, quad_on)
        t = t0
        # reference sign of u_dot per corner (None while |u_dot| is ~0)
        ud0 = model.corner_velocity(y)
        sgn = [None if abs(v) < 1e-14 else (v > 0) for v in ud0]
        kind = "edge"  # what the integration restarts at: a segment start or a reversal
        while t < t1:
            # scipy's step-size controller assumes smooth solutions and shrinks a
            # too-large first step slowly at a sqrt singularity: start from the
            # first step that was accepted after the previous restart of this kind
            h0 = first_hint.get(kind)
            h0 = None if h0 is None else min(2.0 * h0, t1 - t)
            solver = DOP853(rhs, t, y, t1, rtol=rtol, atol=atol, max_step=max_step, first_step=h0)
            restart = False
            first = True
            while solver.status == "running":
                t_old, y_old = solver.t, solver.y.copy()
                solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"reference integration failed at t={t_old}: {solver.message}")
                n_steps += 1
                if first:
                    first = False
                    first_hint[kind] = solver.t - t_old
                y_new = solver.y
                ud = model.corner_velocity(y_new)
                crossed = [j for j in range(4) if sgn[j] is not None and ud[j] != 0.0 and (ud[j] > 0) != sgn[j]]
                for j in range(4):
                    if sgn[j] is None and abs(ud[j]) >= 1e-14:
                        sgn[j] = ud[j] > 0
                if crossed:
                    sol = solver.dense_output()
                    roots = []
                    for j in crossed:
                        g = lambda tt, j=j: model.corner_velocity(sol(tt))[j]
                        ga, gb = g(t_old), g(solver.t)
                        if ga == 0.0 or gb == 0.0 or (ga > 0) == (gb > 0):
                            continue
                        roots.append((brentq(g, t_old, solver.t, xtol=1e-16, rtol=1e-15, maxiter=200), j))
                    if roots:
                        t_ev = min(r[0] for r in roots)
                        flip = [j for (tr, j) in roots if tr - t_ev <= 1e-13]
                        n_events += 1
                        if redo_events and t_ev > t_old:
                            # recompute the straddling step with the reversal as bound
                            n_redo += 1
                            sub = DOP853(rhs, t_old, y_old, t_ev, rtol=rtol, atol=atol,
                                         first_step=min(t_ev - t_old, solver.t - t_old))
                            while sub.status == "running":
                                ta = sub.t
                                sub.step()
                                if sub.status == "failed":
                                    raise RuntimeError(f"reference redo failed at t={ta}")
                                n_steps += 1
                                sol_s = sub.dense_output()
                                emit_outputs(sol_s, ta, sub.t, False)
                                if sub.t >= ts_start and ta >= ts_start:
                                    m = _interval_max(sol_s, ta, sub.t)
                                    run_max = m if run_max is None else np.maximum(run_max, m)
                            y = sub.y.copy()
                        else:
                            emit_outputs(sol, t_old, t_ev, False)
                            if t_ev >= ts_start and t_old >= ts_start:
                                m = _interval_max(sol, t_old, t_ev)
                                run_max = m if run_max is None else np.maximum(run_max, m)
                            y = sol(t_ev)
                        t = t_ev
                        for j in flip:
                            sgn[j] = not sgn[j]
                        # any other corner whose reference is off after the redo: re-read
                        ud_ev = model.corner_velocity(y)
                        for j in range(4):
                            if j not in flip:
                                sgn[j] = None if abs(ud_ev[j]) < 1e-14 else (ud_ev[j] > 0)
                        restart = True
                        kind = "reversal"
                        break
                    # no bracketing root (tangency): accept the step, update the signs
                    for j in crossed:
                        sgn[j] = ud[j] > 0
                # accepted step [t_old, solver.t]
                last = solver.status == "finished"
                sol = solver.dense_output()
                emit_outputs(sol, t_old, solver.t, last and t1 >= t_end)
                if solver.t >= ts_start and t_old >= ts_start:
                    m = _interval_max(sol, t_old, solver.t)
                    run_max = m if run_max is None else np.maximum(run_max, m)
                elif solver.t >= ts_start:  # step that ends exactly on stats_t_start
                    m = np.abs(solver.y[0:7])
                    run_max = m if run_max is None else np.maximum(run_max, m)
                t = solver.t
                y = solver.y.copy()
            if not restart:
                t = t1
        if t0 < ts_start <= t1 and run_max is None and t1 == ts_start:
            run_max = np.abs(y[0:7])

    if iout < nout:  # outputs at exactly t_end when the last segment ended by an event
        Yout[:, iout:] = y[:, None]
        iout = nout

    # ---- assemble results -----------------------------------------------
    # the road (and actuator force) at each output time is right-continuous: an
    # edge or table row exactly at t_end also counts (the integration never
    # needs it, the outputs at t_end do)
    if nout:
        if int(p["road_mode"]) == 1:
            road_out = square_road_value(p, t_out).T.copy()
        else:
            road_out = _table_at(road, t_out)
        fa_out = _table_at(f_act, t_out)
    res: dict = {"time": t_out.copy()}
    for i, n in enumerate(STATES):
        res[n] = Yout[i].copy()
    res["a_z_s"] = np.empty(nout)
    res["a_phi"] = np.empty(nout)
    res["a_theta"] = np.empty(nout)
    res["m_bar"] = np.empty(nout)
    for j, c in enumerate(CORNERS):
        res["road_" + c] = road_out[j].copy()
        res["defl_" + c] = np.empty(nout)
        res["f_tire_" + c] = np.empty(nout)
    for k in range(nout):
        a_zs, a_ph, a_th, _, M, Ft, u = model.forces(Yout[:, k].tolist(), road_out[:, k].tolist(),
                                                     fa_out[:, k].tolist())
        res["a_z_s"][k], res["a_phi"][k], res["a_theta"][k], res["m_bar"][k] = a_zs, a_ph, a_th, M
        for j, c in enumerate(CORNERS):
            res["defl_" + c][k] = u[j]
            res["f_tire_" + c][k] = Ft[j]
    res["stats_history"] = {n: stats_hist[i].copy() for i, n in enumerate(STATS)}
    if t_end >= ts_start and run_max is not None:
        for i, n in enumerate(STATS[:7]):
            res[n] = float(run_max[i])
        T = t_end - ts_start
        res["a_z_s_rms"] = math.sqrt(max(y[14], 0.0) / T) if T > 0 else 0.0
    else:
        for n in STATS:
            res[n] = 0.0
    res["int_a_z_s_sq"] = float(y[14])
    res["final_state"] = {n: float(y[i]) for i, n in enumerate(STATES)}
    res["info"] = {"n_steps": n_steps, "n_events": n_events, "n_redo": n_redo,
                   "n_segments": len(segs), "wall_s": _time.perf_counter() - wall0,
                   "rtol": rtol, "atol": atol}
    return res


if __name__ == "__main__":  # quick look
    r = simulate()
    print(r["info"])
    print({n: r[n] for n in STATS})
