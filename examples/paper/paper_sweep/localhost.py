"""A Dask cluster of separate processes on 127.0.0.1, started the way a user
starts one: the ``dask scheduler`` and ``dask worker`` commands of this
Python's environment, from a folder of their own, with no PYTHONPATH.  For
the cluster tests (tests/python/test_cluster.py) and the measurement of the
cost of distribution (``sweep.py overhead``).

Every process runs in a session of its own, so that stopping the cluster
stops it whole; workers exit by themselves when the scheduler is gone for
``death_timeout`` s, and the scheduler after ``idle_timeout`` s without work.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_HIDE_PACKAGE = ("import sys; sys.modules['paper_sweep'] = None; "
                 "from distributed.cli.dask_worker import main; "
                 "sys.argv[0] = 'dask-worker'; main()")
"""A `dask worker` whose Python cannot import paper_sweep (a machine
without the package), for the test of the cluster check."""


class LocalhostCluster:
    """``with LocalhostCluster(n_workers=2) as c:`` ... ``c.address``."""

    def __init__(self, n_workers=2, folder=None, death_timeout=60, idle_timeout=600):
        self.n_workers = n_workers
        self._tmp = None if folder else tempfile.TemporaryDirectory(prefix="fullcar_cluster_")
        self.folder = Path(folder or self._tmp.name)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.death_timeout = death_timeout
        self.idle_timeout = idle_timeout
        self.scheduler = None
        self.workers = {}        # Popen -> name
        self.address = None
        self._dask = str(Path(sys.executable).with_name("dask"))

    def env(self, **extra):
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        env.update(extra)
        return env

    def _spawn(self, cmd, name, env=None):
        log = open(self.folder / f"{name}.log", "wb")
        try:
            return subprocess.Popen(cmd, cwd=self.folder, env=env or self.env(), stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        finally:
            log.close()

    def start(self, timeout=60):
        sched_file = self.folder / "scheduler.json"
        self.scheduler = self._spawn(
            [self._dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file), "--idle-timeout", f"{self.idle_timeout}s"],
            "scheduler")
        deadline = time.monotonic() + timeout
        while not sched_file.is_file() or not sched_file.read_text().strip():
            self._alive(self.scheduler, "scheduler")
            if time.monotonic() > deadline:
                raise TimeoutError(f"the scheduler did not start within {timeout} s")
            time.sleep(0.05)
        self.address = json.loads(sched_file.read_text())["address"]
        for i in range(self.n_workers):
            self.add_worker(wait=False)
        self.wait_for_workers(len(self.workers), timeout)
        return self

    def add_worker(self, env=None, hide_package=False, wait=True, timeout=60):
        """Start one more worker (one thread, no nanny); returns its Popen."""
        name = f"worker{len(self.workers) + 1}"
        args = [self.address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                "--no-dashboard", "--name", name, "--death-timeout", f"{self.death_timeout}s",
                "--local-directory", str(self.folder / name)]
        cmd = ([sys.executable, "-c", _HIDE_PACKAGE, *args] if hide_package
               else [self._dask, "worker", *args])
        p = self._spawn(cmd, name, env)
        self.workers[p] = name
        if wait:
            self.wait_for_workers(len(self.live_workers()), timeout)
        return p

    def live_workers(self):
        return [p for p in self.workers if p.poll() is None]

    def wait_for_workers(self, n, timeout=60):
        from distributed import Client
        with Client(self.address, timeout=f"{timeout}s") as c:
            c.wait_for_workers(n, timeout=timeout)

    def worker_address(self, proc):
        """The Dask address of the worker process ``proc``."""
        from distributed import Client
        with Client(self.address, timeout="30s") as c:
            for addr, w in c.scheduler_info(n_workers=-1)["workers"].items():
                if w.get("name") == self.workers[proc]:
                    return addr
        raise KeyError(self.workers[proc])

    def stop_worker(self, proc, sig=signal.SIGTERM, timeout=30):
        _stop(proc, sig, timeout)

    def close(self):
        for p in list(self.workers):
            _stop(p, signal.SIGTERM, 10)
        if self.scheduler is not None:
            _stop(self.scheduler, signal.SIGTERM, 10)
        if self._tmp is not None:
            self._tmp.cleanup()

    def log(self, name):
        p = self.folder / f"{name}.log"
        return p.read_text(errors="replace") if p.exists() else ""

    @staticmethod
    def _alive(proc, name):
        if proc.poll() is not None:
            raise RuntimeError(f"the {name} exited with status {proc.returncode}")

    def __enter__(self):
        try:
            return self.start()
        except BaseException:
            self.close()
            raise

    def __exit__(self, *exc):
        self.close()


def _stop(proc, sig, timeout):
    """Signal the process group of proc, then SIGKILL it after timeout s."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=timeout)
