"""CI tests of the paper sweep tool (examples/paper/sweep.py).

A handful of points through the real command line and a Dask LocalCluster;
their statistics must equal single FMPy runs (simulate_fmu, one doStep) of
the same points exactly, since one instance reused through fmi2Reset must
behave as a fresh one.  Resume must skip finished points and redo a line cut
short by an interruption.  An existing cluster given by --scheduler is used
as it is.  Figures and report are made from a small grid.

Needs target/fmu/FullCar.fmu (conftest.fmu_path) and the venv of
tools/setup_venv.sh (dask[distributed], tqdm, the package paper_sweep).
"""

from __future__ import annotations

import csv
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "examples" / "paper" / "sweep.py"

# installed into the venv by tools/setup_venv.sh (pip install -e examples/paper)
from paper_sweep import STATS
from paper_sweep.config import SweepConfig
from paper_sweep.store import ConfigMismatch, Store, read_rows

POINTS = [(s, a, b) for s in (0.0, 2.0) for a in (0.0, 90.0) for b in (180.0,)]
CORNERS = ("fl", "fr", "rl", "rr")


def sweep(*args, timeout=300):
    cmd = [sys.executable, str(SWEEP), *map(str, args)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=REPO)
    assert p.returncode == 0, f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}"
    return p.stdout + p.stderr


def rows_by_point(folder):
    return {(r["sigma"], r["alpha"], r["beta"]): r for r in read_rows(Path(folder) / "results.csv")}


@pytest.fixture(scope="module")
def single_runs(fmu_unzipped, model_description):
    """Statistics of each point from its own simulate_fmu call (one 20 s doStep)."""
    from fmpy import simulate_fmu
    out = {}
    for s, a, b in POINTS:
        res = simulate_fmu(fmu_unzipped, model_description=model_description,
                           fmi_type="CoSimulation", stop_time=20.0, output_interval=20.0,
                           relative_tolerance=1e-6, output=STATS,
                           start_values={"sigma": s, "road_alpha": a, "road_beta": b})
        out[(s, a, b)] = {n: float(res[n][-1]) for n in STATS}
    return out


@pytest.fixture(scope="module")
def local_sweep(fmu_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep_local")
    log = sweep("run", "--fmu", fmu_path, "--sigma", "0,2", "--alpha", "0,90", "--beta", "180",
                "--workers", 2, "--out", out)
    return out, log


def test_local_cluster_equals_single_fmpy_runs(local_sweep, single_runs):
    out, log = local_sweep
    assert "LocalCluster (2 workers" in log, log
    got = rows_by_point(out)
    assert set(got) == set(POINTS)
    workers = {r["worker"] for r in got.values()}
    for p in POINTS:
        for n in STATS:
            assert got[p][n] == single_runs[p][n], \
                f"{p} {n}: sweep {got[p][n]!r} != single FMPy run {single_runs[p][n]!r}"
    # the FMU itself says a 20 s doStep used the solver (not a stub result)
    assert all(r["solver_nfev"] > 1000 for r in got.values())
    assert len(workers) >= 1


def test_the_new_statistics_are_columns_of_their_own(local_sweep):
    out, _ = local_sweep
    from paper_sweep import PAPER_STATS, RIDE_STATS, TIRE_STATS
    from paper_sweep.store import columns
    with open(out / "results.csv", newline="") as fh:
        header = next(csv.reader(fh))
    # the paper's eight where they were, then the tire and ride groups
    assert header == columns(STATS)
    assert header[3:3 + len(PAPER_STATS)] == PAPER_STATS
    assert set(TIRE_STATS) | set(RIDE_STATS) <= set(header)
    for r in rows_by_point(out).values():
        # the paper's linear tire pulls on this road and never leaves it
        assert all(r[f"airborne_time_{c}"] == 0.0 for c in CORNERS)
        assert all(r[f"tire_load_min_{c}"] < 0.0 for c in CORNERS)
        assert r["a_z_s_wrms"] > 0 and all(r[f"f_tire_dyn_rms_{c}"] > 0 for c in CORNERS)
        assert all(0.05 < r[f"defl_max_{c}"] < 0.5 for c in CORNERS)


def test_stat_groups_on_the_command_line():
    from paper_sweep import PAPER_STATS, RIDE_STATS, TIRE_STATS
    from paper_sweep.cli import names
    assert names("paper") == PAPER_STATS
    assert names("all") == STATS == PAPER_STATS + TIRE_STATS + RIDE_STATS
    assert names("z_s_max,ride,a_z_s_wrms") == ["z_s_max"] + RIDE_STATS


def test_tire_contact_1_end_to_end(fmu_path, fmu_unzipped, model_description, tmp_path):
    # the default road (sigma 1, alpha 0, beta 180) and one the bar acts on
    log = sweep("run", "--fmu", fmu_path, "--sigma", "1", "--alpha", "0,90", "--beta", "180",
                "--set", "tire_contact=1", "--serial", "--quiet", "--out", tmp_path)
    assert "2 runs ok" in log, log
    got = rows_by_point(tmp_path)
    from fmpy import simulate_fmu
    for (s, a, b), r in got.items():
        for c in CORNERS:
            assert r[f"airborne_time_{c}"] > 0.5, (a, c, r[f"airborne_time_{c}"])
            assert r[f"tire_load_min_{c}"] >= 0.0, (a, c, r[f"tire_load_min_{c}"])
        res = simulate_fmu(fmu_unzipped, model_description=model_description,
                           fmi_type="CoSimulation", stop_time=20.0, output_interval=20.0,
                           relative_tolerance=1e-6, output=STATS,
                           start_values={"sigma": s, "road_alpha": a, "road_beta": b,
                                         "tire_contact": 1})
        for n in STATS:
            assert r[n] == float(res[n][-1]), (a, n)


def test_all_airborne_check_is_sound(fmu_path, tmp_path):
    """--all-airborne says 1 only where all four wheels are off the road at
    once and 0 only where they never are: checked against the four tire
    loads sampled every 0.25 ms through the window. The stepping leaves the
    statistics as one doStep gives them, bit for bit."""
    from paper_sweep import worker as W
    yes = [(1.0, 0.0, 180.0)]        # the default road: all four fly 40 % of the window
    maybe_no = [(1.0, 190.0, 340.0), (2.0, 190.0, 340.0), (2.0, 160.0, 310.0)]
    pts = yes + maybe_no
    grid = ["--fmu", fmu_path, "--sigma", "1,2", "--alpha", "0,160,190", "--beta", "180,310,340",
            "--set", "tire_contact=1", "--serial", "--quiet"]
    sweep("run", *grid, "--all-airborne", 0.005, "--out", tmp_path / "check")
    sweep("run", *grid, "--out", tmp_path / "plain")
    checked, plain = rows_by_point(tmp_path / "check"), rows_by_point(tmp_path / "plain")
    assert len(checked) == len(plain) == 18
    with open(tmp_path / "check" / "results.csv", newline="") as fh:
        assert next(csv.reader(fh))[3:3 + len(STATS) + 3] == STATS + W.FLIGHT
    for p in plain:
        assert all(checked[p][n] == plain[p][n] for n in STATS), p
    data = fmu_path.read_bytes()
    r = W.Runner(W.extracted(data, W.fmu_digest(data)), "brute")
    load = r._vrs([f"tire_load_{c}" for c in CORNERS])
    cfg = SweepConfig(overrides={"tire_contact": 1})
    verdicts = {}
    try:
        for p in pts:
            v = checked[p]["all_airborne"]
            verdicts[p] = v
            r.start(cfg, *p)
            r.slave.doStep(0.0, 10.0)
            h, seen = 2.5e-4, None
            for k in range(40000):
                r.slave.doStep(10.0 + k * h, h)
                if not any(r.slave.getReal(load)):
                    seen = 10.0 + (k + 1) * h
                    break
            r.slave.reset()
            if v == 0.0:
                assert seen is None, (p, "check says never, but all four fly at", seen)
                assert checked[p]["all_airborne_h"] == 0.005 and \
                    checked[p]["all_airborne_by"] != checked[p]["all_airborne_by"]   # NaN
            if seen is not None:
                assert v != 0.0, p
            if v == 1.0:
                assert seen is not None and 10.0 < checked[p]["all_airborne_by"] <= 20.0, p
    finally:
        r.close()
    assert verdicts[yes[0]] == 1.0
    # on these roads the bar keeps a wheel down (if an FMU change moves them,
    # pick others: `sweep.py run ... --all-airborne` lists the 0 cells)
    assert 0.0 in [verdicts[p] for p in maybe_no], verdicts
    # the check is refused without the tire that leaves the road
    cmd = [sys.executable, str(SWEEP), "run", "--fmu", str(fmu_path), "--sigma", "1", "--alpha",
           "0", "--beta", "0", "--all-airborne", "0.005", "--serial", "--out", str(tmp_path / "x")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert p.returncode == 2 and "tire_contact=1" in p.stderr, p


def test_modes_are_the_fmus_per_sigma(fmu_path, fmu_unzipped, model_description, tmp_path):
    import json
    sweep("modes", "--fmu", fmu_path, "--sigma", "0,1,2", "--out", tmp_path)
    m = json.loads((tmp_path / "modes.json").read_text())
    from paper_sweep.worker import fmu_digest
    assert m["fmu_sha256"] == fmu_digest(fmu_path.read_bytes())
    assert [r["sigma"] for r in m["modes"]] == [0.0, 1.0, 2.0]
    from fmpy import simulate_fmu
    names = [f"mode_{q}_{k}" for q in ("f", "zeta", "dof") for k in range(1, 8)]
    for r in m["modes"]:
        res = simulate_fmu(fmu_unzipped, model_description=model_description,
                           fmi_type="CoSimulation", stop_time=0.01, output_interval=0.01,
                           output=names, start_values={"sigma": r["sigma"]})
        assert r["f"] == [float(res[f"mode_f_{k}"][0]) for k in range(1, 8)]
        assert r["zeta"] == [float(res[f"mode_zeta_{k}"][0]) for k in range(1, 8)]
        assert r["dof"] == [int(res[f"mode_dof_{k}"][0]) for k in range(1, 8)]
    # what the bar does: a stiffer roll mode, heave and pitch untouched
    from paper_sweep.modes import roll_mode
    rolls = [roll_mode(r)[0] for r in m["modes"]]
    assert rolls[0] < rolls[1] < rolls[2]
    assert m["modes"][2]["f"][:2] == pytest.approx(m["modes"][0]["f"][:2], rel=1e-12)


def test_a_failed_point_drops_its_column_from_every_map(tmp_path):
    # 2 sigmas x a 4 x 4 grid; one point of sigma 0 failed in the FMU
    from paper_sweep.data import Results
    cfg = SweepConfig(stats=["z_s_max"], fmu_sha256="x")
    st = Store(tmp_path, cfg)
    rows = []
    for s in (0.0, 1.0):
        for a in (0.0, 90.0, 180.0, 270.0):
            for b in (0.0, 90.0, 180.0, 270.0):
                bad = (s, a, b) == (0.0, 90.0, 180.0)
                rows.append({"sigma": s, "alpha": a, "beta": b,
                             "z_s_max": float("nan") if bad else 1.0 + s + a / 1e3 + b / 1e6,
                             "status": "error" if bad else "ok",
                             "message": "FMICallException | FMU log: [DISCARD] gave up" if bad else ""})
    st.append(rows)
    st.close()
    R = Results(tmp_path)
    assert [(r["sigma"], r["alpha"], r["beta"]) for r in R.failed] == [(0.0, 90.0, 180.0)]
    a0, b0, z0 = R.map("z_s_max", 0.0)
    a1, b1, z1 = R.map("z_s_max", 1.0)
    assert list(a0) == list(a1) == [0.0, 180.0, 270.0] and list(b0) == list(b1) == [0.0, 90.0, 180.0, 270.0]
    assert z0.shape == z1.shape == (4, 3) and not np.isnan(z0).any()
    assert z1[1, 1] == 1.0 + 1.0 + 0.18 + 90e-6


def test_resume_skips_finished_points(fmu_path, local_sweep, tmp_path):
    out, _ = local_sweep
    folder = tmp_path / "resume"
    folder.mkdir()
    for name in ("results.csv", "sweep.json"):
        (folder / name).write_bytes((out / name).read_bytes())
    before = rows_by_point(folder)

    # an interruption cut the last line in the middle of a number
    text = (folder / "results.csv").read_text()
    lines = text.splitlines(keepends=True)
    cut = lines[-1][: len(lines[-1]) // 2]
    (folder / "results.csv").write_text("".join(lines[:-1]) + cut)
    cut_point = next(p for p in POINTS if ",".join(map(repr, p)) == ",".join(cut.split(",")[:3]))

    # a superset of the grid: only the two new points and the cut one run
    log = sweep("run", "--fmu", fmu_path, "--sigma", "0,2", "--alpha", "0,90,180", "--beta", "180",
                "--serial", "--out", folder)
    assert "6 points, 3 already in" in log and "3 to run" in log, log
    after = rows_by_point(folder)
    assert len(after) == 6
    for p in POINTS:
        if p != cut_point:   # finished rows are kept as they were, not rerun
            assert after[p] == before[p]
    assert after[cut_point]["z_s_max"] == before[cut_point]["z_s_max"]
    with open(folder / "results.csv", newline="") as fh:
        assert len(list(csv.reader(fh))) == 7      # header + 6, no stray fragment

    # a second identical call runs nothing
    log = sweep("run", "--fmu", fmu_path, "--sigma", "0,2", "--alpha", "0,90,180", "--beta", "180",
                "--serial", "--out", folder)
    assert "nothing to run" in log, log


def test_other_configuration_is_refused(tmp_path):
    cfg = SweepConfig(tolerance=1e-6, stop_time=20.0, stats=STATS, fmu_sha256="x")
    st = Store(tmp_path, cfg)
    st.append([{"sigma": 0.0, "alpha": 0.0, "beta": 0.0, **{n: 1.0 for n in STATS},
                "status": "ok", "message": ""}])
    st.close()
    with pytest.raises(ConfigMismatch, match="tolerance"):
        Store(tmp_path, replace(cfg, tolerance=1e-8))
    Store(tmp_path, replace(cfg, tolerance=1e-8), fresh=True).close()
    assert read_rows(tmp_path / "results.csv") == []


def test_existing_scheduler_is_used_unchanged(fmu_path, local_sweep, tmp_path):
    from dask.distributed import Client, LocalCluster
    out, _ = local_sweep
    # a cluster of this test process (threads, so cheap), reachable over TCP
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster, Client(cluster) as client:
        before = {a: w["nthreads"] for a, w in client.scheduler_info()["workers"].items()}
        log = sweep("run", "--fmu", fmu_path, "--sigma", "0,2", "--alpha", "0,90", "--beta", "180",
                    "--scheduler", cluster.scheduler_address, "--out", tmp_path)
        after = {a: w["nthreads"] for a, w in client.scheduler_info()["workers"].items()}
        assert after == before
        assert f"cluster {cluster.scheduler_address}" in log, log
    assert rows_by_point(tmp_path).keys() == rows_by_point(out).keys()
    for p, r in rows_by_point(tmp_path).items():
        assert all(r[n] == rows_by_point(out)[p][n] for n in STATS), p


@pytest.fixture(scope="module")
def small_grid(fmu_path, tmp_path_factory):
    """What `sweep.py paper` makes, on a 90 deg grid: the sweep, the same with
    tire_contact = 1 and the all-airborne check in contact1/, the modes,
    figures and both reports."""
    out = tmp_path_factory.mktemp("small_grid")
    grid = ["--fmu", fmu_path, "--sigma", "0,1,1.5,2", "--alpha-step", 90, "--beta-step", 90,
            "--quiet"]
    sweep("run", *grid, "--out", out)
    sweep("run", *grid, "--set", "tire_contact=1", "--all-airborne", 0.005,
          "--out", out / "contact1")
    sweep("modes", "--fmu", fmu_path, "--out", out)
    logs = [sweep("figures", "--out", out / "contact1"), sweep("figures", "--out", out)]
    sweep("report", "--out", out / "contact1")
    sweep("report", "--out", out)
    return out, logs


def test_figures_and_report_from_a_small_grid(small_grid):
    tmp_path, logs = small_grid
    pngs = sorted(p.name for p in tmp_path.glob("fig*.png"))
    for n in range(2, 13):
        assert any(name.startswith(f"fig{n:02d}") for name in pngs), (n, pngs, logs)
    # fig. 13 (airborne time) only where the tires can leave the road
    assert not (tmp_path / "fig13_airborne.png").exists()
    assert (tmp_path / "contact1" / "fig13_airborne.png").stat().st_size > 10_000
    assert (tmp_path / "contact1" / "fig12_comfort_road_holding.png").exists()
    report = (tmp_path / "report.md").read_text()
    for n in range(1, 20):
        assert f"\n| {n} |" in report, f"claim {n} missing from the report"
    assert "**does not hold**" in report and "**holds**" in report
    # one function per claim, in the report's order, each making its own claim
    from paper_sweep import report as R
    from paper_sweep.data import Results
    sw = R._Sweep(Results(tmp_path), None, None)
    assert [f(sw).number for f in R.CLAIMS] == list(range(1, 20))
    assert [f.__name__[len("claim_"):][:2] for f in R.CLAIMS] == [f"{n:02d}" for n in range(1, 20)]


def _claims_table(report):
    """{claim number: verdict} of a report's first table."""
    out = {}
    for line in report.split("| # | fig. |", 1)[1].split("\n\n", 1)[0].splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        out[int(cells[0])] = cells[3].strip("*")
    return out


def _section(report, title):
    assert f"\n## {title}" in report, f"section {title!r} missing"
    return report.split(f"\n## {title}", 1)[1].split("\n## ", 1)[0]


def test_report_judges_contact_comfort_modes_and_compares_the_tire_laws(small_grid):
    import json
    out, _ = small_grid
    report = (out / "report.md").read_text()
    report1 = (out / "contact1" / "report.md").read_text()
    flight = read_rows(out / "contact1" / "results.csv")
    unique = [r for r in flight if r["alpha"] < 360 and r["beta"] < 360]

    # claim 19 is judged with the tire that leaves the road, from contact1/
    verdicts, verdicts1 = _claims_table(report), _claims_table(report1)
    some_bar_cell_flies = any(r["all_airborne"] == 1 for r in unique if r["sigma"] > 0)
    assert some_bar_cell_flies        # all four fly at once somewhere on the default 8 cm road
    assert verdicts[19] == verdicts1[19] == "does not hold"
    row19 = next(line for line in report.splitlines() if line.startswith("| 19 |"))
    assert "tire_contact = 1" in row19
    for s in (0.0, 1.0, 2.0):
        cells = [r for r in unique if r["sigma"] == s]
        yes = np.mean([r["all_airborne"] == 1 for r in cells])
        assert f"{100 * yes:.0f} % (σ = {100 * s:g} %)" in row19, (s, yes, row19)

    # the ground-contact table: airborne share per wheel and sigma, recomputed here
    ground = _section(report, "Ground contact (claim 19)")
    for s in (0.0, 1.0, 1.5, 2.0):
        cells = [r for r in unique if r["sigma"] == s]
        share = [np.mean([r[f"airborne_time_{c}"] for r in cells]) / 10.0 for c in CORNERS]
        assert all(x > 0.3 for x in share)
        assert f"| {100 * s:g} % | " + " | ".join(f"{100 * x:.0f} %" for x in share) in ground
    assert "How it is known" in ground and "--all-airborne 0.005" in ground

    # comfort and road holding, for both tire laws, against sigma = 0
    ride = _section(report, "Comfort and road holding")
    main = [r for r in read_rows(out / "results.csv") if r["alpha"] < 360 and r["beta"] < 360]
    for rows, label in ((main, "Linear tire"), (unique, "Tire that leaves the road")):
        assert label in ride
        w = {s: np.mean([r["a_z_s_wrms"] for r in rows if r["sigma"] == s]) for s in (0.0, 2.0)}
        assert f"| 200 % | {w[2.0]:.2f} ({100 * (w[2.0] / w[0.0] - 1):+.1f} %)" in ride
    assert "**Finding.**" in ride

    # the modes table: the FMU's values from modes.json, and roll stiffens
    modes = _section(report, "Linear modes: what the bar does to the roll frequency")
    m = {r["sigma"]: r for r in json.loads((out / "modes.json").read_text())["modes"]}
    for s in (0.0, 1.0, 2.0):
        k = m[s]["dof"].index(2)
        assert f"{m[s]['f'][k]:.3f}, {m[s]['zeta'][k]:.3f}, roll (phi)" in modes
    assert m[0.0]["f"][m[0.0]["dof"].index(2)] < m[2.0]["f"][m[2.0]["dof"].index(2)]

    # which verdicts change: the two reports' verdicts, side by side
    comp = _section(report, "When the tires can leave the road: which verdicts change")
    changed = []
    for n in range(1, 20):
        line = next(x for x in comp.splitlines() if x.startswith(f"| {n} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[2] == verdicts[n] and cells[3].split("**")[1] == verdicts1[n], (n, line)
        if verdicts[n] != verdicts1[n]:
            changed.append(n)
            assert line.endswith("← |"), line
    assert (f"{len(changed)} claims change verdict" in comp) if changed else \
        ("No claim changes verdict." in comp)


def test_user_errors_are_their_own_class(fmu_path, tmp_path):
    from paper_sweep import worker
    from paper_sweep.errors import ParameterError, UserError
    # an override the FMU does not have stops the sweep, as a UserError ...
    # (the real digest: it keys the extracted folder, which must be this build's)
    sha = worker.fmu_digest(fmu_path.read_bytes())
    with pytest.raises(ParameterError, match="--set no_such_parameter") as e:
        worker.run_chunk(str(fmu_path), sha, SweepConfig(overrides={"no_such_parameter": 1.0}),
                         [(0.0, 0.0, 0.0)])
    assert isinstance(e.value, UserError)
    # ... while a point the FMU fails (RK4 at a 0.5 s step diverges) is a row
    rows = worker.run_chunk(str(fmu_path), sha,
                            SweepConfig(overrides={"solver": 1, "rk4_step": 0.5}), [(0.0, 0.0, 0.0)])
    worker.release()
    assert rows[0]["status"] == "error" and "no longer finite" in rows[0]["message"], rows
    # the command line prints a user error as one line and exits with 2
    cmd = [sys.executable, str(SWEEP), "run", "--fmu", str(fmu_path), "--sigma", "0", "--alpha", "0",
           "--beta", "0", "--serial", "--set", "no_such_parameter=1", "--out", str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert p.returncode == 2, p
    assert p.stderr.strip() == "error: --set no_such_parameter: the FMU has no variable named " \
                               "'no_such_parameter'", p.stderr


def test_failed_points_give_status_1_with_count_and_first_message(fmu_path, tmp_path):
    # RK4 at a 0.5 s step diverges: the FMU fails every point in fmi2DoStep
    cmd = [sys.executable, str(SWEEP), "run", "--fmu", str(fmu_path), "--sigma", "0,1", "--alpha", "0",
           "--beta", "0", "--serial", "--quiet", "--set", "solver=1", "--set", "rk4_step=0.5",
           "--out", str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert p.returncode == 1, p
    line = next(x for x in p.stderr.splitlines() if x.startswith("error: "))
    assert line.startswith("error: run: 2 of 2 points failed; the first: point sigma=0 alpha=0 "
                           "beta=0 on "), p.stderr
    assert "the solution is no longer finite" in line, line
    with open(tmp_path / "results.csv", newline="") as fh:
        status = [r["status"] for r in csv.DictReader(fh)]
    assert status == ["error", "error"]
    assert read_rows(tmp_path / "results.csv") == []    # failed rows do not count as done


@pytest.mark.parametrize("option, message", [
    (["--set", "k_bar_front=3e5"],
     "error: --set k_bar_front: the FMU has no variable named 'k_bar_front'"),
    (["--set", "k_bar=3e5"],
     "error: --set k_bar: k_bar is not a settable parameter (calculatedParameter)"),
    (["--set", "stats_t_start=-1"],
     "error: --set stats_t_start: stats_t_start = -1 s is out of range: it must be >= 0 s"),
    (["--sigma", "0,-0.5"], "error: --sigma -0.5: sigma = -0.5 is out of range: it must be >= 0"),
    (["--set", "solver=2"], "error: --set solver: solver = 2 is out of range: it must be in [0, 1]"),
    (["--set", "m_s=0"], "error: the FMU refuses this configuration: fmi2ExitInitializationMode: "
                         "m_s = 0.0 is invalid: must be finite and > 0"),
])
def test_user_error_stops_before_any_run(fmu_path, tmp_path, option, message):
    # nothing listens on port 9 of 127.0.0.1: had the tool gone as far as the
    # cluster, it would have failed otherwise (and only after its 30 s timeout)
    out = tmp_path / "out"
    cmd = [sys.executable, str(SWEEP), "run", "--fmu", str(fmu_path), "--sigma", "0", "--alpha", "0",
           "--beta", "0", *option, "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=25, cwd=REPO)
    assert (p.returncode, p.stderr.strip()) == (2, message), p
    assert not out.exists()


def test_a_second_store_on_the_same_folder_is_refused(tmp_path):
    import os
    import signal
    from paper_sweep.errors import SweepLocked, UserError
    cfg = SweepConfig(stats=STATS, fmu_sha256="x")
    first = Store(tmp_path, cfg)
    with pytest.raises(SweepLocked, match=rf"another sweep is writing to .*pid {os.getpid()} on "):
        Store(tmp_path, cfg)
    first.close()
    Store(tmp_path, cfg).close()             # released by close()
    assert issubclass(SweepLocked, UserError)
    # a holder that is killed leaves no stale lock: the kernel drops a flock
    # with its process
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from paper_sweep.config import SweepConfig; "
         "from paper_sweep.store import Store; Store(sys.argv[1], SweepConfig(fmu_sha256='x')); "
         "print('locked', flush=True); time.sleep(120)", str(tmp_path)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(SweepLocked, match=rf"pid {holder.pid} on "):
            Store(tmp_path, cfg)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
    Store(tmp_path, cfg).close()


def test_a_worker_that_cannot_load_the_fmu_fails_its_points_with_the_reason(fmu_path, tmp_path,
                                                                          monkeypatch):
    from paper_sweep import worker
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv(worker.DIR_VARIABLE, str(tmp_path / "a_file" / "fmu"))
    # a digest of its own, so that no extraction of another test is reused
    rows = worker.run_chunk(fmu_path.read_bytes(), "cannot-load", SweepConfig(),
                            [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    assert [r["status"] for r in rows] == ["error", "error"]
    for r in rows:
        assert r["message"].startswith(f"{worker.LOAD_FAILURE} (FMU folder {tmp_path}/a_file/fmu): "
                                       f"NotADirectoryError"), r["message"]


def test_a_file_cut_anywhere_reads_as_its_complete_rows(tmp_path):
    # what a client killed in the middle of an append leaves: the file cut at
    # any byte of its last two rows (a quoted message with a newline and
    # non-ASCII text, then an ok row); no partial row may come back as ok
    cfg = SweepConfig(stats=["z_s_max", "phi_max"], fmu_sha256="x")
    st = Store(tmp_path, cfg)
    done = {"sigma": 0.0, "alpha": 0.0, "beta": 0.0, "z_s_max": 0.0123456789012345,
            "phi_max": 1e-300, "status": "ok", "message": ""}
    failed = {"sigma": 1.0, "alpha": 0.0, "beta": 0.0, "z_s_max": float("nan"), "phi_max": 2.5,
              "status": "error", "message": "σ → diverged, \"twice\"\nsecond line"}
    last = {"sigma": 2.0, "alpha": 350.0, "beta": 10.0, "z_s_max": 0.0987654321098765,
            "phi_max": 3.25e-7, "solver_nfev": 123456.0, "status": "ok", "message": ""}
    st.append([done])
    size_before = (tmp_path / "results.csv").stat().st_size
    st.append([failed, last])
    st.close()
    full = (tmp_path / "results.csv").read_bytes()
    key_done, key_last = (0.0, 0.0, 0.0), (2.0, 350.0, 10.0)
    for cut in range(size_before, len(full) + 1):
        (tmp_path / "results.csv").write_bytes(full[:cut])
        rows = {(r["sigma"], r["alpha"], r["beta"]): r for r in read_rows(tmp_path / "results.csv")}
        assert key_done in rows and rows[key_done]["z_s_max"] == done["z_s_max"], cut
        if key_last in rows:      # only when the row is whole, its newline aside
            assert cut >= len(full) - 2, (cut, len(full), full[cut - 20:cut])
            assert rows[key_last]["z_s_max"] == last["z_s_max"]
            assert rows[key_last]["phi_max"] == last["phi_max"]
        else:
            assert cut < len(full) - 1, cut
        assert len(rows) == 1 + (key_last in rows), (cut, rows.keys())
        # reopening keeps the complete rows and drops the rest
        Store(tmp_path, cfg).close()
        again = read_rows(tmp_path / "results.csv")
        assert len(again) == len(rows), cut
