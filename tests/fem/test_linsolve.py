"""Direct solvers: agreement, the indefinite operator, the solver lookup."""

import math

import numpy as np

from screening.fem.linsolve import direct_solvers
from tests.fem.cases import solve_annulus


def test_solvers_agree():
    a = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu")[0]
    b = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu-colamd")[0]
    assert np.allclose(a.u, b.u, atol=1e-12)
    if direct_solvers().has_pardiso:
        c = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="pardiso")[0]
        assert np.allclose(a.u, c.u, atol=1e-10)
