"""The generic Lagrange triangle ElementTriP: scikit-fem's P1-P4 reproduced, nodal,
exact on polynomials of degree p and not beyond, conforming on sorted meshes."""

import numpy as np
import pytest
from skfem import Basis, MeshTri1, asm
from skfem.element import ElementTriP1, ElementTriP2, ElementTriP3, ElementTriP4
from skfem.models.poisson import laplace, mass

from screening.errors import ParameterError
from screening.fem.lagrange import ElementTriP, lattice, tri_element

SKFEM = {1: ElementTriP1, 2: ElementTriP2, 3: ElementTriP3, 4: ElementTriP4}


def _points(n=40, seed=3):
    X = np.random.default_rng(seed).random((2, 3 * n))
    return X[:, X.sum(0) < 1][:, :n]


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_same_basis_and_matrices_as_skfem(p):
    ours, theirs = ElementTriP(p), SKFEM[p]()
    np.testing.assert_array_equal(ours.doflocs, theirs.doflocs)
    X = _points()
    for i in range(len(theirs.doflocs)):
        v, g = ours.lbasis(X, i)
        w, h = theirs.lbasis(X, i)
        np.testing.assert_allclose(v, w, atol=1e-12)
        np.testing.assert_allclose(g, h, atol=1e-11)
    m = MeshTri1.init_circle(2)  # sorted t: both conforming, so the same span
    A = asm(laplace, Basis(m, ours)) + asm(mass, Basis(m, ours))
    B = asm(laplace, Basis(m, theirs)) + asm(mass, Basis(m, theirs))
    assert abs(A - B).max() < 1e-10 * abs(B).max()


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5, 6, 7])
def test_nodal_and_partition_of_unity(p):
    e = tri_element(p)()
    nodes = lattice(p)
    V = np.array([e.lbasis(nodes, i)[0] for i in range(nodes.shape[1])])
    np.testing.assert_allclose(V, np.eye(nodes.shape[1]), atol=1e-11)
    X = _points()
    s = sum(e.lbasis(X, i)[0] for i in range(nodes.shape[1]))
    gs = sum(e.lbasis(X, i)[1] for i in range(nodes.shape[1]))
    np.testing.assert_allclose(s, 1.0, atol=1e-11)
    np.testing.assert_allclose(gs, 0.0, atol=1e-9)


def _interpolation_error(p, degree):
    """Max error (value, gradient) of the P_p interpolant of x^a y^b (a + b = degree)
    on a perturbed straight mesh, at the quadrature points."""
    m = MeshTri1.init_circle(1)
    m = MeshTri1(m.p + 0.03 * np.sin(7 * m.p[::-1]), m.t)  # no hidden symmetry
    b = Basis(m, tri_element(p)(), intorder=2 * p + 2)
    worst = (0.0, 0.0)
    for a in range(degree + 1):
        def f(x):
            return x[0] ** a * x[1] ** (degree - a)

        def df(x):
            return np.array([a * x[0] ** max(a - 1, 0) * x[1] ** (degree - a),
                             (degree - a) * x[0] ** a * x[1] ** max(degree - a - 1, 0)])

        u = f(b.doflocs)
        x = b.mapping.F(b.X)
        ui = b.interpolate(u)
        worst = (max(worst[0], np.abs(np.asarray(ui) - f(x)).max()),
                 max(worst[1], np.abs(ui.grad - df(x)).max()))
    return worst


@pytest.mark.parametrize("p", [1, 2, 3, 5, 6])
def test_exact_on_degree_p_not_beyond(p):
    v, g = _interpolation_error(p, p)
    assert v < 1e-10 and g < 1e-8
    v1, _ = _interpolation_error(p, p + 1)
    # degree p + 1 is not in the space (the check can fail): 1e3x above the exact case
    assert v1 > 1e-7


def test_conforming_on_sorted_mesh():
    # a continuous interpolant has one value on each interior edge from both sides
    m = MeshTri1.init_circle(2)
    e = tri_element(6)()
    b = Basis(m, e)
    u = np.random.default_rng(1).standard_normal(b.N)
    f = np.nonzero(m.f2t[1] >= 0)[0][:40]
    s = np.linspace(0.1, 0.9, 5)
    xa, xb = m.p[:, m.facets[0, f]], m.p[:, m.facets[1, f]]
    pts = xa[:, :, None] + (xb - xa)[:, :, None] * s  # (2, facets, 5)
    for side in (0, 1):
        cells = m.f2t[side, f]
        vals = []
        for k, c in enumerate(cells):
            v = m.p[:, m.t[:, c]]
            Xr = np.linalg.solve(np.column_stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]]),
                                 pts[:, k] - v[:, :1])
            phi = np.array([e.lbasis(Xr, i)[0] for i in range(len(e.doflocs))])
            vals.append(u[b.element_dofs[:, c]] @ phi)
        if side == 0:
            first = np.array(vals)
    np.testing.assert_allclose(np.array(vals), first, atol=1e-10)


def test_bad_order():
    for p in (0, 1.5, True, -2):
        with pytest.raises(ParameterError, match="order"):
            ElementTriP(p)
        with pytest.raises(ParameterError, match="order"):
            tri_element(p)
