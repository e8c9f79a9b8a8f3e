"""Chebyshev–Lobatto collocation and barycentric interpolation."""

import numpy as np

from screening.continuum.chebyshev import bary_weights, barycentric, chebyshev


def test_differentiation_is_exact_for_polynomials():
    x, D = chebyshev(12)
    assert x[0] == 1.0 and x[-1] == -1.0 and np.all(np.diff(x) < 0)
    p = 3 * x**7 - x**2 + 0.5
    assert np.allclose(D @ p, 21 * x**6 - 2 * x, atol=1e-11)
    assert np.allclose(D.sum(axis=1), 0.0, atol=1e-12)  # constants differentiate to 0


def test_barycentric_interpolation():
    n = 10
    xn, _ = chebyshev(n)
    w = bary_weights(n)
    values = np.vstack([xn**5, np.cos(xn)])
    x = np.array([-0.93, 0.0, 0.41, xn[3]])
    out = barycentric(xn, w, values, x)
    assert out.shape == (4, 2)
    assert np.allclose(out[:, 0], x**5, atol=1e-14)
    assert np.allclose(out[:, 1], np.cos(x), atol=1e-9)
    assert out[3, 1] == np.cos(xn[3])  # a node: the nodal value exactly
    assert np.allclose(barycentric(xn, w, values[0], x), x**5, atol=1e-14)
