#!/usr/bin/env bash
# Reproduce the paper: venv, FMU, the sweep (resumable), figures 2-11 and
# report.md in out/paper/. Extra arguments go to `sweep.py paper`
# (e.g. --fresh, --scheduler tcp://HOST:PORT, --tolerance 1e-7).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
tools/setup_venv.sh
cargo xtask bundle
exec .venv/bin/python examples/paper/sweep.py paper "$@"
