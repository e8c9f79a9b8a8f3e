"""Shared cases of the fem tests: the unit annulus (r_in = 1, r_out = 3, d0 = 0.2)
solved on structured triangles or polar quadrilaterals, with its closed form."""

import numpy as np

from screening.continuum.material import Material
from screening.continuum.theory import RadialSolution
from screening.fem import mesh
from screening.fem.loads import axisymmetric_field, radial_load, rotation_load
from screening.fem.solver import solve

__all__ = ["R_IN", "R_OUT", "D0", "solve_annulus", "solve_quads", "rates"]

R_IN, R_OUT, D0 = 1.0, 3.0, 0.2


def solve_annulus(h, order, kappa2=0.0, load="radial", generator="structured",
                  kappa_t2=None, geometry=None, solver="auto", h_max=None):
    """(solution, closed form, (exact, exact_grad)) of P``order`` on an annulus mesh."""
    m = mesh.annulus(R_IN, R_OUT, h, geometry=geometry or order, generator=generator,
                     h_max=h_max)
    mat = Material.from_kappa(kappa2, kappa_t2)
    f = radial_load(D0) if load == "radial" else rotation_load(D0)
    s = solve(m, order, mat, f, solver=solver)
    k2 = mat.kappa_t2 if load == "rotation" else mat.kappa2
    th = RadialSolution(R_IN, R_OUT, D0, k2, load=load)
    return s, th, axisymmetric_field(th, load)


def solve_quads(order, n_theta, step, kappa2=0.0, load="radial", material=None):
    """As :func:`solve_annulus`, Q``order`` on the polar quadrilaterals."""
    m = mesh.polar_quads(R_IN, R_OUT, n_theta, step)
    mat = material or Material.from_kappa(kappa2)
    f = radial_load(D0) if load == "radial" else rotation_load(D0)
    s = solve(m, order, mat, f)
    k2 = mat.kappa_t2 if load == "rotation" else mat.kappa2
    th = RadialSolution(R_IN, R_OUT, D0, k2, load=load)
    return s, th, axisymmetric_field(th, load)


def rates(hs, errs):
    """Observed convergence orders between successive sizes."""
    return np.diff(np.log(errs)) / np.diff(np.log(hs))
