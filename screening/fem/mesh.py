r"""Meshes of the scene domains: annuli and disks with an off-centre hole.

Every mesh returned here is a scikit-fem triangle mesh whose boundary facets are
tagged ``inner`` (the circle of radius :math:`r_{in}` carrying the load) and
``outer`` (the fixed wall :math:`r = r_{out}`, centred at the origin).

Geometry order.  ``geometry=1`` gives straight-sided triangles (polygonal circles,
which limits any element to :math:`O(h^2)` in L2).  ``geometry=2`` and ``3`` are
isoparametric :class:`MeshTri2` / :class:`MeshTri3`.  On gmsh meshes and loaded files
the nodes of boundary edges are placed *on the circles* (equal angles along the arc)
and interior edges stay straight; on the structured annulus every node is the exact
polar image of its (ln r, θ) position, so interior edges are arcs and rays too.
Use ``geometry >= order`` of the field element for optimal rates (P2 on
``geometry=2``: L2 :math:`O(h^3)`; P3 on ``geometry=3``: :math:`O(h^4)`).

Size.  ``h`` is the element size at the inner circle and ``grading`` :math:`g` makes
the target size grow away from it,

.. math::  h(x) = h\,\bigl(\rho(x)/r_{in}\bigr)^{g},

with :math:`\rho` the distance to the hole centre.  ``g = 0`` is uniform; ``g = 1``
(default) keeps :math:`h/\rho` constant, which equidistributes the error of the
:math:`1/r` part of the solution.

Generators.

``"structured"`` (annulus only, ``grading=1``)
    a log-polar grid: :math:`n_\theta = \lceil 2\pi r_{in}/h \rceil` angles and
    geometric radii :math:`r_{k+1}/r_k = e^{a\,2\pi/n_\theta}` (``aspect`` a), uniform
    beyond the radius where that step would exceed ``h_max``; each cell cut into two
    triangles with alternating diagonals.  Built in milliseconds, never cached.
``"gmsh"``
    unstructured Frontal-Delaunay meshes from the gmsh API with the size field above;
    the straight-sided mesh is cached in ``meshes/`` (gmsh 2.2 ``.msh`` written by
    meshio, file name = hash of the parameters) and reloaded through :func:`load`, so
    the cache exercises the same path as a user's file.

Pitfalls handled (docs/physics.md, "Field notes"): unused circle-centre nodes are dropped; the
quadratic/cubic mesh is rebuilt from corner nodes with sorted connectivity so boundary
tags and P3 conformity survive; boundary facets are matched by their corner vertices
after renumbering.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Type

import numpy as np
from skfem import MeshQuad1, MeshTri1, MeshTri2
from skfem.element import Element, ElementTriP3, ElementTriP4

from screening.errors import ParameterError, require_annulus, require_finite, require_positive

__all__ = [
    "MeshTri3",
    "MeshTri4",
    "annulus",
    "disk_with_hole",
    "load",
    "curve",
    "mesh_size",
    "structured_dofs",
    "polar_quads",
    "polar_quad_dofs",
    "MappingPolar",
    "CACHE_DIR",
]

def _default_cache():
    if "SCREENING_MESH_CACHE" in os.environ:
        return Path(os.environ["SCREENING_MESH_CACHE"])
    checkout = Path(__file__).resolve().parents[2] / "meshes"
    if checkout.is_dir():  # a source checkout: the repository's meshes/
        return checkout
    # an installed package: never write into site-packages
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "screening" / "meshes"


#: Folder of cached gmsh meshes: ``$SCREENING_MESH_CACHE``, else the checkout's
#: ``meshes/``, else ``~/.cache/screening/meshes``.
CACHE_DIR = _default_cache()
BOUNDARIES = ("inner", "outer")
# gmsh physical tags used in cached files
_TAGS = {"inner": 1, "outer": 2, "domain": 3}


@dataclass(repr=False)
class MeshTri3(MeshTri2):
    """A cubic (10-node) isoparametric triangle mesh.

    scikit-fem has no cubic-geometry triangle mesh; this reuses :class:`MeshTri2`
    with :class:`~skfem.element.ElementTriP3` as the mapping element.  ``sort_t``
    is on because P3 edge dofs are only conforming with consistently oriented edges.
    Facet (boundary) bases are not supported by this mapping; cell bases are.
    """

    elem: Type[Element] = ElementTriP3
    sort_t: bool = True


@dataclass(repr=False)
class MeshTri4(MeshTri2):
    """A quartic (15-node) isoparametric triangle mesh (as :class:`MeshTri3`, with
    :class:`~skfem.element.ElementTriP4` as the mapping element and sorted
    connectivity for P4 conformity)."""

    elem: Type[Element] = ElementTriP4
    sort_t: bool = True


def _check_geometry(r_in, r_out, h, geometry, grading, offset=0.0):
    r_in, r_out = require_annulus(r_in, r_out)
    h = require_positive("h", h)
    if h > r_out - r_in:
        raise ParameterError("h", f"must be <= r_out - r_in = {r_out - r_in!r}, got {h!r}")
    if isinstance(geometry, bool) or geometry not in (1, 2, 3, 4):
        raise ParameterError("geometry", f"must be 1, 2, 3 or 4, got {geometry!r}")
    grading = require_finite("grading", grading)
    if not 0 <= grading <= 1:
        raise ParameterError("grading", f"must be in [0, 1], got {grading!r}")
    offset = require_finite("offset", offset)
    if abs(offset) + r_in >= r_out:
        raise ParameterError("offset", f"the hole must lie inside the outer circle: "
                                       f"|offset| + r_in < r_out, got offset={offset!r}")
    if math.ceil(2 * math.pi * r_in / h) < 8:
        raise ParameterError("h", f"must resolve the inner circle with >= 8 edges: "
                                  f"h <= {2 * math.pi * r_in / 8:.6g}, got {h!r}")
    return r_in, r_out, h, int(geometry), grading, offset


def _check_h_max(h_max, h):
    if h_max is None:
        return None
    return require_positive("h_max", h_max)


def mesh_size(x, r_in, h, grading, centre=(0.0, 0.0), h_max=None):
    r"""Target element size :math:`\min(h (\rho/r_{in})^g, h_{max})` at points ``x``
    (shape (2, n))."""
    rho = np.hypot(x[0] - centre[0], x[1] - centre[1])
    size = h * np.maximum(rho / r_in, 1.0) ** grading
    return size if h_max is None else np.minimum(size, h_max)


# --------------------------------------------------------------------------- builders
def annulus(r_in, r_out, h, geometry=2, grading=1.0, generator="structured",
            cache=True, aspect=1.0, h_max=None):
    r"""Triangle mesh of the annulus :math:`r_{in} < r < r_{out}` centred at 0.

    Parameters
    ----------
    r_in, r_out : float
        Radii [length], ``0 < r_in < r_out``.
    h : float
        Element size at the inner circle [length], ``0 < h <= r_out - r_in`` and at
        least 8 edges on the inner circle.
    geometry : {1, 2, 3, 4}
        Order of the geometry (1 straight, 2 quadratic, 3 cubic isoparametric).
    grading : float
        Exponent :math:`g \in [0, 1]` of the size field (module docstring).
    generator : {"structured", "gmsh"}
        ``"structured"`` requires ``grading == 1``.
    cache : bool
        Reuse/store the gmsh mesh in :data:`CACHE_DIR`.
    aspect : float
        Structured only: radial over azimuthal cell size (1 = square cells in
        :math:`(\ln r, \theta)`).
    h_max : float, optional
        Cap on the (radial, for ``"structured"``) element size [length].  A screened
        solution oscillates on the scale :math:`1/\kappa`, so the 1/r grading alone
        under-resolves it far from the hole; ``h_max ~ 0.3/\kappa`` fixes that.
        Structured cells beyond the cap are longer in θ than in r, which suits
        fields whose angular dependence is a low harmonic.

    Returns
    -------
    skfem.MeshTri1 or MeshTri2 or MeshTri3
        With boundaries ``inner`` and ``outer``.
    """
    r_in, r_out, h, geometry, grading, _ = _check_geometry(r_in, r_out, h, geometry,
                                                           grading)
    h_max = _check_h_max(h_max, h)
    if generator == "structured":
        if grading != 1.0:
            raise ParameterError("grading", "the structured generator is log-polar: "
                                            f"grading must be 1, got {grading!r}")
        aspect = require_positive("aspect", aspect)
        m, param, radius = _structured_annulus(r_in, r_out, h, aspect, h_max)
        m = _polar_curve(m, param, radius, geometry)
        if geometry == 1:  # chords, not arcs: parameter-space cells do not apply
            return m
        # the grid's layout lets screening.fem.locator find cells arithmetically
        m._polar = PolarLayout(r_in, r_out,
                               *_structured_layout(r_in, r_out, h, aspect, h_max), param)
        return m
    elif generator == "gmsh":
        m = _gmsh_cached(dict(kind="annulus", r_in=r_in, r_out=r_out, h=h,
                              grading=grading, offset=0.0, h_max=h_max), cache)
    else:
        raise ParameterError("generator", f"must be 'structured' or 'gmsh', got "
                                          f"{generator!r}")
    return curve(m, {"inner": ((0.0, 0.0), r_in), "outer": ((0.0, 0.0), r_out)},
                 geometry)


def disk_with_hole(r_in, r_out, offset, h, geometry=2, grading=1.0, cache=True,
                   h_max=None):
    r"""Disk of radius :math:`r_{out}` (centre 0) minus the hole of radius
    :math:`r_{in}` centred at ``(offset, 0)``; gmsh only.

    Parameters are those of :func:`annulus`, plus ``offset`` [length] with
    ``|offset| + r_in < r_out``.  The size field is graded from the hole centre and
    capped at ``h_max`` [length] when given.
    """
    h_max = _check_h_max(h_max, h)
    r_in, r_out, h, geometry, grading, offset = _check_geometry(
        r_in, r_out, h, geometry, grading, offset)
    m = _gmsh_cached(dict(kind="hole", r_in=r_in, r_out=r_out, h=h, grading=grading,
                          offset=offset, h_max=h_max), cache)
    return curve(m, {"inner": ((offset, 0.0), r_in), "outer": ((0.0, 0.0), r_out)},
                 geometry)


@dataclass(frozen=True)
class PolarLayout:
    """How :func:`annulus` (structured) laid out its grid: radii
    ``r_in * exp(phi * step)`` for ``phi <= n_g`` then ``r_c + (phi - n_g) du``, and
    ``n_theta`` angles; ``param`` is (phi, theta) of every vertex.  Cell
    ``i * n_theta + j`` (+ ``n_r * n_theta`` for the second triangle) covers
    ``i <= phi <= i + 1``, ``j <= theta n_theta / 2 pi <= j + 1``."""

    r_in: float
    r_out: float
    n_theta: int
    n_g: int
    step: float
    r_c: float
    n_u: int
    du: float
    param: np.ndarray

    @property
    def n_r(self):
        return max(1, self.n_g + self.n_u)


def _structured_layout(r_in, r_out, h, aspect=1.0, h_max=None):
    """(n_theta, n_g, step, r_c, n_u, du) of the log-polar grid (see annulus)."""
    n_t = max(8, math.ceil(2 * math.pi * r_in / h))
    step = aspect * 2 * math.pi / n_t  # radial step in log r
    # radial size min(step r, h_max)
    return (n_t, *_radial_layers(r_in, r_out, step, h_max))


def _radial_layers(r_in, r_out, step, h_max):
    """(n_g, step, r_c, n_u, du): geometric layers of log-step ``step`` up to r_c, then
    uniform ones of size ≤ h_max, with r_c on a node layer so that no cell straddles
    the kink of the radius map."""
    r_c = r_out if h_max is None else min(r_out, max(r_in, h_max / step))
    n_g = math.ceil(math.log(r_c / r_in) / step - 1e-9) if r_c > r_in else 0
    if n_g:
        step = math.log(r_c / r_in) / n_g
    n_u = math.ceil((r_out - r_c) / h_max - 1e-9) if r_c < r_out else 0
    du = (r_out - r_c) / n_u if n_u else 0.0
    return n_g, step, r_c, n_u, du


def structured_dofs(r_in, r_out, h, order, aspect=1.0, h_max=None):
    """Number of vector dofs (free and fixed) of a P``order`` field on
    ``annulus(..., generator="structured")``, without building it."""
    n_t, n_g, _, _, n_u, _ = _structured_layout(r_in, r_out, h, aspect, h_max)
    n_r = max(1, n_g + n_u)
    return 2 * (order * n_r + 1) * order * n_t


def _structured_annulus(r_in, r_out, h, aspect=1.0, h_max=None):
    n_t, n_g, step, r_c, n_u, du = _structured_layout(r_in, r_out, h, aspect, h_max)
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
    m = _tri1_with_boundaries(p, t, {"inner": inner, "outer": outer})
    # every node is used, so vertex k of m is grid node k: (phi, theta) per vertex
    Ph, Th = np.meshgrid(phi, theta, indexing="ij")
    return m, np.vstack([Ph.ravel(), Th.ravel()]), radius


def polar_quads(r_in, r_out, n_theta, step, h_max=None):
    r"""Quadrilateral log-polar grid of the annulus with its *exact* cell maps.

    ``n_theta`` angles; radial node layers geometric with log-step ``step`` (up to
    the radius where the radial size would pass ``h_max``), then uniform (the
    layout of :func:`annulus`, ``generator="structured"``).  Cell ``i * n_theta +
    j`` covers layer ``i`` and angle ``j``; its map from the reference square,
    :class:`MappingPolar`, is the polar map itself (``mesh._polar_map``), so curved
    geometry costs nothing at any element order.  Local vertex order (i, j),
    (i+1, j), (i+1, j+1), (i, j+1): every cell has the same orientation in
    parameter space, which keeps facet dofs of any order conforming.

    Returns
    -------
    skfem.MeshQuad1
        With boundaries ``inner``, ``outer`` and the attributes ``_polar_map``
        (:class:`MappingPolar`) and ``_polar_quad`` (:class:`PolarLayout`).
    """
    r_in, r_out = require_annulus(r_in, r_out)
    n_t, n_g, step, r_c, n_u, du = _quad_layout(r_in, r_out, n_theta, step, h_max)
    n_r = n_g + n_u
    layer = np.arange(n_r + 1)
    radii = np.where(layer <= n_g, r_in * np.exp(np.minimum(layer, n_g) * step),
                     r_c + (layer - n_g) * du)
    radii[0], radii[-1] = r_in, r_out
    theta = 2 * math.pi * np.arange(n_t) / n_t
    R, T = np.meshgrid(radii, theta, indexing="ij")
    p = np.vstack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    idx = np.arange((n_r + 1) * n_t).reshape(n_r + 1, n_t)
    t = np.vstack([idx[:-1].ravel(), idx[1:].ravel(),
                   np.roll(idx[1:], -1, axis=1).ravel(),
                   np.roll(idx[:-1], -1, axis=1).ravel()])
    m = MeshQuad1(p, t)
    boundaries = {}
    for name, ring in (("inner", idx[0]), ("outer", idx[-1])):
        found, ok = _facet_index(m, np.vstack([ring, np.roll(ring, -1)]))
        if not ok.all():  # pragma: no cover - construction invariant
            raise ParameterError("mesh", f"boundary {name!r} not on the grid")
        boundaries[name] = np.unique(found).astype(np.int32)
    m = replace(m, _boundaries=boundaries)
    # per cell: r(xi) = A exp(s xi) + c xi on the reference square [0, 1]^2
    geometric = np.arange(n_r) < n_g
    A = np.repeat(radii[:-1], n_t)
    s = np.repeat(np.where(geometric, step, 0.0), n_t)
    c = np.repeat(np.where(geometric, 0.0, np.diff(radii)), n_t)
    m._polar_map = MappingPolar(A, s, c, np.tile(theta, n_r), 2 * math.pi / n_t)
    Ph, Th = np.meshgrid(layer.astype(float), theta, indexing="ij")
    m._polar_quad = PolarLayout(r_in, r_out, n_t, n_g, step, r_c, n_u, du,
                                np.vstack([Ph.ravel(), Th.ravel()]))
    return m


def _quad_layout(r_in, r_out, n_theta, step, h_max):
    n_theta = int(n_theta)
    if n_theta < 3:
        raise ParameterError("n_theta", f"must be >= 3, got {n_theta}")
    step = require_positive("step", step)
    if h_max is not None:
        h_max = require_positive("h_max", h_max)
    return (n_theta, *_radial_layers(r_in, r_out, step, h_max))


def polar_quad_dofs(r_in, r_out, n_theta, step, order, h_max=None):
    """Vector dofs (free and fixed) of a Q``order`` field on :func:`polar_quads`,
    without building it."""
    n_t, n_g, _, _, n_u, _ = _quad_layout(r_in, r_out, n_theta, step, h_max)
    return 2 * (order * (n_g + n_u) + 1) * order * n_t


class MappingPolar:
    r"""The exact polar map of each cell of :func:`polar_quads` (a scikit-fem
    mapping): :math:`r = A e^{s\xi} + c\,\xi`, :math:`\theta = \theta_0 + \Delta\theta
    \,\eta` on the reference square, with per-cell ``A, s, c, theta0`` (``s = 0``
    on the uniform layers, ``c = 0`` on the geometric ones).

    Implements what :class:`skfem.CellBasis` and point evaluation use: ``F``,
    ``DF``, ``invDF``, ``detDF`` (points ``X`` of shape (2, nq) shared by the cells,
    or (2, ncells, nq)) and the closed-form inverse ``invF``.
    """

    def __init__(self, A, s, c, theta0, dtheta):
        self.A, self.s, self.c, self.theta0, self.dtheta = A, s, c, theta0, dtheta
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
        A, s, c, t0 = (v[sel][:, None] for v in (self.A, self.s, self.c, self.theta0))
        xi, eta = (X[0][None], X[1][None]) if X.ndim == 2 else (X[0], X[1])
        e = np.exp(s * xi)
        r = A * e + c * xi
        th = t0 + self.dtheta * eta
        out = (r, A * s * e + c, np.cos(th), np.sin(th))
        # CellBasis asks for invDF once per basis function: keep the last one
        self._cache = (np.array(X), None if tkey is None else tkey.copy(), out)
        return out

    def F(self, X, tind=None):
        r, _, ct, st = self._parts(X, tind)
        return np.array([r * ct, r * st])

    def DF(self, X, tind=None):
        r, dr, ct, st = self._parts(X, tind)
        d = self.dtheta
        return np.array([[dr * ct, -r * d * st], [dr * st, r * d * ct]])

    def detDF(self, X, tind=None):
        r, dr, _, _ = self._parts(X, tind)
        return r * dr * self.dtheta

    def invDF(self, X, tind=None):
        r, dr, ct, st = self._parts(X, tind)
        rd = r * self.dtheta
        return np.array([[ct / dr, st / dr], [-st / rd, ct / rd]])

    def invF(self, x, tind=None):
        """Reference coordinates of points ``x`` (2, ncells, n) in the cells."""
        sel = slice(None) if tind is None else tind
        A, s, c, t0 = (v[sel][:, None] for v in (self.A, self.s, self.c, self.theta0))
        r = np.hypot(x[0], x[1])
        th = np.arctan2(x[1], x[0])
        eta = np.angle(np.exp(1j * (th - t0 - 0.5 * self.dtheta))) / self.dtheta + 0.5
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = np.where(s > 0, np.log(r / A) / np.where(s > 0, s, 1.0),
                          (r - A) / np.where(c != 0, c, 1.0))
        return np.array([xi, eta])


def _polar_curve(m1, param, radius, geometry):
    """Isoparametric mesh whose every node is the exact image of its parameter-space
    position under (phi, theta) -> radius(phi) (cos theta, sin theta).

    Interior edges become arcs and rays, so a field that is smooth in (ln r, theta)
    is approximated as a polynomial in those coordinates: the Cartesian coupling of a
    fast radial variation with the circles' curvature, which otherwise needs a fine
    angular mesh wherever kappa r > 1, is gone.
    """
    if geometry == 1:
        return m1
    cls = {2: MeshTri2, 3: MeshTri3, 4: MeshTri4}[geometry]
    m = cls.from_mesh(MeshTri1(m1.p, m1.t))
    m = replace(m, _boundaries=dict(m1.boundaries))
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


def _facet_index(mesh, pairs):
    """Indices into ``mesh.facets`` of the vertex pairs ``pairs`` (shape (2, n))."""
    n = mesh.nvertices
    key = lambda f: np.sort(f, axis=0)[0].astype(np.int64) * n + np.sort(f, axis=0)[1]
    mkeys = key(mesh.facets)
    order = np.argsort(mkeys)
    want = key(np.asarray(pairs))
    pos = np.searchsorted(mkeys, want, sorter=order)
    pos = np.clip(pos, 0, len(order) - 1)
    found = order[pos]
    ok = mkeys[found] == want
    return found, ok


def _tri1_with_boundaries(p, t, boundary_pairs):
    """MeshTri1 with only the used points and named boundaries from vertex pairs."""
    used = np.unique(t)
    remap = np.full(p.shape[1], -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    m = MeshTri1(np.ascontiguousarray(p[:2, used]),
                  np.ascontiguousarray(np.sort(remap[t], axis=0)))
    boundaries = {}
    for name, pairs in boundary_pairs.items():
        pairs = remap[np.asarray(pairs)]
        if (pairs < 0).any():
            raise ParameterError("mesh", f"boundary {name!r} uses nodes of no triangle")
        found, ok = _facet_index(m, pairs)
        if not ok.all():
            raise ParameterError("mesh", f"boundary {name!r}: {int((~ok).sum())} line "
                                         "elements are not edges of the triangles")
        boundaries[name] = np.unique(found).astype(np.int32)
    return replace(m, _boundaries=boundaries)


# --------------------------------------------------------------------------- curving
def curve(mesh, circles, geometry):
    """Isoparametric copy of a straight mesh with boundary nodes on circles.

    Parameters
    ----------
    mesh : skfem.MeshTri1
        Straight-sided mesh with the boundaries named in ``circles``.
    circles : dict
        ``name -> ((cx, cy), radius)``: the circle that boundary approximates.
    geometry : {1, 2, 3, 4}
        Target order; 1 returns ``mesh`` unchanged.

    Notes
    -----
    Each boundary edge between corner vertices at angles :math:`\\theta_a, \\theta_b`
    gets its edge nodes at :math:`\\theta_a + s(\\theta_b - \\theta_a)` on the circle,
    with :math:`s` the node's fraction along the chord; this is orientation-free.
    """
    if geometry == 1:
        return mesh
    cls = {2: MeshTri2, 3: MeshTri3, 4: MeshTri4}[geometry]
    m = cls.from_mesh(MeshTri1(mesh.p, np.ascontiguousarray(np.sort(mesh.t, axis=0))))
    m = replace(m, _boundaries=dict(mesh.boundaries or {}))
    x = m.doflocs.copy()
    for name, (centre, radius) in circles.items():
        facets = m.boundaries[name]
        c = np.asarray(centre, dtype=float)[:, None]
        a, b = m.p[:, m.facets[0, facets]], m.p[:, m.facets[1, facets]]
        ta = np.arctan2(a[1] - c[1], a[0] - c[0])
        dt = np.angle(np.exp(1j * (np.arctan2(b[1] - c[1], b[0] - c[0]) - ta)))
        ab = b - a
        ab2 = np.sum(ab * ab, axis=0)
        # in 2D the edge nodes are scikit-fem's facet dofs (1 row for P2, 2 for P3)
        edofs = m.dofs.facet_dofs[:, facets]
        for row in range(edofs.shape[0]):
            nodes = edofs[row]
            s = np.sum((x[:, nodes] - a) * ab, axis=0) / ab2
            ang = ta + s * dt
            x[:, nodes] = c + radius * np.vstack([np.cos(ang), np.sin(ang)])
        # the vertices themselves onto the circle too (gmsh puts them there already,
        # to ~1e-16; this removes any file rounding)
        for v in (m.facets[0, facets], m.facets[1, facets]):
            ang = np.arctan2(x[1, v] - c[1], x[0, v] - c[0])
            x[:, v] = c + radius * np.vstack([np.cos(ang), np.sin(ang)])
    return replace(m, doflocs=x)


# --------------------------------------------------------------------------- gmsh
def _cache_path(params):
    text = json.dumps(params, sort_keys=True)
    digest = hashlib.sha1(text.encode()).hexdigest()[:16]
    return CACHE_DIR / f"{params['kind']}-{digest}.msh"


def _gmsh_cached(params, cache):
    path = _cache_path(params)
    if cache and path.exists():
        return load(path, _straight=True)
    mesh_io = _gmsh_generate(**params)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.msh")
        mesh_io.write(tmp, file_format="gmsh22", binary=True)
        os.replace(tmp, path)
    return _from_meshio(mesh_io, _straight=True)


def _gmsh_generate(kind, r_in, r_out, h, grading, offset, h_max=None):
    """Straight-sided gmsh mesh as a :class:`meshio.Mesh` with physical groups."""
    import gmsh
    import meshio

    # share a gmsh session the caller may have open: only initialise and
    # finalise one we own; "-v 0" keeps gmsh off stdout (the CLI owns it with --json)
    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    previous = gmsh.model.getCurrent() if not own else None
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("screening-scene")
        occ = gmsh.model.occ
        cx = offset if kind == "hole" else 0.0
        outer = occ.addDisk(0, 0, 0, r_out, r_out)
        hole = occ.addDisk(cx, 0, 0, r_in, r_in)
        occ.cut([(2, outer)], [(2, hole)])
        occ.synchronize()
        curves = gmsh.model.getEntities(1)
        inner_c, outer_c = [], []
        for _, tag in curves:
            xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(1, tag)
            (inner_c if xmax - xmin < 2 * r_in * 1.0001 else outer_c).append(tag)
        surf = [t for _, t in gmsh.model.getEntities(2)]
        gmsh.model.addPhysicalGroup(1, inner_c, _TAGS["inner"], "inner")
        gmsh.model.addPhysicalGroup(1, outer_c, _TAGS["outer"], "outer")
        gmsh.model.addPhysicalGroup(2, surf, _TAGS["domain"], "domain")
        f = gmsh.model.mesh.field.add("MathEval")
        size = f"{h!r}*Max(Sqrt((x-({cx!r}))^2+y^2)/{r_in!r},1)^{grading!r}"
        if h_max is not None:
            size = f"Min({size},{h_max!r})"
        gmsh.model.mesh.field.setString(f, "F", size)
        gmsh.model.mesh.field.setAsBackgroundMesh(f)
        for opt in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints",
                    "MeshSizeFromCurvature"):
            gmsh.option.setNumber(f"Mesh.{opt}", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        p = coords.reshape(-1, 3)
        order = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        order[tags.astype(np.int64)] = np.arange(len(tags))
        cells, phys = [], []
        for dim, name, ctype, nn in ((1, "inner", "line", 2), (1, "outer", "line", 2),
                                     (2, "domain", "triangle", 3)):
            conn = []
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, _TAGS[name]):
                types, _, nodes = gmsh.model.mesh.getElements(dim, ent)
                for et, nd in zip(types, nodes):
                    conn.append(order[nd.astype(np.int64)].reshape(-1, nn))
            conn = np.vstack(conn)
            cells.append((ctype, conn))
            phys.append(np.full(len(conn), _TAGS[name], dtype=np.int32))
    finally:
        if own:
            gmsh.finalize()
        else:
            gmsh.model.remove()
            if previous:
                gmsh.model.setCurrent(previous)
    return meshio.Mesh(
        p, cells,
        cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
        field_data={"inner": np.array([_TAGS["inner"], 1]),
                    "outer": np.array([_TAGS["outer"], 1]),
                    "domain": np.array([_TAGS["domain"], 2])})


# --------------------------------------------------------------------------- loading
def load(path, geometry=None, circles=None, _straight=False):
    """Load any meshio-readable triangle mesh with line sets ``inner`` and ``outer``.

    Parameters
    ----------
    path : str or Path
        gmsh ``.msh`` (physical names), ``.xdmf``/``.vtu`` with cell sets, ...
        Linear (``triangle``/``line``) or quadratic (``triangle6``/``line3``) cells.
    geometry : {None, 1, 2, 3}
        ``None`` keeps the file's order.  2 or 3 re-curves the boundaries onto the
        circles in ``circles`` (``name -> ((cx, cy), r)``); without ``circles`` a
        circle is fitted to each boundary's vertices and must fit to 1e-8.

    Returns
    -------
    skfem.MeshTri1, MeshTri2 or MeshTri3
        Boundaries ``inner`` and ``outer`` (facet indices of the new numbering).

    Raises
    ------
    ParameterError
        The file is missing, has no triangles, or lacks ``inner``/``outer``.
    """
    import meshio

    path = Path(path)
    if not path.exists():
        raise ParameterError("mesh", f"file not found: {path}")
    try:
        # meshio's gmsh reader prints stray newlines; stdout belongs to the CLI
        with contextlib.redirect_stdout(io.StringIO()):
            mio = meshio.read(path)
    except Exception as exc:  # meshio raises many types; report them as one
        raise ParameterError("mesh", f"cannot read {path}: {exc}") from None
    m = _from_meshio(mio, _straight=_straight)
    if geometry is None or geometry == 1 and not isinstance(m, MeshTri2):
        return m
    if isinstance(geometry, bool) or geometry not in (1, 2, 3, 4):
        raise ParameterError("geometry", f"must be 1, 2, 3 or 4, got {geometry!r}")
    straight = MeshTri1(m.p, m.t)
    straight = replace(straight, _boundaries=dict(m.boundaries))
    if geometry == 1:
        return straight
    if circles is None:
        circles = {name: _fit_circle(straight.p[:, np.unique(straight.facets[:, f])],
                                     name) for name, f in m.boundaries.items()}
    return curve(straight, circles, geometry)


def _fit_circle(x, name):
    A = np.vstack([2 * x[0], 2 * x[1], np.ones(x.shape[1])]).T
    rhs = x[0] ** 2 + x[1] ** 2
    (cx, cy, c), *_ = np.linalg.lstsq(A, rhs, rcond=None)
    r = math.sqrt(c + cx * cx + cy * cy)
    resid = np.max(np.abs(np.hypot(x[0] - cx, x[1] - cy) - r))
    if resid > 1e-8 * r:
        raise ParameterError("circles", f"boundary {name!r} is not a circle (residual "
                                        f"{resid:.3g}); pass circles= to curve it")
    return (cx, cy), r


def _named_line_sets(mio):
    """name -> list of (block index, cell indices) for line blocks."""
    sets = {}
    phys = mio.cell_data.get("gmsh:physical")
    if phys is not None and mio.field_data:
        for name, (tag, dim) in ((k, v[:2]) for k, v in mio.field_data.items()):
            if int(dim) != 1:
                continue
            for i, block in enumerate(mio.cells):
                if block.type in ("line", "line3"):
                    idx = np.nonzero(np.asarray(phys[i]) == tag)[0]
                    if len(idx):
                        sets.setdefault(name, []).append((i, idx))
    for name, blocks in (mio.cell_sets or {}).items():
        for i, idx in enumerate(blocks):
            if idx is not None and len(idx) and mio.cells[i].type in ("line", "line3"):
                sets.setdefault(name, []).append((i, np.asarray(idx)))
    return sets


def _from_meshio(mio, _straight=False):
    tri = [b for b in mio.cells if b.type in ("triangle", "triangle6")]
    if not tri:
        raise ParameterError("mesh", "has no triangle or triangle6 cells")
    if len({b.type for b in tri}) > 1:
        raise ParameterError("mesh", "mixes linear and quadratic triangles")
    t_all = np.vstack([b.data for b in tri]).T
    sets = _named_line_sets(mio)
    missing = [n for n in BOUNDARIES if n not in sets]
    if missing:
        raise ParameterError("mesh", f"needs boundary line sets named 'inner' and "
                                     f"'outer'; missing {missing} (found "
                                     f"{sorted(sets)})")
    pairs = {name: np.hstack([mio.cells[i].data[idx][:, :2].T for i, idx in blocks])
             for name, blocks in sets.items() if name in BOUNDARIES}
    p = np.asarray(mio.points, dtype=float).T
    straight = _tri1_with_boundaries(p, t_all[:3], pairs)
    if tri[0].type == "triangle" or _straight:
        return straight
    # quadratic file: keep its mid-edge nodes (on the file's curves) by matching
    # each triangle6 edge node to the rebuilt MeshTri2's edge dofs.
    m = MeshTri2.from_mesh(MeshTri1(straight.p, straight.t))
    m = replace(m, _boundaries=dict(straight.boundaries))
    used = np.unique(t_all[:3])
    remap = np.full(p.shape[1], -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    corners = remap[t_all[:3]]
    x = m.doflocs.copy()
    n = m.nvertices
    mkeys = np.sort(m.facets, axis=0)
    mkeys = mkeys[0].astype(np.int64) * n + mkeys[1]
    order = np.argsort(mkeys)
    for a, b, mid in ((0, 1, 3), (1, 2, 4), (2, 0, 5)):
        e = np.sort(corners[[a, b]], axis=0)
        k = e[0] * n + e[1]
        f = order[np.searchsorted(mkeys, k, sorter=order)]
        x[:, m.dofs.facet_dofs[0, f]] = p[:2, t_all[mid]]
    return replace(m, doflocs=x)
