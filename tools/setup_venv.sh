#!/usr/bin/env bash
# Create (or reuse) the Python virtual environment .venv at the repo root and
# install tools/requirements.txt into it. Idempotent: when the stamp file in
# .venv matches the hash of the requirements (and the Python interpreter),
# nothing is reinstalled.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
REQ="$ROOT/tools/requirements.txt"
STAMP="$VENV/.requirements.sha256"
PYTHON="${PYTHON:-python3}"

hash_of_inputs() {
    {
        cat "$REQ"
        "$PYTHON" -c 'import sys; print(sys.version)'
    } | sha256sum | cut -d' ' -f1
}

want="$(hash_of_inputs)"

if [[ -x "$VENV/bin/python" && -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]] \
    && "$VENV/bin/python" -c 'import fmpy, numpy, scipy, matplotlib, pytest' 2>/dev/null; then
    echo "setup_venv: .venv up to date"
    exit 0
fi

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "setup_venv: creating $VENV"
    "$PYTHON" -m venv "$VENV"
fi

rm -f "$STAMP"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQ"
"$VENV/bin/python" -c 'import fmpy, numpy, scipy, matplotlib, pytest'
echo "$want" > "$STAMP"
echo "setup_venv: .venv ready ($("$VENV/bin/python" -m pip freeze | grep -ciE '^(fmpy|numpy|scipy|matplotlib|pytest)=') requirements installed)"
