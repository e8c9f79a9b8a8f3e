"""Correlated neighbouring sectors (screening.analysis.kappa.angular): circular block draws,
their variance against the closed forms, the sectors' influence and the block chosen."""

import numpy as np
import pytest

from screening.analysis.kappa import KappaOptions
from screening.analysis.kappa.angular import (andrews_bandwidth, block_draws, check_block,
                                              choose_block, lag_correlation, sector_influence)
from screening.analysis.kappa.bootstrap import error_scale, scale_dof, sector_draws
from screening.errors import ParameterError

S = 16


def _ma1(theta, n, seed):
    """(n, S) circular MA(1) sector series y_s = e_s + θ e_{s+1}: γ0 = 1 + θ², γ1 = θ."""
    e = np.random.default_rng(seed).standard_normal((n, S))
    return e + theta * np.roll(e, -1, axis=1)


def _bartlett_expectation(theta, L):
    """E of the circular block bootstrap's variance of the mean of a circular MA(1)
    series, times S/(S − L): (Σ_{|h|<L} (1 − |h|/L) γ_h − L V) / (S − L), with
    V = var(mean) = (γ0 + 2 γ1)/S (E of a demeaned γ̂_h is γ_h − V on a circle)."""
    g = {0: 1 + theta**2, 1: theta}
    V = (g[0] + 2 * g[1]) / S
    bart = sum((1 - abs(h) / L) * g.get(abs(h), 0.0) for h in range(-L + 1, L))
    return (bart - L * V) / (S - L)


def test_block_one_is_the_iid_draws_and_blocks_are_contiguous():
    np.testing.assert_array_equal(block_draws(S, 1, 50, 3), sector_draws(S, 50, 3))
    d = block_draws(S, 4, 300, 1)
    assert d.shape == (300, S) and np.all(d.sum(axis=1) == S)
    # 8 sectors in blocks of 4: every replicate is the sum of two circular runs of 4
    run = [np.roll(np.r_[np.ones(4, int), np.zeros(4, int)], s) for s in range(8)]
    pairs = {tuple(a + b) for a in run for b in run}
    assert all(tuple(row) in pairs for row in block_draws(8, 4, 200, 2))


def test_block_draws_give_the_bartlett_variance_of_a_fixed_series():
    """For one fixed series the variance of the replicate means is exactly
    S⁻¹ Σ_{|h|<L} (1 − |h|/L) γ̂_h (circular sample autocovariances)."""
    y = _ma1(0.8, 1, 0)[0]
    c = y - y.mean()
    gam = [np.mean(c * np.roll(c, -h)) for h in range(S)]
    for L in (1, 2, 4):
        means = block_draws(S, L, 40000, 7 + L) @ y / S
        exact = sum((1 - abs(h) / L) * gam[abs(h)] for h in range(-L + 1, L)) / S
        assert np.var(means) == pytest.approx(exact, rel=0.04), L


@pytest.mark.parametrize("theta", [0.0, 1.0])
def test_iid_draws_are_short_on_correlated_sectors_and_blocks_match_the_closed_form(theta):
    """Circular MA(1) sectors: the true variance of their mean is (1 + θ)²/S.  The i.i.d.
    bootstrap with the √(S/(S−1)) factor is unbiased on white sectors (θ = 0) and less
    than half of it at θ = 1; blocks of L with the factor S/(S − L) have the closed-form
    Bartlett expectation, unbiased again on white sectors."""
    series = _ma1(theta, 1500, 11)
    truth = (1 + theta) ** 2 / S
    for L in (1, 2, 4):
        # fresh draws for every series: one shared set of 200 would bias all alike
        v = np.array([np.var(block_draws(S, L, 200, k) @ y / S, ddof=1)
                      for k, y in enumerate(series)]) * S / (S - L)
        mean, se = v.mean(), v.std(ddof=1) / np.sqrt(len(v))
        assert abs(mean - _bartlett_expectation(theta, L)) < 4 * se + 0.01 * mean, (L, mean)
        if theta == 0:
            assert abs(mean - truth) < 4 * se + 0.01 * truth
    if theta:
        assert _bartlett_expectation(theta, 1) < 0.5 * truth
        assert _bartlett_expectation(theta, 1) < _bartlett_expectation(theta, 2) < \
            _bartlett_expectation(theta, 4) < truth


def test_small_cluster_factors_count_blocks():
    assert error_scale(16, block=2) == pytest.approx(error_scale(8))
    assert scale_dof(16, block=2) == 7 and scale_dof(16, 3, 2) == 21
    assert error_scale(16, block=1) == error_scale(16)


def test_influence_recovers_a_linear_statistic_and_the_lag_correlation():
    c = np.sin(np.arange(S) * 2 * np.pi / S)  # lag-1 correlation cos(2π/S)
    d = sector_draws(S, 200, 0)
    np.testing.assert_allclose(sector_influence(d, d @ c + 3.0), c - c.mean(), atol=1e-10)
    assert lag_correlation(c) == pytest.approx(np.cos(2 * np.pi / S))
    assert np.isnan(lag_correlation(np.ones(S)))


def test_the_block_is_one_on_white_sectors_and_two_on_strongly_correlated_ones():
    d = sector_draws(S, 200, 4)
    white = [choose_block(d, d @ _ma1(0.0, 1, k)[0], S).block for k in range(200)]
    corr = [choose_block(d, d @ _ma1(1.0, 1, k)[0], S).block for k in range(200)]
    assert np.mean(np.array(white) == 1) > 0.85
    assert np.mean(np.array(corr) == 2) > 0.6
    assert set(white + corr) <= {1, 2}  # at least 8 blocks of 16
    assert andrews_bandwidth(0.0, S) == 0 and andrews_bandwidth(-0.5, S) == 0
    assert andrews_bandwidth(0.3, S) < andrews_bandwidth(0.6, S)


@pytest.mark.parametrize("block", [3, 0, 16, 2.5, True])
def test_a_bad_block_is_refused(block):
    with pytest.raises(ParameterError, match="sector_block"):
        KappaOptions(sector_block=block)
    assert check_block(4, 16) == 4
