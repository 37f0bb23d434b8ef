"""FMPy tests of the built FMU target/fmu/FullCar.fmu against the independent
reference (reference.py) and against the Rust-native runner.

A missing FMU fails these tests (conftest.fmu_path): run `cargo xtask bundle`.
Tolerances follow docs/MODEL.md section 7 (max abs position error <= 10 * tol); they are
not to be loosened: a failure means the FMU or the reference is wrong.
"""

from __future__ import annotations

import csv
import subprocess
import sys
import time

import numpy as np
import pytest

import reference as R

POSITIONS = R.POSITIONS
CORNERS = R.CORNERS
ASYM = {"sigma": 2.0, "road_alpha": 90.0, "road_beta": 45.0}


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def run_fmu(fmu_unzipped, md, stop_time=20.0, output_interval=1e-3, tol=1e-6, start_values=None,
            input=None, set_input_derivatives=False, output=None):
    from fmpy import simulate_fmu
    t0 = time.perf_counter()
    res = simulate_fmu(fmu_unzipped, model_description=md, fmi_type="CoSimulation",
                       start_time=0.0, stop_time=stop_time, output_interval=output_interval,
                       relative_tolerance=tol, start_values=dict(start_values or {}), input=input,
                       set_input_derivatives=set_input_derivatives, output=output)
    run_fmu.last_wall = time.perf_counter() - t0
    return res


def position_errors(res, ref, names=POSITIONS):
    """{name: (max abs error, time of it)} of FMU results vs the reference."""
    assert np.array_equal(res["time"], ref["time"]), "output times differ"
    out = {}
    for n in names:
        e = np.abs(res[n] - ref[n])
        k = int(np.argmax(e))
        out[n] = (float(e[k]), float(res["time"][k]))
    return out


def report(errs):
    return ", ".join(f"{n}: {e:.2e} at t={t:.3f}" for n, (e, t) in errs.items())


def assert_positions_close(res, ref, bound, what):
    errs = position_errors(res, ref)
    msg = f"{what}: max abs position error vs reference: {report(errs)} (bound {bound:g})"
    print(msg)
    bad = {n: v for n, v in errs.items() if not v[0] <= bound}
    assert not bad, f"{what}: exceeds {bound:g}: {report(bad)}"


def assert_stats_close(res, ref, tol, what):
    """Final statistics: maxima to 10*tol absolute, RMS to 10*tol relative."""
    bad = []
    lines = []
    for n in R.STATS:
        fmu_v = float(res[n][-1])
        ref_v = ref[n]
        err = abs(fmu_v - ref_v)
        bound = 10 * tol * (abs(ref_v) if n == "a_z_s_rms" else 1.0)
        lines.append(f"{n}: fmu {fmu_v:.10g} ref {ref_v:.10g} err {err:.2e}")
        if not err <= bound:
            bad.append(f"{n}: fmu {fmu_v!r} ref {ref_v!r} err {err:.3e} > {bound:.1e}")
    print(f"{what}: " + "; ".join(lines))
    assert not bad, f"{what}: " + "; ".join(bad)


# ---------------------------------------------------------------------------
# (1) validation
# ---------------------------------------------------------------------------

def test_validate_fmu_api(fmu_path):
    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "\n".join(problems)


def test_validate_fmu_cli(fmu_path):
    p = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "No problems found." in p.stdout, p.stdout + p.stderr


def test_default_experiment_in_model_description(model_description):
    de = model_description.defaultExperiment
    assert de is not None
    assert float(de.startTime or 0.0) == 0.0
    assert float(de.stopTime) == 20.0
    assert float(de.tolerance) == 1e-6
    assert float(de.stepSize) == 1e-3
    assert model_description.coSimulation.modelIdentifier == "FullCar"


# ---------------------------------------------------------------------------
# (2) default experiment vs reference
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fmu_default(fmu_unzipped, model_description):
    return run_fmu(fmu_unzipped, model_description)


@pytest.fixture(scope="module")
def ref_default(reference_run):
    return reference_run()


def test_default_experiment_matches_reference(fmu_default, ref_default):
    assert_positions_close(fmu_default, ref_default, 1e-5, "default experiment, tol 1e-6")


def test_default_experiment_statistics(fmu_default, ref_default):
    assert_stats_close(fmu_default, ref_default, 1e-6, "default experiment statistics")
    # before the window opens the statistics are 0
    w = fmu_default["time"] < R.DEFAULTS["stats_t_start"]
    for n in R.STATS:
        assert np.all(fmu_default[n][w] == 0.0), n


def test_default_road_outputs_are_the_square_wave(fmu_default, ref_default):
    for c in CORNERS:
        bad = np.nonzero(fmu_default["road_" + c] != ref_default["road_" + c])[0]
        assert bad.size == 0, (f"road_{c} differs at {bad.size} points, first t={fmu_default['time'][bad[0]]}: "
                               f"fmu {fmu_default['road_' + c][bad[0]]} ref {ref_default['road_' + c][bad[0]]}")
    assert fmu_default["road_fl"][0] == R.DEFAULTS["road_h"]  # right-continuous at t = 0


def test_default_symmetry(fmu_default):
    assert np.all(fmu_default["phi"] == 0.0)
    assert np.array_equal(fmu_default["z_u_fl"], fmu_default["z_u_fr"])
    assert np.array_equal(fmu_default["z_u_rl"], fmu_default["z_u_rr"])


def test_default_derived_outputs(fmu_default, ref_default):
    """Deflections follow the positions (10 * tol absolute); velocities and tire
    forces are only sanity-checked (1e-3 of their range: docs/MODEL.md section 7
    bounds positions)."""
    bad = []
    for n in ["defl_" + c for c in CORNERS]:
        e = float(np.max(np.abs(fmu_default[n] - ref_default[n])))
        if not e <= 1e-5:
            bad.append(f"{n}: {e:.3e} > 1e-5")
    for n in list(R.VELOCITIES) + ["f_tire_" + c for c in CORNERS] + ["a_z_s", "a_theta"]:
        scale = float(np.max(np.abs(ref_default[n])))
        e = float(np.max(np.abs(fmu_default[n] - ref_default[n])))
        print(f"{n}: max abs diff {e:.3e} (range {scale:.3e})")
        if not e <= 1e-3 * scale:
            bad.append(f"{n}: {e:.3e} (range {scale:.3g})")
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("tol", [1e-4, 1e-8, 1e-9])
def test_tolerance_means_what_it_says(fmu_unzipped, model_description, ref_default, tol):
    """docs/MODEL.md section 7: at tolerance tol the max abs position error is at most 10 * tol."""
    res = run_fmu(fmu_unzipped, model_description, tol=tol)
    assert_positions_close(res, ref_default, 10 * tol, f"default experiment, tol {tol:g}")


def test_one_large_step_statistics(fmu_unzipped, model_description, ref_default):
    """docs/MODEL.md section 6: statistics exact to the solver tolerance, also with
    one 20 s doStep."""
    res = run_fmu(fmu_unzipped, model_description, output_interval=20.0)
    assert len(res) == 2
    assert_stats_close(res, ref_default, 1e-6, "one doStep of 20 s")
    for n in POSITIONS:
        e = abs(float(res[n][-1]) - ref_default["final_state"][n])
        assert e <= 1e-5, f"{n} at t=20 after one doStep: error {e:.3e}"


def test_road_edges_on_communication_points(fmu_unzipped, model_description, reference_run):
    """f = 8 Hz and a step of 2**-10 s: every road edge (n/16 s) falls exactly on a
    communication point. Road and tire force outputs there take the value after
    the edge (docs/MODEL.md section 6, last paragraph); positions stay within 10 * tol."""
    h = 2.0 ** -10
    t_end = 2.0
    sv = {"road_f": 8.0, "road_alpha": 90.0, "road_beta": 180.0, "stats_t_start": 1.0}
    res = run_fmu(fmu_unzipped, model_description, stop_time=t_end, output_interval=h,
                  start_values=sv)
    t_out = np.arange(int(round(t_end / h)) + 1) * h
    ref = reference_run(params=sv, t_end=t_end, t_out=t_out)
    assert np.array_equal(res["time"], t_out)
    on_edge = np.isin(t_out, R.square_road_edges(sv, t_end))
    assert on_edge.sum() >= 60  # fl=rl edges at n/16 s, fr=rr edges half-way between
    for c in CORNERS:
        bad = np.nonzero(res["road_" + c] != ref["road_" + c])[0]
        assert bad.size == 0, (f"road_{c} differs at t={res['time'][bad[:4]]} "
                               f"(fmu {res['road_' + c][bad[:4]]}, ref {ref['road_' + c][bad[:4]]})")
        e = np.abs(res["f_tire_" + c] - ref["f_tire_" + c])
        k = int(np.argmax(e))
        assert e[k] <= 10.0, f"f_tire_{c}: {e[k]:.3g} N off at t={t_out[k]} (edge: {on_edge[k]})"
    assert_positions_close(res, ref, 1e-5, "edges on communication points, tol 1e-6")


# ---------------------------------------------------------------------------
# (5) non-default sigma / alpha / beta
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ref_asym(reference_run):
    return reference_run(params=ASYM)


def test_asymmetric_road_matches_reference(fmu_unzipped, model_description, ref_asym):
    res = run_fmu(fmu_unzipped, model_description, start_values=ASYM)
    assert_positions_close(res, ref_asym, 1e-5, "sigma=2 alpha=90 beta=45, tol 1e-6")
    assert_stats_close(res, ref_asym, 1e-6, "sigma=2 alpha=90 beta=45 statistics")


def test_asymmetric_road_tol_1e8(fmu_unzipped, model_description, ref_asym):
    res = run_fmu(fmu_unzipped, model_description, start_values=ASYM, tol=1e-8)
    assert_positions_close(res, ref_asym, 1e-7, "sigma=2 alpha=90 beta=45, tol 1e-8")


def test_initial_state_start_values(fmu_unzipped, model_description, reference_run):
    y0 = {"z_s_0": 0.02, "phi_0": 0.01, "theta_0": -0.01, "z_u_fl_0": 0.01, "dz_u_rr_0": -0.3,
          "dphi_0": 0.1}
    p = dict(y0, road_h=0.0)
    res = run_fmu(fmu_unzipped, model_description, stop_time=3.0, start_values=p)
    ref = reference_run(params=p, t_end=3.0)
    assert res["z_s"][0] == 0.02 and res["dz_u_rr"][0] == -0.3
    assert_positions_close(res, ref, 1e-5, "initial state, zero road")


# ---------------------------------------------------------------------------
# (3) external road
# ---------------------------------------------------------------------------

def _input_array(times, road_rows):
    dtype = [("time", np.float64)] + [("road_in_" + c, np.float64) for c in CORNERS] \
        + [("f_act_" + c, np.float64) for c in CORNERS]
    sig = np.zeros(len(times), dtype=dtype)
    sig["time"] = times
    for j, c in enumerate(CORNERS):
        sig["road_in_" + c] = road_rows[:, j]
    return sig


def random_step_road(t_end=10.0, h=1e-3, every=50, seed=7):
    """A random walk of road heights (per corner), each level held for `every`
    communication steps. Returns the FMPy input table and the reference table."""
    rng = np.random.default_rng(seed)
    n = int(round(t_end / h))
    k_change = np.arange(0, n, every)
    t_change = k_change * h  # the same floats as FMPy's communication points
    levels = np.cumsum(rng.uniform(-0.02, 0.02, size=(len(k_change), 4)), axis=0)
    levels = np.clip(levels, -0.06, 0.06)
    # FMPy input table: a step at t_k is two rows (t_k, old) (t_k, new)
    times = [t_change[0]]
    rows = [levels[0]]
    for i in range(1, len(t_change)):
        times += [t_change[i], t_change[i]]
        rows += [levels[i - 1], levels[i]]
    times.append(t_end)
    rows.append(levels[-1])
    return (np.array(times), np.array(rows)), {"time": t_change, "values": levels}


def test_external_road_random_steps(fmu_unzipped, model_description, reference_run):
    t_end = 10.0
    (times, rows), table = random_step_road(t_end)
    sv = {"road_mode": 0, "stats_t_start": 5.0}
    res = run_fmu(fmu_unzipped, model_description, stop_time=t_end, start_values=sv,
                  input=_input_array(times, rows))
    ref = reference_run(params=sv, t_end=t_end, road=table)
    # FMPy samples the outputs after doStep(t_k - h, h) and before it sets the
    # inputs of the next step: the road output at t_k is the value held over the
    # step that ended there
    for j, c in enumerate(CORNERS):
        expect = np.concatenate([ref["road_" + c][:1], ref["road_" + c][:-1]])
        bad = np.nonzero(np.abs(res["road_" + c] - expect) > 1e-15)[0]  # FMPy interpolates
        assert bad.size == 0, f"road_{c} output differs from the input at t={res['time'][bad[:5]]}"
    assert_positions_close(res, ref, 1e-5, "external random-step road, tol 1e-6")
    assert_stats_close(res, ref, 1e-6, "external random-step road statistics")


def test_external_road_piecewise_linear_with_derivatives(fmu_unzipped, model_description,
                                                         reference_run):
    """Continuous piecewise-linear road with knots on the communication grid. The
    master sets the road and its slope before every doStep
    (fmi2SetRealInputDerivatives, canInterpolateInputs) and the FMU extrapolates
    linearly. (A hand-written FMU2Slave loop: FMPy 0.3's simulate_fmu sizes its
    derivative buffer for 9 inputs and cannot set derivatives of our 8.)"""
    from fmpy.fmi2 import FMU2Slave
    md = model_description
    assert md.coSimulation.canInterpolateInputs, \
        "docs/MODEL.md section 8 promises canInterpolateInputs"
    vr = {v.name: v.valueReference for v in md.modelVariables}
    t_end, h, every = 5.0, 1e-3, 100
    rng = np.random.default_rng(11)
    n = int(round(t_end / h))
    tk = np.arange(0, n + 1, every) * h
    vk = np.clip(np.cumsum(rng.uniform(-0.015, 0.015, size=(len(tk), 4)), axis=0), -0.05, 0.05)
    vk[0] = 0.0
    slopes = np.diff(vk, axis=0) / np.diff(tk)[:, None]
    road_vr = [vr["road_in_" + c] for c in CORNERS]
    out_vr = [vr[p] for p in POSITIONS]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmu_unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pwl_road")
    fmu.instantiate()
    try:
        fmu.setupExperiment(tolerance=1e-6, startTime=0.0, stopTime=t_end)
        fmu.setInteger([vr["road_mode"]], [0])
        fmu.setReal([vr["stats_t_start"]], [2.0])
        fmu.enterInitializationMode()
        fmu.setReal(road_vr, list(vk[0]))
        fmu.exitInitializationMode()
        Y = np.zeros((n + 1, 7))
        Y[0] = fmu.getReal(out_vr)
        for k in range(n):
            t = k * h
            i = min(k // every, len(slopes) - 1)
            v = vk[i] + slopes[i] * (t - tk[i])
            fmu.setReal(road_vr, list(v))
            fmu.setRealInputDerivatives(road_vr, [1] * 4, list(slopes[i]))
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            Y[k + 1] = fmu.getReal(out_vr)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    times = np.arange(n + 1) * h
    res = {"time": times}
    for j, p in enumerate(POSITIONS):
        res[p] = Y[:, j]
    ref = reference_run(params={"road_mode": 0, "stats_t_start": 2.0}, t_end=t_end, t_out=times,
                        road={"time": tk[:-1], "values": vk[:-1], "derivatives": slopes})
    assert_positions_close(res, ref, 1e-5, "external piecewise-linear road with derivatives, tol 1e-6")


# ---------------------------------------------------------------------------
# (4) FMPy == Rust-native runner
# ---------------------------------------------------------------------------

def run_native(repo_root, tmp_path, tol=1e-6, t_end=20.0, step=1e-3, sets=None):
    out = tmp_path / "native.csv"
    cmd = ["cargo", "run", "--release", "--quiet", "--example", "native_run", "--",
           "--out", str(out), "--tol", repr(tol), "--t-end", repr(t_end), "--step", repr(step)]
    for k, v in (sets or {}).items():
        cmd += ["--set", f"{k}={v}"]
    p = subprocess.run(cmd, cwd=repo_root, capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    with open(out, newline="") as f:
        rd = csv.reader(f)
        header = next(rd)
        data = np.array([[float(x) for x in row] for row in rd])
    return {n: data[:, i] for i, n in enumerate(header)}, p.stderr.strip()


def assert_same_run(res, nat, what):
    assert nat["time"].shape == res["time"].shape, f"{what}: {nat['time'].shape} vs {res['time'].shape} rows"
    assert np.allclose(nat["time"], res["time"], rtol=0, atol=1e-12)
    lines, bad = [], []
    for n in POSITIONS:
        scale = float(np.max(np.abs(res[n])))
        d = float(np.max(np.abs(nat[n] - res[n])))
        lines.append(f"{n}: {d:.2e}")
        if not d <= 1e-12 * scale + 1e-300:
            k = int(np.argmax(np.abs(nat[n] - res[n])))
            bad.append(f"{n}: max diff {d:.3e} (scale {scale:.3e}) first at t={res['time'][k]:.3f}")
    print(f"{what}: FMPy vs native max |diff|: " + ", ".join(lines))
    assert not bad, f"{what}: FMPy and native runs differ: " + "; ".join(bad) + stale_fmu_hint()


def stale_fmu_hint():
    """A note for failure messages when the FMU is older than the Rust sources
    (the native runner is rebuilt by cargo, the FMU only by `cargo xtask bundle`)."""
    from conftest import FMU_PATH, REPO_ROOT
    try:
        fmu_t = FMU_PATH.stat().st_mtime
        newest = max((p for d in ("src", "modelDescription", "fmu_build", "examples")
                      for p in (REPO_ROOT / d).rglob("*.rs")), key=lambda p: p.stat().st_mtime)
    except (OSError, ValueError):
        return ""
    if newest.stat().st_mtime > fmu_t:
        return (f" [NOTE: {FMU_PATH.relative_to(REPO_ROOT)} is older than "
                f"{newest.relative_to(REPO_ROOT)}: rebuild it with `cargo xtask bundle`]")
    return ""


def test_native_runner_equals_fmpy_default(repo_root, tmp_path, fmu_default):
    nat, log = run_native(repo_root, tmp_path)
    print(log)
    assert_same_run(fmu_default, nat, "default experiment")


def test_native_runner_equals_fmpy_asymmetric(repo_root, tmp_path, fmu_unzipped, model_description):
    res = run_fmu(fmu_unzipped, model_description, start_values=ASYM)
    nat, log = run_native(repo_root, tmp_path, sets=ASYM)
    print(log)
    assert_same_run(res, nat, "sigma=2 alpha=90 beta=45")


# ---------------------------------------------------------------------------
# fixed-step RK4 smoke test
# ---------------------------------------------------------------------------

def test_rk4_solver_smoke(fmu_unzipped, model_description, ref_default):
    res = run_fmu(fmu_unzipped, model_description, start_values={"solver": 1, "rk4_step": 1e-4})
    errs = position_errors(res, ref_default)
    print("fixed-step RK4 (1e-4 s):", report(errs))
    for n in POSITIONS:
        assert np.all(np.isfinite(res[n])), n
    # a smoke test: RK4 at 0.1 ms stays within 1 mm / 1 mrad of the reference
    assert max(e for e, _ in errs.values()) < 1e-3
