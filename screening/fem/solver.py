r"""The boundary-value problem: mesh + material + Dirichlet load → :class:`Solution`.

:func:`solve` solves :math:`\nabla\cdot\sigma(d) + \Gamma d = 0` (``Γ = 0`` is
classical elasticity) on a mesh of :mod:`screening.fem.mesh` with the datum ``load``
on the boundary ``inner`` and ``d = 0`` on ``outer``.  Its parts live beside it:
:mod:`~screening.fem.elements` (the scalar basis), :mod:`~screening.fem.forms` (the
weak forms), :mod:`~screening.fem.assembly` (element matrices, condensation, the
free system), :mod:`~screening.fem.linsolve` (the direct solve),
:mod:`~screening.fem.loads` (data and exact fields) and
:mod:`~screening.fem.solution` (the result).
"""

from __future__ import annotations

import time

import numpy as np

from screening.blas import one_blas_thread
from screening.errors import ParameterError
from screening.fem.assembly import (condense, free_system, local_matrices,
                                    local_matrices_blocked)
from screening.fem.elements import ElementQuadGLL, basis
from screening.fem.linsolve import auto_solver, resolve_solver, solve_linear
from screening.fem.solution import Solution

__all__ = ["solve"]


def solve(mesh, order, material, load, solver="auto"):
    r"""Solve :math:`\nabla\cdot\sigma(d) + \Gamma d = 0` with Dirichlet data.

    Parameters
    ----------
    mesh : skfem.MeshTri1 or MeshTri2 or MeshTri3 or PolarQuadMesh
        With boundaries ``inner`` and ``outer``.
    order : int
        Lagrange order of each displacement component (1-4 on triangles, any
        ``p >= 2`` on polar quadrilaterals).
    material : Material
    load : callable
        ``x (2, n) -> d (2, n)``, the datum on ``inner`` [length] (e.g.
        :func:`screening.fem.loads.radial_load`); ``d = 0`` on ``outer``.
    solver : str
        See :func:`screening.fem.linsolve.solve_linear`.

    Returns
    -------
    Solution
        With ``timings`` (s) for ``assemble`` and ``solve``.
    """
    t0 = time.perf_counter()
    if solver != "auto":
        solver = resolve_solver(solver)
    b = basis(mesh, order)
    D, x = _dirichlet(b, load)
    condensed = isinstance(b.elem, ElementQuadGLL)
    if condensed:
        with one_blas_thread():
            K, gd, (Xc, gi, gb) = condense(b, *local_matrices_blocked(b, material))
    else:
        K, gd = local_matrices(b, material)
    if solver == "auto":
        solver = auto_solver(len(np.setdiff1d(np.unique(gd), D, assume_unique=True)))
    upper = solver == "pardiso"
    A, rhs, free = free_system(K, gd, 2 * b.N, D, x, upper)
    t2 = time.perf_counter()
    xf, used = solve_linear(A, rhs, solver, upper=upper)
    x = x.copy()
    x[free] = xf
    if condensed:
        with one_blas_thread():
            x[gi] = -np.matmul(Xc, x[gb][:, :, None])[:, :, 0]
    t3 = time.perf_counter()
    if not np.all(np.isfinite(x)):
        raise ParameterError("mesh", "the linear system is singular (NaN solution): "
                                     "check for unused nodes or κ on a resonance")
    return Solution(mesh=mesh, basis=b, u=x.reshape(-1, 2).T.copy(), material=material,
                    solver=used,
                    timings={"assemble": t2 - t0, "solve": t3 - t2},
                    ndofs=int(2 * b.N - len(D)))


def _dirichlet(b, load):
    """Fixed vector dofs (sorted) and the dof vector holding the data: ``load`` at
    the nodes of ``inner``, zero elsewhere (``outer`` included)."""
    inner = _boundary_dofs(b, "inner")
    outer = _boundary_dofs(b, "outer")
    u = np.zeros((b.N, 2))
    u[inner] = np.asarray(load(b.doflocs[:, inner]), dtype=float).T
    fixed = np.concatenate([inner, outer])
    D = np.unique(np.concatenate([2 * fixed, 2 * fixed + 1]))
    return D, u.ravel()


def _boundary_dofs(b, name):
    if name not in (b.mesh.boundaries or {}):
        raise ParameterError("mesh", f"has no boundary named {name!r} (has "
                                     f"{sorted(b.mesh.boundaries or {})})")
    return b.get_dofs(name).all()
