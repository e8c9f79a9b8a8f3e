r"""Nodal Lagrange triangles :math:`P_p` of any order ``p >= 1`` (scikit-fem has P1-P4).

:class:`ElementTriP` puts its nodes on the equispaced lattice
:math:`(i/p, j/p)`, ordered as scikit-fem's P3/P4: the three vertices, then the
``p - 1`` nodes of each edge in the order of the reference facets (0→1, 1→2, 0→2),
each run from the facet's first vertex to its second, then the interior nodes.  Edge
dofs are thus conforming on meshes with sorted connectivity (``sort_t``), like
scikit-fem's own; on equispaced nodes P2-P4 are the same basis functions as
:class:`~skfem.element.ElementTriP2`-:class:`~skfem.element.ElementTriP4`.

The basis is the inverse of a Vandermonde matrix of the Dubiner (collapsed Jacobi)
polynomials at the nodes; through p = 6 the equispaced Lebesgue constant stays below
5, so warped nodes are not needed there.  :func:`tri_element` returns one class per
order (mesh classes take an element *class* as their geometry).
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.special import eval_jacobi
from skfem.element import ElementH1
from skfem.refdom import RefTri

from screening.errors import ParameterError

__all__ = ["ElementTriP", "tri_element", "lattice"]


def lattice(p):
    """Reference nodes (2, (p+1)(p+2)/2) of :class:`ElementTriP` in its dof order."""
    v = [(0, 0), (p, 0), (0, p)]
    e01 = [(i, 0) for i in range(1, p)]
    e12 = [(p - i, i) for i in range(1, p)]
    e02 = [(0, i) for i in range(1, p)]
    inner = [(i, j) for j in range(1, p) for i in range(1, p - j)]
    return np.array(v + e01 + e12 + e02 + inner, dtype=float).T / p


def _dubiner(p, x, y):
    """Values and x/y derivatives of the Dubiner basis of degree <= p at (x, y) on the
    reference triangle: three arrays (n, *x.shape)."""
    a = np.where(y < 1.0, 2.0 * x / np.where(y < 1.0, 1.0 - y, 1.0) - 1.0, -1.0)
    b = 2.0 * y - 1.0
    # derivatives through the collapsed coordinates; 1 - y cancels analytically,
    # written here with (1 - y)^i as a polynomial factor to stay finite at y = 1
    vals, dx, dy = [], [], []
    for i in range(p + 1):
        Pi = _jac(i, 0, 0, a)
        dPi = _djac(i, 0, 0, a)
        w = ((1.0 - b) / 2.0) ** i  # = (1 - y)^i
        dw = -i * ((1.0 - b) / 2.0) ** (i - 1) if i > 0 else 0.0 * b  # d/dy
        for j in range(p - i + 1):
            Q = _jac(j, 2 * i + 1, 0, b)
            dQ = 2.0 * _djac(j, 2 * i + 1, 0, b)  # d/dy
            # Pi(a) w: d/dx = dPi 2/(1-y) w = 2 dPi (1-y)^(i-1)
            wm1 = ((1.0 - b) / 2.0) ** (i - 1) if i > 0 else 0.0 * b
            vals.append(Pi * w * Q)
            dx.append(2.0 * dPi * wm1 * Q)
            # d a/dy = 2 x/(1-y)^2 = (a + 1)/(1-y)
            dy.append(dPi * (a + 1.0) * wm1 * Q + Pi * dw * Q + Pi * w * dQ)
    return np.array(vals), np.array(dx), np.array(dy)


def _jac(n, alpha, beta, t):
    return eval_jacobi(n, alpha, beta, t)


def _djac(n, alpha, beta, t):
    if n == 0:
        return np.zeros_like(t)
    return 0.5 * (n + alpha + beta + 1) * eval_jacobi(n - 1, alpha + 1, beta + 1, t)


class ElementTriP(ElementH1):
    r"""Nodal Lagrange triangle :math:`P_p` on the equispaced lattice (module docstring).

    Parameters
    ----------
    p : int
        Polynomial order, ``p >= 1``.
    """

    nodal_dofs = 1
    refdom = RefTri

    def __init__(self, p):
        if isinstance(p, bool) or int(p) != p or p < 1:
            raise ParameterError("order", f"P_p needs an integer p >= 1, got {p!r}")
        p = int(p)
        self.p = p
        self.facet_dofs = p - 1
        self.interior_dofs = (p - 1) * (p - 2) // 2
        self.maxdeg = p
        self.dofnames = (1 + self.facet_dofs + self.interior_dofs) * ["u"]
        self.doflocs = lattice(p).T
        V, _, _ = _dubiner(p, *lattice(p))
        # coefficients of the nodal basis in the Dubiner one: V^T C = I
        self._C = np.linalg.inv(V.T)
        self._last = None

    def _tables(self, X):
        last = self._last
        if last is None or last[0].shape != X.shape or not np.array_equal(last[0], X):
            v, dx, dy = _dubiner(self.p, X[0], X[1])
            C = self._C
            last = self._last = (np.array(X), np.tensordot(C.T, v, 1),
                                 np.tensordot(C.T, dx, 1), np.tensordot(C.T, dy, 1))
        return last

    def lbasis(self, X, i):
        _, v, dx, dy = self._tables(X)
        return v[i], np.array([dx[i], dy[i]])


@functools.lru_cache(maxsize=None)
def tri_element(p):
    """The :class:`ElementTriP` subclass of order ``p`` (no constructor argument), one
    class per order, as scikit-fem's meshes take their geometry element as a class."""
    if isinstance(p, bool) or int(p) != p or p < 1:
        raise ParameterError("order", f"P_p needs an integer p >= 1, got {p!r}")
    p = int(p)
    doflocs = lattice(p).T

    def __init__(self):
        ElementTriP.__init__(self, p)

    return type(f"ElementTriP{p}", (ElementTriP,),
                {"__init__": __init__, "doflocs": doflocs, "maxdeg": p,
                 "facet_dofs": p - 1, "interior_dofs": (p - 1) * (p - 2) // 2,
                 "__doc__": f"Nodal Lagrange P{p} triangle (:class:`ElementTriP`)."})
