"""Command line of the paper sweep tool (examples/paper/sweep.py).

Exit status: 0 when every point is ok; 1 when any point failed (the count
and the first failure's message on stderr); 2 on a user error, before any
point runs; 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from . import STAT_GROUPS, STATS
from . import engine as E
from .config import Execution, Mode, SweepConfig
from .errors import UserError



def _root():
    """The checkout the package is installed from (editable install, see
    tools/setup_venv.sh), else the current folder."""
    here = Path(__file__).resolve().parents[3]
    return here if (here / "examples" / "paper" / "pyproject.toml").is_file() else Path.cwd()


ROOT = _root()
DEFAULT_FMU = ROOT / "target" / "fmu" / "FullCar.fmu"
DEFAULT_OUT = ROOT / "out" / "paper"

PAPER_SIGMAS = [0.0, 0.5, 1.0, 1.5, 2.0]
# figure 2: sigma from 0 to 200 % in steps of 5 %, at the paper's (alpha, beta)
# = (0, 180) and, for contrast, at two phases where the bar can act
FIG2_SIGMAS = [round(0.05 * k, 2) for k in range(41)]
FIG2_PHASES = [(0.0, 180.0), (90.0, 180.0), (180.0, 180.0)]


def floats(text):
    try:
        return [float(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}")


def names(text):
    """Comma-separated output names; a group name (STAT_GROUPS: paper, tires,
    ride, all) stands for its statistics. Each name once, in the order given."""
    out = []
    for x in text.replace(" ", "").split(","):
        for n in STAT_GROUPS.get(x, [x] if x else []):
            if n not in out:
                out.append(n)
    if not out:
        raise argparse.ArgumentTypeError("empty list")
    return out


def assignment(text):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    k = k.strip()
    v = v.strip()
    if v.lower() in ("true", "false"):
        return k, v.lower() == "true"
    try:
        return k, int(v) if v.lstrip("+-").isdigit() else float(v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{k}: {v!r} is not a number or true/false")


def _common(p, stats=True):
    p.add_argument("--fmu", default=str(DEFAULT_FMU), help="the FMU (default target/fmu/FullCar.fmu)")
    p.add_argument("--tolerance", type=float, default=1e-6,
                   help="solver tolerance passed to fmi2SetupExperiment (default 1e-6)")
    p.add_argument("--stop-time", type=float, default=20.0, help="run length in s (default 20)")
    p.add_argument("--set", dest="overrides", type=assignment, action="append", default=[],
                   metavar="NAME=VALUE",
                   help="parameter override for every point, e.g. --set stats_t_start=15 "
                        "--set k_bar_ref=3e5 (repeatable)")
    if stats:
        p.add_argument("--stats", type=names, default=list(STATS),
                       help="statistics outputs to collect, comma separated; the groups "
                            "paper (the eight of SPEC 1.6), tires (tire_load_min_*, "
                            "airborne_time_*) and ride (a_z_s_wrms, f_tire_dyn_rms_*, "
                            "defl_max_*) stand for their outputs (default: all = "
                            "paper,tires,ride)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="use this running Dask cluster as it is (default: start a LocalCluster "
                        "with one worker per core)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: one per core)")
    p.add_argument("--chunk", type=int, default=None, help="points per Dask task (default: auto)")
    p.add_argument("--serial", action="store_true", help="no Dask: run in this process")
    p.add_argument("--fresh", action="store_true",
                   help="discard the results already in the output folder instead of resuming")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _grid_args(p):
    p.add_argument("--sigma", type=floats, default=PAPER_SIGMAS,
                   help="sigma values, comma separated (1 = 100 %%; default 0,0.5,1,1.5,2)")
    p.add_argument("--alpha-step", type=float, default=10.0,
                   help="alpha grid 0..360 deg in this step (default 10)")
    p.add_argument("--beta-step", type=float, default=10.0,
                   help="beta grid 0..360 deg in this step (default 10)")
    p.add_argument("--alpha", type=floats, default=None, help="explicit alpha values in deg")
    p.add_argument("--beta", type=floats, default=None, help="explicit beta values in deg")


def parser():
    ap = argparse.ArgumentParser(
        prog="sweep.py",
        description="Parameter sweeps of the FullCar FMU on FMPy + Dask, and the paper's "
                    "figures 2-11 with a claim-by-claim report.")
    sub = ap.add_subparsers(dest="cmd", required=True)

    p = sub.add_parser("run", help="run a sweep grid (resumes: finished points are skipped)")
    _grid_args(p)
    _common(p)
    p.add_argument("--all-airborne", type=float, default=None, metavar="H",
                   help="also find out whether all four wheels are off the road at once at "
                        "some instant of the window: step the window in steps of H s (e.g. "
                        "0.005), refined where a step cannot tell; adds the columns "
                        "all_airborne (1 yes, 0 no, -1 undecided), all_airborne_by, "
                        "all_airborne_h (needs --set tire_contact=1)")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default out/paper)")

    p = sub.add_parser("paper", help="the paper's sweep + figure-2 lines, the contact and "
                                     "settling checks, the same sweep with tire_contact = 1 "
                                     "(contact1/), the modes, then figures and reports")
    _common(p, stats=False)
    p.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default out/paper)")

    p = sub.add_parser("modes", help="the FMU's linear modes (mode_f_*, mode_zeta_*, "
                                     "mode_dof_*) per sigma, into <out>/modes.json")
    p.add_argument("--fmu", default=str(DEFAULT_FMU))
    p.add_argument("--sigma", type=floats, default=PAPER_SIGMAS,
                   help="sigma values (default 0,0.5,1,1.5,2)")
    p.add_argument("--set", dest="overrides", type=assignment, action="append", default=[],
                   metavar="NAME=VALUE", help="parameter override (repeatable)")
    p.add_argument("--out", default=str(DEFAULT_OUT))

    p = sub.add_parser("figures", help="PNG figures 2-11 from the results in --out")
    p.add_argument("--out", default=str(DEFAULT_OUT))

    p = sub.add_parser("report", help="report.md (claim by claim) from the results in --out")
    p.add_argument("--out", default=str(DEFAULT_OUT))

    p = sub.add_parser("bench", help="time the full 6845-run sweep (fresh) and print the rate")
    _common(p, stats=False)
    p.add_argument("--out", default=str(DEFAULT_OUT / "bench"),
                   help="scratch folder for the benchmark's results (default out/paper/bench)")
    p.add_argument("--json", default=str(DEFAULT_OUT / "bench.json"),
                   help="where to write the timing (default out/paper/bench.json; read by report)")

    p = sub.add_parser("cost", help="per-run cost of the FMU alone (one FMU2Slave, no Dask), "
                                    "and the accuracy cost of looser tolerances")
    p.add_argument("--fmu", default=str(DEFAULT_FMU))
    p.add_argument("--tolerances", type=floats, default=[1e-6],
                   help="tolerances to time (default 1e-6)")
    p.add_argument("--points", type=int, default=60, help="sample of grid points (default 60)")
    p.add_argument("--reference-tolerance", type=float, default=None,
                   help="also compare the statistics with runs at this tolerance (e.g. 1e-9)")
    p.add_argument("--stop-time", type=float, default=20.0)
    p.add_argument("--json", default=str(DEFAULT_OUT / "cost.json"),
                   help="where to write the result (default out/paper/cost.json; read by report)")
    p = sub.add_parser("overhead", help="per-point cost of distribution: serial, LocalCluster "
                                        "and a localhost cluster of separate processes")
    p.add_argument("--fmu", default=str(DEFAULT_FMU))
    p.add_argument("--points", type=int, default=400, help="points of the paper grid (default 400)")
    p.add_argument("--workers", type=int, default=2, help="workers of both clusters (default 2)")
    p.add_argument("--json", default=str(DEFAULT_OUT / "overhead.json"),
                   help="where to write the result (default out/paper/overhead.json)")
    return ap


def _config(args, stats, mode=Mode.STATS):
    return SweepConfig(tolerance=args.tolerance, stop_time=args.stop_time,
                       overrides=dict(args.overrides), stats=stats, mode=mode)


def _execution(args, fresh=None):
    return Execution(scheduler=args.scheduler, workers=args.workers, chunk=args.chunk,
                     serial=args.serial, fresh=args.fresh if fresh is None else fresh,
                     quiet=args.quiet)


def _run(args, points, cfg: SweepConfig, label, out=None):
    s = E.run_points(points, cfg, out or args.out, args.fmu, _execution(args), label=label)
    _print_summary(s)
    return s


def _print_summary(s):
    for worker, w in s.get("load_failures", {}).items():
        print(f"error: {s['label']}: worker {worker} cannot load the FMU; {w['points']} points "
              f"failed there: {w['reason']}", file=sys.stderr)
    if s["failed"]:
        print(f"error: {s['label']}: {s['failed']} of {s['points'] - s['skipped']} points "
              f"failed; the first: {s['first_failure']}. Run the same command again to rerun "
              f"the failed points.", file=sys.stderr)
    if s["run"] == 0 and s["failed"] == 0:
        print(f"{s['label']}: nothing to run ({s['skipped']} points already done)")
        return
    print(f"{s['label']}: {s['run']} runs ok, {s['failed']} failed, {s['skipped']} skipped; "
          f"{s['workers']} workers; setup {s['setup_s']:.1f} s, sweep {s['sweep_s']:.1f} s, "
          f"total {s['wall_s']:.1f} s; {s['rate']:.1f} runs/s; "
          f"FMU {s['fmu_ms_mean']:.2f} ms/run ({s['fmu_cpu_ms_mean']:.2f} ms CPU) on average"
          if s["run"] else
          f"{s['label']}: {s['failed']} points failed")


def paper_points():
    main = E.grid(PAPER_SIGMAS, E.angles(10.0), E.angles(10.0))
    lines = [p for a, b in FIG2_PHASES for p in E.grid(FIG2_SIGMAS, [a], [b])]
    return main, lines


# ground-contact check of the paper's conclusion (time series, sampled 1 ms)
CONTACT_SIGMAS = [0.0, 1.0, 1.5, 2.0]
CONTACT_ANGLES = [45.0 * k for k in range(8)]


def contact_points():
    return E.grid(CONTACT_SIGMAS, CONTACT_ANGLES, CONTACT_ANGLES)


# settling check: a 30 deg sub-grid of the main sweep run for 60 s with the
# window [40, 60] s, compared point by point with the [10, 20] s window
SETTLE_STOP, SETTLE_T_START = 60.0, 40.0
SETTLE_ANGLES = [30.0 * k for k in range(12)]


def settle_points():
    return E.grid(CONTACT_SIGMAS, SETTLE_ANGLES, SETTLE_ANGLES)


# the second full sweep: the same points with the tire that leaves the road
# (tire_contact = 1), and the check whether all four wheels fly at once
CONTACT1 = "contact1"
FLIGHT_SAMPLE = 5e-3


def _status(*summaries):
    """Exit status: 0 when every point is ok, 1 when any point failed."""
    return 1 if any(s["failed"] for s in summaries) else 0


def cmd_run(args):
    alphas = args.alpha if args.alpha is not None else E.angles(args.alpha_step)
    betas = args.beta if args.beta is not None else E.angles(args.beta_step)
    if args.all_airborne is not None:
        from .worker import FLIGHT
        cfg = replace(_config(args, list(args.stats) + FLIGHT, Mode.FLIGHT),
                      sample=args.all_airborne)
    else:
        cfg = _config(args, args.stats)
    return _status(_run(args, E.grid(args.sigma, alphas, betas), cfg, "run"))


def cmd_modes(args):
    from . import modes
    from .checks import check_fmu
    check_fmu(args.fmu)
    cfg = SweepConfig(overrides=dict(args.overrides))
    path = modes.write(args.fmu, cfg, args.sigma, Path(args.out))
    print(modes.format_table(modes.load(Path(args.out))))
    print(f"modes: {path}")


def cmd_paper(args):
    main, lines = paper_points()
    done = [_run(args, main + lines, _config(args, STATS), "paper")]
    out = Path(args.out)
    from .worker import CONTACT
    done.append(_run(args, contact_points(), _config(args, CONTACT, Mode.CONTACT), "contact",
                     out=out / "contact"))
    settle = SweepConfig(tolerance=args.tolerance, stop_time=SETTLE_STOP,
                         overrides={**{k: v for k, v in args.overrides if k != "stats_t_start"},
                                    "stats_t_start": SETTLE_T_START}, stats=STATS)
    done.append(_run(args, settle_points(), settle, "settle", out=out / "settle"))
    from .worker import FLIGHT
    contact1 = SweepConfig(tolerance=args.tolerance, stop_time=args.stop_time,
                           overrides={**dict(args.overrides), "tire_contact": 1},
                           stats=STATS + FLIGHT, mode=Mode.FLIGHT, sample=FLIGHT_SAMPLE)
    done.append(_run(args, main + lines, contact1, "contact1", out=out / CONTACT1))
    from . import modes
    cfg_modes = SweepConfig(overrides=dict(args.overrides))
    print(f"modes: {modes.write(args.fmu, cfg_modes, PAPER_SIGMAS, out)}")
    from . import figures
    for folder in (out, out / CONTACT1):
        for p in figures.make_all(folder):
            print(f"figure: {p}")
    from . import report
    print(f"report: {report.write(out / CONTACT1)}")
    print(f"report: {report.write(out)}")
    if _status(*done):
        print("error: paper: " + ", ".join(f"{s['failed']} {s['label']} points" for s in done
                                           if s["failed"])
              + " failed; the figures and report.md leave them out", file=sys.stderr)
    return _status(*done)


def cmd_figures(args):
    from . import figures
    for p in figures.make_all(Path(args.out)):
        print(f"figure: {p}")


def cmd_report(args):
    from . import report
    print(f"report: {report.write(Path(args.out))}")


def cmd_bench(args):
    import os
    import platform
    main, _ = paper_points()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    t0 = time.perf_counter()
    s = E.run_points(main, _config(args, STATS), args.out, args.fmu,
                     _execution(args, fresh=True), label="bench")
    wall = time.perf_counter() - t0
    n = s["run"]
    w = s["workers"]
    cpu_bound = s["fmu_cpu_s"] / w
    print()
    print(f"bench: full paper sweep, {len(main)} runs of {args.stop_time:g} s at tolerance "
          f"{args.tolerance:g} ({w} workers, {s['chunk']} points a task); load average "
          f"before the run {load:.2f}")
    print(f"bench: {n} ok, {s['failed']} failed")
    print(f"bench: total wall time {wall:.1f} s (cluster start {s['setup_s']:.1f} s + "
          f"sweep {s['sweep_s']:.1f} s)")
    print(f"bench: {n / wall:.1f} runs/s overall, {s['rate']:.1f} runs/s during the sweep")
    print(f"bench: FMU per run, measured inside the workers: {s['fmu_ms_mean']:.2f} ms wall, "
          f"{s['fmu_cpu_ms_mean']:.2f} ms CPU")
    print(f"bench: FMU CPU time in all {s['fmu_cpu_s']:.1f} s = {cpu_bound:.1f} s on {w} "
          f"workers if perfectly parallel ({100 * cpu_bound / wall:.0f} % of the wall time): "
          + ("the FMU is the bottleneck" if cpu_bound > 0.8 * wall else
             "the rest is overhead or other processes on the machine"))
    if load > 0.5:
        print(f"bench: note: the machine was busy before the run (load {load:.2f}); other "
              f"processes share the cores, so the wall time is pessimistic")
    verdict = "MET" if wall < 60 else "MISSED"
    print(f"bench: target < 60 s: {verdict}")
    rec = dict(s, total_wall_s=wall, overall_rate=n / wall, fmu_bound_s=cpu_bound,
               target_s=60.0, met=wall < 60, cpus=os.cpu_count(), python=platform.python_version(),
               loadavg_1min_before=load,
               command="sweep.py bench" + (f" --tolerance {args.tolerance:g}"
                                            if args.tolerance != 1e-6 else ""),
               when=time.strftime("%Y-%m-%d %H:%M:%S"))
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    runs = []
    if Path(args.json).exists():
        try:
            runs = json.loads(Path(args.json).read_text())
            runs = runs if isinstance(runs, list) else [runs]
        except ValueError:
            runs = []
    runs.append(rec)
    Path(args.json).write_text(json.dumps(runs, indent=2) + "\n")
    return _status(s)


def cmd_cost(args):
    from . import cost
    from .checks import check_fmu
    check_fmu(args.fmu)
    res = cost.measure(args.fmu, args.tolerances, args.points, args.stop_time,
                       args.reference_tolerance)
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(res, indent=2) + "\n")


def cmd_overhead(args):
    from . import overhead
    from .checks import check_fmu
    check_fmu(args.fmu)
    rows = overhead.measure(args.fmu, args.points, args.workers)
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return _status(*({"failed": r["failed"]} for r in rows))


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        return {"run": cmd_run, "paper": cmd_paper, "modes": cmd_modes, "figures": cmd_figures,
                "report": cmd_report,
                "bench": cmd_bench, "cost": cmd_cost,
                "overhead": cmd_overhead}[args.cmd](args) or 0
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
