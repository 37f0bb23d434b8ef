"""Largest difference between two dumps of tests/bit_identity.rs
(FULLCAR_DUMP=DIR), scenario by scenario: absolute, and relative to the
largest |value| of the same output in the scenario.

    python3 tools/compare_dumps.py OLD_DIR NEW_DIR
"""
import sys
from array import array
from pathlib import Path

N_VALUES = 41  # outputs and counters per sample, as tests/bit_identity.rs reads them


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
        if len(a) != len(b):
            print(f"{old.stem}: {len(a) // N_VALUES} vs {len(b) // N_VALUES} samples")
            worst = float("inf")
            continue
        scale = [0.0] * N_VALUES
        for i, x in enumerate(a):
            scale[i % N_VALUES] = max(scale[i % N_VALUES], abs(x))
        d_abs, d_rel, at = 0.0, 0.0, 0
        for i, (x, y) in enumerate(zip(a, b)):
            d = abs(x - y)
            r = d / scale[i % N_VALUES] if scale[i % N_VALUES] > 0 else d
            if r > d_rel:
                d_abs, d_rel, at = d, r, i
        worst = max(worst, d_rel)
        print(f"{old.stem:32s} max abs {d_abs:.3e}  max rel {d_rel:.3e}  (value {at % N_VALUES}, sample {at // N_VALUES})")
    print(f"largest relative difference: {worst:.3e}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
