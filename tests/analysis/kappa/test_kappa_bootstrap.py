"""Sector bootstrap (screening.analysis.kappa.bootstrap): shared draws, dropped replicates, the
per-replicate combination, and the two-sided coverage of the 1σ interval."""

import numpy as np
import pytest
from scipy import stats

from screening.analysis import coarse
from screening.analysis.kappa.bootstrap import Replicates, combine, profiles_many, sector_draws

from tests.analysis.kappa.test_kappa_selection import Binned


def test_draws_are_seeded_and_resample_all_sectors():
    a, b = sector_draws(16, 50, 3), sector_draws(16, 50, 3)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (50, 16) and np.all(a.sum(axis=1) == 16)
    assert not np.array_equal(a, sector_draws(16, 50, 4))


def test_a_thin_bin_drops_the_same_replicate_from_every_binning():
    rng = np.random.default_rng(0)
    r = rng.uniform(10, 20, 4000)
    th = rng.uniform(-np.pi, np.pi, 4000)
    th[r > 19.5] = -np.pi + 0.01  # the outer fine bin is populated in sector 0 only
    v = rng.normal(size=4000)
    fit = coarse.bin_edges(10, 20, bins=4)
    fine = coarse.bin_edges(10, 20, bins=20)
    sums = {k: (e, coarse.sector_sums(r, th, (v, v), e, 8)) for k, e in (("fit", fit),
                                                                            ("fine", fine))}
    draws = sector_draws(8, 100, 1)
    reps = Replicates(draws, sums, {"fit": 2, "fine": 1})
    np.testing.assert_array_equal(reps.valid, draws[:, 0] > 0)
    assert len(reps.profiles("fit")) == len(reps.profiles("fine")) == reps.valid.sum()
    # the vectorised replicate profiles are the per-draw ones
    mean, err = profiles_many(draws[reps.valid], *sums["fine"][1])
    one = reps.profiles("fine")[3]
    np.testing.assert_allclose(mean[3], one.d_r, rtol=1e-12)
    np.testing.assert_allclose(err[3], one.d_r_err, rtol=1e-12)


def test_combination_keeps_the_correlation_of_the_two_estimates():
    """Two estimates that are the same numbers plus a little: the combined error is the
    single error, not 1/sqrt(2) of it as for independent estimates."""
    rng = np.random.default_rng(2)
    a = rng.normal(size=4000)
    b = a + 0.1 * rng.normal(size=4000)
    c = combine(0.0, 0.0, a, b)
    assert c["correlation"] > 0.99
    assert c["kappa2_err"] == pytest.approx(np.std(a, ddof=1), rel=0.02)
    # independent estimates of spread 1 and 2: weights 4:1, variance 1/(1 + 1/4)
    b = 2 * rng.normal(size=4000)
    c = combine(1.0, 6.0, a, b, scale=1.5)
    assert c["weights"] == pytest.approx([0.8, 0.2], abs=0.02)
    assert c["kappa2"] == pytest.approx(2.0, abs=0.1)
    assert c["kappa2_err"] == pytest.approx(1.5 * np.sqrt(0.8), rel=0.05)


def test_combination_needs_paired_replicates():
    c = combine(1.0, 2.0, [1.0, np.nan], [np.nan, 2.0])
    assert np.isnan(c["kappa2"]) and c["replicates"] == 0


def test_one_sigma_interval_has_two_sided_coverage():
    """κ r_out = 2 at N = 45 000, 80 seeds: the truth lies inside the combined 1σ interval
    in [45, 64] of them (99.9 % band of Binomial(80, 0.683)), above it in [4, 24] and
    below it in [4, 24] (band of Binomial(80, 0.159))."""
    scene = Binned(45000)
    k2 = (2.0 / scene.r_out) ** 2
    z = []
    for s in range(80):
        r = scene.run(k2, 900 + s)
        z.append((r.combined.kappa2 - k2) / r.combined.kappa2_err)
    z = np.array(z)
    inside, above, below = np.sum(np.abs(z) <= 1), np.sum(z > 1), np.sum(z < -1)
    lo, hi = stats.binom.interval(0.999, 80, 0.6827)
    tlo, thi = stats.binom.interval(0.999, 80, 0.1587)
    assert lo <= inside <= hi and tlo <= above <= thi and tlo <= below <= thi, (inside, above,
                                                                               below)
