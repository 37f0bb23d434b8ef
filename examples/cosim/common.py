"""What the three co-simulation examples share: the FMUs, the experiment, the
variable names, the command line, CSV and plot output, and the comparison of
two runs.

The system: the ``Road`` FMU (no inputs; outputs ``z_fl`` .. ``z_rr``) drives
the ``FullCar`` FMU (``road_mode = 0``, inputs ``road_in_fl`` .. ``road_in_rr``).
Every master couples them the same way, zero-order-hold Jacobi: at each
communication point t_k the road heights z_j(t_k) are passed to FullCar and
held over [t_k, t_k + h], then both FMUs step. Every CSV row k holds the
values at t_k: the road heights the master read there and FullCar's outputs (every Real
output of its modelDescription.xml: positions, velocities, tire loads, the
statistics and ride metrics).

Paths are relative to this file (the repo root is two levels up), so the
examples run from anywhere.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO_ROOT = HERE.parents[1]
FMU_DIR = REPO_ROOT / "target" / "fmu"
FULLCAR_FMU = FMU_DIR / "FullCar.fmu"
ROAD_FMU = FMU_DIR / "Road.fmu"
OSP_FILE = HERE / "OspSystemStructure.xml"
DEFAULT_OUT = REPO_ROOT / "out" / "cosim"

# Instance names (libcosim's OspSystemStructure.xml uses the same ones).
ROAD = "road"
CAR = "car"

CORNERS = ("fl", "fr", "rl", "rr")
ROAD_OUTPUTS = tuple(f"z_{c}" for c in CORNERS)          # Road -> master
CAR_INPUTS = tuple(f"road_in_{c}" for c in CORNERS)      # master -> FullCar
CONNECTIONS = tuple(zip(ROAD_OUTPUTS, CAR_INPUTS))
CAR_POSITIONS = ("z_s", "phi", "theta") + tuple(f"z_u_{c}" for c in CORNERS)
"""FullCar's positions: what two runs are compared on (max_abs_diff)."""
TIRE_LOADS = tuple(f"tire_load_{c}" for c in CORNERS)
RECORDED = CAR_POSITIONS + TIRE_LOADS
"""FullCar's outputs a run records by default (--all-outputs: every one)."""
# FullCar's own applied road (road_mode = 1 runs record these as the road).
CAR_ROAD = tuple(f"road_{c}" for c in CORNERS)
UNITS = {"phi": "rad", "theta": "rad"}

# FullCar's DefaultExperiment.
START, STOP, STEP, TOLERANCE = 0.0, 20.0, 1e-3, 1e-6

# Road cases: Road parameters for each --road choice (everything else at the
# FMU's defaults).
ROAD_CASES = {
    "square": {"road_kind": 0},
    "bump": {"road_kind": 1},
    "random": {"road_kind": 2},
}
CAR_PARAMS = {"road_mode": 0}


@dataclass
class Experiment:
    """One coupled run: Road and FullCar parameters, time grid, tolerance."""

    road: dict = field(default_factory=lambda: dict(ROAD_CASES["square"]))
    car: dict = field(default_factory=lambda: dict(CAR_PARAMS))
    start: float = START
    stop: float = STOP
    step: float = STEP
    tolerance: float = TOLERANCE
    outputs: tuple = RECORDED
    """FullCar's outputs to record at each communication point."""

    @property
    def columns(self) -> tuple:
        """The table's and the CSV's columns: time, the road heights, the outputs."""
        return ("time",) + ROAD_OUTPUTS + tuple(self.outputs)

    @property
    def n_steps(self) -> int:
        n = round((self.stop - self.start) / self.step)
        if n < 1 or not math.isclose(n * self.step, self.stop - self.start, rel_tol=1e-9):
            raise ValueError(f"stop - start = {self.stop - self.start:g} s is not a whole "
                             f"number of steps of {self.step:g} s")
        return n

    def times(self) -> np.ndarray:
        """The communication points t_k = start + k h, k = 0 .. n."""
        return self.start + self.step * np.arange(self.n_steps + 1)


class CosimError(RuntimeError):
    """A master call that reported failure."""


def check(ok, what: str, detail=None):
    """Fail loudly when a master call returned a failure flag."""
    if not ok:
        msg = f"{what} failed"
        if detail is not None:
            d = detail() if callable(detail) else detail
            if d:
                msg += f": {d}"
        raise CosimError(msg)
    return ok


def require_fmus(*paths: Path) -> None:
    missing = [p for p in (paths or (FULLCAR_FMU, ROAD_FMU)) if not p.is_file()]
    if missing:
        names = ", ".join(str(p.relative_to(REPO_ROOT)) for p in missing)
        raise SystemExit(f"error: {names} not found; build with `cargo xtask bundle`")


@contextmanager
def captured_stdout(sink: list):
    """Collect what native code writes to file descriptor 1 (libcosim and ecos
    log there) into sink, one string per line."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            sink.extend(tmp.read().decode("utf-8", "replace").splitlines())


# ---------------------------------------------------------------------------
# model descriptions
# ---------------------------------------------------------------------------

_MD_CACHE: dict = {}


def model_description(fmu: Path):
    key = str(fmu)
    if key not in _MD_CACHE:
        from fmpy import read_model_description
        _MD_CACHE[key] = read_model_description(key)
    return _MD_CACHE[key]


def variables(fmu: Path) -> dict:
    """name -> fmpy ScalarVariable of an FMU."""
    return {v.name: v for v in model_description(fmu).modelVariables}


def variable(fmu: Path, name: str):
    vs = variables(fmu)
    if name not in vs:
        raise CosimError(f"{fmu.name} has no variable named {name!r}")
    return vs[name]


def car_outputs(fmu: Path = FULLCAR_FMU) -> tuple:
    """Every Real output of FullCar, as its modelDescription.xml lists them,
    the positions first (the tire loads, the statistics and ride metrics
    included): what --all-outputs records."""
    names = [v.name for v in model_description(fmu).modelVariables
             if v.causality == "output" and v.type == "Real"]
    missing = [n for n in CAR_POSITIONS + TIRE_LOADS if n not in names]
    if missing:
        raise CosimError(f"{fmu.name} has no outputs {missing}; rebuild it with "
                         "`cargo xtask bundle`")
    return CAR_POSITIONS + tuple(n for n in names if n not in CAR_POSITIONS)


def value_reference(fmu: Path, name: str) -> int:
    return int(variable(fmu, name).valueReference)


def typed(fmu: Path, name: str, value):
    """value converted to the Python type of the variable's declared FMI type
    (int for Integer and Enumeration, float for Real, bool for Boolean): some
    masters pick the FMI type from the Python type."""
    t = variable(fmu, name).type
    if t in ("Integer", "Enumeration"):
        if float(value) != int(float(value)):
            raise CosimError(f"{fmu.name}: {name} is an {t}, got {value!r}")
        return int(float(value))
    if t == "Real":
        return float(value)
    if t == "Boolean":
        if isinstance(value, str):
            return value.strip().lower() in ("1", "true", "yes")
        return bool(value)
    return str(value)


def typed_params(fmu: Path, params: dict) -> dict:
    return {k: typed(fmu, k, v) for k, v in params.items()}


# ---------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------

def _assignment(text: str):
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def parse_args(master: str, doc: str, argv=None):
    ap = argparse.ArgumentParser(prog=f"{master}.py", description=doc.strip().splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(doc.strip().splitlines()[1:]))
    ap.add_argument("out_dir", nargs="?", default=str(DEFAULT_OUT),
                    help="output folder for the CSV and the plot (default: out/cosim/ "
                         "at the repo root)")
    ap.add_argument("--road", choices=sorted(ROAD_CASES), default="square",
                    help="road profile (Road's road_kind); default: square wave of Eq. 10")
    ap.add_argument("--set", dest="road_set", action="append", type=_assignment, default=[],
                    metavar="NAME=VALUE", help="a further Road parameter (repeatable)")
    ap.add_argument("--car-set", dest="car_set", action="append", type=_assignment,
                    default=[], metavar="NAME=VALUE",
                    help="a further FullCar parameter (repeatable)")
    ap.add_argument("--stop", type=float, default=STOP, help=f"stop time [s] (default {STOP:g})")
    ap.add_argument("--step", type=float, default=STEP,
                    help=f"communication step [s] (default {STEP:g})")
    ap.add_argument("--tolerance", type=float, default=TOLERANCE,
                    help=f"FullCar's solver tolerance (default {TOLERANCE:g})")
    ap.add_argument("--name", default=master,
                    help=f"file stem of the CSV and PNG (default {master})")
    ap.add_argument("--all-outputs", action="store_true",
                    help="record every Real output of FullCar (velocities, accelerations, "
                         "tire forces and loads, the statistics and ride metrics), not only "
                         "the positions and tire loads")
    ap.add_argument("--no-plot", action="store_true", help="write the CSV only")
    return ap.parse_args(argv)


def experiment_from_args(args) -> Experiment:
    road = dict(ROAD_CASES[args.road])
    road.update(dict(args.road_set))
    car = dict(CAR_PARAMS)
    car.update(dict(args.car_set))
    return Experiment(road=typed_params(ROAD_FMU, road), car=typed_params(FULLCAR_FMU, car),
                      stop=args.stop, step=args.step, tolerance=args.tolerance,
                      outputs=car_outputs() if args.all_outputs else RECORDED)


def main(master: str, doc: str, run, argv=None, fmus=(FULLCAR_FMU, ROAD_FMU)) -> int:
    """Command line of every example: run(exp) -> array of exp.columns, then
    CSV + plot into the output folder."""
    args = parse_args(master, doc, argv)
    require_fmus(*fmus)
    exp = experiment_from_args(args)
    t0 = time.perf_counter()
    try:
        data = run(exp)
    except CosimError as e:
        print(f"{master}: error: {e}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{args.name}.csv"
    write_csv(csv_path, data, exp.columns)
    written = [csv_path]
    if not args.no_plot:
        png_path = out / f"{args.name}.png"
        plot(png_path, as_dict(data, exp.columns),
             f"{master}: Road ({args.road}) -> FullCar, h = {exp.step:g} s")
        written.append(png_path)
    print(f"{master}: {exp.n_steps} steps of {exp.step:g} s in {wall:.2f} s wall; "
          f"wrote {', '.join(str(p) for p in written)}")
    return 0


# ---------------------------------------------------------------------------
# results: CSV, plot, comparison
# ---------------------------------------------------------------------------

def new_table(exp: Experiment) -> np.ndarray:
    """An (n + 1) x len(exp.columns) table, NaN-filled, times set."""
    data = np.full((exp.n_steps + 1, len(exp.columns)), np.nan)
    data[:, 0] = exp.times()
    return data


def check_table(data: np.ndarray, master: str, exp: Experiment) -> np.ndarray:
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise CosimError(f"{master}: {int(bad.sum())} missing or non-finite values "
                         f"(first: {exp.columns[c]} at row {r})")
    return data


def write_csv(path: Path, data: np.ndarray, columns) -> None:
    """All digits (repr precision), so that round-off comparisons survive."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        w.writerows([repr(x) for x in row] for row in data.tolist())


def read_csv(path: Path) -> dict:
    """{column: array} of a CSV written by write_csv."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    return {name: body[:, i] for i, name in enumerate(header)}


def as_dict(data: np.ndarray, columns) -> dict:
    return {name: data[:, i] for i, name in enumerate(columns)}


def plot(path: Path, d: dict, title: str) -> None:
    """Road, body heave, body angles, wheel heave and tire loads against time;
    d: {column: array}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = d["time"]
    fig, axes = plt.subplots(5, 1, figsize=(10, 12), sharex=True)
    for name in ROAD_OUTPUTS:
        axes[0].step(t, d[name], where="post", lw=0.8, label=name)
    axes[0].set_ylabel("road [m]")
    axes[1].plot(t, d["z_s"], lw=0.8, label="z_s")
    axes[1].set_ylabel("body heave [m]")
    for name in ("phi", "theta"):
        axes[2].plot(t, d[name], lw=0.8, label=name)
    axes[2].set_ylabel("body angles [rad]")
    for c in CORNERS:
        axes[3].plot(t, d[f"z_u_{c}"], lw=0.8, label=f"z_u_{c}")
    axes[3].set_ylabel("wheel heave [m]")
    for name in TIRE_LOADS:
        axes[4].plot(t, 1e-3 * np.asarray(d[name]), lw=0.8, label=name)
    axes[4].axhline(0.0, color="k", lw=0.6)
    axes[4].set_ylabel("tire load L0 - F_t [kN]\n(< 0: the linear tire pulls)")
    axes[4].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=4)
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def max_abs_diff(a: dict, b: dict, names=CAR_POSITIONS) -> dict:
    """{name: (max |a - b|, time of it)} over the common time grid."""
    if len(a["time"]) != len(b["time"]) or np.max(np.abs(a["time"] - b["time"])) > 1e-9:
        raise CosimError("the two runs have different time grids")
    out = {}
    for n in names:
        e = np.abs(np.asarray(a[n]) - np.asarray(b[n]))
        k = int(np.argmax(e))
        out[n] = (float(e[k]), float(a["time"][k]))
    return out


def format_diff(diff: dict) -> str:
    return ", ".join(f"{n} {e:.2e} {UNITS.get(n, 'm')} (t={t:.3f})"
                     for n, (e, t) in diff.items())


if __name__ == "__main__":  # pragma: no cover
    sys.exit("common.py is a module of the examples, not an example")
