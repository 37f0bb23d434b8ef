#!/usr/bin/env bash
# Create (or reuse) the Python virtual environment .venv at the repo root and
# install tools/requirements.txt into it, then the paper sweep package
# (examples/paper, `paper_sweep`) as an editable install: every process of
# this venv, a `dask scheduler` or `dask worker` started in any folder
# included, imports the package from this checkout, with no PYTHONPATH, and
# edits need no reinstall. Idempotent: when the stamp file in .venv matches
# the hash of the requirements and the package metadata (and the Python
# interpreter), and the package resolves to this checkout, nothing is
# reinstalled.
#
# ecospy (examples/cosim/) loads a native library that needs Debian's
# libtbb12 (libtbb.so.12): when it is missing it is installed with apt-get,
# as root or through sudo (non-interactive); otherwise the script stops with
# a message saying what to install.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
REQ="$ROOT/tools/requirements.txt"
SWEEP_PKG="$ROOT/examples/paper"
STAMP="$VENV/.requirements.sha256"
PYTHON="${PYTHON:-python3}"

hash_of_inputs() {
    {
        cat "$REQ" "$SWEEP_PKG/pyproject.toml"
        "$PYTHON" -c 'import sys; print(sys.version)'
    } | sha256sum | cut -d' ' -f1
}

have_libtbb12() {
    local ldconfig
    for ldconfig in ldconfig /sbin/ldconfig /usr/sbin/ldconfig; do
        if command -v "$ldconfig" >/dev/null 2>&1; then
            "$ldconfig" -p 2>/dev/null | grep -q 'libtbb\.so\.12 ' && return 0
        fi
    done
    dpkg-query -W -f='${Status}' libtbb12 2>/dev/null | grep -q 'install ok installed'
}

install_libtbb12() {
    local -a as_root
    if [[ "$(id -u)" == 0 ]]; then
        as_root=()
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        as_root=(sudo -n)
    else
        echo "setup_venv: error: ecospy needs libtbb.so.12 (Debian package libtbb12), which is" \
             "not installed, and this script can install it only as root or with sudo." \
             "Run: sudo apt-get install libtbb12" >&2
        exit 1
    fi
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "setup_venv: error: ecospy needs libtbb.so.12 (Debian: libtbb12; oneTBB 2021)" \
             "and there is no apt-get here: install it with this system's package manager" >&2
        exit 1
    fi
    echo "setup_venv: installing libtbb12 (needed by ecospy)"
    export DEBIAN_FRONTEND=noninteractive
    if ! "${as_root[@]}" apt-get install -y -qq libtbb12 >/dev/null; then
        "${as_root[@]}" apt-get update -qq
        "${as_root[@]}" apt-get install -y -qq libtbb12 >/dev/null
    fi
    if ! have_libtbb12; then
        echo "setup_venv: error: libtbb12 was installed but libtbb.so.12 is not found" >&2
        exit 1
    fi
}

have_libtbb12 || install_libtbb12

# the folder `paper_sweep` is imported from (empty when it is not installed)
sweep_location() {
    "$VENV/bin/python" -I -c 'import os, paper_sweep; print(os.path.dirname(os.path.dirname(os.path.abspath(paper_sweep.__file__))))' 2>/dev/null
}

want="$(hash_of_inputs)"

if [[ -x "$VENV/bin/python" && -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]] \
    && "$VENV/bin/python" -c 'import fmpy, numpy, scipy, matplotlib, pytest, libcosimpy, ecospy' 2>/dev/null \
    && [[ "$(sweep_location)" == "$SWEEP_PKG" ]]; then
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
# setuptools warns about every editable install; show its output only on failure
if ! log="$("$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
        -e "$SWEEP_PKG" 2>&1)"; then
    echo "$log" >&2
    echo "setup_venv: error: pip install -e examples/paper failed" >&2
    exit 1
fi
"$VENV/bin/python" -c 'import fmpy, numpy, scipy, matplotlib, pytest, libcosimpy, ecospy, paper_sweep'
if [[ "$(sweep_location)" != "$SWEEP_PKG" ]]; then
    echo "setup_venv: error: paper_sweep resolves to '$(sweep_location)', not $SWEEP_PKG" >&2
    exit 1
fi
echo "$want" > "$STAMP"
echo "setup_venv: .venv ready ($("$VENV/bin/python" -m pip freeze | grep -ciE '^(fmpy|numpy|scipy|matplotlib|pytest|libcosimpy|ecospy)=') requirements installed)"
