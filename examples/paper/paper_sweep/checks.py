"""Checks of a sweep's configuration against the FMU, made in the client
before any point runs: a mistake stops the sweep with one clear message
instead of failing every point on the workers."""

from __future__ import annotations

import math
from pathlib import Path

from . import worker as W
from .config import Mode, SweepConfig
from .errors import ParameterError, UserError


def check_fmu(path):
    if not Path(path).is_file():
        raise UserError(f"{path} not found; build it with `cargo xtask bundle`")


def check(fmu_path, cfg: SweepConfig, points):
    """Raise a ParameterError for an override or swept value the FMU does not
    take: an unknown name, not a settable parameter, a swept one, the wrong
    type, outside the variable's [min, max], a statistic that is not a Real
    output, an empty statistics window; then initialize one instance with
    the overrides at the first point, so that the FMU's own checks (such as
    m_s > 0, or the tolerance) refuse it here, with its message."""
    from fmpy import read_model_description
    check_fmu(fmu_path)
    md = read_model_description(str(fmu_path))
    v = {x.name: x for x in md.modelVariables}
    for n, value in cfg.overrides.items():
        if n not in v:
            raise ParameterError(f"--set {n}: the FMU has no variable named {n!r}")
        if v[n].causality != "parameter" or v[n].variability not in ("fixed", "tunable"):
            raise ParameterError(f"--set {n}: {n} is not a settable parameter ({v[n].causality})")
        if n in W.SWEPT:
            raise ParameterError(f"--set {n}: {n} is swept; use the grid options")
        _check_value(f"--set {n}", v[n], value)
    for n, option in zip(W.SWEPT, ("--sigma", "--alpha", "--beta")):
        for value in sorted({p[W.SWEPT.index(n)] for p in points}):
            _check_value(f"{option} {value:g}", v[n], value)
    if cfg.mode in (Mode.STATS, Mode.FLIGHT):
        outputs = cfg.stats
        if cfg.mode is Mode.FLIGHT:
            if list(cfg.stats[-len(W.FLIGHT):]) != W.FLIGHT:
                raise UserError(f"a flight check's statistics must end with {W.FLIGHT}")
            outputs = cfg.stats[:-len(W.FLIGHT)]
            if int(cfg.overrides.get("tire_contact", v["tire_contact"].start)) != 1:
                raise ParameterError("--all-airborne: the wheels leave the road only with "
                                     "--set tire_contact=1")
            if not 0 < cfg.sample <= cfg.stop_time:
                raise ParameterError(f"--all-airborne {cfg.sample:g}: the sampling step must "
                                     f"be > 0 s and at most --stop-time")
        for n in outputs:
            if n not in v or v[n].causality != "output" or v[n].type != "Real":
                raise ParameterError(f"--stats {n}: not a Real output of the FMU")
    if not cfg.stop_time > 0:
        raise ParameterError(f"--stop-time {cfg.stop_time:g}: must be > 0")
    t_on = cfg.start_value("stats_t_start", float(v["stats_t_start"].start))
    if not t_on < cfg.stop_time:
        raise ParameterError(f"stats_t_start = {t_on:g} s is not before --stop-time "
                             f"{cfg.stop_time:g} s: the statistics window would be empty")
    if points:
        _check_initialization(fmu_path, cfg, points[0])


def _check_value(what, var, value):
    if var.type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{what}: {var.name} is a Real, not {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{what}: {var.name} must be finite")
    elif var.type in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise ParameterError(f"{what}: {var.name} is an Integer, not {value!r}")
    elif var.type == "Boolean":
        if not isinstance(value, bool):
            raise ParameterError(f"{what}: {var.name} is a Boolean (true or false), not {value!r}")
        return
    lo = float(var.min) if var.min is not None else -math.inf
    hi = float(var.max) if var.max is not None else math.inf
    if not lo <= float(value) <= hi:
        unit = getattr(var, "unit", None)
        unit = f" {unit}" if unit and unit != "1" else ""
        rng = (f">= {lo:g}" if hi == math.inf else f"<= {hi:g}" if lo == -math.inf
               else f"in [{lo:g}, {hi:g}]")
        raise ParameterError(f"{what}: {var.name} = {float(value):g}{unit} is out of range: "
                             f"it must be {rng}{unit}")


def _check_initialization(fmu_path, cfg: SweepConfig, point):
    data = Path(fmu_path).read_bytes()
    sha = W.fmu_digest(data)
    try:
        runner = W.Runner(W.extracted(data, sha), "check")
    except Exception as e:   # noqa: BLE001 - this process cannot load the FMU
        raise UserError(f"cannot load the FMU in this process (FMU folder {W.extract_root()}): "
                        f"{type(e).__name__}: {e}") from None
    try:
        runner.check(cfg, *point)
    except UserError:
        raise
    except Exception as e:   # noqa: BLE001 - the FMU refused the configuration
        log = " | ".join(m.split("] ", 1)[-1] for m in runner.messages
                         if m.startswith(("[ERROR]", "[FATAL]")))
        raise ParameterError(f"the FMU refuses this configuration: {log or e}") from None
    finally:
        runner.close()
