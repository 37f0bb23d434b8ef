"""PNG figures matching the paper's figures 2-11, from a results folder, and
figs. 12 (comfort and road holding) and 13 (airborne time, tire_contact = 1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import CORNER_NAMES, CORNERS, UNITS, Results

MAP_SIGMAS = [0.0, 1.0, 1.5, 2.0]
TICKS = np.arange(0, 361, 60)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 110, "axes.grid": False, "font.size": 9})
    return plt


def _pct(s):
    return f"{100 * s:g} %"


def _scaled(stat, z):
    return z * UNITS[stat][0]


def _unit(stat):
    return UNITS[stat][1]


def _levels(arrays, n=24):
    vals = np.concatenate([a[np.isfinite(a)].ravel() for a in arrays if a.size])
    if vals.size == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    if hi - lo < 1e-12 * max(1.0, abs(hi)):
        hi = lo + max(1e-9, 1e-3 * abs(lo))
    from matplotlib.ticker import MaxNLocator
    return MaxNLocator(nbins=n, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)


def _map_axes(ax, title):
    ax.set_xticks(TICKS)
    ax.set_yticks(TICKS)
    ax.set_xlabel("α [deg]")
    ax.set_ylabel("β [deg]")
    ax.set_title(title)
    ax.set_aspect("equal")


def _maps(fig, axes, panels, stat, levels, cmap="viridis"):
    """panels: [(title, alphas, betas, Z)] on axes; one shared colour bar."""
    cs = None
    for ax, (title, a, b, z) in zip(axes, panels):
        zz = _scaled(stat, z)
        cs = ax.contourf(a, b, zz, levels=levels, cmap=cmap, extend="neither")
        ax.contour(a, b, zz, levels=levels[::3], colors="k", linewidths=0.3, alpha=0.5)
        _map_axes(ax, title)
    if cs is not None:
        cb = fig.colorbar(cs, ax=list(axes), shrink=0.9)
        cb.set_label(f"{UNITS[stat][2]} [{_unit(stat)}]")


def _sigma_maps(R, stat, title, path):
    plt = _plt()
    sig = [s for s in MAP_SIGMAS if R.has_map(s)]
    if not sig:
        return None
    maps = [R.map(stat, s) for s in sig]
    levels = _levels([_scaled(stat, z) for _, _, z in maps])
    n = len(sig)
    cols = 2 if n > 1 else 1
    rows = (n + 1) // 2
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols + 1.2, 4.0 * rows),
                             squeeze=False, constrained_layout=True)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.remove()
    _maps(fig, axes[:n], [(f"σ = {_pct(s)}", a, b, z) for s, (a, b, z) in zip(sig, maps)],
          stat, levels)
    fig.suptitle(title)
    fig.savefig(path)
    plt.close(fig)
    return path


def fig2(R, path):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    phases = sorted({(r["alpha"], r["beta"]) for r in R.rows
                     if len(R.values("sigma", alpha=r["alpha"], beta=r["beta"])) >= 8})
    if (0.0, 180.0) not in phases and R.values("sigma", alpha=0.0, beta=180.0):
        phases.append((0.0, 180.0))
    for stat, ax in zip(["z_s_max", "phi_max"], axes):
        for a, b in sorted(phases, key=lambda p: p != (0.0, 180.0)):
            s, y = R.line(stat, "sigma", alpha=a, beta=b)
            main = (a, b) == (0.0, 180.0)
            ax.plot(100 * s, _scaled(stat, y), "o-" if main else "s--", ms=3 if main else 2.5,
                    lw=2 if main else 1, label=f"α = {a:g}°, β = {b:g}°" + (" (paper)" if main else ""))
        ax.set_xlabel("σ [%]")
        ax.set_ylabel(f"{UNITS[stat][2]} [{_unit(stat)}]")
        ax.set_xlim(0, 200)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("Vertical chassis displacement, permanent regime")
    axes[1].set_title("Roll, permanent regime")
    t0 = R.config.overrides.get("stats_t_start", 10.0)
    fig.suptitle(f"Fig. 2: chassis response vs σ (window [{t0:g}, {R.config.stop_time:g}] s)")
    fig.savefig(path)
    plt.close(fig)
    return path


def _coincide_note(R, stats, sig):
    """' (all curves coincide ...)' when every sigma gives the same values."""
    if len(sig) < 2:
        return ""
    for st in stats:
        ref = R.line(st, "beta", sigma=sig[0], alpha=0.0)[1]
        for s in sig[1:]:
            y = R.line(st, "beta", sigma=s, alpha=0.0)[1]
            if y.shape != ref.shape or np.nanmax(np.abs(y - ref)) > 1e-12:
                return ""
    return "\n(the curves of all σ coincide: with the same road left and right the bar is never twisted)"


def fig5(R, path):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    sig = [s for s in R.sigmas() if len(R.values("beta", sigma=s, alpha=0.0)) >= 3]
    for stat, ax in zip(["z_s_max", "phi_max"], axes):
        for k, s in enumerate(sig):
            b, y = R.line(stat, "beta", sigma=s, alpha=0.0)
            ax.plot(b, _scaled(stat, y), lw=2.2 - 0.35 * k, ls=["-", "--", "-.", ":", "-"][k % 5],
                    label=f"σ = {_pct(s)}")
        ax.set_xticks(TICKS)
        ax.set_xlabel("β [deg]")
        ax.set_ylabel(f"{UNITS[stat][2]} [{_unit(stat)}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("Vertical chassis displacement")
    axes[1].set_title("Roll (identically 0 at α = 0: left = right)")
    fig.suptitle("Fig. 5: influence of β at α = 0" + _coincide_note(R, ["z_s_max"], sig))
    fig.savefig(path)
    plt.close(fig)
    return path


def wheel_figs(R, folder, first_number=6):
    plt = _plt()
    sig = [s for s in MAP_SIGMAS if R.has_map(s)]
    stats = [f"z_u_max_{c}" for c in CORNERS]
    allmaps = {s: [R.map(st, s) for st in stats] for s in sig}
    levels = _levels([_scaled("z_u_max_fl", z) for s in sig for _, _, z in allmaps[s]])
    paths = []
    for s in sig:
        number = first_number + MAP_SIGMAS.index(s)
        fig, axes = plt.subplots(2, 2, figsize=(9.6, 8), constrained_layout=True)
        _maps(fig, axes.ravel(), [(CORNER_NAMES[c], a, b, z)
                                  for c, (a, b, z) in zip(CORNERS, allmaps[s])],
              "z_u_max_fl", levels, cmap="magma")
        fig.suptitle(f"Fig. {number}: maximum wheel displacements, σ = {_pct(s)} "
                     f"(colour scale shared by figs. 6-9)")
        p = folder / f"fig{number:02d}_wheels_sigma{int(round(100 * s)):03d}.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    return paths


def fig10(R, path):
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    sig = [s for s in R.sigmas() if len(R.values("beta", sigma=s, alpha=0.0)) >= 3]
    for c, ax in zip(CORNERS, axes.ravel()):
        st = f"z_u_max_{c}"
        for k, s in enumerate(sig):
            b, y = R.line(st, "beta", sigma=s, alpha=0.0)
            ax.plot(b, _scaled(st, y), lw=2.2 - 0.35 * k, ls=["-", "--", "-.", ":", "-"][k % 5],
                    label=f"σ = {_pct(s)}")
        ax.set_title(CORNER_NAMES[c])
        ax.set_xticks(TICKS)
        ax.set_xlabel("β [deg]")
        ax.set_ylabel(f"max |Z_u| [mm]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 10: influence of β on the wheel displacements, α = 0"
                 + _coincide_note(R, [f"z_u_max_{c}" for c in CORNERS], sig))
    fig.savefig(path)
    plt.close(fig)
    return path


def _change_maps(R, rows, path, title):
    """rows: [(label, unit, scale, fn(sigma) -> (alphas, betas, Z))]. Column 1:
    sigma = 0 as it is; the others: the change against sigma = 0 in %, on one
    diverging scale per row (blue = lower = better)."""
    plt = _plt()
    sig = [s for s in MAP_SIGMAS if R.has_map(s)]
    if 0.0 not in sig or len(sig) < 2:
        return None
    fig, axes = plt.subplots(len(rows), len(sig), figsize=(3.3 * len(sig) + 1.6, 3.1 * len(rows)),
                             squeeze=False, constrained_layout=True)
    for i, (label, unit, scale, fn) in enumerate(rows):
        a, b, z0 = fn(0.0)
        lv0 = _levels([scale * z0])
        cs = axes[i, 0].contourf(a, b, scale * z0, levels=lv0, cmap="viridis")
        _map_axes(axes[i, 0], f"{label}, σ = 0")
        fig.colorbar(cs, ax=axes[i, 0], shrink=0.85).set_label(f"[{unit}]")
        rel = [100 * (fn(s)[2] / z0 - 1) for s in sig[1:]]
        m = max(float(np.nanmax(np.abs(r))) for r in rel) or 1.0
        from matplotlib.ticker import MaxNLocator
        lv = MaxNLocator(nbins=20, symmetric=True).tick_values(-m, m)
        for ax, s, r in zip(axes[i, 1:], sig[1:], rel):
            cd = ax.contourf(a, b, r, levels=lv, cmap="RdBu_r")
            ax.contour(a, b, r, levels=[0.0], colors="k", linewidths=0.6)
            _map_axes(ax, f"σ = {_pct(s)} vs 0")
        fig.colorbar(cd, ax=list(axes[i, 1:]), shrink=0.85).set_label("change [%]")
    fig.suptitle(title)
    fig.savefig(path)
    plt.close(fig)
    return path


def fig12(R, path):
    """Comfort (a_z_s_wrms) and road holding (f_tire_dyn_rms, per axle)."""
    def axle(corners):
        def fn(s):
            maps = [R.map(f"f_tire_dyn_rms_{c}", s) for c in corners]
            return maps[0][0], maps[0][1], np.mean([z for _, _, z in maps], axis=0)
        return fn
    tire = "tire leaves the road" if R.config.overrides.get("tire_contact", 0) else "linear tire"
    return _change_maps(R, [("a_z_s_wrms", "m/s²", 1.0, lambda s: R.map("a_z_s_wrms", s)),
                            ("front f_tire_dyn_rms", "kN", 1e-3, axle(("fl", "fr"))),
                            ("rear f_tire_dyn_rms", "kN", 1e-3, axle(("rl", "rr")))],
                        path, f"Fig. 12: comfort (W_k-weighted RMS of Z̈_s) and road holding (RMS "
                              f"of the dynamic tire force), {tire}; blue = lower = better")


def fig13(R, path):
    """With tire_contact = 1: the mean airborne share of the four wheels per
    sigma; x marks the cells where all four are never off the road at once,
    ? those the check could not tell."""
    plt = _plt()
    sig = [s for s in MAP_SIGMAS if R.has_map(s)]
    if not sig:
        return None
    t_on = R.config.overrides.get("stats_t_start", 10.0)
    span = R.config.stop_time - t_on
    maps = {s: [R.map(f"airborne_time_{c}", s) for c in CORNERS] for s in sig}
    mean = {s: 100 * np.mean([z for _, _, z in maps[s]], axis=0) / span for s in sig}
    levels = _levels(list(mean.values()))
    cols = 2 if len(sig) > 1 else 1
    rows = (len(sig) + 1) // 2
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols + 1.2, 4.0 * rows), squeeze=False,
                             constrained_layout=True)
    axes = axes.ravel()
    for ax in axes[len(sig):]:
        ax.remove()
    cs = None
    for ax, s in zip(axes, sig):
        a, b, _ = maps[s][0]
        cs = ax.contourf(a, b, mean[s], levels=levels, cmap="cividis")
        if "all_airborne" in R.stats:
            _, _, f = R.map("all_airborne", s)
            A, B = np.meshgrid(a, b)
            ax.plot(A[f == 0], B[f == 0], "x", color="w", ms=5, mew=1.2, ls="none",
                    label="all four never off at once")
            ax.plot(A[f == -1], B[f == -1], "+", color="r", ms=6, mew=1.2, ls="none",
                    label="undecided")
        _map_axes(ax, f"σ = {_pct(s)}")
    if cs is not None:
        fig.colorbar(cs, ax=list(axes[:len(sig)]), shrink=0.9).set_label(
            "airborne time, mean of the 4 wheels [% of the window]")
    axes[0].legend(loc="lower left", fontsize=7, framealpha=0.7)
    fig.suptitle("Fig. 13: tire leaves the road (tire_contact = 1): airborne time; x: the "
                 "four wheels are never off the road all at once")
    fig.savefig(path)
    plt.close(fig)
    return path


def make_all(folder):
    folder = Path(folder)
    R = Results(folder)
    if not len(R):
        raise SystemExit(f"error: no finished results in {folder / 'results.csv'}")
    out = []
    have = set(R.stats)
    if {"z_s_max", "phi_max"} <= have:
        out.append(fig2(R, folder / "fig02_zs_vs_sigma.png"))
    if "z_s_max" in have:
        out.append(_sigma_maps(R, "z_s_max", "Fig. 3: level curves of the maximum chassis "
                               "displacement", folder / "fig03_zs_max_maps.png"))
    if "phi_max" in have:
        out.append(_sigma_maps(R, "phi_max", "Fig. 4: level curves of the maximum roll",
                               folder / "fig04_phi_max_maps.png"))
    if {"z_s_max", "phi_max"} <= have:
        out.append(fig5(R, folder / "fig05_beta_alpha0.png"))
    if {f"z_u_max_{c}" for c in CORNERS} <= have:
        out.extend(wheel_figs(R, folder))
        out.append(fig10(R, folder / "fig10_wheels_vs_beta.png"))
    if "a_z_s_rms" in have:
        out.append(_sigma_maps(R, "a_z_s_rms", "Fig. 11: RMS chassis acceleration",
                               folder / "fig11_azs_rms_maps.png"))
    ride = {"a_z_s_wrms"} | {f"f_tire_dyn_rms_{c}" for c in CORNERS}
    if ride <= have and R.has_map(0.0) and np.nanmax(R.map("a_z_s_wrms", 0.0)[2]) > 0:
        out.append(fig12(R, folder / "fig12_comfort_road_holding.png"))
    air = {f"airborne_time_{c}" for c in CORNERS}
    if air <= have and R.config.overrides.get("tire_contact", 0) == 1:
        out.append(fig13(R, folder / "fig13_airborne.png"))
    return [p for p in out if p is not None]
