"""The statistics of ``bench_pressure response``: the non-affine rms against a field whose
non-affine part is known, and the two-sample tests against samples whose difference is."""

import numpy as np
import pytest
from scipy import stats

from benchmarks.perf import pressure_response as R


def test_non_affine_rms_removes_the_axisymmetric_field_and_keeps_the_rest():
    rng = np.random.default_rng(0)
    r = rng.uniform(5, 40, 20000)
    t = rng.uniform(-np.pi, np.pi, 20000)
    x = np.column_stack([r * np.cos(t), r * np.sin(t)])
    er, et = x / r[:, None], np.column_stack([-np.sin(t), np.cos(t)])
    edges = np.linspace(5, 40, 36)
    mid = np.searchsorted(edges, r) - 1
    # constant in each bin: exactly the axisymmetric part the binning can remove
    smooth = (1.0 / (1 + mid))[:, None] * er + (0.01 * mid)[:, None] * et
    keep = np.ones(len(r), bool)
    assert R._non_affine(x, smooth, keep, edges)[0] < 1e-12
    noise = rng.normal(0, 0.1, (len(r), 2))
    na, na_r = R._non_affine(x, smooth + noise, keep, edges)
    assert na == pytest.approx(0.1 * np.sqrt(2), rel=0.02) and na_r == pytest.approx(0.1, rel=0.02)


def test_two_sample_tests_find_a_shift_and_no_difference_where_there_is_none():
    rng = np.random.default_rng(1)
    a, b = rng.normal(0, 1, 10), rng.normal(3, 1, 10)
    shifted = R.scalar_tests(a, b, np.random.default_rng(2))
    assert shifted["welch_p"] < 1e-3 and shifted["permutation_p"] < 2e-3 and shifted["ks_p"] < 1e-3
    assert shifted["welch_p"] == pytest.approx(stats.ttest_ind(a, b, equal_var=False).pvalue)
    same = R.scalar_tests(a, rng.normal(0, 1, 10), np.random.default_rng(2))
    assert same["welch_p"] > 0.05 and same["permutation_p"] > 0.05
    # the permutation p of the mean difference approximates Welch's for normal samples
    assert abs(same["permutation_p"] - same["welch_p"]) < 0.1


def test_profile_test_detects_a_shift_in_a_few_bins_only_when_it_is_there():
    rng = np.random.default_rng(3)
    a, b = rng.normal(0, 1, (10, 30)), rng.normal(0, 1, (10, 30))
    assert R.profile_test(a, b, np.random.default_rng(4))["permutation_p"] > 0.05
    b[:, :3] += 3.0
    hit = R.profile_test(a, b, np.random.default_rng(4))
    assert hit["permutation_p"] < 1e-3 and hit["bins_p_below_0.05"] >= 3
