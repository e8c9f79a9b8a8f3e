"""Writing a finite-element field for ParaView (meshio ``.vtu`` / XML ``.xdmf``).

High-order and curved cells are cut into straight sub-cells through a reference
lattice of the field's order mapped by the geometry, so the file shows the field at
its nodes and the cells at their true shape.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from skfem import Basis

from screening.errors import ParameterError
from screening.fem.elements import ElementQuadGLL

__all__ = ["write_solution"]


def write_solution(solution, path):
    """Write ``solution`` (:class:`screening.fem.solution.Solution`) for ParaView:
    ``.vtu`` or ``.xdmf`` (XML, no HDF5); returns the path.

    Each cell is split into ``order²`` straight sub-triangles through the points of
    its order-``p`` reference lattice mapped by the (curved) geometry, so curved
    cells and P2/P3 fields are shown at their nodes (Q_p cells: ``p x p``
    sub-quadrilaterals).  Point data ``d`` [length] (vector, with a zero z
    component) and ``div_d`` [dimensionless].
    """
    path = Path(path)
    if path.suffix not in (".vtu", ".xdmf"):
        raise ParameterError("path", f"must end in .vtu or .xdmf, got {path.name!r}")
    p = solution.order
    if isinstance(solution.basis.elem, ElementQuadGLL):
        return _write_quads(solution, path, p)
    lat = [(i, j) for j in range(p + 1) for i in range(p + 1 - j)]
    index = {ij: k for k, ij in enumerate(lat)}
    Xref = np.array(lat, dtype=float).T / p  # (2, nlat)
    subtri = []
    for j in range(p):
        for i in range(p - j):
            subtri.append((index[i, j], index[i + 1, j], index[i, j + 1]))
            if i + j + 1 < p:
                subtri.append((index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]))
    subtri = np.array(subtri)
    b = Basis(solution.mesh, solution.basis.elem,
              quadrature=(Xref, np.ones(Xref.shape[1])))
    return _write_lattice(solution, path, b, Xref, subtri, "triangle")


def _write_quads(solution, path, p):
    """:func:`write_solution` for Q_p cells: ``p x p`` straight sub-quadrilaterals
    through a uniform lattice mapped by the exact polar map."""
    g = np.arange(p + 1) / p
    Xref = np.array(np.meshgrid(g, g, indexing="ij")).reshape(2, -1)  # k = a (p+1) + b
    k = (np.arange(p)[:, None] * (p + 1) + np.arange(p)[None, :]).ravel()
    sub = np.stack([k, k + p + 1, k + p + 2, k + 1], axis=1)
    b = Basis(solution.mesh, solution.basis.elem, mapping=solution.basis.mapping,
              quadrature=(Xref, np.ones(Xref.shape[1])))
    return _write_lattice(solution, path, b, Xref, sub, "quad")


def _write_lattice(solution, path, b, Xref, sub, cell_type):
    """Write d and div d at the reference lattice ``Xref`` of every cell (basis
    ``b`` evaluates there), cut into the sub-cells ``sub`` (local lattice indices)."""
    import meshio

    x = b.mapping.F(Xref)  # (2, nel, nlat)
    du, dv = b.interpolate(solution.u[0]), b.interpolate(solution.u[1])
    nel, nlat = x.shape[1], x.shape[2]
    pts = np.vstack([x[0].ravel(), x[1].ravel(), np.zeros(nel * nlat)]).T
    d = np.vstack([np.asarray(du).ravel(), np.asarray(dv).ravel(),
                   np.zeros(nel * nlat)]).T
    div = (du.grad[0] + dv.grad[1]).ravel()
    cells = (np.arange(nel)[:, None, None] * nlat + sub[None]).reshape(-1, sub.shape[1])
    mio = meshio.Mesh(pts, [(cell_type, cells)], point_data={"d": d, "div_d": div})
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".xdmf":
        mio.write(path, file_format="xdmf", data_format="XML")
    else:
        mio.write(path)
    return path
