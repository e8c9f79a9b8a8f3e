r"""Direct solvers for the symmetric, possibly indefinite FE systems.

The screened operator is indefinite once :math:`\Gamma` passes the first Dirichlet
eigenvalue, so every solver here is direct: MKL PARDISO (LDLᵀ, through ``pypardiso``)
when it is installed, else SciPy's SuperLU.  What the process can use is looked up
once, when first needed, into one :class:`DirectSolvers` record
(:func:`direct_solvers`): the mkl wheel's ``libmkl_rt`` and one PARDISO solver.
"""

from __future__ import annotations

import contextlib
import functools
import os
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from screening.errors import ParameterError

__all__ = ["SOLVERS", "SMALL_SYSTEM", "DirectSolvers", "direct_solvers",
           "resolve_solver", "auto_solver", "solve_linear"]

SOLVERS = ("auto", "pardiso", "superlu", "superlu-colamd")
#: Unknowns below which ``"auto"`` takes SuperLU (:func:`auto_solver`).
SMALL_SYSTEM = 4000


@dataclass(frozen=True)
class DirectSolvers:
    """The direct solvers of this process (built once by :func:`direct_solvers`).

    Attributes
    ----------
    mkl_rt : str or None
        Path of the mkl wheel's ``libmkl_rt`` handed to pypardiso as
        ``PYPARDISO_MKL_RT``; None when the user set that variable or no mkl wheel
        is installed.
    pardiso : pypardiso.PyPardisoSolver or None
        One symmetric-indefinite solver (``mtype=-2``) for the process (the
        module-level one of pypardiso is unsymmetric); None without pypardiso.
    """

    mkl_rt: str | None
    pardiso: object | None = None

    @property
    def has_pardiso(self) -> bool:
        """Whether ``solver="pardiso"`` can run."""
        return self.pardiso is not None


@functools.cache
def direct_solvers() -> DirectSolvers:
    """The :class:`DirectSolvers` of this process, looked up on the first call.

    ``import pypardiso`` builds a solver at import and so globs the whole
    environment for mkl_rt (0.2 s idle, seconds under load) unless
    ``PYPARDISO_MKL_RT`` (pypardiso's documented override) names it: the mkl wheel's
    library is named there from the wheel's file list while pypardiso loads.
    """
    mkl_rt = None if "PYPARDISO_MKL_RT" in os.environ else _find_mkl_rt()
    with _mkl_rt_env(mkl_rt):
        try:
            import pypardiso
        except Exception:  # pragma: no cover - depends on the machine
            return DirectSolvers(mkl_rt)
        return DirectSolvers(mkl_rt, pypardiso.PyPardisoSolver(mtype=-2))


@contextlib.contextmanager
def _mkl_rt_env(path):
    """``PYPARDISO_MKL_RT=path`` inside the block (nothing when ``path`` is None)."""
    if path:
        os.environ["PYPARDISO_MKL_RT"] = path
    try:
        yield
    finally:
        if path:
            del os.environ["PYPARDISO_MKL_RT"]


def _find_mkl_rt():
    """Path of the mkl wheel's libmkl_rt, or None."""
    try:
        dist = metadata.distribution("mkl")
        for f in dist.files or ():
            if "mkl_rt" in f.name:
                path = Path(dist.locate_file(f)).resolve()
                if path.exists():
                    return str(path)
    except metadata.PackageNotFoundError:  # pragma: no cover - pardiso from elsewhere
        pass
    return None


def resolve_solver(solver):
    """The solver name ``solver`` stands for: ``"auto"`` is pardiso when installed,
    else superlu.

    Raises
    ------
    ParameterError
        ``solver`` is not one of :data:`SOLVERS`, or is ``"pardiso"`` without
        pypardiso.
    """
    if solver not in SOLVERS:
        raise ParameterError("solver", f"must be one of {SOLVERS}, got {solver!r}")
    if solver == "auto":
        return "pardiso" if direct_solvers().has_pardiso else "superlu"
    if solver == "pardiso" and not direct_solvers().has_pardiso:
        raise ParameterError("solver", "pardiso needs the pypardiso package")
    return solver


def auto_solver(n_unknown):
    """What ``"auto"`` means for a system of ``n_unknown`` unknowns.

    Below a few thousand unknowns SuperLU is faster than PARDISO (its fixed cost,
    and loading MKL at all in a fresh process); measured on the condensed Q8
    systems: 0.06 s vs 0.09-0.15 s at 1800 unknowns, even at 3700, PARDISO ahead
    from ~8000 (2x at 40 000).  The small case never looks for PARDISO.
    """
    return "superlu" if n_unknown < SMALL_SYSTEM else resolve_solver("auto")


def solve_linear(A, rhs, solver="auto", upper=False):
    r"""Solve the symmetric (possibly indefinite) system ``A x = rhs``.

    Parameters
    ----------
    A : scipy.sparse matrix
        Symmetric.
    rhs : ndarray
    upper : bool
        ``A`` holds only its upper triangle (for ``pardiso``).
    solver : {"auto", "pardiso", "superlu", "superlu-colamd"}
        ``pardiso``: MKL PARDISO through ``pypardiso`` (LDLᵀ with Bunch-Kaufman
        pivoting for symmetric indefinite matrices, ``mtype=-2``).
        ``superlu``: SciPy's SuperLU with the minimum-degree ordering of
        :math:`A + A^T` (measured 2-4x faster than its COLAMD default on these
        matrices); ``superlu-colamd``: SciPy's default.  ``auto`` = pardiso when
        installed (benchmarks/results), else superlu;
        :func:`screening.fem.solver.solve` takes superlu for systems under
        :data:`SMALL_SYSTEM` unknowns (:func:`auto_solver`).

    Returns
    -------
    x : ndarray
    name : str
        The solver used.
    """
    solver = resolve_solver(solver)
    if solver == "pardiso":
        ps = direct_solvers().pardiso
        # mtype -2 reads the upper triangle only
        Au = A if upper else sp.triu(A, format="csr")
        Au = Au.tocsr()
        Au.sort_indices()
        try:
            x = ps.solve(Au, rhs)
        finally:
            ps.free_memory(everything=True)
        return np.asarray(x), "pardiso"
    if upper:
        A = A + sp.triu(A, k=1, format="csr").T
    spec = "MMD_AT_PLUS_A" if solver == "superlu" else "COLAMD"
    lu = spla.splu(A.tocsc(), permc_spec=spec)
    return lu.solve(rhs), solver
