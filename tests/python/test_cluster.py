"""The paper sweep on a real Dask cluster of separate processes (issue 16).

A `dask scheduler` and two `dask worker` processes on 127.0.0.1, started
by the module fixture from the venv in a folder of their own with no
PYTHONPATH (paper_sweep.localhost), and stopped at the end; the sweep runs
through its command line with --scheduler, as a user runs it.  Every
sweep of the grid must give exactly the rows of a serial run (bit for
bit), each point once, also when a worker or the client is killed in the
middle of it; a second sweep on the same folder is refused; a worker that
cannot load the FMU fails its points with the reason; a worker without the
package is found before any task runs.

Bounded in time: every subprocess has a timeout, the cluster's workers
exit when their scheduler is gone (death timeout), and the whole file
takes about a minute on 2 cores.
"""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from paper_sweep.localhost import LocalhostCluster
from paper_sweep.store import key, read_rows
from paper_sweep import STATS

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "examples" / "paper" / "sweep.py"
# 2 x 9 x 9 = 162 points of 20 s, about 2 s of FMU work: long enough to
# kill a process in the middle of a sweep, short enough for CI
GRID = ["--sigma", "0,1", "--alpha-step", "45", "--beta-step", "45"]
N_POINTS = 162
TIMEOUT = 120


def sweep_cmd(fmu, out, *extra):
    return [sys.executable, str(SWEEP), "run", "--fmu", str(fmu), *GRID, "--quiet",
            "--out", str(out), *map(str, extra)]


def run(cmd, timeout=TIMEOUT):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=REPO)


def raw_rows(folder):
    """Every data line of results.csv as a dict, duplicates and all."""
    with open(Path(folder) / "results.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def assert_each_point_once_and_as_serial(folder, reference):
    rows = raw_rows(folder)
    keys = [key(r["sigma"], r["alpha"], r["beta"]) for r in rows]
    assert len(keys) == len(set(keys)) == N_POINTS, (len(keys), len(set(keys)))
    assert {r["status"] for r in rows} == {"ok"}
    got = {key(r["sigma"], r["alpha"], r["beta"]): r for r in read_rows(Path(folder) / "results.csv")}
    assert got.keys() == reference.keys()
    for k, r in got.items():
        for n in STATS:
            assert r[n] == reference[k][n], (k, n, r[n], reference[k][n])


def wait_for_rows(folder, n, proc, timeout=TIMEOUT):
    """Wait until results.csv holds at least n data lines; returns how many."""
    path = Path(folder) / "results.csv"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the sweep ended (status {proc.returncode}) before {n} rows:\n{out}\n{err}")
        if path.exists():
            with open(path, "rb") as fh:
                lines = fh.read().count(b"\n") - 1
            if lines >= n:
                return lines
        time.sleep(0.01)
    pytest.fail(f"no {n} rows in {path} after {timeout} s")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with LocalhostCluster(n_workers=2, folder=tmp_path_factory.mktemp("cluster")) as c:
        yield c


@pytest.fixture(scope="module")
def reference(fmu_path, tmp_path_factory):
    """The grid run serially in one process: the rows every sweep must give."""
    out = tmp_path_factory.mktemp("serial")
    p = run(sweep_cmd(fmu_path, out, "--serial"))
    assert p.returncode == 0, p
    return {key(r["sigma"], r["alpha"], r["beta"]): r for r in read_rows(out / "results.csv")}


def test_sweep_on_separate_processes_equals_serial(fmu_path, cluster, reference, tmp_path):
    p = run(sweep_cmd(fmu_path, tmp_path, "--scheduler", cluster.address, "--chunk", 4))
    assert p.returncode == 0, p
    assert p.stdout.startswith(f"run: {N_POINTS} runs ok, 0 failed, 0 skipped; 2 workers;"), p
    assert_each_point_once_and_as_serial(tmp_path, reference)
    # the points ran in the worker processes, both of them, not in the client
    pids = {r["worker"].rsplit(":", 1)[1] for r in raw_rows(tmp_path)}
    assert pids == {str(w.pid) for w in cluster.live_workers()}, pids


def test_worker_killed_mid_sweep_loses_no_point(fmu_path, cluster, reference, tmp_path):
    from distributed import Client
    victim = cluster.add_worker()
    addr = cluster.worker_address(victim)
    sweep = subprocess.Popen(sweep_cmd(fmu_path, tmp_path, "--scheduler", cluster.address,
                                       "--chunk", 2),
                             cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with Client(cluster.address, timeout="30s") as c:
            # kill it while it holds tasks of the sweep and rows keep coming
            deadline = time.monotonic() + TIMEOUT
            while not c.processing(workers=[addr]).get(addr):
                assert time.monotonic() < deadline, "the victim never got a task"
                time.sleep(0.005)
            wait_for_rows(tmp_path, 1, sweep)
            holding = len(c.processing(workers=[addr]).get(addr, ()))
            cluster.stop_worker(victim, signal.SIGKILL)
            at_kill = len(raw_rows(tmp_path))
        out, err = sweep.communicate(timeout=TIMEOUT)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.wait()
    assert victim.returncode == -signal.SIGKILL
    assert at_kill < N_POINTS and holding > 0, (at_kill, holding)
    print(f"killed the worker holding {holding} tasks after {at_kill} rows")
    assert sweep.returncode == 0, (out, err)
    assert_each_point_once_and_as_serial(tmp_path, reference)


def test_client_killed_mid_sweep_resumes_without_loss_or_duplicate(fmu_path, cluster, reference,
                                                                  tmp_path):
    cmd = sweep_cmd(fmu_path, tmp_path, "--scheduler", cluster.address, "--chunk", 2)
    sweep = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        at_kill = wait_for_rows(tmp_path, 20, sweep)
        sweep.send_signal(signal.SIGKILL)
        sweep.wait(timeout=30)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.wait()
    done = len(read_rows(tmp_path / "results.csv"))
    assert 20 <= done < N_POINTS, (at_kill, done)
    # the kill may have cut the last row in half; if it did not, cut it here
    text = (tmp_path / "results.csv").read_bytes()
    if text.endswith(b"\n"):
        (tmp_path / "results.csv").write_bytes(text[:-7])
        done -= 1
        assert len(read_rows(tmp_path / "results.csv")) == done
    p = run(cmd)
    assert p.returncode == 0, p
    assert p.stdout.startswith(f"run: {N_POINTS - done} runs ok, 0 failed, {done} skipped;"), p
    assert_each_point_once_and_as_serial(tmp_path, reference)


def test_second_sweep_on_the_same_folder_is_refused(fmu_path, cluster, tmp_path):
    # 60 s runs, so that the first sweep is still at work when the second starts
    cmd = sweep_cmd(fmu_path, tmp_path, "--scheduler", cluster.address, "--chunk", 2,
                    "--stop-time", 60)
    first = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    try:
        wait_for_rows(tmp_path, 1, first)
        second = run(cmd)
        first_was_running = first.poll() is None
        out, err = first.communicate(timeout=TIMEOUT)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert first_was_running, "the first sweep ended before the second one was refused"
    assert second.returncode == 2, second
    assert second.stderr.startswith(f"error: another sweep is writing to {tmp_path} "
                                    f"(pid {first.pid} on "), second.stderr
    assert first.returncode == 0, (out, err)
    rows = raw_rows(tmp_path)
    keys = [key(r["sigma"], r["alpha"], r["beta"]) for r in rows]
    assert len(keys) == len(set(keys)) == N_POINTS and {r["status"] for r in rows} == {"ok"}


def test_worker_that_cannot_load_the_fmu_fails_its_points_and_says_so(fmu_path, cluster,
                                                                     reference, tmp_path):
    (tmp_path / "a_file").write_text("")
    bad = cluster.add_worker(env=cluster.env(FULLCAR_SWEEP_DIR=str(tmp_path / "a_file" / "fmu")))
    try:
        p = run(sweep_cmd(fmu_path, tmp_path / "out", "--scheduler", cluster.address, "--chunk", 2))
    finally:
        cluster.stop_worker(bad)
    assert p.returncode == 1, p
    rows = raw_rows(tmp_path / "out")
    failed = [r for r in rows if r["status"] != "ok"]
    assert failed and len(rows) == N_POINTS, (len(failed), len(rows))
    reason = (f"cannot load the FMU on this worker (FMU folder {tmp_path}/a_file/fmu): "
              f"NotADirectoryError")
    for r in failed:
        assert r["worker"].endswith(f":{bad.pid}") and r["message"].startswith(reason), r
    assert all(not r["worker"].endswith(f":{bad.pid}") for r in rows if r["status"] == "ok")
    lines = p.stderr.splitlines()
    assert any(x.startswith("error: run: worker ") and
               f":{bad.pid} cannot load the FMU; {len(failed)} points failed there: {reason}" in x
               for x in lines), p.stderr
    assert any(x.startswith(f"error: run: {len(failed)} of {N_POINTS} points failed; the first: ")
               for x in lines), p.stderr
    # without the broken worker, the rerun runs the failed points, and only them
    p = run(sweep_cmd(fmu_path, tmp_path / "out", "--scheduler", cluster.address))
    assert p.returncode == 0, p
    assert_each_point_once_and_as_serial(tmp_path / "out", reference)


def test_worker_without_the_package_is_found_before_any_task(fmu_path, cluster, tmp_path):
    hidden = cluster.add_worker(hide_package=True)
    try:
        addr = cluster.worker_address(hidden)
        p = run(sweep_cmd(fmu_path, tmp_path, "--scheduler", cluster.address))
    finally:
        cluster.stop_worker(hidden)
    assert p.returncode == 2, p
    assert p.stderr.startswith(f"error: the cluster at {cluster.address} cannot run this sweep: "
                               f"worker {addr} cannot import paper_sweep ("), p.stderr
    assert read_rows(tmp_path / "results.csv") == []
