#!/usr/bin/env python3
"""Paper sweep tool for the FullCar FMU: FMPy + Dask sweeps, figures 2-11,
report.md, benchmark.  `sweep.py --help`; see examples/paper/README.md.

From the repo root (after `cargo xtask bundle`):
    .venv/bin/python examples/paper/sweep.py paper     # sweep + figures + report -> out/paper/
    .venv/bin/python examples/paper/sweep.py bench     # time the full 6845-run sweep
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from paper_sweep.cli import main  # noqa: E402

if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
