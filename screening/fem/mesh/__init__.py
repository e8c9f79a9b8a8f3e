r"""Meshes of the scene domains: annuli and disks with an off-centre hole.

Every mesh returned here is a scikit-fem mesh whose boundary facets are
tagged ``inner`` (the circle of radius :math:`r_{in}` carrying the load) and
``outer`` (the fixed wall :math:`r = r_{out}`, centred at the origin).

Geometry order.  ``geometry=1`` gives straight-sided triangles (polygonal circles,
which limits any element to :math:`O(h^2)` in L2).  ``geometry=2`` to ``6`` are
isoparametric :class:`MeshTri2` to :class:`MeshTri6`.  On gmsh meshes and loaded files
every node of a triangle with a boundary edge is placed by an exact blending of the
circle into that triangle (:mod:`screening.fem.mesh.blending`) and interior edges stay
straight; on the structured annulus every node is the exact polar image of its
(ln r, θ) position, so interior edges are arcs and rays too.  Use ``geometry = order``
of the field element for optimal rates (P_p on geometry p: L2 :math:`O(h^{p+1})`).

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
    the straight-sided mesh is cached in :func:`cache_dir` (``$SCREENING_MESH_CACHE``,
    else ``~/.cache/screening/meshes``; gmsh 2.2 ``.msh`` written by meshio, file
    name = hash of the parameters) and reloaded through :func:`load`, so the cache
    exercises the same path as a user's file.

Pitfalls handled (docs/physics.md, "Field notes"): unused circle-centre nodes are dropped; the
quadratic/cubic mesh is rebuilt from corner nodes with sorted connectivity so boundary
tags and P3 conformity survive; boundary facets are matched by their corner vertices
after renumbering.

Polar quadrilaterals (:func:`polar_quads`): the log-polar grid as quadrilaterals
with their exact polar map (a :class:`PolarQuadMesh`), for Q_p of any order;
:func:`eccentric_quads` carries them onto a disk with an off-centre hole by a Möbius
map (an :class:`EccentricQuadMesh`, exact geometry too); :func:`eccentric_grid` does so
on graded image nodes (:class:`ImageGrading`: angles and layers from the map's metric
and the field's length scale, :mod:`screening.fem.mesh.grading`).

Modules: ``domains`` (annulus, disk with hole, size field), ``structured`` (the
log-polar triangle annulus), ``quads`` (polar quadrilaterals and their map), ``eccentric``
(their Möbius image), ``grading`` (graded image nodes),
``layout`` (grid layouts and dof counts), ``triangles`` (isoparametric classes,
boundaries, curving), ``blending`` (node positions of curved boundary triangles), ``gmsh_mesh`` (gmsh generation), ``cache`` (the mesh cache),
``files`` (loading files).  This package's namespace re-exports their public names.
"""


from screening.fem.mesh.cache import cache_dir
from screening.fem.mesh.domains import annulus, disk_with_hole, mesh_size
from screening.fem.mesh.eccentric import (EccentricQuadMesh, MappingMobius, MobiusMap,
                                          eccentric_dofs, eccentric_grid, eccentric_quads)
from screening.fem.mesh.grading import ImageGrading, LengthScale
from screening.fem.mesh.files import load
from screening.fem.mesh.layout import PolarLayout, polar_quad_dofs, quad_layout, structured_dofs
from screening.fem.mesh.quads import MappingPolar, PolarQuadMesh, node_quads, polar_quads
from screening.fem.mesh.structured import (PolarMeshTri2, PolarMeshTri3, PolarMeshTri4,
                                           PolarMeshTri5, PolarMeshTri6, PolarTriangles)
from screening.fem.mesh.triangles import MeshTri3, MeshTri4, MeshTri5, MeshTri6, curve

__all__ = [
    "MeshTri3",
    "MeshTri4",
    "MeshTri5",
    "MeshTri6",
    "annulus",
    "disk_with_hole",
    "load",
    "curve",
    "mesh_size",
    "structured_dofs",
    "polar_quads",
    "polar_quad_dofs",
    "quad_layout",
    "MappingPolar",
    "PolarLayout",
    "PolarQuadMesh",
    "PolarTriangles",
    "PolarMeshTri2",
    "PolarMeshTri3",
    "PolarMeshTri4",
    "PolarMeshTri5",
    "PolarMeshTri6",
    "cache_dir",
    "EccentricQuadMesh",
    "MappingMobius",
    "MobiusMap",
    "eccentric_dofs",
    "eccentric_quads",
    "eccentric_grid",
    "ImageGrading",
    "LengthScale",
    "node_quads",
]
