"""Road.fmu through FMPy (issue 4, item 4): it validates; its square wave is
FullCar's Eq. 10 road sample for sample; the bump and the random road obey
the wheelbase delay; the output derivatives are the time derivatives of the
heights; a seed gives the same road; FMU-state rollback and serialization
are bit for bit, and a corrupted or foreign blob is refused; bad parameters
are refused by name.

The checks are independent of the Rust code: closed forms of the square
wave and the bump written here, finite differences for the derivatives,
FullCar's own internal road as a second implementation of Eq. 10.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pytest

CORNERS = ("fl", "fr", "rl", "rr")
Z = [f"z_{c}" for c in CORNERS]


@pytest.fixture(scope="module")
def road(road_fmu_path):
    from fmpy import extract, read_model_description
    d = tempfile.mkdtemp(prefix="road_fmu_")
    extract(str(road_fmu_path), d)
    md = read_model_description(str(road_fmu_path))
    yield d, md
    shutil.rmtree(d, ignore_errors=True)


class Slave:
    """One Road instance through fmpy.fmi2.FMU2Slave, with its log."""

    def __init__(self, road, name="road", **params):
        from fmpy.fmi2 import FMU2Slave
        d, md = road
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.log = []
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(loggingOn=False, callbacks=None)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**params)
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def set(self, **params):
        for k, v in params.items():
            if self.types[k] == "Integer":
                self.fmu.setInteger([self.vr[k]], [int(v)])
            else:
                self.fmu.setReal([self.vr[k]], [float(v)])

    def z(self):
        return np.array(self.fmu.getReal([self.vr[n] for n in Z]))

    def dz(self):
        return np.array(self.fmu.getRealOutputDerivatives([self.vr[n] for n in Z], [1] * 4))

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def run(self, h, n):
        """Heights at t0, t0 + h, ..., t0 + n h (t0 the current time; the
        points are t0 + k h, not accumulated, as FMPy's simulate_fmu does)."""
        t0 = self.t
        out = [self.z()]
        for k in range(n):
            t1 = t0 + (k + 1) * h
            self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=t1 - self.t)
            self.t = t1
            out.append(self.z())
        return np.array(out)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_road_validates(road_fmu_path):
    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(road_fmu_path))
    assert problems == [], problems
    p = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(road_fmu_path)],
                       capture_output=True, text=True)
    assert p.returncode == 0 and "No problems found" in p.stdout, p.stdout + p.stderr


def test_road_interface(road):
    _, md = road
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs[:4] == Z
    assert not [v for v in md.modelVariables if v.causality == "input"]
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.maxOutputDerivativeOrder >= 1
    # the square-wave parameters carry FullCar's names and defaults
    from fmpy import read_model_description
    from conftest import FMU_PATH
    car = {v.name: v for v in read_model_description(str(FMU_PATH)).modelVariables}
    for v in md.modelVariables:
        if v.name in ("road_h", "road_f", "road_alpha", "road_beta"):
            assert float(v.start) == float(car[v.name].start), v.name
            assert v.unit == car[v.name].unit, v.name


def sq(x):
    """sgn(sin x), right-continuous: +1 on [0, pi), -1 on [pi, 2 pi)."""
    return np.where(np.mod(x, 2 * np.pi) < np.pi, 1.0, -1.0)


@pytest.mark.parametrize("alpha,beta", [(0.0, 180.0), (90.0, 45.0), (250.0, 10.0)])
def test_square_wave_closed_form(road, alpha, beta):
    h_, f = 0.05, 7.3
    s = Slave(road, road_h=h_, road_f=f, road_alpha=alpha, road_beta=beta)
    try:
        dt = 1e-3
        zs = s.run(dt, 3000)
    finally:
        s.close()
    t = np.arange(zs.shape[0]) * dt
    psi = np.radians([0.0, alpha, beta, alpha + beta])
    want = h_ * sq(2 * np.pi * f * t[:, None] + psi[None, :])
    # a sample within round-off of an edge may fall either side: skip those
    phase = np.mod(2 * np.pi * f * t[:, None] + psi[None, :], np.pi)
    near = (phase < 1e-9) | (np.pi - phase < 1e-9)
    bad = (np.abs(zs - want) > 1e-15) & ~near
    assert not bad.any(), f"{bad.sum()} samples differ from h sq(2 pi f t + psi)"


def test_square_wave_equals_fullcar_internal_road(road, fmu_unzipped, model_description):
    """Road's square wave and FullCar's internal road (road_mode = 1, outputs
    road_*) are two implementations of Eq. 10: the same sample for sample."""
    from fmpy import simulate_fmu
    params = dict(road_alpha=37.0, road_beta=120.0, road_f=5.5)
    car = simulate_fmu(fmu_unzipped, model_description=model_description, stop_time=3.0,
                       output_interval=1e-3, start_values=params,
                       output=[f"road_{c}" for c in CORNERS])
    s = Slave(road, **params)
    try:
        zs = s.run(1e-3, 3000)
    finally:
        s.close()
    n = min(len(car), zs.shape[0])
    for j, c in enumerate(CORNERS):
        d = np.abs(car[f"road_{c}"][:n] - zs[:n, j])
        assert np.count_nonzero(d) == 0, f"road_{c}: {np.count_nonzero(d)} samples differ"


def test_bump_shape_and_wheelbase_delay(road):
    H, L, x0, v, wb = 0.04, 0.8, 3.0, 12.5, 2.7
    s = Slave(road, road_kind=1, bump_height=H, bump_length=L, bump_x0=x0, v=v, wheelbase=wb,
              bump_side=1)
    try:
        dt = 1e-3
        zs = s.run(dt, 1000)
    finally:
        s.close()
    t = np.arange(zs.shape[0]) * dt

    def bump(x):
        u = (x - x0) / L
        return np.where((u >= 0) & (u <= 1), 0.5 * H * (1 - np.cos(2 * np.pi * u)), 0.0)

    assert np.allclose(zs[:, 0], bump(v * t), rtol=0, atol=1e-15)
    assert np.allclose(zs[:, 2], bump(v * t - wb), rtol=0, atol=1e-15)
    assert not zs[:, 1].any() and not zs[:, 3].any(), "bump_side = 1 (left): right tracks flat"
    # the rear peak comes wb / v after the front one
    lag = t[np.argmax(zs[:, 2])] - t[np.argmax(zs[:, 0])]
    assert abs(lag - wb / v) <= dt, (lag, wb / v)


def test_random_road_seed_delay_and_class(road):
    v, wb, dt = 20.0, 3.1, 1e-3
    s = Slave(road, road_kind=2, seed=42, iso_class=3, v=v, wheelbase=wb)
    a = s.run(dt, 4000)
    s.close()
    s = Slave(road, road_kind=2, seed=42, iso_class=3, v=v, wheelbase=wb)
    b = s.run(dt, 4000)
    s.close()
    s = Slave(road, road_kind=2, seed=43, iso_class=3, v=v, wheelbase=wb)
    c = s.run(dt, 4000)
    s.close()
    assert np.array_equal(a, b), "same seed, same road, bit for bit"
    assert not np.array_equal(a, c), "another seed, another road"
    assert not np.allclose(a[:, 0], a[:, 1]), "left and right tracks are independent"
    # rear = front delayed by wb / v = 155 samples exactly
    k = int(round(wb / v / dt))
    assert abs(k * dt - wb / v) < 1e-12
    assert np.allclose(a[k:, 2], a[:-k, 0], rtol=0, atol=1e-12)
    assert np.allclose(a[k:, 3], a[:-k, 1], rtol=0, atol=1e-12)
    # class D over class C: twice the RMS (after the fade-in)
    s = Slave(road, road_kind=2, seed=42, iso_class=2, v=v, wheelbase=wb)
    cc = s.run(dt, 4000)
    s.close()
    tail = slice(1000, None)
    assert np.allclose(a[tail], 2.0 * cc[tail], rtol=1e-12, atol=1e-15), \
        "same seed: class k+1 is class k scaled by 2 (PSD x 4)"


@pytest.mark.parametrize("kind", [1, 2])
def test_output_derivatives_are_time_derivatives(road, kind):
    params = dict(road_kind=kind, v=15.0, bump_x0=2.0, bump_length=1.5)
    s = Slave(road, **params)
    gap, delta = 0.00737, 1e-6
    worst, scale = 0.0, 0.0
    try:
        for _ in range(300):
            s.step(gap)
            z0 = s.z()
            s.step(delta)
            d = s.dz()
            s.step(delta)
            z1 = s.z()
            # central difference over 2 delta: O(delta^2 z^(3)) plus round-off
            worst = max(worst, float(np.max(np.abs((z1 - z0) / (2 * delta) - d))))
            scale = max(scale, float(np.max(np.abs(d))))
    finally:
        s.close()
    print(f"road_kind {kind}: output derivatives vs central differences: max |diff| "
          f"{worst:.2e} m/s (max rate {scale:.2f} m/s)")
    assert scale > 1e-2, "the profile moves"
    assert worst < 1e-6 * max(scale, 1.0), (worst, scale)


def test_rollback_and_serialization_bit_for_bit(road):
    s = Slave(road, road_kind=2, seed=5)
    try:
        s.run(1e-3, 250)
        state = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(state)
        t_saved = s.t
        first = s.run(1e-3, 300)
        s.fmu.setFMUstate(state)
        s.t = t_saved
        again = s.run(1e-3, 300)
        assert np.array_equal(first, again), "restore + same steps = same run"
        restored = s.fmu.deSerializeFMUstate(blob)
        s.fmu.setFMUstate(restored)
        s.t = t_saved
        third = s.run(1e-3, 300)
        assert np.array_equal(first, third), "deserialized state = same run"
        s.fmu.freeFMUstate(restored)
        s.fmu.freeFMUstate(state)
        from fmpy.fmi1 import FMICallException
        bad = bytearray(blob)
        bad[len(bad) // 2] ^= 0x40
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(bytes(bad))
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(bytes(blob[: len(blob) // 2]))
        # the instance is still usable after the refusals
        s.run(1e-3, 10)
    finally:
        s.close()


def test_foreign_blob_is_refused(road, fmu_unzipped, model_description):
    """A serialized FullCar state is refused by Road (another interface)."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    md = model_description
    car = FMU2Slave(guid=md.guid, unzipDirectory=fmu_unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    car.instantiate()
    car.setupExperiment(startTime=0.0)
    car.enterInitializationMode()
    car.exitInitializationMode()
    st = car.getFMUstate()
    blob = car.serializeFMUstate(st)
    car.freeFMUstate(st)
    car.terminate()
    car.freeInstance()
    s = Slave(road)
    try:
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(blob)
    finally:
        s.close()


def test_bad_parameters_are_refused_by_name(road):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    d, md = road
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []

    def logger(env, name, status, category, message):
        messages.append(message.decode())

    from fmpy_logger import captured_callbacks

    with captured_callbacks(logger) as cb:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="Road", instanceName="bad")
        fmu.instantiate(callbacks=cb)
        try:
            for name, value in [("v", -3.0), ("road_f", float("nan")), ("bump_length", -1.0)]:
                messages.clear()
                with pytest.raises(FMICallException):
                    fmu.setReal([vr[name]], [value])
                assert any(name in m for m in messages), (name, messages)
            for name, value in [("iso_class", 8), ("road_kind", 3), ("harmonics", 0)]:
                messages.clear()
                with pytest.raises(FMICallException):
                    fmu.setInteger([vr[name]], [value])
                assert any(name in m for m in messages), (name, messages)
            # n_max <= n_min passes the ranges but not the road's own rule
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setReal([vr["n_min"], vr["n_max"]], [1.0, 0.5])
            messages.clear()
            with pytest.raises(FMICallException):
                fmu.exitInitializationMode()
            assert any("n_max" in m for m in messages), messages
        finally:
            fmu.freeInstance()
