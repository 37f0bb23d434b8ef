"""The car's linear modes per sigma, as the FMU computes them (SPEC 1.9,
docs/MODEL.md section 10): ``mode_f_k`` (Hz, ascending), ``mode_zeta_k`` and
``mode_dof_k`` (the coordinate with the largest kinetic-energy share), read
after fmi2ExitInitializationMode.  ``write`` saves them to
``<out>/modes.json`` for the report."""

from __future__ import annotations

import json
from pathlib import Path

from . import worker as W
from .config import SweepConfig

N_MODES = 7
DOF_NAMES = {1: "heave (z_s)", 2: "roll (phi)", 3: "pitch (theta)",
             4: "front wheel (z_u_fl)", 5: "front wheel (z_u_fr)",
             6: "rear wheel (z_u_rl)", 7: "rear wheel (z_u_rr)", 0: "overdamped"}
"""mode_dof_k -> what moves most (SPEC 1.9: 1 z_s, 2 phi, 3 theta, 4-7 the
wheels; on the symmetric car left and right tie and the left one is named)."""


def measure(fmu, cfg: SweepConfig, sigmas) -> dict:
    """{"fmu_sha256", "overrides", "road_f" (Hz, the road's frequency, for the
    report), "modes": [{"sigma", "f", "zeta", "dof"}]}."""
    data = Path(fmu).read_bytes()
    sha = W.fmu_digest(data)
    runner = W.Runner(W.extracted(data, sha), "modes")
    f_vr = runner._vrs(f"mode_f_{k}" for k in range(1, N_MODES + 1))
    z_vr = runner._vrs(f"mode_zeta_{k}" for k in range(1, N_MODES + 1))
    d_vr = runner._vrs(f"mode_dof_{k}" for k in range(1, N_MODES + 1))
    rows = []
    road_f = None
    try:
        for s in sigmas:
            runner.start(cfg, s, 0.0, 0.0)       # the modes do not depend on the road
            rows.append({"sigma": float(s), "f": list(runner.slave.getReal(f_vr)),
                         "zeta": list(runner.slave.getReal(z_vr)),
                         "dof": [int(x) for x in runner.slave.getInteger(d_vr)]})
            road_f = runner.slave.getReal(runner._vrs(["road_f"]))[0]
            runner.slave.reset()
    finally:
        runner.close()
    return {"fmu_sha256": sha, "overrides": dict(cfg.overrides), "road_f": road_f, "modes": rows}


def write(fmu, cfg: SweepConfig, sigmas, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "modes.json"
    path.write_text(json.dumps(measure(fmu, cfg, sigmas), indent=2) + "\n")
    return path


def load(folder: Path) -> dict | None:
    path = Path(folder) / "modes.json"
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except ValueError:
        return None


def by_sigma(m: dict) -> dict:
    return {round(r["sigma"], 9): r for r in m["modes"]}


def roll_mode(row: dict):
    """(frequency, damping ratio) of the mode that rolls the body, or None."""
    for f, z, d in zip(row["f"], row["zeta"], row["dof"]):
        if d == 2:
            return f, z
    return None


def format_table(m: dict, sigmas=(0.0, 1.0, 2.0)) -> str:
    """Markdown table: one row per mode, f (Hz), zeta and what moves per sigma."""
    rows = by_sigma(m)
    sig = [s for s in sigmas if round(s, 9) in rows] or sorted(rows)
    out = ["| mode | " + " | ".join(f"σ = {100 * s:g} %: f [Hz], ζ, moves" for s in sig) + " |",
           "| --- |" + " --- |" * len(sig)]
    for k in range(N_MODES):
        cells = []
        for s in sig:
            r = rows[round(s, 9)]
            cells.append(f"{r['f'][k]:.3f}, {r['zeta'][k]:.3f}, {DOF_NAMES.get(r['dof'][k], '?')}")
        out.append(f"| {k + 1} | " + " | ".join(cells) + " |")
    return "\n".join(out)
