"""Eccentric annuli: the Möbius map, the exact cell maps, and Q_p convergence on them."""

import math

import numpy as np
import pytest

from screening.continuum.material import Material
from screening.continuum.theory import RadialSolution
from screening.errors import ParameterError
from screening.fem import mesh
from screening.fem.elements import basis
from screening.fem.loads import axisymmetric_field
from screening.fem.solver import solve

# the scenes (d0 = 1), and one hole on the other side
SCENES = [(5.0, 100.0, 30.0), (5.0, 60.0, 50.0), (3.0, 80.0, 20.0), (10.0, 100.0, 40.0),
          (10.0, 100.0, -40.0)]


@pytest.mark.parametrize("r_in, r_out, offset", SCENES)
def test_both_circles_become_concentric_circles(r_in, r_out, offset):
    mob = mesh.MobiusMap.from_circles(r_in, r_out, offset)
    t = np.linspace(0, 2 * np.pi, 97)
    hole = np.array([offset + r_in * np.cos(t), r_in * np.sin(t)])
    wall = np.array([r_out * np.cos(t), r_out * np.sin(t)])
    assert np.allclose(np.hypot(*mob.to_image(hole)), mob.rho, rtol=1e-13)
    assert np.allclose(np.hypot(*mob.to_image(wall)), 1.0, rtol=1e-13)
    assert 0 < mob.rho < 1 and abs(mob.beta) < 1
    # the pole is inside the hole, and the two maps are inverse to each other
    assert abs(r_out * mob.beta - offset) < r_in
    x = mob.from_image(mob.to_image(hole))
    assert np.allclose(x, hole, atol=1e-12 * r_out)


def test_mobius_reduces_to_the_identity_when_concentric():
    mob = mesh.MobiusMap.from_circles(2.0, 5.0, 0.0)
    assert mob.beta == 0.0 and mob.rho == pytest.approx(0.4, rel=1e-15)


def test_bad_offset_is_refused_by_name():
    with pytest.raises(ParameterError, match="offset"):
        mesh.MobiusMap.from_circles(5.0, 60.0, 55.0)


@pytest.mark.parametrize("r_in, r_out, offset", SCENES[:2])
def test_every_boundary_node_lies_on_its_circle(r_in, r_out, offset):
    m = mesh.eccentric_quads(r_in, r_out, offset, 24, 0.3, h_max=0.1)
    b = basis(m, 6)  # GLL nodes of order 6 on every facet
    hole = b.doflocs[:, b.get_dofs("inner").all()]
    wall = b.doflocs[:, b.get_dofs("outer").all()]
    assert hole.shape[1] == wall.shape[1] == 24 * 6
    assert np.abs(np.hypot(hole[0] - offset, hole[1]) - r_in).max() < 1e-13 * r_out
    assert np.abs(np.hypot(*wall) - r_out).max() < 1e-13 * r_out
    # the cells tile the domain: sum of |det DF| w is its area (det DF is rational:
    # a rule of high degree)
    area = math.pi * (r_out**2 - r_in**2)
    assert abs(basis(m, 6, intorder=40).dx.sum() - area) < 1e-11 * area


def test_jacobian_matches_finite_differences_and_inverse_is_exact():
    m = mesh.eccentric_quads(5.0, 60.0, 50.0, 10, 0.5, h_max=0.2)
    pm = m.polar_map
    X = np.random.default_rng(5).random((2, 7))
    e = 1e-6
    for k in range(2):
        dX = np.zeros((2, 1))
        dX[k] = e
        dF = (pm.F(X + dX) - pm.F(X - dX)) / (2 * e)
        assert np.allclose(pm.DF(X)[:, k], dF, rtol=1e-7, atol=1e-7 * 60)
    J = pm.DF(X)
    det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    assert np.allclose(pm.detDF(X), det, rtol=1e-12)
    inv = pm.invDF(X)
    eye = np.einsum("ij...,jk...->ik...", inv, J)
    assert np.allclose(eye[0, 0], 1) and np.allclose(eye[1, 1], 1)
    assert np.allclose(eye[0, 1], 0, atol=1e-12) and np.allclose(eye[1, 0], 0, atol=1e-12)
    Xb = pm.invF(pm.F(X))
    assert np.allclose(Xb, np.broadcast_to(X[:, None, :], Xb.shape), atol=1e-11)


# an exact solution on an eccentric domain whose hole contains the origin: Eq. 1/2
# (or the I1-K1 form) about the origin, zero on the wall, with its own values as the
# datum on the hole
_R_IN, _R_OUT, _OFF = 1.0, 3.0, 0.4


def _exact(kappa2, load):
    th = RadialSolution(0.5, _R_OUT, 0.2, kappa2 if load == "radial" else 3 * kappa2,
                        load=load)
    return axisymmetric_field(th, load)


def _l2_error(p, n, kappa2, load):
    rho = mesh.MobiusMap.from_circles(_R_IN, _R_OUT, _OFF).rho
    ex, exg = _exact(kappa2, load)
    # n angles, n/4 layers exactly: the cell sizes halve with n
    m = mesh.eccentric_quads(_R_IN, _R_OUT, _OFF, n, math.log(1 / rho) / (n // 4))
    s = solve(m, p, Material.from_kappa(kappa2), ex)
    return s.errors(ex, exg)["l2_rel"]


@pytest.mark.parametrize("p", [2, 3, 4, 5, 6])
@pytest.mark.parametrize("kappa2, load", [(0.0, "radial"), (0.3, "radial"),
                                          (-1.0, "rotation")])
def test_qp_converges_at_its_own_rate_on_the_eccentric_map(p, kappa2, load):
    e = np.array([_l2_error(p, n, kappa2, load) for n in (8, 16, 32)])
    rates = np.log2(e[:-1] / e[1:])
    assert abs(rates[-1] - (p + 1)) < 0.5, (e, rates)
    assert e[-1] < 1e-3 * 10.0 ** (2 - p)
