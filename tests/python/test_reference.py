"""Self-checks of the independent reference solution (tests/python/reference.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve

import reference as R

CORNERS = R.CORNERS


def max_pos_diff(r1, r2):
    return max(float(np.max(np.abs(r1[n] - r2[n]))) for n in R.POSITIONS)


# ---------------------------------------------------------------------------
# convergence
# ---------------------------------------------------------------------------

def test_convergence_default_20s(reference_run):
    """rtol 1e-11 vs 1e-12 over the default 20 s run differ by < 1e-9 in positions."""
    r12 = reference_run()
    r11 = reference_run(rtol=1e-11, atol=1e-12)
    d = max_pos_diff(r11, r12)
    print(f"max |pos(1e-11) - pos(1e-12)| = {d:.3e}; steps {r11['info']['n_steps']} / "
          f"{r12['info']['n_steps']}, reversals {r12['info']['n_events']}, "
          f"wall {r11['info']['wall_s']:.1f} s / {r12['info']['wall_s']:.1f} s")
    assert d < 1e-9
    for n in R.STATS:
        assert abs(r11[n] - r12[n]) <= 1e-9 * max(1.0, abs(r12[n])), n
    assert r12["info"]["wall_s"] < 60.0


def test_convergence_asymmetric_road():
    """Same check with all four corners out of phase and a stiffer bar."""
    p = {"sigma": 2.0, "road_alpha": 90.0, "road_beta": 45.0}
    r12 = R.simulate(p, t_end=5.0)
    r11 = R.simulate(p, t_end=5.0, rtol=1e-11, atol=1e-12)
    d = max_pos_diff(r11, r12)
    print(f"asymmetric: max pos diff {d:.3e}, reversals {r12['info']['n_events']}")
    assert d < 1e-9
    assert r12["info"]["n_events"] > 4 * 2 * 5 * 9  # every corner reverses about twice a period


def test_independent_plain_integrator():
    """A plain solve_ivp (LSODA, no reversal handling, restarts only at road edges)
    at tight tolerance agrees with the reference to a few 1e-8: a cross-check
    that does not share the event machinery."""
    from scipy.integrate import solve_ivp
    p = dict(R.DEFAULTS)
    p.update({"road_alpha": 30.0, "road_beta": 100.0, "sigma": 0.5})
    t_end = 1.0
    t_out = np.linspace(0.0, t_end, 101)
    ref = R.simulate({k: v for k, v in p.items() if k in ("road_alpha", "road_beta", "sigma")},
                     t_end=t_end, t_out=t_out)
    model = R._Model(p)
    edges = [0.0] + list(R.square_road_edges(p, t_end)) + [t_end]
    y = np.zeros(15)
    Y = np.full((14, len(t_out)), np.nan)
    for t0, t1 in zip(edges[:-1], edges[1:]):
        road = tuple(R.square_road_value(p, 0.5 * (t0 + t1)))
        rhs = model.make_rhs(t0, road, (0.0,) * 4, (0.0,) * 4, (0.0,) * 4, False)
        sol = solve_ivp(rhs, (t0, t1), y, method="LSODA", rtol=1e-12, atol=1e-14, dense_output=True)
        mask = (t_out >= t0) & (t_out <= t1)
        if mask.any():
            Y[:, mask] = sol.sol(t_out[mask])[:14]
        y = sol.y[:, -1]
    assert not np.isnan(Y).any()
    d = max(float(np.max(np.abs(Y[i] - ref[n]))) for i, n in enumerate(R.POSITIONS))
    print(f"LSODA vs reference, max position difference {d:.2e}")
    assert d < 1e-7


# ---------------------------------------------------------------------------
# symmetry and rest
# ---------------------------------------------------------------------------

def test_alpha_zero_is_exactly_symmetric(reference_run):
    r = reference_run()  # default: alpha = 0, beta = 180
    assert np.all(r["phi"] == 0.0)
    assert np.all(r["dphi"] == 0.0)
    assert np.array_equal(r["z_u_fl"], r["z_u_fr"])
    assert np.array_equal(r["z_u_rl"], r["z_u_rr"])
    assert np.all(r["m_bar"] == 0.0)
    assert r["phi_max"] == 0.0
    assert np.max(np.abs(r["z_u_fl"])) > 0.01  # and something does move


@pytest.mark.parametrize("sigma,beta", [(0.0, 0.0), (0.3, 90.0), (2.0, 270.0)])
def test_alpha_zero_symmetric_any_sigma(sigma, beta):
    r = R.simulate({"sigma": sigma, "road_beta": beta, "road_alpha": 0.0}, t_end=2.0)
    assert np.all(r["phi"] == 0.0)
    assert np.array_equal(r["z_u_fl"], r["z_u_fr"])
    assert np.array_equal(r["z_u_rl"], r["z_u_rr"])


def test_zero_road_stays_at_rest():
    r = R.simulate({"road_h": 0.0}, t_end=12.0, t_out=np.linspace(0, 12, 121))
    for n in R.STATES:
        assert np.all(r[n] == 0.0), n
    for n in R.STATS:
        assert r[n] == 0.0, n
    r = R.simulate({"road_mode": 0}, t_end=2.0)
    for n in R.STATES:
        assert np.all(r[n] == 0.0), n


def test_road_square_wave_definition():
    p = {"road_alpha": 90.0, "road_beta": 45.0}
    v0 = R.square_road_value(p, 0.0)
    h = R.DEFAULTS["road_h"]
    # right-continuous: fl(0) = +h; fr = sgn(sin(pi/2)) = +h; rl sin(pi/4) > 0; rr sin(3pi/4) > 0
    assert np.array_equal(v0, [h, h, h, h])
    # just before the first fl edge at 1/(2f), fl is +h, at and after it -h
    f = R.DEFAULTS["road_f"]
    te = 1.0 / (2 * f)
    assert R.square_road_value(p, te - 1e-9)[0] == h
    assert R.square_road_value(p, te)[0] == -h
    # fr edge where 2 pi f t + pi/2 = pi
    assert R.square_road_value(p, 0.25 / f - 1e-9)[1] == h
    assert R.square_road_value(p, 0.25 / f)[1] == -h
    edges = R.square_road_edges(p, 1.0)
    assert np.all(np.diff(edges) > 0)
    # phases 0, 90, 45, 135 deg: the four corners' edges interleave every 1/(8f)
    assert np.allclose(np.diff(edges), 1.0 / (8 * f), rtol=0, atol=1e-14)
    assert edges[0] == pytest.approx(1.0 / (8 * f), abs=1e-15)


# ---------------------------------------------------------------------------
# energy: the equations derive from a potential (docs/MODEL.md section 3, "virtual work")
# ---------------------------------------------------------------------------

def _energy(p, r, k):
    m = R._Model(p)
    zs, ph, th = r["z_s"][k], r["phi"][k], r["theta"][k]
    E = 0.5 * (m.m_s * r["dz_s"][k] ** 2 + m.I_phi * r["dphi"][k] ** 2 + m.I_theta * r["dtheta"][k] ** 2)
    for j, c in enumerate(CORNERS):
        zu = r["z_u_" + c][k]
        E += 0.5 * m.m_u[j] * r["dz_u_" + c][k] ** 2
        u = zs + m.lam[j] * math.sin(th) + R._RHO[j] * m.hs * math.sin(ph) - zu
        E += 0.5 * m.k_lin[j] * u ** 2 + 0.25 * m.k_nl[j] * u ** 4 + 0.5 * m.k_tire[j] * zu ** 2
    E += 0.5 * m.k_bar * (ph - (r["z_u_fl"][k] - r["z_u_fr"][k]) / m.s) ** 2
    return E


def test_undamped_energy_is_conserved():
    p = dict(R.DEFAULTS)
    p.update({"c_lin_front": 1e-30, "c_lin_rear": 1e-30, "c_nl_front": 0.0, "c_nl_rear": 0.0,
              "c_asym_front": 0.0, "c_asym_rear": 0.0, "road_h": 0.0, "sigma": 1.3})
    y0 = {"z_s": 0.03, "phi": 0.05, "theta": -0.04, "z_u_fl": 0.02, "z_u_fr": -0.01,
          "z_u_rl": 0.015, "z_u_rr": -0.02, "dphi": 0.3, "dz_u_fl": 0.5}
    params = {k: v for k, v in p.items() if v != R.DEFAULTS[k]}
    r = R.simulate(params, t_end=3.0, t_out=np.linspace(0, 3, 31), y0=y0)
    E = np.array([_energy(p, r, k) for k in range(31)])
    drift = np.max(np.abs(E - E[0])) / E[0]
    print(f"relative energy drift over 3 s: {drift:.2e}")
    assert drift < 1e-10


def test_damped_energy_decreases():
    y0 = {"z_s": 0.03, "phi": 0.05, "theta": -0.04, "z_u_fl": 0.02, "dz_u_rr": -0.4}
    r = R.simulate({"road_h": 0.0}, t_end=3.0, t_out=np.linspace(0, 3, 301), y0=y0)
    p = dict(R.DEFAULTS)
    p["road_h"] = 0.0
    E = np.array([_energy(p, r, k) for k in range(301)])
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.05 * E[0]


# ---------------------------------------------------------------------------
# linearised model, tiny amplitude: compare with an exact matrix exponential
# ---------------------------------------------------------------------------

def _linear_system(p):
    """x' = A x + Bz z_road for the linear model (k_nl = c_nl = c_asym = 0,
    small angles), assembled from the potential / dissipation functions."""
    m = R._Model(p)
    nq = 7
    Mm = np.diag([m.m_s, m.I_phi, m.I_theta] + list(m.m_u))
    K = np.zeros((nq, nq))
    C = np.zeros((nq, nq))
    Kz = np.zeros((nq, 4))
    for j in range(4):
        g = np.zeros(nq)
        g[0], g[1], g[2], g[3 + j] = 1.0, R._RHO[j] * m.hs, m.lam[j], -1.0
        K += m.k_lin[j] * np.outer(g, g)
        C += m.c_lin[j] * np.outer(g, g)
        K[3 + j, 3 + j] += m.k_tire[j]
        Kz[3 + j, j] = m.k_tire[j]
    gb = np.zeros(nq)
    gb[1], gb[3], gb[4] = 1.0, -1.0 / m.s, 1.0 / m.s
    K += m.k_bar * np.outer(gb, gb)
    Minv = np.linalg.inv(Mm)
    A = np.block([[np.zeros((nq, nq)), np.eye(nq)], [-Minv @ K, -Minv @ C]])
    Bz = np.vstack([np.zeros((nq, 4)), Minv @ Kz])
    return A, Bz


def test_linearised_tiny_amplitude_matches_matrix_exponential():
    lin = {"k_nl_front": 0.0, "k_nl_rear": 0.0, "c_nl_front": 0.0, "c_nl_rear": 0.0,
           "c_asym_front": 0.0, "c_asym_rear": 0.0, "road_h": 1e-6,
           "road_alpha": 37.0, "road_beta": 123.0, "sigma": 1.7}
    p = dict(R.DEFAULTS)
    p.update(lin)
    t_end = 1.0
    t_out = np.linspace(0.0, t_end, 201)
    r = R.simulate(lin, t_end=t_end, t_out=t_out)
    A, Bz = _linear_system(p)
    cuts = sorted(set([0.0, t_end] + list(R.square_road_edges(p, t_end)) + list(t_out)))
    x = np.zeros(14)
    X = {0.0: x.copy()}
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        z = R.square_road_value(p, 0.5 * (t0 + t1))
        f = Bz @ z
        xp = -solve(A, f)  # particular (static) solution
        x = expm(A * (t1 - t0)) @ (x - xp) + xp
        X[t1] = x.copy()
    Xo = np.array([X[t] for t in t_out]).T
    scale = max(np.max(np.abs(Xo[i])) for i in range(7))
    d = max(float(np.max(np.abs(Xo[i] - r[n]))) for i, n in enumerate(R.POSITIONS))
    print(f"linear: max position {scale:.3e}, max difference {d:.3e}")
    assert scale > 1e-7
    assert d < 1e-8 * scale


# ---------------------------------------------------------------------------
# external road and statistics
# ---------------------------------------------------------------------------

def test_external_table_equals_square_wave_mode():
    p = {"road_alpha": 50.0, "road_beta": 200.0, "stats_t_start": 1.0}
    t_end = 2.0
    sq = R.simulate(p, t_end=t_end)
    edges = np.concatenate([[0.0], R.square_road_edges(p, t_end)])
    vals = R.square_road_value(p, edges)
    ext = R.simulate(dict(p, road_mode=0), t_end=t_end, road={"time": edges, "values": vals})
    assert max_pos_diff(sq, ext) == 0.0
    for c in CORNERS:
        assert np.array_equal(sq["road_" + c], ext["road_" + c])
    for n in R.STATS:
        assert sq[n] == ext[n]


def test_piecewise_linear_road_splitting_invariant():
    """A piecewise-linear road given with derivatives does not depend on where
    the linear pieces are cut."""
    t1 = np.array([0.0, 0.3, 0.7])
    v1 = np.array([[0.0, 0.01, -0.01, 0.0], [0.02, -0.01, 0.0, 0.01], [0.0, 0.0, 0.0, 0.0]])
    d1 = np.array([[0.1, -0.2, 0.05, 0.0], [-0.3, 0.1, 0.0, -0.05], [0.0, 0.0, 0.0, 0.0]])
    ra = R.simulate({"road_mode": 0}, t_end=1.0, road={"time": t1, "values": v1, "derivatives": d1})
    t2 = np.array([0.0, 0.1, 0.3, 0.5, 0.7])
    v2 = np.array([v1[0], v1[0] + 0.1 * d1[0], v1[1], v1[1] + 0.2 * d1[1], v1[2]])
    d2 = np.array([d1[0], d1[0], d1[1], d1[1], d1[2]])
    rb = R.simulate({"road_mode": 0}, t_end=1.0, road={"time": t2, "values": v2, "derivatives": d2})
    assert max_pos_diff(ra, rb) < 1e-12
    k = np.searchsorted(ra["time"], 0.2)
    assert ra["road_fl"][k] == pytest.approx(0.02, abs=1e-15)


def test_statistics_consistent_with_samples(reference_run):
    r = reference_run()
    w = r["time"] >= R.DEFAULTS["stats_t_start"]
    for n, m in [("z_s", "z_s_max"), ("theta", "theta_max"), ("z_u_fl", "z_u_max_fl"),
                 ("z_u_rr", "z_u_max_rr")]:
        sampled = np.max(np.abs(r[n][w]))
        assert sampled <= r[m] <= sampled * (1 + 1e-3), n
        # the history equals the running max of the samples up to sampling
        h = r["stats_history"][m]
        assert np.all(h[~w] == 0.0)
        assert h[w][-1] == r[m]
        assert np.all(np.diff(h[w]) >= 0)
    # RMS of the acceleration against a trapezoid of the 1 ms samples
    a = r["a_z_s"][w]
    t = r["time"][w]
    rms_trap = math.sqrt(np.trapezoid(a * a, t) / (t[-1] - t[0]))
    assert r["a_z_s_rms"] == pytest.approx(rms_trap, rel=2e-3)
    hist = r["stats_history"]["a_z_s_rms"]
    assert hist[np.argmax(w)] == 0.0  # at t = stats_t_start
    assert hist[-1] == pytest.approx(r["a_z_s_rms"], rel=1e-14)


def test_statistics_window_semantics():
    """Before the window opens the stats are 0; at t_start the maxima are the
    values at that instant."""
    ts = 0.25
    t_out = np.array([0.0, 0.1, 0.25, 0.2500001, 0.3])
    r = R.simulate({"stats_t_start": ts}, t_end=0.3, t_out=t_out)
    h = r["stats_history"]
    assert h["z_s_max"][0] == 0.0 and h["z_s_max"][1] == 0.0
    assert h["z_s_max"][2] == abs(r["z_s"][2])
    assert h["z_u_max_fl"][2] == abs(r["z_u_fl"][2])
    assert h["a_z_s_rms"][2] == 0.0
    assert h["z_s_max"][4] >= h["z_s_max"][3] >= h["z_s_max"][2]


def test_actuator_force_pushes_body_up_and_wheel_down():
    r = R.simulate({"road_h": 0.0}, t_end=0.05, f_act=[100.0, 100.0, 100.0, 100.0],
                   t_out=np.linspace(0, 0.05, 6))
    assert r["a_z_s"][0] == pytest.approx(400.0 / 1500.0, rel=1e-12)
    assert r["z_s"][-1] > 0 and r["z_u_fl"][-1] < 0


def test_unrolled_rhs_equals_force_laws():
    """make_rhs (the fast integrator form) and forces (the form of docs/MODEL.md section 2, used
    for the outputs) agree at random states, parameters, roads and forces."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        p = dict(R.DEFAULTS)
        for k in ("m_s", "I_phi", "I_theta", "k_lin_front", "k_nl_rear", "c_nl_front", "k_tire_rear",
                  "a", "b", "s", "sigma"):
            p[k] *= rng.uniform(0.5, 2.0)
        m = R._Model(p)
        y = np.concatenate([rng.normal(0, 0.05, 7), rng.normal(0, 1.0, 7), [0.0]])
        road = tuple(rng.normal(0, 0.05, 4))
        droad = tuple(rng.normal(0, 1.0, 4))
        fa = tuple(rng.normal(0, 300.0, 4))
        dfa = tuple(rng.normal(0, 100.0, 4))
        t0, t = 1.0, 1.0 + rng.uniform(0, 0.01)
        f = m.make_rhs(t0, road, droad, fa, dfa, True)(t, y)
        rd = [road[j] + droad[j] * (t - t0) for j in range(4)]
        fd = [fa[j] + dfa[j] * (t - t0) for j in range(4)]
        a_zs, a_ph, a_th, a_u, _, _, _ = m.forces(y.tolist(), rd, fd)
        want = np.concatenate([y[7:14], [a_zs, a_ph, a_th], a_u, [a_zs ** 2]])
        np.testing.assert_allclose(f, want, rtol=1e-12, atol=1e-9)


# ---------------------------------------------------------------------------
# the W_k filter (SPEC 1.8)
# ---------------------------------------------------------------------------

#: ISO 2631-1:1997 Table 3, W_k (x 1000) at the nominal one-third-octave frequencies
ISO_WK = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352,
          0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631,
          3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902,
          16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246, 63.0: 186,
          80.0: 132}


def _state_space_gain(A, B, C, f):
    return np.array([abs(C @ np.linalg.solve(2j * np.pi * fi * np.eye(len(B)) - A, B)) for fi in f])


def test_wk_gain_is_the_iso_table():
    """SPEC 1.8's gains (0.482 at 1 Hz, 1.054 at 6.3 Hz, 0.902 at 12.5 Hz) and
    the whole ISO table from 0.1 to 80 Hz, for the section polynomials and
    for the eight-state realization the integrator uses: within 0.0015 and
    within the table's rounding to three digits (0.5 %)."""
    f = np.array(sorted(ISO_WK))
    want = np.array([ISO_WK[x] for x in f]) / 1000.0
    A, B, C = R.wk_state_space()
    for name, got in (("polynomials", R.wk_gain(f)), ("state space", _state_space_gain(A, B, C, f))):
        err = np.abs(got - want)
        print(name, " ".join(f"{x:g}:{g:.4f}" for x, g in zip(f, got)))
        assert np.all(err <= 0.0015), (name, f[err > 0.0015])
        assert np.all(err <= 0.005 * want), (name, f[err > 0.005 * want])
    for x, w in ((1.0, 0.482), (6.3, 1.054), (12.5, 0.902)):
        assert abs(float(R.wk_gain(x)) - w) <= 0.0015
    fa = np.logspace(-2, 3, 61)
    np.testing.assert_allclose(_state_space_gain(A, B, C, fa), R.wk_gain(fa), rtol=1e-11)
    # stable, strictly proper, eight states
    assert np.all(np.linalg.eigvals(A).real < 0)
    assert A.shape == (8, 8)
