"""Results file: one CSV row per point, appended (and flushed) as results
arrive, so an interrupted sweep keeps everything finished so far.

Layout of the output folder::

    results.csv   sigma, alpha, beta, <statistics>, solver_nfev, solver_steps,
                  fmu_ms, fmu_cpu_ms, worker, message, status
    sweep.json    the configuration the rows were made with (FMU digest,
                  tolerance, stop time, overrides, statistics)
    runs.json     one entry per `run` (points, wall time, rate), for the report
    sweep.lock    held (flock) by the sweep writing to the folder; it names
                  that sweep's process

A row counts as finished only when its last field, ``status``, reads ``ok``:
a line cut short by an interruption, or a point that failed, is dropped when
the file is reopened and the point runs again.  Floats are written with
repr(), so a value read back is bit-identical to what the FMU returned.
"""

from __future__ import annotations

import csv
import json
import math
import os
import socket
import sys
import time
from pathlib import Path

from .config import SweepConfig
from .errors import ConfigMismatch, SweepLocked

TAIL = ["solver_nfev", "solver_steps", "fmu_ms", "fmu_cpu_ms", "worker", "message", "status"]
KEYS = ["sigma", "alpha", "beta"]


def columns(stats):
    return KEYS + list(stats) + TAIL


def key(sigma, alpha, beta):
    return (round(float(sigma), 9), round(float(alpha), 9), round(float(beta), 9))


def _fmt(v):
    if isinstance(v, float):
        return repr(v)
    return "" if v is None else str(v)


class FolderLock:
    """An exclusive flock on ``<folder>/sweep.lock``, held while a sweep writes
    there.  The kernel drops it when the process ends, however it ends, so a
    killed sweep leaves no stale lock; the file's text names the holder."""

    def __init__(self, folder: Path):
        import fcntl
        self.path = folder / "sweep.lock"
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(self._fd, 4096, 0).decode("utf-8", "replace").strip()
            os.close(self._fd)
            self._fd = None
            raise SweepLocked(
                f"another sweep is writing to {folder} ({holder or 'holder unknown'}); "
                f"wait for it to finish or stop it, or use another --out") from None
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, (f"pid {os.getpid()} on {socket.gethostname()}, since "
                             f"{time.strftime('%Y-%m-%d %H:%M:%S')}: "
                             f"{' '.join(sys.argv[:1] + sys.argv[1:2])}\n").encode(), 0)

    def release(self):
        if self._fd is not None:
            os.close(self._fd)      # closing the descriptor drops the flock
            self._fd = None


class Store:
    """results.csv, sweep.json and runs.json of one output folder, locked
    from opening to close()."""

    def __init__(self, folder, config: SweepConfig, fresh: bool = False):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.lock = FolderLock(self.folder)
        try:
            self._open(config, fresh)
        except BaseException:
            self.lock.release()
            raise

    def _open(self, config: SweepConfig, fresh: bool):
        self.path = self.folder / "results.csv"
        self.meta = self.folder / "sweep.json"
        self.config = config
        self.cols = columns(config.stats)
        if fresh:
            for p in (self.path, self.meta, self.folder / "runs.json"):
                p.unlink(missing_ok=True)
        self._check_config()
        self.rows = read_rows(self.path, config.stats) if self.path.exists() else []
        self.done = {key(r["sigma"], r["alpha"], r["beta"]) for r in self.rows}
        # rewrite the file with the finished rows only: drops a truncated last
        # line and failed points, so the appends below start on a clean line
        self._rewrite()
        self._fh = open(self.path, "a", newline="", encoding="utf-8")
        self._w = csv.writer(self._fh)

    def _check_config(self):
        now = self.config.to_json()
        if self.meta.exists():
            old = json.loads(self.meta.read_text())
            diff = {k: (old.get(k), v) for k, v in now.items() if old.get(k) != v}
            if diff and self.path.exists():
                lines = "; ".join(f"{k}: {a!r} in the file, {b!r} now" for k, (a, b) in diff.items())
                raise ConfigMismatch(
                    f"{self.path} holds results of another configuration ({lines}). "
                    f"Use another --out folder, or --fresh to discard them.")
        self.meta.write_text(json.dumps(now, indent=2) + "\n")

    def _rewrite(self):
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(self.cols)
            for r in self.rows:
                w.writerow([_fmt(r.get(c)) for c in self.cols])
        os.replace(tmp, self.path)

    def append(self, rows):
        """Append rows and flush; returns how many of them are ok."""
        n = 0
        for r in rows:
            self._w.writerow([_fmt(r.get(c)) for c in self.cols])
            if r.get("status") == "ok":
                n += 1
                self.done.add(key(r["sigma"], r["alpha"], r["beta"]))
        self._fh.flush()
        return n

    def close(self):
        if not self._fh.closed:
            self._fh.close()
        self.lock.release()

    def log_run(self, entry: dict):
        p = self.folder / "runs.json"
        runs = json.loads(p.read_text()) if p.exists() else []
        runs.append(entry)
        p.write_text(json.dumps(runs, indent=2) + "\n")


def read_rows(path, stats=None, only_ok=True):
    """Rows of a results.csv as dicts of floats (worker, message, status: str).

    Lines with a missing or non-"ok" status, or an unparsable number, are
    skipped (``only_ok``).  Later duplicates of a point replace earlier ones.
    A file cut anywhere (a killed client) reads as its complete rows: a cut
    inside a multi-byte character is replaced, not an error.
    """
    path = Path(path)
    out = {}
    with open(path, newline="", encoding="utf-8", errors="replace") as fh:
        rd = csv.reader(fh)
        try:
            header = next(rd)
        except StopIteration:
            return []
        if stats is not None and header != columns(stats):
            raise ConfigMismatch(f"{path}: unexpected columns {header}")
        text = {"worker", "message", "status"}
        for fields in rd:
            if len(fields) != len(header):
                continue
            row = {}
            try:
                for c, v in zip(header, fields):
                    row[c] = v if c in text else (float(v) if v != "" else math.nan)
            except ValueError:
                continue
            if only_ok and row.get("status") != "ok":
                continue
            out[key(row["sigma"], row["alpha"], row["beta"])] = row
    return list(out.values())


def load_config(folder) -> SweepConfig:
    return SweepConfig.from_json(json.loads((Path(folder) / "sweep.json").read_text()))


def load_runs(folder):
    p = Path(folder) / "runs.json"
    return json.loads(p.read_text()) if p.exists() else []
