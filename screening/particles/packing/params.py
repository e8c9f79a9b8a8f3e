"""Parameters of one packing run, the disk sizes and the container defaults.

How the pressure is reached (:mod:`screening.particles.packing.driver`).  The wall and
the central disk stay fixed; the disk radii are scaled by ``s`` (the ratio 0.45 : 0.65
is kept; ``radius_scale`` is reported and stays within ~1 % of 1 at the paper's
density).  Start from a random, overlap-free configuration (random sequential addition
at φ = 0.4), compress in a few unjammed steps to the φ that the Hertz scaling
``P ≈ 0.2 kn (φ − 0.84)^{3/2}`` predicts, then search ``s``
(:mod:`screening.particles.packing.search`).  Each stage relaxes to a loose force
tolerance; the last ones to the requested tolerance.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError, require_positive
from screening.particles.container import Container
from screening.particles.lammps import input as li
from screening.particles.packing.files import finished_run

# FIRE's metric in prepare="pressure": the disks' own masses, or the diagonal (Jacobi)
# preconditioner of screening/pfire (each disk's mass its diagonal contact stiffness)
PRECONDITION = ("none", "jacobi")

__all__ = ["COMPRESS_FIRST", "FIRST_FACTOR", "PHI_START", "PRECONDITION", "PREPARE", "PackParams", "RAMP_PHI", "R_LARGE",
           "R_SMALL", "SEARCH_TOL", "default_r_c", "default_r_out", "start_run"]

R_SMALL, R_LARGE = 0.45, 0.65
PHI_START = 0.4   # random sequential addition is quick well below its limit φ ≈ 0.547
RAMP_PHI = (0.55, 0.7, 0.8)  # unjammed intermediate densities of the initial compression
# relative force tolerance (of P d̄) of a search stage: 10x looser far from the target
# or 10x tighter near it both cost more evaluations (docs/particles.md)
SEARCH_TOL = 1e-3
# the first jammed state is made at this multiple of the target, then decompressed
FIRST_FACTOR = 20.0
PREPARE = ("search", "compress", "pressure")
# prepare="compress": the first jammed state at this fraction of the target
COMPRESS_FIRST = 0.5


def default_r_out(n: int) -> float:
    """The paper's density: ``172 √(N / 80 000)`` (length units)."""
    return 172.0 * math.sqrt(n / 80000.0)


def default_r_c(r_out: float) -> float:
    """Default central-disk radius: 5, or ``r_out / 4`` for small containers.

    5 ≈ 8 mean disk radii: large enough that the inflation is a smooth boundary
    displacement for the surrounding disks, small against ``r_out = 172`` so the
    response is measured over a decade and a half of radii (and ``r_in = 5`` is the
    value the resonance example of docs/physics.md uses).
    """
    return min(5.0, r_out / 4.0)


@dataclass(frozen=True)
class PackParams:
    """Parameters of one packing run (all lengths in disk-radius units of the paper).

    Attributes
    ----------
    n : int
        Number of disks (>= 10); half small, half large (a random half, from the seed).
    pressure : float
        Target virial pressure (force / length), see :mod:`screening.particles.contacts`.
    seed : int
        Seed of the initial random configuration and of the size assignment.
    r_out : float or None
        Wall radius; ``None``: :func:`default_r_out`.
    r_c : float or None
        Central-disk radius; ``None``: :func:`default_r_c`.
    kn : float
        Hertz stiffness of disk–disk and disk–central-disk contacts (force/length^1.5).
    kn_wall : float or None
        Hertz stiffness of disk–wall contacts; ``None``: equal to ``kn``.
    method : str
        Relaxation method, a key of :data:`screening.particles.lammps.input.METHODS`.
    force_tol : float
        Required max over disks of |net contact force| (force units).
    pressure_tol : float
        Required relative accuracy of the pressure.
    dt : float or None
        Time step override for the method (``None``: the method's tuned default), in
        units of the contact time at the current pressure for the adaptive methods
        (``fire``, ``fire-lepton``, ``md``), in LAMMPS time units for ``group``.
    omp_threads : int
        OpenMP threads for the pair force (``gran/hertz/history/omp``).
    prepare : {"search", "compress"}
        How the target is approached.  ``search``: the first jammed state is made at
        20× the target and decompressed to it (fastest).  ``compress``: the research
        group's way — the packing is only ever compressed: after a state above the
        target the search goes back to the last state below it (or to the unjammed
        start) and compresses by less, so the final state is reached from below.
    tight_method : str or None
        Relaxation method of the tight stages (those relaxed to ``force_tol`` once the
        pressure is within half its tolerance), a FIRE key of
        :data:`screening.particles.lammps.input.METHODS`; ``None``: ``method`` throughout.
        A hand-over: the search stages by ``method`` (e.g. the group's damped
        dynamics), then a fresh FIRE relaxer at the same positions takes the last
        decades of force, which damped dynamics takes longest over (docs/particles.md).
    precondition : {"none", "jacobi"}
        ``prepare="pressure"`` only: FIRE's metric.  ``jacobi``: each disk's mass is
        its diagonal contact stiffness, refreshed every few iterations
        (:mod:`screening.particles.packing.pressure`); it changes the minimisation's
        path, so it is part of the packing's identity (``none`` adds no key).
    start : str or None
        Folder of a finished packing of the same disks (same ``n``, ``seed``,
        container and stiffnesses) at a higher pressure: the search starts from its
        state and decompresses, instead of from a fresh random configuration
        (a warm start along one decompression history; measured 3.3× fewer force
        evaluations at N = 2000, P = 3 → 0.4, docs/particles.md).  The identity
        records the start packing's parameters, not its path (read back from a
        result file, ``start`` is that dict: enough to describe the run, not to
        repeat it).
    """

    n: int
    pressure: float
    seed: int = 0
    r_out: float | None = None
    r_c: float | None = None
    kn: float = 2e5
    kn_wall: float | None = None
    method: str = li.DEFAULT_METHOD
    force_tol: float = 1e-6
    pressure_tol: float = 0.01
    dt: float | None = None
    omp_threads: int = 1
    prepare: str = "search"
    start: str | dict | None = None
    tight_method: str | None = None
    precondition: str = "none"

    def resolved(self) -> "PackParams":
        """Validated copy with every default filled in (raises :class:`ParameterError`)."""
        if not isinstance(self.n, (int, np.integer)) or self.n < 10:
            raise ParameterError("n", f"must be an integer >= 10, got {self.n!r}")
        if self.n > 5_000_000:
            raise ParameterError("n", f"must be <= 5000000, got {self.n!r}")
        require_positive("pressure", self.pressure)
        require_positive("kn", self.kn)
        require_positive("force_tol", self.force_tol)
        require_positive("pressure_tol", self.pressure_tol)
        if self.pressure_tol >= 0.5:
            raise ParameterError("pressure_tol", f"must be in (0, 0.5), got {self.pressure_tol!r}")
        if self.method not in li.METHODS:
            raise ParameterError("method", f"must be one of {sorted(li.METHODS)}, got {self.method!r}")
        if self.prepare not in PREPARE:
            raise ParameterError("prepare", f"must be one of {list(PREPARE)}, got {self.prepare!r}")
        if self.tight_method is not None:
            fire = sorted(k for k, m in li.METHODS.items() if m.integrator == "fire")
            if self.tight_method not in fire:
                raise ParameterError("tight_method", f"must be None or one of {fire}, got {self.tight_method!r}")
            if self.prepare == "pressure":
                raise ParameterError("tight_method", "prepare='pressure' has no tight stages; use None")
        if self.precondition not in PRECONDITION:
            raise ParameterError("precondition", f"must be one of {list(PRECONDITION)}, got {self.precondition!r}")
        if self.precondition != "none" and self.prepare != "pressure":
            raise ParameterError("precondition", f"precondition={self.precondition!r} needs prepare='pressure', "
                                 f"got prepare={self.prepare!r}")
        if not (1 <= int(self.omp_threads) <= 64):
            raise ParameterError("omp_threads", f"must be in 1..64, got {self.omp_threads!r}")
        r_out = default_r_out(self.n) if self.r_out is None else require_positive("r_out", self.r_out)
        r_c = default_r_c(r_out) if self.r_c is None else float(self.r_c)
        if not (0 < r_c <= r_out / 2):
            raise ParameterError("r_c", f"must satisfy 0 < r_c <= r_out/2 = {r_out / 2:.4g}, got {r_c!r}")
        kn_wall = self.kn if self.kn_wall is None else require_positive("kn_wall", self.kn_wall)
        dt = li.METHODS[self.method].dt if self.dt is None else require_positive("dt", self.dt)
        area = math.pi * (r_out ** 2 - r_c ** 2)
        disk_area = math.pi * (R_SMALL ** 2 * (self.n // 2) + R_LARGE ** 2 * (self.n - self.n // 2))
        if disk_area / area > 1.5:
            raise ParameterError("r_out", f"container far too small for {self.n} disks "
                                 f"(φ at unit radii {disk_area / area:.2f})")
        # Hertz is a small-overlap law: at P = 0.01 kn the typical overlap is ~10 % of a radius
        p_max = 0.01 * self.kn
        if self.pressure > p_max:
            raise ParameterError("pressure", f"must be <= 0.01 kn = {p_max:.4g} (beyond, overlaps exceed "
                                 "~10 % of a radius and the Hertz law is meaningless), "
                                 f"got {self.pressure!r}")
        # the pressure must be resolvable at the force tolerance: typical contact force P·d
        if self.pressure * 2 * R_SMALL < 100 * self.force_tol:
            p_min = 100 * self.force_tol / 0.9
            raise ParameterError("pressure", f"must be >= 100 force_tol / 0.9 = {p_min:.3g} so that contact "
                                 f"forces (~P·d) exceed the force tolerance, got {self.pressure!r}")
        if self.start is not None and not isinstance(self.start, dict):  # a dict: a recorded identity
            self._check_start(r_out, r_c, kn_wall)
        return dataclasses.replace(self, n=int(self.n), pressure=float(self.pressure), seed=int(self.seed),
                                   r_out=float(r_out), r_c=float(r_c), kn=float(self.kn),
                                   kn_wall=float(kn_wall), dt=float(dt), omp_threads=int(self.omp_threads),
                                   force_tol=float(self.force_tol), pressure_tol=float(self.pressure_tol))

    def _check_start(self, r_out: float, r_c: float, kn_wall: float) -> None:
        """The warm start holds the same disks and container, at a higher pressure."""
        if self.prepare != "search":
            raise ParameterError("start", "a warm start decompresses: it needs prepare='search'")
        sp = start_run(self.start)["parameters"]
        mine = {"n": int(self.n), "seed": int(self.seed), "r_out": float(r_out), "r_c": float(r_c),
                "kn": float(self.kn), "kn_wall": float(kn_wall)}
        bad = [k for k, v in mine.items() if sp.get(k) != v]
        if bad:
            raise ParameterError("start", f"{self.start} holds other disks or another container: "
                                 + ", ".join(f"{k} {sp.get(k)!r} != {mine[k]!r}" for k in bad))
        if not sp["pressure"] > self.pressure * (1 + self.pressure_tol):
            raise ParameterError("start", f"the start packing's pressure {sp['pressure']} must exceed the "
                                 f"target {self.pressure} (a warm start decompresses)")

    def identity(self) -> dict:
        """The parameters that define the packing (not how fast it is computed)."""
        d = dataclasses.asdict(self)
        d.pop("omp_threads")
        if d["prepare"] == "search":  # the folders made before the option hold the same runs
            d.pop("prepare")
        if d["precondition"] == "none":  # likewise
            d.pop("precondition")
        if d["start"] is None:
            d.pop("start")
        elif not isinstance(d["start"], dict):
            d["start"] = start_run(self.start)["parameters"]
        if d["tight_method"] is None:  # as for prepare: older folders keep their identity
            d.pop("tight_method")
        return d

    @property
    def method_spec(self) -> li.Method:
        """The relaxation method with this run's time step (``resolved()`` first)."""
        return dataclasses.replace(li.METHODS[self.method], dt=self.dt)

    @property
    def container(self) -> Container:
        """Wall, central disk and stiffnesses (``resolved()`` first)."""
        return Container(self.r_out, self.r_c, self.kn, self.kn_wall)


def start_run(folder) -> dict:
    """``run.json`` of the finished packing in ``folder`` (a warm start)."""
    return finished_run(folder, "start")
