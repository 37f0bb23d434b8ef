#!/usr/bin/env python3
"""Road -> FullCar co-simulation with FMPy: two FMU2Slave instances stepped in a Python loop.

At each communication point t_k the loop reads Road's z_fl .. z_rr, sets
FullCar's road_in_fl .. road_in_rr (road_mode = 0), then steps both FMUs over
[t_k, t_k + h] (zero-order-hold Jacobi coupling). Writes <name>.csv and
<name>.png into the output folder.

  .venv/bin/python examples/cosim/fmpy_loop.py [OUT_DIR] [--road square|bump|random]
      [--set NAME=VALUE ...] [--step H] [--stop T] [--name STEM]
  .venv/bin/python examples/cosim/fmpy_loop.py --standalone ...
      FullCar alone with its internal square wave (road_mode = 1), for comparison
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import common as C  # noqa: E402

# Parameters that Road and FullCar share (same names, meanings, defaults).
SQUARE_PARAMS = ("road_h", "road_f", "road_alpha", "road_beta")


class Slave:
    """An FMU2Slave with parameters set by name, in their declared types."""

    def __init__(self, fmu: Path, instance: str, workdir: str):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave

        self.fmu = fmu
        md = C.model_description(fmu)
        unzipped = extract(str(fmu), str(Path(workdir) / instance))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=instance)
        self.slave.instantiate()

    def vrs(self, names):
        return [C.value_reference(self.fmu, n) for n in names]

    def set_params(self, params: dict):
        for name, value in C.typed_params(self.fmu, params).items():
            vr = [C.value_reference(self.fmu, name)]
            t = C.variable(self.fmu, name).type
            if t == "Real":
                self.slave.setReal(vr, [value])
            elif t in ("Integer", "Enumeration"):
                self.slave.setInteger(vr, [value])
            elif t == "Boolean":
                self.slave.setBoolean(vr, [value])
            else:
                self.slave.setString(vr, [value])

    def verify_params(self, params: dict):
        """Read the parameters back (allowed from initialization mode on)."""
        for name, value in C.typed_params(self.fmu, params).items():
            vr = [C.value_reference(self.fmu, name)]
            t = C.variable(self.fmu, name).type
            got = {"Real": self.slave.getReal, "Boolean": self.slave.getBoolean,
                   "String": self.slave.getString}.get(t, self.slave.getInteger)(vr)[0]
            if got != value:
                raise C.CosimError(f"{self.fmu.name}: {name} set to {value!r}, reads {got!r}")

    def initialize(self, exp: C.Experiment, params: dict):
        self.slave.setupExperiment(tolerance=exp.tolerance, startTime=exp.start,
                                   stopTime=exp.stop)
        self.set_params(params)
        self.slave.enterInitializationMode()
        self.verify_params(params)
        self.slave.exitInitializationMode()

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def run(exp: C.Experiment) -> "C.np.ndarray":
    """The coupled run; rows: t_k, Road's z_* read at t_k, FullCar's outputs at t_k."""
    work = tempfile.mkdtemp(prefix="cosim_fmpy_")
    try:
        road = Slave(C.ROAD_FMU, C.ROAD, work)
        car = Slave(C.FULLCAR_FMU, C.CAR, work)
        road.initialize(exp, exp.road)
        car.initialize(exp, exp.car)
        z_vr, in_vr, out_vr = road.vrs(C.ROAD_OUTPUTS), car.vrs(C.CAR_INPUTS), car.vrs(exp.outputs)
        data = C.new_table(exp)
        h = exp.step
        for k, t in enumerate(data[:, 0]):
            z = road.slave.getReal(z_vr)
            car.slave.setReal(in_vr, z)
            data[k, 1:5] = z
            data[k, 5:] = car.slave.getReal(out_vr)
            if k == exp.n_steps:
                break
            # FMPy raises FMICallException on any status above fmi2Warning
            road.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            car.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        road.close()
        car.close()
        return C.check_table(data, "fmpy_loop", exp)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_standalone(exp: C.Experiment) -> "C.np.ndarray":
    """FullCar alone with its internal square wave (road_mode = 1), the Road's
    square-wave parameters passed to it; sampled on the same grid. The road
    columns hold FullCar's own applied road road_fl .. road_rr."""
    if exp.road.get("road_kind", 0) != 0:
        raise C.CosimError("the standalone run exists for the square wave only")
    params = {k: v for k, v in exp.car.items() if k != "road_mode"}
    params["road_mode"] = 1
    params.update({k: v for k, v in exp.road.items() if k in SQUARE_PARAMS})
    work = tempfile.mkdtemp(prefix="cosim_fmpy_")
    try:
        car = Slave(C.FULLCAR_FMU, C.CAR, work)
        car.initialize(exp, params)
        road_vr, out_vr = car.vrs(C.CAR_ROAD), car.vrs(exp.outputs)
        data = C.new_table(exp)
        for k, t in enumerate(data[:, 0]):
            data[k, 1:5] = car.slave.getReal(road_vr)
            data[k, 5:] = car.slave.getReal(out_vr)
            if k == exp.n_steps:
                break
            car.slave.doStep(currentCommunicationPoint=t, communicationStepSize=exp.step)
        car.close()
        return C.check_table(data, "fmpy standalone", exp)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--standalone" in argv:
        argv.remove("--standalone")
        if not any(a == "--name" or a.startswith("--name=") for a in argv):
            argv += ["--name", "standalone"]
        sys.exit(C.main("fmpy_loop", __doc__, run_standalone, argv))
    sys.exit(C.main("fmpy_loop", __doc__, run, argv))
