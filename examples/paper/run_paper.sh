#!/usr/bin/env bash
# Reproduce the paper: venv, FMU, the sweeps (resumable: the paper's, its
# checks, the same with tires that leave the road in contact1/), the modes,
# figures 2-13 and report.md in out/paper/. Extra arguments go to
# `sweep.py paper` (e.g. --fresh, --scheduler tcp://HOST:PORT, --tolerance 1e-7).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
tools/setup_venv.sh
cargo xtask bundle
exec .venv/bin/python examples/paper/sweep.py paper "$@"
