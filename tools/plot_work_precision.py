"""Draws out/work_precision.png from out/work_precision.csv
(written by `cargo bench --bench fullcar`): wall time of one 20 s run
against its max position error, per method, for one 20 s step and for
20 000 steps of 1 ms."""
import csv
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/work_precision.csv")
rows = list(csv.DictReader(src.open()))
methods = sorted({r["method"] for r in rows}, key=lambda m: [r["method"] for r in rows].index(m))
fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
for ax, col, title in [
    (axes[0], "ms_one_step", "one doStep of 20 s"),
    (axes[1], "ms_1ms_steps", "20 000 doSteps of 1 ms"),
]:
    for m in methods:
        pts = [(float(r["max_error"]), float(r[col]), r["tol_or_step"]) for r in rows if r["method"] == m]
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=m)
        for e, t, lab in pts:
            ax.annotate(lab, (e, t), fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("max error of z_s, phi, theta, z_u_* over 20 s [m, rad]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
axes[0].set_ylabel("wall time of one run [ms]")
axes[0].legend()
fig.suptitle("FullCar work-precision, default run (labels: tolerance or RK4 step)")
fig.tight_layout()
out = src.with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"wrote {out}")
