"""Loading meshio-readable triangle meshes with the boundaries ``inner`` and ``outer``.

Boundary line sets are found by gmsh physical names or meshio cell sets; unused
nodes are dropped and the connectivity is rebuilt from the corner nodes (sorted,
so that P3 stays conforming); quadratic files keep their mid-edge nodes, linear
ones can be re-curved onto their circles at geometry 2-6 (:func:`screening.fem.mesh.curve`).
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from skfem import MeshTri1, MeshTri2

from screening.errors import ParameterError
from screening.fem.mesh.triangles import curve, tri1_with_boundaries

__all__ = ["BOUNDARIES", "load", "from_meshio"]

#: The boundary names every mesh must have.
BOUNDARIES = ("inner", "outer")


def load(path, geometry=None, circles=None, _straight=False):
    """Load any meshio-readable triangle mesh with line sets ``inner`` and ``outer``.

    Parameters
    ----------
    path : str or Path
        gmsh ``.msh`` (physical names), ``.xdmf``/``.vtu`` with cell sets, ...
        Linear (``triangle``/``line``) or quadratic (``triangle6``/``line3``) cells.
    geometry : {None, 1, 2, 3, 4, 5, 6}
        ``None`` keeps the file's order.  2-6 re-curve the boundaries onto the
        circles in ``circles`` (``name -> ((cx, cy), r)``); without ``circles`` a
        circle is fitted to each boundary's vertices and must fit to 1e-8.

    Returns
    -------
    skfem.MeshTri1, MeshTri2, or MeshTri3-MeshTri6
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
    m = from_meshio(mio, _straight=_straight)
    if geometry is None or geometry == 1 and not isinstance(m, MeshTri2):
        return m
    if isinstance(geometry, bool) or geometry not in (1, 2, 3, 4, 5, 6):
        raise ParameterError("geometry", f"must be an integer 1-6, got {geometry!r}")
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


def from_meshio(mio, _straight=False):
    """scikit-fem mesh of a :class:`meshio.Mesh` (as :func:`load`, without re-curving)."""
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
    straight = tri1_with_boundaries(p, t_all[:3], pairs)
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
