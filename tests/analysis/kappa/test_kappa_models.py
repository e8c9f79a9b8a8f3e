"""The four models and their fit (screening.analysis.kappa.models) against the closed forms."""

import numpy as np
import pytest

from screening.analysis import coarse
from screening.analysis.kappa import ProfileFitter
from screening.analysis.kappa.models import Bins, shape_grid, unit_shape
from screening.continuum.theory import RadialSolution

EDGES = coarse.bin_edges(7.2, 171.0, bins=30)


@pytest.mark.parametrize("sign", [1, -1])
def test_shape_grid_agrees_with_the_closed_form(sign):
    r = np.linspace(5.0, 172.0, 200)
    s = np.array([0.02, 0.5, 3.0, 3.9, 12.0, 150.0, 399.0])
    grid = shape_grid(sign, s / 172.0, 5.0, 172.0, r)
    for row, si in zip(grid, s):
        ref = RadialSolution(5.0, 172.0, 1.0, sign * (si / 172.0) ** 2).displacement(r)
        np.testing.assert_allclose(row, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_bins_average_exactly_integrate_cubics():
    b = Bins([1.0, 2.0, 4.0])
    # area mean of r^2 over [a, b] with weight r: (b^4 - a^4) / 4 / ((b^2 - a^2) / 2)
    want = [(2**4 - 1) / 2 / (2**2 - 1), (4**4 - 2**4) / 2 / (4**2 - 2**2)]
    np.testing.assert_allclose(b.of(lambda r: r**2), want, rtol=1e-14)


@pytest.mark.parametrize("kappa2", [0.023**2, 0.04**2, -(0.02**2)])
@pytest.mark.parametrize("d0", [None, 1.25])
def test_fitter_is_exact_on_exact_bin_averages(kappa2, d0):
    """Bin averages of the exact profile (no sampling noise) give κ² to 1e-7."""
    fitter = ProfileFitter(EDGES, 5.0, 172.0)
    y = fitter.bins.of(RadialSolution(5.0, 172.0, 1.25, kappa2).displacement)
    fits = fitter.fit(y, np.full(len(y), 1e-3), d0)
    name = "screened" if kappa2 > 0 else "localised"
    assert fits[name].kappa2 == pytest.approx(kappa2, rel=1e-7)
    assert fits[name].amplitude == pytest.approx(1.25, rel=1e-7)
    assert fits[name].chi2 < 1e-6  # rounding of the variable-projection χ² (yWy ~ 1e7)
    assert fits["elastic"].chi2 > 1e3


def test_elastic_models_are_exact_on_their_own_shapes():
    fitter = ProfileFitter(EDGES, 5.0, 172.0)
    y = fitter.bins.of(lambda r: -0.002 * r + 6.26 / r)
    fits = fitter.fit(y, np.full(len(y), 1e-3))
    assert fits["elastic_compliant"].coefficients == pytest.approx((-0.002, 6.26), rel=1e-9)
    y = fitter.bins.of(RadialSolution(5.0, 172.0, 0.8, 0.0).displacement)
    fits = fitter.fit(y, np.full(len(y), 1e-3))
    assert fits["elastic"].amplitude == pytest.approx(0.8, rel=1e-12)
    assert fits["elastic"].chi2 < 1e-12
    np.testing.assert_allclose(fitter.curve(fits["elastic"]), y, rtol=1e-12)


@pytest.mark.parametrize("d0", [None, 1.25])
def test_vectorised_replicate_fit_matches_the_single_fit(d0):
    """fit_many (bootstrap replicates) = fit(refine=False) row by row, and both are within
    the grid's parabolic accuracy of the Brent-refined κ²."""
    rng = np.random.default_rng(0)
    fitter = ProfileFitter(EDGES, 5.0, 172.0)
    y0 = fitter.bins.of(RadialSolution(5.0, 172.0, 1.25, 0.015**2).displacement)
    Y = y0 + 0.01 * rng.standard_normal((6, len(y0)))
    E = np.full(Y.shape, 0.01)
    many = fitter.fit_many(Y, E, d0)
    for i in range(len(Y)):
        one = fitter.fit(Y[i], E[i], d0, refine=False)
        exact = fitter.fit(Y[i], E[i], d0)
        for m in one:
            assert many[m][0][i] == pytest.approx(one[m].chi2, rel=1e-9, abs=1e-9)
            assert many[m][1][i] == pytest.approx(one[m].kappa2, rel=1e-9, abs=1e-15)
        assert one["screened"].kappa2 == pytest.approx(exact["screened"].kappa2, rel=1e-3)


def test_unit_shape_is_nan_on_a_resonance():
    from screening.continuum.resonances import resonances

    k1 = resonances(5.0, 172.0, 1)[0]
    assert np.isnan(unit_shape(k1**2, 5.0, 172.0, np.array([50.0]))).all()
