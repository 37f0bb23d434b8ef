"""Issue 3 / docs/MODEL.md section 7: the tolerance means what it says, for several
bar stiffnesses and road phases and for an external road. At every tolerance
from 1e-4 to 1e-9 the max abs error of every position over the run, against
the independent scipy reference, is at most 10 x tol; at 1e-8 the permanent-
regime statistics agree with the reference to 1e-6 relative."""

import numpy as np
import pytest

import reference as R
from test_fmpy import _input_array, assert_positions_close, random_step_road, run_fmu

TOLS = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
CASES = {
    "sigma0_a180_b180": {"sigma": 0.0, "road_alpha": 180.0, "road_beta": 180.0},
    "sigma1.5_a270_b30": {"sigma": 1.5, "road_alpha": 270.0, "road_beta": 30.0},
    "sigma0.5_a45_b100": {"sigma": 0.5, "road_alpha": 45.0, "road_beta": 100.0},
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_tolerance_sweep_square_wave(fmu_unzipped, model_description, reference_run, case):
    params = CASES[case]
    ref = reference_run(params=params)
    for tol in TOLS:
        res = run_fmu(fmu_unzipped, model_description, start_values=params, tol=tol)
        assert_positions_close(res, ref, 10 * tol, f"{case}, tol {tol:g}")


@pytest.mark.parametrize("case", sorted(CASES))
def test_statistics_at_1e8_agree_to_1e6_relative(fmu_unzipped, model_description,
                                                  reference_run, case):
    params = CASES[case]
    ref = reference_run(params=params)
    # one 20 s doStep: the statistics do not depend on the sampling
    res = run_fmu(fmu_unzipped, model_description, start_values=params, tol=1e-8,
                  output_interval=20.0)
    bad = []
    for n in R.STATS:
        got, want = float(res[n][-1]), ref[n]
        scale = max(abs(want), 1e-12)
        rel = abs(got - want) / scale
        print(f"{case} {n}: fmu {got:.12g} ref {want:.12g} rel {rel:.2e}")
        # roll is exactly 0 only in symmetric cases; an absolute floor covers a 0 reference
        if not (rel <= 1e-6 or abs(got - want) <= 1e-12):
            bad.append(f"{n}: rel {rel:.2e}")
    assert not bad, f"{case}: " + "; ".join(bad)


def test_tolerance_sweep_external_road(fmu_unzipped, model_description, reference_run):
    t_end = 10.0
    (times, rows), table = random_step_road(t_end, seed=11)
    sv = {"road_mode": 0, "stats_t_start": 5.0, "sigma": 1.5}
    ref = reference_run(params=sv, t_end=t_end, road=table)
    for tol in TOLS:
        res = run_fmu(fmu_unzipped, model_description, stop_time=t_end, start_values=sv,
                      input=_input_array(times, rows), tol=tol)
        assert_positions_close(res, ref, 10 * tol, f"external road, tol {tol:g}")
        assert np.all(np.isfinite(res["z_s"]))
