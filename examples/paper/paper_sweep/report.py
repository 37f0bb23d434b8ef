"""report.md: the paper's claims, one by one, checked against the sweep.

Every number in the report is computed here from the results folder (the
main sweep in results.csv, and when present the ground-contact check in
contact/ and the settling check in settle/); the only number typed in by
hand is the labelled reference check of the settling section.  Each claim
has its own function (CLAIMS, in the order of the report), which returns
None when the results cannot test it.
Maps are compared on the unique cells alpha, beta in 0..350 deg (360 deg is
the same road as 0 deg and would count twice).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .data import CORNERS, UNITS, Maps, Results
from .fmt import chg as _chg, deg as _deg, mm as _mm, pct as _pct, sig as _sig
from . import sections as S
from .modes import load as load_modes
from .store import load_runs

HOLDS, PARTLY, FAILS, NA = "holds", "partly", "does not hold", "not testable"
SIG = [1.0, 1.5, 2.0]


def _argmax_cell(M, stat, sigma):
    a, b, z = M(stat, sigma)
    i, j = np.unravel_index(int(np.argmax(z)), z.shape)
    return float(a[j]), float(b[i])


def _compare(M, stat, s, base=0.0):
    z0, z = M.z(stat, base), M.z(stat, s)
    m = z0 > 0
    ratio = z[m] / z0[m]
    return {"mean0": float(z0.mean()), "mean": float(z.mean()),
            "mean_change": float(z.mean() / z0.mean() - 1),
            "median_ratio": float(np.median(ratio)),
            "frac_lower": float(np.mean(z < z0 * (1 - 1e-9))),
            "frac_higher": float(np.mean(z > z0 * (1 + 1e-9))),
            "max0": float(z0.max()), "max": float(z.max())}


class Claim:
    def __init__(self, number, figure, text, verdict, evidence, detail=""):
        self.number, self.figure, self.text = number, figure, text
        self.verdict, self.evidence, self.detail = verdict, evidence, detail


class _Sweep:
    """What the claim functions read: the results folders (the sweep, its
    ground-contact and settling checks, and a sweep with tire_contact = 1
    and the all-airborne check) and the unique-cell maps of the sweep."""

    def __init__(self, R: Results, contact: Results | None, settle: Results | None,
                 flight: Results | None = None):
        self.R, self.contact, self.settle, self.flight = R, contact, settle, flight
        self.M = Maps(R)
        self.A, self.B = self.M.mesh()
        self.have_maps = all(R.has_map(s) for s in [0.0] + SIG)
        self.alpha0_sig = [s for s in R.sigmas() if len(R.values("beta", sigma=s, alpha=0.0)) >= 3]
        self.wheels = [f"z_u_max_{c}" for c in CORNERS]


def claim_01_fig2_sigma_at_alpha0(sw: _Sweep) -> Claim | None:
    """Fig. 2: at alpha = 0, beta = 180 deg a bar up to 100 % raises the heave,
    a stiffer one lowers it."""
    R = sw.R
    s_line, z_line = R.line("z_s_max", "sigma", alpha=0.0, beta=180.0)
    _, p_line = R.line("phi_max", "sigma", alpha=0.0, beta=180.0)
    if len(s_line) < 2:
        return None
    spread = float(np.nanmax(z_line) - np.nanmin(z_line))
    i100 = int(np.argmin(np.abs(s_line - 1.0)))
    rise = z_line[i100] > z_line[0] * (1 + 1e-6)
    fall = z_line[-1] < z_line[i100] * (1 - 1e-6)
    contrast, shapes = [], []
    for a, b in [(90.0, 180.0), (180.0, 180.0)]:
        ss, zz = R.line("z_s_max", "sigma", alpha=a, beta=b)
        if len(ss) >= 2:
            j = int(np.argmin(np.abs(ss - 1.0)))
            shapes.append(bool(zz[j] > zz[0] * (1 + 1e-6) and zz[-1] < zz[j] * (1 - 1e-6)))
            contrast.append(f"at α = {a:g}°, β = {b:g}° (where the bar can act) max Z_s goes "
                            f"from {_mm(zz[0])} at σ = 0 to {_mm(zz[-1])} at σ = "
                            f"{_sig(ss[-1])} ({_chg(zz[-1] / zz[0] - 1)}), "
                            f"{'monotonically' if np.all(np.diff(zz) <= 0) or np.all(np.diff(zz) >= 0) else 'not monotonically'}")
    verdict = HOLDS if rise and fall else FAILS
    ev = (f"At α = 0, β = 180° max |Z_s| is {_mm(z_line[0])} for every σ in "
          f"{_sig(s_line[0])}..{_sig(s_line[-1])} ({len(s_line)} values; spread "
          f"{spread:.1e} m) and max |φ| = {float(np.nanmax(p_line)):.1e} rad: no effect of σ.")
    detail = ("With α = 0 the road is the same left and right, so φ and Z_u,fl − Z_u,fr stay "
              "exactly 0 and the bar moment M = −σ K_f s² (φ − (Z_u,fl − Z_u,fr)/s) is 0 "
              "(SPEC 1.4): no left-right symmetric model can show the paper's effect. "
              + ("For contrast, " + "; ".join(contrast) + ". "
                 + ("Neither shows" if not any(shapes) else "Both show" if all(shapes)
                    else "One of them shows")
                 + " the paper's rise up to 100 % followed by a fall." if contrast else ""))
    return Claim(1, "2", "At α = 0, β = 180°, a bar with σ ≤ 100 % increases the vertical "
                 "chassis displacement; σ > 100 % reduces it.", verdict, ev, detail)


def claim_02_fig3_beta_at_alpha0(sw: _Sweep) -> Claim | None:
    """Fig. 3: at alpha = 0 the heave depends on beta."""
    R, alpha0_sig = sw.R, sw.alpha0_sig
    if 0.0 not in alpha0_sig:
        return None
    bb, zb = R.line("z_s_max", "beta", sigma=0.0, alpha=0.0)
    ok = zb.max() > 1.2 * zb.min()
    return Claim(2, "3", "At α = 0 the vertical chassis displacement depends on β.",
                 HOLDS if ok else FAILS,
                 f"At α = 0, max |Z_s| ranges from {_mm(zb.min())} (β = {bb[np.argmin(zb)]:g}°) "
                 f"to {_mm(zb.max())} (β = {bb[np.argmax(zb)]:g}°), the same for every σ.")


def claim_03_fig3_heave_reduced(sw: _Sweep) -> Claim | None:
    """Fig. 3: the bar reduces the heave."""
    M, have_maps = sw.M, sw.have_maps
    if not have_maps:
        return None
    cs = {s: _compare(M, "z_s_max", s) for s in SIG}
    ok = all(c["mean_change"] < 0 and c["frac_lower"] > 0.5 for c in cs.values())
    ev = "; ".join(f"σ = {_sig(s)}: mean {_chg(c['mean_change'])}, peak {_mm(c['max0'])} → "
                   f"{_mm(c['max'])}, lower at {_pct(c['frac_lower'])} of the (α, β) cells"
                   for s, c in cs.items())
    return Claim(3, "3", "With the stabilizer bar the chassis displacement is reduced.",
                 PARTLY if ok else FAILS,
                 f"Over the (α, β) plane, against σ = 0 (mean {_mm(cs[1.0]['mean0'])}): "
                 + ev + ". Not at α = 0, where the bar does nothing (claim 1).",
                 "The mean changes by {} to {}, the worst cell by {} to {}; without bar the "
                 "worst cell is at (α, β) = ({:g}°, {:g}°).".format(
                     _chg(min(c["mean_change"] for c in cs.values())),
                     _chg(max(c["mean_change"] for c in cs.values())),
                     _chg(min(c["max"] / c["max0"] - 1 for c in cs.values())),
                     _chg(max(c["max"] / c["max0"] - 1 for c in cs.values())),
                     *_argmax_cell(M, "z_s_max", 0.0)))


def _roll_regions(sw: _Sweep):
    """Per sigma: mean beta / alpha distance of the top-10 % roll cells from
    (180, 180) deg, the largest roll and where, the share below 1 deg."""
    M, A, B = sw.M, sw.A, sw.B
    rows = []
    for s in [0.0] + SIG:
        z = M.z("phi_max", s)
        top = z >= np.quantile(z, 0.9)
        rows.append((s, float(np.abs(B[top] - 180).mean()), float(np.abs(A[top] - 180).mean()),
                     float(A.ravel()[np.argmax(z)]), float(B.ravel()[np.argmax(z)]), float(z.max()),
                     float(np.mean(np.degrees(z) < 1.0))))
    return rows


def claim_04_fig4_roll_moves_out(sw: _Sweep) -> Claim | None:
    """Fig. 4: the bar moves the high-roll regions from the centre outwards."""
    if not sw.have_maps:
        return None
    rows = _roll_regions(sw)
    d_beta = rows[-1][1] - rows[0][1]
    d_alpha = rows[-1][2] - rows[0][2]
    verdict = HOLDS if d_beta > 10 and d_alpha > 10 else PARTLY if (d_beta > 10 or d_alpha > 10) else FAILS
    ev = ("Mean distance from the centre (180°, 180°) of the top-10 % roll cells, in β / α: "
          + ", ".join(f"σ = {_sig(s)}: {db:.0f}° / {da:.0f}°" for s, db, da, *_ in rows)
          + ". Largest roll: " + ", ".join(f"σ = {_sig(s)}: {_deg(zm)} at (α, β) = ({am:g}°, {bm:g}°)"
                                           for s, _, _, am, bm, zm, _ in rows) + ".")
    moves = {"β (towards β = 0°/360°, rear in phase with the front)": d_beta,
             "α (towards α = 0°/360°, left in phase with right)": d_alpha}
    out = [k for k, d in moves.items() if d > 10]
    level = rows[-1][5] / rows[0][5] - 1
    return Claim(4, "4", "The bar shifts the regions of higher roll from the centre to the "
                 "extremities.", verdict, ev,
                 ("The high-roll regions move out in " + " and in ".join(out) if out else
                  "The high-roll regions do not move out (by more than 10°)")
                 + f"; at σ = {_sig(rows[-1][0])} against σ = 0 their mean distance from the "
                 f"centre changes by {d_beta:+.0f}° in β and {d_alpha:+.0f}° in α, and the "
                 f"largest roll by {_chg(level)}.")


def claim_05_fig4_small_roll_grows(sw: _Sweep) -> Claim | None:
    """Fig. 4: the bar enlarges the regions of small roll."""
    if not sw.have_maps:
        return None
    rows = _roll_regions(sw)
    f0, fs = rows[0][6], rows[-1][6]
    return Claim(5, "4", "The bar increases the regions of small roll.",
                 HOLDS if all(r[6] > f0 + 0.05 for r in rows[1:]) else FAILS,
                 "Share of the (α, β) plane with max |φ| < 1°: "
                 + ", ".join(f"σ = {_sig(r[0])}: {_pct(r[6])}" for r in rows) + ".")


def claim_06_fig5_alpha0_reduced(sw: _Sweep) -> Claim | None:
    """Fig. 5: at alpha = 0 the bar reduces heave and roll for every beta."""
    R, alpha0_sig = sw.R, sw.alpha0_sig
    if len(alpha0_sig) < 2:
        return None
    lines = {s: R.line("z_s_max", "beta", sigma=s, alpha=0.0)[1] for s in alpha0_sig}
    rolls = {s: R.line("phi_max", "beta", sigma=s, alpha=0.0)[1] for s in alpha0_sig}
    diff = max(float(np.nanmax(np.abs(lines[s] - lines[alpha0_sig[0]]))) for s in alpha0_sig)
    roll = max(float(np.nanmax(v)) for v in rolls.values())
    red = any(np.all(lines[s] < lines[0.0] * (1 - 1e-6)) for s in alpha0_sig if s > 0) \
        if 0.0 in lines else False
    return Claim(6, "5", "At α = 0 the bar reduces the chassis displacement and the maximum "
                 "roll for every β; the best values are 150 %-200 %.",
                 HOLDS if red else FAILS,
                 f"At α = 0, over β = 0..360° and σ = {', '.join(_sig(s) for s in alpha0_sig)}: "
                 f"the largest difference of max |Z_s| between any σ and σ = "
                 f"{_sig(alpha0_sig[0])} is {diff:.1e} m, and max |φ| ≤ {roll:.1e} rad.",
                 "Same reason as claim 1: at α = 0 the bar is never twisted.")


def _wheels_at_sigma0(sw: _Sweep):
    """max |Z_u| maps of the four wheels without bar."""
    return {w: sw.M.z(w, 0.0) for w in sw.wheels}


def claim_07_fig6_wheels_alike(sw: _Sweep) -> Claim | None:
    """Fig. 6: without bar the four wheels behave alike."""
    R, wheels, have_maps = sw.R, sw.wheels, sw.have_maps
    if not have_maps:
        return None
    z0 = _wheels_at_sigma0(sw)
    # left-right mirror: fl(alpha, beta) = fr(-alpha, beta) up to the transient
    a_full, b_full, _ = R.map("z_u_max_fl", 0.0)
    mirror = [abs(R.get("z_u_max_fl", 0.0, a, b) / R.get("z_u_max_fr", 0.0, 360.0 - a, b) - 1)
              for a in a_full for b in b_full]
    mirror = float(np.nanmax(mirror)) if np.isfinite(mirror).any() else math.nan
    means = [float(z0[w].mean()) for w in wheels]
    alike = max(means) / min(means) - 1
    rng = ", ".join(f"{c}: {_mm(z0[w].min())}..{_mm(z0[w].max())} (mean {_mm(z0[w].mean())})"
                    for c, w in zip(CORNERS, wheels))
    why = ("the flying wheels are chaotic: README, tire contact" if S.tire_contact(R) == 1
           else "the run has not fully settled at 20 s; see the settling check")
    return Claim(7, "6", "Without bar (σ = 0) the four wheels behave similarly.",
                 HOLDS if alike < 0.1 else FAILS,
                 f"σ = 0, max |Z_u| per wheel: {rng}; the means differ by {_pct(alike)} at "
                 f"most. The right-wheel maps are the left-wheel maps mirrored in α (α → 360° "
                 f"− α), to within {_pct(mirror)} ({why}).",
                 "The mirror relation is the left-right symmetry of the car: swapping left "
                 "and right and shifting time by α maps the road (α, β) onto (−α, β).")


def claim_08_fig6_centre_large(sw: _Sweep) -> Claim | None:
    """Fig. 6: without bar the wheels move much near alpha = beta = 180 deg."""
    A, B, wheels, have_maps = sw.A, sw.B, sw.wheels, sw.have_maps
    if not have_maps:
        return None
    z0 = _wheels_at_sigma0(sw)
    near = (np.abs(A - 180) <= 30) & (np.abs(B - 180) <= 30)
    ranks = [float(np.mean(z0[w] < z0[w][near].mean())) for w in wheels]
    peaks = [f"{c} ({A.ravel()[np.argmax(z0[w])]:g}°, {B.ravel()[np.argmax(z0[w])]:g}°)"
             for c, w in zip(CORNERS, wheels)]
    return Claim(8, "6", "Without bar, the region near α = β = 180° has large wheel "
                 "displacements.", HOLDS if min(ranks) > 0.75 else FAILS,
                 "σ = 0: the mean of max |Z_u| over |α − 180°|, |β − 180°| ≤ 30° is larger "
                 "than this share of its map's cells: "
                 + ", ".join(f"{c} {_pct(r)}" for c, r in zip(CORNERS, ranks))
                 + (" (a middling level)" if max(ranks) < 0.75 else "")
                 + "; the largest wheel displacements are at (α, β) = "
                 + ", ".join(peaks) + ".")


def _wheels_reduced(sw: _Sweep, n, s, fig) -> Claim | None:
    """Figs. 7-8: claim n, the wheel displacements are lower at sigma = s."""
    M, wheels = sw.M, sw.wheels
    if not sw.have_maps:
        return None
    cf = [_compare(M, w, s) for w in wheels]
    front = (cf[0]["mean_change"] + cf[1]["mean_change"]) / 2
    rear = (cf[2]["mean_change"] + cf[3]["mean_change"]) / 2
    low = min(c["frac_lower"] for c in cf)
    ok = front < 0 and rear < 0 and low > 0.5
    extra = ""
    if s == 1.5:
        cf1 = [_compare(M, w, 1.5, base=1.0) for w in wheels]
        extra = (f" Against σ = 100 %: front {_chg((cf1[0]['mean_change'] + cf1[1]['mean_change']) / 2)}, "
                 f"rear {_chg((cf1[2]['mean_change'] + cf1[3]['mean_change']) / 2)}.")
    return Claim(n, fig, f"With σ = {_sig(s)} the wheel displacements are reduced "
                 f"({'front and rear' if s == 1.5 else 'more stability'}).",
                 HOLDS if ok else FAILS,
                 f"Against σ = 0, mean max |Z_u|: front {_chg(front)}, rear {_chg(rear)}; "
                 f"lower at ≥ {_pct(low)} of the cells for every wheel; peak "
                 + ", ".join(f"{c} {_mm(x['max0'])} → {_mm(x['max'])}" for c, x in zip(CORNERS, cf))
                 + "." + extra)


def claim_09_fig7_wheels_reduced_100(sw: _Sweep) -> Claim | None:
    """Fig. 7: with sigma = 100 % the wheels move less."""
    return _wheels_reduced(sw, 9, 1.0, "7")


def claim_10_fig8_wheels_reduced_150(sw: _Sweep) -> Claim | None:
    """Fig. 8: with sigma = 150 % the wheels move less, front and rear."""
    return _wheels_reduced(sw, 10, 1.5, "8")


def claim_11_fig9_low_regions_grow(sw: _Sweep) -> Claim | None:
    """Fig. 9: with sigma = 200 % the low wheel-displacement regions grow."""
    M, wheels, have_maps = sw.M, sw.wheels, sw.have_maps
    if not have_maps:
        return None
    z0 = _wheels_at_sigma0(sw)
    level = float(min(z0[w].min() for w in wheels))
    share = {s: float(np.mean(np.stack([M.z(w, s) for w in wheels]) < level)) for s in [0.0] + SIG}
    front = float(np.mean(np.stack([M.z(w, 2.0) for w in wheels[:2]]) < level))
    rear = float(np.mean(np.stack([M.z(w, 2.0) for w in wheels[2:]]) < level))
    ok = share[2.0] > max(share[0.0], share[1.0], share[1.5])
    return Claim(11, "9", "With σ = 200 % the low-displacement regions of the wheels grow "
                 "relative to figs. 6-8.", HOLDS if ok else FAILS,
                 f"Share of wheel-map cells (4 wheels) below {_mm(level)} (the smallest value "
                 "anywhere at σ = 0): " + ", ".join(f"σ = {_sig(s)}: {_pct(v)}" for s, v in share.items())
                 + f" (at σ = 200 %: {_pct(front)} of the front wheels' cells, {_pct(rear)} of "
                 "the rear's).")


def claim_12_fig9_antagonistic(sw: _Sweep) -> Claim | None:
    """Fig. 9: the bar makes left and right front wheels antagonistic."""
    M, have_maps = sw.M, sw.have_maps
    if not have_maps:
        return None
    corr, anti = {}, {}
    for s in [0.0] + SIG:
        l, r = M.z("z_u_max_fl", s), M.z("z_u_max_fr", s)
        corr[s] = float(np.corrcoef(l.ravel(), r.ravel())[0, 1])
        hi_l, lo_l = l >= np.quantile(l, 0.75), l <= np.quantile(l, 0.25)
        hi_r, lo_r = r >= np.quantile(r, 0.75), r <= np.quantile(r, 0.25)
        anti[s] = float(np.mean((hi_l & lo_r) | (hi_r & lo_l)))
    ok = anti[2.0] > anti[0.0] and corr[2.0] < corr[0.0]
    return Claim(12, "9", "The bar produces antagonistic regions: where the left wheel moves "
                 "much, the right wheel moves little.", HOLDS if ok else FAILS,
                 "Front wheels: correlation of the fl and fr maps "
                 + ", ".join(f"σ = {_sig(s)}: {v:+.2f}" for s, v in corr.items())
                 + "; share of cells where one front wheel is in its top quartile and the "
                 "other in its bottom quartile "
                 + ", ".join(f"σ = {_sig(s)}: {_pct(v)}" for s, v in anti.items()) + ".",
                 "The bar couples the two front wheels (its moment acts on Z_u,fl − Z_u,fr), "
                 "so it makes them move more alike, not less." if corr[2.0] > corr[0.0] else "")


def claim_13_fig10_symmetric(sw: _Sweep) -> Claim | None:
    """Fig. 10: at alpha = 0 left and right wheels move alike."""
    R, alpha0_sig = sw.R, sw.alpha0_sig
    if len(alpha0_sig) < 2:
        return None
    sym = max(float(np.nanmax(np.abs(R.line("z_u_max_fl", "beta", sigma=s, alpha=0.0)[1]
                                     - R.line("z_u_max_fr", "beta", sigma=s, alpha=0.0)[1])))
              for s in alpha0_sig)
    sym_r = max(float(np.nanmax(np.abs(R.line("z_u_max_rl", "beta", sigma=s, alpha=0.0)[1]
                                       - R.line("z_u_max_rr", "beta", sigma=s, alpha=0.0)[1])))
                for s in alpha0_sig)
    return Claim(13, "10", "At α = 0 the wheel displacements are symmetric (left = right).",
                 HOLDS if max(sym, sym_r) < 1e-9 else FAILS,
                 f"At α = 0: max |fl − fr| = {sym:.1e} m, max |rl − rr| = {sym_r:.1e} m over "
                 f"every β and σ.")


def claim_14_fig10_more_with_bar(sw: _Sweep) -> Claim | None:
    """Fig. 10: at alpha = 0 some beta make the wheels move more with the bar."""
    R, M, wheels, alpha0_sig, have_maps = sw.R, sw.M, sw.wheels, sw.alpha0_sig, sw.have_maps
    if len(alpha0_sig) < 2:
        return None
    base = alpha0_sig[0]
    d = max(float(np.nanmax(R.line(w, "beta", sigma=s, alpha=0.0)[1]
                            - R.line(w, "beta", sigma=base, alpha=0.0)[1]))
            for w in wheels for s in alpha0_sig)
    plane = ""
    if have_maps:
        hi = {s: max(_compare(M, w, s)["frac_higher"] for w in wheels[:2]) for s in SIG}
        plane = (" Elsewhere on the plane a bar does raise some wheel maxima: a front wheel is "
                 "higher than at σ = 0 at " + ", ".join(f"{_pct(v)} (σ = {_sig(s)})" for s, v in hi.items())
                 + " of the cells.")
    return Claim(14, "10", "At α = 0 there are β where the wheels move more with the bar "
                 "than without.", HOLDS if d > 1e-6 else FAILS,
                 f"At α = 0 the largest increase of any wheel's max |Z_u| over σ = "
                 f"{_sig(base)} is {d:.1e} m: the curves for all σ coincide." + plane)


def claim_15_fig11_comfort(sw: _Sweep) -> Claim | None:
    """Fig. 11: the bar lowers the RMS body acceleration."""
    R, M, have_maps = sw.R, sw.M, sw.have_maps
    if not have_maps or "a_z_s_rms" not in R.stats:
        return None
    cs = {s: _compare(M, "a_z_s_rms", s) for s in SIG}
    ok = all(c["mean_change"] < 0 and c["frac_lower"] > 0.5 for c in cs.values())
    return Claim(15, "11", "The bar reduces the chassis acceleration (RMS of Z̈_s): more "
                 "comfort.", PARTLY if ok else FAILS,
                 f"Against σ = 0 (mean {cs[1.0]['mean0']:.2f} m/s²): "
                 + "; ".join(f"σ = {_sig(s)}: mean {_chg(c['mean_change'])}, median cell "
                             f"{_chg(c['median_ratio'] - 1)}, lower at {_pct(c['frac_lower'])} of the cells"
                             for s, c in cs.items())
                 + ". " + _worst_cells(M, "a_z_s_rms", "m/s²"),
                 f"The mean changes by {_chg(min(c['mean_change'] for c in cs.values()))} to "
                 f"{_chg(max(c['mean_change'] for c in cs.values()))}, the worst cell by "
                 f"{_chg(min(c['max'] / c['max0'] - 1 for c in cs.values()))} to "
                 f"{_chg(max(c['max'] / c['max0'] - 1 for c in cs.values()))}.")


def _worst_cells(M, stat, unit) -> str:
    """Where the largest value of a map is, per sigma; one sentence."""
    cells = {}
    for s in [0.0] + SIG:
        a, b, z = M(stat, s)
        i, j = np.unravel_index(int(np.argmax(z)), z.shape)
        cells[s] = (float(z.max()), float(a[j]), float(b[i]))
    v0, a0, b0 = cells[0.0]
    if all(abs(v - v0) <= 1e-9 * v0 and (a, b) == (a0, b0) for v, a, b in cells.values()):
        return (f"The worst cell stays {v0:.2f} {unit} for every σ, at (α, β) = ({a0:g}°, {b0:g}°)"
                + (" (the same road left and right: the bar idle)" if a0 % 360 == 0 else "") + ".")
    return ("The worst cell: " + ", ".join(f"σ = {_sig(s)}: {v:.2f} {unit} at ({a:g}°, {b:g}°)"
                                           for s, (v, a, b) in cells.items()) + ".")


def claim_16_fig11_regions_agree(sw: _Sweep) -> Claim | None:
    """Fig. 11: low-displacement regions are low-acceleration regions."""
    R, M, have_maps = sw.R, sw.M, sw.have_maps
    if not have_maps or "a_z_s_rms" not in R.stats:
        return None
    from scipy.stats import spearmanr
    rho, jac = {}, {}
    for s in [0.0] + SIG:
        za, zz = M.z("a_z_s_rms", s), M.z("z_s_max", s)
        rho[s] = float(spearmanr(za.ravel(), zz.ravel()).statistic)
        la, lz = za <= np.quantile(za, 0.25), zz <= np.quantile(zz, 0.25)
        jac[s] = float((la & lz).sum() / (la | lz).sum())
    return Claim(16, "11", "The regions of smaller displacement are also the regions of less "
                 "acceleration.", HOLDS if min(rho.values()) > 0.5 else FAILS,
                 "Rank correlation of the max |Z_s| and RMS Z̈_s maps: "
                 + ", ".join(f"σ = {_sig(s)}: {v:.2f}" for s, v in rho.items())
                 + "; overlap (Jaccard) of their lowest quartiles: "
                 + ", ".join(f"{_sig(s)}: {v:.2f}" for s, v in jac.items()) + ".")


def claim_17_stability(sw: _Sweep) -> Claim | None:
    """Conclusion: the bar raises stability for alternate excitations."""
    R, M, have_maps = sw.R, sw.M, sw.have_maps
    if not have_maps:
        return None
    zs = {s: float(M.z("z_s_max", s).max()) for s in [0.0] + SIG}
    ph = {s: float(M.z("phi_max", s).max()) for s in [0.0] + SIG}
    med = {s: _compare(M, "phi_max", s)["median_ratio"] for s in SIG}
    th0 = float(M.z("theta_max", 0.0).mean()) if "theta_max" in R.stats else math.nan
    th_up = [s for s in R.sigmas() if s > 0 and R.has_map(s) and "theta_max" in R.stats
             and float(M.z("theta_max", s).mean()) > th0]
    zmean = {s: _compare(M, "z_s_max", s)["mean_change"] for s in SIG}
    ok = all(zs[s] < zs[0.0] and ph[s] < ph[0.0] for s in SIG)
    return Claim(17, "concl.", "The bar increases the vehicle's stability for alternate "
                 "excitations (α, β), seen in the vertical displacement and the roll.",
                 PARTLY if ok else FAILS,
                 "Worst cell of max |Z_s|: " + ", ".join(f"σ = {_sig(s)}: {_mm(v)}" for s, v in zs.items())
                 + "; worst max |φ|: " + ", ".join(f"{_sig(s)}: {_deg(v)}" for s, v in ph.items())
                 + "; median cell of max |φ| against σ = 0: "
                 + ", ".join(f"{_sig(s)}: {_chg(v - 1)}" for s, v in med.items())
                 + (". No run diverged" if not R.failed else
                    f". {len(R.failed)} run{'s' if len(R.failed) > 1 else ''} failed in the FMU "
                    "(listed above)") + ". Nothing changes at α = 0.",
                 f"Against σ = 0 the median roll changes by {_chg(min(med.values()) - 1)} to "
                 f"{_chg(max(med.values()) - 1)}, the worst heave by {_chg(zs[1.0] / zs[0.0] - 1)} "
                 f"(σ = 100 %) to {_chg(zs[2.0] / zs[0.0] - 1)} (σ = 200 %), the mean heave by "
                 f"{_chg(zmean[1.0])} to {_chg(zmean[2.0])}"
                 + (f"; the mean pitch is higher than without bar at σ = "
                    f"{', '.join(_sig(s) for s in th_up)}" if th_up else "")
                 + " (table of means below).")


def claim_18_energy_to_wheels(sw: _Sweep) -> Claim | None:
    """Conclusion: the bar transfers energy to the wheels."""
    M, wheels, have_maps = sw.M, sw.wheels, sw.have_maps
    if not have_maps:
        return None
    cf = [_compare(M, w, 1.0) for w in wheels]
    up = max(c["mean_change"] for c in cf)
    return Claim(18, "concl.", "The bar transfers energy to the wheels.",
                 HOLDS if up > 0 else FAILS,
                 "If it did, the wheels would move more; "
                 + ("instead " if up <= 0 else "")
                 + "at σ = 100 % the mean max |Z_u| changes by "
                 + ", ".join(f"{c} {_chg(x['mean_change'])}" for c, x in zip(CORNERS, cf))
                 + " against σ = 0.",
                 "The wheel displacement is the only wheel quantity in the statistics; "
                 "no energy flow was computed.")


def claim_19_ground_contact(sw: _Sweep) -> Claim:
    """Conclusion: with the bar a wheel always touches the ground. Judged with
    the tire that leaves the road (the flight sweep, tire_contact = 1), else
    with the linear tire's sampled check (contact/)."""
    if S.has_flight(sw.flight):
        return _flight_claim(sw.flight)
    if sw.contact is not None and len(sw.contact):
        return _contact_claim(sw.contact)
    return Claim(19, "concl.", "With the bar there is always a wheel in contact with the ground.",
                 NA, "Neither the sweep with tire_contact = 1 (contact1/) nor the ground-contact "
                 "check (contact/) was run.")


CLAIMS = [
    claim_01_fig2_sigma_at_alpha0,
    claim_02_fig3_beta_at_alpha0,
    claim_03_fig3_heave_reduced,
    claim_04_fig4_roll_moves_out,
    claim_05_fig4_small_roll_grows,
    claim_06_fig5_alpha0_reduced,
    claim_07_fig6_wheels_alike,
    claim_08_fig6_centre_large,
    claim_09_fig7_wheels_reduced_100,
    claim_10_fig8_wheels_reduced_150,
    claim_11_fig9_low_regions_grow,
    claim_12_fig9_antagonistic,
    claim_13_fig10_symmetric,
    claim_14_fig10_more_with_bar,
    claim_15_fig11_comfort,
    claim_16_fig11_regions_agree,
    claim_17_stability,
    claim_18_energy_to_wheels,
    claim_19_ground_contact,
]
"""One function per claim of the paper, in the order of the report."""


def claims(R: Results, contact: Results | None, settle: Results | None,
           flight: Results | None = None):
    """The claims that the results can test, in the order of CLAIMS."""
    sw = _Sweep(R, contact, settle, flight)
    return [c for c in (f(sw) for f in CLAIMS) if c is not None]


def _flight_claim(F: Results):
    """Claim 19 with the tire that leaves the road: the share of the plane
    where all four wheels are off the road at once (sections.flight_table)."""
    tab = S.flight_table(F)
    t_on, t_stop = S.window(F)
    bar = [s for s in tab if s > 0]
    text = "With the bar there is always a wheel in contact with the ground."
    if not bar:
        return Claim(19, "concl.", text, NA, f"`{F.folder.name}/` has no map with a bar (σ > 0).")
    verdict = (FAILS if any(tab[s]["yes"] > 0 for s in bar) else
               HOLDS if all(tab[s]["no"] == 1 for s in bar) else PARTLY)
    air = [t["air"][c] for t in tab.values() for c in CORNERS]
    ev = (f"With tires that can leave the road (`tire_contact = 1`, `{F.folder.name}/`), all "
          f"four wheels are off the road at the same instant at some time of [{t_on:g}, "
          f"{t_stop:g}] s in " + ", ".join(f"{_pct(t['yes'])} (σ = {_sig(s)})"
                                           for s, t in tab.items())
          + " of the (α, β) plane; they never are in "
          + ", ".join(f"{_pct(t['no'])}" for t in tab.values())
          + (", undecided " + ", ".join(f"{_pct(t['undecided'])}" for t in tab.values())
             if any(t["undecided"] for t in tab.values()) else "")
          + f". Over the plane a wheel is airborne {_pct(min(air))} to {_pct(max(air))} of the "
          "window on average (per wheel and σ).")
    return Claim(19, "concl.", text, verdict, ev,
                 "The paper's tire is linear and never leaves the road (it pulls the wheel "
                 "down instead), so the claim is judged with the unilateral tire of SPEC 1.7: "
                 "the tire carries at most the static wheel load, and the wheel flies when it "
                 "would pull. Whether all four fly at once is proved by a run-time check in the "
                 "worker (section 'Ground contact')."
                 + (f" All four fly together at some instant in {_pct(tab[0.0]['yes'])} of the "
                    f"plane without bar and in {_pct(min(tab[s]['yes'] for s in bar))} to "
                    f"{_pct(max(tab[s]['yes'] for s in bar))} with one." if 0.0 in tab else ""))


def _contact_claim(C: Results):
    sig = C.sigmas()
    lost, worst = {}, {}
    for s in sig:
        rows = [r for r in C.rows if abs(r["sigma"] - s) < 1e-9]
        lost[s] = (sum(1 for r in rows if r["min_contact"] < 0.5), len(rows))
        worst[s] = max(rows, key=lambda r: r["all_off"])
    off_mean = float(np.mean([np.mean([r[f"off_{c}"] for c in CORNERS]) for r in C.rows]))
    tmax = float(max(r["tension_max"] for r in C.rows))
    ok = all(n == 0 for n, _ in lost.values())
    a0 = [r for r in C.rows if abs(r["alpha"]) < 1e-9 and abs(r["beta"]) < 1e-9]
    ev = ("Ground-contact check (σ × α, β on a 45° grid, window "
          f"[{C.config.overrides.get('stats_t_start', 10.0):g}, {C.config.stop_time:g}] s, "
          f"sampled every {1e3 * C.config.sample:g} ms): points where at some instant "
          "no wheel is on the ground: "
          + ", ".join(f"σ = {_sig(s)}: {n}/{m}" for s, (n, m) in lost.items())
          + ". Longest time with all four wheels off: "
          + ", ".join(f"σ = {_sig(s)}: {_pct(r['all_off'])} at (α, β) = ({r['alpha']:g}°, {r['beta']:g}°)"
                      for s, r in worst.items())
          + f". On average a wheel is off the ground {_pct(off_mean)} of the time; the tire "
          f"tension reaches {tmax:.1f} × the static wheel load.")
    if a0:
        ev += (" At α = β = 0 all four wheels are off together "
               + ", ".join(f"{_pct(r['all_off'])}" for r in sorted(a0, key=lambda r: r["sigma"]))
               + " of the time for σ = " + ", ".join(_sig(r["sigma"]) for r in sorted(a0, key=lambda r: r["sigma"])) + ".")
    some = sum(1 for r in C.rows if max(r[f"off_{c}"] for c in CORNERS) > 0)
    return Claim(19, "concl.", "With the bar there is always a wheel in contact with the ground.",
                 HOLDS if ok else FAILS, ev,
                 "The model is written about static equilibrium and its linear tire can pull; "
                 "a wheel is counted off the ground when its total load tire_load = L0 − F_t "
                 "(SPEC 1.7: the static load L0 from the FMU's g and the axle shares, less the "
                 "dynamic tire force) is not positive. With the 8 cm "
                 "square wave at 9.67 Hz (the wheel-hop frequency is about 11.6 Hz) some wheel "
                 f"leaves the ground in {some} of the {len(C.rows)} checked runs.")


def _settle_section(R: Results, S: Results):
    lines = []
    t0 = S.config.overrides.get("stats_t_start", 40.0)
    rel = {st: [] for st in S.stats}
    for r in S.rows:
        base = R.by_key.get((round(r["sigma"], 9), round(r["alpha"], 9), round(r["beta"], 9)))
        if base is None:
            continue
        for st in S.stats:
            if abs(base[st]) > 1e-9:
                rel[st].append(r[st] / base[st] - 1)
    n = len(rel[S.stats[0]])
    if not n:
        return []
    al = S.values("alpha")
    step = f"{al[1] - al[0]:g}°" if len(al) > 1 else "one-point"
    lines.append(f"The same {n} points (σ ∈ {{{', '.join(_sig(s) for s in S.sigmas())}}}, α, β on a {step} "
                 f"grid) were rerun for {S.config.stop_time:g} s with the window [{t0:g}, "
                 f"{S.config.stop_time:g}] s. Change of each statistic against the [10, 20] s window:")
    lines.append("")
    lines.append("| statistic | median change | largest change | points changing by more than 5 % |")
    lines.append("| --- | --- | --- | --- |")
    for st, v in rel.items():
        v = np.array(v)
        if v.size == 0:
            continue
        k = int(np.argmax(np.abs(v)))
        lines.append(f"| `{st}` | {_chg(float(np.median(v)))} | {_chg(float(v[k]))} | "
                     f"{_pct(float(np.mean(np.abs(v) > 0.05)))} |")
    lines.append("")
    # do the main verdicts survive on the settled runs?
    lines.append("Mean over these points of each statistic for σ > 0 against σ = 0, for both windows:")
    lines.append("")
    lines.append("| statistic | σ | [10, 20] s | "
                 f"[{t0:g}, {S.config.stop_time:g}] s |")
    lines.append("| --- | --- | --- | --- |")
    pts = {(round(r["alpha"], 9), round(r["beta"], 9)) for r in S.rows}
    for st in ["z_s_max", "phi_max", "z_u_max_fl", "z_u_max_rl", "a_z_s_rms"]:
        if st not in S.stats:
            continue
        for s in [x for x in S.sigmas() if x > 0]:
            vals = []
            for src in (R, S):
                a = np.mean([src.get(st, s, al, be) for al, be in pts])
                b = np.mean([src.get(st, 0.0, al, be) for al, be in pts])
                vals.append(a / b - 1)
            lines.append(f"| `{st}` | {_sig(s)} | {_chg(vals[0])} | {_chg(vals[1])} |")
    lines.append("")
    return lines


def _drift_lines(R: Results, S: Results):
    ch = []
    for r in S.rows:
        base = R.by_key.get((round(r["sigma"], 9), round(r["alpha"], 9), round(r["beta"], 9)))
        if base is not None and base["z_s_max"] > 0:
            ch.append((r["z_s_max"] / base["z_s_max"] - 1, r, base))
    if not ch:
        return []
    ch.sort(key=lambda x: -abs(x[0]))
    big = ", ".join(f"σ = {_sig(r['sigma'])}, (α, β) = ({r['alpha']:g}°, {r['beta']:g}°): "
                    f"{_mm(b['z_s_max'])} → {_mm(r['z_s_max'])}" for _, r, b in ch[:4])
    return [f"Largest changes of max |Z_s|: {big}. These cells have not reached their permanent "
            "regime at 20 s; the paper's 20 s runs share this. It is the model's dynamics, not a "
            "solver artefact: checked by hand for σ = 0, (α, β) = (250°, 0°) against the "
            "independent scipy reference of tests/python/reference.py (rtol 1e-10), which gives "
            "max |Z_s| = 71.08 mm over [10, 20] s and 136.10 mm over [40, 60] s, as the FMU does. "
            "The verdicts above compare like with like (the same window for every σ); the table "
            "shows whether the σ trends survive in the later window."]


def _means_table(R: Results):
    M = Maps(R)
    sig = [s for s in R.sigmas() if R.has_map(s)]
    if not sig:
        return []
    out = ["| statistic (mean over the plane / worst cell: the largest value, the smallest "
           "for `tire_load_min_*`) | "
           + " | ".join(f"σ = {_sig(s)}" for s in sig) + " |",
           "| --- |" + " --- |" * len(sig)]
    for st in R.stats:
        k, u = UNITS.get(st, (1.0, ""))[:2]
        cells = []
        worst = np.min if st.startswith("tire_load_min") else np.max
        for s in sig:
            z = M.z(st, s)
            cells.append(f"{k * z.mean():.3g} / {k * worst(z):.3g}")
        out.append(f"| `{st}` [{u}] | " + " | ".join(cells) + " |")
    return out + [""]


def _summary(cl):
    by = {c.number: c for c in cl}
    groups = [(HOLDS, "hold"), (PARTLY, "hold in part"), (FAILS, "do not hold"), (NA, "not testable")]
    parts = []
    for v, word in groups:
        nums = [str(c.number) for c in cl if c.verdict == v]
        if nums:
            parts.append(f"{len(nums)} {word} ({', '.join(nums)})")
    text = f"Of {len(cl)} claims, " + "; ".join(parts) + "."
    alpha0 = [n for n in (1, 6, 14) if n in by]
    if alpha0 and all(by[n].verdict == FAILS for n in alpha0):
        text += (" Every effect the paper gives the bar at α = 0 (figs. 2, 5, 10) is absent: with "
                 "the same road left and right the bar is never twisted, in this or any left-right "
                 "symmetric model.")
    if 12 in by and by[12].verdict == FAILS:
        text += " The bar couples the front wheels instead of making them antagonistic."
    if 19 in by and by[19].verdict == FAILS:
        text += " Wheels leave the ground with and without bar."
    return text


CONTACT1 = "contact1"
"""The folder, next to a sweep's results, of the same sweep with tire_contact = 1."""


def _results(folder: Path) -> Results | None:
    return Results(folder) if (folder / "results.csv").exists() else None


def write(folder):
    folder = Path(folder)
    R = Results(folder)
    contact = _results(folder / "contact")
    settle = _results(folder / "settle")
    # the sweep with the tire that leaves the road: this one, or contact1/ next to it
    other = _results(folder / CONTACT1) if S.tire_contact(R) == 0 else None
    flight = R if S.has_flight(R) else other if S.has_flight(other) else None
    cl = claims(R, contact, settle, flight)
    cl1 = claims(other, None, None, flight) if other is not None and len(other) else None
    modes = load_modes(folder)
    cfg = R.config
    runs = load_runs(folder)
    bench = []
    if (folder / "bench.json").exists():
        try:
            bench = json.loads((folder / "bench.json").read_text())
        except ValueError:
            bench = []
    cost = None
    if (folder / "cost.json").exists():
        try:
            cost = json.loads((folder / "cost.json").read_text())
        except ValueError:
            cost = None

    L = []
    L.append("# Does the paper hold in the FullCar FMU? Figures 2-11, claim by claim")
    L.append("")
    L.append(f"Generated by `examples/paper/sweep.py report` on {time.strftime('%Y-%m-%d %H:%M')} "
             f"from `{folder.name}/results.csv` ({len(R)} finished runs). Regenerate everything "
             "with `examples/paper/run_paper.sh` (see examples/paper/README.md).")
    L.append("")
    t_on = cfg.overrides.get("stats_t_start", 10.0)
    L.append(f"**Set-up.** FullCar.fmu (SHA-256 `{cfg.fmu_sha256[:16]}…`), driven by FMPy "
             f"(`FMU2Slave`, one `fmi2DoStep` of {cfg.stop_time:g} s per point, `fmi2Reset` between "
             f"points) on Dask. Solver tolerance {cfg.tolerance:g}. Paper Table 1 parameters"
             + (f", overrides {cfg.overrides}" if cfg.overrides else "")
             + f". Statistics over the permanent-regime window [{t_on:g}, {cfg.stop_time:g}] s, "
             "computed by the FMU itself (exact maxima and RMS, not sampled). Grid: σ ∈ {"
             + ", ".join(_sig(s) for s in R.sigmas() if R.has_map(s)) + "} × α, β ∈ {0°, 10°, …, 360°}, "
             "plus σ = 0..200 % in 5 % steps at (α, β) = (0°, 180°), (90°, 180°), (180°, 180°) for fig. 2.")
    L.append("")
    changed = []
    if cl1 is not None:
        comparison, changed = S.comparison_section(cl, cl1, CONTACT1, R, other)
    for name, X in (("", R), (f"{CONTACT1}/", other)):
        if X is not None and X.failed:
            L.append(f"**Failed points{' of ' + name if name else ''}.** {len(X.failed)} "
                     f"point{'s' if len(X.failed) > 1 else ''} failed in the FMU and "
                     f"{'are' if len(X.failed) > 1 else 'is'} left out; the maps leave out "
                     "the α column of each for every σ, so that they still compare cell by "
                     "cell: " + "; ".join(
                         f"σ = {_sig(r['sigma'])}, (α, β) = ({r['alpha']:g}°, {r['beta']:g}°): "
                         + r["message"].split("FMU log: ")[-1][:240] for r in X.failed[:5])
                     + ("; …" if len(X.failed) > 5 else "") + ".")
            L.append("")
    L.append("**Summary.** " + _summary(cl) + (
        f" With tires that can leave the road (`{CONTACT1}/`) {len(changed)} claims change "
        f"verdict ({', '.join(str(a.number) for a, _ in changed)})." if changed else
        f" With tires that can leave the road (`{CONTACT1}/`) no claim changes verdict."
        if cl1 is not None else ""))
    L.append("")
    L.append("| # | fig. | paper's claim | verdict | numbers |")
    L.append("| --- | --- | --- | --- | --- |")
    for c in cl:
        L.append(f"| {c.number} | {c.figure} | {c.text} | **{c.verdict}** | {c.evidence} |")
    L.append("")
    L.append("## Notes on the claims")
    L.append("")
    for c in cl:
        if c.detail:
            L.append(f"- **{c.number}.** {c.detail}")
    L.append("")
    L.append("## Ground contact (claim 19)")
    L.append("")
    L.extend(S.ground_contact_section(R, flight, contact, CONTACT1))
    if S.has_ride(R) or S.has_ride(other):
        L.append("## Comfort and road holding")
        L.append("")
        label = {0: "Linear tire (the paper's)", 1: "Tire that leaves the road"}
        L.extend(S.ride_section([(label[S.tire_contact(x)], x) for x in (R, other)
                                 if S.has_ride(x)]))
    if modes is not None:
        L.append("## Linear modes: what the bar does to the roll frequency")
        L.append("")
        L.extend(S.modes_section(modes, cfg.fmu_sha256))
    if cl1 is not None:
        L.append("## When the tires can leave the road: which verdicts change")
        L.append("")
        L.extend(comparison)
    L.append("## Means and worst cells of the maps")
    L.append("")
    L.append("Over the unique cells α, β ∈ {0°, …, 350°} (360° is the same road as 0°).")
    L.append("")
    L.extend(_means_table(R))
    L.append("## Is 20 s a permanent regime?")
    L.append("")
    if settle is not None and len(settle):
        L.extend(_settle_section(R, settle))
        L.extend(_drift_lines(R, settle))
    else:
        L.append("The settling check (settle/) was not run.")
    L.append("")
    L.append("## Figures")
    L.append("")
    figs = sorted(p.name for p in folder.glob("fig*.png"))
    for name in figs:
        L.append(f"- [{name}]({name})")
    if other is not None:
        for name in sorted(p.name for p in (folder / CONTACT1).glob("fig*.png")):
            L.append(f"- [{CONTACT1}/{name}]({CONTACT1}/{name}) (tire that leaves the road)")
    L.append("")
    L.append("## Cost")
    L.append("")
    for r in runs[-3:]:
        if r.get("run"):
            L.append(f"- `{r['label']}`: {r['run']} runs in {r['sweep_s']:.1f} s on {r.get('workers')} "
                     f"workers ({r['rate']:.1f} runs/s; FMU {r['fmu_ms_mean']:.1f} ms/run wall, "
                     f"{r.get('fmu_cpu_ms_mean') or math.nan:.1f} ms/run CPU inside the workers; "
                     f"cluster start {r['setup_s']:.1f} s).")
    if bench:
        b = bench[-1]
        L.append(f"- Benchmark (`{b.get('command', 'sweep.py bench')}`, {b.get('when', '')}): {b['run']} runs, "
                 f"total wall time {b['total_wall_s']:.1f} s ({b['overall_rate']:.1f} runs/s; sweep "
                 f"{b['sweep_s']:.1f} s at {b['rate']:.1f} runs/s after a {b['setup_s']:.1f} s cluster "
                 f"start); FMU {b['fmu_ms_mean']:.2f} ms/run wall, {b.get('fmu_cpu_ms_mean', math.nan):.2f} "
                 f"ms/run CPU, i.e. {b['fmu_bound_s']:.1f} s of FMU CPU work per worker "
                 f"({b['workers']} workers); load average before the run "
                 f"{b.get('loadavg_1min_before', math.nan):.2f}. Target < 60 s: "
                 f"{'met' if b['met'] else 'missed'}."
                 + ("" if b.get("fmu_sha256") == cfg.fmu_sha256 else
                    f" (Measured on another FMU build, `{str(b.get('fmu_sha256'))[:16]}…`.)"))
    if cost:
        for r in cost["runs"]:
            line = (f"- FMU alone (`sweep.py cost`, one FMU2Slave, no Dask, {cost['points']} grid "
                    f"points): tolerance {r['tolerance']:g}: {r['ms_per_run']:.2f} ms/run "
                    f"({r.get('cpu_ms_per_run', math.nan):.2f} ms CPU), "
                    f"{r['nfev_per_run']:.0f} RHS evaluations/run")
            if "rel_error_vs_reference" in r:
                e = r["rel_error_vs_reference"]
                worst = max(e, key=lambda n: e[n]["max"])
                med = float(np.median([e[n]["median"] for n in e]))
                line += (f"; statistics against tolerance {r['reference_tolerance']:g}: worst "
                         f"relative error {e[worst]['max']:.1e} (`{worst}`, absolute "
                         f"{e[worst].get('max_abs', math.nan):.1e}), median {med:.1e}")
            if cost.get("fmu_sha256") != cfg.fmu_sha256:
                line += f" (another FMU build, `{str(cost.get('fmu_sha256'))[:16]}…`)"
            L.append(line + ".")
    L.append("")
    path = folder / "report.md"
    path.write_text("\n".join(L) + "\n", encoding="utf-8")
    return path
