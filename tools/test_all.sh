#!/usr/bin/env bash
# Every test of the project: formatting, lints, Rust unit and integration
# tests, the bundled FMU, and the Python/FMPy suite (in the project's venv).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "== cargo test (release: the solver tests integrate many seconds)"
cargo test --workspace --release
echo "== cargo xtask bundle"
cargo xtask bundle
echo "== Python / FMPy tests"
tools/setup_venv.sh
.venv/bin/python -m pytest tests/python -q
