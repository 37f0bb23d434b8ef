"""FMPy tests of target/fmu/FullCar.fmu with the unilateral tire (SPEC 1.7)
and the ride metrics (SPEC 1.8), against the independent reference
(reference.py).

The FMU's variables for these: parameters ``tire_contact`` (Integer, 0
linear tire, 1 unilateral; default 0), ``g`` (Real, 9.81) and
``ride_metrics`` (Boolean, default true); outputs ``tire_load_*``,
``tire_load_min_*``, ``airborne_time_*``, ``a_z_s_wrms``,
``f_tire_dyn_rms_*`` and ``defl_max_*``. The window statistics read 0 before
stats_t_start; with ride_metrics false the last three read 0.

Horizons. With contact on the motion can be chaotic, and no tolerance can
carry an error through a growth it cannot outrun (SPEC 1.7).
tools/contact_chaos.py measures the growth of a 1e-10 m change at t = 0 with
the reference: 48-fold at most over the whole 20 s on the default road (so
the accuracy test runs the 20 s there), but on the two asymmetric roads here
it passes 5-fold at 6.0 s (alpha 90, beta 180) and 5.3 s (alpha 45, beta
100), 50-fold at 10.1 s and 7.7 s, and reaches 1e-5 m by 20 s. Their tests
stop at ASYM_HORIZON = 4 s, where the growth is below 3: a tenth of what the
default road's 20 s ask of the FMU, with room to spare. The external step
road does not amplify at all (the change decays), but its reference is the
dearest per second (a restart every 50 ms): the same 4 s.

Tolerances follow SPEC 3 (max abs position error <= 10 tol, statistics at
1e-8 to 1e-6 relative); they are not to be loosened: a failure means the FMU
or the reference is wrong.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import reference as R
from test_fmpy import _input_array, assert_positions_close, random_step_road, run_fmu
from test_reference import LONG_CONTACT

CORNERS = R.CORNERS
TOLS = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
CONTACT = {"tire_contact": 1}
#: two roads whose corners are all out of phase (tools/contact_chaos.py)
ASYM_ROADS = {
    "a90_b180": {"road_alpha": 90.0, "road_beta": 180.0, "sigma": 1.0},
    "a45_b100": {"road_alpha": 45.0, "road_beta": 100.0, "sigma": 1.0},
}
#: the first seconds of an asymmetric road, where a small error grows less
#: than 3-fold (see the module docstring)
ASYM_HORIZON = 4.0
#: the external step road is scaled so that the wheels do leave it (test_fmpy's
#: steps of up to 2 cm lift a wheel only a few times in 6 s)
EXTERNAL_SCALE = 2.5
#: the tolerance of SPEC 3's comparison of statistics (1e-6 relative)
STATS_TOL = 1e-8

CONTACT_OUTPUTS = tuple(f"tire_load_{c}" for c in CORNERS) + R.CONTACT_STATS
RIDE_OUTPUTS = R.RIDE_STATS


def contact_step_road(t_end):
    """test_fmpy's random step road (seed 7), its levels times EXTERNAL_SCALE:
    (FMPy input rows, reference table)."""
    (times, rows), table = random_step_road(t_end, seed=7)
    return (times, rows * EXTERNAL_SCALE), {"time": table["time"],
                                           "values": table["values"] * EXTERNAL_SCALE}


_FMU_RUNS: dict = {}


def fmu_run(fmu_unzipped, md, **kw):
    """run_fmu, memoised per session by its arguments (several tests compare
    the same FMU run with different things)."""
    from conftest import _key
    sig = kw.get("input")
    k = _key({n: v for n, v in kw.items() if n != "input"}) \
        + ("" if sig is None else hashlib.sha256(np.ascontiguousarray(sig).tobytes()).hexdigest())
    if k not in _FMU_RUNS:
        _FMU_RUNS[k] = run_fmu(fmu_unzipped, md, **kw)
    return _FMU_RUNS[k]


def _scale(name, params):
    """The size a statistic's error is measured against: its own value, or
    for a value that may be 0 the natural scale of its kind."""
    if name.startswith("tire_load_min_"):
        j = CORNERS.index(name.rsplit("_", 1)[1])
        return R.static_wheel_loads(params)[j]
    return 0.0


def compare_statistics(got: dict, ref: dict, names, rel, params, what):
    """got[n] vs ref[n] within rel relative (of |ref| or the kind's scale); a
    reference of exactly 0 for airborne_time (contact 0) must be exactly 0."""
    bad, lines = [], []
    for n in names:
        g, w = float(got[n]), float(ref[n])
        if n.startswith("airborne_time_") and w == 0.0 and params.get("tire_contact", 0) == 0:
            ok = g == 0.0
        else:
            scale = max(abs(w), _scale(n, params))
            ok = abs(g - w) <= rel * scale or abs(g - w) <= 1e-12
        lines.append(f"{n}: fmu {g:.12g} ref {w:.12g}")
        if not ok:
            bad.append(f"{n}: fmu {g!r} ref {w!r} diff {abs(g - w):.3e}")
    print(f"{what}: " + "; ".join(lines))
    assert not bad, f"{what}: " + "; ".join(bad)


def final(res):
    return {n: float(res[n][-1]) for n in res.dtype.names}


# ---------------------------------------------------------------------------
# the interface
# ---------------------------------------------------------------------------

def test_contact_variables_in_model_description(model_description):
    """SPEC 1.7-1.8: the three parameters with their types and defaults, the
    outputs, each with a unit and a description (SPEC 2)."""
    v = {x.name: x for x in model_description.modelVariables}
    want = {"tire_contact": ("Integer", 0), "g": ("Real", 9.81), "ride_metrics": ("Boolean", True)}
    for name, (typ, start) in want.items():
        assert name in v, f"parameter {name} missing"
        x = v[name]
        assert x.type == typ, f"{name}: {x.type}"
        assert x.causality == "parameter", f"{name}: {x.causality}"
        if typ == "Boolean":
            assert str(x.start).lower() in ("true", "1"), f"{name} start {x.start!r}"
        else:
            assert float(x.start) == start, f"{name} start {x.start!r}"
        assert x.description, name
    for name in CONTACT_OUTPUTS + RIDE_OUTPUTS:
        assert name in v, f"output {name} missing"
        x = v[name]
        assert x.causality == "output" and x.type == "Real", name
        assert x.unit or x.declaredType is not None, f"{name} has no unit"
        assert x.description, name
    assert v["g"].unit or v["g"].declaredType is not None


# ---------------------------------------------------------------------------
# accuracy with contact (SPEC 3 with SPEC 1.7's horizons)
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ref_contact(reference_run):
    """Default road, contact 1, ride metrics, 20 s (shared with test_reference)."""
    return reference_run(**LONG_CONTACT)


@pytest.fixture(scope="module")
def ref_plain_ride(reference_run):
    """Default road, contact 0, ride metrics, 20 s. At rtol 1e-11, a third
    cheaper: it serves statistics and tire loads only (the positions of
    contact 0 come from test_fmpy's rtol 1e-12 run), and those agree with
    rtol 1e-12 to ~1e-11 relative (test_reference)."""
    return reference_run(ride_metrics=True, rtol=1e-11, atol=1e-12)


def test_contact_reference_flies(ref_contact):
    """A precondition of the tests below: with contact 1 the default road lifts
    every wheel, many times, inside the window."""
    assert ref_contact["info"]["n_contact_events"] > 200
    for c in CORNERS:
        assert ref_contact["airborne_time_" + c] > 1.0, c
        assert ref_contact["tire_load_min_" + c] == 0.0, c


def test_contact_tolerance_sweep_default_road(fmu_unzipped, model_description, ref_contact):
    """Contact 1 on the default road over the whole 20 s: max abs position
    error <= 10 tol for tol 1e-4 ... 1e-9 (small errors grow about 50-fold
    there, SPEC 1.7)."""
    for tol in TOLS:
        res = fmu_run(fmu_unzipped, model_description, start_values=CONTACT, tol=tol)
        assert_positions_close(res, ref_contact, 10 * tol, f"contact 1, default road, tol {tol:g}")


@pytest.mark.parametrize("case", sorted(ASYM_ROADS))
def test_contact_tolerance_sweep_asymmetric(fmu_unzipped, model_description, reference_run, case):
    """Contact 1 on an asymmetric road over the first ASYM_HORIZON seconds."""
    sv = dict(ASYM_ROADS[case], **CONTACT)
    ref = reference_run(params=sv, t_end=ASYM_HORIZON)
    assert ref["info"]["n_contact_events"] > 20
    for tol in TOLS:
        res = fmu_run(fmu_unzipped, model_description, stop_time=ASYM_HORIZON, start_values=sv, tol=tol)
        assert_positions_close(res, ref, 10 * tol, f"contact 1, {case}, first {ASYM_HORIZON:g} s, tol {tol:g}")


@pytest.fixture(scope="module")
def external_case(reference_run):
    t_end = ASYM_HORIZON
    (times, rows), table = contact_step_road(t_end)
    sv = {"road_mode": 0, "stats_t_start": 1.0, **CONTACT}
    ref = reference_run(params=sv, t_end=t_end, road=table, ride_metrics=True)
    return t_end, _input_array(times, rows), sv, ref


def test_contact_tolerance_sweep_external_road(fmu_unzipped, model_description, external_case):
    """Contact 1 on the external step road, window inside the run: positions
    within 10 tol at every tolerance, the window statistics at 1e-8 within
    1e-6 relative."""
    t_end, sig, sv, ref = external_case
    assert ref["info"]["n_contact_events"] > 10
    assert max(ref["airborne_time_" + c] for c in CORNERS) > 0.05
    for tol in TOLS:
        res = fmu_run(fmu_unzipped, model_description, stop_time=t_end, start_values=sv, input=sig, tol=tol)
        assert_positions_close(res, ref, 10 * tol, f"contact 1, external road, tol {tol:g}")
        if tol == STATS_TOL:
            compare_statistics(final(res), ref, R.STATS + R.NEW_STATS, 1e-6, sv,
                               f"external road statistics, tol {tol:g}")


# ---------------------------------------------------------------------------
# the new statistics
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("contact", [0, 1])
def test_new_statistics_one_large_step(fmu_unzipped, model_description, ref_contact, ref_plain_ride,
                                       contact):
    """SPEC 1.6-1.8: at tol 1e-8 with one doStep of 20 s, every statistic
    (the paper's, the contact ones, the ride metrics) agrees with the
    reference to 1e-6 relative; airborne_time is exactly 0 with contact 0."""
    ref = ref_contact if contact else ref_plain_ride
    sv = {"tire_contact": contact}
    res = fmu_run(fmu_unzipped, model_description, start_values=sv, tol=STATS_TOL, output_interval=20.0)
    assert len(res) == 2
    compare_statistics(final(res), ref, R.STATS + R.NEW_STATS, 1e-6, sv,
                       f"contact {contact}, one 20 s doStep, tol {STATS_TOL:g}")


def step_pattern_bound(name, tol, value, params):
    """How far a statistic may move between two runs at tolerance tol whose
    positions are each within 10 tol of the truth (SPEC 3), by kind, as
    test_fmpy.assert_stats_close holds the paper's statistics: a maximum of a
    length 10 tol, a load k_tire x 10 tol, an RMS 10 tol relative; the time
    airborne 100 tol relative (each lift-off and touchdown moves by the
    position error over the wheel's speed there, ~1 m/s, and there are ~200
    flights in the window). A statistic taken at the communication points
    instead of exactly would miss by ~1e-3 relative."""
    if name.startswith("defl_max_"):
        return 10 * tol
    if name.startswith("tire_load_min_"):
        j = CORNERS.index(name.rsplit("_", 1)[1])
        return R.DEFAULTS["k_tire_front" if j < 2 else "k_tire_rear"] * 10 * tol
    if name.startswith("airborne_time_"):
        return 100 * tol * abs(value)
    return 10 * tol * abs(value)


@pytest.mark.parametrize("contact", [0, 1])
def test_ride_metrics_do_not_depend_on_the_step_pattern(fmu_unzipped, model_description, contact):
    """SPEC 1.8: the statistics are exact to the solver tolerance, not to the
    sampling: one doStep of 20 s and 20 000 doSteps of 1 ms agree within
    step_pattern_bound; with contact 0 the time airborne is exactly 0 in
    both."""
    sv = {"tire_contact": contact}
    one = final(fmu_run(fmu_unzipped, model_description, start_values=sv, tol=STATS_TOL,
                        output_interval=20.0))
    many = final(fmu_run(fmu_unzipped, model_description, start_values=sv, tol=STATS_TOL))
    bad, lines = [], []
    for n in R.RIDE_STATS + R.CONTACT_STATS:
        d = abs(many[n] - one[n])
        bound = step_pattern_bound(n, STATS_TOL, one[n], sv)
        lines.append(f"{n}: {one[n]:.12g} diff {d:.2e} (bound {bound:.1e})")
        if n.startswith("airborne_time_") and not contact:
            ok = one[n] == 0.0 and many[n] == 0.0
        else:
            ok = d <= bound
        if not ok:
            bad.append(f"{n}: one step {one[n]!r}, 1 ms steps {many[n]!r}, diff {d:.3e} > {bound:.1e}")
    print(f"contact {contact}, 20000 x 1 ms vs one 20 s doStep: " + "; ".join(lines))
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("contact", [0, 1])
def test_contact_outputs_along_the_run(fmu_unzipped, model_description, ref_contact, ref_plain_ride,
                                       contact):
    """At every communication point (tol 1e-8, 1 ms): tire_load = L0 - f_tire
    with L0 of SPEC 1.7; with contact 1 it is >= 0 and exactly 0 where
    k_tire v >= L0 (v from the FMU's own z_u and road outputs); the loads
    within k_tire x 10 tol of the reference (they follow the positions); the
    histories of every window statistic 0 before stats_t_start and within
    1e-6 (relative to the final value) of the reference's."""
    ref = ref_contact if contact else ref_plain_ride
    sv = {"tire_contact": contact}
    res = fmu_run(fmu_unzipped, model_description, start_values=sv, tol=STATS_TOL)
    assert np.array_equal(res["time"], ref["time"])
    L0 = R.static_wheel_loads(sv)
    bad = []
    for j, c in enumerate(CORNERS):
        k = R.DEFAULTS["k_tire_front" if j < 2 else "k_tire_rear"]
        load = res["tire_load_" + c]
        np.testing.assert_allclose(load + res["f_tire_" + c], L0[j], rtol=1e-12, err_msg=c)
        e = float(np.max(np.abs(load - ref["tire_load_" + c])))
        print(f"contact {contact}: tire_load_{c} max |fmu - ref| {e:.3e} N")
        if not e <= k * 10 * STATS_TOL:
            bad.append(f"tire_load_{c}: {e:.3e} N > {k * 10 * STATS_TOL:.3e}")
        if contact:
            assert np.all(load >= 0.0), c
            gap = k * (res["z_u_" + c] - res["road_" + c]) - L0[j]
            clear = np.abs(gap) > 1e-9 * L0[j]  # away from the rounding at the threshold
            assert np.all(load[clear & (gap > 0)] == 0.0), f"{c}: load in flight"
            assert np.all(load[clear & (gap < 0)] > 0.0), c
            assert np.count_nonzero(gap > 0) > 1000, c
        else:
            assert np.any(load < 0.0), c  # the linear tire pulls
    assert not bad, "; ".join(bad)
    w = res["time"] >= R.DEFAULTS["stats_t_start"]
    for n in R.CONTACT_STATS + R.RIDE_STATS:
        h, hr = res[n], ref["stats_history"][n]
        assert np.all(h[~w] == 0.0), f"{n} is not 0 before the window"
        scale = max(abs(ref[n]), _scale(n, sv), 1e-12)
        e = float(np.max(np.abs(h - hr)))
        if not e <= 1e-6 * scale:
            k = int(np.argmax(np.abs(h - hr)))
            bad.append(f"{n}: history off by {e:.3e} at t={res['time'][k]:.3f} (scale {scale:.3g})")
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("contact", [0, 1])
def test_ride_metrics_false(fmu_unzipped, model_description, reference_run, contact):
    """ride_metrics false: the three ride metrics read 0 throughout, the
    contact outputs are still there, and the positions are those of
    ride_metrics true to the tolerance (both within 10 tol of the reference)."""
    tol = 1e-6
    sv = {"tire_contact": contact}
    on = fmu_run(fmu_unzipped, model_description, start_values=sv, tol=tol)
    off = fmu_run(fmu_unzipped, model_description, start_values=dict(sv, ride_metrics=False), tol=tol)
    for n in RIDE_OUTPUTS:
        assert np.all(off[n] == 0.0), f"{n} with ride_metrics false"
        assert on[n][-1] > 0.0, n
    d = max(float(np.max(np.abs(off[n] - on[n]))) for n in R.POSITIONS)
    print(f"contact {contact}: max |pos(ride off) - pos(ride on)| = {d:.2e} at tol {tol:g}")
    assert d <= 10 * tol
    # contact 0: test_fmpy's default run (the same positions; no ride metrics needed)
    ref = reference_run(**LONG_CONTACT) if contact else reference_run()
    assert_positions_close(off, ref, 10 * tol, f"contact {contact}, ride_metrics false, tol {tol:g}")
    # the contact outputs do not depend on ride_metrics: the loads follow the
    # positions (k_tire x 10 tol each), the window statistics the reference
    for j, c in enumerate(CORNERS):
        k = R.DEFAULTS["k_tire_front" if j < 2 else "k_tire_rear"]
        e = float(np.max(np.abs(off["tire_load_" + c] - on["tire_load_" + c])))
        assert e <= k * 20 * tol, f"tire_load_{c}: ride off vs on {e:.3e} N"
    compare_statistics(final(off), ref, R.CONTACT_STATS, 100 * tol, sv,
                       f"contact {contact}, ride_metrics false, contact statistics at tol {tol:g}")
