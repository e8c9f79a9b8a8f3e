r"""Unstructured meshes from the gmsh API: Frontal-Delaunay with a graded size field.

The domain is the disk of radius :math:`r_{out}` minus the hole of radius
:math:`r_{in}` centred at ``(offset, 0)``; the target size is
:math:`\min(h\,\max(\rho/r_{in}, 1)^g, h_{max})` with :math:`\rho` the distance to the
hole centre.  The result is a straight-sided :class:`meshio.Mesh` with the physical
groups ``inner``, ``outer`` and ``domain``, the form in which it is cached and
reloaded (:mod:`screening.fem.mesh.cache`).
"""

from __future__ import annotations

import contextlib

import numpy as np

__all__ = ["TAGS", "generate"]

#: gmsh physical tags of the groups (and of cached files)
TAGS = {"inner": 1, "outer": 2, "domain": 3}


def generate(kind, r_in, r_out, h, grading, offset, h_max=None):
    """Straight-sided gmsh mesh as a :class:`meshio.Mesh` with physical groups.

    Parameters
    ----------
    kind : {"annulus", "hole"}
        ``"annulus"`` ignores ``offset`` (the hole is centred).
    r_in, r_out, h, grading, offset, h_max
        As :func:`screening.fem.mesh.disk_with_hole` [length], already checked.
    """
    import gmsh
    import meshio

    with _session(gmsh):
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("screening-scene")
        cx = offset if kind == "hole" else 0.0
        _add_domain(gmsh, cx, r_in, r_out)
        _set_size_field(gmsh, cx, r_in, h, grading, h_max)
        gmsh.model.mesh.generate(2)
        p, cells, phys = _cells(gmsh)
    return meshio.Mesh(
        p, cells,
        cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
        field_data={"inner": np.array([TAGS["inner"], 1]),
                    "outer": np.array([TAGS["outer"], 1]),
                    "domain": np.array([TAGS["domain"], 2])})


@contextlib.contextmanager
def _session(gmsh):
    """A gmsh session for one model.  A session the caller has open is shared:
    only one we own is initialised and finalised, else our model is removed and
    the caller's made current again; "-v 0" keeps gmsh off stdout (the CLI owns it
    with --json)."""
    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    previous = gmsh.model.getCurrent() if not own else None
    try:
        yield
    finally:
        if own:
            gmsh.finalize()
        else:
            gmsh.model.remove()
            if previous:
                gmsh.model.setCurrent(previous)


def _add_domain(gmsh, cx, r_in, r_out):
    """The disk minus the hole at ``(cx, 0)``, with the physical groups of
    :data:`TAGS` (boundary curves told apart by their bounding boxes)."""
    occ = gmsh.model.occ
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
    gmsh.model.addPhysicalGroup(1, inner_c, TAGS["inner"], "inner")
    gmsh.model.addPhysicalGroup(1, outer_c, TAGS["outer"], "outer")
    gmsh.model.addPhysicalGroup(2, surf, TAGS["domain"], "domain")


def _set_size_field(gmsh, cx, r_in, h, grading, h_max):
    """The graded size field as the background mesh, and nothing else sizing."""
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


def _cells(gmsh):
    """Nodes (n, 3), meshio cell blocks and their physical tags of the generated
    mesh (node numbering compacted in gmsh's node order)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    p = coords.reshape(-1, 3)
    order = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    order[tags.astype(np.int64)] = np.arange(len(tags))
    cells, phys = [], []
    for dim, name, ctype, nn in ((1, "inner", "line", 2), (1, "outer", "line", 2),
                                 (2, "domain", "triangle", 3)):
        conn = []
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, TAGS[name]):
            types, _, nodes = gmsh.model.mesh.getElements(dim, ent)
            for et, nd in zip(types, nodes):
                conn.append(order[nd.astype(np.int64)].reshape(-1, nn))
        conn = np.vstack(conn)
        cells.append((ctype, conn))
        phys.append(np.full(len(conn), TAGS[name], dtype=np.int32))
    return p, cells, phys
