#!/usr/bin/env python3
"""Road -> FullCar co-simulation with ecos (ecospy): structure built in Python.

Both FMUs, the four connections road::z_j -> car::road_in_j and one parameter
set (car::road_mode = 0 plus the Road parameters of the chosen case) are
given to ecos's fixed-step algorithm (zero-order-hold Jacobi). A listener
records the outputs after every step. Writes <name>.csv and <name>.png.

  .venv/bin/python examples/cosim/ecos_run.py [OUT_DIR] [--road square|bump|random]
      [--set NAME=VALUE ...] [--step H] [--stop T] [--name STEM]

ecos quirks handled here: variables are "instance::name"; the FMI type of a
parameter follows the Python type (int -> Integer, float -> Real), so values
are converted to the declared types first; unknown names in a parameter set
are ignored (a warning at most), so every parameter is read back after
initialization; its time accumulates t += h, so the communication points
drift from k h by round-off (checked to stay below 1e-9 s); a step an FMU
refuses (fmi2Discard, fmi2Error) is only logged and ecos goes on stepping, so
ecos's log is captured at debug level and any such status, or an error
message, fails the run. ecospy needs
Debian's libtbb12 (tools/setup_venv.sh installs it). ecos passes no
tolerance to FullCar (it runs at its default 1e-6); another --tolerance is
refused.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import common as C  # noqa: E402

PARAMETER_SET = "experiment"
FAILED = re.compile(r"\b(fmi2Discard|fmi2Error|fmi2Fatal)\b|\[(error|critical)\]")
SHOWN = re.compile(r"\[(warning|error|critical)\]|\b(fmi2Warning|fmi2Discard|fmi2Error|fmi2Fatal)\b")


def import_ecospy():
    try:
        import ecospy
    except OSError as e:  # the bundled libecosc.so did not load
        raise C.CosimError(f"ecospy's native library does not load ({e}); it needs "
                           "Debian's libtbb12: run tools/setup_venv.sh (apt-get install "
                           "libtbb12)") from None
    return ecospy


def run(exp: C.Experiment) -> "C.np.ndarray":
    log: list = []
    data, error = None, None
    try:
        with C.captured_stdout(log):
            data = _run(exp)
    except Exception as e:  # noqa: BLE001 - reported below, with ecos's log
        error = e
    shown = [line for line in log if SHOWN.search(line)]
    for line in shown[:10]:
        print(line, file=sys.stderr)
    if len(shown) > 10:
        print(f"... and {len(shown) - 10} more such lines from ecos", file=sys.stderr)
    failures = [line for line in log if FAILED.search(line)]
    if failures:
        raise C.CosimError(f"ecos: {len(failures)} failed FMU calls or errors, the first:\n"
                           + "\n".join(failures[:3])) from error
    if error is not None:
        raise error
    return data


def _run(exp: C.Experiment) -> "C.np.ndarray":
    import_ecospy()
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure, SimulationListener

    if exp.tolerance != C.TOLERANCE:
        raise C.CosimError("ecos sets no tolerance: FullCar runs at its default "
                           f"{C.TOLERANCE:g}, not {exp.tolerance:g}")
    EcosLib.set_log_level("debug")  # FMU statuses are logged at debug
    fmu = {C.ROAD: C.ROAD_FMU, C.CAR: C.FULLCAR_FMU}
    params = {}
    for inst, values in ((C.ROAD, exp.road), (C.CAR, exp.car)):
        for name, value in C.typed_params(fmu[inst], values).items():
            params[f"{inst}::{name}"] = value

    # EcosSimulationStructure raises on a failed add_model; the connection
    # calls return nothing (a bad name shows up in the checks below).
    with EcosSimulationStructure() as ss:
        ss.add_model(C.ROAD, str(fmu[C.ROAD]))
        ss.add_model(C.CAR, str(fmu[C.CAR]))
        for z, road_in in C.CONNECTIONS:
            ss.make_real_connection(f"{C.ROAD}::{z}", f"{C.CAR}::{road_in}")
        C.check(ss.add_parameter_set(PARAMETER_SET, params), "adding the parameter set",
                EcosLib.get_last_error)
        sim = EcosSimulation(structure=ss, step_size=exp.step)
    try:
        C.check(sim.init(exp.start, PARAMETER_SET), "ecos init", EcosLib.get_last_error)
        # read back: ecos ignores names it does not know
        getters = {bool: sim.get_bool, int: sim.get_integer, float: sim.get_real,
                   str: sim.get_string}
        for ident, value in params.items():
            got = getters[type(value)](ident)
            C.check(got == value, ident, f"set to {value!r}, reads {got!r}")

        road_ids = [f"{C.ROAD}::{z}" for z in C.ROAD_OUTPUTS]
        car_ids = [f"{C.CAR}::{name}" for name in exp.outputs]
        data = C.new_table(exp)
        times = [sim.get_time()]

        def record(k):
            data[k, 1:5] = [sim.get_real(i) for i in road_ids]
            data[k, 5:] = [sim.get_real(i) for i in car_ids]
            # the road heights that FullCar holds over the next step
            fed = [sim.get_real(f"{C.CAR}::{i}") for i in C.CAR_INPUTS]
            if k < exp.n_steps and fed != list(data[k, 1:5]):
                raise C.CosimError(f"step {k}: car::road_in_* = {fed}, road::z_* = "
                                   f"{list(data[k, 1:5])}")

        class Recorder(SimulationListener):
            k = 0
            error = None

            def post(self, info):
                try:
                    self.k += 1
                    times.append(info.time)
                    record(self.k)
                except Exception as e:  # noqa: BLE001 - re-raised after the step
                    self.error = self.error or e

        rec = Recorder()
        record(0)
        sim.add_listener("recorder", rec)
        t_end = sim.step(exp.n_steps)
        if rec.error is not None:
            raise rec.error
        C.check(rec.k == exp.n_steps, "ecos step", f"{rec.k} of {exp.n_steps} steps ran")
        drift = max(abs(t - tk) for t, tk in zip(times, data[:, 0]))
        C.check(drift < 1e-9 and abs(t_end - exp.stop) < 1e-9, "ecos time",
                f"communication points drift by {drift:g} s from k h")
        sim.terminate()
    finally:
        sim.free()
    return C.check_table(data, "ecos_run", exp)


if __name__ == "__main__":
    sys.exit(C.main("ecos_run", __doc__, run))
