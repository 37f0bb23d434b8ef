#!/usr/bin/env python3
"""How fast a small error grows with the unilateral tire (SPEC 1.7).

With ``tire_contact = 1`` the wheels leave the road under the default
excitation, and on some roads the motion is chaotic: an error made early in a
run grows, and no solver tolerance can carry a position error below that
growth. This tool measures it with the independent reference
(tests/python/reference.py, DOP853 at rtol 1e-12): for each road it runs the
model twice, once from rest and once with one initial position moved by
DELTA = 1e-10 m, and prints the largest difference of any position (m or
rad) over [0, t] for t = 1, 2, 5, 10, 20 s, the first time it exceeds 1e-6 m,
the first times the growth max diff / DELTA exceeds 5 and 50, and the
growth over the 20 s. The horizons of the FMU accuracy tests with contact on
(tests/python/test_contact.py) come from this table: on an asymmetric road,
a horizon well before the growth reaches what the default road shows over
its whole 20 s (about 50, SPEC 1.7).

Run from the repository root (13 reference runs of 20 s, one per core:
about 12 minutes on 2 cores):

    .venv/bin/python tools/contact_chaos.py [--t-end 20] [--jobs 2]

It prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

# reference.py and test_contact.py (its external road) live with the tests, not in a package
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import reference as R  # noqa: E402

DELTA = 1e-10
THRESHOLD = 1e-6
CHECK_TIMES = (1.0, 2.0, 5.0, 10.0, 20.0)
#: growth factors whose first time is printed: 50 is what the default road
#: shows over its 20 s (SPEC 1.7: about 50-fold), where the FMU must still meet
#: 10 tol; the accuracy tests of asymmetric roads stop before the growth
#: reaches a tenth of it (5), to leave the FMU the same margin
GROWTHS = (5.0, 50.0)
#: (label, road parameters, perturbed initial position)
CASES = [
    ("default (alpha 0, beta 180)", {}, "z_s_0"),
    ("default (alpha 0, beta 180)", {}, "z_u_fl_0"),
    ("alpha 90, beta 180", {"road_alpha": 90.0, "road_beta": 180.0}, "z_u_fl_0"),
    ("alpha 45, beta 100", {"road_alpha": 45.0, "road_beta": 100.0}, "z_u_fl_0"),
    ("alpha 90, beta 45, sigma 2", {"road_alpha": 90.0, "road_beta": 45.0, "sigma": 2.0}, "z_u_fl_0"),
    ("alpha 180, beta 180", {"road_alpha": 180.0, "road_beta": 180.0}, "z_u_fl_0"),
    ("external (test_contact's step road)", {"road_mode": 0}, "z_u_fl_0"),
]


def _run(job):
    params, t_end = job
    road = None
    if params.get("road_mode") == 0:
        from test_contact import contact_step_road
        road = contact_step_road(t_end)[1]
    t0 = time.perf_counter()
    r = R.simulate(dict(params, tire_contact=1), t_end=t_end, road=road)
    return {n: r[n] for n in R.POSITIONS + ("time",)}, time.perf_counter() - t0


def growth(base, pert):
    """Running max over time of the largest position difference."""
    d = np.max(np.abs(np.array([pert[n] - base[n] for n in R.POSITIONS])), axis=0)
    return np.maximum.accumulate(d)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    t_end = args.t_end

    jobs, index = [], {}
    for label, road, var in CASES:
        key = tuple(sorted(road.items()))
        if key not in index:
            index[key] = len(jobs)
            jobs.append((road, t_end))
        jobs.append((dict(road, **{var: DELTA}), t_end))
    wall0 = time.perf_counter()
    with Pool(args.jobs) as pool:
        results = pool.map(_run, jobs)
    wall = time.perf_counter() - wall0

    times = [t for t in CHECK_TIMES if t <= t_end]
    cols = ["road", "perturbed"] + [f"max diff to {t:g} s" for t in times] \
        + [f"first > {THRESHOLD:g} m"] + [f"growth > {x:g} at" for x in GROWTHS] \
        + [f"growth over {t_end:g} s"]
    print("| " + " | ".join(cols) + " |")
    print("|" + " --- |" * len(cols))
    k = 0
    for label, road, var in CASES:
        base = results[index[tuple(sorted(road.items()))]][0]
        while jobs[k][0] != dict(road, **{var: DELTA}):
            k += 1
        pert = results[k][0]
        k += 1
        g = growth(base, pert)
        t = base["time"]
        cells = [f"{g[np.searchsorted(t, tc - 1e-9)]:.1e}" for tc in times]
        over = np.nonzero(g > THRESHOLD)[0]
        first = f"{t[over[0]]:.2f} s" if over.size else "never"
        horizons = []
        for x in GROWTHS:
            big = np.nonzero(g > x * DELTA)[0]
            horizons.append(f"{t[big[0]]:.2f} s" if big.size else "never")
        row = [label, f"{var[:-2]} + {DELTA:g} m"] + cells + [first] + horizons + [f"{g[-1] / DELTA:.0f}"]
        print("| " + " | ".join(row) + " |")
    runs = ", ".join(f"{r[1]:.0f} s" for r in results)
    print(f"\n{len(jobs)} reference runs of {t_end:g} s with tire_contact = 1 (rtol 1e-12), "
          f"wall {wall:.0f} s on {args.jobs} processes; each run: {runs}")


if __name__ == "__main__":
    main()
