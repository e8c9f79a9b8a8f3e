"""Resonances of the annulus: roots, determinant terms, amplification."""

import math

import numpy as np
import pytest

from screening.continuum.resonances import (RESONANCE_ULPS, resonance_amplification,
                                            resonance_determinant, resonance_roots,
                                            resonance_terms, resonances)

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
