"""Results as arrays: maps over (alpha, beta), lines over beta or sigma."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .store import key, load_config, read_rows

CORNERS = ["fl", "fr", "rl", "rr"]
CORNER_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}

# statistic -> (scale to the plotted unit, unit, label)
UNITS = {
    "z_s_max": (1e3, "mm", "max |Z_s|"),
    "phi_max": (180 / math.pi, "deg", "max |φ|"),
    "theta_max": (180 / math.pi, "deg", "max |θ|"),
    "a_z_s_rms": (1.0, "m/s²", "RMS of Z̈_s"),
    **{f"z_u_max_{c}": (1e3, "mm", "max |Z_u|") for c in CORNERS},
    **{f"tire_load_min_{c}": (1e-3, "kN", "min tire load") for c in CORNERS},
    **{f"airborne_time_{c}": (1.0, "s", "airborne time") for c in CORNERS},
    "a_z_s_wrms": (1.0, "m/s²", "W_k-weighted RMS of Z̈_s"),
    **{f"f_tire_dyn_rms_{c}": (1e-3, "kN", "RMS dynamic tire force") for c in CORNERS},
    **{f"defl_max_{c}": (1e3, "mm", "max |suspension deflection|") for c in CORNERS},
}


class Results:
    def __init__(self, folder):
        folder = Path(folder)
        self.folder = folder
        self.config = load_config(folder)
        self.rows = read_rows(folder / "results.csv", self.config.stats)
        self.by_key = {key(r["sigma"], r["alpha"], r["beta"]): r for r in self.rows}
        self.stats = self.config.stats
        self._cols = {c: np.array([r[c] for r in self.rows]) for c in ("sigma", "alpha", "beta")}
        self._map_cache = {}
        self._common = None
        every = read_rows(folder / "results.csv", self.config.stats, only_ok=False)
        self.failed = [r for r in every if r.get("status") != "ok"
                       and key(r["sigma"], r["alpha"], r["beta"]) not in self.by_key]
        """The points whose last run failed (status error), with their message."""

    def __len__(self):
        return len(self.rows)

    def get(self, stat, sigma, alpha, beta):
        r = self.by_key.get(key(sigma, alpha, beta))
        return math.nan if r is None else r.get(stat, math.nan)

    def values(self, axis, **fixed):
        """Sorted distinct values of axis (sigma/alpha/beta) among rows matching fixed."""
        if not self.rows:
            return []
        m = np.ones(len(self.rows), dtype=bool)
        for k, v in fixed.items():
            m &= np.abs(self._cols[k] - v) < 1e-9
        return sorted(set(self._cols[axis][m].tolist()))

    def map(self, stat, sigma):
        """(alphas, betas, Z) with Z[i_beta, i_alpha]; the grid is the densest
        full rectangle present for this sigma, cut to the one that every
        sigma with a map shares: a failed point drops its alpha column from
        the maps of every sigma, so that they compare cell by cell."""
        grid = self._map_cache.get(sigma)
        if grid is None:
            grid = self._map_cache[sigma] = self._shared_grid(sigma)
        alphas, betas = grid
        z = np.array([[self.get(stat, sigma, a, b) for a in alphas] for b in betas])
        return np.array(alphas), np.array(betas), z

    def _shared_grid(self, sigma):
        if self._common is None:
            own = {s: self._grid(s) for s in self.values("sigma")}
            mapped = [g for g in own.values() if len(g[0]) >= 3 and len(g[1]) >= 3]
            shared = ((sorted(set.intersection(*(set(a) for a, _ in mapped))),
                       sorted(set.intersection(*(set(b) for _, b in mapped)))) if mapped else None)
            self._common = (own, shared)
        own, shared = self._common
        a, b = own.get(round(sigma, 9), None) or self._grid(sigma)
        if shared is not None and len(a) >= 3 and len(b) >= 3:
            return shared
        return a, b

    def _grid(self, sigma):
        alphas = self.values("alpha", sigma=sigma)
        betas = self.values("beta", sigma=sigma)
        # keep the alpha/beta values that form a full grid (drop the figure-2 lines)
        counts_a = {a: len(self.values("beta", sigma=sigma, alpha=a)) for a in alphas}
        full = max(counts_a.values()) if counts_a else 0
        alphas = [a for a in alphas if counts_a[a] == full]
        counts_b = {b: sum(1 for a in alphas if key(sigma, a, b) in self.by_key) for b in betas}
        betas = [b for b in betas if counts_b[b] == len(alphas)]
        return alphas, betas

    def has_map(self, sigma, min_side=3):
        a, b, z = self.map(self.stats[0], sigma)
        return len(a) >= min_side and len(b) >= min_side

    def line(self, stat, axis, **fixed):
        xs = self.values(axis, **fixed)
        ys = []
        for x in xs:
            p = dict(fixed, **{axis: x})
            ys.append(self.get(stat, p["sigma"], p["alpha"], p["beta"]))
        return np.array(xs), np.array(ys)

    def sigmas(self):
        return self.values("sigma")


class Maps:
    """Unique-cell maps (beta x alpha, 0..350 deg) of a sweep: 360 deg is the
    same road as 0 deg and would count twice."""

    def __init__(self, R: Results):
        self.R = R
        self.cache = {}

    def __call__(self, stat, sigma):
        k = (stat, sigma)
        if k not in self.cache:
            a, b, z = self.R.map(stat, sigma)
            keep_a = a < 360 - 1e-9
            keep_b = b < 360 - 1e-9
            self.cache[k] = (a[keep_a], b[keep_b], z[np.ix_(keep_b, keep_a)])
        return self.cache[k]

    def z(self, stat, sigma):
        return self(stat, sigma)[2]

    def mesh(self, sigma=0.0):
        a, b, _ = self(self.R.stats[0], sigma)
        return np.meshgrid(a, b)
