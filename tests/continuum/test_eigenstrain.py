"""The elastic answer to the distributed source, against its ODE, quadrature and its
boundary conditions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from screening.continuum.eigenstrain import distributed_source_profile
from screening.errors import ParameterError
from screening.particles.inflation.distributed import radius_factor

R_IN, R_OUT, R_WALL = 5.5, 85.5, 86.0


def test_boundary_conditions_and_linearity_in_beta():
    u = distributed_source_profile([R_IN, R_OUT], R_IN, R_OUT, R_WALL)
    assert np.allclose(u, 0.0, atol=1e-12)
    r = np.linspace(R_IN, R_OUT, 7)
    assert np.allclose(distributed_source_profile(r, R_IN, R_OUT, R_WALL, beta=1.2),
                       0.6 * distributed_source_profile(r, R_IN, R_OUT, R_WALL), rtol=1e-13)


def test_closed_form_moment_against_quadrature():
    e = lambda s: radius_factor(s, R_WALL) - 1.0
    r = np.array([10.0, 40.0, 70.0])
    direct = np.array([quad(lambda s: e(s) * s, R_IN, x)[0] / x for x in r])
    p_out = quad(lambda s: e(s) * s, R_IN, R_OUT)[0] / R_OUT
    c, b = np.linalg.solve([[R_IN, 1 / R_IN], [R_OUT, 1 / R_OUT]], [0.0, -p_out])
    assert np.allclose(distributed_source_profile(r, R_IN, R_OUT, R_WALL), 2 * (direct + c * r + b / r),
                       rtol=1e-9)


def test_satisfies_the_equilibrium_ode():
    # d/dr [ (1/r) d/dr (r u) ] = beta e'(r), by central differences
    beta, h = 1.7, 2e-2  # truncation O(h^2) against rounding O(eps / h^3)
    r = np.linspace(R_IN + 1, R_OUT - 1, 9)
    u = lambda x: distributed_source_profile(x, R_IN, R_OUT, R_WALL, beta=beta)
    div = lambda x: ((x + h) * u(x + h) - (x - h) * u(x - h)) / (2 * h) / x
    lhs = (div(r + h) - div(r - h)) / (2 * h)
    rhs = beta * (radius_factor(r + h, R_WALL) - radius_factor(r - h, R_WALL)) / (2 * h)
    assert np.allclose(lhs, rhs, rtol=1e-4, atol=1e-9)


def test_positive_inside_and_bad_input():
    r = np.linspace(R_IN, R_OUT, 50)[1:-1]
    assert np.all(distributed_source_profile(r, R_IN, R_OUT, R_WALL) > 0)
    for kwargs, name in ((dict(beta=2.5), "beta"), (dict(r_out=4.0), "r_out")):
        with pytest.raises(ParameterError) as exc:
            distributed_source_profile(10.0, **{"r_in": R_IN, "r_out": R_OUT, "r_wall": R_WALL, **kwargs})
        assert exc.value.name == name
    with pytest.raises(ParameterError) as exc:
        distributed_source_profile([100.0], R_IN, R_OUT, R_WALL)
    assert exc.value.name == "r"
