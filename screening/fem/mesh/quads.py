r"""Polar quadrilaterals: the log-polar grid of the annulus with its exact cell maps.

:func:`polar_quads` returns a :class:`PolarQuadMesh`, a scikit-fem quadrilateral
mesh that declares its polar map (:class:`MappingPolar`, the exact geometry of every
cell at any element order) and its grid layout as fields, so ``dataclasses.replace``
keeps them and :mod:`screening.fem.elements` and :mod:`screening.fem.locator` read
them without guessing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from skfem import MeshQuad1

from screening.errors import ParameterError, require_annulus
from screening.fem.mesh.layout import PolarLayout, quad_layout
from screening.fem.mesh.triangles import facet_index

__all__ = ["PolarQuadMesh", "MappingPolar", "polar_quads", "node_quads"]


@dataclass(repr=False)
class PolarQuadMesh(MeshQuad1):
    """A :class:`~skfem.MeshQuad1` of :func:`polar_quads` with its exact map.

    Attributes
    ----------
    polar_map : MappingPolar
        The map of every cell from the reference square; the basis of a field on
        this mesh must use it (:func:`screening.fem.elements.basis`).
    polar_layout : PolarLayout
        The grid (radial layers, angles), for arithmetic point location.

    Both describe this grid: transforms that move nodes or cells (scikit-fem's
    ``refined``, ``scaled``, ...) do not update them and are not supported.
    """

    polar_map: MappingPolar | None = None
    polar_layout: PolarLayout | None = None


def polar_quads(r_in, r_out, n_theta, step, h_max=None):
    r"""Quadrilateral log-polar grid of the annulus with its *exact* cell maps.

    ``n_theta`` angles; radial node layers geometric with log-step ``step`` (up to
    the radius where the radial size would pass ``h_max``), then uniform (the
    layout of :func:`screening.fem.mesh.annulus`, ``generator="structured"``).  Cell ``i * n_theta +
    j`` covers layer ``i`` and angle ``j``; its map from the reference square,
    :class:`MappingPolar`, is the polar map itself (``mesh.polar_map``), so curved
    geometry costs nothing at any element order.  Local vertex order (i, j),
    (i+1, j), (i+1, j+1), (i, j+1): every cell has the same orientation in
    parameter space, which keeps facet dofs of any order conforming.

    Returns
    -------
    PolarQuadMesh
        With boundaries ``inner``, ``outer``, ``polar_map`` (:class:`MappingPolar`)
        and ``polar_layout`` (:class:`~screening.fem.mesh.layout.PolarLayout`).
    """
    r_in, r_out = require_annulus(r_in, r_out)
    n_t, n_g, step, r_c, n_u, du = quad_layout(r_in, r_out, n_theta, step, h_max)
    n_r = n_g + n_u
    layer = np.arange(n_r + 1)
    radii = np.where(layer <= n_g, r_in * np.exp(np.minimum(layer, n_g) * step),
                     r_c + (layer - n_g) * du)
    radii[0], radii[-1] = r_in, r_out
    theta = 2 * math.pi * np.arange(n_t) / n_t
    layout = PolarLayout(r_in, r_out, n_t, n_g, step, r_c, n_u, du, None)
    return _quads(radii, theta, 2 * math.pi / n_t, np.where(np.arange(n_r) < n_g, step, 0.0),
                  layout)


def node_quads(radii, angles):
    r"""Polar quadrilaterals on given node circles and rays: ``radii`` [length]
    (increasing, from the hole to the wall) and ``angles`` [rad] (increasing in
    :math:`[0, 2\pi)`).  Every layer is geometric inside (:math:`r = r_i
    e^{\xi \ln(r_{i+1}/r_i)}`) and every cell spans its own angle, so the map is
    exact for any spacing: graded grids (:mod:`screening.fem.mesh.grading`) keep
    the exact geometry of :func:`polar_quads`.  Point location searches the two
    sorted arrays (``polar_layout.radii``, ``.angles``)."""
    radii = np.asarray(radii, dtype=float)
    angles = np.asarray(angles, dtype=float)
    if radii.ndim != 1 or len(radii) < 2 or not np.all(np.diff(radii) > 0) or radii[0] <= 0:
        raise ParameterError("radii", "must be at least 2 increasing positive radii")
    if angles.ndim != 1 or len(angles) < 3 or not np.all(np.diff(angles) > 0) \
            or angles[0] < 0 or angles[-1] >= 2 * math.pi:
        raise ParameterError("angles", "must be at least 3 increasing angles in [0, 2 pi)")
    n_r = len(radii) - 1
    layout = PolarLayout(radii[0], radii[-1], len(angles), n_r, float("nan"), radii[-1], 0,
                         0.0, None, radii=radii, angles=angles)
    dtheta = np.tile(np.diff(np.append(angles, angles[0] + 2 * math.pi)), n_r)
    return _quads(radii, angles, dtheta, np.log(radii[1:] / radii[:-1]), layout)


def _quads(radii, theta, dtheta, steps, layout):
    """The :class:`PolarQuadMesh` on node ``radii`` and angles ``theta`` (cell angles
    ``dtheta``: a number, or one per cell); layer ``i``
    geometric of log-step ``steps[i]`` where that is > 0, else uniform; ``layout``
    without its ``param`` (filled here)."""
    n_r, n_t = len(radii) - 1, len(theta)
    layer = np.arange(n_r + 1)
    R, T = np.meshgrid(radii, theta, indexing="ij")
    p = np.vstack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    idx = np.arange((n_r + 1) * n_t).reshape(n_r + 1, n_t)
    t = np.vstack([idx[:-1].ravel(), idx[1:].ravel(),
                   np.roll(idx[1:], -1, axis=1).ravel(),
                   np.roll(idx[:-1], -1, axis=1).ravel()])
    m = MeshQuad1(p, t)  # its facets name the boundaries
    boundaries = {}
    for name, ring in (("inner", idx[0]), ("outer", idx[-1])):
        found, ok = facet_index(m, np.vstack([ring, np.roll(ring, -1)]))
        if not ok.all():  # pragma: no cover - construction invariant
            raise ParameterError("mesh", f"boundary {name!r} not on the grid")
        boundaries[name] = np.unique(found).astype(np.int32)
    # per cell: r(xi) = A exp(s xi) + c xi on the reference square [0, 1]^2
    A = np.repeat(radii[:-1], n_t)
    s = np.repeat(steps, n_t)
    c = np.repeat(np.where(steps > 0, 0.0, np.diff(radii)), n_t)
    Ph, Th = np.meshgrid(layer.astype(float), theta, indexing="ij")
    return PolarQuadMesh(
        m.doflocs, m.t, _boundaries=boundaries,
        polar_map=MappingPolar(A, s, c, np.tile(theta, n_r), dtheta),
        polar_layout=replace(layout, param=np.vstack([Ph.ravel(), Th.ravel()])))


class MappingPolar:
    r"""The exact polar map of each cell of :func:`polar_quads` (a scikit-fem
    mapping): :math:`r = A e^{s\xi} + c\,\xi`, :math:`\theta = \theta_0 + \Delta\theta
    \,\eta` on the reference square, with per-cell ``A, s, c, theta0`` and
    ``dtheta`` (a number or one per cell; ``s = 0`` on the uniform layers, ``c = 0``
    on the geometric ones).

    Implements what :class:`skfem.CellBasis` and point evaluation use: ``F``,
    ``DF``, ``invDF``, ``detDF`` (points ``X`` of shape (2, nq) shared by the cells,
    or (2, ncells, nq)) and the closed-form inverse ``invF``.
    """

    def __init__(self, A, s, c, theta0, dtheta):
        self.A, self.s, self.c, self.theta0 = A, s, c, theta0
        self.dtheta = np.broadcast_to(np.asarray(dtheta, dtype=float), np.shape(A))
        self._cache = None

    def _parts(self, X, tind):
        tkey = None if tind is None else np.asarray(tind)
        cached = self._cache
        if cached is not None and cached[0].shape == X.shape \
                and np.array_equal(cached[0], X) and (
                    (tkey is None and cached[1] is None)
                    or (tkey is not None and cached[1] is not None
                        and cached[1].shape == tkey.shape
                        and np.array_equal(cached[1], tkey))):
            return cached[2]
        sel = slice(None) if tkey is None else tkey
        A, s, c, t0, dt = (v[sel][:, None] for v in (self.A, self.s, self.c, self.theta0,
                                                     self.dtheta))
        xi, eta = (X[0][None], X[1][None]) if X.ndim == 2 else (X[0], X[1])
        e = np.exp(s * xi)
        r = A * e + c * xi
        th = t0 + dt * eta
        out = (r, A * s * e + c, np.cos(th), np.sin(th), dt)
        # CellBasis asks for invDF once per basis function: keep the last one
        self._cache = (np.array(X), None if tkey is None else tkey.copy(), out)
        return out

    def F(self, X, tind=None):
        r, _, ct, st, _ = self._parts(X, tind)
        return np.array([r * ct, r * st])

    def DF(self, X, tind=None):
        r, dr, ct, st, d = self._parts(X, tind)
        return np.array([[dr * ct, -r * d * st], [dr * st, r * d * ct]])

    def detDF(self, X, tind=None):
        r, dr, _, _, d = self._parts(X, tind)
        return r * dr * d

    def invDF(self, X, tind=None):
        r, dr, ct, st, d = self._parts(X, tind)
        rd = r * d
        return np.array([[ct / dr, st / dr], [-st / rd, ct / rd]])

    def invF(self, x, tind=None):
        """Reference coordinates of points ``x`` (2, ncells, n) in the cells."""
        sel = slice(None) if tind is None else tind
        A, s, c, t0, dt = (v[sel][:, None] for v in (self.A, self.s, self.c, self.theta0,
                                                     self.dtheta))
        r = np.hypot(x[0], x[1])
        th = np.arctan2(x[1], x[0])
        eta = np.angle(np.exp(1j * (th - t0 - 0.5 * dt))) / dt + 0.5
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = np.where(s > 0, np.log(r / A) / np.where(s > 0, s, 1.0),
                          (r - A) / np.where(c != 0, c, 1.0))
        return np.array([xi, eta])
