"""What a Dask cluster given by --scheduler must have: the package
paper_sweep, with the same worker code as the client, on the scheduler (it
unpickles the task graph) and on every worker (they run it).  Checked once
before any task is submitted."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from .errors import UserError

WORKER_MODULES = ("__init__.py", "config.py", "errors.py", "worker.py")
"""The modules a task runs on a worker: the code that must match the client's."""


class ClusterMismatch(UserError):
    """The scheduler or a worker cannot import paper_sweep, or runs other code."""


def probe() -> dict:
    """This process's paper_sweep: version, digest of the worker code, Python."""
    try:
        from importlib.metadata import version
        v = version("fullcar-paper-sweep")
    except Exception:   # noqa: BLE001 - imported from a folder, not installed
        v = "not installed"
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in WORKER_MODULES:
        h.update((here / name).read_bytes())
    return {"version": v, "code": h.hexdigest()[:16], "python": sys.version.split()[0]}


def _describe(p: dict) -> str:
    return f"paper_sweep {p['version']}, worker code {p['code']}, Python {p['python']}"


def check_cluster(client, address: str):
    """Raise ClusterMismatch unless the scheduler and every worker import
    paper_sweep with this client's worker code; and there are workers."""
    want = probe()
    problems = []
    try:
        got = {"the scheduler": client.run_on_scheduler(probe)}
    except Exception as e:   # noqa: BLE001 - the scheduler could not unpickle probe
        got = {"the scheduler": e}
    got.update((f"worker {a}", r) for a, r in client.run(probe, on_error="return").items())
    for who, r in got.items():
        if isinstance(r, BaseException):
            problems.append(f"{who} cannot import paper_sweep ({type(r).__name__}: {r})")
        elif r["code"] != want["code"]:
            problems.append(f"{who} runs other code ({_describe(r)})")
    if problems:
        raise ClusterMismatch(
            f"the cluster at {address} cannot run this sweep: " + "; ".join(problems)
            + f". This client has {_describe(want)}. Install the same commit of "
            "examples/paper in the environment of the scheduler and of every worker "
            "(examples/paper/README.md, section 'On a cluster you start yourself').")
    if len(got) == 1:
        raise UserError(f"the cluster at {address} has no workers; start some with "
                        f"`dask worker {address}`")
