"""Largest difference between two dumps of tests/bit_identity.rs
(FULLCAR_DUMP=DIR), scenario by scenario: absolute, and relative to the
largest |value| of the same output in the scenario.

    python3 tools/compare_dumps.py OLD_DIR NEW_DIR
"""
import sys
from array import array
from pathlib import Path

# the outputs per sample, as tests/bit_identity.rs reads them (OUTPUTS,
# then OUTPUTS_13 in the scenarios of issue 13, named ride_* and
# contact_*), followed by the three solver counters
OUTPUTS = (
    "z_s phi theta z_u_fl z_u_fr z_u_rl z_u_rr dz_s dphi dtheta dz_u_fl dz_u_fr"
    " dz_u_rl dz_u_rr a_z_s a_phi a_theta road_fl road_fr road_rl road_rr defl_fl"
    " defl_fr defl_rl defl_rr f_tire_fl f_tire_fr f_tire_rl f_tire_rr m_bar z_s_max"
    " phi_max theta_max z_u_max_fl z_u_max_fr z_u_max_rl z_u_max_rr a_z_s_rms"
).split()
OUTPUTS_13 = (
    "tire_load_fl tire_load_rl tire_load_min_fl tire_load_min_fr tire_load_min_rl"
    " tire_load_min_rr airborne_time_fl airborne_time_fr airborne_time_rl"
    " airborne_time_rr a_z_s_wrms f_tire_dyn_rms_fl f_tire_dyn_rms_rr defl_max_fl"
    " defl_max_rr"
).split()
COUNTERS = ["solver_steps", "solver_rejected", "solver_nfev"]


def names(stem):
    since_13 = stem.startswith(("ride_", "contact_"))
    return OUTPUTS + (OUTPUTS_13 if since_13 else []) + COUNTERS


def load(path):
    a = array("d")
    a.frombytes(path.read_bytes())
    if sys.byteorder != "little":
        a.byteswap()
    return a


def main(old_dir, new_dir):
    worst = 0.0
    for old in sorted(Path(old_dir).glob("*.f64")):
        new = Path(new_dir) / old.name
        a, b = load(old), load(new)
        n = len(names(old.stem))
        if len(a) != len(b):
            print(f"{old.stem}: {len(a) // n} vs {len(b) // n} samples")
            worst = float("inf")
            continue
        cols = names(old.stem)
        n = len(cols)
        n_out = n - len(COUNTERS)
        scale = [0.0] * n
        for i, x in enumerate(a):
            scale[i % n] = max(scale[i % n], abs(x))
        d_abs, d_rel, at = 0.0, 0.0, 0
        for i, (x, y) in enumerate(zip(a, b)):
            if i % n >= n_out:
                continue  # the counters: reported below, not a result
            d = abs(x - y)
            r = d / scale[i % n] if scale[i % n] > 0 else d
            if r > d_rel:
                d_abs, d_rel, at = d, r, i
        worst = max(worst, d_rel)
        steps = f"steps {int(a[-n + n_out])} -> {int(b[-n + n_out])}" if a else ""
        print(
            f"{old.stem:32s} max abs {d_abs:.3e}  max rel {d_rel:.3e}"
            f"  ({cols[at % n]}, sample {at // n})  {steps}"
        )
    print(f"largest relative difference: {worst:.3e}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
