"""The report's sections beyond the paper's figures: ground contact with the
tire that leaves the road, comfort and road holding, the linear modes, and
which claims change verdict when the tires can leave the road.

Each function takes results folders (data.Results) and returns the lines of
its section, every number computed from them.
"""

from __future__ import annotations

import numpy as np

from . import modes as modes_mod
from .data import CORNERS, Maps, Results
from .fmt import chg, pct, sig

FRONT, REAR = ("fl", "fr"), ("rl", "rr")


def tire_contact(R: Results) -> int:
    """The tire law a sweep ran with (SPEC 1.7): 0 linear, 1 unilateral."""
    return int(R.config.overrides.get("tire_contact", 0))


def window(R: Results):
    """The statistics window [t_on, t_stop] of a sweep, in s."""
    return float(R.config.overrides.get("stats_t_start", 10.0)), R.config.stop_time


def map_sigmas(R: Results):
    return [s for s in R.sigmas() if R.has_map(s)]


def has_flight(R: Results | None) -> bool:
    """A sweep with tire_contact = 1 that ran the all-airborne check."""
    return (R is not None and len(R) > 0 and tire_contact(R) == 1
            and "all_airborne" in R.stats and bool(map_sigmas(R)))


def flight_table(F: Results) -> dict:
    """Per sigma (full maps only): the share of the (alpha, beta) cells where
    all four wheels are off the road together at some instant (yes), never
    (no), undecided; the mean airborne share of the window per wheel; the
    cells where they never are."""
    M = Maps(F)
    t_on, t_stop = window(F)
    out = {}
    for s in map_sigmas(F):
        a, b, z = M("all_airborne", s)
        A, B = np.meshgrid(a, b)
        air = {c: M.z(f"airborne_time_{c}", s) / (t_stop - t_on) for c in CORNERS}
        allw = np.stack(list(air.values()))
        out[s] = {"cells": z.size, "yes": float(np.mean(z == 1)), "no": float(np.mean(z == 0)),
                  "undecided": float(np.mean(z == -1)),
                  "air": {c: float(v.mean()) for c, v in air.items()},
                  "air_min": float(allw.min()), "air_max": float(allw.max()),
                  "no_cells": [(float(x), float(y)) for x, y in zip(A[z == 0], B[z == 0])]}
    return out


def ground_contact_section(R: Results, F: Results | None, C: Results | None, folder_name=""):
    """Airborne times per wheel and sigma, where all four fly at once (F, a
    sweep with tire_contact = 1 and the all-airborne check), and how the
    linear tire of the paper pulls (R's tire_load_min_*, the sampled check C)."""
    L = []
    if has_flight(F):
        t_on, t_stop = window(F)
        tab = flight_table(F)
        where = "this sweep" if F is R else f"`{folder_name or F.folder.name}/`"
        L.append(f"With the tire that leaves the road (`tire_contact = 1`, "
                 f"{where}, {len(F)} runs), over the window "
                 f"[{t_on:g}, {t_stop:g}] s. Airborne time: the mean over the (α, β) plane of "
                 "`airborne_time_*` as a share of the window, and the least and most of any "
                 "wheel at any cell. All four off at once: the share of the plane's cells "
                 "where all four wheels are off the road at the same instant at some time "
                 "of the window, proved by the worker's check (below), where they never are, "
                 "and where the check could not tell.")
        L.append("")
        L.append("| σ | airborne fl | fr | rl | rr | least–most | all four off at once | never | undecided |")
        L.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for s, t in tab.items():
            L.append(f"| {sig(s)} | " + " | ".join(pct(t["air"][c]) for c in CORNERS)
                     + f" | {pct(t['air_min'])}–{pct(t['air_max'])} | {pct(t['yes'])} | "
                     f"{pct(t['no'])} | {pct(t['undecided'])} |")
        L.append("")
        never = {s: t["no_cells"] for s, t in tab.items() if t["no_cells"]}
        if never:
            L.append("Cells where the four wheels are never off the road all at once: "
                     + "; ".join(f"σ = {sig(s)}: {len(c)} cells, e.g. "
                                 + ", ".join(f"({a:g}°, {b:g}°)" for a, b in c[:4])
                                 for s, c in never.items()) + ".")
            L.append("")
        h = F.config.sample
        L.append(f"**How it is known.** A run-time check in the worker (`sweep.py run "
                 f"--all-airborne {h:g}`): after the one `doStep` to the window's start, the "
                 f"worker steps the window in steps of h = {1e3 * h:g} ms and reads the four "
                 "`airborne_time_*` and `tire_load_*` after each. If wheel j gained Δ_j of "
                 "airborne time in a step, all four flew together for at least ΣΔ_j − 3h of "
                 "it; that (above a 10 µs margin), or four loads of exactly 0, proves an "
                 "instant with all four off, and the run ends in one `doStep`. A step in which "
                 "some wheel flew at most 10 µs cannot hold one. A step that is neither is "
                 "redone from its start (`fmi2SetFMUstate`) in steps of h/10, and those again "
                 "at h/100; what is still open after that is 'undecided': in some step of "
                 f"{1e6 * h / 100:g} µs all four wheels flew more than 10 µs, and whether "
                 "together cannot be told (if they were, it was for less than that step). "
                 "The airborne times "
                 "come from the FMU's lift-off and touchdown events, exact to the solver "
                 "tolerance (about 1e-6 s at 1e-6), so the verdicts are exact up to the "
                 "10 µs margin: 'never' means that in no step did the four flights overlap "
                 "for more than 10 µs. The statistics of these runs are those of one "
                 "`doStep`, bit for bit. On asymmetric roads the flying wheels are chaotic "
                 "(README, 'Where the accuracy promise ends with tire contact'): the verdict "
                 "of one cell is that of one of many equally valid trajectories, the shares "
                 "over the plane are what is robust.")
        L.append("")
    else:
        L.append("The sweep with the tire that leaves the road (`contact1/`, `tire_contact = "
                 "1` with `--all-airborne`) was not run.")
        L.append("")
    if tire_contact(R) == 0 and "tire_load_min_fl" in R.stats and map_sigmas(R):
        M = Maps(R)
        sg = map_sigmas(R)
        pull = {s: float(np.mean(np.all(np.stack([M.z(f"tire_load_min_{c}", s) < 0
                                                  for c in CORNERS]), axis=0))) for s in sg}
        low = {s: min(float(M.z(f"tire_load_min_{c}", s).min()) for c in CORNERS) for s in sg}
        L.append("**The paper's linear tire** (`tire_contact = 0`, the main sweep) never leaves "
                 "the road: it pulls the wheel down instead. Share of the (α, β) plane where "
                 "every wheel's total load `tire_load_min_*` goes negative at some time of "
                 "the window: " + ", ".join(f"σ = {sig(s)}: {pct(v)}" for s, v in pull.items())
                 + "; the lowest load anywhere: "
                 + ", ".join(f"{sig(s)}: {v / 1e3:.1f} kN" for s, v in low.items()) + ".")
        L.append("")
    if C is not None and len(C):
        tens = max(r["tension_max"] for r in C.rows)
        lost = sum(1 for r in C.rows if r["min_contact"] < 0.5)
        L.append(f"The sampled check of `contact/` ({len(C)} runs, linear tire, every "
                 f"{1e3 * C.config.sample:g} ms) counts a wheel off the road when its load is "
                 f"not positive: no wheel under load at some sample in {lost} of its runs; "
                 f"the tire force reaches {tens:.1f} × the static load.")
        L.append("")
    return L


def _axle(M, s, corners):
    return np.mean([M.z(f"f_tire_dyn_rms_{c}", s) for c in corners], axis=0)


def ride_rows(R: Results):
    """Per sigma > 0 against sigma = 0: comfort (a_z_s_wrms) and road holding
    (f_tire_dyn_rms, mean of each axle): means, mean change, share of the
    cells that improve (lower), correlation of the cell-wise changes."""
    M = Maps(R)
    sg = map_sigmas(R)
    if 0.0 not in sg:
        return {}
    w0, f0, r0 = M.z("a_z_s_wrms", 0.0), _axle(M, 0.0, FRONT), _axle(M, 0.0, REAR)
    out = {}
    for s in sg:
        w, f, r = M.z("a_z_s_wrms", s), _axle(M, s, FRONT), _axle(M, s, REAR)
        a, b, _ = M("a_z_s_wrms", s)
        i, j = np.unravel_index(int(np.argmax(w)), w.shape)
        row = {"w": float(w.mean()), "f": float(f.mean()), "r": float(r.mean()),
               "w_worst": float(w.max()), "w_worst_at": (float(a[j]), float(b[i]))}
        if s > 0:
            row.update(w_chg=float(w.mean() / w0.mean() - 1), f_chg=float(f.mean() / f0.mean() - 1),
                       r_chg=float(r.mean() / r0.mean() - 1),
                       w_low=float(np.mean(w < w0 * (1 - 1e-9))),
                       f_low=float(np.mean(f < f0 * (1 - 1e-9))),
                       r_low=float(np.mean(r < r0 * (1 - 1e-9))),
                       both=float(np.mean((w < w0 * (1 - 1e-9)) & (f < f0 * (1 - 1e-9)))),
                       corr=float(np.corrcoef((w / w0).ravel(), (f / f0).ravel())[0, 1]))
        out[s] = row
    return out


def has_ride(R: Results | None) -> bool:
    return (R is not None and len(R) > 0 and {"a_z_s_wrms", "f_tire_dyn_rms_fl"} <= set(R.stats)
            and 0.0 in map_sigmas(R) and len(map_sigmas(R)) > 1
            and float(np.max(Maps(R).z("a_z_s_wrms", 0.0))) > 0)


def ride_section(sweeps):
    """sweeps: [(label, Results)]: one table per tire law."""
    L = ["Comfort is `a_z_s_wrms`, the RMS of the body's heave acceleration weighted by "
         "ISO 2631-1 W_k; road holding is `f_tire_dyn_rms_*`, the RMS of the dynamic tire "
         "force, here the mean of the two wheels of an axle. Lower is better for both. Each "
         "σ > 0 against σ = 0 over the unique (α, β) cells: the mean over the plane, its "
         "change, and the share of the cells that improve.", ""]
    summary = []
    for label, R in sweeps:
        rows = ride_rows(R)
        if not rows:
            continue
        L.append(f"**{label}** (`{R.folder.name}/`):")
        L.append("")
        L.append("| σ | comfort: a_z_s_wrms [m/s²] | cells better | front f_tire_dyn_rms [kN] | "
                 "cells better | rear [kN] | cells better | better in both comfort and front | "
                 "correlation of the changes |")
        L.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for s, r in rows.items():
            if s == 0:
                L.append(f"| {sig(s)} | {r['w']:.2f} | | {r['f'] / 1e3:.2f} | | "
                         f"{r['r'] / 1e3:.2f} | | | |")
            else:
                L.append(f"| {sig(s)} | {r['w']:.2f} ({chg(r['w_chg'])}) | {pct(r['w_low'])} | "
                         f"{r['f'] / 1e3:.2f} ({chg(r['f_chg'])}) | {pct(r['f_low'])} | "
                         f"{r['r'] / 1e3:.2f} ({chg(r['r_chg'])}) | {pct(r['r_low'])} | "
                         f"{pct(r['both'])} | {r['corr']:+.2f} |")
        L.append("")
        bar = [s for s in rows if s > 0]
        if bar:
            wc = [rows[s]["w_chg"] for s in bar]
            fc = [rows[s]["f_chg"] for s in bar]
            rc = [rows[s]["r_chg"] for s in bar]
            corr = [rows[s]["corr"] for s in bar]
            worst = {(round(rows[s]["w_worst"], 6), rows[s]["w_worst_at"]) for s in rows}
            at = rows[0.0]["w_worst_at"]
            tie = ("comfort and front road holding improve together where they change (the "
                   "cell-wise changes correlate, " + ", ".join(f"{c:+.2f}" for c in corr) + ")"
                   if min(corr) > 0.3 else
                   "comfort and front road holding trade against each other (the cell-wise "
                   "changes anti-correlate, " + ", ".join(f"{c:+.2f}" for c in corr) + ")"
                   if max(corr) < -0.3 else
                   "the cell-wise changes of comfort and front road holding are not tied "
                   "(correlation " + ", ".join(f"{c:+.2f}" for c in corr) + ")")
            summary.append(
                f"{label}: with the bar the mean comfort figure changes by {chg(min(wc))} to "
                f"{chg(max(wc))}, the front axle's dynamic tire force by {chg(min(fc))} to "
                f"{chg(max(fc))}, the rear's by {chg(min(rc))} to {chg(max(rc))}; {tie}; "
                + (f"the worst cell, ({at[0]:g}°, {at[1]:g}°), is the same for every σ"
                   if len(worst) == 1 else f"the worst cell without bar is ({at[0]:g}°, "
                   f"{at[1]:g}°)") + ".")
    if summary:
        L.append("**Finding.** " + " ".join(summary) + " Fig. 12 maps the changes.")
        L.append("")
    return L


def modes_section(m: dict, fmu_sha256: str):
    """The table of modes_mod.format_table and what the bar does to them."""
    rows = modes_mod.by_sigma(m)
    L = ["The FMU's linear modes (`mode_f_*`, `mode_zeta_*`, `mode_dof_*`: the car "
         "linearized at rest, SPEC 1.9; `sweep.py modes`, `modes.json`). 'Moves' is the "
         "coordinate with the largest share of the mode's kinetic energy.", "",
         modes_mod.format_table(m), ""]
    roll = {s: modes_mod.roll_mode(r) for s, r in rows.items()}
    if all(v is not None for v in roll.values()) and len(roll) > 1:
        ss = sorted(roll)
        base = rows[ss[0]]
        # the modes that no sigma moves (same frequency and coordinate to 1e-9)
        same = [k for k in range(len(base["f"]))
                if all(abs(rows[s]["f"][k] - base["f"][k]) <= 1e-9 * base["f"][k]
                       and rows[s]["dof"][k] == base["dof"][k] for s in ss)]
        L.append("The bar acts on roll: the roll mode is at "
                 + ", ".join(f"{roll[s][0]:.2f} Hz (ζ = {roll[s][1]:.3f})" for s in ss)
                 + " for σ = " + ", ".join(sig(s) for s in ss)
                 + "; its damping ratio falls as it stiffens, since the dampers stay the same. "
                 + ("Unchanged by the bar: " + ", ".join(
                     f"{modes_mod.DOF_NAMES.get(base['dof'][k], '?')} at {base['f'][k]:.3f} Hz"
                     for k in same) + ". " if same else "")
                 + _moving_wheel_modes(rows, ss, same)
                 + _road_line(m, rows[ss[-1]]))
        L.append("")
    if m.get("fmu_sha256") and m["fmu_sha256"] != fmu_sha256:
        L.append(f"(Computed with another FMU build, `{m['fmu_sha256'][:16]}…`.)")
        L.append("")
    return L


def _moving_wheel_modes(rows: dict, ss, same) -> str:
    """The wheel-hop modes that sigma moves, front and rear, as 'a → b → c Hz'."""
    parts = []
    for name, dofs in (("front", (4, 5)), ("rear", (6, 7))):
        per = []
        for s in ss:
            r = rows[s]
            per.append([f for k, (f, d) in enumerate(zip(r["f"], r["dof"]))
                        if d in dofs and k not in same])
        if all(len(p) == 1 for p in per):
            parts.append(f"the {name}-wheel mode " + " → ".join(f"{p[0]:.2f}" for p in per)
                         + " Hz")
    if not parts:
        return ""
    return ("With σ the bar also moves " + " and ".join(parts) + " (the front one is the "
            "two front wheels in anti-phase, which twists the bar: docs/MODEL.md section 10). ")


def _road_line(m: dict, row: dict) -> str:
    """Where the road's frequency lies among the modes."""
    f = m.get("road_f")
    if not f:
        return ""
    below = sum(1 for x in row["f"] if x < f)
    return (f"The road's {f:g} Hz lies above {below} of the {len(row['f'])} modes "
            f"(σ = {sig(row['sigma'])}), between {max([x for x in row['f'] if x < f] or [0]):.2f} "
            f"and {min([x for x in row['f'] if x > f] or [float('inf')]):.2f} Hz.")


def _scale_lines(R0: Results, R1: Results):
    """How far the car moves with each tire law: the worst heave and roll."""
    worst = {}
    for R in (R0, R1):
        M = Maps(R)
        sg = map_sigmas(R)
        if not sg or not {"z_s_max", "phi_max"} <= set(R.stats):
            return []
        worst[tire_contact(R)] = (max(float(M.z("z_s_max", s).max()) for s in sg),
                                  max(float(M.z("phi_max", s).max()) for s in sg))
    if set(worst) != {0, 1}:
        return []
    (z0, p0), (z1, p1) = worst[0], worst[1]
    return [f"With the tire that leaves the road this road throws the car about: the largest "
            f"max |Z_s| of any cell and σ is {1e3 * z1:.0f} mm against {1e3 * z0:.0f} mm with "
            f"the linear tire, the largest roll {np.degrees(p1):.1f}° against "
            f"{np.degrees(p0):.1f}°. The verdicts of that column describe the model on the "
            "paper's square-wave road, far outside the range a linearized suspension stands "
            "for.", ""]


def comparison_section(cl0, cl1, folder1: str, R0: Results, R1: Results):
    """The claims of the main sweep (linear tire) next to those of the sweep
    with tire_contact = 1: which change verdict."""
    by1 = {c.number: c for c in cl1}
    both = [(c, by1[c.number]) for c in cl0 if c.number in by1]
    changed = [(a, b) for a, b in both if a.verdict != b.verdict]
    L = [f"The claim checks above, run again on `{folder1}/` (the same {len(both)} checks, the "
         "same points, `tire_contact = 1`). Claim 19 is judged with the tire that leaves "
         "the road in both columns.", "",
         *_scale_lines(R0, R1),
         "| # | paper's claim | linear tire (the paper's) | tire leaves the road |",
         "| --- | --- | --- | --- |"]
    for a, b in both:
        mark = " ←" if a.verdict != b.verdict else ""
        L.append(f"| {a.number} | {a.text} | {a.verdict} | **{b.verdict}**{mark} |")
    L.append("")
    if changed:
        L.append(f"**{len(changed)} claims change verdict** ("
                 + ", ".join(str(a.number) for a, _ in changed) + "). With the tire that "
                 "leaves the road:")
        L.append("")
        for a, b in changed:
            L.append(f"- **{a.number}** ({a.verdict} → {b.verdict}): {b.evidence}")
        L.append("")
    else:
        L.append("No claim changes verdict.")
        L.append("")
    return L, changed
