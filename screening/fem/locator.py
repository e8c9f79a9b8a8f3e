r"""Locating points in a (curved) scikit-fem mesh, and probe matrices.

On the structured polar meshes of :mod:`screening.fem.mesh` the cell follows from
(ln r, theta) arithmetic (the quadrilaterals of ``polar_quads`` also invert their
exact map in closed form).  Elsewhere a point is located in O(log N): a trapezoid-map search (matplotlib's
``TriFinder``) on the straight corner triangulation gives a first cell; on curved
(isoparametric) meshes the point can lie beyond a curved edge of that cell, so its
edge neighbours and then the cells with the nearest centroids and boundary facets are
tried, each by a Newton inverse of the cell map (``MappingIsoparametric.invDF``).
Points in the slivers between a chord and its arc are extrapolated from the nearest
cell when they are within 1e-3 of its size.  scikit-fem's own ``Basis.probes``
maps every point into every candidate cell (memory O(points x cells)) and raises
for points between a chord and the true circle, and ``MeshTri2.element_finder`` is
not implemented; hence this module.

:class:`PointLocator` needs only a mesh and a scalar basis: it serves
:class:`screening.fem.solution.Solution` (evaluation, fluxes) and
:func:`screening.analysis.cg_field.onto_mesh` (particles onto a finite-element space).
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse as sp

from screening.errors import ParameterError
from screening.fem.mesh.quads import PolarQuadMesh
from screening.fem.mesh.structured import PolarTriangles

__all__ = ["PointLocator"]


class PointLocator:
    """Point location and probe matrices on ``mesh`` for the scalar ``basis``.

    Parameters
    ----------
    mesh : skfem.MeshTri1 or MeshTri2/3/4, or a polar mesh of :mod:`screening.fem.mesh`
    basis : skfem.CellBasis
        Scalar basis on ``mesh`` (any order).
    """

    def __init__(self, mesh, basis):
        self.mesh, self.basis = mesh, basis

    @functools.cached_property
    def _trifinder(self):
        """(trapezoid-map finder of the corner triangulation, KD-tree of the cell
        centroids, edge neighbours (3, nel; -1 on the boundary), KD-tree of the
        boundary facets' midpoints, their cells), built on first use."""
        import matplotlib.tri as mtri
        from scipy.spatial import cKDTree

        m = self.mesh
        tri = mtri.Triangulation(m.p[0], m.p[1], m.t.T)
        centroids = m.p[:, m.t].mean(axis=1)
        # edge neighbours of each cell (-1 on the boundary)
        f2t = m.f2t[:, m.t2f]  # (2, 3, nel): the two cells of each facet
        me = np.arange(m.t.shape[1])
        nbr = np.where(f2t[0] == me, f2t[1], f2t[0])
        bf = m.boundary_facets()
        mid = 0.5 * (m.p[:, m.facets[0, bf]] + m.p[:, m.facets[1, bf]])
        return (tri.get_trifinder(), cKDTree(centroids.T), nbr, cKDTree(mid.T),
                m.f2t[0, bf])

    def _newton(self, x, cells, iters=12, X0=None):
        """Reference coordinates of points x (2, n) in cells, from ``X0`` or the
        affine (corner) barycentric coordinates; converged flag."""
        m = self.mesh
        mapping = self.basis.mapping
        if X0 is not None:
            X = X0[:, :, None]
        else:
            X = _affine_inverse(m.p[:, m.t[:, cells]], x)[:, :, None]
        ok = np.ones(len(cells), dtype=bool)
        if mapping.__class__.__name__ == "MappingAffine":
            return X, ok
        # cells whose nodes sit at their affine positions (the interior of gmsh
        # meshes) need no Newton step
        curved = self._curved_cells[cells]
        if not curved.any():
            return X, ok
        ok[curved] = False
        # iterate each point until its own step is small (a batch-wide test
        # would keep every point iterating for the slowest one: the mapping
        # evaluations of a P4 geometry dominate point location)
        active = np.nonzero(curved)[0]
        for _ in range(iters):
            if not len(active):
                break
            Xa, cc = X[:, active], cells[active]
            F = mapping.F(Xa, tind=cc)
            invDF = mapping.invDF(Xa, tind=cc)
            dX = np.einsum("ijkl,jkl->ikl", invDF, x[:, active, None] - F)
            X[:, active] = Xa + dX
            # quadratic convergence: after a step of 1e-8 the error is ~1e-16
            done = np.abs(dX).max(axis=(0, 2)) < 1e-8
            ok[active[done]] = True
            active = active[~done]
        return X, ok

    @functools.cached_property
    def _curved_cells(self):
        """Boolean per cell: is its isoparametric map not affine?"""
        m = self.mesh
        if not hasattr(m, "doflocs") or m.doflocs.shape[1] == m.nvertices:
            return np.zeros(m.t.shape[1], dtype=bool)
        elem = m.elem()
        X = np.asarray(elem.doflocs, dtype=float).T  # (2, nb)
        p0 = m.p[:, m.t[0]]
        A1 = m.p[:, m.t[1]] - p0
        A2 = m.p[:, m.t[2]] - p0
        affine = p0[:, None, :] + A1[:, None, :] * X[0][:, None] \
            + A2[:, None, :] * X[1][:, None]  # (2, nb, nel)
        actual = m.doflocs[:, m.dofs.element_dofs]  # (2, nb, nel)
        size = np.hypot(*A1)
        dev = np.abs(actual - affine).max(axis=(0, 1))
        return dev > 1e-12 * size

    def _locate_polar(self, x, lay):
        """Structured polar grid: the cell from (ln r, theta) arithmetic, the
        reference point from the parameter-space triangle, then Newton on the curved
        map (it starts within the map's interpolation error, so 1-3 steps)."""
        r, th, rr, inside, phi = _polar_coordinates(x, lay)
        n_r, n_t = lay.n_r, lay.n_theta
        i = np.clip(np.floor(phi), 0, n_r - 1).astype(np.int64)
        u = phi - i
        tv = th * n_t / (2 * np.pi)
        j = np.mod(np.floor(tv), n_t).astype(np.int64)
        v = tv - np.floor(tv)
        flip = (i + j) % 2 == 1
        second = np.where(flip, u + v > 1, u > v)
        cells = np.where(second, n_r * n_t, 0) + i * n_t + j
        P = lay.param[:, self.mesh.t[:, cells]]  # (2, 3, n)
        P[1] = th + np.angle(np.exp(1j * (P[1] - th)))  # unwrap across the seam
        X0 = _affine_inverse(P, np.vstack([phi, th]))
        X, ok = self._newton(x, cells, X0=X0)
        X = X[:, :, 0]
        # a point on a boundary circle may sit a hair outside the discrete arc
        # (which interpolates the circle): extrapolate from its cell, as the
        # general search does within 1e-3 of the cell size
        rim = (np.abs(r - lay.r_in) < 1e-6 * lay.r_in) | \
            (np.abs(r - lay.r_out) < 1e-6 * lay.r_out)
        good = inside & ok & (self._inside(X, tol=1e-9) | (rim & self._inside(X, 1e-3)))
        cells = np.where(good, cells, -1)
        X = np.where(good, X, 0.0)[:, :, None]
        # near a cell edge the curved map can put a point in the neighbour of its
        # parameter-space cell: those few go through the general search
        redo = np.nonzero(inside & ~good)[0]
        if len(redo):
            c2, X2 = self._locate_general(x[:, redo])
            cells[redo], X[:, redo] = c2, X2
        return cells, X

    def locate(self, x):
        """Cell index (-1 outside) and reference coordinates of points ``x`` (2, n).

        On a structured polar mesh (:func:`screening.fem.mesh.annulus`, curved) the
        cell follows from (ln r, theta) arithmetic.  Otherwise the straight corner
        triangulation finds a first cell in O(log N); on curved meshes a point can
        lie beyond a curved edge of that cell, so its edge neighbours and then the
        cells with the nearest centroids are tried, each by a Newton inverse of the
        isoparametric map.
        """
        x = np.asarray(x, dtype=float)
        if isinstance(self.mesh, PolarQuadMesh):
            return self._locate_polar_quad(x, self.mesh.polar_layout)
        if isinstance(self.mesh, PolarTriangles):
            return self._locate_polar(x, self.mesh.polar_layout)
        return self._locate_general(x)

    def _locate_polar_quad(self, x, lay):
        """Polar quadrilaterals (:func:`screening.fem.mesh.polar_quads`, and their Möbius
        images :func:`screening.fem.mesh.eccentric_quads`): the cell from
        (ln r, theta) arithmetic, the reference point from the closed-form inverse
        of the exact polar map (no Newton, no search)."""
        # eccentric meshes: the layout is that of the Möbius image annulus
        mob = getattr(self.mesh, "mobius", None)
        r, th, rr, inside, phi = _polar_coordinates(x if mob is None else mob.to_image(x), lay)
        if lay.radii is None:
            i = np.clip(np.floor(phi), 0, lay.n_r - 1).astype(np.int64)
            j = np.mod(np.floor(th * lay.n_theta / (2 * np.pi)), lay.n_theta).astype(np.int64)
        else:  # a grid on given nodes (graded): search the sorted node arrays
            i = np.clip(np.searchsorted(lay.radii, rr, side="right") - 1, 0, lay.n_r - 1)
            j = np.clip(np.searchsorted(lay.angles, th, side="right") - 1, 0, lay.n_theta - 1)
            # angles before the first node belong to the last cell (it wraps past 2 pi)
            j = np.where(th < lay.angles[0], lay.n_theta - 1, j)
        cells = i * lay.n_theta + j
        xc = np.vstack([rr * np.cos(th), rr * np.sin(th)])
        X = self.basis.mapping.invF((xc if mob is None else mob.from_image(xc))[:, :, None],
                                    tind=cells)
        X = np.clip(X, 0.0, 1.0)  # rounding at cell edges
        cells = np.where(inside, cells, -1)
        X = np.where(inside[None, :, None], X, 0.0)
        return cells, X

    def _locate_general(self, x):
        finder, tree, nbr, btree, bcell = self._trifinder
        first = np.asarray(finder(x[0], x[1]), dtype=np.int64)
        cells = np.full(x.shape[1], -1, dtype=np.int64)
        X = np.zeros((2, x.shape[1], 1))

        def attempt(idx, cand):
            ok_c = cand >= 0
            idx, cand = idx[ok_c], cand[ok_c]
            if not len(idx):
                return
            Xc, ok = self._newton(x[:, idx], cand)
            good = ok & self._inside(Xc[:, :, 0], tol=1e-9)
            cells[idx[good]] = cand[good]
            X[:, idx[good]] = Xc[:, good]

        attempt(np.arange(x.shape[1]), first)
        miss = np.nonzero((cells < 0) & (first >= 0))[0]
        for j in range(3):
            todo = miss[cells[miss] < 0]
            attempt(todo, nbr[j, first[todo]])
        miss = np.nonzero(cells < 0)[0]
        if len(miss):
            k = min(8, self.mesh.t.shape[1])
            _, near = tree.query(x[:, miss].T, k=k)
            # cells of the nearest boundary facets: long thin boundary cells of graded
            # meshes can be far from a point by their centroid
            _, nb = btree.query(x[:, miss].T, k=min(3, len(bcell)))
            near = np.hstack([bcell[np.asarray(nb).reshape(len(miss), -1)],
                              np.asarray(near).reshape(len(miss), -1)])
            for j in range(near.shape[1]):
                todo = cells[miss] < 0
                if not todo.any():
                    break
                attempt(miss[todo], near[todo, j])
            # points just outside the discrete boundary (e.g. on the true circle,
            # which the P2/P3 edge only interpolates): extrapolate from the nearest
            # cell when they are within 1e-3 of its size
            todo = miss[cells[miss] < 0]
            if len(todo):
                best = np.full(len(todo), np.inf)
                pos = np.nonzero(np.isin(miss, todo))[0]
                for j in range(near.shape[1]):
                    cand = near[pos, j]
                    Xc, ok = self._newton(x[:, todo], cand)
                    Xr = Xc[:, :, 0]
                    excess = np.maximum.reduce([-Xr[0], -Xr[1], Xr[0] + Xr[1] - 1,
                                                np.zeros(len(todo))])
                    better = ok & (excess < best) & (excess < 1e-3)
                    best[better] = excess[better]
                    cells[todo[better]] = cand[better]
                    X[:, todo[better]] = Xc[:, better]
        return cells, X

    @staticmethod
    def _inside(X, tol):
        return (X[0] >= -tol) & (X[1] >= -tol) & (X[0] + X[1] <= 1 + tol)

    def probe(self, x):
        """Sparse matrices ``(P, Px, Py)``: values and x/y-derivatives of the scalar
        basis at points ``x`` (2, n); rows of points outside the domain are NaN."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[0] != 2:
            raise ParameterError("x", f"points must have shape (2, n), got {x.shape}")
        cells, X = self.locate(x)
        n = x.shape[1]
        inside = cells >= 0
        c = cells[inside]
        Xi = X[:, inside]
        b = self.basis
        vals, gx, gy = [], [], []
        for k in range(b.Nbfun):
            f = b.elem.gbasis(b.mapping, Xi, k, tind=c)[0]
            vals.append(np.asarray(f).reshape(-1))
            gx.append(f.grad[0].reshape(-1))
            gy.append(f.grad[1].reshape(-1))
        rows = np.tile(np.nonzero(inside)[0], b.Nbfun)
        cols = b.element_dofs[:, c].ravel()
        shape = (n, b.N)
        mats = [sp.csr_matrix((np.concatenate(v), (rows, cols)), shape=shape)
                for v in (vals, gx, gy)]
        nanrows = np.where(inside, 0.0, np.nan)
        return tuple(_RowNaN(m, nanrows) for m in mats)


def _affine_inverse(corners, x):
    """Barycentric (reference) coordinates of points ``x`` (2, n) in the straight
    triangles ``corners`` (2, 3, n)."""
    p0 = corners[:, 0]
    A = np.stack([corners[:, 1] - p0, corners[:, 2] - p0], axis=1)
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    r = x - p0
    return np.vstack([(A[1, 1] * r[0] - A[0, 1] * r[1]) / det,
                      (-A[1, 0] * r[0] + A[0, 0] * r[1]) / det])


class _RowNaN:
    """A sparse probe matrix whose products are NaN on rows outside the domain."""

    def __init__(self, m, nanrows):
        self.m, self.nanrows = m, nanrows

    def __matmul__(self, v):
        return self.m @ v + self.nanrows


def _polar_coordinates(x, lay):
    """(r, θ ∈ [0, 2π), r clipped to the annulus, inside, φ) of points ``x`` (2, n) on
    a polar layout: φ is the radial layer coordinate (integer part: the layer),
    geometric up to ``lay.r_c``, uniform beyond."""
    r = np.hypot(x[0], x[1])
    th = np.mod(np.arctan2(x[1], x[0]), 2 * np.pi)
    inside = (r >= lay.r_in * (1 - 1e-12)) & (r <= lay.r_out * (1 + 1e-12))
    rr = np.clip(r, lay.r_in, lay.r_out)
    if lay.radii is not None:  # given nodes: no layer arithmetic (the caller searches)
        return r, th, rr, inside, None
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(rr <= lay.r_c, np.log(rr / lay.r_in) / lay.step,
                       lay.n_g + (rr - lay.r_c) / (lay.du if lay.du else 1.0))
    return r, th, rr, inside, phi
