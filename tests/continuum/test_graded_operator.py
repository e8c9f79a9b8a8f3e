"""The flux-form operator of a graded material."""

import math

import numpy as np
import pytest

from screening.continuum.chebyshev import chebyshev
from screening.continuum.graded_operator import (body_force_values, dirichlet,
                                                 graded_amplification, graded_operator)
from screening.continuum.material import Material
from screening.errors import ParameterError


@pytest.mark.parametrize("variable", ["log", "linear"])
def test_constant_moduli_reduce_to_the_ode(variable):
    # lam = mu = 1, Gamma = 0.03: kappa_L^2 = 0.01; L0 + diag(W) must act as the
    # operator of f'' + f'/r - f/r^2 + kappa^2 f (times r^2 in the log variable):
    # exactly in s = ln r, and on polynomials f with f/r polynomial in s = r
    n, r_in, r_out = 16, 2.0, 9.0
    a, b = (math.log(r_in), math.log(r_out)) if variable == "log" else (r_in, r_out)
    s, r, D, L0, W, rhs, T = graded_operator(n, a, b, variable, Material(1.0, 1.0, 0.03),
                                             "radial", None)
    D2 = D @ D
    if variable == "log":
        ode = D2 + np.diag(0.01 * np.exp(2 * s) - 1.0)
    else:
        ode = D2 + np.diag(1.0 / s) @ D + np.diag(0.01 - 1.0 / s**2)
    f = r**3 + 2 * r**2 if variable == "linear" else np.cos(s)
    assert np.allclose((L0 + np.diag(W)) @ f, ode @ f, rtol=0, atol=1e-9 * np.abs(ode @ f).max())
    assert np.array_equal(rhs, np.zeros(n + 1))
    L, rhs = dirichlet(L0.copy(), rhs, 0.7)
    assert L[0, 0] == 1 and L[-1, -1] == 1 and rhs[-1] == 0.7 and rhs[0] == 0.0
    assert np.array_equal(s, 0.5 * (a + b) + 0.5 * (b - a) * chebyshev(n)[0])


def test_amplification_and_body_force():
    assert graded_amplification(np.eye(4), -np.ones(4)) == 1.0  # Gamma <= 0
    L0 = -np.diag([1.0, 2.0, 4.0, 8.0])
    # interior t_n = 2/2, 4/2: the first is exactly a resonance
    assert graded_amplification(L0, np.full(4, 2.0)) == math.inf
    assert graded_amplification(L0, np.full(4, 1.0)) == 1.0 / 0.5
    r = np.array([1.0, 2.0])
    assert body_force_values(None, r) == 0.0
    assert np.array_equal(body_force_values(lambda r: 3.0, r), [3.0, 3.0])
    with pytest.raises(ParameterError, match="body_force"):
        body_force_values(lambda r: np.nan * r, r)
