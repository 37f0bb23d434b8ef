#!/usr/bin/env bash
# Every test of the project: formatting, lints, Rust unit and integration
# tests (physics, C ABI, robustness, fuzzing, memory), panic safety,
# valgrind memcheck, the bundled FMU, and the Python/FMPy suite (in the
# project's venv).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo clippy --all-targets --features panic-probe --quiet -- -D warnings
echo "== cargo doc (no broken intra-doc links)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
echo "== cargo test (release: the solver tests integrate many seconds)"
cargo test --workspace --release --no-fail-fast
echo "== memory figures"
cargo test --release --test memory -- --nocapture
echo "== panic safety (feature panic-probe)"
cargo test --release --features panic-probe --test panic_probe
echo "== valgrind memcheck"
tools/valgrind.sh
echo "== cargo xtask bundle"
cargo xtask bundle
echo "== Python / FMPy tests"
tools/setup_venv.sh
.venv/bin/python -m pytest tests/python -q
