"""The pressure search: which radius scale to relax next, from the states seen so far.

A packing at a target pressure ``P`` is found by scaling all disk radii by ``s`` in a
fixed container.  Near jamming the Hertz law gives ``P ≈ A kn (φ − φ_J)^{3/2}``, so
``g = P^{2/3}`` is linear in φ: :func:`first_phi` places the first jammed state,
:func:`next_scale` takes a safeguarded secant step on ``g(φ)`` from the history of
relaxed states.  Pure functions of numbers: no LAMMPS here
(:mod:`screening.particles.packing.driver` runs the search, :mod:`screening.particles.engine`
relaxes).
"""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError

__all__ = ["HERTZ_A_PER_KN", "PHI_J_GUESS", "compress_scale", "first_phi", "next_scale", "phi_j_estimate",
           "phi_of_scale"]

PHI_J_GUESS = 0.84  # φ_J of the 50:50, 1:1.44 mixture (docs/physics.md), bulk
HERTZ_A_PER_KN = 0.2  # P ≈ 0.2 kn (φ − φ_J)^{3/2}, measured on N = 500 (kn = 2e5: A ≈ 4e4)


def phi_j_estimate(r_out: float, r_c: float) -> float:
    """φ_J in the container: the bulk value lowered by the looser layer along the walls,
    ``0.842 (1 − 0.1085 · perimeter / area)`` (fitted to N = 500 and 5000 runs here)."""
    return 0.8422 * (1.0 - 0.1085 * 2.0 * (r_out + r_c) / (r_out ** 2 - r_c ** 2))


def first_phi(pressure: float, kn: float, r_out: float = math.inf, r_c: float = 0.0) -> float:
    """Packing fraction of the first search stage, from the Hertz scaling near jamming."""
    phi_j = PHI_J_GUESS if math.isinf(r_out) else phi_j_estimate(r_out, r_c)
    return phi_j + (pressure / (HERTZ_A_PER_KN * kn)) ** (2.0 / 3.0)


def phi_of_scale(s, r0, area):
    """Packing fraction of radii ``s · r0`` in a container of area ``area``."""
    return float(np.sum(math.pi * (s * r0) ** 2) / area)


def _recent_states(history):
    """The ``(s, P)`` of the history that still describe the current packing, oldest first.

    Near jamming the packing creeps: relaxing further, or a rearrangement, changes P
    at a given scale.  Use only states relaxed as finely as the newest one, and the
    newest stretch of those in which P still increases with φ (older ones describe
    another packing); a state at (almost) the newest scale is superseded by it.
    """
    tol_now = history[-1][2] if len(history[-1]) > 2 else 0.0  # relative force tolerance
    fine = [h for h in history if (h[2] if len(h) > 2 else 0.0) <= tol_now * (1 + 1e-9)]
    recent = [fine[-1][:2]]
    for h in reversed(fine[:-1]):
        s_old, p_old = h[0], h[1]
        if abs(s_old / recent[0][0] - 1) < 1e-6:
            continue
        if not all((s_old - s2) * (p_old - p2) > 0 for s2, p2 in recent):
            break
        recent.append((s_old, p_old))
    recent.reverse()
    return recent


def next_scale(history, p, r0, area):
    """Next radius scale from the search history ``[(s, P, tol), ...]`` (pure function).

    ``p`` holds the target (``p.pressure``) and the container (``p.r_out``, ``p.r_c``),
    e.g. a resolved :class:`screening.particles.packing.params.PackParams`.
    ``g = P^{2/3}`` is linear in φ above jamming (Hertz).  From above the target, step
    down 50–80 % of the way the local slope of ``g(φ)`` predicts (never below the
    target, where part of the packing unjams); from below, step up to 10 % past it,
    inside the bracket.
    """
    target = p.pressure
    phi = [(phi_of_scale(s, r0, area), P) for s, P in _recent_states(history)]
    g_t = target ** (2 / 3)
    f_last, p_last = phi[-1]
    g_last = p_last ** (2 / 3)
    below = [f for f, P in phi if P < target]
    above = [f for f, P in phi if P >= target]
    jammed = [(f, P) for f, P in phi if P > 1e-3 * target]
    slope = None  # dg/dφ
    if len(jammed) >= 2:
        (f1, p1), (f2, p2) = jammed[-2], jammed[-1]
        if f2 != f1 and p2 != p1:
            slope = (p2 ** (2 / 3) - p1 ** (2 / 3)) / (f2 - f1)
    if slope is None or slope <= 0:
        phi_j = phi_j_estimate(p.r_out, p.r_c)
        slope = g_last / max(f_last - phi_j, 1e-4) if p_last > 1e-3 * target else None
    if p_last >= target:
        # decompress, conservatively: landing below the target unjams part of the
        # packing, and compressing it back means a long rearrangement
        frac = 0.8 if len(jammed) >= 2 else 0.5
        phi_new = f_last - frac * (g_last - g_t) / slope
        if below:
            phi_new = max(phi_new, 0.5 * (max(below) + f_last))
    else:
        if above:
            lo, hi = f_last, min(above)
            phi_new = lo + (hi - lo) * 0.5 if slope is None else lo + 1.1 * (g_t - g_last) / slope
            phi_new = min(max(phi_new, lo + 0.05 * (hi - lo)), hi - 0.05 * (hi - lo))
        elif slope is not None:
            phi_new = f_last + 1.2 * (g_t - g_last) / slope
        else:
            phi_new = f_last + 0.002
    if not (0.5 < phi_new < 0.99):
        raise ParameterError("pressure", f"the search left the physical range of φ (got {phi_new:.4f}); "
                             f"pressure {target} cannot be reached in this container")
    return math.sqrt(phi_new / phi_of_scale(1.0, r0, area))


def compress_scale(s_next: float, s_below: float, s_over: float) -> tuple[float, bool]:
    """``prepare="compress"`` after a state over the target at scale ``s_over``: the
    scale to relax next, and whether to compress from the last state below the target
    (at ``s_below``; else from the unjammed ramp).

    The search's ``s_next`` is kept where it compresses the state below.  Where it does
    not but that state lies below ``s_over``, the bracket is bisected instead: a
    return to the ramp would quench a new packing from scratch, with its own jamming
    point.  Only where nothing compresses the state below (``s_over <= s_below``: the
    state over the target came from elsewhere) does the ramp remain.
    """
    if s_next > s_below:
        return s_next, True
    if s_below < s_over:
        return 0.5 * (s_below + s_over), True
    return s_next, False
