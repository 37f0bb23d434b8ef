#!/usr/bin/env bash
# The project's main job: set up the Python venv, build and bundle the FMU,
# run its default experiment in FMPy (writes out/default.csv and out/default.png).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
tools/setup_venv.sh
cargo xtask bundle
.venv/bin/python examples/run_default.py "$@"
