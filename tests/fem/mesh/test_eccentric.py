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


def _exact(kappa2, load, r0=0.5):
    th = RadialSolution(r0, _R_OUT, 0.2, kappa2 if load == "radial" else 3 * kappa2,
                        load=load)
    return axisymmetric_field(th, load)


def _l2_error(p, n, kappa2, load, grading=None, off=_OFF):
    mob = mesh.MobiusMap.from_circles(_R_IN, _R_OUT, off)
    # the exact field is singular inside r0 < |x|: the hole must cover that disk
    ex, exg = _exact(kappa2, load, r0=min(0.5, 0.5 * (_R_IN - abs(off))))
    # n angles, n/4 layers exactly: the cell sizes halve with n
    if grading is not None:
        g = mesh.ImageGrading(mob, off, grading)
        m = mesh.eccentric_grid(_R_IN, _R_OUT, off, *g.nodes(n, n // 4))
    else:
        m = mesh.eccentric_quads(_R_IN, _R_OUT, off, n, math.log(1 / mob.rho) / (n // 4))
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


@pytest.mark.parametrize("p", [2, 4, 6])
@pytest.mark.parametrize("kappa2, load", [(0.0, "radial"), (0.3, "radial"),
                                          (-1.0, "rotation")])
def test_qp_keeps_its_rate_on_the_graded_image_grid(p, kappa2, load):
    # a more eccentric hole (beta = 0.23) on nodes graded by the map's metric (length
    # scale = distance to the hole centre): exact geometry, rate p + 1, and no worse
    # than the uniform grid of as many cells
    e = np.array([_l2_error(p, n, kappa2, load, mesh.LengthScale(_R_IN), off=0.6)
                  for n in (12, 24, 48)])
    rates = np.log2(e[:-1] / e[1:])
    assert abs(rates[-1] - (p + 1)) < 0.3, (e, rates)
    assert e[-1] <= _l2_error(p, 48, kappa2, load, off=0.6)


def test_screening_length_grading_converges():
    # the screening-length cap (kappa_T = 0.95 on a wall of radius 3) moves cells away
    # from the hole: pre-asymptotic at these sizes (measured rates 2.8 / 4.3 / 5.8 for
    # Q2 / Q4 / Q6 at n = 32 -> 64), rising towards p + 1
    for p in (2, 4):
        e = np.array([_l2_error(p, n, 0.3, "radial", mesh.LengthScale(_R_IN, math.sqrt(0.9)),
                                off=0.6) for n in (16, 32, 64)])
        rates = np.log2(e[:-1] / e[1:])
        assert rates[1] > rates[0] and rates[1] > p + 1 - 0.8, (p, e, rates)


def test_graded_grid_is_uniform_when_concentric_and_elastic():
    # q = |z'| r / d = 1 everywhere: the nodes of polar_quads
    mob = mesh.MobiusMap.from_circles(2.0, 5.0, 0.0)
    g = mesh.ImageGrading(mob, 0.0, mesh.LengthScale(2.0))
    radii, angles = g.nodes(12, 5)
    assert np.allclose(angles, 2 * np.pi * np.arange(12) / 12, atol=1e-12)
    assert np.allclose(radii, mob.rho ** (1 - np.arange(6) / 5), rtol=1e-12)
    tt, tr = g.totals()
    assert tt == pytest.approx(2 * np.pi, rel=1e-12) and tr == pytest.approx(np.log(2.5), rel=1e-12)


@pytest.mark.parametrize("kappa", [None, 0.05])
def test_graded_nodes_equidistribute_the_physical_size_over_length(kappa):
    # the gap-5 scene: with the graded nodes, the largest physical cell side over
    # the field's length scale, s_max = max over cells of |z'| r dtheta / L, is within
    # a factor 2 of the mean one; on the uniform grid it is > 3x (angles) and > 2x
    # (layers) the graded one's (measured 4.0 / 2.3 elastic, 7.6 / 5.2 at kappa 0.05)
    r_in, r_out, off = 5.0, 60.0, 50.0
    mob = mesh.MobiusMap.from_circles(r_in, r_out, off)
    g = mesh.ImageGrading(mob, off, mesh.LengthScale(r_in, kappa))
    n_t, n_r = 60, 20
    radii, angles = g.nodes(n_t, n_r)

    def worst(radii, angles):
        dth = np.diff(np.append(angles, 2 * np.pi))
        mid_t = angles + dth / 2
        mid_r = np.sqrt(radii[1:] * radii[:-1])
        q = g.densities(mid_r[:, None], mid_t[None, :])
        return (q * dth[None, :]).max(), (q * np.log(radii[1:] / radii[:-1])[:, None]).max()

    gt, gr = worst(radii, angles)
    assert gt < 2 * g.totals()[0] / n_t and gr < 2 * g.totals()[1] / n_r
    ut, ur = worst(mob.rho ** (1 - np.arange(n_r + 1) / n_r), 2 * np.pi * np.arange(n_t) / n_t)
    assert ut > 3 * gt and ur > 2 * gr, (ut / gt, ur / gr)


def test_graded_grid_locates_points_and_tiles_the_domain():
    r_in, r_out, off = 5.0, 60.0, 50.0
    mob = mesh.MobiusMap.from_circles(r_in, r_out, off)
    g = mesh.ImageGrading(mob, off, mesh.LengthScale(r_in, 0.05))
    m = mesh.eccentric_grid(r_in, r_out, off, *g.nodes(30, 9))
    area = math.pi * (r_out**2 - r_in**2)
    assert abs(basis(m, 4, intorder=40).dx.sum() - area) < 1e-11 * area
    from screening.fem.locator import PointLocator
    b = basis(m, 3)
    X = np.random.default_rng(2).random((2, 50))
    cells = np.random.default_rng(3).integers(0, m.t.shape[1], 50)
    # one reference point in each of 50 random cells, mapped to the physical plane
    x = np.array([m.polar_map.F(X[:, k:k + 1], tind=cells[k:k + 1])[:, 0, 0]
                  for k in range(50)]).T
    found, Xf = PointLocator(m, b).locate(x)
    assert np.array_equal(found, cells)
    assert np.allclose(Xf[:, :, 0], X, atol=1e-10)
    with pytest.raises(ParameterError, match="radii"):
        mesh.eccentric_grid(r_in, r_out, off, [0.5, 1.0], [0.0, 1.0, 2.0])
