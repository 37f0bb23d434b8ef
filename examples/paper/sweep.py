#!/usr/bin/env python3
"""Paper sweep tool for the FullCar FMU: FMPy + Dask sweeps, figures 2-11,
report.md, benchmark.  `sweep.py --help`; see examples/paper/README.md.

From the repo root (after `tools/setup_venv.sh`, which installs the
package `paper_sweep`, and `cargo xtask bundle`):
    .venv/bin/python examples/paper/sweep.py paper     # sweep + figures + report -> out/paper/
    .venv/bin/python examples/paper/sweep.py bench     # time the full 6845-run sweep
"""

import sys

from paper_sweep.cli import main

if __name__ == "__main__":
    sys.exit(main())
