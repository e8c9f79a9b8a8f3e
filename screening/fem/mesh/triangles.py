r"""Triangle meshes: the isoparametric classes, boundaries from vertex pairs, and
curving a straight mesh's boundaries onto circles.

scikit-fem has straight (:class:`~skfem.MeshTri1`) and quadratic
(:class:`~skfem.MeshTri2`) triangle meshes; :class:`MeshTri3` to :class:`MeshTri6`
add cubic to sextic geometry.  :func:`curve` maps every node of each triangle with a
boundary edge through an exact blending of the circle into the triangle
(:mod:`screening.fem.mesh.blending`), so that the geometry error converges at the
element's own rate; interior edges stay straight.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Type

import numpy as np
from skfem import MeshTri1, MeshTri2
from skfem.element import Element, ElementTriP3, ElementTriP4

from screening.errors import ParameterError
from screening.fem.lagrange import tri_element
from screening.fem.mesh.blending import blend_nodes, edge_nodes

__all__ = ["MeshTri3", "MeshTri4", "MeshTri5", "MeshTri6", "ISOPARAMETRIC", "CURVINGS",
           "facet_index",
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


@dataclass(repr=False)
class MeshTri5(MeshTri2):
    """A quintic (21-node) isoparametric triangle mesh (as :class:`MeshTri3`, with
    :class:`~screening.fem.lagrange.ElementTriP` of order 5 as the mapping element)."""

    elem: Type[Element] = tri_element(5)
    sort_t: bool = True


@dataclass(repr=False)
class MeshTri6(MeshTri2):
    """A sextic (28-node) isoparametric triangle mesh (as :class:`MeshTri5`, order 6)."""

    elem: Type[Element] = tri_element(6)
    sort_t: bool = True


#: Mesh class of each curved geometry order.
ISOPARAMETRIC = {2: MeshTri2, 3: MeshTri3, 4: MeshTri4, 5: MeshTri5, 6: MeshTri6}
#: How :func:`curve` places the nodes of boundary triangles.
CURVINGS = ("blend", "edges")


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


def curve(mesh, circles, geometry, curving="blend"):
    """Isoparametric copy of a straight mesh with its boundaries on circles.

    Parameters
    ----------
    mesh : skfem.MeshTri1
        Straight-sided mesh with the boundaries named in ``circles``.
    circles : dict
        ``name -> ((cx, cy), radius)`` [length]: the circle that boundary approximates.
    geometry : {1, 2, 3, 4, 5, 6}
        Target order; 1 returns ``mesh`` unchanged.
    curving : {"blend", "edges"}
        ``"blend"`` (default): every node of a triangle with a boundary edge is the
        image of its reference position under the exact blending map
        (:func:`screening.fem.mesh.blending.blend_nodes`): geometry error
        :math:`O(h^{p+1})` with derivatives that scale as the element's.
        ``"edges"``: only the boundary-edge nodes go onto the circle, interior nodes
        stay where straight interpolation puts them (the earlier curving,
        kept to measure against: P4 converges as about h^3.4 on it).

    Notes
    -----
    Boundary vertices are first projected radially onto their circles (gmsh puts them
    there to ~1e-16; this removes any file rounding) and every other node is placed
    from the projected vertices.
    """
    if isinstance(geometry, bool) or geometry not in (1, *ISOPARAMETRIC):
        raise ParameterError("geometry", f"must be 1-6, got {geometry!r}")
    if curving not in CURVINGS:
        raise ParameterError("curving", f"must be one of {CURVINGS}, got {curving!r}")
    if geometry == 1:
        return mesh
    cls = ISOPARAMETRIC[geometry]
    m = cls.from_mesh(MeshTri1(mesh.p, np.ascontiguousarray(np.sort(mesh.t, axis=0))))
    m = replace(m, _boundaries=dict(mesh.boundaries or {}))
    place = blend_nodes if curving == "blend" else edge_nodes
    return replace(m, doflocs=place(m, circles))
