#!/usr/bin/env bash
# A long fuzz run of the C ABI (tests/fuzz_abi.rs): many more random call
# sequences and blobs than `cargo test` runs, with a random seed by default.
# Prints the number of executions and the seed (FULLCAR_FUZZ_SEED repeats a run).
#
#   FULLCAR_FUZZ_CASES       call sequences            (default 200000)
#   FULLCAR_FUZZ_BLOB_CASES  blobs to DeSerialize      (default 200000)
#   FULLCAR_FUZZ_SEED        a number, or "random"     (default random)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

export FULLCAR_FUZZ_CASES=${FULLCAR_FUZZ_CASES:-200000}
export FULLCAR_FUZZ_BLOB_CASES=${FULLCAR_FUZZ_BLOB_CASES:-200000}
export FULLCAR_FUZZ_SEED=${FULLCAR_FUZZ_SEED:-random}

cargo build --release --quiet --tests
out=$(mktemp)
trap 'rm -f "$out"' EXIT
start=$(date +%s)
status=0
cargo test --release --quiet --test fuzz_abi -- --nocapture --test-threads 2 >"$out" 2>&1 || status=$?
elapsed=$(( $(date +%s) - start ))
if [ "$status" -ne 0 ]; then
    cat "$out"
fi
grep -oE '[a-z_]+: fuzz seed .*|fuzz_(call_sequences|deserialize_bytes): .*|slow call.*' "$out" || true
total=$(grep -oE 'fuzz_[a-z_]+: [0-9]+ executions' "$out" | awk '{s += $2} END {print s + 0}')
echo "fuzz_long: $total executions in ${elapsed} s ($( [ "$status" -eq 0 ] && echo passed || echo FAILED ))"
exit "$status"
