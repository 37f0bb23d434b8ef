"""Per-run cost of the FMU alone: one FMU2Slave in this process, fmi2Reset
between runs, no Dask; optionally the accuracy cost of a looser tolerance
(statistics compared with runs at a tight reference tolerance)."""

from __future__ import annotations

import random
import statistics
import time
from pathlib import Path

from . import STATS
from . import engine as E
from . import worker as W
from .config import SweepConfig


def sample_points(n, seed=1):
    pts = E.grid([0.0, 0.5, 1.0, 1.5, 2.0], E.angles(10.0), E.angles(10.0))
    random.Random(seed).shuffle(pts)
    return pts[:n]


def measure(fmu, tolerances, n_points, stop_time=20.0, ref_tol=None):
    data = Path(fmu).read_bytes()
    sha = W.fmu_digest(data)
    pts = sample_points(n_points)
    runner = W.Runner(W.extracted(data, sha), "cost")
    out = {"points": len(pts), "stop_time": stop_time, "fmu_sha256": sha, "runs": []}

    def sweep(tol):
        cfg = SweepConfig(tolerance=tol, stop_time=stop_time, stats=STATS)
        runner.run(cfg, *pts[0])            # warm-up (page faults, caches)
        vals, ms, cpu, nfev = [], [], [], []
        t0 = time.perf_counter()
        for p in pts:
            v, c, w = runner.run(cfg, *p)
            vals.append(v)
            ms.append(w[0] * 1e3)
            cpu.append(w[1] * 1e3)
            nfev.append(c[0])
        total = time.perf_counter() - t0
        return vals, ms, cpu, nfev, total

    ref = None
    if ref_tol is not None:
        ref, ms, cpu, nfev, total = sweep(ref_tol)
        print(f"cost: reference tolerance {ref_tol:g}: {statistics.mean(ms):.2f} ms/run")
    print(f"cost: {len(pts)} grid points (random sample of the paper grid), {stop_time:g} s runs, "
          f"one FMU2Slave, fmi2Reset between runs")
    print(f"{'tolerance':>10} {'ms/run':>8} {'CPU ms':>8} {'median':>8} {'max':>8} {'nfev/run':>9} "
          f"{'us/nfev':>8} {'6845 runs / 2 cores':>20}" + ("   max rel. error of the statistics"
                                                             if ref else ""))
    for tol in tolerances:
        vals, ms, cpu, nfev, total = sweep(tol)
        per = total / len(pts)
        rec = {"tolerance": tol, "ms_per_run": per * 1e3, "ms_median": statistics.median(ms),
               "ms_max": max(ms), "cpu_ms_per_run": statistics.mean(cpu),
               "nfev_per_run": statistics.mean(nfev),
               "us_per_nfev": per * 1e6 / statistics.mean(nfev),
               "full_sweep_2cores_s": 6845 * per / 2}
        line = (f"{tol:>10g} {per * 1e3:>8.2f} {rec['cpu_ms_per_run']:>8.2f} {rec['ms_median']:>8.2f} {rec['ms_max']:>8.2f} "
                f"{rec['nfev_per_run']:>9.0f} {rec['us_per_nfev']:>8.3f} "
                f"{rec['full_sweep_2cores_s']:>18.1f} s")
        if ref:
            errs = {}
            for k, name in enumerate(STATS):
                e = [abs(v[k] - r[k]) / max(abs(r[k]), 1e-12) for v, r in zip(vals, ref)
                     if abs(r[k]) > 1e-9]
                ea = [abs(v[k] - r[k]) for v, r in zip(vals, ref)]
                errs[name] = {"max": max(e) if e else 0.0,
                              "median": statistics.median(e) if e else 0.0,
                              "max_abs": max(ea)}
            rec["rel_error_vs_reference"] = errs
            rec["reference_tolerance"] = ref_tol
            worst = max(errs, key=lambda n: errs[n]["max"])
            med = statistics.median([errs[n]["median"] for n in errs])
            line += (f"   {errs[worst]['max']:.1e} ({worst}, abs {errs[worst]['max_abs']:.1e}); "
                     f"median {med:.1e}")
        print(line)
        out["runs"].append(rec)
    runner.close()
    return out
