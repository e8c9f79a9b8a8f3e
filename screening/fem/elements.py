r"""Scalar finite elements and bases: Lagrange P1-P6 triangles, nodal Q_p quadrilaterals.

The vector space of every field is the square of the scalar basis built here
(:func:`basis`), dofs interleaved: component ``a`` of scalar dof ``i`` is global dof
``2 i + a``.  Triangles take scikit-fem's Lagrange elements for P1-P4 and
:class:`~screening.fem.lagrange.ElementTriP` for P5 and P6 (the same basis functions
where both exist; isoparametric on curved meshes); the polar quadrilaterals of
:func:`screening.fem.mesh.polar_quads` take :class:`ElementQuadGLL` on their exact
polar map.
"""

from __future__ import annotations

import numpy as np
from skfem import Basis
from skfem.element import (ElementH1, ElementTriP1, ElementTriP2, ElementTriP3,
                           ElementTriP4)
from skfem.refdom import RefQuad

from screening.errors import ParameterError
from screening.fem.lagrange import ElementTriP, tri_element
from screening.fem.mesh.quads import PolarQuadMesh

__all__ = ["ElementQuadGLL", "TRIANGLE_ORDERS", "element", "element_order", "basis"]

_ELEMENTS = {1: ElementTriP1, 2: ElementTriP2, 3: ElementTriP3, 4: ElementTriP4,
             5: tri_element(5), 6: tri_element(6)}
#: The triangle orders (Lagrange P_p) of the fem2d solver.
TRIANGLE_ORDERS = tuple(_ELEMENTS)


class ElementQuadGLL(ElementH1):
    r"""Nodal tensor-product Lagrange element :math:`Q_p` on the reference square,
    nodes at the Gauss-Lobatto-Legendre points (any order ``p >= 2``).

    scikit-fem's :class:`~skfem.element.ElementQuadP` is hierarchical (integrated
    Legendre modes), so Dirichlet data would need a boundary projection; nodal
    dofs take the datum by interpolation.  Facet dofs are ordered along the local
    coordinate (x on facets 0 and 2, y on 1 and 3), which is conforming on grids
    whose cells share one orientation (:func:`screening.fem.mesh.polar_quads`).
    """

    nodal_dofs = 1
    refdom = RefQuad

    def __init__(self, p):
        if isinstance(p, bool) or int(p) != p or p < 2:
            raise ParameterError("order", f"Q_p needs an integer p >= 2, got {p!r}")
        p = int(p)
        self.p = p
        self.facet_dofs = p - 1
        self.interior_dofs = (p - 1) ** 2
        self.maxdeg = 2 * p
        self.dofnames = (1 + self.facet_dofs + self.interior_dofs) * ["u"]
        c = np.zeros(p + 1)
        c[p] = 1.0
        inner = np.sort(np.polynomial.legendre.Legendre(c).deriv().roots().real)
        self.nodes = (np.concatenate([[-1.0], inner, [1.0]]) + 1.0) / 2.0
        ab = [(0, 0), (p, 0), (p, p), (0, p)]
        ab += [(a, 0) for a in range(1, p)]
        ab += [(p, b) for b in range(1, p)]
        ab += [(a, p) for a in range(1, p)]
        ab += [(0, b) for b in range(1, p)]
        ab += [(a, b) for a in range(1, p) for b in range(1, p)]
        self.ab = np.array(ab)
        self.doflocs = self.nodes[self.ab]
        xn = self.nodes
        self._bw = np.array([1.0 / np.prod([xn[k] - xn[j] for j in range(p + 1) if j != k])
                             for k in range(p + 1)])
        self._last = None

    def _lagrange(self, x):
        """1D Lagrange basis and derivative at ``x``: arrays (p + 1, *x.shape)."""
        d = x[None] - self.nodes.reshape((-1,) + (1,) * x.ndim)
        L = np.empty_like(d)
        dL = np.empty_like(d)
        for k in range(self.p + 1):
            prod, dprod = np.ones_like(x), np.zeros_like(x)
            for j in range(self.p + 1):
                if j != k:
                    dprod = dprod * d[j] + prod
                    prod = prod * d[j]
            L[k], dL[k] = prod * self._bw[k], dprod * self._bw[k]
        return L, dL

    def lbasis(self, X, i):
        last = self._last
        if last is None or last[0].shape != X.shape or not np.array_equal(last[0], X):
            last = self._last = (np.array(X),) + self._lagrange(X[0]) \
                + self._lagrange(X[1])
        _, Lx, dLx, Ly, dLy = last
        a, b = self.ab[i]
        return Lx[a] * Ly[b], np.array([dLx[a] * Ly[b], Lx[a] * dLy[b]])


def element(order):
    """Scalar Lagrange triangle of ``order`` 1-6."""
    if isinstance(order, bool) or order not in _ELEMENTS:
        raise ParameterError("order", f"must be an integer 1-6, got {order!r}")
    return _ELEMENTS[int(order)]()


def basis(mesh, order, intorder=None):
    """Scalar :class:`skfem.CellBasis` of ``order`` on ``mesh`` (:func:`element` on
    triangles; :class:`ElementQuadGLL` Q_p of any order on the polar quadrilaterals
    of :func:`screening.fem.mesh.polar_quads`, with their exact map).

    The default quadrature (degree ``2 order``) integrates the mass term exactly on
    straight elements; on curved ones the integrand is rational and the extra error
    is below the discretisation error (checked in the tests' convergence rates).
    """
    if isinstance(mesh, PolarQuadMesh):  # Q_p on the exact polar map
        return Basis(mesh, ElementQuadGLL(order), mapping=mesh.polar_map,
                     intorder=2 * int(order) if intorder is None else intorder)
    e = element(order)
    return Basis(mesh, e, intorder=2 * int(order) if intorder is None else intorder)


def element_order(elem):
    """Polynomial order of a scalar element of this module (``p`` of Q_p)."""
    if isinstance(elem, (ElementQuadGLL, ElementTriP)):
        return elem.p
    return {v: k for k, v in _ELEMENTS.items()}[type(elem)]
