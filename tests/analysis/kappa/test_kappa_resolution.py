"""Resolution of a run (screening.analysis.kappa.resolution): the detectable κ, the κ²
bound and the inconclusive flag, against runs with known κ."""

import numpy as np
import pytest

from screening.analysis.kappa import KappaOptions, analyse_binned
from screening.analysis.kappa.resolution import Z_95
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for

OPTS = KappaOptions(graded=False, method="fit")


def _run(kappa, n, noise, seed, options=OPTS):
    r_in, r_out = scene_for(n)
    fine, group = default_binning(r_in, r_out)
    edges, sums, fsums = binned_sums(kappa**2, n, r_in, r_out, fine, group, noise=noise,
                                     seed=seed)
    return analyse_binned(edges, sums, fine, fsums, r_in=r_in, r_out=r_out, options=options)


def test_noisy_run_is_inconclusive_about_the_papers_kappa_a_quiet_one_is_not():
    noisy = _run(0.023, 5000, 4.0, 1)
    assert noisy.model == "elastic" and noisy.resolution.inconclusive
    assert noisy.resolution.kappa_detectable > 0.023
    quiet = _run(0.023, 45000, 0.3, 1)
    assert quiet.model == "screened" and not quiet.resolution.inconclusive
    # an elastic verdict that does rule the paper's kappa out
    quiet_elastic = _run(0.0, 45000, 0.3, 2)
    assert quiet_elastic.model == "elastic"
    assert quiet_elastic.resolution.kappa_detectable < 0.023
    assert not quiet_elastic.resolution.inconclusive


def test_kappa_detectable_falls_with_the_noise():
    k = [_run(0.0, 20000, noise, 3).resolution for noise in (3.0, 1.0, 0.3)]
    det = [r.kappa_detectable for r in k]
    assert det[0] > det[1] > det[2]
    assert all(r.kappa_r_out_detectable == pytest.approx(r.kappa_detectable * scene_for(20000)[1])
               for r in k)


def test_the_upper_bound_is_the_measured_kappa2_plus_1645_sigma():
    res = _run(0.0, 20000, 1.0, 4)
    r = res.resolution
    assert r.kappa2_measured == res.combined.kappa2 and r.kappa2_err == res.combined.kappa2_err
    assert r.kappa2_upper_95 == pytest.approx(res.combined.kappa2 + Z_95 * res.combined.kappa2_err)
    assert Z_95 == pytest.approx(1.6448536, rel=1e-7)
    d = res.to_dict()
    assert d["resolution"]["kappa_detectable"] == r.kappa_detectable
    assert list(d)[-2:] == ["warnings", "resolution"]


def test_a_kappa_of_interest_above_the_detectable_one_is_not_inconclusive():
    opts = KappaOptions(graded=False, method="fit", kappa_of_interest=0.2)
    res = _run(0.0, 5000, 4.0, 1, opts)
    assert res.model == "elastic" and res.resolution.kappa_detectable < 0.2
    assert not res.resolution.inconclusive


@pytest.mark.slow
def test_kappa_detectable_brackets_the_80_percent_point():
    # the detectable kappa of a few runs, then independent runs with 0.7 and 1.3 times it
    n, noise = 10000, 2.0
    k = float(np.median([_run(0.0, n, noise, 200 + s).resolution.kappa_detectable
                         for s in range(3)]))
    plain = KappaOptions(graded=False, method="fit", resolution=False)

    def power(kappa, runs=40):
        return np.mean([_run(kappa, n, noise, s, plain).fit.p_value < plain.alpha
                        for s in range(runs)])

    low, high = power(0.7 * k), power(1.3 * k)
    # measured 0.05 at 0.6 k, 0.35 at 0.8 k, 0.88 at k (40 runs each)
    assert low < 0.5 and high > 0.9, (low, high)
