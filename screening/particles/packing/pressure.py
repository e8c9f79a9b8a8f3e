"""One pressure-controlled minimisation: positions and radius scale together.

``prepare="pressure"`` replaces the staged search on ``s``
(:mod:`screening.particles.packing.search`) by one FIRE minimisation over the disk
positions and ``u = ln s``, run by the plugin's command ``screening/pfire``
(``screening/particles/lammps/screening_pfire.cpp``).  The generalised force on ``u``
is ``f_u = 2 A P_t − W``, ``W = Σ_c |F_c| l_c`` the contact virial (``l`` the centre
distance for disk pairs, the distance from the disk centre to the contact point on
the wall or central disk), ``A = π (r_out² − r_c²)``: at its stationary point the
virial pressure ``W / 2A`` — the package's ``pressure`` — is exactly the target, and
every disk is in balance.

Why the virial and not the gradient of ``G = U − 2 A P_t ln s``: with ``R_i = s R⁰_i``,
``∂U/∂ln s = Σ_c |F_c| (l_c + δ_c (1 + g_c/5))`` (``g_c = ∂ln R_eff/∂ln s``: 1 for two
disks, ``r_out / (r_out − R)`` at the wall, ``r_c / (R + r_c)`` at the central disk), so
``∂G/∂ln s = 0`` puts the virial pressure below ``P_t`` by the relative
``Σ |F| δ (1 + g/5) / W = O(δ/σ)`` (:func:`scale_derivative`, checked against finite
differences of the energy in the tests).  FIRE needs forces, not an energy, and the
two fields differ only by that term.

Convergence is judged here, in numpy (:func:`screening.particles.contacts.summary`):
max |net contact force| < ``force_tol`` and ``|P / P_t − 1| <`` the pressure tolerance;
loaded rattlers are moved off their contacts between calls
(:func:`screening.particles.relax.release_rattlers`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError
from screening.particles import contacts as _contacts
from screening.particles.contacts import ContactSummary
from screening.particles.container import Container
from screening.particles.engine import Relaxer
from screening.particles.packing.params import PRECONDITION
from screening.particles.relax import release_rattlers

__all__ = ["GROWTH_MARGIN", "LEGS", "PRECONDITION", "PRECOND_EVERY", "PRECOND_FLOOR", "PRECOND_SCALE", "U_MASS", "PressureRelaxed",
           "pfire_command", "relax_to_pressure", "scale_derivative"]

# s may grow by this factor before the command takes the pair cutoff again
GROWTH_MARGIN = 1.02
# mass of u in units of Σ m_i R_i² (a uniform breathing of all radii).  Measured on
# N = 500, P = 1: 0.3 puts the u mode past FIRE's stability edge (2 million
# evaluations); 1, 3, 10, 40 were within the seed scatter (13.6k-37.2k)
U_MASS = 3.0
# the minimisation's legs: (target / final target, force tolerance relative to P d̄ or
# None for the requested one, pressure whose contact time sets the FIRE step, relative
# to kn, or None for the leg's target).  The jamming quench from the unjammed ramp is
# much cheaper at 20x the target (N = 2000, P = 0.4: 14.9k evaluations to 1e-3 there and
# 7.3k more for the target, against 53.6k straight to the target and 77k via 5x); the
# short step of the search's first stage (that of 1e-3 kn) did not pay here
# (N = 2000: 27.1k and 50.9k against 22.9k and 25.0k; N = 5000: 41.5k against 39.3k for
# the first leg)
LEGS: tuple[tuple[float, float | None, float | None], ...] = ((20.0, 1e-3, None), (1.0, None, None))
# the command's own pressure tolerance, as a fraction of the requested one: the final
# numpy check must pass with margin
INNER_PTOL = 0.2
# the Jacobi masses are refreshed every this many FIRE iterations; a disk's stiffness
# is floored at this fraction of the median (rattlers would take unbounded steps)
PRECOND_EVERY = 20
PRECOND_FLOOR = 0.1
# the Jacobi masses over those that keep the fastest local frequency unchanged.  Measured
# (N = 2000, seed 1, evaluations; plain FIRE 22.4k at P = 0.4, 6.3k at P = 20): floor 0.1
# with scale 1 37.8k / 11.4k, scale 2 34.5k (P = 0.4), scale 4 28.8k / 9.0k; floor 1 with
# scale 4 25.8k / 12.2k (every variant slower than plain FIRE, see docs/particles.md)
PRECOND_SCALE = 4.0


@dataclass(frozen=True)
class PressureRelaxed:
    """The end of :func:`relax_to_pressure`.

    Attributes
    ----------
    state : ContactSummary
        Of the final positions and radii.
    s : float
        Final radius scale (radii ``s · R⁰``).
    converged : bool
        Balanced to ``force_tol`` at the pressure within the tolerance.
    calls : int
        ``screening/pfire`` commands run (a new one after each rattler move).
    """

    state: ContactSummary
    s: float
    converged: bool
    calls: int


def pfire_command(p_t: float, area: float, force_tol: float, ptol: float, max_evals: int, s: float,
                  tmax: float, r0: tuple[float, float], precondition: str = "none") -> str:
    """The ``screening/pfire`` command (see the C++ source for the arguments);
    ``precondition`` one of :data:`PRECONDITION`."""
    if precondition not in PRECONDITION:
        raise ParameterError("precondition", f"must be one of {list(PRECONDITION)}, got {precondition!r}")
    tail = f" precond {PRECOND_EVERY} {PRECOND_FLOOR:.17g} {PRECOND_SCALE:.17g}" if precondition == "jacobi" else ""
    return (f"screening/pfire {p_t:.17g} {area:.17g} {force_tol:.17g} {ptol:.17g} {int(max_evals)} "
            f"{s:.17g} {s * GROWTH_MARGIN:.17g} {tmax:.17g} {U_MASS:.17g} {r0[0]:.17g} {r0[1]:.17g}{tail}")


def _check_engine(rx: Relaxer, precondition: str) -> None:
    """Refuse, before any work, what the command cannot run."""
    if rx.method.pair != "screening/hertz" or rx.method.boundary != "native":
        raise ParameterError("prepare", "prepare='pressure' needs the native plugin (pair screening/hertz, "
                             f"native boundary); this engine runs {rx.engine}")
    if precondition == "jacobi" and int(rx.lmp.extract_setting("world_size")) != 1:
        raise ParameterError("precondition", "precondition='jacobi' runs serially only (not under MPI)")


def relax_to_pressure(rx: Relaxer, s: float, pressure: float, force_tol: float, pressure_tol: float,
                      r0: tuple[float, float], max_evals: int, label: str = "", progress=None,
                      precondition: str = "none") -> PressureRelaxed:
    """Minimise over positions and ``ln s`` to balance at ``pressure``.

    Parameters
    ----------
    rx : Relaxer
        On the native engine (pair ``screening/hertz``, boundary ``native``), radii
        ``s · r0`` by type, time step set (:meth:`Relaxer.set_dynamics`).
    s : float
        Current radius scale.
    pressure, force_tol, pressure_tol : float
        Target virial pressure (force/length), max |net contact force| (force units),
        relative pressure tolerance.
    r0 : (float, float)
        Unscaled radii of the two disk types (:data:`screening.particles.lammps.input.SMALL`,
        ``LARGE``).
    max_evals : int
        Give up (``converged`` False) after this many force evaluations.
    precondition : {"none", "jacobi"}
        FIRE's metric (:data:`PRECONDITION`); ``jacobi`` runs serially only.

    Returns
    -------
    PressureRelaxed
    """
    _check_engine(rx, precondition)
    c: Container = rx.container
    start = rx.force_evaluations
    calls = 0
    rx.boundary.label = label
    # the command's own tolerances, with a margin: LAMMPS's forces equal the numpy ones
    # to ~1e-12, and a call that stops at once is asked for more
    inner_f, inner_p = 0.9 * force_tol, INNER_PTOL * pressure_tol
    while True:
        left = max_evals - (rx.force_evaluations - start)
        e0 = rx.force_evaluations
        rx._cmd([pfire_command(pressure, c.area, inner_f, inner_p, left, s, rx.method.tmax, r0, precondition)])
        calls += 1
        if rx.force_evaluations - e0 <= 2:
            inner_f, inner_p = 0.5 * inner_f, 0.5 * inner_p
        s = float(rx.lmp.extract_variable("pfire_s"))
        rx.iterations += int(rx.lmp.extract_variable("pfire_iterations"))
        x, r = rx.gather()
        st = _contacts.summary(x, r, c)
        rx.check_forces(st.fmax, force_tol)
        if progress:
            progress(f"[{label}] evals {rx.force_evaluations} s {s:.8f} max|F| {st.fmax:.3g} "
                     f"P {st.pressure:.6g}")
        ok = st.fmax < force_tol and abs(st.pressure / pressure - 1) <= pressure_tol
        if ok:
            return PressureRelaxed(st, s, True, calls)
        if rx.force_evaluations - start >= max_evals:
            return PressureRelaxed(st, s, False, calls)
        x2, moved = release_rattlers(x, r, c, force_tol)
        if moved:
            rx.scatter_x(x2)
            if progress:
                progress(f"[{label}] moved {moved} loaded rattler(s) off their contacts")


def scale_derivative(x, radius, container: Container) -> tuple[float, float]:
    """``(∂U/∂ln s, W)`` at radii ``radius`` scaled together (``R_i = s R⁰_i``) and the
    contact virial ``W = Σ_c |F_c| l_c = 2 A P`` (energy units).

    ``∂U/∂ln s = Σ_c |F_c| (R-sum_c + δ_c g_c / 5)``, R-sum the sum of the radii of the
    disks in contact (one radius at the wall or central disk), ``g_c = ∂ln R_eff/∂ln s``;
    with ``R-sum = l + δ`` this is ``W + Σ |F| δ (1 + g/5)``.  An independent numpy
    evaluation (the tests compare it with finite differences of the energy).
    """
    c = _contacts.contacts(x, radius, container)
    r_out, r_c = container.r_out, container.r_c
    ri, rj = radius[c.pairs[:, 0]], radius[c.pairs[:, 1]]
    delta = ri + rj - c.l_pair
    d_u = float(np.sum(c.f_pair * (ri + rj + 0.2 * delta)))
    rw, rc = radius[c.wall], radius[c.centre]
    rho_w, rho_c = np.hypot(*x[c.wall].T), np.hypot(*x[c.centre].T)
    d_w, d_c = rho_w + rw - r_out, rc + r_c - rho_c
    d_u += float(np.sum(c.f_wall * (rw + 0.2 * d_w * r_out / (r_out - rw))))
    d_u += float(np.sum(c.f_centre * (rc + 0.2 * d_c * r_c / (rc + r_c))))
    return d_u, float(c.virial)
