"""Sector bootstrap (screening.analysis.kappa.bootstrap): shared draws, dropped replicates, the
per-replicate combination, and the two-sided coverage of the 1σ interval."""

import numpy as np
import pytest
from scipy import stats

from screening.analysis import coarse
from screening.analysis.kappa.bootstrap import (Replicates, combine, error_scale,
                                                inverse_variance_weights, profiles_many, sector_draws)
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


def test_inverse_variance_weights():
    assert inverse_variance_weights(1.0, 4.0) == pytest.approx([0.8, 0.2])
    np.testing.assert_array_equal(inverse_variance_weights(np.nan, 1.0), [0.5, 0.5])
    np.testing.assert_array_equal(inverse_variance_weights(0.0, 1.0), [0.5, 0.5])


def test_fixed_weights_are_kept_and_the_error_is_their_replicates_spread():
    """Given weights are used as they are (not the replicates' inverse variances), and
    the error is the spread of the combined replicates with those weights."""
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=2000), 2 * rng.normal(size=2000)
    c = combine(1.0, 6.0, a, b, scale=1.5, weights=[0.5, 0.5])
    assert c["weights"] == [0.5, 0.5] and c["kappa2"] == pytest.approx(3.5)
    assert c["kappa2_err"] == pytest.approx(1.5 * np.std(0.5 * a + 0.5 * b, ddof=1), rel=1e-12)
    assert combine(1.0, 6.0, a, b)["weights"] == pytest.approx([0.8, 0.2], abs=0.03)


def _sector_outlier(scene, seed, factor):
    """Binned κ = 0 data of ``scene`` whose sector 0 has its deviation from the mean
    profile multiplied by ``factor`` in every fine bin (its within-bin scatter kept), the
    fit bins summed from the fine ones: an extreme sector."""
    e, _, fs = binned_sums(0.0, scene.n, scene.r_in, scene.r_out, scene.fine, scene.group,
                           seed=seed)
    n, sr, s1, s2, t1, t2 = (np.array(v, float) for v in fs)
    mean = s1.sum(0) / n.sum(0)
    new1 = s1.copy()
    new1[0] = n[0] * (mean + factor * (s1[0] / n[0] - mean))
    new2 = s2.copy()
    new2[0] = s2[0] + (new1[0] ** 2 - s1[0] ** 2) / n[0]
    fine = [n, sr, new1, new2, t1, t2]
    g = scene.group
    fit = [v.reshape(v.shape[0], -1, g).sum(axis=2) for v in fine]
    return e, fit, fine


def test_the_combination_weights_do_not_follow_the_sectors_drawn():
    """White noise: the parametric weights agree with the replicates' inverse variances
    (the world they come from is the right one there); one sector made extreme moves
    the replicates' weights but hardly the parametric ones, which do not depend on
    which sectors a sample holds."""
    from screening.analysis.kappa import KappaOptions, analyse_binned
    from screening.analysis.kappa.binned import parametric_variances
    from screening.analysis.kappa.models import ProfileFitter

    scene = Binned(20000)
    o = KappaOptions(fe_check=False, graded=False, resolution=False, seed=3)
    moved = []
    for factor in (1.0, 8.0):
        e, s, fs = _sector_outlier(scene, 41, factor)
        res = analyse_binned(e, s, scene.fine, fs, r_in=scene.r_in, r_out=scene.r_out,
                             options=o, fitter=scene.fitter)
        boot_w = 1 / res.fit.kappa2_err**2 / (1 / res.fit.kappa2_err**2
                                              + 1 / res.dipole.kappa2_err**2)
        prof = coarse.profile_from_sums(e, *s)
        fprof = coarse.profile_from_sums(scene.fine, *fs)
        vf, vd = parametric_variances(o, prof, fprof, ProfileFitter(e, scene.r_in, scene.r_out),
                                      None)
        assert res.combined.weights[0] == pytest.approx(vd / (vf + vd), rel=1e-9)
        moved.append((boot_w, res.combined.weights[0]))
    (b1, p1), (b8, p8) = moved
    assert b1 == pytest.approx(p1, abs=0.08)  # white noise: the same weights
    assert abs(b8 - b1) > 3 * abs(p8 - p1), moved
