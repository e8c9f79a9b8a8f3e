"""The weak-form dipole ratio (screening.analysis.kappa.dipole) on closed forms."""

import numpy as np
import pytest

from screening.analysis import coarse
from screening.errors import ParameterError
from screening.analysis.kappa import DipoleWindows
from screening.continuum.theory import RadialSolution


def centres(edges):
    return 0.5 * (edges[1:] + edges[:-1])


@pytest.mark.parametrize("k2", [0.023**2, -0.03**2, 0.06**2])
def test_local_ratio_is_kappa2_on_the_closed_form(k2):
    """-∫g Lφ r dr / ∫g φ r dr = κ² for g the exact profile (fine bins)."""
    sol = RadialSolution(5.0, 172.0, 1.25, k2)
    edges = coarse.bin_edges(8.0, 170.0, width=0.05)
    w = DipoleWindows.sliding(edges, 6)
    g = sol.displacement(centres(edges))
    _, local = w.kappa2(g)
    P = w.fluxes(g)[1]
    ok = np.abs(P) > 1e-3 * np.max(np.abs(P))
    np.testing.assert_allclose(local[ok], k2, rtol=2e-3)


def test_eq1_has_no_dipoles():
    """∇·d is constant for Eq. 1: the dipole flux vanishes (the null test)."""
    edges = coarse.bin_edges(8.0, 170.0, width=0.05)
    g = RadialSolution(5.0, 172.0, 1.25, 0.0).displacement(centres(edges))
    k2, _ = DipoleWindows.multiscale(edges).kappa2(g)
    assert abs(k2) < 1e-8


def test_many_profiles_at_once_match_one_by_one():
    edges = coarse.bin_edges(8.0, 170.0, width=1.0)
    w = DipoleWindows.multiscale(edges)
    rng = np.random.default_rng(0)
    G = RadialSolution(5.0, 172.0, 1.25, 0.02**2).displacement(centres(edges)) + \
        0.01 * rng.standard_normal((5, len(edges) - 1))
    np.testing.assert_allclose(w.kappa2_many(G), [w.kappa2(g)[0] for g in G], rtol=1e-12)


def test_ratio_scales_as_inverse_length_squared():
    edges = coarse.bin_edges(8.0, 170.0, width=0.5)
    g = RadialSolution(5.0, 172.0, 1.25, 0.02**2).displacement(centres(edges))
    a = DipoleWindows.multiscale(edges).kappa2(g)[0]
    b = DipoleWindows.multiscale(edges / 100).kappa2(g / 100)[0]
    assert b == pytest.approx(a * 1e4, rel=1e-10)


def test_bad_input():
    edges = coarse.bin_edges(8.0, 170.0, width=1.0)
    with pytest.raises(ParameterError, match="windows"):
        DipoleWindows.sliding(edges, 0)
    g = np.ones(len(edges) - 1)
    g[3] = np.nan
    with pytest.raises(ParameterError, match="empty bin"):
        DipoleWindows.multiscale(edges).kappa2(g)
