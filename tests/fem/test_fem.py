"""2D FEM against the closed forms: assembly, convergence rates, loads, dipoles."""

import math

import numpy as np
import pytest
from skfem import Basis, ElementVector

from screening.fem import solver as fem
from screening.fem import mesh
from screening.errors import ParameterError
from screening.continuum.theory import RadialSolution

R_IN, R_OUT, D0 = 1.0, 3.0, 0.2


def _solve(h, order, kappa2=0.0, load="radial", generator="structured", kappa_t2=None,
           geometry=None, solver="auto", h_max=None):
    m = mesh.annulus(R_IN, R_OUT, h, geometry=geometry or order, generator=generator,
                     h_max=h_max)
    mat = fem.Material.from_kappa(kappa2, kappa_t2)
    f = fem.radial_load(D0) if load == "radial" else fem.rotation_load(D0)
    s = fem.solve(m, order, mat, f, solver=solver)
    k2 = mat.kappa_t2 if load == "rotation" else mat.kappa2
    th = RadialSolution(R_IN, R_OUT, D0, k2, load=load)
    return s, th, fem.axisymmetric_field(th, load)


def _rates(hs, errs):
    return np.diff(np.log(errs)) / np.diff(np.log(hs))


@pytest.mark.parametrize("graded", [False, True])
def test_assembly_matches_scikit_fem_form(graded):
    m = mesh.annulus(R_IN, R_OUT, 0.8, geometry=3)
    if graded:
        mat = fem.Material(lam=lambda r: 1.7 + 0.3 * r, mu=lambda r: 0.6 * r**-0.5,
                           gamma=lambda r: 0.9 * np.cos(r))
    else:
        mat = fem.Material(lam=1.7, mu=0.6, gamma=0.9)
    for p in (1, 2, 3):
        b = fem.basis(m, p)
        K = fem.assemble(b, mat)
        bv = Basis(m, ElementVector(fem.element(p)), intorder=2 * p)
        ref = fem.screened_elasticity(mat).assemble(bv)
        # scikit-fem's vector dofs are interleaved like ours
        assert abs(K - ref).max() < 1e-12 * abs(ref).max()
    if not graded:
        # the elastic part is scikit-fem's own linear_elasticity
        el = fem.linear_elasticity(mat.lam, mat.mu).assemble(bv)
        M = fem.screened_elasticity(fem.Material(lam=0.0, mu=1.0, gamma=-1.0))
        mass = M.assemble(bv) - fem.linear_elasticity(0.0, 1.0).assemble(bv)
        assert abs(K - (el - mat.gamma * mass)).max() < 1e-12 * abs(ref).max()


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("kappa2", [0.0, 2.0])
def test_convergence_rates_curved_polar(order, kappa2):
    hs = [2 * math.pi / n for n in ((16, 32) if order >= 3
                                    else (16, 32, 64))]
    l2, h1 = [], []
    for h in hs:
        s, th, (ex, dex) = _solve(h, order, kappa2)
        e = s.errors(ex, dex)
        l2.append(e["l2_rel"])
        h1.append(e["h1_rel"])
    assert _rates(hs, l2)[-1] > order + 1 - 0.3
    assert _rates(hs, h1)[-1] > order - 0.3


@pytest.mark.parametrize("order", [2, 3])
def test_convergence_on_gmsh_meshes(order):
    # boundary-curved unstructured meshes, screened
    hs = [0.5, 0.25]
    l2 = [_solve(h, order, 2.0, generator="gmsh")[0].errors(
        _solve(h, order, 2.0, generator="gmsh")[2][0])["l2_rel"] for h in hs]
    assert _rates(hs, l2)[-1] > order + 1 - 0.5


def test_straight_geometry_limits_p2():
    # P2 on a polygonal circle stalls at the O(h^2) geometry error: the curved
    # geometry is what buys the rate (this would fail if curving were a no-op)
    hs = [2 * math.pi / 16, 2 * math.pi / 32]
    straight = [_solve(h, 2, geometry=1)[0] for h in hs]
    curved = [_solve(h, 2)[0] for h in hs]
    ex = _solve(hs[0], 2)[2][0]
    es = [s.errors(ex)["l2_rel"] for s in straight]
    ec = [s.errors(ex)["l2_rel"] for s in curved]
    assert _rates(hs, es)[-1] < 2.3
    assert ec[-1] < es[-1] / 10


def test_rotational_load_sees_kappa_t():
    # κ_T² = 3 κ_L² by default; the FE field must match the κ_T closed form and
    # clearly not the κ_L one
    s, th, (ex, _) = _solve(2 * math.pi / 32, 3, kappa2=2.0, load="rotation")
    assert s.errors(ex)["l2_rel"] < 1e-3
    wrong = fem.axisymmetric_field(RadialSolution(R_IN, R_OUT, D0, 2.0, "rotation"),
                                   "rotation")[0]
    assert s.errors(wrong)["l2_rel"] > 1e-2
    r = np.linspace(1.1, 2.9, 5)
    assert np.allclose(s.angular_average(r, "azimuthal"), th.displacement(r), atol=2e-4)
    assert np.allclose(s.angular_average(r, "radial"), 0, atol=1e-8)


def test_explicit_kappa_t():
    s, th, (ex, _) = _solve(2 * math.pi / 24, 3, kappa2=1.0, kappa_t2=5.0, load="rotation")
    assert th.kappa2 == pytest.approx(5.0)
    assert s.errors(ex)["l2_rel"] < 3e-3
    wrong = fem.axisymmetric_field(RadialSolution(R_IN, R_OUT, D0, 3.0, "rotation"),
                                   "rotation")[0]
    assert s.errors(wrong)["l2_rel"] > 3e-2


def test_negative_kappa2():
    s, th, (ex, _) = _solve(2 * math.pi / 24, 3, kappa2=-9.0)
    assert s.errors(ex)["l2_rel"] < 3e-4


def test_elastic_dipole_flux_vanishes_with_refinement():
    fl = []
    for n in (16, 32):
        s, th, _ = _solve(2 * math.pi / n, 3)
        fl.append(np.max(np.abs(s.dipole_flux([1.5, 2.0, 2.5]))))
    # Eq. 1 has a constant divergence: the FE flux is pure discretisation error
    assert fl[1] < fl[0] / 4
    assert fl[1] < 1e-3


def test_screened_dipole_flux_and_ratio():
    s, th, _ = _solve(2 * math.pi / 32, 3, kappa2=2.0)
    r = np.array([1.5, 2.0])
    flux = s.dipole_flux(r)
    assert np.allclose(flux, th.dipole_flux(r), rtol=2e-3, atol=1e-4)
    ratio = flux / s.displacement_flux(r)
    assert np.allclose(ratio, -2.0, rtol=5e-3)
    assert np.allclose(s.divergence_average(r), th.divergence(r), atol=3e-4)


def test_point_evaluation_curved_cells_and_outside():
    s, th, (ex, _) = _solve(2 * math.pi / 16, 3, kappa2=2.0)
    rng = np.random.default_rng(1)
    r = np.concatenate([R_IN + (R_OUT - R_IN) * rng.random(2000),
                        [R_IN * (1 + 1e-9), R_OUT * (1 - 1e-9)]])
    t = 2 * np.pi * rng.random(r.size)
    x = np.vstack([r * np.cos(t), r * np.sin(t)])
    v = s(x)
    assert np.all(np.isfinite(v))
    # max error of a P3 field on 16 cells around: ~1e-3 of max|d| = 0.33
    assert np.max(np.abs(v - ex(x))) < 3e-3
    assert np.max(np.abs(v - ex(x))) > 0  # really the FE field, not the datum
    # outside the domain: NaN, not an extrapolated number
    out = s(np.array([[0.0, 0.5 * R_IN, 2 * R_OUT], [0.0, 0.0, 0.0]]))
    assert np.all(np.isnan(out))


def test_solvers_agree():
    a = _solve(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu")[0]
    b = _solve(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu-colamd")[0]
    assert np.allclose(a.u, b.u, atol=1e-12)
    if fem._have_pardiso():
        c = _solve(2 * math.pi / 16, 2, kappa2=2.0, solver="pardiso")[0]
        assert np.allclose(a.u, c.u, atol=1e-10)


def test_indefinite_operator_beyond_first_resonances():
    # Γ past several Dirichlet eigenvalues: a direct solver still gets it right
    k2 = 40.0
    k = math.sqrt(3 * k2)  # κ_T, the finer of the two scales
    s, th, (ex, _) = _solve(2 * math.pi / 48, 3, kappa2=k2, h_max=0.5 / k)
    assert s.errors(ex)["l2_rel"] < 1e-3


def test_export_vtu_and_xdmf(tmp_path):
    import meshio

    s, _, _ = _solve(2 * math.pi / 12, 3)
    for name in ("f.vtu", "f.xdmf"):
        path = s.export(tmp_path / name)
        back = meshio.read(path)
        assert back.point_data["d"].shape[1] == 3
        assert np.isfinite(back.point_data["d"]).all()
        r = np.hypot(back.points[:, 0], back.points[:, 1])
        assert r.min() == pytest.approx(R_IN, rel=1e-9)
    with pytest.raises(ParameterError, match="path"):
        s.export(tmp_path / "f.txt")


def test_bad_inputs():
    m = mesh.annulus(R_IN, R_OUT, 0.5)
    with pytest.raises(ParameterError, match="order"):
        fem.solve(m, 5, fem.Material(), fem.radial_load(1.0))
    with pytest.raises(ParameterError, match="order"):
        fem.element(0)
    with pytest.raises(ParameterError, match="mu"):
        fem.Material(mu=0.0)
    with pytest.raises(ParameterError, match="lam"):
        fem.Material(lam=-2.0, mu=1.0)
    with pytest.raises(ParameterError, match="kappa_t2"):
        fem.Material.from_kappa(1.0, 0.5)
    with pytest.raises(ParameterError, match="kappa_t2"):
        fem.Material.from_kappa(0.0, 1.0)
    with pytest.raises(ParameterError, match="solver"):
        fem.solve_linear(None, None, solver="cg")
    bare = mesh.MeshTri1()  # no boundary names
    with pytest.raises(ParameterError, match="inner"):
        fem.solve(bare, 1, fem.Material(), fem.radial_load(1.0))


# ------------------------------------------------- Q_p on the polar quadrilaterals
def _solve_quads(order, n_theta, step, kappa2=0.0, load="radial", material=None):
    m = mesh.polar_quads(R_IN, R_OUT, n_theta, step)
    mat = material or fem.Material.from_kappa(kappa2)
    f = fem.radial_load(D0) if load == "radial" else fem.rotation_load(D0)
    s = fem.solve(m, order, mat, f)
    k2 = mat.kappa_t2 if load == "rotation" else mat.kappa2
    th = RadialSolution(R_IN, R_OUT, D0, k2, load=load)
    return s, th, fem.axisymmetric_field(th, load)


@pytest.mark.parametrize("graded", [False, True])
def test_quad_assembly_matches_scikit_fem_form(graded):
    # the per-cell blocked products (and the exact polar map) against scikit-fem's
    # own form assembly on the same ElementQuadGLL basis and mapping
    m = mesh.polar_quads(R_IN, R_OUT, 5, 0.5)
    if graded:
        mat = fem.Material(lam=lambda r: 1.7 + 0.3 * r, mu=lambda r: 0.6 * r**-0.5,
                           gamma=lambda r: 0.9 * np.cos(r))
    else:
        mat = fem.Material.from_kappa(1.3)
    for p in (2, 4):
        b = fem.basis(m, p)
        K, gd = fem._local_matrices_blocked(b, mat)
        nel, k = gd.shape
        rows = np.broadcast_to(gd[:, :, None], (nel, k, k)).ravel()
        cols = np.broadcast_to(gd[:, None, :], (nel, k, k)).ravel()
        import scipy.sparse as sp

        A = sp.csr_matrix((K.ravel(), (rows, cols)), shape=(2 * b.N, 2 * b.N))
        bv = Basis(m, ElementVector(fem.ElementQuadGLL(p)), mapping=m._polar_map,
                   intorder=2 * p)
        ref = fem.screened_elasticity(mat).assemble(bv)
        assert abs(A - ref).max() < 1e-11 * abs(ref).max()


def test_polar_map_is_exact():
    m = mesh.polar_quads(R_IN, R_OUT, 6, 0.4, h_max=0.6)
    lay = m._polar_quad
    assert lay.n_g > 0 and lay.n_u > 0  # both kinds of layer
    X = np.random.default_rng(3).random((2, 7))
    x = m._polar_map.F(X)  # (2, nel, 7)
    r = np.hypot(x[0], x[1])
    assert r.min() >= R_IN * (1 - 1e-14) and r.max() <= R_OUT * (1 + 1e-14)
    # inverse and Jacobian (against finite differences)
    Xb = m._polar_map.invF(x)
    assert np.allclose(Xb, np.broadcast_to(X[:, None, :], Xb.shape), atol=1e-12)
    e = 1e-6
    dF = (m._polar_map.F(X + [[e], [0]]) - m._polar_map.F(X - [[e], [0]])) / (2 * e)
    assert np.allclose(m._polar_map.DF(X)[:, 0], dF, rtol=1e-6, atol=1e-8)
    # the cells tile the annulus: sum of |det DF| w is its area
    b = fem.basis(m, 3)
    assert abs(b.dx.sum() - math.pi * (R_OUT**2 - R_IN**2)) < 1e-11 * R_OUT**2


@pytest.mark.parametrize("load", ["radial", "rotation"])
@pytest.mark.parametrize("kappa2", [0.0, 2.0, -3.0])
def test_quad_convergence_in_p_and_h(load, kappa2):
    # conforming (facet dofs of every order agree between neighbours): the error
    # falls like h^(p+1) and exponentially in p; a non-conforming space would stall
    ex = _solve_quads(3, 4, 0.3, kappa2, load)[2][0]
    e = [_solve_quads(p, 4, 0.3, kappa2, load)[0].errors(ex)["l2_rel"] for p in (3, 5, 7)]
    assert e[0] > 100 * e[1] > 100 * 100 * e[2] and e[2] < 1e-7
    s1, _, (ex, dex) = _solve_quads(4, 6, 0.4, kappa2, load)
    s2, _, _ = _solve_quads(4, 12, 0.2, kappa2, load)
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
        drive = fem.radial_load(0.2) if load == "radial" else fem.rotation_load(0.2)
        e6 = fem.solve(m, 6, mat, drive).errors(exact)["l2_rel"]
        e8 = fem.solve(m, 8, mat, drive).errors(exact)["l2_rel"]
        assert e6 < 1e-7 and e8 < 1e-10


def test_quad_solution_evaluation_and_check():
    s, th, (ex, dex) = _solve_quads(8, 6, 0.3, 2.0, "rotation")
    rng = np.random.default_rng(5)
    r = rng.uniform(R_IN, R_OUT, 500)
    t = rng.uniform(0, 2 * np.pi, 500)
    x = np.vstack([r * np.cos(t), r * np.sin(t)])
    assert np.abs(s(x) - ex(x)).max() < 1e-7 * D0
    assert np.abs(s.gradient(x) - dex(x)).max() < 1e-5 * D0
    rr = np.array([R_IN, 1.7, R_OUT])
    assert np.allclose(s.angular_average(rr, "azimuthal"), th.displacement(rr),
                       atol=1e-9 * D0)
    assert np.isnan(s(np.array([[0.0, 5.0], [0.0, 0.0]]))).all()
    # the values-only check equals the basis-built L2 error
    a, b = s.l2_error(ex), s.errors(ex, intorder=2 * 8 + 10)["l2_rel"]
    assert abs(a - b) < 1e-3 * b


def test_quad_export(tmp_path):
    import meshio

    s, _, _ = _solve_quads(3, 4, 0.8)
    out = meshio.read(s.export(tmp_path / "f.vtu"))
    assert out.cells[0].type == "quad" and len(out.cells[0].data) == 9 * s.mesh.t.shape[1]
    assert np.isfinite(out.point_data["d"]).all()
