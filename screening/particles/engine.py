"""The relaxation engine: one LAMMPS instance holding a configuration, relaxed on request.

Shared by :mod:`screening.particles.packing` (pressure search),
:mod:`screening.particles.inflation` and the sweep.  :class:`Relaxer` renders its input
with :mod:`screening.particles.lammps.input`, loads the native plugin
(:mod:`screening.particles.lammps.plugin`) when the method asks for it — or, without a
C++ compiler, falls back to the plugin-free styles with the same contact law and records
that in :attr:`Relaxer.engine` — and counts force evaluations.
:mod:`screening.particles.relax` drives it to a force tolerance.
"""

from __future__ import annotations

import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from screening.errors import ParameterError
from screening.particles.boundary import Boundary, Progress
from screening.particles.container import Container
from screening.particles.lammps import input as li
from screening.particles.lammps.runtime import new_lammps

__all__ = ["Disks", "LammpsError", "Relaxer", "Resumed", "resolve_method"]


def resolve_method(method: li.Method) -> tuple[li.Method, str | None]:
    """The method as it will run here and the plugin path (``None`` if not needed).

    A method that needs the native plugin runs on the plugin-free styles (same forces)
    when the plugin cannot be built; a warning says why.
    """
    if method.pair != "screening/hertz" and method.boundary != "native":
        return method, None
    from screening.particles.lammps import plugin as native

    built = native.plugin()
    if built.path is None:
        warnings.warn(f"screening's native LAMMPS plugin is unavailable ({built.reason}); "
                      f"method {method.name!r} runs on gran/hertz/history and a Python boundary callback "
                      "(same forces, ~2x slower)", RuntimeWarning, stacklevel=3)
        return li.without_plugin(method), None
    return method, built.path


class LammpsError(ParameterError):
    """LAMMPS failed (lost atoms, unstable time step...)."""


@dataclass(frozen=True, eq=False)
class Disks:
    """The disks of a configuration (arrays of length N, ordered by id).

    Attributes
    ----------
    ids : (N,) int array
        Atom ids 1..N.
    types : (N,) int array
        :data:`screening.particles.lammps.input.SMALL` or ``LARGE``.
    radius : (N,) float array
        Radii, already scaled (length units).
    x : (N, 2) float array
        Centres (length units).
    """

    ids: np.ndarray
    types: np.ndarray
    radius: np.ndarray
    x: np.ndarray

    @classmethod
    def of_packing(cls, d: dict, x=None) -> "Disks":
        """The disks of a loaded ``packing.npz`` (``d``), at positions ``x`` (default: its own)."""
        return cls(d["ids"], d["types"], d["radius"], d["x"] if x is None else x)


@dataclass(frozen=True, eq=False)
class Resumed:
    """The dynamics of a run being resumed: what makes it continue bit for bit.

    Attributes
    ----------
    v : (N, 2) array
        Velocities, ordered by id.
    order : (N,) int array
        Atom ids in the local order of the run that saved it (:meth:`Relaxer.local_order`).
    step : int
        Its LAMMPS step counter (it times LAMMPS's re-neighbouring and atom sorting).
    """

    v: np.ndarray
    order: np.ndarray
    step: int

    def arrays(self) -> dict:
        """``v``, ``order``, ``step``: the checkpoint arrays (:meth:`from_arrays` reads them)."""
        return {"v": self.v, "order": self.order, "step": self.step}

    @classmethod
    def from_arrays(cls, z) -> "Resumed":
        """From a checkpoint holding :meth:`arrays` (an ``np.load`` or a dict of its arrays)."""
        return cls(z["v"], z["order"], int(z["step"]))


class Relaxer:
    """A LAMMPS instance holding one configuration, relaxed on request.

    Parameters
    ----------
    method : screening.particles.lammps.input.Method
        As asked; :attr:`method` is the one that runs (see :func:`resolve_method`).
    disks : Disks
        The configuration (``radius`` already scaled).
    container : Container
        Boundary and contact law.
    omp_threads : int
    workdir : path
        Where the LAMMPS data file is written.
    progress : callable or None
        ``progress(message)``, called every few seconds during a long relaxation.
    resumed : Resumed or None
        The velocities, atom order and step counter of a resumed dynamics (default:
        at rest, id order, step 0).

    Attributes
    ----------
    container : Container
        The current one (:meth:`set_r_c` replaces it).
    engine : dict
        The pair style and boundary that ran (``{"pair": ..., "boundary": ...}``).
    """

    def __init__(self, method, disks: Disks, container: Container, omp_threads=1, workdir=None,
                 progress=None, resumed: Resumed | None = None):
        self.method, plugin = resolve_method(method)
        self.engine = {"pair": self.method.pair, "boundary": self.method.boundary}
        ids, radius = np.asarray(disks.ids), np.asarray(disks.radius)
        self.n = len(ids)
        self.container = container
        self.types = np.asarray(disks.types)
        self._tmp = tempfile.TemporaryDirectory(dir=workdir, prefix=".lammps.")
        data = Path(self._tmp.name) / "start.data"
        # atoms are read in ``order`` (ids): LAMMPS's local order, and with it the
        # summation order of the forces, is then that of the run that saved it, which
        # makes a resumed dynamics bit-identical to an uninterrupted one (serial runs)
        k = np.arange(self.n) if resumed is None else np.argsort(ids)[np.asarray(resumed.order) - 1]
        data.write_text(li.render_data(ids[k], self.types[k], radius[k], np.asarray(disks.x)[k],
                                       box_half=container.r_out + 2.0))
        self.lmp = new_lammps(omp_threads=omp_threads)
        # the pair cutoff follows the largest radius at init: reserve 5 % growth
        self._cmd(li.render_setup(str(data), self.method, container, r_max=1.05 * float(np.max(radius)),
                                  plugin=plugin))
        if self.method.boundary == "native":
            self.boundary = Progress(self.lmp, progress=progress)
            self.lmp.set_fix_external_callback("progress", self.boundary)
        else:
            self.boundary = Boundary(self.lmp, container, progress=progress)
            self.lmp.set_fix_external_callback("boundary", self.boundary)
        if resumed is not None:
            self.scatter("v", resumed.v)
            if resumed.step:
                self._cmd([f"reset_timestep {int(resumed.step)}"])
        self.iterations = 0

    def quiet(self) -> None:
        """No progress reports from this instance (an MPI rank other than 0)."""
        self.boundary.progress = None

    def _cmd(self, cmds):
        for c in cmds:
            try:
                self.lmp.command(c)
            except Exception as exc:  # LAMMPS raises a bare Exception
                msg = str(exc).splitlines()[0]
                if "Lost atoms" in msg:
                    raise LammpsError("dt", f"LAMMPS lost atoms ({msg}); the time step is too large "
                                      "for this stiffness or the configuration exploded") from None
                raise LammpsError("lammps", msg) from None
        natoms = self.lmp.get_natoms()
        if natoms != self.n:
            raise LammpsError("dt", f"LAMMPS lost atoms: {self.n} expected, {natoms} present")

    def close(self):
        self.lmp.close()
        self._tmp.cleanup()

    @property
    def force_evaluations(self) -> int:
        """Force evaluations so far (setup calls included)."""
        if self.method.boundary == "native":
            return int(self.lmp.extract_fix("boundary", 0, 1, 0))
        return self.boundary.calls

    def set_dynamics(self, pressure: float):
        """Time step (and drag) for relaxing at about this pressure."""
        self._cmd(li.render_dynamics(self.method, pressure, self.container.kn))

    def set_radii(self, r_small: float, r_large: float):
        self._cmd(li.render_radii(r_small, r_large))

    def set_r_c(self, r_c: float):
        """Change the central-disk radius (the inflation)."""
        self.container = self.container.with_r_c(r_c)
        if self.method.boundary == "native":
            self._cmd(li.render_r_c(self.method, r_c))
        else:
            self.boundary.container = self.container

    def gather(self):
        """Positions and radii of all disks, ordered by atom id, on every MPI rank
        (LAMMPS's own per-atom arrays are local and reordered)."""
        x = np.ctypeslib.as_array(self.lmp.gather_atoms("x", 1, 3)).reshape(self.n, 3)[:, :2].copy()
        r = np.ctypeslib.as_array(self.lmp.gather_atoms("radius", 1, 1)).copy()
        return x, r

    def scatter_x(self, x_sorted):
        """Set all positions (ordered by id; every MPI rank passes the same array)."""
        self.scatter("x", x_sorted)

    def scatter(self, name: str, a_sorted):
        """Set the in-plane components of per-atom vector ``name`` ("x" or "v"),
        ordered by id; every MPI rank passes the same array."""
        a3 = np.ctypeslib.as_array(self.lmp.gather_atoms(name, 1, 3)).reshape(self.n, 3)
        a3[:, :2] = a_sorted
        self.lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(a3.reshape(-1)))

    def gather_v(self):
        """Velocities of all disks, ordered by atom id."""
        return np.ctypeslib.as_array(self.lmp.gather_atoms("v", 1, 3)).reshape(self.n, 3)[:, :2].copy()

    def local_order(self):
        """Atom ids in LAMMPS's local storage order (serial runs: all atoms), the
        ``order`` that makes a new :class:`Relaxer` continue this one bit for bit."""
        return np.asarray(self.lmp.numpy.extract_atom("id")[: self.n]).astype(np.int64).copy()

    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    def dynamics(self) -> Resumed:
        """What a new :class:`Relaxer` needs to continue this dynamics (velocities, atom
        order, step counter).  Under MPI every rank must call it: the velocities are
        gathered collectively."""
        return Resumed(self.gather_v(), self.local_order(), self.step)

    def relax_block(self, force_tol: float, max_steps: int, first: bool, criterion: str = "fcmax") -> None:
        """One block of FIRE iterations or MD steps (stops early at ``force_tol``; MD:
        on ``criterion`` of :func:`screening.particles.lammps.input.render_md`)."""
        step0 = self.lmp.extract_global("ntimestep")
        if self.method.integrator == "fire":
            self._cmd(li.render_fire(force_tol, max_steps))
        else:
            self._cmd(li.render_md(force_tol, max_steps, zero_velocity=first, criterion=criterion))
        self.iterations += self.lmp.extract_global("ntimestep") - step0

    def zero_velocity(self):
        self._cmd(["velocity all set 0.0 0.0 0.0"])

    def check_forces(self, fmax_numpy: float, force_tol: float) -> None:
        """Raise if LAMMPS's own contact forces (``fix store/force``) are far below the
        numpy Hertz forces of the same positions — an engine that misses contacts
        would otherwise loop forever or, worse, pass a wrong state (serial runs; under
        MPI each rank holds only its disks)."""
        if int(self.lmp.extract_setting("world_size")) != 1:
            return
        f = self.lmp.numpy.extract_fix("contact", 1, 2)
        if f is None or len(f) == 0:
            return
        fmax_lammps = float(np.sqrt(np.max(np.sum(np.asarray(f)[:, :2] ** 2, axis=1))))
        if fmax_numpy > 100.0 * fmax_lammps + 10.0 * force_tol:
            raise LammpsError("engine", f"LAMMPS's contact forces (max {fmax_lammps:.3g}) disagree with the "
                              f"numpy Hertz forces of the same state (max {fmax_numpy:.3g}); engine "
                              f"{self.engine}: please report this")
