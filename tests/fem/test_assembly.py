"""Assembly: the fast element matrices against scikit-fem's own form assembly."""

import numpy as np
import pytest
import scipy.sparse as sp
from skfem import Basis, ElementVector

from screening.continuum.material import Material
from screening.fem import mesh
from screening.fem.assembly import assemble, local_matrices_blocked
from screening.fem.elements import ElementQuadGLL, basis, element
from screening.fem.forms import linear_elasticity, screened_elasticity
from tests.fem.cases import R_IN, R_OUT


@pytest.mark.parametrize("graded", [False, True])
def test_assembly_matches_scikit_fem_form(graded):
    m = mesh.annulus(R_IN, R_OUT, 0.8, geometry=3)
    if graded:
        mat = Material(lam=lambda r: 1.7 + 0.3 * r, mu=lambda r: 0.6 * r**-0.5,
                       gamma=lambda r: 0.9 * np.cos(r))
    else:
        mat = Material(lam=1.7, mu=0.6, gamma=0.9)
    for p in (1, 2, 3):
        b = basis(m, p)
        K = assemble(b, mat)
        bv = Basis(m, ElementVector(element(p)), intorder=2 * p)
        ref = screened_elasticity(mat).assemble(bv)
        # scikit-fem's vector dofs are interleaved like ours
        assert abs(K - ref).max() < 1e-12 * abs(ref).max()
    if not graded:
        # the elastic part is scikit-fem's own linear_elasticity
        el = linear_elasticity(mat.lam, mat.mu).assemble(bv)
        M = screened_elasticity(Material(lam=0.0, mu=1.0, gamma=-1.0))
        mass = M.assemble(bv) - linear_elasticity(0.0, 1.0).assemble(bv)
        assert abs(K - (el - mat.gamma * mass)).max() < 1e-12 * abs(ref).max()


@pytest.mark.parametrize("graded", [False, True])
def test_quad_assembly_matches_scikit_fem_form(graded):
    # the per-cell blocked products (and the exact polar map) against scikit-fem's
    # own form assembly on the same ElementQuadGLL basis and mapping
    m = mesh.polar_quads(R_IN, R_OUT, 5, 0.5)
    if graded:
        mat = Material(lam=lambda r: 1.7 + 0.3 * r, mu=lambda r: 0.6 * r**-0.5,
                       gamma=lambda r: 0.9 * np.cos(r))
    else:
        mat = Material.from_kappa(1.3)
    for p in (2, 4):
        b = basis(m, p)
        K, gd = local_matrices_blocked(b, mat)
        nel, k = gd.shape
        rows = np.broadcast_to(gd[:, :, None], (nel, k, k)).ravel()
        cols = np.broadcast_to(gd[:, None, :], (nel, k, k)).ravel()
        A = sp.csr_matrix((K.ravel(), (rows, cols)), shape=(2 * b.N, 2 * b.N))
        bv = Basis(m, ElementVector(ElementQuadGLL(p)), mapping=m.polar_map,
                   intorder=2 * p)
        ref = screened_elasticity(mat).assemble(bv)
        assert abs(A - ref).max() < 1e-11 * abs(ref).max()
