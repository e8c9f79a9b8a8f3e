r"""Node positions of curved isoparametric triangles: an exact blending of each
boundary circle into its triangles.

A triangle with vertices :math:`v_a, v_b` on a circle (the boundary edge) and
barycentric coordinates :math:`\lambda` is mapped by

.. math::

    F(\lambda) = \sum_k \lambda_k v_k + \lambda_a \lambda_b\, q(\lambda_b + \lambda_c/2),
    \qquad q(s) = \frac{\gamma(s) - (1-s) v_a - s v_b}{s (1-s)},

with :math:`\gamma(s)` the exact arc from :math:`v_a` to :math:`v_b` parametrised
by angle.  On the boundary edge (:math:`\lambda_c = 0`) :math:`F = \gamma`; on the
other two edges the correction vanishes, so interior edges stay straight and the
neighbours need no change.  Unlike the blend :math:`(1-\lambda_c)\,g(\lambda_b/(1-
\lambda_c))`, which is singular at the opposite vertex, this map is smooth on the
closed triangle and its m-th derivatives scale as :math:`h^m` (q and its derivatives
carry the circle's curvature), the condition for isoparametric elements of order p
to keep their :math:`O(h^{p+1})` L2 rate.  Triangles with two or three boundary
edges get the sum of the corrections (each vanishes on the other edges).  Nodes are
:math:`F` at the element's reference nodes, which is Lagrange interpolation of
:math:`F`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["blend_nodes", "edge_nodes"]

# the local edges of scikit-fem's reference triangle (its facets): (a, b, c)
_EDGES = ((0, 1, 2), (1, 2, 0), (0, 2, 1))


def _project_vertices(m, circles, x):
    """Boundary vertices of ``m`` radially onto their circles, in ``x`` (in place)."""
    for name, (centre, radius) in circles.items():
        facets = m.boundaries[name]
        c = np.asarray(centre, dtype=float)[:, None]
        v = np.unique(m.facets[:, facets])
        ang = np.arctan2(x[1, v] - c[1], x[0, v] - c[0])
        x[:, v] = c + radius * np.vstack([np.cos(ang), np.sin(ang)])


def _arc_correction(va, vb, centre, radius, s):
    """q(s) of the module docstring: (2, nodes, cells) for vertices (2, cells) and
    parameters s (nodes,) strictly inside (0, 1)."""
    c = np.asarray(centre, dtype=float)[:, None]
    ta = np.arctan2(va[1] - c[1], va[0] - c[0])
    dt = np.angle(np.exp(1j * (np.arctan2(vb[1] - c[1], vb[0] - c[0]) - ta)))
    ang = ta[None, :] + s[:, None] * dt[None, :]
    gamma = c[:, :, None] + radius * np.stack([np.cos(ang), np.sin(ang)])  # (2, n, cells)
    lin = (1 - s)[None, :, None] * va[:, None, :] + s[None, :, None] * vb[:, None, :]
    return (gamma - lin) / (s * (1 - s))[None, :, None]


def blend_nodes(m, circles):
    """Node positions (2, ndofs) of the isoparametric mesh ``m`` (built by
    ``from_mesh`` of a sorted straight mesh) under the blending map of the module
    docstring, boundaries ``name -> ((cx, cy), radius)`` [length] from ``circles``."""
    x = m.doflocs.copy()
    _project_vertices(m, circles, x)
    X = np.asarray(m.elem.doflocs, dtype=float).T
    lam = np.vstack([1.0 - X[0] - X[1], X[0], X[1]])  # (3, nodes)
    verts = x[:, m.t]  # (2, 3, cells)
    pos = np.einsum("dkc,kn->dnc", verts, lam)
    for name, (centre, radius) in circles.items():
        on = np.zeros(m.facets.shape[1], dtype=bool)
        on[m.boundaries[name]] = True
        for k, (a, b, c) in enumerate(_EDGES):
            cells = np.nonzero(on[m.t2f[k]])[0]
            if len(cells) == 0:
                continue
            w = lam[a] * lam[b]
            nodes = np.nonzero(w > 0)[0]  # the correction is zero elsewhere
            s = lam[b, nodes] + 0.5 * lam[c, nodes]
            q = _arc_correction(verts[:, a, cells], verts[:, b, cells], centre, radius, s)
            pos[:, nodes[:, None], cells[None, :]] += w[nodes][None, :, None] * q
    x[:, m.dofs.element_dofs] = pos
    return x


def edge_nodes(m, circles):
    """Node positions (2, ndofs) with only the boundary-edge nodes on the circles
    (equal angles along the arc, by each node's fraction along the chord) and every
    other node where straight interpolation put it."""
    x = m.doflocs.copy()
    for name, (centre, radius) in circles.items():
        facets = m.boundaries[name]
        c = np.asarray(centre, dtype=float)[:, None]
        a, b = m.p[:, m.facets[0, facets]], m.p[:, m.facets[1, facets]]
        ta = np.arctan2(a[1] - c[1], a[0] - c[0])
        dt = np.angle(np.exp(1j * (np.arctan2(b[1] - c[1], b[0] - c[0]) - ta)))
        ab = b - a
        ab2 = np.sum(ab * ab, axis=0)
        # in 2D the edge nodes are scikit-fem's facet dofs (p - 1 rows)
        edofs = m.dofs.facet_dofs[:, facets]
        for row in range(edofs.shape[0]):
            nodes = edofs[row]
            s = np.sum((x[:, nodes] - a) * ab, axis=0) / ab2
            ang = ta + s * dt
            x[:, nodes] = c + radius * np.vstack([np.cos(ang), np.sin(ang)])
    _project_vertices(m, circles, x)
    return x
