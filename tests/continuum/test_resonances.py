"""Resonances of the annulus against a high-precision root finder; roots, determinant terms,
amplification."""

import math

import numpy as np
import pytest

from screening.continuum.resonances import (RESONANCE_ULPS, resonance_amplification,
                                            resonance_determinant, resonance_roots,
                                            resonance_terms, resonances)

from tests import reference

R_IN, R_OUT = 5.0, 172.0


def test_roots_by_count_and_below_agree():
    first = resonances(R_IN, R_OUT, 5)
    assert np.array_equal(resonance_roots(R_IN, R_OUT, count=5), first)
    below = resonance_roots(R_IN, R_OUT, below=0.5 * (first[2] + first[3]))
    assert np.array_equal(below, first[:3])
    assert len(resonance_roots(R_IN, R_OUT, below=0.5 * first[0])) == 0


def test_terms_give_the_determinant_and_a_rounding_bound():
    k = np.array([0.01, 0.05, 0.2])
    t1, t2, bound = resonance_terms(k, R_IN, R_OUT)
    assert np.array_equal(t1 - t2, resonance_determinant(k, R_IN, R_OUT))
    assert np.all(bound > 0) and np.all(bound < 1e-10 * np.maximum(abs(t1), abs(t2)))
    k1 = resonances(R_IN, R_OUT, 1)[0]
    t1, t2, bound = resonance_terms(k1, R_IN, R_OUT)
    assert abs(t1 - t2) <= bound and RESONANCE_ULPS == 8.0


def test_amplification():
    assert resonance_amplification(R_IN, R_OUT, 0.0) == 1.0
    assert resonance_amplification(R_IN, R_OUT, -0.3) == 1.0
    k1 = resonances(R_IN, R_OUT, 1)[0]
    assert resonance_amplification(R_IN, R_OUT, (0.1 * k1) ** 2) == 1.0  # none below 1.5 k
    near = resonance_amplification(R_IN, R_OUT, (1.01 * k1) ** 2)
    assert near == pytest.approx(1.0 / abs(1.0 - 1.01**2), rel=1e-12)
    assert math.isfinite(near) and near > 40


@pytest.mark.parametrize("r_in,r_out", [(5.0, 172.0), (0.0172, 172.0), (154.8, 172.0),
                                        (5.0, 5000.0), (1.0, 2.0)])
def test_resonances_match_high_precision_root_finder(r_in, r_out):
    ks = resonances(r_in, r_out, 30)
    assert np.all(np.diff(ks) > 0)
    for n in (1, 2, 3, 10, 30):
        exact = reference.resonance(ks[n - 1], r_in, r_out)
        assert abs(ks[n - 1] / float(exact) - 1) <= 1e-12
    # Sturm oscillation theorem: the n-th eigenfunction has n - 1 interior zeros,
    # so no resonance was skipped.
    r = np.linspace(r_in, r_out, 20001)[1:-1]
    for n in (1, 2, 5, 30):
        k = ks[n - 1]
        phi = resonance_determinant_profile(k, r_in, r_out, r)
        assert np.count_nonzero(np.diff(np.signbit(phi))) == n - 1


def resonance_determinant_profile(k, r_in, r_out, r):
    from scipy import special
    return special.y1(k * r) * special.j1(k * r_out) - special.j1(k * r) * special.y1(k * r_out)


def test_paper_scene_first_resonance():
    k1 = resonances(5.0, 172.0, 1)[0]
    assert abs(k1 - 0.02233) < 1e-5
    assert abs(k1 * 172 - 3.84) < 0.01
