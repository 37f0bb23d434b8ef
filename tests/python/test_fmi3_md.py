"""The FMI 3.0 FMUs target/fmu/fmi3/{FullCar,Road}.fmu (issue 15) through
FMPy: they validate, their modelDescription.xml says what the FMI 2.0 file
of the same FMU says (one Fmu value writes both), and FMPy runs them, by
that description, to the FMI 2.0 FMU's results.

The FMI 3.0 FMUs are skipped, with the reason, when `cargo xtask bundle`
has not written them; the FMI 2.0 FMUs they are held against fail when
missing, as everywhere (conftest).
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_PATH, REPO_ROOT, ROAD_FMU_PATH

FMI3_DIR = REPO_ROOT / "target" / "fmu" / "fmi3"
FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


@dataclass(frozen=True)
class Expected:
    """What one FMU must have; `states` None: as many as its FMI 2.0 file."""
    model_identifier: str
    fmi2_path: Path
    event_indicators: int
    states: int | None


FMUS = [
    Expected("FullCar", FMU_PATH, event_indicators=8, states=28),
    Expected("Road", ROAD_FMU_PATH, event_indicators=0, states=None),
]


def fmi3_path(e: Expected) -> Path:
    path = FMI3_DIR / f"{e.model_identifier}.fmu"
    if not path.is_file():
        pytest.skip(f"{path.relative_to(REPO_ROOT)} does not exist: `cargo xtask bundle` "
                    f"writes it (a build from before FMI 3.0 support does not)")
    return path


def fmi2_path(e: Expected) -> Path:
    if not e.fmi2_path.is_file():
        pytest.fail(f"{e.fmi2_path.relative_to(REPO_ROOT)} does not exist: build it with "
                    f"`cargo xtask bundle`", pytrace=False)
    return e.fmi2_path


@pytest.fixture(params=FMUS, ids=lambda e: e.model_identifier)
def pair(request):
    """(expected, FMI 3.0 description, FMI 2.0 description, FMI 3.0 path)."""
    from fmpy import read_model_description
    e = request.param
    path3 = fmi3_path(e)
    return e, read_model_description(str(path3)), read_model_description(str(fmi2_path(e))), path3


@pytest.mark.parametrize("e", FMUS, ids=lambda e: e.model_identifier)
def test_fmpy_validates(e):
    from fmpy.validation import validate_fmu
    path = fmi3_path(e)
    problems = validate_fmu(str(path))
    assert problems == [], "\n".join(problems)
    p = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "No problems found." in p.stdout, p.stdout + p.stderr


def test_version_and_token(pair):
    e, md3, md2, _ = pair
    assert md3.fmiVersion == "3.0"
    assert md2.fmiVersion == "2.0"
    # FMPy reads instantiationToken into .guid; the one binary checks this string
    assert md3.instantiationToken == md2.guid
    assert md3.coSimulation.modelIdentifier == e.model_identifier
    assert (md3.modelExchange is None) == (md2.modelExchange is None)


def test_variables_match_the_fmi2_file(pair):
    _, md3, md2, _ = pair
    assert len(md3.modelVariables) == len(md2.modelVariables)
    for v3, v2 in zip(md3.modelVariables, md2.modelVariables):
        what = f"{v2.name} (vr {v2.valueReference})"
        assert (v3.name, v3.valueReference) == (v2.name, v2.valueReference), what
        assert v3.type == FMI3_TYPE[v2.type], what
        assert (v3.causality, v3.variability, v3.initial) == \
            (v2.causality, v2.variability, v2.initial), what
        assert (v3.unit, v3.displayUnit) == (v2.unit, v2.displayUnit), what
        assert (v3.start, v3.min, v3.max) == (v2.start, v2.min, v2.max), what
        assert v3.description == v2.description, what
        # FMPy resolves `derivative` (an index in 2.0, a value reference in
        # 3.0) to the state variable: the same state by name
        assert getattr(v3.derivative, "name", None) == getattr(v2.derivative, "name", None), what
    booleans = [v for v in md3.modelVariables if v.type == "Boolean" and v.start is not None]
    assert all(v.start in ("true", "false") for v in booleans), booleans
    units3 = {u.name: u for u in md3.unitDefinitions}
    units2 = {u.name: u for u in md2.unitDefinitions}
    assert units3.keys() == units2.keys()
    for name, u2 in units2.items():
        b3, b2 = units3[name].baseUnit, u2.baseUnit
        assert (b3 is None) == (b2 is None), name
        if b2 is not None:
            for a in ("kg", "m", "s", "rad", "factor", "offset"):
                assert getattr(b3, a) == getattr(b2, a), f"{name}.{a}"
        assert [(d.name, d.factor, d.offset) for d in units3[name].displayUnits] == \
            [(d.name, d.factor, d.offset) for d in u2.displayUnits], name


def names(unknowns) -> list[str]:
    return [u.variable.name for u in unknowns]


def test_model_structure(pair):
    e, md3, md2, _ = pair
    assert len(md3.eventIndicators) == e.event_indicators
    assert md3.numberOfEventIndicators == md2.numberOfEventIndicators == e.event_indicators
    states = e.states if e.states is not None else len(md2.derivatives)
    assert len(md3.derivatives) == states
    assert names(md3.derivatives) == names(md2.derivatives), "same states, same order"
    assert names(md3.outputs) == names(md2.outputs)
    assert names(md3.initialUnknowns) == names(md2.initialUnknowns)
    for u in md3.eventIndicators:
        v = u.variable
        assert (v.type, v.causality, v.variability) == ("Float64", "local", "continuous"), v.name


def test_binary_and_extracted_copy(pair):
    e, _, _, path3 = pair
    so = f"binaries/x86_64-linux/{e.model_identifier}.so"
    with zipfile.ZipFile(path3) as z3, zipfile.ZipFile(fmi2_path(e)) as z2:
        assert so in z3.namelist(), z3.namelist()
        # the very same cdylib as the FMI 2.0 FMU's
        assert z3.read(so) == z2.read(f"binaries/linux64/{e.model_identifier}.so")
        xml = z3.read("modelDescription.xml")
    folder = FMI3_DIR / e.model_identifier
    assert (folder / so).is_file()
    assert (folder / "modelDescription.xml").read_bytes() == xml


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_fmpy_runs_it_as_the_fmi2_fmu(pair, fmi_type):
    """The description fits the binary: FMPy instantiates the FMI 3.0 FMU
    with its instantiationToken, reads every output by the value references
    and types of the FMI 3.0 file, and gets the FMI 2.0 FMU's results."""
    from fmpy import simulate_fmu
    e, md3, _, path3 = pair
    outputs = [v.name for v in md3.modelVariables if v.causality == "output"]
    run = dict(fmi_type=fmi_type, stop_time=1.0, output_interval=1e-2, output=outputs)
    r3 = simulate_fmu(str(path3), **run)
    r2 = simulate_fmu(str(fmi2_path(e)), **run)
    assert np.array_equal(r3["time"], r2["time"])
    for name in outputs:
        if fmi_type == "CoSimulation":
            # fmi3DoStep runs the step of fmi2DoStep: the same to the bit
            assert np.array_equal(r3[name], r2[name]), name
        else:
            assert np.allclose(r3[name], r2[name], rtol=0.0, atol=1e-12), name
