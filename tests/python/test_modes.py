"""The FMU's linear modes (docs/MODEL.md section 10) against an
independent computation in numpy.

The 14 x 14 system matrix is built here from reference.py's transcription of
docs/MODEL.md sections 1-3 (never from the Rust sources): its equations of
motion with the cubic spring and the square-root and asymmetric damper terms
removed, evaluated at h e_i for each state i. At rest they are exactly linear
in the velocities and linear to sin(h)/h - 1 = h^2/6 ~ 2e-15 in the
positions (h = 1e-7), and they vanish at 0, so each column A e_i is the
quotient rhs(h e_i)/h. The modes then come from numpy.linalg.eig (LAPACK's
balanced Hessenberg QR, with eigenvectors), the coordinate from the kinetic
energy m_k |lambda x_k|^2 with ties within 1e-6 relative to the lower one.
The FMU's values are read through FMPy after fmi2ExitInitializationMode.
"""

from __future__ import annotations

import math
import numpy as np
import pytest

import reference as R

#: relative agreement asked of f and zeta (round-off of two eigen-solvers)
RTOL = 1e-9
TIE = 1e-6

#: default car; sigma = 0 and 2 (the bar moves the roll frequency); a car
#: with unequal axles and a lighter body, where every mode couples
PARAMS = {
    "default": {},
    "sigma_0": {"sigma": 0.0},
    "sigma_2": {"sigma": 2.0},
    "unequal_axles": {"m_s": 1100.0, "I_phi": 380.0, "a": 1.2, "m_u_rear": 55.0,
                      "k_lin_rear": 31000.0, "c_lin_front": 900.0, "k_tire_rear": 160000.0,
                      "sigma": 0.6},
}


def system_matrix(params: dict) -> tuple[np.ndarray, np.ndarray]:
    """A (14 x 14) and the masses m_k of the seven coordinates."""
    p = dict(R.DEFAULTS)
    p.update(params)
    # the linear part: springs k_lin, tires, bar, dampers c_lin alone
    for ax in ("front", "rear"):
        p[f"k_nl_{ax}"] = 0.0
        p[f"c_nl_{ax}"] = 0.0
        p[f"c_asym_{ax}"] = 0.0
    m = R._Model(p)
    h = 1e-7
    a = np.zeros((14, 14))
    for i in range(14):
        y = [0.0] * 14
        y[i] = h
        a_zs, a_ph, a_th, a_u, *_ = m.forces(y, [0.0] * 4, [0.0] * 4)
        a[:, i] = np.array(y[7:] + [a_zs, a_ph, a_th] + list(a_u)) / h
    mass = np.array([m.m_s, m.I_phi, m.I_theta, *m.m_u])
    return a, mass


def numpy_modes(params: dict) -> list[tuple[float, float, int]]:
    """(f, zeta, dof) of the seven modes, ascending in f."""
    a, mass = system_matrix(params)
    # M times the stiffness block is -K, symmetric: the probing is right
    k = -mass[:, None] * a[7:, :7]
    assert np.allclose(k, k.T, rtol=1e-12, atol=1e-9 * abs(k).max())
    lam, vec = np.linalg.eig(a)
    assert not np.any(lam.imag == 0.0), f"real eigenvalues {lam}"
    modes = []
    for j in np.flatnonzero(lam.imag > 0):
        lj = lam[j]
        x = vec[:7, j]
        energy = mass * np.abs(lj * x) ** 2
        dof = int(np.flatnonzero(energy >= energy.max() * (1.0 - TIE))[0]) + 1
        modes.append((abs(lj) / (2 * math.pi), -lj.real / abs(lj), dof))
    assert len(modes) == 7
    return sorted(modes)


def fmu_modes(fmu_unzipped, md, params: dict, messages: list | None = None):
    """(status of fmi2ExitInitializationMode, f, zeta, dof) read through FMPy."""
    from fmpy_logger import captured_callbacks

    sink = [] if messages is None else messages

    def logger(env, name, status, category, message):
        sink.append((status, category.decode(), message.decode()))

    vr = {v.name: v.valueReference for v in md.modelVariables}
    with captured_callbacks(logger) as cb:
        return _modes_of(fmu_unzipped, md, params, vr, cb)


def _modes_of(fmu_unzipped, md, params: dict, vr: dict, cb):
    from fmpy.fmi2 import FMU2Slave

    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmu_unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="modes")
    fmu.instantiate(callbacks=cb)
    try:
        fmu.setupExperiment(tolerance=1e-6, startTime=0.0, stopTime=1.0)
        for name, value in params.items():
            fmu.setReal([vr[name]], [float(value)])
        fmu.enterInitializationMode()
        status = fmu.exitInitializationMode()
        f = fmu.getReal([vr[f"mode_f_{k}"] for k in range(1, 8)])
        zeta = fmu.getReal([vr[f"mode_zeta_{k}"] for k in range(1, 8)])
        dof = fmu.getInteger([vr[f"mode_dof_{k}"] for k in range(1, 8)])
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return status, list(f), list(zeta), list(dof)


@pytest.mark.parametrize("case", sorted(PARAMS))
def test_modes_match_numpy(fmu_unzipped, model_description, case):
    params = PARAMS[case]
    want = numpy_modes(params)
    status, f, zeta, dof = fmu_modes(fmu_unzipped, model_description, params)
    assert status == 0, "fmi2ExitInitializationMode did not return fmi2OK"
    worst = 0.0
    for k, (wf, wz, wd) in enumerate(want):
        assert dof[k] == wd, f"{case}: mode {k + 1} in coordinate {dof[k]}, numpy {wd}"
        worst = max(worst, abs(f[k] - wf) / wf, abs(zeta[k] - wz) / wz)
    assert worst <= RTOL, f"{case}: worst relative difference to numpy {worst:.2e}"


def test_bar_stiffens_roll_alone():
    """sigma moves the roll mode (coordinate 2) and the front anti-phase wheel
    hop; heave and pitch do not depend on the bar."""
    m = {s: numpy_modes({"sigma": s}) for s in (0.0, 1.0, 2.0)}
    roll = {s: next(f for f, _, d in m[s] if d == 2) for s in m}
    assert roll[0.0] < roll[1.0] < roll[2.0]
    for s in (0.0, 2.0):
        for (f, z, d), (f1, z1, d1) in zip(m[s][:2], m[1.0][:2]):
            assert (f, z, d) == (pytest.approx(f1, rel=1e-12), pytest.approx(z1, rel=1e-12), d1)


def test_overdamped_modes_read_zero_and_warn(fmu_unzipped, model_description):
    """Dampers far above critical: real eigenvalues, the outputs read 0 and
    fmi2ExitInitializationMode returns fmi2Warning with the reason."""
    params = {"c_lin_front": 2.0e5, "c_lin_rear": 2.0e5}
    a, _ = system_matrix(params)
    assert np.any(np.linalg.eigvals(a).imag == 0.0), "numpy finds no real eigenvalue"
    messages = []
    status, f, zeta, dof = fmu_modes(fmu_unzipped, model_description, params, messages)
    assert status == 1, "fmi2ExitInitializationMode should return fmi2Warning"
    assert f == [0.0] * 7 and zeta == [0.0] * 7 and dof == [0] * 7
    warnings = [m for s, c, m in messages if s == 1 and c == "logStatusWarning"]
    assert any("real" in m and "mode_f_" in m for m in warnings), messages
