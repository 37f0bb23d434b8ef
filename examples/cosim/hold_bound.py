#!/usr/bin/env python3
"""What a zero-order hold of step h can cost on the square-wave road: a bound from FullCar itself.

Why: coupled through a master, Road's square wave reaches FullCar as samples
z_j(t_k) held over [t_k, t_k + h]. That is the exact road with every edge
t_n moved to the next communication point: delayed by d_n = ceil(t_n/h) h - t_n,
0 <= d_n < h. Nothing else differs (between edges the road is constant).
So the coupled run differs from FullCar's own square-wave run (road_mode = 1)
only by the effect of these edge delays.

How: in the permanent regime the response is periodic, so delaying edge n
by h changes the positions by D_p(t - t_n), the same function for every
rising (p = 0) or falling (p = 1) edge. D_p is measured here with FullCar:
an exact square wave fed through road_in_* (communication points on the
edges), the FMU state saved at one steady-state edge (t near 10 s), and the
run repeated with that edge held back by h. For delays 0 <= d_n <= h the
linear superposition of these responses bounds the coupling error by

    B = max over t of  sum_n |D_p(n)(t - t_n)|        (every edge delayed by
                                                        the full step, worst signs)

and predicts it: e(t) ~ sum_n (d_n / h) D_p(n)(t - t_n). B is proportional
to h: the hold is a first-order coupling error.

  .venv/bin/python examples/cosim/hold_bound.py [--step H]
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import common as C  # noqa: E402
from fmpy_loop import Slave  # noqa: E402

POSITIONS = C.CAR_POSITIONS
T_EDGE = 10.0     # the measured edges: the first ones after T_EDGE (permanent regime)
WINDOW = 10.0     # length of the measured responses [s]
DTAU = 2.5e-4     # their sampling [s]


class SquareWave:
    """z_j(t) = H sq(2 pi f t + psi_j), right continuous (as Road and FullCar)."""

    def __init__(self, h=0.08, f=9.67, alpha=0.0, beta=180.0):
        a, b = math.radians(alpha), math.radians(beta)
        self.h, self.f = h, f
        self.psi = np.array([0.0, a, b, a + b])

    def index(self, t):
        """Half-period index of each corner at t (even: +H)."""
        return np.floor(2 * self.f * t + self.psi / math.pi + 1e-12).astype(int)

    def at(self, t):
        return np.where(self.index(t) % 2 == 0, self.h, -self.h)

    def edges(self, t0, t1):
        """Sorted distinct edge times of any corner in (t0, t1]."""
        out = set()
        for p in self.psi:
            n0 = math.floor(2 * self.f * t0 + p / math.pi) + 1
            n1 = math.floor(2 * self.f * t1 + p / math.pi)
            out.update((n - p / math.pi) / (2 * self.f) for n in range(n0, n1 + 1))
        return sorted(out)


def grid_with_edges(wave, t0, t1, dt, extra=()):
    """Communication points: t0 + k dt, the edges and `extra` in [t0, t1];
    regular points closer than 1 us to an edge or extra point are dropped."""
    special = np.array(sorted(set(wave.edges(t0, t1)) | {t for t in extra if t0 <= t <= t1}))
    regular = t0 + dt * np.arange(math.floor((t1 - t0) / dt + 1e-9) + 1)
    regular = regular[regular <= t1]
    if len(special):
        near = np.min(np.abs(regular[:, None] - special[None, :]), axis=1) < 1e-6
        regular = regular[~near | (regular == t0)]
    return np.unique(np.concatenate([regular, special, [t1]]))


def _drive(car, in_vr, out_vr, wave, grid, hold_until=None, held=None, record=False):
    """Step over grid (communication points) with the exact square wave;
    before hold_until the road values `held` are kept instead."""
    rows = []
    for k, t in enumerate(grid[:-1]):
        z = held if hold_until is not None and t < hold_until - 1e-12 else wave.at(t)
        car.slave.setReal(in_vr, list(z))
        if record:
            rows.append(car.slave.getReal(out_vr))
        car.slave.doStep(currentCommunicationPoint=t, communicationStepSize=grid[k + 1] - t)
    if record:
        rows.append(car.slave.getReal(out_vr))
        return np.array(rows)
    return None


def edge_responses(h: float, params: dict | None = None):
    """{parity: (tau, D)}: the position change D[tau, name] caused by holding
    back one steady-state rising (0) / falling (1) fl edge by h."""
    params = dict(params or {})
    wave = SquareWave(**{k: params.get(f"road_{k}", d) for k, d in
                         (("h", 0.08), ("f", 9.67), ("alpha", 0.0), ("beta", 180.0))})
    exp = C.Experiment(stop=T_EDGE + 2 * WINDOW)
    work = tempfile.mkdtemp(prefix="cosim_hold_")
    try:
        car = Slave(C.FULLCAR_FMU, C.CAR, work)
        car.initialize(exp, {"road_mode": 0})
        in_vr, out_vr = car.vrs(C.CAR_INPUTS), car.vrs(POSITIONS)
        edges = wave.edges(T_EDGE, T_EDGE + 1.0)
        out = {}
        t_prev = 0.0
        for t_n in edges[:2]:
            _drive(car, in_vr, out_vr, wave, grid_with_edges(wave, t_prev, t_n, 1e-3))
            t_prev = t_n
            parity = int(wave.index(t_n)[0] % 2)      # fl after the edge: 0 = +H (rising)
            state = car.slave.getFMUstate()
            grid = grid_with_edges(wave, t_n, t_n + WINDOW, DTAU, extra=[t_n + h])
            base = _drive(car, in_vr, out_vr, wave, grid, record=True)
            car.slave.setFMUstate(state)
            before = wave.at(t_n - 1e-9)
            late = _drive(car, in_vr, out_vr, wave, grid, hold_until=t_n + h, held=before,
                          record=True)
            car.slave.setFMUstate(state)
            car.slave.freeFMUstate(state)
            tau = grid - t_n
            keep = np.isclose(tau / DTAU, np.round(tau / DTAU), rtol=0, atol=1e-3)
            out[parity] = (np.round(tau[keep], 9), (late - base)[keep])
        car.close()
        return out, wave
    finally:
        shutil.rmtree(work, ignore_errors=True)


def bound(responses, wave) -> dict:
    """{name: B} = max over t of sum over the edges before t of |D_p(t - t_n)|,
    the edges alternating rising / falling every half period."""
    half = 1.0 / (2 * wave.f)
    tau = responses[0][0]
    k = np.arange(int(WINDOW / half))                 # edges back from the latest
    since = np.arange(0.0, half, DTAU)[:, None] + k[None, :] * half
    out = {}
    for i, name in enumerate(POSITIONS):
        d = [np.abs(np.interp(since, tau, responses[p][1][:, i])) for p in (0, 1)]
        best = 0.0
        for first in (0, 1):              # parity of the latest edge before t
            total = np.where((first + k) % 2 == 0, d[0], d[1]).sum(axis=1)
            best = max(best, float(total.max()))
        out[name] = best
    return out


def predicted_error(responses, wave, times, h) -> np.ndarray:
    """e(t) ~ sum_n (d_n / h) D_p(n)(t - t_n) at the given times (rows) for
    every position (columns), d_n the delay of edge n on the grid of step h."""
    tau = responses[0][0]
    edges = np.array(wave.edges(times[0] - WINDOW, times[-1]))
    delays = np.ceil(edges / h - 1e-9) * h - edges
    parity = np.array([int(wave.index(t)[0] % 2) for t in edges])
    e = np.zeros((len(times), len(POSITIONS)))
    for t_n, d, p in zip(edges, delays, parity):
        s = (times >= t_n) & (times < t_n + tau[-1])
        for i in range(len(POSITIONS)):
            e[s, i] += (d / h) * np.interp(times[s] - t_n, tau, responses[p][1][:, i])
    return e


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--step", type=float, default=C.STEP)
    args = ap.parse_args(argv)
    C.require_fmus(C.FULLCAR_FMU)
    resp, wave = edge_responses(args.step)
    b = bound(resp, wave)
    print(f"hold bound for h = {args.step:g} s: "
          + ", ".join(f"{n} {v:.2e}" for n, v in b.items()))
    for p, (tau, d) in resp.items():
        tail = np.max(np.abs(d[tau > WINDOW - 1.0]), axis=0) / np.max(np.abs(d), axis=0).clip(1e-300)
        print(f"  {'rising' if p == 0 else 'falling'} edge: max |D| "
              + ", ".join(f"{n} {v:.2e}" for n, v in zip(POSITIONS, np.max(np.abs(d), axis=0)))
              + f"; last second / max <= {np.nanmax(tail[np.isfinite(tail)]):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
