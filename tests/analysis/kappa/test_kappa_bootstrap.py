"""Sector bootstrap (screening.analysis.kappa.bootstrap): shared draws, dropped replicates, the
per-replicate combination, and the two-sided coverage of the 1σ interval."""

import numpy as np
import pytest
from scipy import stats

from screening.analysis import coarse
from screening.analysis.kappa.bootstrap import (Replicates, combine, error_scale, profiles_many,
                                                sector_draws)
from screening.analysis.kappa.fitting import fit_rule, signed_kappa2
from screening.analysis.kappa.synthetic import binned_sums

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


def test_signed_replicates_take_their_own_better_kappa_family():
    boot = {"screened": (np.array([1.0, 5.0, 2.0]), np.array([1e-4, 2e-4, 0.0])),
            "localised": (np.array([3.0, 4.0, 2.0]), np.array([-1e-4, -3e-4, -0.0]))}
    np.testing.assert_array_equal(signed_kappa2(boot), [1e-4, -3e-4, 0.0])


def _replicates(scene, k2, seed):
    e, s, fs = binned_sums(k2, scene.n, scene.r_in, scene.r_out, scene.fine, scene.group,
                           seed=seed)
    prof = coarse.profile_from_sums(e, *s)
    draws = sector_draws(16, 200, seed)
    return fit_rule(prof, s, scene.fitter, None, draws, 16, 0.01)


def test_the_fit_error_is_the_spread_of_the_signed_estimator():
    """κ = 0: the replicates of the signed estimator fall on both sides of 0 (held to
    the data's family they cannot, and spread less), and the fit error is their spread
    × error_scale;
    κ r_out = 3: every replicate is screened, as the data."""
    scene = Binned(20000)
    fits, dec, reps, _ = _replicates(scene, 0.0, 11)
    assert np.any(reps["signed"] > 0) and np.any(reps["signed"] < 0)
    assert np.all(reps["screened"] >= 0) and np.all(reps["localised"] <= 0)
    assert np.std(reps["signed"]) > np.std(reps["screened"])  # the data's family here
    res = scene.run(0.0, 11, resolution=False)
    assert res.fit.kappa2_err == pytest.approx(error_scale(16) * np.std(reps["signed"], ddof=1),
                                               rel=1e-9)
    big = (3.0 / scene.r_out) ** 2
    _, _, reps, _ = _replicates(scene, big, 12)
    np.testing.assert_array_equal(reps["signed"], reps["screened"])
