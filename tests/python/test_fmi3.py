"""Issue 15 / SPEC 2.2: FullCar and Road as FMI 3.0 FMUs in FMPy.

* co-simulation: an FMI 3.0 run is bit-identical to the FMI 2.0 run of the
  same experiment (one binary, one step function), for whole experiments
  through simulate_fmu and for a master that steps FMU3Slave by hand
  (fmi3DoStep's output arguments included);
* model exchange: FMPy's CVode at rtol 1e-8 within 1e-5 of the independent
  scipy reference (reference.py), as in FMI 2.0;
* rollback and serialization: an FMU state restored, or serialized and read
  into a fresh instance, repeats the run bit for bit;
* Road feeding FullCar, both in FMI 3.0, gives the bits of the same
  coupling in FMI 2.0;
* bad input reaches the importer as an error with a message, and the
  instance is then Terminated (FMI 3.0, 2.3.1) until fmi3Reset.

The FMUs are target/fmu/fmi3/{FullCar,Road}.fmu from `cargo xtask bundle`;
a missing one fails the tests.
"""

from __future__ import annotations

import shutil
import tempfile

import numpy as np
import pytest

import reference as R
from conftest import REPO_ROOT

FMI3_DIR = REPO_ROOT / "target" / "fmu" / "fmi3"
ASYM = {"sigma": 2.0, "road_alpha": 90.0, "road_beta": 45.0}
CORNERS = ("fl", "fr", "rl", "rr")


def _fmi3_path(name):
    p = FMI3_DIR / f"{name}.fmu"
    if not p.is_file():
        pytest.fail(f"{p.relative_to(REPO_ROOT)} does not exist: build it with "
                    f"`cargo xtask bundle`", pytrace=False)
    return p


@pytest.fixture(scope="module")
def fmu3():
    """(path, model description, unzipped folder) of the FMI 3.0 FullCar.fmu."""
    from fmpy import extract, read_model_description
    p = _fmi3_path("FullCar")
    d = tempfile.mkdtemp(prefix="fullcar_fmi3_")
    extract(str(p), d)
    yield p, read_model_description(str(p)), d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def road3():
    from fmpy import extract, read_model_description
    p = _fmi3_path("Road")
    d = tempfile.mkdtemp(prefix="road_fmi3_")
    extract(str(p), d)
    yield p, read_model_description(str(p)), d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def road2(road_fmu_path):
    from fmpy import extract, read_model_description
    d = tempfile.mkdtemp(prefix="road_fmi2_")
    extract(str(road_fmu_path), d)
    yield road_fmu_path, read_model_description(str(road_fmu_path)), d
    shutil.rmtree(d, ignore_errors=True)


def _simulate(unzipped, md, **kw):
    from fmpy import simulate_fmu
    return simulate_fmu(unzipped, model_description=md, **kw)


def _same_bits(a, b, names):
    return {n: int(np.sum(a[n].view(np.uint64) != b[n].view(np.uint64)))
            for n in names if not np.array_equal(a[n].view(np.uint64), b[n].view(np.uint64))}


def test_the_fmi3_description_is_the_fmi2_interface(fmu3, model_description):
    _, md3, _ = fmu3
    assert md3.fmiVersion == "3.0"
    assert md3.instantiationToken == model_description.guid
    v2 = [(v.name, v.valueReference, v.unit, v.start) for v in model_description.modelVariables]
    v3 = [(v.name, v.valueReference, v.unit, v.start) for v in md3.modelVariables]
    assert v3 == v2
    assert md3.coSimulation is not None and md3.modelExchange is not None
    assert len(md3.eventIndicators) == 8
    assert len(md3.derivatives) == 28


@pytest.mark.parametrize("case", ["default", "asymmetric", "tire_contact", "one_step"])
def test_co_simulation_is_bit_identical_to_fmi2(fmu3, fmu_unzipped, model_description, case):
    _, md3, d3 = fmu3
    params = {"default": {}, "asymmetric": ASYM, "tire_contact": {"tire_contact": 1},
              "one_step": {}}[case]
    interval = 20.0 if case == "one_step" else 1e-3
    outputs = [v.name for v in model_description.modelVariables
               if v.causality == "output" and v.type == "Real"]
    kw = dict(stop_time=20.0, output_interval=interval, start_values=params, output=outputs)
    r2 = _simulate(fmu_unzipped, model_description, fmi_type="CoSimulation", **kw)
    r3 = _simulate(d3, md3, fmi_type="CoSimulation", **kw)
    assert np.array_equal(r2["time"], r3["time"])
    diff = _same_bits(r2, r3, outputs)
    print(f"FMI 3 CS {case}: {len(r3)} points x {len(outputs)} outputs, "
          f"{len(diff)} outputs differ from FMI 2")
    assert not diff, diff


class Car3:
    """FullCar's FMI 3.0 co-simulation instance, stepped by hand; its log
    messages are kept as (status, category, message)."""

    def __init__(self, fmu3, name="car3", tol=1e-6):
        from fmpy.fmi3 import FMU3Slave
        _, md, d = fmu3
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=d,
                           modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.s.instantiate(loggingOn=False, logMessage=log)
        self.tol = tol

    def start(self, params=None, stop=20.0):
        for n, v in (params or {}).items():
            if isinstance(v, int) and not isinstance(v, bool):
                self.s.setInt32([self.vr[n]], [v])
            else:
                self.s.setFloat64([self.vr[n]], [float(v)])
        self.s.enterInitializationMode(tolerance=self.tol, startTime=0.0, stopTime=stop)
        self.s.exitInitializationMode()

    def get(self, names):
        return np.array(self.s.getFloat64([self.vr[n] for n in names]))


def test_do_step_output_arguments(fmu3):
    car = Car3(fmu3)
    car.start()
    t, h = 0.0, 1e-3
    for _ in range(100):
        event, terminate, early, last = car.s.doStep(t, h)
        assert (event, terminate, early) == (False, False, False)
        assert last == t + h
        t += h
    car.s.terminate()
    car.s.freeInstance()


def test_rollback_and_serialization_repeat_the_run(fmu3):
    names = list(R.POSITIONS) + ["z_s_max", "a_z_s_rms", "a_z_s_wrms"]
    car = Car3(fmu3)
    car.start(ASYM)
    t, h = 0.0, 1e-3
    for _ in range(5000):
        car.s.doStep(t, h)
        t += h
    state = car.s.getFMUState()
    blob = car.s.serializeFMUState(state)
    t5 = t

    def run_on(c, t):
        out = []
        for _ in range(3000):
            c.s.doStep(t, h)
            t += h
            out.append(c.get(names))
        return np.array(out)

    first = run_on(car, t5)
    car.s.setFMUState(state)
    again = run_on(car, t5)
    assert np.array_equal(first.view(np.uint64), again.view(np.uint64))
    fresh = Car3(fmu3, name="fresh")
    fresh.start()
    fresh.s.setFMUState(fresh.s.deserializeFMUState(blob))
    copied = run_on(fresh, t5)
    print(f"FMI 3 FMU state: {len(blob)} bytes; rollback and a fresh instance repeat "
          f"{first.size} values bit for bit")
    assert np.array_equal(first.view(np.uint64), copied.view(np.uint64))
    car.s.freeFMUState(state)
    for c in (car, fresh):
        c.s.terminate()
        c.s.freeInstance()


def test_a_bad_parameter_is_an_error_and_reset_recovers(fmu3):
    from fmpy.fmi1 import FMICallException  # FMPy raises this for every standard
    car = Car3(fmu3, name="bad")
    with pytest.raises(FMICallException):
        car.s.setFloat64([car.vr["m_s"]], [-1.0])
    status, category, message = car.messages[-1]
    print(f"fmi3SetFloat64(m_s = -1): status {status}, {category}: {message}")
    assert status == 3 and category == "logStatusError"
    assert "fmi3SetFloat64" in message and "m_s" in message
    # the instance is Terminated now (FMI 3.0, 2.3.1): initialization is
    # refused until fmi3Reset
    with pytest.raises(FMICallException):
        car.s.enterInitializationMode()
    assert "illegal call in state Terminated" in car.messages[-1][2]
    car.s.reset()
    car.start()
    event, terminate, early, last = car.s.doStep(0.0, 1e-3)
    assert last == 1e-3
    car.s.terminate()
    car.s.freeInstance()


def test_model_exchange_against_the_reference(fmu3, reference_run):
    _, md3, d3 = fmu3
    res = _simulate(d3, md3, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                    stop_time=20.0, output_interval=1e-3, output=list(R.POSITIONS),
                    record_events=False)
    ref = reference_run(params={})
    assert np.array_equal(res["time"], ref["time"])
    err = max(float(np.max(np.abs(res[n] - ref[n]))) for n in R.POSITIONS)
    print(f"FMI 3 ME CVode rtol 1e-8: max position error {err:.2e}")
    assert err <= 1e-5


def test_model_exchange_agrees_with_fmi2(fmu3, fmu_unzipped, model_description):
    _, md3, d3 = fmu3
    kw = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, stop_time=4.0,
              output_interval=1e-3, output=list(R.POSITIONS), start_values=ASYM)
    r2 = _simulate(fmu_unzipped, model_description, **kw)
    r3 = _simulate(d3, md3, **kw)
    err = max(float(np.max(np.abs(r2[n] - r3[n]))) for n in R.POSITIONS)
    print(f"FMI 3 ME against FMI 2 ME (CVode 1e-8, 4 s, asymmetric): max difference {err:.2e}")
    # the same derivatives and events; FMPy's FMI 2 and 3 loops may differ in
    # where they restart CVode
    assert err <= 1e-7


def _couple(standard, road, car_fmu, params, steps=2000, h=1e-3):
    """Road's z_* into FullCar's road_in_* (road_mode = 0), zero-order hold,
    both FMUs of one standard; returns FullCar's positions per step."""
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    (rp, rmd, rd), (cp, cmd, cd) = road, car_fmu
    rvr = {v.name: v.valueReference for v in rmd.modelVariables}
    cvr = {v.name: v.valueReference for v in cmd.modelVariables}
    slaves = []
    for md, d, name in ((rmd, rd, "road"), (cmd, cd, "car")):
        if standard == 3:
            s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=d,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        else:
            s = FMU2Slave(guid=md.guid, unzipDirectory=d,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        slaves.append(s)
    road_s, car_s = slaves
    set_int = car_s.setInt32 if standard == 3 else car_s.setInteger
    set_real = (lambda s: s.setFloat64) if standard == 3 else (lambda s: s.setReal)
    get_real = (lambda s: s.getFloat64) if standard == 3 else (lambda s: s.getReal)
    set_int([cvr["road_mode"]], [0])
    for n, v in params.items():
        set_real(road_s)([rvr[n]], [v])
        set_real(car_s)([cvr[n]], [v])
    for s in slaves:
        if standard == 3:
            s.enterInitializationMode(tolerance=1e-6, startTime=0.0)
        else:
            s.setupExperiment(tolerance=1e-6, startTime=0.0)
            s.enterInitializationMode()
        s.exitInitializationMode()
    z = [rvr[f"z_{c}"] for c in CORNERS]
    road_in = [cvr[f"road_in_{c}"] for c in CORNERS]
    pos = [cvr[n] for n in R.POSITIONS]
    out, t = [], 0.0
    for _ in range(steps):
        set_real(car_s)(road_in, get_real(road_s)(z))
        for s in slaves:
            s.doStep(t, h)
        t += h
        out.append(get_real(car_s)(pos))
    for s in slaves:
        s.terminate()
        s.freeInstance()
    return np.array(out)


def test_road_feeds_fullcar_in_fmi3_as_in_fmi2(road2, road3, fmu3, fmu_unzipped, model_description,
                                               fmu_path):
    car2 = (fmu_path, model_description, fmu_unzipped)
    params = {"road_alpha": 90.0, "road_beta": 45.0}
    a = _couple(2, road2, car2, params)
    b = _couple(3, road3, fmu3, params)
    print(f"Road -> FullCar, 2 s at 1 ms: FMI 3 and FMI 2 agree bit for bit on "
          f"{a.size} values: {np.array_equal(a.view(np.uint64), b.view(np.uint64))}; "
          f"max |phi| {np.max(np.abs(b[:, 1])):.4g} rad")
    assert np.max(np.abs(b[:, 1])) > 1e-3, "the road did not reach the car"
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))
