#!/usr/bin/env python3
"""Run the FullCar FMU's default experiment in FMPy.

Reads the DefaultExperiment of target/fmu/FullCar.fmu (0 .. 20 s, tolerance
1e-6, output interval = stepSize 1e-3), simulates it as co-simulation, writes
every output to out/default.csv (positions, velocities, accelerations, tire
forces and loads, the statistics and ride metrics) and a four-panel plot
(body heave, pitch and roll, wheel travel, tire loads) to out/default.png,
and prints the wall time of the simulation and the statistics at the end.

Usage (from the repo root, after `cargo xtask bundle`):
    .venv/bin/python examples/run_default.py [--fmu PATH] [--out-dir DIR] [--set NAME=VALUE ...]
e.g. --set tire_contact=1 (the tire that leaves the road) or --set sigma=2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "FullCar.fmu"))
    ap.add_argument("--out-dir", default=str(ROOT / "out"))
    ap.add_argument("--set", dest="params", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter's start value (repeatable), e.g. --set tire_contact=1")
    args = ap.parse_args(argv)

    fmu = Path(args.fmu)
    if not fmu.is_file():
        print(f"error: {fmu} not found; build it with `cargo xtask bundle`", file=sys.stderr)
        return 1
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.util import write_csv

    md = read_model_description(str(fmu))
    de = md.defaultExperiment
    start = float(de.startTime) if de is not None and de.startTime is not None else 0.0
    stop = float(de.stopTime) if de is not None and de.stopTime is not None else 20.0
    tol = float(de.tolerance) if de is not None and de.tolerance is not None else 1e-6
    step = float(de.stepSize) if de is not None and de.stepSize is not None else 1e-3
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    try:
        start_values = _start_values(md, args.params)
    except ValueError as e:
        print(f"error: --set: {e}", file=sys.stderr)
        return 1

    unzipped = extract(str(fmu))
    t0 = time.perf_counter()
    res = simulate_fmu(unzipped, model_description=md, fmi_type="CoSimulation",
                       start_time=start, stop_time=stop, relative_tolerance=tol,
                       output_interval=step, output=outputs, start_values=start_values)
    wall = time.perf_counter() - t0

    csv_path = out_dir / "default.csv"
    write_csv(str(csv_path), res)
    png_path = out_dir / "default.png"
    plot(res, png_path, md, tol, step, start_values)

    n_steps = len(res) - 1
    print(f"FullCar default experiment: {start:g} .. {stop:g} s, tolerance {tol:g}, "
          f"{n_steps} communication steps of {step:g} s")
    print(f"simulation wall time (FMPy simulate_fmu): {wall * 1e3:.1f} ms")
    corners = ("fl", "fr", "rl", "rr")
    groups = [("permanent-regime statistics", ["z_s_max", "phi_max", "theta_max"]
               + [f"z_u_max_{c}" for c in corners] + ["a_z_s_rms"]),
              ("tire loads (tire_contact = %d)"
               % int(start_values.get("tire_contact", _start(md, "tire_contact", 0))),
               [f"tire_load_min_{c}" for c in corners] + [f"airborne_time_{c}" for c in corners]),
              ("ride metrics", ["a_z_s_wrms"] + [f"f_tire_dyn_rms_{c}" for c in corners]
               + [f"defl_max_{c}" for c in corners])]
    for title, names in groups:
        names = [n for n in names if n in res.dtype.names]
        if names:
            print(f"{title} at t = {res['time'][-1]:g} s: "
                  + ", ".join(f"{n} = {res[n][-1]:.6g}" for n in names))
    print(f"wrote {csv_path.relative_to(ROOT) if csv_path.is_relative_to(ROOT) else csv_path} "
          f"and {png_path.relative_to(ROOT) if png_path.is_relative_to(ROOT) else png_path}")
    return 0


def _start_values(md, assignments):
    """{name: value} from NAME=VALUE texts, in each parameter's FMI type."""
    types = {v.name: v.type for v in md.modelVariables
             if v.causality == "parameter" and v.variability != "constant"}
    out = {}
    for text in assignments:
        name, sep, value = text.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or name not in types:
            raise ValueError(f"{text!r}: not NAME=VALUE with NAME a parameter of the FMU")
        if types[name] == "Boolean":
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError(f"{name} is a Boolean, not {value!r}")
            out[name] = value.lower() in ("true", "1")
        elif types[name] in ("Integer", "Enumeration"):
            out[name] = int(value)
        else:
            out[name] = float(value)
    return out


def _start(md, name, default):
    """The start value of a parameter in the model description."""
    for v in md.modelVariables:
        if v.name == name and v.start is not None:
            return type(default)(v.start)
    return default


def plot(res, path, md, tol, step, params=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["time"]
    fig, axes = plt.subplots(4, 1, figsize=(11, 12), sharex=True, constrained_layout=True)
    fig.suptitle(f"FullCar FMU, default experiment (FMPy co-simulation, tolerance {tol:g}, "
                 f"step {step:g} s)"
                 + "".join(f", {k} = {v}" for k, v in (params or {}).items()))

    ax = axes[0]
    ax.plot(t, 1e3 * res["z_s"], color="C0", lw=0.8)
    ax.set_title("Body heave")
    ax.set_ylabel("z_s [mm]")

    ax = axes[1]
    ax.plot(t, np.rad2deg(res["theta"]), color="C1", lw=0.8, label="pitch θ (theta)")
    ax.plot(t, np.rad2deg(res["phi"]), color="C2", lw=0.8, label="roll φ (phi)")
    ax.set_title("Body pitch and roll")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="upper right")

    ax = axes[2]
    for c, col in zip(("fl", "fr", "rl", "rr"), ("C3", "C4", "C5", "C6")):
        ls = "--" if c in ("fr", "rr") else "-"
        ax.plot(t, 1e3 * res["z_u_" + c], color=col, lw=0.7, ls=ls, label=f"z_u_{c}")
    ax.set_title("Wheel travel (unsprung mass heave)")
    ax.set_ylabel("z_u [mm]")
    ax.legend(loc="upper right", ncol=4)

    ax = axes[3]
    for c, col in zip(("fl", "fr", "rl", "rr"), ("C3", "C4", "C5", "C6")):
        ls = "--" if c in ("fr", "rr") else "-"
        ax.plot(t, 1e-3 * res["tire_load_" + c], color=col, lw=0.7, ls=ls, label=f"tire_load_{c}")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_title("Total tire load L0 - F_t (below 0 the paper's linear tire pulls the wheel down)")
    ax.set_ylabel("tire load [kN]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", ncol=4)

    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
