r"""Checks of the data against the scene, before any fit: :func:`check_field`,
:func:`check_extent`, :func:`centre_warning`, :func:`check_coverage`.

Each names what the user set (``displacements``, ``r_out``, ``centre``) and the numbers
behind it, so that a wrong input fails in one line instead of deep inside a fit (an SVD
that does not converge on an all-zero field, a bin count the user never chose).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from screening.analysis.kappa.annulus import fit_centre
from screening.errors import ParameterError

__all__ = ["FIELD_TOL", "CENTRE_WARN_LAYERS", "OUTER_PART", "check_field", "fitted_wall", "check_extent",
           "centre_warning", "check_coverage"]

FIELD_TOL = 1e-9  # of the mean spacing: below it the displacements carry no field
CENTRE_WARN_LAYERS = 3.0  # a given centre this many spacings from the fitted one: warn
OUTER_PART = 0.25  # the outer quarter of the analysed range must surround the centre


def check_field(d, keep, s):
    """Refuse displacements ``d`` (N, 2) [length] of the kept particles that are all zero
    or all the same vector (a rigid translation): no field to analyse (spacing ``s``)."""
    dk = d[keep]
    if len(dk) == 0:  # nothing kept: select_annulus says so
        return
    spread = float(np.max(np.abs(dk - dk.mean(axis=0))))
    if spread > FIELD_TOL * s:
        return
    mean = dk.mean(axis=0)
    what = ("all zero" if float(np.max(np.abs(mean))) <= FIELD_TOL * s else
            f"all the same vector ({mean[0]:.4g}, {mean[1]:.4g}), a rigid translation")
    raise ParameterError("displacements", f"are {what} (spread {spread:.3g} about their mean, "
                                          f"mean spacing {s:.3g}): no displacement field to "
                                          f"analyse (a step-0 or reference frame?)")


def fitted_wall(x):
    """(centre, radius) [length] of the circle fitted to the convex hull of ``x`` (N, 2):
    the container's wall as the data show it."""
    c = np.array(fit_centre(x))
    hull = x[ConvexHull(x).vertices]
    return c, float(np.mean(np.hypot(*(hull - c).T)))


def check_extent(x, keep, c, r_out, s):
    """Refuse an ``r_out`` [length] more than one spacing ``s`` beyond the kept particles
    farthest from the centre ``c``: the outer bins would be empty."""
    if np.count_nonzero(keep) < 3:  # select_annulus says so
        return
    rad = np.hypot(*(x[keep] - c).T)
    r_max = float(np.max(rad))
    if r_out <= r_max + s:
        return
    _, wall = fitted_wall(x[keep])
    raise ParameterError("r_out", f"r_out = {r_out:.4g} exceeds the particles' extent: max r "
                                  f"{r_max:.4g} about the centre ({c[0]:.4g}, {c[1]:.4g}); "
                                  f"fitted wall ≈ {wall:.4g} (r_out is the layer of centres "
                                  f"next to the wall)")


def centre_warning(x, keep, c, rule, s):
    """A warning (str) when a given centre ``c`` lies more than
    :data:`CENTRE_WARN_LAYERS` spacings ``s`` from the fitted one, else None."""
    if rule != "given" or np.count_nonzero(keep) < 3:
        return None
    fc, _ = fitted_wall(x[keep])
    off = float(np.hypot(*(fc - c)))
    if off <= CENTRE_WARN_LAYERS * s:
        return None
    return (f"the given centre ({c[0]:.4g}, {c[1]:.4g}) is {off:.3g} ({off / s:.1f} spacings) "
            f"from the centre fitted to the particles ({fc[0]:.4g}, {fc[1]:.4g}); a wrong "
            f"centre mixes radii and can fake a deviation from Eq. 1")


def _longest_run(empty):
    """(start, length) of the longest circular run of True in ``empty``."""
    n = len(empty)
    best, start = (0, 0), None
    for i in range(2 * n):
        if empty[i % n]:
            start = i if start is None else start
            if i - start + 1 > best[1]:
                best = (start % n, min(i - start + 1, n))
        else:
            start = None
    return best


def check_coverage(r, theta, r_lo, r_hi, sectors, c):
    """Refuse an analysed range whose outer part [``r_lo``, ``r_hi``] [length] leaves a run
    of at least a quarter of the angular sectors (of ``sectors``) next to each other empty,
    at polar coordinates ``r``, ``theta`` about the centre ``c``, where the occupied
    sectors' mean count m makes that run a chance of :math:`e^{-mk} < 10^{-3}` for k
    sectors: the particles do not surround the centre out to r_out (a centre at the box
    corner leaves three quarters empty).  Scattered empty sectors of a small run are its
    Poisson scatter, which the bootstrap carries."""
    inside = (r >= r_lo) & (r <= r_hi)
    sec = np.floor((theta[inside] + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
    counts = np.bincount(sec, minlength=sectors)
    start, k = _longest_run(counts == 0)
    m = float(np.sum(counts)) / max(1, np.count_nonzero(counts))
    if k < max(2, sectors // 4) or np.exp(-m * k) >= 1e-3:
        return
    width = 360.0 / sectors
    lo, hi = -180 + start * width, -180 + (start + k) * width
    raise ParameterError("centre/r_out", f"{k} adjacent of {sectors} angular sectors are empty "
                                         f"(theta {lo:.0f} to {hi:.0f} deg) in the outer range "
                                         f"[{r_lo:.4g}, {r_hi:.4g}] about the centre "
                                         f"({c[0]:.4g}, {c[1]:.4g}), where the others hold "
                                         f"{m:.3g} particles each: the particles do not surround "
                                         f"that centre out to r_out (a centre at the box corner? "
                                         f"r_out too large?)")
