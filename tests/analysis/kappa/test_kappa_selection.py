"""The significance rule (screening.analysis.kappa.selection): its pieces, and its calibration on
binned synthetic profiles with the measured noise (false positives at α, power)."""

import math

import numpy as np
import pytest
from scipy import stats

from screening.analysis.kappa import KappaOptions, ModelFit, ProfileFitter, analyse_binned
from screening.analysis.kappa.selection import (bootstrap_p, critical_statistic, decide,
                                                decide_dipole, goodness, goodness_bootstrap,
                                                min_replicates, null_world, smallest_p,
                                                statistics)
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for


def fits(chi2):
    return {m: ModelFit(m, {"screened": 1e-4, "localised": -1e-4}.get(m, 0.0), 1.0, (), c, 2, 28)
            for m, c in chi2.items()}


def test_bootstrap_p_counts_ties_and_the_observation():
    assert bootstrap_p(3.0, [1.0, 3.0, 5.0, 0.0]) == pytest.approx(3 / 5)
    assert bootstrap_p(9.0, np.zeros(199)) == pytest.approx(1 / 200)
    assert math.isnan(bootstrap_p(1.0, []))


def _scale_noisy_worlds(order, nu, worlds=3000, b=200, seed=3):
    """Data sets whose statistic T has a known null law (χ²₁, or |N(0, 1)| for order 1)
    and whose B bootstrap replicates carry that law times a scale c ~ χ²_ν/ν of their
    own (a covariance estimated from ν + 1 clusters): (T, T*) per world."""
    rng = np.random.default_rng(seed)
    g = rng.standard_normal((worlds, b + 1))
    x = g**2 if order == 2 else np.abs(g)
    c = rng.chisquare(nu, worlds)[:, None] / nu
    return x[:, 0], x[:, 1:] * (c if order == 2 else np.sqrt(c))


@pytest.mark.parametrize("order", [2, 1])
def test_scale_mixed_p_is_calibrated_where_the_counting_p_is_not(order):
    """With the replicates' scale uncertain (ν = 8), the counting p rejects too often
    (the normal-for-t error: about 0.086 at α = 0.05, 0.033 at 0.01); mixed over χ²_ν/ν it
    rejects at α, inside the 99.9 % binomial band of 3000 worlds."""
    T, star = _scale_noisy_worlds(order, 8)
    for alpha in (0.05, 0.01):
        lo, hi = stats.binom.interval(0.999, len(T), alpha)
        counting = sum(bootstrap_p(t, v) < alpha for t, v in zip(T, star))
        mixed = sum(bootstrap_p(t, v, 8, order) < alpha for t, v in zip(T, star))
        assert counting > hi, (alpha, counting, hi)
        assert lo <= mixed <= hi, (alpha, mixed, lo, hi)


def test_scale_mixed_p_limits_and_closed_form():
    v = np.array([1.0, 2.0, 4.0])
    own = stats.chi2.cdf(15, 15)  # the observation's own term, P(c' <= 1)
    assert bootstrap_p(0.0, v, 15) == 1.0
    assert bootstrap_p(1e9, v, 15) == pytest.approx(own / 4)  # beyond every replicate
    assert smallest_p(3, 15) == pytest.approx(own / 4) and smallest_p(3) == 1 / 4
    expect = (own + sum(stats.chi2.cdf(15 * x / 2.5, 15) for x in v)) / 4
    assert bootstrap_p(2.5, v, 15) == pytest.approx(expect, rel=1e-12)
    expect1 = (own + sum(stats.chi2.cdf(15 * (x / 2.5) ** 2, 15) for x in v)) / 4
    assert bootstrap_p(2.5, v, 15, order=1) == pytest.approx(expect1, rel=1e-12)
    # a scale known exactly (ν → ∞) is the counting p with the observation at mid-rank
    rng = np.random.default_rng(0)
    null = rng.chisquare(1, 999)
    assert bootstrap_p(3.0, null, 10**7) == pytest.approx(bootstrap_p(3.0, null) - 0.5e-3,
                                                          abs=2e-4)


def test_critical_statistic_is_where_the_mixed_p_crosses_alpha():
    null = np.random.default_rng(2).chisquare(1, 199)
    t = critical_statistic(null, 0.05, 30)
    assert bootstrap_p(t * (1 + 1e-6), null, 30) < 0.05 <= bootstrap_p(t * (1 - 1e-6), null, 30)
    assert critical_statistic(null[:10], 0.05, 30) == math.inf  # 1/(1 + B) >= alpha


def test_decide_uses_the_maximum_statistic_and_picks_the_best_alternative():
    f = fits({"elastic": 50.0, "elastic_compliant": 40.0, "screened": 20.0, "localised": 49.0})
    assert statistics(f) == {"elastic_compliant": 10.0, "screened": 30.0, "localised": 1.0}
    null = [{"elastic_compliant": 5.0, "screened": 5.0, "localised": 5.0}] * 199
    d = decide(f, null, 0.01)
    assert (d.model, d.p_value, d.replicates) == ("screened", 1 / 200, 199)
    # the same improvement is not significant when the null world produces it too
    null = [{"elastic_compliant": 0.0, "screened": 31.0, "localised": 0.0}] * 199
    assert decide(f, null, 0.01).model == "elastic"


def test_dipole_decision_is_two_sided():
    null = np.linspace(-1, 1, 199) * 1e-5
    assert decide_dipole(5e-5, null, 0.01)[0] == "screened"
    assert decide_dipole(-5e-5, null, 0.01)[0] == "localised"
    assert decide_dipole(5e-6, null, 0.01)[0] == "elastic"


def test_null_world_goodness_matches_a_scaled_chi2():
    """Replicates drawn from 2·χ²₂₈: the matched scaled χ² gives the exact tail of the
    data's χ², also far below 1/(1 + B)."""
    rng = np.random.default_rng(1)
    reps = 2 * rng.chisquare(28, 4000)
    for chi2 in (56.0, 120.0, 200.0):
        assert goodness_bootstrap(chi2, reps) == pytest.approx(stats.chi2.sf(chi2 / 2, 28),
                                                               rel=0.3)
    assert goodness_bootstrap(200.0, reps) < 1e-9
    assert math.isnan(goodness_bootstrap(10.0, reps[:5]))


def test_null_world_and_goodness():
    z = null_world(np.array([2.0, 3.0]), np.array([1.0, 1.0]), np.array([0.5, 0.5]), 16)
    np.testing.assert_allclose(z, 0.5 + math.sqrt(16 / 15) * np.array([1.0, 2.0]))
    f = ModelFit("elastic", 0.0, 1.0, (), 28.0, 1, 28)
    assert goodness(f) == pytest.approx(stats.chi2.sf(28.0, 28))
    assert min_replicates(0.01) == 200 and min_replicates(0.05) == 40


class Binned:
    """Default binning of an N-disk packing (spacing 1.01, as measured)."""

    def __init__(self, n):
        self.n = n
        self.r_in, self.r_out = scene_for(n)
        self.fine, self.group = default_binning(self.r_in, self.r_out, 1.01)
        self.fitter = ProfileFitter(self.fine[::self.group], self.r_in, self.r_out)

    def run(self, kappa2, seed, **opts):
        e, s, fs = binned_sums(kappa2, self.n, self.r_in, self.r_out, self.fine, self.group,
                               seed=seed)
        return analyse_binned(e, s, self.fine, fs, r_in=self.r_in, r_out=self.r_out,
                              # the verdict's calibration: the graded null models do not
                              # enter it (theirs: test_kappa_graded.py)
                              options=KappaOptions(fe_check=False, seed=seed,
                                                   **{"graded": False, **opts}),
                              fitter=self.fitter)


@pytest.fixture(scope="module")
def n45000():
    return Binned(45000)


def test_false_positive_rate_is_alpha_within_its_binomial_band(n45000):
    """Elastic data, 150 seeds at α = 0.05: the rejections of fit and dipole rules lie in
    the 99.9 % binomial band of Binomial(150, 0.05), i.e. [0, 17]."""
    rows = [n45000.run(0.0, 500 + s, alpha=0.05, bootstrap=100) for s in range(150)]
    lo, hi = stats.binom.interval(0.999, 150, 0.05)
    fit = sum(r.fit.p_value < 0.05 for r in rows)
    dip = sum(r.dipole.p_value < 0.05 for r in rows)
    assert lo <= fit <= hi and lo <= dip <= hi, (fit, dip)
    assert sum(r.model == "no_fit" for r in rows) <= 2


def test_power_at_the_papers_kappa_and_none_for_tiny_kappa(n45000):
    """κ r_out = 3 is found in every seed; κ r_out = 0.1 is as rare as a false positive."""
    big = [n45000.run((3.0 / n45000.r_out) ** 2, 700 + s) for s in range(10)]
    assert all(r.model == "screened" for r in big)
    tiny = [n45000.run((0.1 / n45000.r_out) ** 2, 800 + s) for s in range(20)]
    assert sum(r.model == "screened" for r in tiny) <= 2
