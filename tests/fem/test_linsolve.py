"""Direct solvers: agreement, the indefinite operator, the solver lookup."""

import dataclasses
import math
import os

import numpy as np
import pytest
import scipy.sparse as sp

from screening.errors import ParameterError
from screening.fem.linsolve import (SMALL_SYSTEM, SOLVERS, DirectSolvers, auto_solver,
                                    direct_solvers, resolve_solver, solve_linear)
from tests.fem.cases import solve_annulus


def test_solvers_agree():
    a = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu")[0]
    b = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="superlu-colamd")[0]
    assert np.allclose(a.u, b.u, atol=1e-12)
    if direct_solvers().has_pardiso:
        c = solve_annulus(2 * math.pi / 16, 2, kappa2=2.0, solver="pardiso")[0]
        assert np.allclose(a.u, c.u, atol=1e-10)


def test_indefinite_symmetric_system_matches_dense():
    # symmetric, indefinite (eigenvalues of both signs), sparse
    rng = np.random.default_rng(4)
    B = rng.standard_normal((40, 40))
    A = sp.csr_matrix(B + B.T + np.diag(np.linspace(-5.0, 5.0, 40)))
    rhs = rng.standard_normal(40)
    exact = np.linalg.solve(A.toarray(), rhs)
    for name in ("superlu", "superlu-colamd"):
        x, used = solve_linear(A, rhs, solver=name)
        assert used == name and np.allclose(x, exact, rtol=1e-10, atol=1e-12)
        # only the upper triangle given: the same solution
        xu, _ = solve_linear(sp.triu(A, format="csr"), rhs, solver=name, upper=True)
        assert np.allclose(xu, exact, rtol=1e-10, atol=1e-12)
    x, used = solve_linear(A, rhs)  # auto
    assert used == ("pardiso" if direct_solvers().has_pardiso else "superlu")
    assert np.allclose(x, exact, rtol=1e-8, atol=1e-10)


def test_direct_solvers_is_one_cached_record(monkeypatch):
    a = direct_solvers()
    assert direct_solvers() is a  # looked up once
    assert isinstance(a, DirectSolvers) and a.has_pardiso == (a.pardiso is not None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.pardiso = None
    # a fresh lookup leaves the environment as it found it
    monkeypatch.delenv("PYPARDISO_MKL_RT", raising=False)
    direct_solvers.cache_clear()
    try:
        fresh = direct_solvers()
        assert "PYPARDISO_MKL_RT" not in os.environ
        assert fresh.has_pardiso == a.has_pardiso
        if a.mkl_rt:
            # the user's own setting is theirs: not looked up, not touched
            monkeypatch.setenv("PYPARDISO_MKL_RT", a.mkl_rt)
            direct_solvers.cache_clear()
            assert direct_solvers().mkl_rt is None and direct_solvers().has_pardiso
            assert os.environ["PYPARDISO_MKL_RT"] == a.mkl_rt
    finally:
        direct_solvers.cache_clear()


def test_solver_names_and_the_small_system_rule():
    with pytest.raises(ParameterError, match="solver"):
        resolve_solver("cg")
    assert resolve_solver("superlu") == "superlu"
    assert resolve_solver("auto") == ("pardiso" if direct_solvers().has_pardiso else "superlu")
    if not direct_solvers().has_pardiso:
        with pytest.raises(ParameterError, match="pypardiso"):
            resolve_solver("pardiso")
    assert auto_solver(SMALL_SYSTEM - 1) == "superlu"
    assert auto_solver(SMALL_SYSTEM) == resolve_solver("auto")
    assert SOLVERS[0] == "auto" and set(SOLVERS) >= {"pardiso", "superlu", "superlu-colamd"}
