"""``fix external`` callbacks of the relaxation engine: the Python boundary and progress.

:class:`Boundary` computes the wall and central-disk forces in Python (the fallback of
the native fix ``screening/annulus``); :class:`Progress` adds no force and only reports
how a long relaxation goes.  Both are called by LAMMPS at every force evaluation.
"""

from __future__ import annotations

import math
import time

import numpy as np

from screening.particles.container import Container

__all__ = ["Boundary", "Progress"]


class Boundary:
    """``fix external`` callback: Hertz forces and energy of the wall and central disk.

    Same law as :func:`screening.particles.contacts.contacts` (wall curvature in R_eff,
    ``kn_wall`` for the wall, ``kn`` for the central disk).  Counts its calls: one per
    force evaluation of LAMMPS.  The fallback of the native fix ``screening/annulus``.

    Attributes
    ----------
    container : Container
        Replaced (not mutated) when the central disk grows.
    calls : int
        Force evaluations so far.
    """

    def __init__(self, lmp, container: Container, fix_id="boundary", progress=None, every_s: float = 5.0):
        self.lmp, self.container = lmp, container
        self.fix_id = fix_id
        self.calls = 0
        self.progress = progress
        self.label = ""
        self.every_s = every_s
        self._last = time.perf_counter()

    def __call__(self, caller, step, nlocal, tag, x, fext):
        self.calls += 1
        c = self.container
        rad = self.lmp.numpy.extract_atom("radius")[:nlocal]
        xy = x[:, :2]
        rho = np.hypot(xy[:, 0], xy[:, 1])
        fext[:] = 0.0
        e = 0.0
        dw = rho + rad - c.r_out
        m = np.flatnonzero(dw > 0)
        if len(m):
            r = rad[m]
            f = c.kn_wall * np.sqrt(r * c.r_out / (c.r_out - r)) * dw[m] ** 1.5
            fext[m, :2] -= (f / rho[m])[:, None] * xy[m]
            e += 0.4 * float(np.dot(f, dw[m]))
        dc = rad + c.r_c - rho
        m = np.flatnonzero(dc > 0)
        if len(m):
            r = rad[m]
            f = c.kn * np.sqrt(r * c.r_c / (c.r_c + r)) * dc[m] ** 1.5
            fext[m, :2] += (f / rho[m])[:, None] * xy[m]
            e += 0.4 * float(np.dot(f, dc[m]))
        self.lmp.fix_external_set_energy_global(self.fix_id, e)
        if self.progress is not None and time.perf_counter() - self._last > self.every_s:
            self._last = time.perf_counter()
            self._report(step, nlocal, fext, rho, rad)

    def _report(self, step, nlocal, fext, rho, rad):
        # atom->f holds the pair forces at this point (this fix runs first): adding the
        # boundary force gives the contact force, with no drag in it
        c = self.container
        f = self.lmp.numpy.extract_atom("f")[:nlocal, :2] + fext[:, :2]
        fmax = float(np.sqrt(np.max(np.sum(f * f, axis=1)))) if nlocal else 0.0
        dw = rho + rad - c.r_out
        m = dw > 0
        fw = c.kn_wall * np.sqrt(rad[m] * c.r_out / (c.r_out - rad[m])) * dw[m] ** 1.5
        self.progress(f"[{self.label}] step {step} evals {self.calls} max|F| {fmax:.3g} "
                      f"P_wall {np.sum(fw) / (2 * math.pi * c.r_out):.5g}")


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
