"""The studentised (bootstrap-t) interval (screening.analysis.kappa.studentized) against
closed forms and a Monte Carlo coverage on a skewed sector population."""

import numpy as np
import pytest
from scipy import stats

from screening.analysis.kappa.bootstrap import error_scale, sector_draws
from screening.analysis.kappa.studentized import ONE_SIGMA, bootstrap_t

S = 16


def _interval(u, seed, B=400):
    d = sector_draws(S, B, seed)
    return bootstrap_t(d, d @ u / S, float(np.mean(u)))


def test_a_symmetric_population_gives_a_symmetric_t_interval():
    """Normal sector values: both errors near t_{S−1}(0.8413) × sd/√S on average."""
    rng = np.random.default_rng(0)
    lo, hi = [], []
    for k in range(200):
        u = rng.standard_normal(S)
        iv = _interval(u, k)
        se = np.std(u, ddof=1) / np.sqrt(S)
        lo.append(iv.lower / se)
        hi.append(iv.upper / se)
    t1 = stats.t.ppf(stats.norm.cdf(1.0), S - 1)
    assert np.mean(lo) == pytest.approx(t1, rel=0.08) and np.mean(hi) == pytest.approx(t1, rel=0.08)
    assert ONE_SIGMA == pytest.approx(0.682689, abs=1e-6)


def test_a_long_lower_tail_lengthens_the_lower_error_and_mends_the_upper_tail():
    """Sector values with a long lower tail (−exponential, skewness −2, near the −2.4 to
    −2.6 of the real noise): the symmetric interval (the package's ±error_scale × sd/√S)
    has the truth below it (the estimate above the truth by more than its error) far
    more often than 15.87 %, because the estimate is high exactly when its error is
    small; the studentised one has the longer lower error, cuts that excess to under
    half and covers inside the 99 % binomial band of 68.27 % (1500 samples)."""
    rng = np.random.default_rng(3)
    n, scale = 1500, error_scale(S)
    inside_t = above_sym = above_t = longer = 0
    for k in range(n):
        u = -rng.exponential(size=S)
        iv = _interval(u, k, 300)
        dev = np.mean(u) + 1.0  # the truth is −1
        above_sym += dev > scale * np.std(u, ddof=1) / np.sqrt(S)
        above_t += dev > iv.lower
        inside_t += (dev <= iv.lower) if dev > 0 else (-dev <= iv.upper)
        longer += iv.lower > iv.upper
    lo, hi = stats.binom.interval(0.99, n, ONE_SIGMA)
    tail = (1 - ONE_SIGMA) / 2 * n
    assert above_sym > stats.binom.interval(0.99, n, (1 - ONE_SIGMA) / 2)[1], above_sym
    assert above_t - tail < 0.5 * (above_sym - tail), (above_t, above_sym)
    assert lo <= inside_t <= hi, (inside_t, lo, hi)
    assert longer > 0.8 * n


def test_too_few_replicates_give_nan():
    d = sector_draws(S, 10, 0)
    iv = bootstrap_t(d, d @ np.arange(S) / S, 7.5)
    assert np.isnan(iv.lower) and np.isnan(iv.upper)
