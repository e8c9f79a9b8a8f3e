"""What a sweep computes: the sweep's spec and the spec of one of its tasks."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from screening.errors import ParameterError, require_positive
from screening.particles.inflation.protocols import DEFAULT_PROTOCOL, PROTOCOLS

__all__ = ["SweepSpec", "TaskSpec", "SYSTEM_DEFAULTS", "pressure_range"]


@dataclass(frozen=True)
class TaskSpec:
    """One (pressure, sample) of a sweep: everything :func:`screening.pipelines.sweep.task.run_task`
    needs to pack, inflate and estimate κ.

    Attributes
    ----------
    n : int
        Disks in the packing.
    pressure : float
        Target pressure of the packing [kn units].
    sample : int
        Sample index at this pressure.
    seed : int
        Seed of the packing (the sweep's seed + ``sample``).
    method : str or None
        Relaxation method (None: the packing's default).
    force_tol : float
        Max |net contact force| per disk, packing and inflation.
    by : float
        Relative inflation of the central disk.
    protocol : str
        One of :data:`screening.particles.inflation.protocols.PROTOCOLS`.
    kn_wall : float or None
        Hertz stiffness of the wall (None: ``kn``).
    bootstrap : int
        Bootstrap replicates of the κ estimate.
    fe_check : bool
        FE cross-check in the κ estimate.
    """

    n: int
    pressure: float
    sample: int
    seed: int
    method: str | None
    force_tol: float
    by: float
    protocol: str
    kn_wall: float | None
    bootstrap: int
    fe_check: bool


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes.

    Attributes
    ----------
    n : int
        Disks per packing (>= 10).
    pressures : tuple of float
        Target pressures (> 0).
    samples : int
        Independent samples per pressure (>= 1).
    seed : int
        Seed of sample 0 (sample s uses seed + s).
    method : str or None
        Relaxation method of :mod:`screening.particles.packing` (None: its default).
    force_tol : float
        Max |net contact force| per disk, packing and inflation.
    by : float
        Relative inflation of the central disk.
    protocol : str
        Inflation protocol, one of :data:`screening.particles.inflation.protocols.PROTOCOLS`.
    kn_wall : float or None
        Hertz stiffness of the wall, packing and inflation (``None``: ``kn``).
    warm : bool
        Prepare the pressures of each sample along one decompression history: the
        packing at each pressure starts from the sample's packing at the next higher
        pressure (:class:`screening.particles.packing.params.PackParams` ``start``) instead of a fresh
        random configuration.  Samples stay independent (seed + s); the tasks of one
        sample then run in order, highest pressure first.
    bootstrap : int
        Bootstrap replicates of the κ estimate.
    fe_check : bool
        FE cross-check in the κ estimate.

    Raises
    ------
    ParameterError
        Naming the field (``n``, ``pressures``, ...) that is out of range.
    """

    n: int
    pressures: tuple
    samples: int = 1
    seed: int = 0
    method: str | None = None
    force_tol: float = 1e-6
    by: float = 0.25
    bootstrap: int = 200
    fe_check: bool = True
    protocol: str = DEFAULT_PROTOCOL
    kn_wall: float | None = None
    warm: bool = False

    def __post_init__(self):
        if isinstance(self.n, bool) or int(self.n) != self.n or self.n < 10:
            raise ParameterError("n", f"must be an integer >= 10, got {self.n!r}")
        if len(self.pressures) == 0:
            raise ParameterError("pressures", "give at least one pressure")
        for p in self.pressures:
            if not (isinstance(p, (int, float)) and math.isfinite(p) and p > 0):
                raise ParameterError("pressures", f"must all be finite and > 0, got {p!r}")
        if int(self.samples) != self.samples or self.samples < 1:
            raise ParameterError("samples", f"must be an integer >= 1, got {self.samples!r}")
        require_positive("force_tol", self.force_tol)
        if not 0 < self.by <= 1:
            raise ParameterError("by", f"must be in (0, 1], got {self.by!r}")
        if self.protocol not in PROTOCOLS:
            raise ParameterError("protocol", f"must be one of {list(PROTOCOLS)}, got {self.protocol!r}")
        if self.kn_wall is not None:
            require_positive("kn_wall", self.kn_wall)
        from screening.analysis.kappa import KappaOptions

        try:  # the estimator's own check, before any packing is made
            KappaOptions(bootstrap=self.bootstrap)
        except ParameterError as exc:
            raise ParameterError("bootstrap", exc.message) from None
        object.__setattr__(self, "pressures", tuple(sorted({float(p) for p in self.pressures},
                                                           reverse=True)))
        object.__setattr__(self, "n", int(self.n))

    def system(self) -> dict:
        """The settings that must agree between a folder and a rerun (``sweep.json``)."""
        d = asdict(self)
        for k in ("pressures", "samples"):
            d.pop(k)
        return d

    def tasks(self) -> list[tuple[float, int]]:
        """Every (pressure, sample), highest pressure first."""
        return [(p, s) for p in self.pressures for s in range(self.samples)]

    def task(self, pressure: float, sample: int) -> TaskSpec:
        """The spec of task (``pressure``, ``sample``): its seed is ``seed + sample``."""
        return TaskSpec(n=self.n, pressure=pressure, sample=int(sample), seed=int(self.seed) + int(sample),
                        method=self.method, force_tol=self.force_tol, by=self.by,
                        protocol=self.protocol, kn_wall=self.kn_wall, bootstrap=self.bootstrap,
                        fe_check=self.fe_check)


# settings added after the first sweeps: a folder that lacks one ran its default
SYSTEM_DEFAULTS = {"protocol": DEFAULT_PROTOCOL, "kn_wall": None, "warm": False}


def pressure_range(lo, hi, count) -> tuple[float, ...]:
    """``count`` pressures log-spaced from ``lo`` to ``hi`` (both > 0), 4 significant
    digits each.

    Raises
    ------
    ParameterError
        Naming ``lo``, ``hi``, ``lo/hi`` (not ``lo < hi``) or ``count``.
    """
    lo, hi = require_positive("lo", lo), require_positive("hi", hi)
    if not lo < hi:
        raise ParameterError("lo/hi", f"needs LO < HI, got {lo}, {hi}")
    if int(count) != count or count < 2:
        raise ParameterError("count", f"must be an integer >= 2, got {count!r}")
    return tuple(float(f"{p:.4g}") for p in np.geomspace(lo, hi, int(count)))
