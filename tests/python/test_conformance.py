"""Both FMUs through a second, stricter FMI 2.0 checker than FMPy's
(FMU Manipulation Toolbox, `fmutool -input X.fmu -check`): generic
conformity (XSD) and semantic checks of modelDescription.xml."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.parametrize("which", ["fmu_path", "road_fmu_path"])
def test_fmutool_check(which, request):
    fmu = request.getfixturevalue(which)
    fmutool = Path(sys.executable).parent / "fmutool"
    assert fmutool.is_file(), "fmu-manipulation-toolbox is not in the venv (tools/requirements.txt)"
    p = subprocess.run([str(fmutool), "-input", str(fmu), "-check"], capture_output=True,
                       text=True, timeout=300)
    out = p.stdout + p.stderr
    print(out)
    assert p.returncode == 0, out
    assert "seems to be compliant with FMI-2.0" in out, out
    assert "No semantic error" in out, out
    bad = [line for line in out.splitlines()
           if line.split("|")[0].strip() in ("WARNING", "ERROR", "CRITICAL")]
    assert not bad, "\n".join(bad)
