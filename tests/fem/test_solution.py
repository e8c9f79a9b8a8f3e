"""The Solution record: point evaluation, angular averages, fluxes, error norms."""

import dataclasses
import math

import numpy as np
import pytest

from screening.fem.solution import Solution
from tests.fem.cases import D0, R_IN, R_OUT, solve_annulus, solve_quads


def test_elastic_dipole_flux_vanishes_with_refinement():
    fl = []
    for n in (16, 32):
        s, th, _ = solve_annulus(2 * math.pi / n, 3)
        fl.append(np.max(np.abs(s.dipole_flux([1.5, 2.0, 2.5]))))
    # Eq. 1 has a constant divergence: the FE flux is pure discretisation error
    assert fl[1] < fl[0] / 4
    assert fl[1] < 1e-3


def test_screened_dipole_flux_and_ratio():
    s, th, _ = solve_annulus(2 * math.pi / 32, 3, kappa2=2.0)
    r = np.array([1.5, 2.0])
    flux = s.dipole_flux(r)
    assert np.allclose(flux, th.dipole_flux(r), rtol=2e-3, atol=1e-4)
    ratio = flux / s.displacement_flux(r)
    assert np.allclose(ratio, -2.0, rtol=5e-3)
    assert np.allclose(s.divergence_average(r), th.divergence(r), atol=3e-4)


def test_point_evaluation_curved_cells_and_outside():
    s, th, (ex, _) = solve_annulus(2 * math.pi / 16, 3, kappa2=2.0)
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


def test_quad_solution_evaluation_and_check():
    s, th, (ex, dex) = solve_quads(8, 6, 0.3, 2.0, "rotation")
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


def test_solution_record():
    s, _, _ = solve_annulus(2 * math.pi / 12, 2, kappa2=1.0)
    assert s.order == 2 and s.solver == "superlu" and set(s.timings) == {"assemble", "solve"}
    b = s.basis
    inner = b.get_dofs("inner").all()
    outer = b.get_dofs("outer").all()
    assert s.ndofs == 2 * (b.N - len(np.union1d(inner, outer)))  # the free ones
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.u = None
    # built by hand (as cg_field.onto_mesh does): all dofs, and the caller's dict copied
    timings = {"solve": 1.0}
    t = Solution(s.mesh, b, s.u, s.material, timings=timings)
    timings["solve"] = 2.0
    assert t.timings == {"solve": 1.0} and t.ndofs == 2 * b.N and t.solver == ""
    # the lazily built parts are built once
    assert t.locator is t.locator
    assert t.recovered_divergence() is t.recovered_divergence()
    x = np.array([[1.5, -2.0], [0.3, 1.1]])
    assert np.array_equal(t(x), s(x))
    q, _, _ = solve_quads(5, 4, 0.5)
    assert q.order == 5


def test_divergence_and_gradient_of_a_linear_field():
    # a field in the space is reproduced exactly: d = (a x + b y, c x + e y)
    s, _, _ = solve_annulus(2 * math.pi / 12, 2)
    a, b_, c, e = 0.3, -0.2, 0.7, 0.1
    xd = s.basis.doflocs
    u = np.vstack([a * xd[0] + b_ * xd[1], c * xd[0] + e * xd[1]])
    f = Solution(s.mesh, s.basis, u, s.material)
    rng = np.random.default_rng(2)
    r, t = rng.uniform(1.1, 2.9, 50), rng.uniform(0, 2 * np.pi, 50)
    x = np.vstack([r * np.cos(t), r * np.sin(t)])
    assert np.allclose(f(x), [a * x[0] + b_ * x[1], c * x[0] + e * x[1]], atol=1e-12)
    assert np.allclose(f.gradient(x), np.array([[a, b_], [c, e]])[:, :, None], atol=1e-12)
    assert np.allclose(f.divergence(x), a + e, atol=1e-12)
    assert f.errors(lambda y: np.array([a * y[0] + b_ * y[1], c * y[0] + e * y[1]]))["l2"] < 1e-12
