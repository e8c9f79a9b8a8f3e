"""solve against the closed forms: convergence rates, geometry, loads, Q_p in p and h."""

import math

import numpy as np
import pytest
from skfem import MeshTri1

from screening.continuum.material import Material
from screening.continuum.theory import RadialSolution
from screening.errors import ParameterError
from screening.fem import mesh
from screening.fem.elements import element
from screening.fem.linsolve import solve_linear
from screening.fem.loads import axisymmetric_field, radial_load, rotation_load
from screening.fem.solver import solve
from tests.fem.cases import D0, R_IN, R_OUT, rates, solve_annulus, solve_quads


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("kappa2", [0.0, 2.0])
def test_convergence_rates_curved_polar(order, kappa2):
    hs = [2 * math.pi / n for n in ((16, 32) if order >= 3
                                    else (16, 32, 64))]
    l2, h1 = [], []
    for h in hs:
        s, th, (ex, dex) = solve_annulus(h, order, kappa2)
        e = s.errors(ex, dex)
        l2.append(e["l2_rel"])
        h1.append(e["h1_rel"])
    assert rates(hs, l2)[-1] > order + 1 - 0.3
    assert rates(hs, h1)[-1] > order - 0.3


@pytest.mark.parametrize("order", [2, 3])
def test_convergence_on_gmsh_meshes(order):
    # boundary-curved unstructured meshes, screened
    hs = [0.5, 0.25]
    l2 = [solve_annulus(h, order, 2.0, generator="gmsh")[0].errors(
        solve_annulus(h, order, 2.0, generator="gmsh")[2][0])["l2_rel"] for h in hs]
    assert rates(hs, l2)[-1] > order + 1 - 0.5


def test_straight_geometry_limits_p2():
    # P2 on a polygonal circle stalls at the O(h^2) geometry error: the curved
    # geometry is what buys the rate (this would fail if curving were a no-op)
    hs = [2 * math.pi / 16, 2 * math.pi / 32]
    straight = [solve_annulus(h, 2, geometry=1)[0] for h in hs]
    curved = [solve_annulus(h, 2)[0] for h in hs]
    ex = solve_annulus(hs[0], 2)[2][0]
    es = [s.errors(ex)["l2_rel"] for s in straight]
    ec = [s.errors(ex)["l2_rel"] for s in curved]
    assert rates(hs, es)[-1] < 2.3
    assert ec[-1] < es[-1] / 10


def test_rotational_load_sees_kappa_t():
    # κ_T² = 3 κ_L² by default; the FE field must match the κ_T closed form and
    # clearly not the κ_L one
    s, th, (ex, _) = solve_annulus(2 * math.pi / 32, 3, kappa2=2.0, load="rotation")
    assert s.errors(ex)["l2_rel"] < 1e-3
    wrong = axisymmetric_field(RadialSolution(R_IN, R_OUT, D0, 2.0, "rotation"),
                               "rotation")[0]
    assert s.errors(wrong)["l2_rel"] > 1e-2
    r = np.linspace(1.1, 2.9, 5)
    assert np.allclose(s.angular_average(r, "azimuthal"), th.displacement(r), atol=2e-4)
    assert np.allclose(s.angular_average(r, "radial"), 0, atol=1e-8)


def test_explicit_kappa_t():
    s, th, (ex, _) = solve_annulus(2 * math.pi / 24, 3, kappa2=1.0, kappa_t2=5.0, load="rotation")
    assert th.kappa2 == pytest.approx(5.0)
    assert s.errors(ex)["l2_rel"] < 3e-3
    wrong = axisymmetric_field(RadialSolution(R_IN, R_OUT, D0, 3.0, "rotation"),
                               "rotation")[0]
    assert s.errors(wrong)["l2_rel"] > 3e-2


def test_negative_kappa2():
    s, th, (ex, _) = solve_annulus(2 * math.pi / 24, 3, kappa2=-9.0)
    assert s.errors(ex)["l2_rel"] < 3e-4


def test_indefinite_operator_beyond_first_resonances():
    # Γ past several Dirichlet eigenvalues: a direct solver still gets it right
    k2 = 40.0
    k = math.sqrt(3 * k2)  # κ_T, the finer of the two scales
    s, th, (ex, _) = solve_annulus(2 * math.pi / 48, 3, kappa2=k2, h_max=0.5 / k)
    assert s.errors(ex)["l2_rel"] < 1e-3


def test_bad_inputs():
    m = mesh.annulus(R_IN, R_OUT, 0.5)
    with pytest.raises(ParameterError, match="order"):
        solve(m, 7, Material(), radial_load(1.0))
    with pytest.raises(ParameterError, match="order"):
        element(0)
    with pytest.raises(ParameterError, match="mu"):
        Material(mu=0.0)
    with pytest.raises(ParameterError, match="lam"):
        Material(lam=-2.0, mu=1.0)
    with pytest.raises(ParameterError, match="kappa_t2"):
        Material.from_kappa(1.0, 0.5)
    with pytest.raises(ParameterError, match="kappa_t2"):
        Material.from_kappa(0.0, 1.0)
    with pytest.raises(ParameterError, match="solver"):
        solve_linear(None, None, solver="cg")
    bare = MeshTri1()  # no boundary names
    with pytest.raises(ParameterError, match="inner"):
        solve(bare, 1, Material(), radial_load(1.0))


@pytest.mark.parametrize("load", ["radial", "rotation"])
@pytest.mark.parametrize("kappa2", [0.0, 2.0, -3.0])
def test_quad_convergence_in_p_and_h(load, kappa2):
    # conforming (facet dofs of every order agree between neighbours): the error
    # falls like h^(p+1) and exponentially in p; a non-conforming space would stall
    ex = solve_quads(3, 4, 0.3, kappa2, load)[2][0]
    e = [solve_quads(p, 4, 0.3, kappa2, load)[0].errors(ex)["l2_rel"] for p in (3, 5, 7)]
    assert e[0] > 100 * e[1] > 100 * 100 * e[2] and e[2] < 1e-7
    s1, _, (ex, dex) = solve_quads(4, 6, 0.4, kappa2, load)
    s2, _, _ = solve_quads(4, 12, 0.2, kappa2, load)
    rate = math.log(s1.errors(ex)["l2_rel"] / s2.errors(ex)["l2_rel"]) / math.log(2)
    assert rate > 4.5
    assert s2.errors(ex, dex)["h1_rel"] < s1.errors(ex, dex)["h1_rel"] / 10


def test_quad_graded_against_power_law():
    from tests.continuum.test_graded import _power_law, _power_material, _radial_vector

    alpha, nu, g0 = -0.5, 1 / 3, -0.3
    for load in ("radial", "rotation"):
        mat = _power_material(1.0, alpha, nu, g0, load)
        exact = _radial_vector(_power_law(1.0, 3.0, 0.2, alpha, nu, g0, load), load)
        m = mesh.polar_quads(1.0, 3.0, 6, 0.3)
        drive = radial_load(0.2) if load == "radial" else rotation_load(0.2)
        e6 = solve(m, 6, mat, drive).errors(exact)["l2_rel"]
        e8 = solve(m, 8, mat, drive).errors(exact)["l2_rel"]
        assert e6 < 1e-7 and e8 < 1e-10
