"""The configuration every point of a sweep is run with, and how a sweep is
executed (where, in what chunks).  ``SweepConfig`` is what ``sweep.json``
records: results made with another one are refused on resume."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace

from . import STATS


class Mode(enum.Enum):
    """What one point computes."""

    STATS = "stats"
    """One fmi2DoStep over the whole run, then the FMU's statistics."""
    CONTACT = "contact"
    """fmi2DoStep every ``sample`` s over the statistics window, tire forces
    checked against the static wheel loads (worker.CONTACT outputs)."""
    FLIGHT = "flight"
    """The statistics of STATS, and whether all four wheels are off the road
    at once at some instant of the window (worker.FLIGHT outputs, the last
    columns): fmi2DoStep every ``sample`` s until that is proved, refined
    where a step cannot tell (needs tire_contact = 1)."""


@dataclass(frozen=True)
class SweepConfig:
    """Solver tolerance, run length, parameter overrides, collected outputs."""

    tolerance: float = 1e-6
    stop_time: float = 20.0
    overrides: dict = field(default_factory=dict)
    """NAME -> value (float, int or bool), set on every point."""
    stats: tuple = tuple(STATS)
    """The outputs written to results.csv, in this order."""
    mode: Mode = Mode.STATS
    sample: float = 1e-3
    """Sampling step of Mode.CONTACT and Mode.FLIGHT in s."""
    fmu_sha256: str = ""
    """Digest of the FMU the results were made with (set by the engine)."""

    def __post_init__(self):
        object.__setattr__(self, "tolerance", float(self.tolerance))
        object.__setattr__(self, "stop_time", float(self.stop_time))
        object.__setattr__(self, "overrides", dict(self.overrides))
        object.__setattr__(self, "stats", tuple(self.stats))
        object.__setattr__(self, "mode", Mode(self.mode))

    def with_fmu(self, sha256: str) -> SweepConfig:
        return replace(self, fmu_sha256=sha256)

    def start_value(self, name: str, default: float) -> float:
        """The override of ``name`` if there is one, else ``default``."""
        return float(self.overrides.get(name, default))

    def to_json(self) -> dict:
        """The record of sweep.json (the keys of the earlier dict format, so
        folders written before this class existed still resume)."""
        d = {"tolerance": self.tolerance, "stop_time": self.stop_time,
             "overrides": dict(self.overrides), "stats": list(self.stats)}
        if self.mode is not Mode.STATS:
            d.update(mode=self.mode.value, sample=self.sample)
        if self.fmu_sha256:
            d["fmu_sha256"] = self.fmu_sha256
        return d

    @classmethod
    def from_json(cls, d: dict) -> SweepConfig:
        return cls(tolerance=d["tolerance"], stop_time=d["stop_time"],
                   overrides=d.get("overrides", {}), stats=d["stats"],
                   mode=Mode(d.get("mode", Mode.STATS.value)), sample=d.get("sample", 1e-3),
                   fmu_sha256=d.get("fmu_sha256", ""))


@dataclass(frozen=True)
class Execution:
    """Where and how the points run; none of it changes a result."""

    scheduler: str | None = None
    """Address of a running Dask scheduler, used as it is; None: a LocalCluster."""
    workers: int | None = None
    """LocalCluster workers (default: one per core)."""
    chunk: int | None = None
    """Points per Dask task (default: engine.auto_chunk)."""
    serial: bool = False
    """No Dask: run in this process."""
    fresh: bool = False
    """Discard the results already in the output folder."""
    quiet: bool = False
    """No progress bar."""
