"""The relaxation engine: one LAMMPS instance holding a configuration, relaxed on request.

Shared by :mod:`screening.particles.packing` (pressure search), :mod:`screening.particles.inflation` and
the sweep.  :class:`Relaxer` renders its input with :mod:`screening.particles.lammps.input`,
loads the native plugin (:mod:`screening.particles.lammps.plugin`) when the method asks for it — or,
without a C++ compiler, falls back to the plugin-free styles with the same contact
law and records that in :attr:`Relaxer.engine` — and counts force evaluations.
:func:`relax` drives it to a force tolerance that is always judged by
:func:`screening.particles.contacts.summary` on the gathered positions (contact forces only),
never by LAMMPS's own force array.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from screening.particles import contacts as _contacts
from screening.particles.lammps import input as li
from screening.errors import ParameterError
from screening.particles.lammps.runtime import new_lammps


def resolve_method(method: li.Method) -> tuple[li.Method, str | None]:
    """The method as it will run here and the plugin path (``None`` if not needed).

    A method that needs the native plugin runs on the plugin-free styles (same forces)
    when the plugin cannot be built; a warning says why.
    """
    if method.pair != "screening/hertz" and method.boundary != "native":
        return method, None
    from screening.particles.lammps import plugin as native

    path = native.plugin_path()
    if path is None:
        warnings.warn(f"screening's native LAMMPS plugin is unavailable ({native.unavailable_reason()}); "
                      f"method {method.name!r} runs on gran/hertz/history and a Python boundary callback "
                      "(same forces, ~2x slower)", RuntimeWarning, stacklevel=3)
        return li.without_plugin(method), None
    return method, path


class Boundary:
    """``fix external`` callback: Hertz forces and energy of the wall and central disk.

    Same law as :func:`screening.particles.contacts.contacts` (wall curvature in R_eff, ``kn_wall``
    for the wall, ``kn`` for the central disk).  Counts its calls: one per force
    evaluation of LAMMPS.  The fallback of the native fix ``screening/annulus``.
    """

    def __init__(self, lmp, r_out, r_c, kn, kn_wall, fix_id="boundary", progress=None,
                 every_s: float = 5.0):
        self.lmp, self.r_out, self.r_c, self.kn, self.kn_wall = lmp, r_out, r_c, kn, kn_wall
        self.fix_id = fix_id
        self.calls = 0
        self.progress = progress
        self.label = ""
        self.every_s = every_s
        self._last = time.perf_counter()

    def __call__(self, caller, step, nlocal, tag, x, fext):
        self.calls += 1
        rad = self.lmp.numpy.extract_atom("radius")[:nlocal]
        xy = x[:, :2]
        rho = np.hypot(xy[:, 0], xy[:, 1])
        fext[:] = 0.0
        e = 0.0
        dw = rho + rad - self.r_out
        m = np.flatnonzero(dw > 0)
        if len(m):
            r = rad[m]
            f = self.kn_wall * np.sqrt(r * self.r_out / (self.r_out - r)) * dw[m] ** 1.5
            fext[m, :2] -= (f / rho[m])[:, None] * xy[m]
            e += 0.4 * float(np.dot(f, dw[m]))
        dc = rad + self.r_c - rho
        m = np.flatnonzero(dc > 0)
        if len(m):
            r = rad[m]
            f = self.kn * np.sqrt(r * self.r_c / (self.r_c + r)) * dc[m] ** 1.5
            fext[m, :2] += (f / rho[m])[:, None] * xy[m]
            e += 0.4 * float(np.dot(f, dc[m]))
        self.lmp.fix_external_set_energy_global(self.fix_id, e)
        if self.progress is not None and time.perf_counter() - self._last > self.every_s:
            self._last = time.perf_counter()
            self._report(step, nlocal, fext, rho, rad)

    def _report(self, step, nlocal, fext, rho, rad):
        # atom->f holds the pair forces at this point (this fix runs first): adding the
        # boundary force gives the contact force, with no drag in it
        f = self.lmp.numpy.extract_atom("f")[:nlocal, :2] + fext[:, :2]
        fmax = float(np.sqrt(np.max(np.sum(f * f, axis=1)))) if nlocal else 0.0
        dw = rho + rad - self.r_out
        m = dw > 0
        fw = self.kn_wall * np.sqrt(rad[m] * self.r_out / (self.r_out - rad[m])) * dw[m] ** 1.5
        self.progress(f"[{self.label}] step {step} evals {self.calls} max|F| {fmax:.3g} "
                      f"P_wall {np.sum(fw) / (2 * math.pi * self.r_out):.5g}")


class Progress:
    """``fix external`` callback of the native engine: adds no force, only reports
    progress (evaluations, max |contact force| over this rank's disks) at most every
    ``every_s`` seconds.  It makes no collective call, so under MPI it may run on
    rank 0 alone."""

    def __init__(self, lmp, progress=None, every_s: float = 5.0):
        self.lmp = lmp
        self.progress, self.every_s, self.label = progress, every_s, ""
        self._last = time.perf_counter()

    def __call__(self, caller, step, nlocal, tag, x, fext):
        fext[:] = 0.0
        if self.progress is None or time.perf_counter() - self._last <= self.every_s:
            return
        self._last = time.perf_counter()
        # runs after the boundary fix: atom->f is pair + boundary, the contact force
        f = self.lmp.numpy.extract_atom("f")[:nlocal, :2]
        fmax = float(np.sqrt(np.max(np.sum(f * f, axis=1)))) if nlocal else 0.0
        calls = int(self.lmp.extract_fix("boundary", 0, 1, 0))
        self.progress(f"[{self.label}] step {step} evals {calls} max|F| {fmax:.3g}")


class LammpsError(ParameterError):
    """LAMMPS failed (lost atoms, unstable time step...)."""


class Relaxer:
    """A LAMMPS instance holding one configuration, relaxed on request.

    Parameters
    ----------
    method : screening.particles.lammps.input.Method
        As asked; :attr:`method` is the one that runs (see :func:`resolve_method`).
    ids, types, radius, x : arrays
        The configuration (``radius`` already scaled).
    r_out, r_c, kn, kn_wall : float
        Boundary and contact law.
    omp_threads : int
    workdir : path
        Where the LAMMPS data file is written.
    progress : callable or None
        ``progress(message)``, called every few seconds during a long relaxation.
    v : (N, 2) array or None
        Initial velocities (ordered by id; default 0): a resumed dynamics.
    order : (N,) int array or None
        Atom ids in the local order of the run being resumed (:meth:`local_order`).
    step : int
        Initial LAMMPS step counter (the resumed run's; it times LAMMPS's re-neighbouring
        and atom sorting).

    Attributes
    ----------
    engine : dict
        The pair style and boundary that ran (``{"pair": ..., "boundary": ...}``).
    """

    def __init__(self, method, ids, types, radius, x, r_out, r_c, kn, kn_wall, omp_threads=1, workdir=None,
                 progress=None, v=None, order=None, step=0):
        self.method, plugin = resolve_method(method)
        self.engine = {"pair": self.method.pair, "boundary": self.method.boundary}
        self.n = len(ids)
        self.r_out, self.r_c, self.kn, self.kn_wall = r_out, r_c, kn, kn_wall
        self.types = np.asarray(types)
        self._tmp = tempfile.TemporaryDirectory(dir=workdir, prefix=".lammps.")
        data = Path(self._tmp.name) / "start.data"
        # atoms are read in ``order`` (ids): LAMMPS's local order, and with it the
        # summation order of the forces, is then that of the run that saved it, which
        # makes a resumed dynamics bit-identical to an uninterrupted one (serial runs)
        k = np.arange(self.n) if order is None else np.argsort(ids)[np.asarray(order) - 1]
        data.write_text(li.render_data(np.asarray(ids)[k], np.asarray(types)[k], np.asarray(radius)[k],
                                       np.asarray(x)[k], box_half=r_out + 2.0))
        self.lmp = new_lammps(omp_threads=omp_threads)
        # the pair cutoff follows the largest radius at init: reserve 5 % growth
        self._cmd(li.render_setup(str(data), self.method, kn, r_max=1.05 * float(np.max(radius)),
                                  r_out=r_out, r_c=r_c, kn_wall=kn_wall, plugin=plugin))
        if self.method.boundary == "native":
            self.boundary = Progress(self.lmp, progress=progress)
            self.lmp.set_fix_external_callback("progress", self.boundary)
        else:
            self.boundary = Boundary(self.lmp, r_out, r_c, kn, kn_wall, progress=progress)
            self.lmp.set_fix_external_callback("boundary", self.boundary)
        if v is not None:
            self.scatter("v", v)
        if step:
            self._cmd([f"reset_timestep {int(step)}"])
        self.iterations = 0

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
        self._cmd(li.render_dynamics(self.method, pressure, self.kn))

    def set_radii(self, r_small: float, r_large: float):
        self._cmd(li.render_radii(r_small, r_large))

    def set_r_c(self, r_c: float):
        """Change the central-disk radius (the inflation)."""
        self.r_c = r_c
        if self.method.boundary == "native":
            self._cmd(li.render_r_c(self.method, r_c))
        else:
            self.boundary.r_c = r_c

    @property
    def rank(self) -> int:
        """MPI rank of this process (0 when serial); only rank 0 writes files."""
        return int(self.lmp.extract_setting("world_rank"))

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


def release_rattlers(x, radius, r_out, r_c, kn, kn_wall, force_tol):
    """Move loaded rattlers off their contacts; returns (new x, number moved).

    A rattler (fewer than 3 contacts after iterative removal) in mechanical
    equilibrium touches nothing; one that still carries a force is moved along its net
    force by the smallest step (bisection) after which it overlaps nothing.
    """
    c = _contacts.contacts(x, radius, r_out, r_c, kn, kn_wall)
    rat = _contacts.rattlers(len(radius), c)
    fn = np.hypot(c.force[:, 0], c.force[:, 1])
    todo = np.flatnonzero(rat & (fn > 0.1 * force_tol))
    if not len(todo):
        return x, 0
    x = x.copy()
    tree = cKDTree(x)
    rmax = radius.max()
    moved = 0
    for i in todo:
        u = c.force[i] / fn[i]
        nb = [j for j in tree.query_ball_point(x[i], 2 * rmax + 3 * radius[i]) if j != i]
        nb = np.asarray(nb, dtype=int)

        def overlap(t):
            p = x[i] + t * u
            o = 0.0
            if len(nb):
                d = np.hypot(*(x[nb] - p).T)
                o = max(o, float(np.max(radius[nb] + radius[i] - d)))
            rho = math.hypot(*p)
            return max(o, rho + radius[i] - r_out, radius[i] + r_c - rho)

        lo, hi = 0.0, radius[i]
        if overlap(hi) > 0:
            continue  # no free spot along the force: leave it to the minimiser
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if overlap(mid) > 0 else (lo, mid)
        x[i] = x[i] + hi * u
        moved += 1
    return x, moved


def _progress(msg: str):
    sys.stderr.write(msg + "\n")
    sys.stderr.flush()


def relax(rx: Relaxer, force_tol: float, max_evals: int, label: str = "", progress=_progress,
          block: int | None = None):
    """Relax ``rx`` until the numpy-checked max |contact force| < ``force_tol``.

    Returns the :func:`screening.particles.contacts.summary` of the final state plus ``converged``.
    """
    start = rx.force_evaluations
    if block is None:
        # one FIRE call per stage: restarting FIRE discards its velocities and step
        # size, which costs far more than it saves; MD continues seamlessly
        block = max_evals if rx.method.integrator == "fire" else 20000
    rx.boundary.label = label
    first = True
    while True:
        rx.relax_block(force_tol, block, first)
        first = False
        x, r = rx.gather()
        s = _contacts.summary(x, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall)
        rx.check_forces(s["fmax"], force_tol)
        if progress:
            progress(f"[{label}] iter {rx.iterations} evals {rx.force_evaluations} "
                     f"max|F| {s['fmax']:.3g} P {s['pressure']:.5g}")
        if s["fmax"] < force_tol:
            s["converged"] = True
            return s
        if rx.force_evaluations - start >= max_evals:
            s["converged"] = False
            return s
        x2, moved = release_rattlers(x, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall, force_tol)
        if moved:
            rx.scatter_x(x2)
            s2 = _contacts.summary(x2, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall)
            if progress:
                progress(f"[{label}] moved {moved} loaded rattler(s) off their contacts: "
                         f"max|F| {s2['fmax']:.3g}")
            if s2["fmax"] < force_tol:
                s2["converged"] = True
                return s2
            rx.zero_velocity()


def relax_damped(rx: Relaxer, force_tol: float, max_steps: int, block: int = 20_000, handover: float = 0.0,
                 p_ref: float = 0.0, label: str = "", progress=_progress):
    """Damped dynamics (a ``md`` method, e.g. ``damped``) until the disks are at rest in
    balance, or until the avalanche is over (``handover``).

    Runs blocks of ``block`` steps (the caller checkpoints between calls), each
    halted early in LAMMPS once max |contact force| and √(kinetic energy per disk) are
    below the target.  After each block the state is judged in numpy on the gathered
    positions: the contact forces are the Hertz forces of the positions (at rest the
    contact damping vanishes), the kinetic energy from the velocities.

    Parameters
    ----------
    rx : Relaxer
        Holding an ``md`` method; its velocities carry over between blocks.
    force_tol : float
        Done when max |net contact force| < ``force_tol`` and the kinetic energy per
        disk is below ``force_tol²`` (a disk of mass 1 that still moves that fast is not
        at rest; force units, energy units).
    max_steps : int
        Stop (``converged`` False) after this many steps in this call.
    block : int
        Steps per block.
    handover : float
        Stop early (``handover`` True) once max |contact force| and √(kinetic energy
        per disk) are below ``handover · min(p_ref, P) · d̄`` — P the current pressure,
        d̄ the mean diameter, so the threshold follows the force scale down when the
        relaxation lowers the pressure: the avalanche is over and a minimiser may
        finish; 0: never.
    p_ref : float
        Reference pressure of ``handover`` (the packing's, before the change).

    Returns
    -------
    dict
        :func:`screening.particles.contacts.summary` of the last state plus ``converged``,
        ``handover``, ``ke`` (kinetic energy per disk) and ``steps`` (of this call).
    """
    if rx.method.integrator != "md":
        raise ParameterError("method", f"relax_damped needs a damped-dynamics method, got {rx.method.name!r}")
    rx.boundary.label = label
    step0 = rx.step
    threshold = handover * p_ref * li.D_MEAN
    while True:
        # halt in LAMMPS at rest below the threshold that ends this call
        rx.relax_block(max(force_tol, threshold), block, first=False, criterion="rest")
        x, r = rx.gather()
        v = rx.gather_v()
        s = _contacts.summary(x, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall)
        rx.check_forces(s["fmax"], force_tol)
        ke = 0.5 * float(np.mean(np.sum(v * v, axis=1)))  # mass 1
        threshold = handover * min(p_ref, s["pressure"]) * li.D_MEAN
        s.update(ke=ke, steps=rx.step - step0, handover=False, converged=False, threshold=threshold)
        if progress:
            progress(f"[{label}] step {rx.step} max|F| {s['fmax']:.3g} KE/disk {ke:.3g} P {s['pressure']:.5g}")
        if s["fmax"] < force_tol and ke < force_tol ** 2:
            s["converged"] = True
            return s
        if threshold > 0 and s["fmax"] < threshold and ke < threshold ** 2:
            s["handover"] = True
            return s
        if rx.step - step0 >= max_steps:
            return s
