"""Self-checks of the independent reference solution (tests/python/reference.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson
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
# SPEC 1.7 tire contact and 1.8 ride metrics: the extension of the reference
# ---------------------------------------------------------------------------

BASE_COMMIT = "40f5ba4"  # the last commit whose reference.py predates SPEC 1.7-1.8
CONTACT = {"tire_contact": 1}
#: a short run with the window open over [1, 2] s, contact 1 and 0 (the wheels
#: fly a third of the time on the default road with contact 1); outputs every
#: 0.1 ms and at every road edge (where the largest load changes happen)
SHORT = {"params": {"tire_contact": 1, "stats_t_start": 1.0}, "t_end": 2.0,
         "t_out": np.union1d(np.linspace(0.0, 2.0, 20001), R.square_road_edges({}, 2.0)),
         "ride_metrics": True}
SHORT0 = dict(SHORT, params={"tire_contact": 0, "stats_t_start": 1.0})
#: the 20 s run test_contact compares the FMU with (memoised per session)
LONG_CONTACT = {"params": CONTACT, "ride_metrics": True}


def _old_reference(folder):
    """reference.py as it was before the extension, from git, written to
    ``folder`` and imported (None if the history is not there, e.g. in a
    shallow clone)."""
    import importlib.util
    import subprocess
    from pathlib import Path
    here = Path(__file__).resolve().parent
    try:
        src = subprocess.run(["git", "show", f"{BASE_COMMIT}:tests/python/reference.py"], cwd=here,
                             capture_output=True, text=True, timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    path = Path(folder) / "reference_before_contact.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("reference_before_contact", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _assert_bitwise_same(a, b, what):
    for n in R.STATES + ("a_z_s", "a_phi", "a_theta", "m_bar") \
            + tuple(f"{q}_{c}" for q in ("road", "defl", "f_tire") for c in CORNERS):
        assert np.array_equal(a[n], b[n]), f"{what}: {n} differs"
    for n in R.STATS:
        assert a[n] == b[n], f"{what}: {n}"
        assert np.array_equal(a["stats_history"][n], b["stats_history"][n]), f"{what}: history of {n}"
    assert a["info"]["n_steps"] == b["info"]["n_steps"]


@pytest.mark.parametrize("params,t_end", [({"stats_t_start": 1.0}, 2.0),
                                          ({"road_alpha": 70.0, "road_beta": 130.0, "sigma": 0.7,
                                            "stats_t_start": 0.5}, 1.0)])
def test_extension_off_is_the_paper_model_bit_for_bit(params, t_end, tmp_path):
    """tire_contact 0 and ride_metrics off: the same floats, step for step, as
    the reference before SPEC 1.7-1.8 (run from the git history)."""
    old = _old_reference(tmp_path)
    if old is None:
        pytest.skip(f"git history with commit {BASE_COMMIT} not available")
    _assert_bitwise_same(R.simulate(params, t_end=t_end), old.simulate(params, t_end=t_end),
                         "contact 0 vs the reference before the extension")


def test_contact_that_never_lifts_changes_nothing():
    """With g so large that no wheel can lift (L0 far above any k_tire v), the
    unilateral tire is the linear one: contact 1 gives the floats of contact 0,
    through the other right-hand side and the event code that watches the
    tire, which finds nothing."""
    p = {"road_alpha": 40.0, "road_beta": 150.0, "stats_t_start": 0.5}
    r0 = R.simulate(dict(p, g=1e6), t_end=1.0)
    r1 = R.simulate(dict(p, g=1e6, tire_contact=1), t_end=1.0)
    assert r1["info"]["n_contact_events"] == 0
    _assert_bitwise_same(r0, r1, "contact 1 that never lifts vs contact 0")
    for c in CORNERS:
        assert np.array_equal(r0["tire_load_" + c], r1["tire_load_" + c])
        assert r0["tire_load_min_" + c] == r1["tire_load_min_" + c] > 0.0
        assert r1["airborne_time_" + c] == 0.0


def test_ride_metrics_do_not_move_the_car():
    """The W_k states and quadratures share the error control, so the steps
    change, but the car only by the integration error."""
    p = {"road_alpha": 40.0, "road_beta": 150.0, "stats_t_start": 0.5}
    off = R.simulate(p, t_end=1.0)
    on = R.simulate(p, t_end=1.0, ride_metrics=True)
    d = max_pos_diff(off, on)
    print(f"ride metrics on vs off: max position difference {d:.2e}")
    assert d < 1e-10
    for n in R.STATS:
        assert on[n] == pytest.approx(off[n], rel=1e-9, abs=1e-15), n
    for n in R.RIDE_STATS:
        assert off[n] == 0.0 and on[n] > 0.0, n


def test_static_wheel_loads():
    """L0 of SPEC 1.7: the axle shares of the body weight plus the wheel, and
    the four add up to the weight of the car."""
    L = R.static_wheel_loads()
    p = R.DEFAULTS
    assert L[0] == L[1] and L[2] == L[3]
    assert sum(L) == pytest.approx(p["g"] * (p["m_s"] + 2 * p["m_u_front"] + 2 * p["m_u_rear"]), rel=1e-14)
    # moment balance of the body about the front axle: rear share * (a + b) = m_s g a
    assert 2 * (L[2] - p["g"] * p["m_u_rear"]) * (p["a"] + p["b"]) == pytest.approx(
        p["m_s"] * p["g"] * p["a"], rel=1e-14)
    assert R.static_wheel_loads({"g": 5.0})[0] == pytest.approx(L[0] * 5.0 / 9.81, rel=1e-14)
    with pytest.raises(ValueError):
        R.simulate({"tire_contact": 2}, t_end=0.1)


def test_convergence_with_contact_default_road(reference_run):
    """rtol 1e-11 vs 1e-12 with tire_contact 1 on the default road agree to
    ~1e-9 in positions over the first 5 s (the 1e-12 run is the 20 s one that
    test_contact compares the FMU with)."""
    r12 = reference_run(**LONG_CONTACT)
    r11 = reference_run(params=CONTACT, t_end=5.0, rtol=1e-11, atol=1e-12)
    k = len(r11["time"])
    assert np.array_equal(r12["time"][:k], r11["time"])
    d = max(float(np.max(np.abs(r12[n][:k] - r11[n]))) for n in R.POSITIONS)
    print(f"contact 1: max |pos(1e-11) - pos(1e-12)| over 5 s = {d:.2e}; lift-offs and "
          f"touchdowns in 20 s: {r12['info']['n_contact_events']}; wall {r11['info']['wall_s']:.1f} s "
          f"(5 s, 1e-11) / {r12['info']['wall_s']:.1f} s (20 s, 1e-12, ride metrics)")
    assert d < 1e-9
    assert r12["info"]["n_contact_events"] > 200  # the wheels do leave the road


def test_convergence_of_the_new_statistics(reference_run):
    """Every statistic of SPEC 1.7-1.8 at rtol 1e-11 vs 1e-12 (window [1, 2] s)."""
    r12 = reference_run(**SHORT)
    r11 = reference_run(**dict(SHORT, t_out=None, rtol=1e-11, atol=1e-12))
    bad = []
    for n in R.STATS + R.NEW_STATS:
        scale = max(abs(r12[n]), 1e-3 if n.startswith("airborne") else 1e-12)
        rel = abs(r11[n] - r12[n]) / scale
        print(f"{n}: {r12[n]:.12g} rel {rel:.1e}")
        if not rel < 1e-9:
            bad.append(f"{n}: {rel:.1e}")
    assert not bad, bad


def test_tire_load_is_never_negative_and_zero_in_flight(reference_run):
    """Contact 1: tire_load = L0 - F_t >= 0 always, exactly 0 where k v >= L0
    (v from the positions and the road, not from the reference's tire force)
    and L0 - k v elsewhere; the wheels do fly."""
    r = reference_run(**SHORT)
    L0 = R.static_wheel_loads()
    for j, c in enumerate(CORNERS):
        k = R.DEFAULTS[f"k_tire_{'front' if j < 2 else 'rear'}"]
        load = r["tire_load_" + c]
        kv = k * (r["z_u_" + c] - r["road_" + c])
        air = kv >= L0[j]
        assert np.all(load >= 0.0), c
        assert np.all(load[air] == 0.0), c
        np.testing.assert_allclose(load[~air], L0[j] - kv[~air], rtol=0, atol=1e-9 * L0[j])
        np.testing.assert_allclose(r["f_tire_" + c] + load, L0[j], rtol=1e-15)
        assert 0.2 < air.mean() < 0.8, c
        assert r["tire_load_min_" + c] == 0.0
        assert np.all(r["stats_history"]["tire_load_min_" + c] >= 0.0)


def _integral_across_jumps(t, y, jumps):
    """int y dt from samples of a function that jumps at known times (the
    samples are right-continuous): trapezoids, except over a sample interval
    (t_k, t_k+1] with a jump, which counts the value before it up to the jump
    and the one after it from there (an error of the slope times dt^2, not of
    the jump times dt)."""
    dt = np.diff(t)
    total = 0.5 * (y[:-1] + y[1:]) * dt
    for k, tj in zip(np.searchsorted(t, jumps, side="left") - 1, jumps):
        if 0 <= k < len(dt):
            total[k] = y[k] * (tj - t[k]) + (y[k + 1] * (t[k + 1] - tj) if tj < t[k + 1] else 0.0)
    return float(np.sum(total))


def test_contact_statistics_against_samples(reference_run):
    """airborne_time, tire_load_min, defl_max and the two RMS against their
    estimates from the outputs every 0.1 ms and at the edges (exact values:
    within what the sampling misses), and the histories: 0 before the window,
    monotone, the final value at t_end."""
    for kw in (SHORT, SHORT0):
        r = reference_run(**kw)
        ts = kw["params"]["stats_t_start"]
        t = r["time"]
        w = t >= ts
        dt = np.diff(t[w])
        edges = R.square_road_edges(kw["params"], kw["t_end"])
        n_flips = 0
        for j, c in enumerate(CORNERS):
            load = r["tire_load_" + c][w]
            air = load == 0.0
            flips = int(np.count_nonzero(air[1:] != air[:-1]))
            n_flips += flips
            # each sample stands for its interval; a lift-off or touchdown costs at most one
            sampled = float(np.sum(dt[air[:-1]]))
            assert abs(r["airborne_time_" + c] - sampled) <= (flips + 1) * dt.max(), c
            # the smallest load is just after an edge or at a maximum of v between samples
            assert r["tire_load_min_" + c] <= load.min() <= r["tire_load_min_" + c] + 1e-3 * R.static_wheel_loads()[j], c
            defl = np.abs(r["defl_" + c][w])
            assert defl.max() <= r["defl_max_" + c] <= defl.max() * (1 + 3e-5), c
            f = r["f_tire_" + c][w]
            rms = math.sqrt(_integral_across_jumps(t[w], f * f, edges) / (t[-1] - ts))
            assert r["f_tire_dyn_rms_" + c] == pytest.approx(rms, rel=2e-5), c
        aw = r["a_z_s_w"][w]  # smooth (Z_s'' is continuous): Simpson
        assert r["a_z_s_wrms"] == pytest.approx(math.sqrt(simpson(aw * aw, x=t[w]) / (t[-1] - ts)), rel=1e-9)
        if kw["params"]["tire_contact"]:
            assert n_flips > 20
        else:
            assert n_flips == 0
            for c in CORNERS:
                assert r["airborne_time_" + c] == 0.0
                assert r["tire_load_min_" + c] < 0.0  # the linear tire pulls the wheel down
        for n in R.NEW_STATS:
            h = r["stats_history"][n]
            assert np.all(h[~w] == 0.0), n
            assert h[-1] == pytest.approx(r[n], rel=1e-13, abs=1e-300), n
            if n.startswith(("airborne", "defl_max")):
                assert np.all(np.diff(h[w]) >= 0.0), n
            if n.startswith("tire_load_min"):
                assert np.all(np.diff(h[w]) <= 0.0), n


def test_new_statistics_window_semantics():
    """At t = stats_t_start the extremes are the values at that instant, the
    airborne time and the RMS 0; before it every statistic reads 0."""
    ts = 0.25
    t_out = np.array([0.0, 0.1, 0.25, 0.2500001, 0.3])
    r = R.simulate({"stats_t_start": ts, "tire_contact": 1}, t_end=0.3, t_out=t_out, ride_metrics=True)
    h = r["stats_history"]
    for n in R.NEW_STATS:
        assert h[n][0] == 0.0 and h[n][1] == 0.0, n
    for c in CORNERS:
        assert h["tire_load_min_" + c][2] == r["tire_load_" + c][2]
        assert h["defl_max_" + c][2] == abs(r["defl_" + c][2])
        assert h["airborne_time_" + c][2] == 0.0
        assert h["f_tire_dyn_rms_" + c][2] == 0.0
        assert h["airborne_time_" + c][3] <= (t_out[3] - ts) * (1 + 1e-12)
    assert h["a_z_s_wrms"][2] == 0.0


def _free_wheel_bounce(z0, m_u, k, L0, t):
    """Z(t) of a wheel dropped from rest at z0 > L0/k, with nothing but the
    unilateral tire: in flight Z'' = -L0/m_u (the tire's static share of the
    load stays, SPEC 1.7: the states are measured from static equilibrium),
    on the tire Z'' = -(k/m_u) Z. Returns Z(t) and the flight intervals."""
    zc = L0 / k
    ge = L0 / m_u
    om = math.sqrt(k / m_u)
    t1 = math.sqrt(2.0 * (z0 - zc) / ge)  # first touchdown
    v1 = -ge * t1
    R_ = math.hypot(zc, v1 / om)
    psi1 = math.acos(zc / R_)
    tau = (2.0 * math.pi - 2.0 * psi1) / om  # time on the tire
    period = 2.0 * t1 + tau
    tt = np.asarray(t, dtype=float)
    ph = np.mod(tt + t1, period)  # 0 at an apex; flight for ph < 2 t1
    flight = ph < 2.0 * t1
    z = np.where(flight, z0 - 0.5 * ge * (ph - t1) ** 2,
                 R_ * np.cos(psi1 + om * (ph - 2.0 * t1)))
    return z, t1, tau, period, R_


def test_free_wheel_bounce_closed_form():
    """A front-left wheel dropped from 5 cm with no suspension force (springs
    and dampers 0 at the front, no bar) and a flat road bounces on its
    unilateral tire: parabolic flights under -L0/m_u and half-sines on the
    tire, in closed form. Positions, loads, airborne time, tire RMS and the
    largest deflection against it."""
    g = 7.0  # not the default, so that the test sees g
    # the sqrt damper terms off everywhere: at rest they are not Lipschitz, and the
    # 1e-30 N of the front damper would be amplified into a motion of the rest
    p = {"tire_contact": 1, "g": g, "road_h": 0.0, "sigma": 0.0, "k_lin_front": 0.0, "k_nl_front": 0.0,
         "c_lin_front": 1e-30, "c_nl_front": 0.0, "c_asym_front": 0.0, "c_nl_rear": 0.0,
         "stats_t_start": 0.3, "z_u_fl_0": 0.05}
    t_end = 1.0
    t_out = np.linspace(0.0, t_end, 2001)
    r = R.simulate(p, t_end=t_end, t_out=t_out, ride_metrics=True)
    m_u, k = R.DEFAULTS["m_u_front"], R.DEFAULTS["k_tire_front"]
    L0 = R.static_wheel_loads({"g": g})[0]
    z, t1, tau, period, amp = _free_wheel_bounce(0.05, m_u, k, L0, t_out)
    assert period < 0.3  # several bounces in the window
    d = float(np.max(np.abs(r["z_u_fl"] - z)))
    print(f"free wheel: period {period:.6f} s, flight {2 * t1:.6f} s, max |Z - exact| {d:.2e}, "
          f"events {r['info']['n_contact_events']}")
    assert d < 1e-10
    for n in ("z_s", "theta", "phi", "z_u_fr", "z_u_rl", "z_u_rr"):
        assert np.max(np.abs(r[n])) < 1e-20, n
    # the load: 0 in flight, L0 - k Z on the tire
    np.testing.assert_allclose(r["tire_load_fl"], np.maximum(L0 - k * z, 0.0), rtol=0, atol=1e-10 * k)
    # the window [0.3, 1]: flights are the intervals where the phase since the apex is < 2 t1
    ts = p["stats_t_start"]
    n0, n1 = math.floor((ts + t1) / period) - 1, math.ceil((t_end + t1) / period) + 1
    air = sum(max(0.0, min(t_end, n * period + t1) - max(ts, n * period - t1)) for n in range(n0, n1 + 1))
    assert r["airborne_time_fl"] == pytest.approx(air, abs=1e-10)
    assert r["tire_load_min_fl"] == 0.0
    # int F_t^2 over the window: L0^2 in flight, (k R cos)^2 on the tire, on a fine grid (smooth pieces)
    tf = np.linspace(ts, t_end, 700001)
    zf, *_ = _free_wheel_bounce(0.05, m_u, k, L0, tf)
    ft = np.minimum(k * zf, L0)
    rms = math.sqrt(np.trapezoid(ft * ft, tf) / (t_end - ts))
    assert r["f_tire_dyn_rms_fl"] == pytest.approx(rms, rel=1e-6)
    # deflection u = body corner - wheel = -Z (the body stays at rest): largest at an apex (z0 > R)
    assert amp < 0.05
    assert r["defl_max_fl"] == pytest.approx(0.05, abs=1e-12)
    assert r["airborne_time_fr"] == 0.0 and r["tire_load_min_fr"] == pytest.approx(L0, rel=1e-15)


def _tire_potential(k, L0, v):
    """int_0^v min(k x, L0) dx: the potential of the unilateral tire."""
    vc = L0 / k
    return np.where(v <= vc, 0.5 * k * v * v, L0 * v - 0.5 * L0 * vc)


def test_undamped_energy_is_conserved_with_contact():
    """Dampers off, flat road, a large initial motion: the wheels lift off and
    land many times, and the energy with the tire potential of min(k v, L0)
    stays constant (the kinks are integrated exactly across)."""
    p = dict(R.DEFAULTS)
    p.update({"c_lin_front": 1e-30, "c_lin_rear": 1e-30, "c_nl_front": 0.0, "c_nl_rear": 0.0,
              "c_asym_front": 0.0, "c_asym_rear": 0.0, "road_h": 0.0, "sigma": 1.3, "tire_contact": 1})
    y0 = {"z_s": 0.08, "phi": 0.06, "theta": -0.05, "z_u_fl": 0.05, "z_u_fr": -0.02,
          "z_u_rl": 0.04, "z_u_rr": -0.03, "dphi": 0.4, "dz_u_fl": 0.8}
    params = {k: v for k, v in p.items() if v != R.DEFAULTS[k]}
    n = 61
    r = R.simulate(params, t_end=3.0, t_out=np.linspace(0, 3, n), y0=y0)
    m = R._Model(p)
    E = np.zeros(n)
    for i in range(n):
        zs, ph, th = r["z_s"][i], r["phi"][i], r["theta"][i]
        E[i] = 0.5 * (m.m_s * r["dz_s"][i] ** 2 + m.I_phi * r["dphi"][i] ** 2 + m.I_theta * r["dtheta"][i] ** 2)
        for j, c in enumerate(CORNERS):
            zu = r["z_u_" + c][i]
            E[i] += 0.5 * m.m_u[j] * r["dz_u_" + c][i] ** 2
            u = zs + m.lam[j] * math.sin(th) + R._RHO[j] * m.hs * math.sin(ph) - zu
            E[i] += 0.5 * m.k_lin[j] * u ** 2 + 0.25 * m.k_nl[j] * u ** 4 + float(_tire_potential(m.k_tire[j], m.L0[j], zu))
        E[i] += 0.5 * m.k_bar * (ph - (r["z_u_fl"][i] - r["z_u_fr"][i]) / m.s) ** 2
    drift = np.max(np.abs(E - E[0])) / E[0]
    n_air = sum(int(np.count_nonzero(r["tire_load_" + c] == 0.0)) for c in CORNERS)
    print(f"contact 1, undamped: relative energy drift over 3 s {drift:.2e}, "
          f"{r['info']['n_contact_events']} lift-offs/touchdowns, {n_air} airborne samples")
    assert r["info"]["n_contact_events"] > 20
    assert drift < 1e-10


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


def _independent_wk_state_space():
    """The four sections of SPEC 1.8 through scipy.signal.tf2ss (controllable
    canonical form), connected in series by hand: a second realization, with
    nothing in common with reference.wk_state_space but the polynomials."""
    from scipy.signal import tf2ss
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.ones((1, 1))
    for num, den in R.wk_sections():
        a, b, c, d = tf2ss(num, den)
        n0, n1 = A.shape[0], a.shape[0]
        An = np.zeros((n0 + n1, n0 + n1))
        An[:n0, :n0] = A
        An[n0:, :n0] = b @ C
        An[n0:, n0:] = a
        A = An
        B = np.vstack([B, b @ D])
        C = np.hstack([d @ C, c])
        D = d @ D
    return A, B, C, D


def _pl_sine(f, amp, h, t_end):
    """Knots, values and slopes of the piecewise-linear interpolant of amp sin(2 pi f t)."""
    tk = np.arange(int(round(t_end / h)) + 1) * h
    vk = amp * np.sin(2 * np.pi * f * tk)
    return tk, vk, np.diff(vk) / h


def test_wk_filter_on_a_known_body_acceleration():
    """With every suspension force 0 the body is free and Z_s'' = sum f_act /
    m_s exactly: a piecewise-linear sine of 5 Hz through the actuators drives
    the filter with a known signal. The weighted acceleration equals
    scipy.signal.lsim of an independent realization (exact for a
    piecewise-linear input), and a_z_s_wrms over [8, 10] s (10 periods, the
    0.4 Hz transient decayed to ~1e-6) equals |W_k(5 Hz)| A / sqrt 2 times
    the linear interpolation's attenuation sinc^2(omega h / 2)."""
    from scipy.signal import lsim
    f, h, t_end, ts = 5.0, 5e-3, 10.0, 8.0
    a, b, m_s = R.DEFAULTS["a"], R.DEFAULTS["b"], R.DEFAULTS["m_s"]
    amp = 1.0  # m/s2
    F = amp * m_s / (2.0 * (1.0 + a / b))  # front force; rear a/b of it: no pitch moment
    tk, vk, sk = _pl_sine(f, F, h, t_end)
    vals = np.column_stack([vk, vk, vk * a / b, vk * a / b])[:-1]
    ders = np.column_stack([sk, sk, sk * a / b, sk * a / b])
    free = {"road_h": 0.0, "stats_t_start": ts}
    for ax in ("front", "rear"):
        free.update({f"k_lin_{ax}": 0.0, f"k_nl_{ax}": 0.0, f"c_lin_{ax}": 1e-30, f"c_nl_{ax}": 0.0,
                     f"c_asym_{ax}": 0.0})
    r = R.simulate(free, t_end=t_end, t_out=tk, f_act={"time": tk[:-1], "values": vals, "derivatives": ders},
                   ride_metrics=True, rtol=1e-10, atol=1e-11)
    azs = 2.0 * (vk + vk * a / b) / m_s
    np.testing.assert_allclose(r["a_z_s"][:-1], azs[:-1], rtol=0, atol=1e-12)
    A, B, C, D = _independent_wk_state_space()
    _, y_lsim, _ = lsim((A, B, C, D), azs, tk)
    err = float(np.max(np.abs(r["a_z_s_w"] - y_lsim)))
    print(f"W_k: max |a_w - lsim| {err:.2e} (amplitude {np.max(np.abs(y_lsim)):.3f}); "
          f"wall {r['info']['wall_s']:.1f} s")
    assert err < 1e-8 * amp
    # RMS against the lsim output on a grid 10x finer (Simpson, panels on the knots)
    tf = np.arange(int(round(t_end / h)) * 10 + 1) * (h / 10)
    _, yf, _ = lsim((A, B, C, D), np.interp(tf, tk, azs), tf)
    w = tf >= ts - 1e-12
    rms_lsim = math.sqrt(simpson(yf[w] ** 2, x=tf[w]) / (t_end - ts))
    assert r["a_z_s_wrms"] == pytest.approx(rms_lsim, rel=1e-8)
    x = 2 * np.pi * f * h / 2
    rms_sine = float(R.wk_gain(f)) * amp / math.sqrt(2.0) * (math.sin(x) / x) ** 2
    print(f"a_z_s_wrms {r['a_z_s_wrms']:.10f}, lsim {rms_lsim:.10f}, sine {rms_sine:.10f}")
    assert r["a_z_s_wrms"] == pytest.approx(rms_sine, rel=2e-5)



@pytest.mark.parametrize("contact", [0, 1])
def test_extended_rhs_equals_force_laws_and_wk_state_space(contact):
    """make_rhs_ext (contact, W_k filter, quadratures) against forces (the
    form of docs/MODEL.md section 2 with the tire of SPEC 1.7, used for the
    outputs) and wk_state_space, at random states that put some wheels in
    the air."""
    rng = np.random.default_rng(5 + contact)
    A, B, C = R.wk_state_space()
    n_air = 0
    for _ in range(50):
        p = dict(R.DEFAULTS)
        for k in ("m_s", "I_phi", "I_theta", "k_lin_front", "k_nl_rear", "c_nl_front", "k_tire_rear",
                  "a", "b", "s", "sigma", "g"):
            p[k] *= rng.uniform(0.5, 2.0)
        p["tire_contact"] = contact
        m = R._Model(p)
        y = np.concatenate([rng.normal(0, 0.05, 7), rng.normal(0, 1.0, 7), [0.0],
                            rng.normal(0, 3.0, 8), np.zeros(5)])
        road = tuple(rng.normal(0, 0.05, 4))
        droad = tuple(rng.normal(0, 1.0, 4))
        fa = tuple(rng.normal(0, 300.0, 4))
        dfa = tuple(rng.normal(0, 100.0, 4))
        t0, t = 1.0, 1.0 + rng.uniform(0, 0.01)
        f = m.make_rhs_ext(t0, road, droad, fa, dfa, True, True)(t, y)
        rd = [road[j] + droad[j] * (t - t0) for j in range(4)]
        fd = [fa[j] + dfa[j] * (t - t0) for j in range(4)]
        a_zs, a_ph, a_th, a_u, _, Ft, _ = m.forces(y.tolist(), rd, fd)
        n_air += sum(Ft[j] == m.L0[j] for j in range(4))
        aw = float(C @ y[15:23])
        want = np.concatenate([y[7:14], [a_zs, a_ph, a_th], a_u, [a_zs ** 2],
                               A @ y[15:23] + B * a_zs, [aw ** 2], np.square(Ft)])
        np.testing.assert_allclose(f, want, rtol=1e-12, atol=1e-9)
        # without ride metrics: the first 15 components, the same floats
        f15 = m.make_rhs_ext(t0, road, droad, fa, dfa, True, False)(t, y[:15])
        assert np.array_equal(f15, f[:15])
        # quadratures off before the window
        f_off = m.make_rhs_ext(t0, road, droad, fa, dfa, False, True)(t, y)
        assert np.all(f_off[[14, 23, 24, 25, 26, 27]] == 0.0) and np.array_equal(f_off[:14], f[:14])
    if contact:
        assert n_air > 10
    else:
        assert n_air == 0
