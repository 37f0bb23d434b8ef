#!/usr/bin/env bash
# Python tests: the reference's self-checks and the FMPy tests of
# target/fmu/FullCar.fmu (build it first with `cargo xtask bundle`; a missing
# FMU fails the FMU tests). Extra arguments go to pytest. Exits non-zero on
# any failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
tools/setup_venv.sh
exec .venv/bin/python -m pytest -p no:cacheprovider tests/python -q "$@"
