r"""The particles a κ estimate analyses: centre, spacing, annulus, rotation removed.

The centre is given or the circle fitted to the convex hull of the positions (a
circular container's wall, :func:`fit_centre`); the lengths of the defaults are
multiples of the mean nearest-neighbour spacing (:func:`mean_spacing`); the particles
kept are the user's ``mask`` inside ``r_in <= r <= r_out``, and the rigid rotation about
the centre (the zero mode of a frictionless packing in a circular wall) is fitted on
those only and removed (:func:`select_annulus`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from screening.analysis import coarse
from screening.analysis.coarse import points
from screening.analysis.kappa.blocks import Rotation
from screening.errors import ParameterError

__all__ = ["mean_spacing", "fit_centre", "mask_of", "centre_of", "Annulus",
           "select_annulus"]


def mean_spacing(x):
    """Mean nearest-neighbour distance of the points ``x`` (N, 2) [length]."""
    x = points("positions", x)
    if len(x) < 2:
        raise ParameterError("positions", f"need at least 2 points, got {len(x)}")
    d, _ = cKDTree(x).query(x, k=2)
    s = float(np.mean(d[:, 1]))
    if not s > 0:
        raise ParameterError("positions", "all points coincide")
    return s


def fit_centre(x):
    """Centre [length] of the least-squares circle (Kåsa) through the convex-hull
    vertices of ``x`` (N, 2): the centre of a circular container."""
    x = points("positions", x)
    if len(x) < 3:
        raise ParameterError("positions", f"need at least 3 points to fit a centre, got {len(x)}")
    m = x.mean(axis=0)
    p = x[ConvexHull(x).vertices] - m
    A = np.column_stack([2 * p, np.ones(len(p))])
    sol, *_ = np.linalg.lstsq(A, np.sum(p * p, axis=1), rcond=None)
    return tuple(float(v) for v in sol[:2] + m)


@dataclass(frozen=True)
class Annulus:
    """The particles inside the annulus, about the centre, rotation removed.

    Attributes
    ----------
    centre : (2,) array
        Centre [length].
    inside : (N,) bool array
        ``keep`` and inside [r_in, r_out].
    x, d : (n, 2) arrays
        Positions about the centre and displacements, rotation removed [length].
    polar : (r, theta, d_r, d_theta) arrays
        The same in polar form [length], [rad], [length], [length].
    rotation : Rotation
    """

    centre: np.ndarray
    inside: np.ndarray
    x: np.ndarray
    d: np.ndarray
    polar: tuple
    rotation: Rotation


def mask_of(mask, n):
    """The particles to use: ``mask`` checked to be (n,) bool, or all of them."""
    if mask is None:
        return np.ones(n, bool)
    keep = np.asarray(mask)
    if keep.shape != (n,) or keep.dtype != bool:
        raise ParameterError("mask", f"must be a boolean array of shape ({n},), got "
                                     f"{keep.dtype} {keep.shape}")
    return keep


def centre_of(x, centre):
    """(centre [length], how it was found): ``centre`` checked, or :func:`fit_centre`."""
    if centre is None:
        return np.array(fit_centre(x)), "fitted: circle through the convex hull of the positions"
    c = np.asarray(centre, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ParameterError("centre", f"must be two finite numbers, got {centre!r}")
    return c, "given"


def select_annulus(x, d, r_in, r_out, c, keep) -> Annulus:
    """The particles of ``x``, ``d`` (N, 2) [length] to analyse (module docstring), about
    the centre ``c`` [length], of those ``keep`` (N,) bool.

    Raises ParameterError with fewer than 10 particles inside [r_in, r_out].
    """
    xc = x - c
    rad = np.hypot(xc[:, 0], xc[:, 1])
    sel = keep & (rad >= r_in) & (rad <= r_out)
    if np.count_nonzero(sel) < 10:
        raise ParameterError("r_in/r_out", f"only {np.count_nonzero(sel)} particles inside "
                                           f"[{r_in}, {r_out}] about the centre {tuple(c)}")
    dsel, phi = coarse.remove_rigid_rotation(xc[sel], xc[sel] + d[sel])
    polar = coarse.polar(xc[sel], dsel)
    return Annulus(c, sel, xc[sel], dsel, polar,
                   Rotation(angle=phi, mean_d_theta=float(np.mean(polar[3]))))
