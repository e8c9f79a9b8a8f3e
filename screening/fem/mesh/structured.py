r"""The structured log-polar triangle annulus (``annulus(..., generator="structured")``).

A log-polar grid: :math:`n_\theta = \lceil 2\pi r_{in}/h \rceil` angles and
geometric radii :math:`r_{k+1}/r_k = e^{a\,2\pi/n_\theta}` (``aspect`` a), uniform
beyond the radius where that step would exceed ``h_max``; each cell cut into two
triangles with alternating diagonals.  Curved, every node is the exact polar image
of its (ln r, θ) position, so interior edges are arcs and rays too, and the mesh
carries its :class:`~screening.fem.mesh.layout.PolarLayout` (``polar_layout``) so
that :mod:`screening.fem.locator` finds cells arithmetically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from skfem import MeshTri1, MeshTri2

from screening.fem.mesh.layout import PolarLayout, structured_layout
from screening.fem.mesh.triangles import (MeshTri3, MeshTri4, MeshTri5, MeshTri6,
                                          tri1_with_boundaries)

__all__ = ["PolarTriangles", "PolarMeshTri2", "PolarMeshTri3", "PolarMeshTri4",
           "PolarMeshTri5", "PolarMeshTri6",
           "structured_annulus"]


class PolarTriangles:
    """Mixin of the curved structured annulus meshes, which declare the field
    ``polar_layout`` (:class:`~screening.fem.mesh.layout.PolarLayout`).

    The layout describes this grid: transforms that move nodes or cells (scikit-fem's
    ``refined``, ``scaled``, ...) do not update it and are not supported.
    """


@dataclass(repr=False)
class PolarMeshTri2(MeshTri2, PolarTriangles):
    """Quadratic structured annulus with its grid layout."""

    polar_layout: PolarLayout | None = None


@dataclass(repr=False)
class PolarMeshTri3(MeshTri3, PolarTriangles):
    """Cubic structured annulus with its grid layout."""

    polar_layout: PolarLayout | None = None


@dataclass(repr=False)
class PolarMeshTri4(MeshTri4, PolarTriangles):
    """Quartic structured annulus with its grid layout."""

    polar_layout: PolarLayout | None = None


@dataclass(repr=False)
class PolarMeshTri5(MeshTri5, PolarTriangles):
    """Quintic structured annulus with its grid layout."""

    polar_layout: PolarLayout | None = None


@dataclass(repr=False)
class PolarMeshTri6(MeshTri6, PolarTriangles):
    """Sextic structured annulus with its grid layout."""

    polar_layout: PolarLayout | None = None


_CLASSES = {2: PolarMeshTri2, 3: PolarMeshTri3, 4: PolarMeshTri4, 5: PolarMeshTri5,
            6: PolarMeshTri6}


def structured_annulus(r_in, r_out, h, geometry, aspect=1.0, h_max=None):
    """The structured annulus of order ``geometry`` (checked arguments: see
    :func:`screening.fem.mesh.annulus`): a straight :class:`~skfem.MeshTri1` for
    ``geometry=1`` (chords, not arcs: no parameter-space cells), else a
    :class:`PolarTriangles` mesh."""
    layout = structured_layout(r_in, r_out, h, aspect, h_max)
    m1, param, radius = _grid(r_in, r_out, layout)
    if geometry == 1:
        return m1
    return _polar_curve(m1, param, radius, _CLASSES[geometry],
                        PolarLayout(r_in, r_out, *layout, param))


def _grid(r_in, r_out, layout):
    """Straight triangle mesh of the grid ``layout`` (:func:`structured_layout`), the
    (phi, theta) parameters of its vertices and the radius map phi -> r."""
    n_t, n_g, step, r_c, n_u, du = layout
    n_r = max(1, n_g + n_u)
    phi = np.arange(n_r + 1, dtype=float)

    def radius(ph):
        ph = np.asarray(ph, dtype=float)
        return np.where(ph <= n_g, r_in * np.exp(np.minimum(ph, n_g) * step),
                        r_c + (ph - n_g) * du)

    radii = radius(phi)
    radii[0], radii[-1] = r_in, r_out
    theta = np.linspace(0.0, 2 * math.pi, n_t, endpoint=False)
    R, T = np.meshgrid(radii, theta, indexing="ij")
    p = np.vstack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    idx = np.arange((n_r + 1) * n_t).reshape(n_r + 1, n_t)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = idx[1:], np.roll(idx[1:], -1, axis=1)
    # alternate the diagonal so the mesh has no preferred direction
    flip = (np.arange(n_t)[None, :] + np.arange(n_r)[:, None]) % 2 == 1
    t1 = np.where(flip, [a, b, c], [a, b, d]).reshape(3, -1)
    t2 = np.where(flip, [b, d, c], [a, d, c]).reshape(3, -1)
    t = np.ascontiguousarray(np.sort(np.hstack([t1, t2]), axis=0))
    inner = np.vstack([idx[0], np.roll(idx[0], -1)])
    outer = np.vstack([idx[-1], np.roll(idx[-1], -1)])
    m = tri1_with_boundaries(p, t, {"inner": inner, "outer": outer})
    # every node is used, so vertex k of m is grid node k: (phi, theta) per vertex
    Ph, Th = np.meshgrid(phi, theta, indexing="ij")
    return m, np.vstack([Ph.ravel(), Th.ravel()]), radius


def _polar_curve(m1, param, radius, cls, layout):
    """Isoparametric mesh whose every node is the exact image of its parameter-space
    position under (phi, theta) -> radius(phi) (cos theta, sin theta).

    Interior edges become arcs and rays, so a field that is smooth in (ln r, theta)
    is approximated as a polynomial in those coordinates: the Cartesian coupling of a
    fast radial variation with the circles' curvature, which otherwise needs a fine
    angular mesh wherever kappa r > 1, is gone.  ``cls`` is the mesh class (a
    :class:`PolarTriangles`), ``layout`` its ``polar_layout``.
    """
    m = cls.from_mesh(MeshTri1(m1.p, m1.t))
    m = replace(m, _boundaries=dict(m1.boundaries), polar_layout=layout)
    P = param[:, m.t]  # (2, 3, nel): corner parameters
    # unwrap theta across the 2 pi seam, relative to corner 0
    P[1, 1:] = P[1, :1] + np.angle(np.exp(1j * (P[1, 1:] - P[1, :1])))
    X = cls.elem.doflocs.T  # reference node coordinates, (2, nb)
    ph = P[0, 0][None] + np.outer(X[0], P[0, 1] - P[0, 0]) + np.outer(X[1], P[0, 2] - P[0, 0])
    th = P[1, 0][None] + np.outer(X[0], P[1, 1] - P[1, 0]) + np.outer(X[1], P[1, 2] - P[1, 0])
    r = radius(ph)
    x = np.empty_like(m.doflocs)
    dofs = m.dofs.element_dofs  # (nb, nel)
    x[0, dofs] = r * np.cos(th)
    x[1, dofs] = r * np.sin(th)
    return replace(m, doflocs=x)
