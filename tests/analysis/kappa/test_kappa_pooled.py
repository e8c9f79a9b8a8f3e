"""Pooled inference over samples: pool_values, analyse_pooled and estimate_kappa(Samples).

Independent truth: synthetic samples of exact Eq. 1 / Eq. 2 plus the measured noise
(:func:`screening.analysis.kappa.synthetic.binned_sums`, and particles from
``tests.synthetic.inflation``), with known κ² per sample.
"""

import numpy as np
import pytest
from scipy import stats

from screening.analysis.kappa import (KappaOptions, Sample, Samples, analyse_pooled, estimate_kappa,
                                      pool_values)
from screening.analysis.kappa.bootstrap import stratified_draws
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for
from screening.errors import ParameterError

from tests.synthetic import inflation

N = 20000
R_IN, R_OUT = scene_for(N)
FINE, GROUP = default_binning(R_IN, R_OUT, 1.01)
FAST = KappaOptions(resolution=False, graded=False, fe_check=False)


def _group(truths, seed, options=FAST):
    rng = np.random.default_rng(seed)
    parts = [binned_sums(t, N, R_IN, R_OUT, FINE, GROUP, seed=int(rng.integers(1 << 30)))
             for t in truths]
    return analyse_pooled(parts[0][0], [p[1] for p in parts], FINE, [p[2] for p in parts],
                          r_in=R_IN, r_out=R_OUT, options=options)


def test_pool_values_matches_the_closed_forms():
    k, s = np.array([1.0, 2.0, 4.0]), np.array([1.0, 1.0, 2.0])
    w = 1 / s**2
    mean = np.sum(w * k) / np.sum(w)
    q = np.sum(w * (k - mean) ** 2)
    tau2 = max(0.0, (q - 2) / (np.sum(w) - np.sum(w**2) / np.sum(w)))
    ws = 1 / (s**2 + tau2)
    p = pool_values(k, s)
    assert p.q == pytest.approx(q) and p.tau2 == pytest.approx(tau2)
    assert p.mean_fixed == pytest.approx(mean)
    assert p.value == pytest.approx(np.sum(ws * k) / np.sum(ws))
    assert p.err_dl == pytest.approx(np.sum(ws) ** -0.5)
    assert p.p_heterogeneity == pytest.approx(stats.chi2.sf(q, 2))
    # samples that agree exactly: tau2 = 0, the inverse-variance mean
    same = pool_values([3.0, 3.0], [1.0, 2.0])
    assert same.tau2 == 0 and same.value == 3.0 and same.err_dl == pytest.approx((1 + 0.25) ** -0.5)
    hk = np.sqrt(np.sum(ws * (k - p.value) ** 2) / (2 * np.sum(ws)))
    assert p.err_hk == pytest.approx(stats.t.ppf(0.841344746, 2) * hk, rel=1e-8)
    assert p.err == max(p.err_dl, p.err_hk) and same.err == max(same.err_dl, same.err_hk)
    one = pool_values([1.0], [1.0])
    assert np.isnan(one.err_hk) and one.err == one.err_dl == 1.0


def test_the_hartung_knapp_error_covers_where_tau2_alone_is_short():
    """Three samples whose true values scatter by τ = 2σ: the DerSimonian–Laird error
    alone covers the truth in well under 68.3 % of 4000 groups (τ̂² is often small by
    chance); the t-scaled Hartung–Knapp error (a pooled analysis' reported error)
    covers it inside the 99.9 % binomial band of 68.3 %, with the scatter and without it
    (τ = 0), where the larger of the two (``err``) over-covers."""
    rng = np.random.default_rng(5)
    n, groups, s = 3, 4000, np.array([1.0, 1.2, 0.8])
    lo, hi = stats.binom.interval(0.999, groups, 0.6827)
    for tau in (2.0, 0.0):
        inside_dl = inside = inside_max = 0
        for _ in range(groups):
            k = tau * rng.standard_normal(n) + s * rng.standard_normal(n)
            p = pool_values(k, s)
            inside_dl += abs(p.value) <= p.err_dl
            inside += abs(p.value) <= p.err_hk
            inside_max += abs(p.value) <= p.err
        assert lo <= inside <= hi, (tau, inside, lo, hi)
        if tau:
            assert inside_dl < lo, (inside_dl, lo)
        else:
            assert inside_max > hi, (inside_max, hi)


@pytest.mark.parametrize("values,errors", [([1.0], [1.0, 2.0]), ([1.0, 2.0], [1.0, 0.0]),
                                           ([1.0, np.nan], [1.0, 1.0])])
def test_pool_values_refuses_bad_input(values, errors):
    with pytest.raises(ParameterError, match="errors"):
        pool_values(values, errors)


def test_stratified_draws_resample_each_sample_within_itself():
    d = stratified_draws(3, 16, 50, 0)
    assert d.shape == (50, 48)
    assert np.all(d.reshape(50, 3, 16).sum(axis=2) == 16)


def test_pooled_error_shrinks_like_one_over_sqrt_n_when_samples_agree():
    k2 = (2 / R_OUT) ** 2
    err = {n: np.mean([_group([k2] * n, 100 * n + g).kappa2_err_within for g in range(3)])
           for n in (2, 8)}
    assert err[8] / err[2] == pytest.approx(0.5, abs=0.1)


def test_heterogeneity_fires_when_one_sample_is_shifted():
    k2 = (2 / R_OUT) ** 2
    res = _group([k2, k2, k2 + 4e-4], 5)  # one sample's kappa2 ~8 single-sample errors off
    assert res.heterogeneous and res.heterogeneity.p_heterogeneity < 1e-3
    assert res.kappa2_err > 2 * res.kappa2_err_within  # the spread enters the error
    assert [s.kappa2 for s in res.samples][2] > k2 + 2e-4
    agree = _group([k2] * 3, 5)
    assert not agree.heterogeneous


def test_pooled_kappa_recovers_the_truth_and_the_verdict():
    k2 = (2 / R_OUT) ** 2
    res = _group([k2] * 3, 11)
    assert res.model == "screened" and res.p_value < 0.01
    assert abs(res.kappa2 - k2) < 3 * res.kappa2_err
    assert res.kappa == pytest.approx(np.sqrt(res.kappa2))
    d = res.to_dict()
    assert len(d["samples"]) == 3 and d["pooled"]["sectors"] == {}
    assert d["heterogeneity"]["dof"] == 2


@pytest.mark.slow
def test_heterogeneity_false_alarm_rate_is_near_alpha():
    """100 groups of 3 agreeing Eq. 1 samples: Q's p < 0.05 inside the 99 % band of 5 %."""
    p = [_group([0.0] * 3, 1000 + g).heterogeneity.p_heterogeneity for g in range(100)]
    lo, hi = stats.binom.interval(0.99, 100, 0.05)
    assert lo <= np.sum(np.array(p) < 0.05) <= hi


def _samples(kappa2, n=3, size=8000, r_out=55.0):
    items = []
    for i in range(n):
        x, xa = inflation(kappa2, n=size, r_out=r_out, seed=40 + i)
        items.append(Sample(x, xa - x, label=f"run{i}"))
    return Samples(items)


def test_estimate_kappa_pools_particle_samples():
    r_out = 55.0
    k2 = (3 / r_out) ** 2
    res = estimate_kappa(_samples(k2, r_out=r_out), r_in=5.0, r_out=r_out, options=FAST)
    assert res.model == "screened"
    assert abs(res.kappa2 - k2) < 3 * res.kappa2_err
    assert [s.label for s in res.samples] == ["run0", "run1", "run2"]
    assert all(s.particles > 7000 for s in res.samples)
    # the pooled error is below every single sample's
    assert res.kappa2_err_within < min(s.kappa2_err for s in res.samples)


def test_samples_are_a_typed_input():
    x, xa = inflation(0.0, n=3000, r_out=40.0, seed=1)
    with pytest.raises(ParameterError, match="samples"):
        Samples([Sample(x, xa - x)])
    with pytest.raises(ParameterError, match="samples"):
        Samples([Sample(x, xa - x), {"positions": x}])
    two = Samples([Sample(x, xa - x), Sample(x, xa - x)])
    with pytest.raises(ParameterError, match="displacements"):
        estimate_kappa(two, xa - x, r_in=5.0, r_out=40.0)
    with pytest.raises(ParameterError, match="displacements"):
        estimate_kappa(x, r_in=5.0, r_out=40.0)
    bad = Samples([Sample(x, xa - x), Sample(x, np.zeros_like(x), label="zero")])
    with pytest.raises(ParameterError, match="zero: .*all zero"):
        estimate_kappa(bad, r_in=5.0, r_out=40.0, options=FAST)


def test_analyse_pooled_refuses_sums_on_other_bins():
    a = binned_sums(0.0, N, R_IN, R_OUT, FINE, GROUP, seed=1)
    b = binned_sums(0.0, N, R_IN, R_OUT, FINE, GROUP, seed=2, sectors=8)
    with pytest.raises(ParameterError, match="sums: .*samples \\[1\\]"):
        analyse_pooled(a[0], [a[1], b[1]], FINE, [a[2], b[2]], r_in=R_IN, r_out=R_OUT, options=FAST)
    with pytest.raises(ParameterError, match="samples"):
        analyse_pooled(a[0], [a[1]], FINE, [a[2]], r_in=R_IN, r_out=R_OUT, options=FAST)
