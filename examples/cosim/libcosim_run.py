#!/usr/bin/env python3
"""Road -> FullCar co-simulation with libcosim (libcosimpy), system from OspSystemStructure.xml.

The system structure file next to this script holds both FMUs, the four
connections z_j -> road_in_j, FullCar's road_mode = 0 and the 1 ms base step
(libcosim's fixed-step algorithm: zero-order-hold Jacobi). Road parameters of
the chosen case are applied as initial values by value reference; a time-series
observer records the outputs. Writes <name>.csv and <name>.png.

  .venv/bin/python examples/cosim/libcosim_run.py [OUT_DIR] [--road square|bump|random]
      [--set NAME=VALUE ...] [--step H] [--stop T] [--name STEM]

libcosimpy reports failures as False (not exceptions): every call is checked.
libcosim passes no tolerance to fmi2SetupExperiment, so FullCar runs at the
tolerance of its DefaultExperiment (1e-6); another --tolerance is refused.
libcosim's FMI Library logs one spurious error per FMU load, "Start attribute
is required ..." about the independent variable `time` (which must not have a
start); that message, checked to point at `time`, is dropped, and any other
error or fatal message from libcosim fails the run.
"""

from __future__ import annotations

import re
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import common as C  # noqa: E402

NS = {"osp": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
NANO = 1_000_000_000
SPURIOUS = "Start attribute is required for this causality, variability and initial combination"


def to_ns(seconds: float) -> int:
    return int(round(seconds * NANO))


# ---------------------------------------------------------------------------
# libcosim's log (written to the process's stdout from C, captured by
# common.captured_stdout): one known spurious error, the rest are real.
# ---------------------------------------------------------------------------

def time_variable_lines(fmu: Path) -> set:
    """Line numbers of modelDescription.xml inside the ScalarVariable `time`
    (the parser reports the line of its <Real> child)."""
    with zipfile.ZipFile(fmu) as z:
        text = z.read("modelDescription.xml").decode("utf-8")
    lines, inside = set(), False
    for i, line in enumerate(text.splitlines(), 1):
        if "<ScalarVariable" in line and 'name="time"' in line:
            inside = True
        if inside:
            lines.add(i)
            if "</ScalarVariable>" in line or line.rstrip().endswith("/>") and "<ScalarVariable" in line:
                inside = False
    return lines


def sort_log(lines: list, fmus) -> tuple[list, list]:
    """(messages to show, real errors). The spurious FMI Library error is
    dropped only where the parser's preceding 'Line:N' points at `time`."""
    time_lines = set().union(*(time_variable_lines(f) for f in fmus))
    shown, errors = [], []
    last_line = None
    for line in lines:
        m = re.search(r"\[Line:(\d+)\] Detected during parsing", line)
        if m:
            last_line = int(m.group(1))
            continue
        if SPURIOUS in line and last_line in time_lines:
            last_line = None
            continue
        level = re.search(r"\]\s+\[(trace|debug|info|warning|error|fatal)\]", line)
        if level and level.group(1) in ("error", "fatal"):
            errors.append(line)
        if level is None or level.group(1) in ("warning", "error", "fatal"):
            shown.append(line)
    return shown, errors


# ---------------------------------------------------------------------------
# the system structure file
# ---------------------------------------------------------------------------

def system_structure(osp: Path, step: float, workdir: Path) -> tuple[Path, dict]:
    """The system structure file to load and {instance: FMU path}. When the
    step differs from the file's BaseStepSize, a copy with the new step (and
    absolute sources) is written to workdir."""
    tree = ET.parse(osp)
    root = tree.getroot()
    sims = {s.get("name"): (osp.parent / s.get("source")).resolve()
            for s in root.iterfind("osp:Simulators/osp:Simulator", NS)}
    for name in (C.ROAD, C.CAR):
        if name not in sims:
            raise C.CosimError(f"{osp.name}: no simulator named {name!r}")
    base = root.find("osp:BaseStepSize", NS)
    if base is None:
        raise C.CosimError(f"{osp.name}: no BaseStepSize")
    if abs(float(base.text) - step) <= 1e-15:
        return osp, sims
    base.text = repr(step)
    for s in root.iterfind("osp:Simulators/osp:Simulator", NS):
        s.set("source", sims[s.get("name")].as_uri())
        if s.get("stepSize") is not None:
            s.set("stepSize", repr(step))
    ET.register_namespace("", NS["osp"])
    copy = workdir / "OspSystemStructure.xml"
    tree.write(copy, encoding="utf-8", xml_declaration=True)
    return copy, sims


# ---------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------

def run(exp: C.Experiment, osp: Path = C.OSP_FILE) -> "C.np.ndarray":
    from libcosimpy.CosimEnums import CosimErrorCode, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    if exp.tolerance != C.TOLERANCE:
        raise C.CosimError("libcosim sets no tolerance: FullCar runs at its default "
                           f"{C.TOLERANCE:g}, not {exp.tolerance:g}")
    if exp.start != 0.0:
        raise C.CosimError("the system structure file starts at t = 0")
    h_ns, n = to_ns(exp.step), exp.n_steps
    if to_ns(exp.start + n * exp.step) != n * h_ns:
        raise C.CosimError(f"step {exp.step!r} s is not a whole number of nanoseconds")
    log: list = []
    with tempfile.TemporaryDirectory(prefix="cosim_libcosim_") as work:
        path, fmus = system_structure(osp, exp.step, Path(work))
        try:
            with C.captured_stdout(log):
                log_output_level(CosimLogLevel.DEBUG)  # DEBUG: the parser's line numbers
                data = _simulate(exp, path, h_ns, n, CosimExecution, CosimObserver,
                                 CosimVariableType, CosimErrorCode, get_last_error_message)
        finally:
            shown, errors = sort_log(log, fmus.values())
            for line in shown:
                print(line, file=sys.stderr)
    if errors:
        raise C.CosimError("libcosim logged errors:\n" + "\n".join(errors))
    return C.check_table(data, "libcosim_run", exp)


def _simulate(exp, path, h_ns, n, CosimExecution, CosimObserver, CosimVariableType,
              CosimErrorCode, last_error):
    try:
        exe = CosimExecution.from_osp_config_file(str(path))
    except AssertionError as e:  # how libcosimpy reports a failed load
        raise C.CosimError(str(e)) from None
    C.check(exe is not None, f"loading {path.name}", last_error)
    idx = {}
    for name in (C.ROAD, C.CAR):
        idx[name] = exe.slave_index_from_instance_name(name)
        C.check(idx[name] is not None, f"finding simulator {name!r}")
    fmu = {C.ROAD: C.ROAD_FMU, C.CAR: C.FULLCAR_FMU}
    setters = {"Real": exe.real_initial_value, "Integer": exe.integer_initial_value,
               "Enumeration": exe.integer_initial_value, "Boolean": exe.boolean_initial_value,
               "String": exe.string_initial_value}
    getters = {"Real": "last_real_values", "Integer": "last_integer_values",
               "Enumeration": "last_integer_values", "Boolean": "last_boolean_values",
               "String": "last_string_values"}
    params = {C.ROAD: exp.road, C.CAR: exp.car}
    for inst, values in params.items():
        for name, value in C.typed_params(fmu[inst], values).items():
            v = C.variable(fmu[inst], name)
            C.check(setters[v.type](idx[inst], int(v.valueReference), value),
                    f"setting {inst}.{name} = {value!r}", last_error)

    # the default time-series observer keeps a limited number of samples
    series = CosimObserver.create_time_series(buffer_size=n + 1)
    C.check(exe.add_observer(series), "adding the time-series observer", last_error)
    last = CosimObserver.create_last_value()
    C.check(exe.add_observer(last), "adding the last-value observer", last_error)
    columns = [(C.ROAD, fmu[C.ROAD], name) for name in C.ROAD_OUTPUTS] + \
              [(C.CAR, fmu[C.CAR], name) for name in exp.outputs]
    for inst, f, name in columns:
        C.check(series.start_time_series(idx[inst], C.value_reference(f, name),
                                         CosimVariableType.REAL),
                f"observing {inst}.{name}", last_error)

    C.check(exe.simulate_until(n * h_ns), f"simulate_until {n * h_ns} ns",
            last_error)
    status = exe.status()
    C.check(CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS
            and status.current_time == n * h_ns,
            "the run", lambda: f"status {status}: {last_error()}")

    # parameters as the FMUs hold them at the end (a name libcosim did not
    # apply shows up here)
    for inst, values in params.items():
        for name, value in C.typed_params(fmu[inst], values).items():
            v = C.variable(fmu[inst], name)
            got = getattr(last, getters[v.type])(idx[inst], [int(v.valueReference)])[0]
            if isinstance(got, bytes):
                got = got.decode()
            C.check(got == value, f"{inst}.{name}", f"set to {value!r}, reads {got!r}")

    data = C.new_table(exp)
    for col, (inst, f, name) in enumerate(columns, start=1):
        times, values = samples(series, idx[inst], C.value_reference(f, name), n + 1)
        C.check(times == [k * h_ns for k in range(n + 1)],
                f"time series of {inst}.{name}", "sample times are not k h")
        data[:, col] = values
    return data


def samples(series, slave: int, vr: int, count: int):
    """All `count` samples (steps 0 .. count - 1) of one time series.
    libcosimpy trims its result by counting step numbers equal to 0, which
    also drops one real sample; read in chunks and check the step numbers."""
    times, values = [], []
    while len(values) < count:
        k = len(values)
        t, steps, v = series.time_series_real_samples(slave, vr, from_step=k,
                                                      sample_count=min(count - k, 8192) + 1)
        C.check(len(v) > 0 and list(steps) == list(range(k, k + len(v))),
                f"reading samples from step {k}", f"got steps {list(steps)[:3]} ...")
        times += list(t)
        values += list(v)
    return times[:count], values[:count]


if __name__ == "__main__":
    sys.exit(C.main("libcosim_run", __doc__, run))
