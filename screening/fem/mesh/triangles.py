r"""Triangle meshes: the isoparametric classes, boundaries from vertex pairs, and
curving a straight mesh's boundaries onto circles.

scikit-fem has straight (:class:`~skfem.MeshTri1`) and quadratic
(:class:`~skfem.MeshTri2`) triangle meshes; :class:`MeshTri3` and :class:`MeshTri4`
add cubic and quartic geometry.  :func:`curve` places the edge nodes of boundary
edges on their circles (equal angles along the arc); interior edges stay straight.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Type

import numpy as np
from skfem import MeshTri1, MeshTri2
from skfem.element import Element, ElementTriP3, ElementTriP4

from screening.errors import ParameterError

__all__ = ["MeshTri3", "MeshTri4", "ISOPARAMETRIC", "facet_index",
           "tri1_with_boundaries", "curve"]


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


#: Mesh class of each curved geometry order.
ISOPARAMETRIC = {2: MeshTri2, 3: MeshTri3, 4: MeshTri4}


def facet_index(mesh, pairs):
    """Indices into ``mesh.facets`` of the vertex pairs ``pairs`` (shape (2, n))."""
    n = mesh.nvertices

    def key(f):
        return np.sort(f, axis=0)[0].astype(np.int64) * n + np.sort(f, axis=0)[1]

    mkeys = key(mesh.facets)
    order = np.argsort(mkeys)
    want = key(np.asarray(pairs))
    pos = np.searchsorted(mkeys, want, sorter=order)
    pos = np.clip(pos, 0, len(order) - 1)
    found = order[pos]
    ok = mkeys[found] == want
    return found, ok


def tri1_with_boundaries(p, t, boundary_pairs):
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
        found, ok = facet_index(m, pairs)
        if not ok.all():
            raise ParameterError("mesh", f"boundary {name!r}: {int((~ok).sum())} line "
                                         "elements are not edges of the triangles")
        boundaries[name] = np.unique(found).astype(np.int32)
    return replace(m, _boundaries=boundaries)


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
    cls = ISOPARAMETRIC[geometry]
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
