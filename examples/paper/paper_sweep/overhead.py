"""The cost of distribution: the same points run serially in this process,
on a LocalCluster, and on a cluster of separately started processes on
127.0.0.1 (localhost.LocalhostCluster), each into a fresh folder; per point,
the wall time of the worker slots not spent inside the FMU."""

from __future__ import annotations

import tempfile
import time

from . import STATS
from . import engine as E
from .config import Execution, SweepConfig
from .cost import sample_points
from .localhost import LocalhostCluster


def _one(label, points, fmu, ex: Execution):
    with tempfile.TemporaryDirectory(prefix="fullcar_overhead_") as out:
        s = E.run_points(points, SweepConfig(stats=STATS), out, fmu, ex, label=label)
    slots = s["workers"]
    busy = s["sweep_s"] * slots
    return {"where": label, "chunk": s["chunk"], "workers": slots, "points": s["run"],
            "failed": s["failed"], "setup_s": s["setup_s"], "sweep_s": s["sweep_s"],
            "fmu_ms_per_point": s["fmu_ms_mean"],
            "overhead_ms_per_point": (busy - s["fmu_wall_s"]) / s["run"] * 1e3,
            "wall_ms_per_point": s["sweep_s"] / s["run"] * 1e3}


def measure(fmu, n_points=400, workers=2, chunks=(None, 1)):
    points = sample_points(n_points)
    rows = [_one("serial", points, fmu, Execution(serial=True, quiet=True))]
    for chunk in chunks:
        rows.append(_one("LocalCluster", points, fmu,
                         Execution(workers=workers, chunk=chunk, quiet=True)))
    t0 = time.perf_counter()
    with LocalhostCluster(n_workers=workers) as c:
        start = time.perf_counter() - t0
        for chunk in chunks:
            r = _one("localhost cluster", points, fmu,
                     Execution(scheduler=c.address, chunk=chunk, quiet=True))
            r["cluster_start_s"] = start
            rows.append(r)
    print(f"overhead: {len(points)} points of the paper grid (20 s runs, tolerance 1e-6), "
          f"{workers} workers x 1 thread; overhead = (sweep wall x workers - FMU wall time in "
          f"the workers) / points")
    print(f"{'where':>18} {'chunk':>5} {'setup s':>8} {'sweep s':>8} {'wall ms/pt':>10} "
          f"{'FMU ms/pt':>9} {'overhead ms/pt':>14}")
    for r in rows:
        print(f"{r['where']:>18} {r['chunk']:>5} {r['setup_s']:>8.2f} {r['sweep_s']:>8.2f} "
              f"{r['wall_ms_per_point']:>10.2f} {r['fmu_ms_per_point']:>9.2f} "
              f"{r['overhead_ms_per_point']:>14.2f}")
    if any(r["failed"] for r in rows):
        print("overhead: some points failed; the figures above leave them out")
    return rows
