"""Driving a :class:`~screening.particles.engine.Relaxer` to a force tolerance.

Convergence is always judged by :func:`screening.particles.contacts.summary` on the
gathered positions (contact forces only), never by LAMMPS's own force array.
:func:`relax` runs FIRE or damped MD to mechanical equilibrium (moving loaded rattlers
off their contacts); :func:`relax_damped` runs the research group's damped dynamics to
rest, or until the avalanche is over.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from screening.errors import ParameterError
from screening.particles import contacts as _contacts
from screening.particles.container import Container
from screening.particles.contacts import ContactSummary
from screening.particles.engine import Relaxer
from screening.particles.lammps import input as li

__all__ = ["MD_BLOCK", "DampedRelaxed", "Relaxed", "relax", "relax_damped", "release_rattlers", "stderr_progress"]

#: MD steps per LAMMPS call of :func:`relax` (between two checks, and checkpoints)
MD_BLOCK = 20_000


@dataclass(frozen=True)
class Relaxed:
    """The end of :func:`relax`.

    Attributes
    ----------
    state : ContactSummary
        Of the final positions.
    converged : bool
        Whether max |contact force| < the tolerance (else the evaluation budget ran out).
    """

    state: ContactSummary
    converged: bool


@dataclass(frozen=True)
class DampedRelaxed:
    """The end of one :func:`relax_damped` call.

    Attributes
    ----------
    state : ContactSummary
        Of the last positions.
    converged : bool
        At rest and in balance.
    handover : bool
        The avalanche is over (below the hand-over threshold), not at rest yet.
    ke : float
        Kinetic energy per disk (energy units, mass 1).
    steps : int
        Steps of dynamics of this call.
    threshold : float
        The hand-over threshold of the last block (force units; 0: none).
    """

    state: ContactSummary
    converged: bool
    handover: bool
    ke: float
    steps: int
    threshold: float


def release_rattlers(x, radius, container: Container, force_tol):
    """Move loaded rattlers off their contacts; returns (new x, number moved).

    A rattler (fewer than 3 contacts after iterative removal) in mechanical
    equilibrium touches nothing; one that still carries a force is moved along its net
    force by the smallest step (bisection) after which it overlaps nothing.
    """
    r_out, r_c = container.r_out, container.r_c
    c = _contacts.contacts(x, radius, container)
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


def stderr_progress(msg: str) -> None:
    """The default ``progress``: one line on stderr, flushed."""
    sys.stderr.write(msg + "\n")
    sys.stderr.flush()


def relax(rx: Relaxer, force_tol: float, max_evals: int, label: str = "", progress=stderr_progress,
          block: int | None = None, checkpoint=None, keep_velocity: bool = False) -> Relaxed:
    """Relax ``rx`` until the numpy-checked max |contact force| < ``force_tol``.

    Parameters
    ----------
    rx : Relaxer
    force_tol : float
        Force tolerance (force units).
    max_evals : int
        Give up (``converged`` False) after this many force evaluations.
    label : str
        Prefix of the progress lines.
    progress : callable or None
    block : int, optional
        Iterations per LAMMPS call (default: all of ``max_evals`` for FIRE,
        :data:`MD_BLOCK` for MD).
    checkpoint : callable, optional
        ``checkpoint()`` after every block that did not converge (MD: the velocities
        carry over between blocks, so a state saved there resumes the dynamics).
    keep_velocity : bool
        MD: start from the relaxer's velocities (a resumed stage) instead of at rest.

    Returns
    -------
    Relaxed
    """
    start = rx.force_evaluations
    if block is None:
        # one FIRE call per stage: restarting FIRE discards its velocities and step
        # size, which costs far more than it saves; MD continues seamlessly
        block = max_evals if rx.method.integrator == "fire" else MD_BLOCK
    rx.boundary.label = label
    first = not keep_velocity
    while True:
        rx.relax_block(force_tol, block, first)
        first = False
        x, r = rx.gather()
        s = _contacts.summary(x, r, rx.container)
        rx.check_forces(s.fmax, force_tol)
        if progress:
            progress(f"[{label}] iter {rx.iterations} evals {rx.force_evaluations} "
                     f"max|F| {s.fmax:.3g} P {s.pressure:.5g}")
        if s.fmax < force_tol:
            return Relaxed(s, True)
        if rx.force_evaluations - start >= max_evals:
            return Relaxed(s, False)
        x2, moved = release_rattlers(x, r, rx.container, force_tol)
        if moved:
            rx.scatter_x(x2)
            s2 = _contacts.summary(x2, r, rx.container)
            if progress:
                progress(f"[{label}] moved {moved} loaded rattler(s) off their contacts: "
                         f"max|F| {s2.fmax:.3g}")
            if s2.fmax < force_tol:
                return Relaxed(s2, True)
            rx.zero_velocity()
        if checkpoint is not None:
            checkpoint()


def relax_damped(rx: Relaxer, force_tol: float, max_steps: int, block: int = MD_BLOCK, handover: float = 0.0,
                 p_ref: float = 0.0, label: str = "", progress=stderr_progress) -> DampedRelaxed:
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
    DampedRelaxed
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
        s = _contacts.summary(x, r, rx.container)
        rx.check_forces(s.fmax, force_tol)
        ke = 0.5 * float(np.mean(np.sum(v * v, axis=1)))  # mass 1
        threshold = handover * min(p_ref, s.pressure) * li.D_MEAN
        if progress:
            progress(f"[{label}] step {rx.step} max|F| {s.fmax:.3g} KE/disk {ke:.3g} P {s.pressure:.5g}")
        at_rest = s.fmax < force_tol and ke < force_tol ** 2
        over = not at_rest and threshold > 0 and s.fmax < threshold and ke < threshold ** 2
        if at_rest or over or rx.step - step0 >= max_steps:
            return DampedRelaxed(s, converged=at_rest, handover=over, ke=ke, steps=rx.step - step0,
                                 threshold=threshold)
