"""Independent high-accuracy reference solution of the FullCar model.

Written from the model's specification only, never from the Rust sources
(the model that docs/MODEL.md sections 1-6 document): the nonlinear
seven-degree-of-freedom full car with a front stabilizer bar, the
square-wave road of section 4 or an external road, and the permanent-regime
statistics of section 6; and, from SPEC 1.7 and 1.8, the unilateral tire
(``tire_contact = 1``) and the ride metrics (``ride_metrics=True``).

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
  - with ``tire_contact = 1``, at every lift-off and touchdown
    ``k_tire v_j = L0_j`` (SPEC 1.7), where the tire force
    ``min(k_tire v_j, L0_j)`` has a kink: located and restarted on exactly
    like a damper reversal. Besides a sign change at the step end, the
    dense output is searched at its samples and at the interior extrema of
    ``v_j`` (roots of its rate), so a flight or a touchdown that begins and
    ends inside one step is found too. At a road edge the contact state is
    simply re-read from the new road (a touchdown caused by an edge happens
    at the edge).

* DOP853 (scipy) at rtol 1e-12, atol 1e-13 by default.
* Maxima of ``|x|`` over the statistics window come from the dense output of
  every step: the samples of the step plus every root of the velocity state
  inside it.
* ``int Z_s_ddot^2 dt`` is an extra quadrature state (switched on exactly at
  ``stats_t_start``, which is a restart point).
* SPEC 1.7 statistics: ``tire_load_min_*`` is the min of ``L0_j - F_t,j``
  over the window, i.e. a max of ``v_j``: step ends, the values just after
  each edge (a step start) and the interior maxima of ``v_j`` from the dense
  output; ``airborne_time_*`` adds up the steps (all bounded by events) in
  which the tire carries no load.
* SPEC 1.8 (``ride_metrics=True``): the ISO 2631-1 W_k filter is eight
  extra states driven by ``Z_s_ddot`` from t = 0 (:func:`wk_state_space`,
  scaled so that every state has the size of an acceleration and an atol
  in m/s2 makes sense for them), under the car's error control (the same
  rtol; atol ``wk_atol``, see :func:`simulate`); ``int a_w^2 dt`` and
  ``int F_t,j^2 dt`` are quadratures switched on at ``stats_t_start``;
  ``defl_max_*`` comes from the dense output like the position maxima (its
  interior extrema are damper reversals, on which the integration stops
  anyway).
* With ``tire_contact = 0`` and ``ride_metrics=False`` (the defaults here)
  the integration is the one of the paper model, step for step: the
  extension does not perturb it.

Public API: :func:`simulate`, :data:`DEFAULTS`, :func:`square_road_edges`,
:func:`square_road_value`, :func:`static_wheel_loads`, :func:`wk_state_space`,
:func:`wk_gain`.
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
#: SPEC 1.7 window statistics, computed in both contact modes
CONTACT_STATS = tuple(f"tire_load_min_{c}" for c in CORNERS) \
    + tuple(f"airborne_time_{c}" for c in CORNERS)
#: SPEC 1.8 ride metrics (0 unless simulate(..., ride_metrics=True), as in the FMU)
RIDE_STATS = ("a_z_s_wrms",) + tuple(f"f_tire_dyn_rms_{c}" for c in CORNERS) \
    + tuple(f"defl_max_{c}" for c in CORNERS)
NEW_STATS = CONTACT_STATS + RIDE_STATS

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
    # SPEC 1.7: 0 linear tire (the paper's), 1 unilateral; gravity for the static loads
    "tire_contact": 0,
    "g": 9.81,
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
    if p["tire_contact"] not in (0, 1):
        raise ValueError("tire_contact must be 0 (linear tire) or 1 (unilateral)")
    if not (math.isfinite(float(p["g"])) and float(p["g"]) > 0):
        raise ValueError("g must be finite and > 0")
    return p


def static_wheel_loads(params=None):
    """L0_j (fl, fr, rl, rr) of SPEC 1.7: the static vertical load of each tire,
    gravity on the axle's share of the body plus the wheel."""
    p = _merged_params(params)
    g, m_s, a, b = float(p["g"]), float(p["m_s"]), float(p["a"]), float(p["b"])
    front = g * (m_s * b / (2.0 * (a + b)) + float(p["m_u_front"]))
    rear = g * (m_s * a / (2.0 * (a + b)) + float(p["m_u_rear"]))
    return (front, front, rear, rear)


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
        self.contact = int(p["tire_contact"])
        self.L0 = static_wheel_loads(p)

    def tire_gap(self, y, road):
        """k_tire v_j - L0_j (N): > 0 where the unilateral tire of SPEC 1.7
        carries no load; its zeros are the lift-offs and touchdowns."""
        return [self.k_tire[j] * (float(y[3 + j]) - road[j]) - self.L0[j] for j in range(4)]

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
        """Everything docs/MODEL.md sections 1-3 define, at one state (a list of floats);
        the tire force is min(k_tire v_j, L0_j) with tire_contact = 1 (SPEC 1.7)."""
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
            if self.contact and Ft[j] > self.L0[j]:  # SPEC 1.7: the tire cannot pull
                Ft[j] = self.L0[j]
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

    def make_rhs_ext(self, t0, road0, droad, fa0, dfa, quad_on, ride):
        """Right-hand side with the extensions of SPEC 1.7 and 1.8, for one
        segment: the same car as :meth:`make_rhs` (kept apart, so that the
        paper model's integration is not touched), the tire force
        min(k_tire v_j, L0_j) with tire_contact = 1 and, with ``ride``, the
        W_k filter of :func:`wk_state_space` (states 15-22, driven by Z_s_ddot),
        and the quadratures of a_w^2 (23) and F_t,j^2 (24-27), on in the window.
        test_reference checks it against :meth:`forces` and wk_state_space."""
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
        L1, L2, L3, L4 = self.L0
        contact = bool(self.contact)
        r1, r2, r3, r4 = road0
        dr1, dr2, dr3, dr4 = droad
        f1, f2, f3, f4 = fa0
        df1, df2, df3, df4 = dfa
        (w1, iq1, _, _, _), (w2, iq2, _, _, _), (w3, iq3, _, n13, _), (w4, iq4, _, n14, n04) = \
            _wk_normalized_sections()
        asarray = np.array
        on = 1.0 if quad_on else 0.0

        def rhs(t, y):
            yl = y.tolist()
            zs, ph, th, zu1, zu2, zu3, zu4, vs, vph, vth, vu1, vu2, vu3, vu4 = yl[:14]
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
            w_1 = vf + rv - vu1
            w_2 = vf - rv - vu2
            w_3 = vr + rv - vu3
            w_4 = vr - rv - vu4
            a1, a2, a3, a4 = abs(w_1), abs(w_2), abs(w_3), abs(w_4)
            P1 = kl1 * u1 + kn1 * u1 * u1 * u1 + cl1 * w_1 - ca1 * a1 + cn1 * copysign(sqrt(a1), w_1) - (f1 + df1 * dt)
            P2 = kl2 * u2 + kn2 * u2 * u2 * u2 + cl2 * w_2 - ca2 * a2 + cn2 * copysign(sqrt(a2), w_2) - (f2 + df2 * dt)
            P3 = kl3 * u3 + kn3 * u3 * u3 * u3 + cl3 * w_3 - ca3 * a3 + cn3 * copysign(sqrt(a3), w_3) - (f3 + df3 * dt)
            P4 = kl4 * u4 + kn4 * u4 * u4 * u4 + cl4 * w_4 - ca4 * a4 + cn4 * copysign(sqrt(a4), w_4) - (f4 + df4 * dt)
            F1 = kt1 * (zu1 - (r1 + dr1 * dt))
            F2 = kt2 * (zu2 - (r2 + dr2 * dt))
            F3 = kt3 * (zu3 - (r3 + dr3 * dt))
            F4 = kt4 * (zu4 - (r4 + dr4 * dt))
            if contact:
                F1 = L1 if F1 > L1 else F1
                F2 = L2 if F2 > L2 else F2
                F3 = L3 if F3 > L3 else F3
                F4 = L4 if F4 > L4 else F4
            M = -k_bar * (ph - (zu1 - zu2) / s)
            a_zs = -(P1 + P2 + P3 + P4) / m_s
            a_ph = (-hs * cph * (P1 - P2 + P3 - P4) + M) / I_phi
            a_th = -cth * (lf * P1 + lf * P2 + lr * P3 + lr * P4) / I_theta
            Ms = M / s
            out = [vs, vph, vth, vu1, vu2, vu3, vu4, a_zs, a_ph, a_th,
                   (P1 - F1 - Ms) / mu1, (P2 - F2 + Ms) / mu2, (P3 - F3) / mu3, (P4 - F4) / mu4,
                   a_zs * a_zs * on]
            if ride:
                x1, x2, x3, x4, x5, x6, x7, x8 = yl[15:23]
                e1 = a_zs - x1 - iq1 * x2        # high pass output
                e3 = x5 + n13 * x6               # transition output (its input is x3)
                e4 = e3 - x7 - iq4 * x8
                aw = n04 * x7 + n14 * x8 + e4    # upward step output: a_w
                out += [w1 * x2, w1 * e1,
                        w2 * x4, w2 * (e1 - x3 - iq2 * x4),
                        w3 * x6, w3 * (x3 - x5 - iq3 * x6),
                        w4 * x8, w4 * e4,
                        aw * aw * on, F1 * F1 * on, F2 * F2 * on, F3 * F3 * on, F4 * F4 * on]
            return asarray(out)
        return rhs


# ---------------------------------------------------------------------------
# statistics helpers
# ---------------------------------------------------------------------------

_NSAMP = 6


def _interval_max(sol, ta, tb, pre=None):
    """max |x| over [ta, tb] for the 7 positions, from one step's dense output
    (``pre``: :func:`_step_points` of the same interval, whose samples it shares)."""
    if pre is None:
        ts = np.linspace(ta, tb, _NSAMP) if tb > ta else np.array([ta])
        Y = sol(ts)
    else:
        ts, Y = pre[0], pre[1]
    m = np.max(np.abs(Y[0:7]), axis=1)
    if tb > ta:
        V = Y[7:14]
        for i in range(7):
            v = V[i]
            for k in np.nonzero(v[:-1] * v[1:] < 0.0)[0]:
                tr = brentq(lambda t: sol(t)[7 + i], ts[k], ts[k + 1], xtol=1e-15, rtol=1e-15)
                m[i] = max(m[i], abs(sol(tr)[i]))
    return m


class _SegmentRoad:
    """The road of one segment, z_road,j(t) = r_j + dr_j (t - t0)."""

    def __init__(self, t0, r, dr):
        self.t0 = float(t0)
        self.r = np.asarray(r, dtype=float)
        self.dr = np.asarray(dr, dtype=float)

    def at(self, t):
        return self.r[:, None] + self.dr[:, None] * (np.asarray(t, dtype=float) - self.t0)

    def scalar(self, t, j):
        return self.r[j] + self.dr[j] * (t - self.t0)


def _v_points(sol, ts, Y, road, minima):
    """Per corner (times, v_j) at the samples ``ts`` of one step's dense output
    and at every interior maximum (and with ``minima`` minimum) of
    v_j = Z_u,j - z_road,j (a root of its rate between two samples), sorted in
    time: where v_j, hence the tire force, is largest or smallest in the step."""
    V = Y[3:7] - road.at(ts)
    if len(ts) < 2:
        return [(ts, V[j]) for j in range(4)]
    Vd = Y[10:14] - road.dr[:, None]
    a, b = Vd[:, :-1], Vd[:, 1:]
    turns = (a * b < 0.0) if minima else ((a > 0.0) & (b < 0.0))
    out = [(ts, V[j]) for j in range(4)]
    for j, k in zip(*np.nonzero(turns)):
        dr = road.dr[j]
        tr = brentq(lambda t: sol(t)[10 + j] - dr, ts[k], ts[k + 1], xtol=1e-15, rtol=1e-15)
        tt, vv = out[j]
        i = int(np.searchsorted(tt, tr))
        out[j] = (np.insert(tt, i, tr), np.insert(vv, i, sol(tr)[3 + j] - road.scalar(tr, j)))
    return out


def _step_points(sol, ta, tb, road, minima=False):
    """(samples, states there, :func:`_v_points`) of [ta, tb] of one step. The
    minima of v_j matter only to find a touchdown inside a flight."""
    ts = np.linspace(ta, tb, _NSAMP) if tb > ta else np.array([ta])
    Y = sol(ts)
    return ts, Y, _v_points(sol, ts, Y, road, minima)


def _tire_crossings(model, sol, pts, ref, road):
    """First lift-off or touchdown of each corner inside one step (SPEC 1.7).

    ``ref[j]`` is the contact state the step began with (True = airborne,
    k_tire v_j > L0_j; None = undecided). The gap k v_j - L0_j is checked at
    every point of :func:`_v_points` after the step start: a sign change at the
    step end, and also a short flight (or contact) that begins and ends inside
    the step, which shows at the extremum of v_j between. Returns
    ([(t_root, 4 + j)], [j whose reference disagrees already at the start]):
    the second list is a state that a restart misjudged by a rounding error
    (the right-hand side is min(k v, L0) itself, so nothing was integrated
    wrongly); it is re-read without an event."""
    roots, reread = [], []
    for j in range(4):
        if ref[j] is None:
            continue
        tt, vv = pts[j]
        k, L = model.k_tire[j], model.L0[j]
        g = k * vv - L
        thr = 1e-14 * k
        last = None  # the latest point on the reference side
        for i in range(len(tt)):
            if g[i] != 0.0 and (g[i] > 0) == ref[j]:
                last = i
            elif i > 0 and abs(g[i]) >= thr:  # clearly on the other side
                if last is None:
                    reread.append(j)
                else:
                    G = lambda t, j=j, k=k, L=L: k * (sol(t)[3 + j] - road.scalar(t, j)) - L
                    roots.append((brentq(G, tt[last], tt[i], xtol=1e-16, rtol=1e-15, maxiter=200), 4 + j))
                break
    return roots, reread


class _Window:
    """Running window statistics of SPEC 1.7 and 1.8 that come from the dense
    output: max v_j (hence the min tire load), the time airborne, max |u_j|.

    A step is either wholly inside the window or wholly before it
    (stats_t_start is a restart point); its contact state does not change
    inside it (every lift-off and touchdown is a step bound)."""

    def __init__(self, model, ride):
        self.model = model
        self.ride = ride
        self.vmax = None   # (4,) max of v_j over the window so far
        self.umax = None   # (4,) max |u_j| (ride metrics only)
        self.air = np.zeros(4)

    def interval(self, sol, ta, tb, road, pre=None):
        """(vmax, umax, airborne duration) of [ta, tb] of one step; ``pre`` is
        :func:`_step_points` of the same interval when the caller has it."""
        ts, Y, pts = _step_points(sol, ta, tb, road) if pre is None else pre
        vmax = np.array([np.max(vv) for _, vv in pts])
        air = np.zeros(4)
        if self.model.contact and tb > ta:
            for j, (_, vv) in enumerate(pts):
                g = self.model.k_tire[j] * vv - self.model.L0[j]
                if g[np.argmax(np.abs(g))] > 0.0:
                    air[j] = tb - ta
        umax = None
        if self.ride:
            m = self.model
            sth, cth, sph, cph = np.sin(Y[2]), np.cos(Y[2]), np.sin(Y[1]), np.cos(Y[1])
            umax = np.zeros(4)
            for j in range(4):
                u = Y[0] + m.lam[j] * sth + _RHO[j] * m.hs * sph - Y[3 + j]
                umax[j] = np.max(np.abs(u))
                if tb > ta:
                    ud = Y[7] + m.lam[j] * cth * Y[9] + _RHO[j] * m.hs * cph * Y[8] - Y[10 + j]
                    for k in np.nonzero(ud[:-1] * ud[1:] < 0.0)[0]:
                        tr = brentq(lambda t: m.corner_velocity(sol(t))[j], ts[k], ts[k + 1],
                                    xtol=1e-15, rtol=1e-15)
                        yr = sol(tr)
                        ur = yr[0] + m.lam[j] * math.sin(yr[2]) + _RHO[j] * m.hs * math.sin(yr[1]) - yr[3 + j]
                        umax[j] = max(umax[j], abs(ur))
        return vmax, umax, air

    def add(self, sol, ta, tb, road, pre=None):
        vmax, umax, air = self.interval(sol, ta, tb, road, pre)
        self.vmax = vmax if self.vmax is None else np.maximum(self.vmax, vmax)
        if self.ride:
            self.umax = umax if self.umax is None else np.maximum(self.umax, umax)
        self.air += air

    def add_point(self, y, road_vals):
        """The window opens at the last instant of the run (no step inside it)."""
        m = self.model
        v = np.array([y[3 + j] - road_vals[j] for j in range(4)])
        self.vmax = v if self.vmax is None else np.maximum(self.vmax, v)
        if self.ride:
            u = np.array([abs(y[0] + m.lam[j] * math.sin(y[2]) + _RHO[j] * m.hs * math.sin(y[1]) - y[3 + j])
                          for j in range(4)])
            self.umax = u if self.umax is None else np.maximum(self.umax, u)

    def so_far(self, sol, ta, tq, road):
        """(vmax, umax, air) over the window up to tq inside the step [ta, ...]."""
        vmax, umax, air = self.interval(sol, ta, tq, road)
        if self.vmax is not None:
            vmax = np.maximum(self.vmax, vmax)
            if self.ride:
                umax = np.maximum(self.umax, umax)
        return vmax, umax, self.air + air

    def tire_load_min(self, vmax):
        """min over the window of L0_j - F_t,j: F_t grows with v_j (SPEC 1.7)."""
        m = self.model
        out = np.empty(4)
        for j in range(4):
            ft = m.k_tire[j] * vmax[j]
            if m.contact and ft > m.L0[j]:
                ft = m.L0[j]
            out[j] = m.L0[j] - ft
        return out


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
             max_step: float = np.inf, ride_metrics: bool = False, wk_atol: float = 1e-10) -> dict:
    """High-accuracy solution of the model of docs/MODEL.md sections 1-6 and SPEC 1.7-1.8.

    params   FMU parameter names -> values (docs/MODEL.md section 5 defaults otherwise);
             ``road_mode`` 1 = square wave, 0 = external road ``road``;
             ``tire_contact`` 0 linear tire, 1 unilateral (SPEC 1.7), ``g``.
    t_out    output times (default: 0, 1 ms, ..., t_end).
    y0       initial state: dict by FMU name (``z_s`` or ``z_s_0``) or 14 values;
             default from the ``*_0`` parameters (0).
    road     external road for road_mode 0 (implies road_mode 0 when given):
             {"time": (n,), "values": (n,4)[, "derivatives": (n,4)]}: values held
             (or extrapolated linearly) from time[i] to time[i+1]; zero road if None.
    f_act    actuator forces, same format as ``road`` or a constant 4-vector.
    ride_metrics  integrate the W_k filter and the ride-metric quadratures of
             SPEC 1.8. The FMU's Boolean parameter of that name defaults to true;
             here it is off unless asked for, so that the runs of the paper
             model keep their cost and their results to the last bit (the
             extra states take part in the error control and change the steps).
             Off, the three ride metrics read 0, as in the FMU.
    wk_atol  atol of the eight W_k states (m/s2; rtol is the car's). With the
             car's 1e-13 the 100 Hz low pass resolves its own transient after
             every damper kink to that level and the run costs 1.7 times as
             many steps; at 1e-10 a_z_s_wrms moves by < 1e-11 relative
             (test_reference checks its convergence) and the car not at all.

    Returns a dict: ``time``; every state by FMU name; ``road_*``, ``defl_*``,
    ``f_tire_*``, ``tire_load_*``, ``m_bar``, ``a_z_s``, ``a_phi``, ``a_theta``
    (values after a jump), ``a_z_s_w`` (the W_k weighted Z_s_ddot, with
    ride_metrics); the statistics of docs/MODEL.md section 6 and of SPEC 1.7-1.8
    at t_end as floats under their FMU names and as histories at t_out in
    ``stats_history``; ``info``.
    """
    wall0 = _time.perf_counter()
    p = _merged_params(params)
    if road is not None:
        p["road_mode"] = 0
    model = _Model(p)
    contact = bool(model.contact)
    ride = bool(ride_metrics)
    plain = not contact and not ride  # the paper model's integration, untouched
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

    # states: 14 of the car, int a_z_s^2; with ride metrics the W_k filter (8),
    # int a_w^2 and int F_t,j^2 (4)
    n_state = 28 if ride else 15
    y = np.concatenate([_initial_state(p, y0), np.zeros(n_state - 14)])
    atol_y = atol
    if ride:
        atol_y = np.full(n_state, float(atol))
        atol_y[15:23] = float(wk_atol)
    nout = len(t_out)
    Yout = np.full((n_state, nout), np.nan)
    road_out = np.zeros((4, nout))  # filled after the integration (right-continuous)
    fa_out = np.zeros((4, nout))
    stats_hist = np.zeros((8, nout))
    new_hist = {n: np.zeros(nout) for n in NEW_STATS}
    run_max = None  # running max over the window (7,)
    window = _Window(model, ride)
    iout = 0
    n_steps = n_events = n_redo = n_contact = 0
    first_hint: dict = {}
    seg_road = None  # the current segment's road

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
                vmax, umax, air = window.so_far(sol, lo, t_q, seg_road)
                lmin = window.tire_load_min(vmax)
                for j, c in enumerate(CORNERS):
                    new_hist["tire_load_min_" + c][iout] = lmin[j]
                    new_hist["airborne_time_" + c][iout] = air[j]
                if ride:
                    new_hist["a_z_s_wrms"][iout] = math.sqrt(max(Yout[23, iout], 0.0) / T) if T > 0 else 0.0
                    for j, c in enumerate(CORNERS):
                        new_hist["f_tire_dyn_rms_" + c][iout] = \
                            math.sqrt(max(Yout[24 + j, iout], 0.0) / T) if T > 0 else 0.0
                        new_hist["defl_max_" + c][iout] = umax[j]
            iout += 1

    def accept_window(sol, ta, tb, pre=None):
        """An accepted step [ta, tb] (never straddling stats_t_start)."""
        nonlocal run_max
        if tb >= ts_start and ta >= ts_start:
            if pre is None:
                pre = _step_points(sol, ta, tb, seg_road)
            m = _interval_max(sol, ta, tb, pre)
            run_max = m if run_max is None else np.maximum(run_max, m)
            window.add(sol, ta, tb, seg_road, pre)

    def event_signs(t, y):
        """Reference signs of the kinks: u_dot_j (dampers), and with contact
        k v_j - L0_j (True = airborne); None while ~0."""
        ud = model.corner_velocity(y)
        sgn = [None if abs(v) < 1e-14 else (v > 0) for v in ud]
        tsg = None
        if contact:
            gap = model.tire_gap(y, [seg_road.scalar(t, j) for j in range(4)])
            tsg = [None if abs(gp) < 1e-14 * model.k_tire[j] else (gp > 0) for j, gp in enumerate(gap)]
        return sgn, tsg

    for seg in segs:
        t0, t1, r0, dr, f0, df = seg
        quad_on = t0 >= ts_start
        seg_road = _SegmentRoad(t0, r0, dr)
        if plain:
            rhs = model.make_rhs(t0, r0, dr, f0, df, quad_on)
        else:
            rhs = model.make_rhs_ext(t0, r0, dr, f0, df, quad_on, ride)
        t = t0
        # reference sign of u_dot per corner (None while |u_dot| is ~0), and of
        # the tire gap: re-read at every segment start (a touchdown caused by a
        # road edge happens at the edge)
        sgn, tsg = event_signs(t, y)
        kind = "edge"  # what the integration restarts at: a segment start, a reversal, a contact change
        while t < t1:
            # scipy's step-size controller assumes smooth solutions and shrinks a
            # too-large first step slowly at a sqrt singularity: start from the
            # first step that was accepted after the previous restart of this kind
            h0 = first_hint.get(kind)
            h0 = None if h0 is None else min(2.0 * h0, t1 - t)
            solver = DOP853(rhs, t, y, t1, rtol=rtol, atol=atol_y, max_step=max_step, first_step=h0)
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
                sol = None
                roots = []
                if crossed:
                    sol = solver.dense_output()
                    for j in crossed:
                        g = lambda tt, j=j: model.corner_velocity(sol(tt))[j]
                        ga, gb = g(t_old), g(solver.t)
                        if ga == 0.0 or gb == 0.0 or (ga > 0) == (gb > 0):
                            continue
                        roots.append((brentq(g, t_old, solver.t, xtol=1e-16, rtol=1e-15, maxiter=200), j))
                pre = None
                if contact:
                    if sol is None:
                        sol = solver.dense_output()
                    pre = _step_points(sol, t_old, solver.t, seg_road, minima=True)
                    t_roots, reread = _tire_crossings(model, sol, pre[2], tsg, seg_road)
                    roots += t_roots
                    for j in reread:
                        tsg[j] = not tsg[j]
                if roots:
                    t_ev = min(r[0] for r in roots)
                    flip = [j for (tr, j) in roots if tr - t_ev <= 1e-13]
                    n_events += 1
                    if any(j >= 4 for j in flip):
                        n_contact += 1
                    if redo_events and t_ev > t_old:
                        # recompute the straddling step with the event as bound
                        n_redo += 1
                        sub = DOP853(rhs, t_old, y_old, t_ev, rtol=rtol, atol=atol_y,
                                     first_step=min(t_ev - t_old, solver.t - t_old))
                        while sub.status == "running":
                            ta = sub.t
                            sub.step()
                            if sub.status == "failed":
                                raise RuntimeError(f"reference redo failed at t={ta}")
                            n_steps += 1
                            sol_s = sub.dense_output()
                            emit_outputs(sol_s, ta, sub.t, False)
                            accept_window(sol_s, ta, sub.t)
                        y = sub.y.copy()
                    else:
                        emit_outputs(sol, t_old, t_ev, False)
                        accept_window(sol, t_old, t_ev)
                        y = sol(t_ev)
                    t = t_ev
                    flip_d = [j for j in flip if j < 4]
                    flip_t = [j - 4 for j in flip if j >= 4]
                    for j in flip_d:
                        sgn[j] = not sgn[j]
                    # any other corner whose reference is off after the redo: re-read
                    ud_ev = model.corner_velocity(y)
                    for j in range(4):
                        if j not in flip_d:
                            sgn[j] = None if abs(ud_ev[j]) < 1e-14 else (ud_ev[j] > 0)
                    if contact:
                        for j in flip_t:
                            tsg[j] = not tsg[j]
                        _, tsg_ev = event_signs(t, y)
                        for j in range(4):
                            if j not in flip_t:
                                tsg[j] = tsg_ev[j]
                    restart = True
                    kind = "reversal" if flip_d else "contact"
                    break
                # no bracketing root (tangency): accept the step, update the signs
                for j in crossed:
                    sgn[j] = ud[j] > 0
                if contact:
                    _, tsg_end = event_signs(solver.t, y_new)
                    for j in range(4):
                        if tsg[j] is None:
                            tsg[j] = tsg_end[j]
                # accepted step [t_old, solver.t]
                last = solver.status == "finished"
                if sol is None:
                    sol = solver.dense_output()
                emit_outputs(sol, t_old, solver.t, last and t1 >= t_end)
                if solver.t >= ts_start and t_old >= ts_start:
                    accept_window(sol, t_old, solver.t, pre)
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
        res["tire_load_" + c] = np.empty(nout)
    for k in range(nout):
        a_zs, a_ph, a_th, _, M, Ft, u = model.forces(Yout[:, k].tolist(), road_out[:, k].tolist(),
                                                     fa_out[:, k].tolist())
        res["a_z_s"][k], res["a_phi"][k], res["a_theta"][k], res["m_bar"][k] = a_zs, a_ph, a_th, M
        for j, c in enumerate(CORNERS):
            res["defl_" + c][k] = u[j]
            res["f_tire_" + c][k] = Ft[j]
            res["tire_load_" + c][k] = model.L0[j] - Ft[j]
    if ride:
        _, _, C = wk_state_space()
        res["a_z_s_w"] = C @ Yout[15:23]
    res["stats_history"] = {n: stats_hist[i].copy() for i, n in enumerate(STATS)}
    res["stats_history"].update(new_hist)
    if t_end >= ts_start and run_max is not None:
        for i, n in enumerate(STATS[:7]):
            res[n] = float(run_max[i])
        T = t_end - ts_start
        res["a_z_s_rms"] = math.sqrt(max(y[14], 0.0) / T) if T > 0 else 0.0
    else:
        for n in STATS:
            res[n] = 0.0
    for n in NEW_STATS:
        res[n] = 0.0
    if t_end >= ts_start:
        if window.vmax is None:  # the window opens at t_end: the values at that instant
            window.add_point(y, road_out[:, -1] if nout else [seg_road.scalar(t_end, j) for j in range(4)])
        T = t_end - ts_start
        lmin = window.tire_load_min(window.vmax)
        for j, c in enumerate(CORNERS):
            res["tire_load_min_" + c] = float(lmin[j])
            res["airborne_time_" + c] = float(window.air[j])
        if ride:
            res["a_z_s_wrms"] = math.sqrt(max(y[23], 0.0) / T) if T > 0 else 0.0
            for j, c in enumerate(CORNERS):
                res["f_tire_dyn_rms_" + c] = math.sqrt(max(y[24 + j], 0.0) / T) if T > 0 else 0.0
                res["defl_max_" + c] = float(window.umax[j])
    res["int_a_z_s_sq"] = float(y[14])
    res["final_state"] = {n: float(y[i]) for i, n in enumerate(STATES)}
    res["info"] = {"n_steps": n_steps, "n_events": n_events, "n_redo": n_redo,
                   "n_contact_events": n_contact,
                   "n_segments": len(segs), "wall_s": _time.perf_counter() - wall0,
                   "rtol": rtol, "atol": atol, "ride_metrics": ride,
                   "wk_atol": float(wk_atol) if ride else None}
    return res


if __name__ == "__main__":  # quick look
    r = simulate()
    print(r["info"])
    print({n: r[n] for n in STATS})
