"""One sweep point = one FMU run, on a worker that keeps its FMU instance.

This module has no Dask dependency: ``run_chunk`` is the task that the Dask
workers execute, and it is also what the serial mode and the tests call.

A worker process extracts the FMU once (into a folder keyed by the FMU's
SHA-256, under $FULLCAR_SWEEP_DIR or the system temp folder), instantiates one ``fmpy.fmi2.FMU2Slave`` per thread, and between
points only calls ``fmi2Reset``.  Every point starts with the same sequence
(``Runner.start``)::

    setupExperiment(tolerance, 0, stop_time) -> enterInitializationMode ->
    setReal/Integer/Boolean(overrides, then sigma, road_alpha, road_beta) ->
    exitInitializationMode

then ``Runner.run`` takes one doStep(0, stop_time) and reads the statistics,
``Runner.run_contact`` steps through the window sampling the tire loads,
``Runner.run_flight`` steps through it until all four wheels are proved off
the road at once, then reads the statistics; each ends with reset.  The workers import this module by name, so the
package must be installed where they run (remote.check_cluster); the
extracted FMU and the instances are globals of this module, kept from one
task to the next.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import shutil
import tempfile
import threading
import time

from .config import Mode, SweepConfig
from .errors import ParameterError, UserError


SWEPT = ("sigma", "road_alpha", "road_beta")
CORNERS = ("fl", "fr", "rl", "rr")
CONTACT = ["off_fl", "off_fr", "off_rl", "off_rr", "all_off", "min_contact", "tension_max"]
FLIGHT = ["all_airborne", "all_airborne_by", "all_airborne_h"]
"""Columns of Mode.FLIGHT after the statistics: all_airborne 1 (all four
wheels off the road together at some instant of the window), 0 (never), -1
(undecided); all_airborne_by, the end of the sampling step in which it was
first proved (s; NaN unless 1); all_airborne_h, the step that proved it."""
FLIGHT_MARGIN = 1e-5
"""s: a flight, an overlap of flights or a wheel's time on the road within
one sampling step counts only above this, ten times the error of the FMU's
event times at tolerance 1e-6 (about 1e-6 s: 1e-6 m at a wheel speed of
1 m/s)."""
FLIGHT_REFINE = 10
"""A sampling step that cannot tell is redone in this many steps ..."""
FLIGHT_DEPTH = 2
"""... at most this many times over (5 ms -> 0.5 ms -> 0.05 ms)."""
COUNTERS = ("solver_nfev", "solver_steps")
DIR_VARIABLE = "FULLCAR_SWEEP_DIR"
"""Environment variable: the folder a worker extracts the FMU into."""
LOAD_FAILURE = "cannot load the FMU on this worker"
"""Start of the message of the points a worker could not load the FMU for."""


_lock = threading.Lock()
_dirs: dict = {}      # sha256 -> extracted folder
_runners: dict = {}   # (sha256, thread id) -> Runner
_runner_names = itertools.count()   # unique instance names (they route the log)


def fmu_digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def extract_root() -> str:
    """$FULLCAR_SWEEP_DIR, else the system temp folder."""
    return os.environ.get(DIR_VARIABLE) or tempfile.gettempdir()


def extracted(fmu, sha: str) -> str:
    """Folder holding the extracted FMU (extracted once per machine and FMU build)."""
    with _lock:
        d = _dirs.get(sha)
        if d and os.path.isdir(d):
            return d
        root = extract_root()
        os.makedirs(root, exist_ok=True)
        final = os.path.join(root, f"fullcar_sweep_{sha[:20]}")
        if not os.path.isfile(os.path.join(final, "modelDescription.xml")):
            import io
            import zipfile
            tmp = tempfile.mkdtemp(prefix="fullcar_sweep_tmp_", dir=root)
            src = io.BytesIO(fmu) if isinstance(fmu, (bytes, bytearray)) else fmu
            with zipfile.ZipFile(src) as z:
                z.extractall(tmp)
            try:
                os.rename(tmp, final)
            except OSError:          # another process got there first
                shutil.rmtree(tmp, ignore_errors=True)
        _dirs[sha] = final
        return final


class _Setters:
    """The overrides of one configuration, split by FMI type: (vr, value) lists."""

    def __init__(self, variables: dict, overrides: dict):
        self.real, self.integer, self.boolean = [], [], []
        for name, value in overrides.items():
            v = variables.get(name)
            if v is None:
                raise ParameterError(f"--set {name}: the FMU has no variable named {name!r}")
            if v.causality not in ("parameter", "input"):
                raise ParameterError(f"--set {name}: {name} is a {v.causality}, not a parameter")
            if v.type == "Real":
                self.real.append((v.valueReference, float(value)))
            elif v.type in ("Integer", "Enumeration"):
                self.integer.append((v.valueReference, int(value)))
            elif v.type == "Boolean":
                self.boolean.append((v.valueReference, bool(value)))
            else:
                raise ParameterError(f"--set {name}: type {v.type} not supported")


class Runner:
    """One FMU2Slave instance, reused across points through fmi2Reset."""

    def __init__(self, unzip_dir: str, instance_name: str = "sweep"):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(unzip_dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip_dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        self.messages = []
        self.callbacks = _capturing_callbacks(instance_name, self.messages)
        self.slave.instantiate(callbacks=self.callbacks, loggingOn=False)
        self._setters = (None, None)
        self._outputs = {}
        self._swept = [self.vr(n) for n in SWEPT]
        self._counters = [self.vr(n) for n in COUNTERS]

    def vr(self, name: str) -> int:
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise KeyError(f"the FMU has no variable named {name!r}") from None

    def _setters_for(self, cfg: SweepConfig) -> _Setters:
        if self._setters[0] != cfg.overrides:
            self._setters = (dict(cfg.overrides), _Setters(self.vars, cfg.overrides))
        return self._setters[1]

    def _vrs(self, names) -> list:
        names = tuple(names)
        if names not in self._outputs:
            self._outputs[names] = [self.vr(n) for n in names]
        return self._outputs[names]

    def start(self, cfg: SweepConfig, sigma: float, alpha: float, beta: float):
        """Set up and initialize the instance for one point (the overrides,
        then the swept parameters); afterwards it stands at t = 0."""
        self.messages.clear()
        set_ = self._setters_for(cfg)
        s = self.slave
        s.setupExperiment(tolerance=cfg.tolerance, startTime=0.0, stopTime=cfg.stop_time)
        s.enterInitializationMode()
        if set_.real:
            s.setReal([vr for vr, _ in set_.real], [x for _, x in set_.real])
        if set_.integer:
            s.setInteger([vr for vr, _ in set_.integer], [x for _, x in set_.integer])
        if set_.boolean:
            s.setBoolean([vr for vr, _ in set_.boolean], [x for _, x in set_.boolean])
        s.setReal(self._swept, [float(sigma), float(alpha), float(beta)])
        s.exitInitializationMode()

    def check(self, cfg: SweepConfig, sigma: float, alpha: float, beta: float):
        """Initialize for one point without running it (the FMU checks the
        parameters in exitInitializationMode), then reset."""
        try:
            self.start(cfg, sigma, alpha, beta)
        finally:
            self.slave.reset()

    def run(self, cfg: SweepConfig, sigma: float, alpha: float, beta: float):
        """One point: (statistics, [nfev, steps], (wall s, CPU s of this thread))."""
        stats = self._vrs(cfg.stats)
        s = self.slave
        t0, c0 = time.perf_counter(), time.thread_time()
        self.start(cfg, sigma, alpha, beta)
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=cfg.stop_time)
        values = s.getReal(stats)
        count = s.getInteger(self._counters)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        s.reset()
        return values, count, (wall, cpu)

    def start_value(self, name: str, cfg: SweepConfig) -> float:
        return cfg.start_value(name, float(self.vars[name].start))

    def run_contact(self, cfg: SweepConfig, sigma: float, alpha: float, beta: float):
        """Ground contact over the statistics window, sampled every
        cfg.sample s (default 1 ms) through fmi2DoStep.

        A wheel is off the ground at a sample when its total tire load
        tire_load_j = L0_j − F_t,j (SPEC 1.7, the static load from the FMU's
        g and axle shares, less the dynamic tire force) is not positive: the
        linear tire of the paper (tire_contact = 0) then pulls the wheel
        down, the unilateral one (1) carries nothing.  Returns off_fl..off_rr
        (fraction of the samples each wheel is off), all_off (fraction with
        no wheel on the ground), min_contact (fewest wheels on the ground at
        a sample), tension_max (largest F_t,j / L0_j: above 1 the tire
        pulls)."""
        vr = self._vrs([f"tire_load_{c}" for c in CORNERS] + [f"f_tire_{c}" for c in CORNERS])
        s = self.slave
        t_stop = cfg.stop_time
        t_on = self.start_value("stats_t_start", cfg)
        h = float(cfg.sample)
        t0, c0 = time.perf_counter(), time.thread_time()
        self.start(cfg, sigma, alpha, beta)
        if t_on > 0:
            s.doStep(currentCommunicationPoint=0.0, communicationStepSize=t_on)
        n = int(round((t_stop - t_on) / h))
        off = [0, 0, 0, 0]
        all_off = 0
        min_contact = 4
        tmax = 0.0
        get = s.getReal
        step = s.doStep
        for k in range(n):
            v = get(vr)
            flags = [v[j] <= 0.0 for j in range(4)]
            for j in range(4):
                off[j] += flags[j]
                r = v[4 + j] / (v[j] + v[4 + j])
                if r > tmax:
                    tmax = r
            c = 4 - sum(flags)
            all_off += c == 0
            if c < min_contact:
                min_contact = c
            step(currentCommunicationPoint=t_on + k * h, communicationStepSize=h)
        count = s.getInteger(self._counters)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        s.reset()
        values = [x / n for x in off] + [all_off / n, float(min_contact), tmax]
        return values, count, (wall, cpu)

    def run_flight(self, cfg: SweepConfig, sigma: float, alpha: float, beta: float):
        """One point of Mode.FLIGHT: the statistics cfg.stats[:-3] of the run,
        then the FLIGHT columns.

        The window is stepped in steps of cfg.sample s. After a step, with
        Δ_j the increase of airborne_time_j over it (the FMU's, exact to the
        tolerance: its events end the solver steps), all four wheels were
        off the road together for at least ΣΔ_j − 3h of it (each wheel is on
        the road h − Δ_j of the step, so all four flights overlap for at least
        h − Σ(h − Δ_j)); and they were if the four tire_load_j read 0 at its
        end. Either proves it (all_airborne = 1) and the rest of the run is
        one doStep. A step in which some wheel flew at most FLIGHT_MARGIN s
        cannot hold such an instant; a step that is neither is redone from
        its start (fmi2SetFMUstate) in FLIGHT_REFINE steps, FLIGHT_DEPTH
        times over at most. all_airborne = 0 when every step was cleared,
        -1 when some step stayed undecided."""
        names = list(cfg.stats[:-len(FLIGHT)])
        stats = self._vrs(names)
        watch = self._vrs([f"airborne_time_{c}" for c in CORNERS]
                          + [f"tire_load_{c}" for c in CORNERS])
        s = self.slave
        t_on = self.start_value("stats_t_start", cfg)
        t_stop = cfg.stop_time
        t0, c0 = time.perf_counter(), time.thread_time()
        self.start(cfg, sigma, alpha, beta)
        if t_on > 0:
            s.doStep(currentCommunicationPoint=0.0, communicationStepSize=t_on)
        scan = _FlightScan(s, watch, s.getReal(watch)[:4])
        found = scan.run(t_on, t_stop, cfg.sample, 0)
        if found is not None and found[0] < t_stop:
            s.doStep(currentCommunicationPoint=found[0],
                     communicationStepSize=t_stop - found[0])
        values = s.getReal(stats)
        count = s.getInteger(self._counters)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        s.reset()
        if found is not None:
            flight = [1.0, found[0], found[1]]
        else:
            flight = [-1.0 if scan.undecided else 0.0, math.nan,
                      math.nan if scan.undecided else cfg.sample]
        return values + flight, count, (wall, cpu)

    def close(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        try:
            self.slave.freeInstance()
        except Exception:
            pass


class _FlightScan:
    """The stepping of Runner.run_flight: ``run`` steps the instance from t0
    to t1 in steps of about h and returns (t, h) of the step that proved all
    four wheels off the road at once (t its end, where the instance then
    stands), or None (it stands at t1)."""

    def __init__(self, slave, watch, airborne):
        self.s, self.watch = slave, watch
        self.prev = list(airborne)
        self.undecided = False

    def run(self, t0, t1, h, depth):
        s = self.s
        n = max(1, int(round((t1 - t0) / h)))
        times = [t0 + (t1 - t0) * k / n for k in range(n)] + [t1]
        for k in range(n):
            t, dt = times[k], times[k + 1] - times[k]
            state = s.getFMUstate() if depth < FLIGHT_DEPTH else None
            try:
                prev = self.prev
                s.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
                v = s.getReal(self.watch)
                d = [v[j] - prev[j] for j in range(4)]
                if sum(d) - 3 * dt > FLIGHT_MARGIN or not any(v[4:]):
                    return times[k + 1], h
                self.prev = v[:4]
                if min(d) > FLIGHT_MARGIN:        # all four flew; together?
                    if state is None:
                        self.undecided = True
                        continue
                    s.setFMUstate(state)
                    self.prev = prev
                    found = self.run(t, times[k + 1], dt / FLIGHT_REFINE, depth + 1)
                    if found is not None:
                        return found
            finally:
                if state is not None:
                    s.freeFMUstate(state)
        return None


#: instance name -> the log of that Runner (see _capturing_callbacks)
_SINKS: dict = {}
#: the one callback struct of this process, made on first use
_CALLBACKS: list = []


def _capturing_callbacks(instance_name: str, sink: list):
    """fmi2CallbackFunctions whose logger appends "[STATUS] message" to the
    sink of the instance that logs (FMPy's native proxy formats the variadic
    arguments first). The proxy keeps one Python logger for the whole
    process, so there is one logger, alive as long as the process, and it
    routes each message by instance name: a Runner dropped or made later,
    in this thread or another, neither frees it nor takes another's messages."""
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy import calloc, free
    from ctypes import byref

    _SINKS[instance_name.encode("utf-8")] = sink
    if _CALLBACKS:
        return _CALLBACKS[0]

    labels = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]

    def logger(env, instance, status, category, message):
        log = _SINKS.get(instance)
        if log is None:
            return
        text = message.decode("utf-8", "replace") if message else ""
        log.append(f"[{labels[status] if 0 <= status < 6 else status}] {text}")
        del log[:-20]

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    try:
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(cb))
    except Exception:   # noqa: BLE001 - without the proxy the raw format string is logged
        pass
    _CALLBACKS.append(cb)
    return cb


def _runner(fmu, sha: str) -> Runner:
    key = (sha, threading.get_ident())
    r = _runners.get(key)
    if r is None:
        d = extracted(fmu, sha)
        r = Runner(d, instance_name=f"sweep{next(_runner_names)}")
        _runners[key] = r
    return r


def _drop_runner(sha: str):
    r = _runners.pop((sha, threading.get_ident()), None)
    if r is not None:
        r.close()


def run_chunk(fmu, sha: str, cfg: SweepConfig, points):
    """Run ``points`` [(sigma, alpha, beta), ...] and return one dict per point.

    ``fmu`` is the FMU's bytes (what the Dask client scatters to the workers)
    or a path to the .fmu; ``sha`` its SHA-256 (keys the extraction and the
    instances).  A point whose FMU call fails gets status "error" and a
    message; the instance is then rebuilt for the next point.  When the FMU
    cannot be loaded here at all, every point of the chunk gets status
    "error" and a message that starts with LOAD_FAILURE and says why.  A
    UserError (an override the FMU does not have) is raised: it stops the
    sweep.
    """
    import socket
    host = f"{socket.gethostname()}:{os.getpid()}"
    rows = []
    load_error = None
    for sigma, alpha, beta in points:
        row = {"sigma": float(sigma), "alpha": float(alpha), "beta": float(beta),
               "status": "error", "worker": host}
        try:
            if load_error is None:
                r = _runner(fmu, sha)
        except Exception as e:   # noqa: BLE001 - the reason goes into every row
            load_error = (f"{LOAD_FAILURE} (FMU folder {extract_root()}): "
                          f"{type(e).__name__}: {e}")
        if load_error is not None:
            row.update({n: float("nan") for n in cfg.stats}, message=load_error)
            rows.append(row)
            continue
        try:
            if cfg.mode is Mode.CONTACT:
                values, count, wall = r.run_contact(cfg, sigma, alpha, beta)
            elif cfg.mode is Mode.FLIGHT:
                values, count, wall = r.run_flight(cfg, sigma, alpha, beta)
            else:
                values, count, wall = r.run(cfg, sigma, alpha, beta)
            row.update(zip(cfg.stats, values))
            row.update(zip(COUNTERS, count))
            row["fmu_ms"] = wall[0] * 1e3
            row["fmu_cpu_ms"] = wall[1] * 1e3
            row["status"] = "ok"
            row["message"] = ""
        except UserError:
            raise
        except Exception as e:   # noqa: BLE001 - one bad point must not end the sweep
            log = " | ".join(r.messages[-3:])
            _drop_runner(sha)
            row.update({n: float("nan") for n in cfg.stats})
            row["message"] = f"{type(e).__name__}: {e}" + (f" | FMU log: {log}" if log else "")
        rows.append(row)
    return rows


def release():
    """Free every instance of this process (tests and serial mode)."""
    for key in list(_runners):
        _runners.pop(key).close()
