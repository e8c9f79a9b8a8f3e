"""Shared checks of the mesh tests: boundary tags, nodes on the circles, gmsh files."""

import numpy as np
from skfem import MeshTri1

__all__ = ["boundary_nodes", "check_tags", "gmsh_file"]


def boundary_nodes(m, name):
    f = m.boundaries[name]
    nodes = [m.facets[:, f].ravel()]
    if not isinstance(m, MeshTri1) or type(m) is not MeshTri1:
        nodes.append(m.dofs.facet_dofs[:, f].ravel())
    return np.unique(np.concatenate(nodes))


def check_tags(m, r_in, r_out, centre=(0.0, 0.0), tol=1e-12):
    assert set(m.boundaries) >= {"inner", "outer"}
    bf = np.sort(m.boundary_facets())
    tagged = np.sort(np.concatenate([m.boundaries["inner"], m.boundaries["outer"]]))
    assert np.array_equal(bf, tagged)  # every boundary facet tagged, exactly once
    x = m.doflocs
    ri = np.hypot(x[0, boundary_nodes(m, "inner")] - centre[0],
                  x[1, boundary_nodes(m, "inner")] - centre[1])
    ro = np.hypot(*x[:, boundary_nodes(m, "outer")])
    assert np.allclose(ri, r_in, rtol=tol, atol=0)
    assert np.allclose(ro, r_out, rtol=tol, atol=0)


def gmsh_file(path, order):
    import gmsh

    gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    try:
        occ = gmsh.model.occ
        outer = occ.addDisk(0, 0, 0, 4.0, 4.0)
        hole = occ.addDisk(0, 0, 0, 1.0, 1.0)
        occ.cut([(2, outer)], [(2, hole)])
        occ.synchronize()
        inner_c, outer_c = [], []
        for _, tag in gmsh.model.getEntities(1):
            box = gmsh.model.getBoundingBox(1, tag)
            (inner_c if box[3] - box[0] < 2.5 else outer_c).append(tag)
        gmsh.model.addPhysicalGroup(1, inner_c, 11, "inner")
        gmsh.model.addPhysicalGroup(1, outer_c, 12, "outer")
        gmsh.model.addPhysicalGroup(2, [t for _, t in gmsh.model.getEntities(2)], 13, "dom")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.5)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
