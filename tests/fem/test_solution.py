"""The Solution record: point evaluation, angular averages, fluxes, error norms."""

import math

import numpy as np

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
