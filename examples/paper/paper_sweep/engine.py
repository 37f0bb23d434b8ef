"""Run a list of points on Dask (or serially), appending to a Store."""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

from . import worker as W
from .checks import check
from .config import Execution, SweepConfig
from .errors import UserError
from .store import Store, key


def grid(sigmas, alphas, betas):
    return [(float(s), float(a), float(b)) for s in sigmas for a in alphas for b in betas]


def angles(step, lo=0.0, hi=360.0):
    """lo, lo+step, ..., hi (inclusive when hi is a multiple of step)."""
    n = int(math.floor((hi - lo) / step + 1e-9))
    return [lo + k * step for k in range(n + 1)]


def unique(points):
    seen, out = set(), []
    for p in points:
        k = key(*p)
        if k not in seen:
            seen.add(k)
            out.append(p)
    return out


def default_workers():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _chunks(points, size):
    return [points[i:i + size] for i in range(0, len(points), size)]


def auto_chunk(n_points, n_workers):
    # about 0.5 s of work per task at ~16 ms a point, and at least 4 tasks
    # per worker so that the last tasks do not leave cores idle for long
    return max(1, min(32, math.ceil(n_points / (4 * max(1, n_workers)))))


class Progress:
    """tqdm bar (points done, rate, time left); plain lines when not a tty."""

    def __init__(self, total, initial_note="", quiet=False):
        self.total = total
        self.quiet = quiet
        self.bar = None
        if not quiet:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="run", dynamic_ncols=True, smoothing=0.1,
                            desc="sweep", file=sys.stderr, mininterval=0.5,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                                       "[{elapsed}<{remaining}, {rate_fmt}]{postfix}")
            if initial_note:
                self.bar.write(initial_note, file=sys.stderr)

    def update(self, n, errors=0):
        if self.bar is not None:
            if errors:
                self.bar.set_postfix_str(f"{errors} failed", refresh=False)
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_points(points, cfg: SweepConfig, out, fmu_path, ex: Execution = Execution(),
               label="run"):
    """Run every point of ``points`` not already finished in ``out``, with
    ``cfg``, where ``ex`` says.  Returns a summary dict (points asked,
    skipped, run, failed, wall times, rate).  A configuration the FMU does
    not take raises a ParameterError before anything runs or is written.
    """
    t_begin = time.perf_counter()
    check(fmu_path, cfg, points)
    fmu_bytes = Path(fmu_path).read_bytes()
    sha = W.fmu_digest(fmu_bytes)
    cfg = cfg.with_fmu(sha)
    quiet, chunk = ex.quiet, ex.chunk
    store = Store(out, cfg, fresh=ex.fresh)
    points = unique(points)
    todo = [p for p in points if key(*p) not in store.done]
    summary = {"label": label, "points": len(points), "skipped": len(points) - len(todo),
               "run": 0, "failed": 0, "tolerance": cfg.tolerance,
               "stop_time": cfg.stop_time, "overrides": dict(cfg.overrides),
               "first_failure": None, "load_failures": {}, "fmu_sha256": sha, "_fmu_ms": 0.0, "_fmu_cpu_ms": 0.0,
               "loadavg_before": _loadavg()}
    note = (f"{label}: {len(points)} points, {summary['skipped']} already in {store.path}, "
            f"{len(todo)} to run")
    cluster = client = None
    try:
        if not todo:
            if not quiet:
                print(note, file=sys.stderr)
            summary.pop("_fmu_ms")
            summary.pop("_fmu_cpu_ms")
            summary.update(wall_s=time.perf_counter() - t_begin, sweep_s=0.0, rate=0.0)
            return summary
        if ex.serial:
            n_workers = 1
            t_ready = time.perf_counter()
            chunk = chunk or 16
            bar = Progress(len(todo), note + " (serial, in this process)", quiet)
            try:
                for c in _chunks(todo, chunk):
                    rows = W.run_chunk(fmu_bytes, sha, cfg, c)
                    _account(summary, store, rows, bar)
            finally:
                bar.close()
                W.release()
        else:
            from dask.distributed import Client, LocalCluster, as_completed
            if ex.scheduler:
                from .remote import check_cluster
                client = Client(ex.scheduler, timeout="30s")
                check_cluster(client, ex.scheduler)
                info = client.scheduler_info(n_workers=-1) if _accepts_n_workers(client) \
                    else client.scheduler_info()
                n_workers = sum(w.get("nthreads", 1) for w in info["workers"].values())
                where = f"cluster {ex.scheduler} ({len(info['workers'])} workers, {n_workers} threads)"
            else:
                n_workers = ex.workers or default_workers()
                # the worker processes inherit an ignored SIGINT: Ctrl-C then
                # stops only this client, which saves and shuts them down
                main = threading.current_thread() is threading.main_thread()
                old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
                try:
                    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                           processes=True, dashboard_address=None,
                                           silence_logs=logging.ERROR)
                finally:
                    if main:
                        signal.signal(signal.SIGINT, old)
                client = Client(cluster)
                where = f"LocalCluster ({n_workers} workers x 1 thread)"
            t_ready = time.perf_counter()
            chunk = chunk or auto_chunk(len(todo), n_workers)
            fmu_future = client.scatter(fmu_bytes, broadcast=True)
            bar = Progress(len(todo), note + f" on {where}, {chunk} points a task", quiet)
            try:
                tag = f"fullcar-{label}-{os.getpid()}-{time.time_ns()}"
                futures, sizes = [], {}
                for i, c in enumerate(_chunks(todo, chunk)):
                    f = client.submit(W.run_chunk, fmu_future, sha, cfg, c, pure=False,
                                      key=f"{tag}-{i}")
                    futures.append(f)
                    sizes[f.key] = len(c)
                for fut in as_completed(futures):
                    try:
                        rows = fut.result()
                    except UserError:
                        raise
                    except Exception as e:   # noqa: BLE001 - a lost task fails its points only
                        n = sizes[fut.key]
                        _failed(summary, n, f"a task of {n} points: {type(e).__name__}: {e}", bar)
                        bar.update(n, summary["failed"])
                        continue
                    finally:
                        fut.release()
                    _account(summary, store, rows, bar)
            finally:
                bar.close()
        t_end = time.perf_counter()
        summary.update(workers=n_workers, chunk=chunk, setup_s=t_ready - t_begin,
                       sweep_s=t_end - t_ready, wall_s=t_end - t_begin,
                       rate=summary["run"] / (t_end - t_ready) if t_end > t_ready else 0.0)
        n = summary["run"]
        summary["fmu_ms_mean"] = (summary.pop("_fmu_ms") / n) if n else None
        summary["fmu_cpu_ms_mean"] = (summary.pop("_fmu_cpu_ms") / n) if n else None
        summary["fmu_wall_s"] = (summary["fmu_ms_mean"] or 0) * n / 1e3
        summary["fmu_cpu_s"] = (summary["fmu_cpu_ms_mean"] or 0) * n / 1e3
        summary["loadavg_after"] = _loadavg()
        store.log_run(summary)
        return summary
    except KeyboardInterrupt:
        print(f"\n{label}: interrupted; {len(store.done)} points are saved in {store.path}. "
              f"Run the same command again to resume.", file=sys.stderr)
        raise
    finally:
        store.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _loadavg():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


def _accepts_n_workers(client):
    import inspect
    try:
        return "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        return False


SHOWN_FAILURES = 10
"""Failures printed one by one as they come; the rest are only counted."""


def _failed(summary, n, text, bar):
    """Count n failed points; keep the first failure's text; print the first few."""
    if summary["first_failure"] is None:
        summary["first_failure"] = text
    shown = summary["failed"] < SHOWN_FAILURES
    summary["failed"] += n
    if shown:
        msg = f"failed: {text}"
        if summary["failed"] >= SHOWN_FAILURES:
            msg += f"\n(further failures are counted, not shown; results.csv has each message)"
        if bar.bar is not None:
            bar.bar.write(msg, file=sys.stderr)
        else:
            print(msg, file=sys.stderr)


def _account(summary, store, rows, bar):
    ok = store.append(rows)
    summary["run"] += ok
    summary["_fmu_ms"] += sum(r.get("fmu_ms", 0.0) for r in rows if r.get("status") == "ok")
    summary["_fmu_cpu_ms"] += sum(r.get("fmu_cpu_ms", 0.0) for r in rows if r.get("status") == "ok")
    for r in rows:
        if r.get("message", "").startswith(W.LOAD_FAILURE):
            w = summary["load_failures"].setdefault(r.get("worker", "?"),
                                                    {"points": 0, "reason": r["message"]})
            w["points"] += 1
        if r.get("status") != "ok":
            _failed(summary, 1, f"point sigma={r['sigma']:g} alpha={r['alpha']:g} "
                                f"beta={r['beta']:g} on {r.get('worker', '?')}: "
                                f"{r.get('message', '')}", bar)
    bar.update(len(rows), summary["failed"])
