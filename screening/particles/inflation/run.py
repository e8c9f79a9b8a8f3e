"""The records an inflation passes between its steps.

:class:`Source` is the finished packing it starts from, :class:`Checkpoint` writes
``inflation_state.npz``, and :class:`InflationRun` is the context every protocol
receives instead of a long list of parameters.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from screening import runfolder
from screening.particles.container import Container
from screening.particles.engine import Disks
from screening.particles.inflation.params import CENTRAL, InflateParams
from screening.particles.packing.files import finished_run, load_packing
from screening.particles.packing.params import PackParams
from screening.particles.tally import RunTally

__all__ = ["Checkpoint", "InflationRun", "Source", "finished_packing"]


def finished_packing(folder: Path, name: str) -> tuple[dict, PackParams]:
    """``run.json`` of the finished packing in ``folder`` and its resolved parameters,
    or a :class:`ParameterError` on ``name`` if there is none."""
    run = finished_run(folder, name, missing="; run 'screening pack --out DIR' first",
                       unfinished="; rerun 'screening pack'")
    return run, PackParams(**run["parameters"]).resolved()


@dataclass(frozen=True, eq=False)
class Source:
    """The finished packing an inflation (or :func:`relax_state`) starts from.

    Attributes
    ----------
    folder : Path
    params : PackParams
        Its resolved parameters (kn, the FIRE method, the force tolerance).
    arrays : dict
        ``packing.npz`` (:func:`screening.particles.packing.files.load_packing`).
    """

    folder: Path
    params: PackParams
    arrays: dict

    @classmethod
    def load(cls, folder: Path, params: PackParams) -> "Source":
        return cls(folder, params, load_packing(folder))

    def disks(self, x, radius=None) -> Disks:
        """The packing's disks at positions ``x`` (with radii ``radius``, default its own)."""
        d = self.arrays
        return Disks(d["ids"], d["types"], d["radius"] if radius is None else radius, x)

    def container(self, r_c: float, kn_wall: float) -> Container:
        """The packing's wall and ``kn``, with central radius ``r_c`` and wall stiffness ``kn_wall``."""
        return Container(float(self.arrays["r_out"]), r_c, self.params.kn, kn_wall)


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """Writes the state of an unfinished inflation (``inflation_state.npz``, atomically).

    Every checkpoint holds the reference positions, the tally so far (the wall time of
    this call added) and the protocol's own arrays.
    """

    path: Path
    identity: dict
    x_before: object
    tally: RunTally
    t0: float

    def save(self, **arrays) -> None:
        runfolder.save_state(self.path, self.identity, x_before=self.x_before,
                             force_evaluations=self.tally.evaluations, iterations=self.tally.iterations,
                             wall_time_s=self.tally.wall_s + time.perf_counter() - self.t0, **arrays)


@dataclass(frozen=True, eq=False)
class InflationRun:
    """Everything a protocol needs to run an inflation.

    Attributes
    ----------
    source : Source
    params : InflateParams
        Validated.
    container : Container
        Before the inflation: the packing's central disk, the inflation's wall stiffness.
    force_tol : float
        Of every relaxation (force units).
    tally : RunTally
        The whole inflation's cost (resumed calls included).
    checkpoint : Checkpoint
    progress : callable or None
    radius_after : (N,) array
        Disk radii after the inflation (length units): the packing's, or rescaled by
        the distributed source.
    """

    source: Source
    params: InflateParams
    container: Container
    force_tol: float
    tally: RunTally
    checkpoint: Checkpoint
    progress: Callable[[str], None] | None
    radius_after: np.ndarray

    @property
    def by(self) -> float:
        """Relative growth of the central-disk radius (0 for the distributed source)."""
        return self.params.by if self.params.growth == CENTRAL else 0.0

    @property
    def r_c_after(self) -> float:
        """Central-disk radius after the inflation (length units)."""
        return self.container.r_c * (1.0 + self.by)

    def disks(self, x) -> Disks:
        """The disks after the inflation, at positions ``x``."""
        return self.source.disks(x, self.radius_after)
