"""Shared fixtures for the Python tests of FullCar.

* ``fmu_path``: ``target/fmu/FullCar.fmu`` (relative to the repo root), and
  ``road_fmu_path``: ``target/fmu/Road.fmu``. A missing FMU is a test
  FAILURE, not a skip: build them with ``cargo xtask bundle``.
* ``fmu_unzipped`` / ``model_description``: the FMU extracted once per session
  (simulate_fmu on a folder avoids re-extracting the archive on every run).
* ``reference_run``: memoised :func:`reference.simulate` (the 20 s reference
  takes several seconds, and several tests compare against the same run).
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
REPO_ROOT = HERE.parents[1]
FMU_PATH = REPO_ROOT / "target" / "fmu" / "FullCar.fmu"
ROAD_FMU_PATH = REPO_ROOT / "target" / "fmu" / "Road.fmu"

if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import reference  # noqa: E402


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    if not FMU_PATH.is_file():
        pytest.fail(f"{FMU_PATH.relative_to(REPO_ROOT)} does not exist: build it with "
                    f"`cargo xtask bundle` before running the FMU tests", pytrace=False)
    return FMU_PATH


@pytest.fixture(scope="session")
def road_fmu_path() -> Path:
    if not ROAD_FMU_PATH.is_file():
        pytest.fail(f"{ROAD_FMU_PATH.relative_to(REPO_ROOT)} does not exist: build it with "
                    f"`cargo xtask bundle` before running the FMU tests", pytrace=False)
    return ROAD_FMU_PATH


@pytest.fixture(scope="session")
def fmu_unzipped(fmu_path):
    from fmpy import extract
    d = tempfile.mkdtemp(prefix="fullcar_fmu_")
    extract(str(fmu_path), d)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def model_description(fmu_path):
    from fmpy import read_model_description
    return read_model_description(str(fmu_path))


_REF_CACHE: dict = {}


def _key(obj):
    def conv(o):
        if isinstance(o, np.ndarray):
            return {"__nd__": o.tolist()}
        if isinstance(o, dict):
            return {str(k): conv(v) for k, v in sorted(o.items())}
        if isinstance(o, (list, tuple)):
            return [conv(v) for v in o]
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        return o
    return json.dumps(conv(obj), sort_keys=True)


@pytest.fixture(scope="session")
def reference_run():
    """reference_run(**kwargs) -> reference.simulate(**kwargs), memoised per session."""
    def run(**kwargs):
        k = _key(kwargs)
        if k not in _REF_CACHE:
            _REF_CACHE[k] = reference.simulate(**kwargs)
        return _REF_CACHE[k]
    return run
