r"""Assembly of the screened-elasticity stiffness: element matrices, static
condensation of Q_p cell interiors, and the global system on the free dofs.

Element matrices come from batched products of the basis gradients weighted by
:math:`\sqrt{w_q |\det DF|}` (:func:`local_matrices`, interleaved local dofs) or,
for the large Q_p cells, one BLAS product per cell (:func:`local_matrices_blocked`,
component-major local dofs).  Dirichlet dofs are eliminated element by element
(:func:`free_system`), never by slicing a global matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["local_matrices", "local_matrices_blocked", "assemble", "condense",
           "free_system"]


def local_matrices(b, material):
    """Element matrices (nel, 2 nb, 2 nb) and their global dofs (nel, 2 nb)."""
    nb = b.Nbfun
    sw = np.sqrt(b.dx)  # (nel, nq): quadrature weight times |det DF|, > 0
    nel, nq = sw.shape
    gx = np.stack([b.basis[i][0].grad[0] for i in range(nb)], axis=2) * sw[:, :, None]
    gy = np.stack([b.basis[i][0].grad[1] for i in range(nb)], axis=2) * sw[:, :, None]
    K5 = np.empty((nel, nb, 2, nb, 2))
    if material.homogeneous:
        lam, mu, gam = material.lam, material.mu, material.gamma
        # three scalar products per element, then the 2x2 block pattern (notes of
        # assemble): 3 small products instead of one (2nb x 3nq) @ (3nq x 2nb)
        sxx = np.matmul(gx.transpose(0, 2, 1), gx)  # (nel, nb, nb)
        sxy = np.matmul(gx.transpose(0, 2, 1), gy)
        syy = np.matmul(gy.transpose(0, 2, 1), gy)
        syx = sxy.transpose(0, 2, 1)
        K5[:, :, 0, :, 0] = (lam + 2 * mu) * sxx + mu * syy
        K5[:, :, 0, :, 1] = lam * sxy + mu * syx
        K5[:, :, 1, :, 0] = lam * syx + mu * sxy
        K5[:, :, 1, :, 1] = (lam + 2 * mu) * syy + mu * sxx
    else:
        # graded: lam, mu, Gamma at the quadrature points' radius (nel, nq)
        x = b.mapping.F(b.X)
        lam, mu, gam = material.values(np.hypot(x[0], x[1]))
        M = lam + 2 * mu

        def prod(c, p, q):  # sum_q c p_i q_j
            return np.matmul((p * c[:, :, None]).transpose(0, 2, 1), q)

        K5[:, :, 0, :, 0] = prod(M, gx, gx) + prod(mu, gy, gy)
        K5[:, :, 0, :, 1] = prod(lam, gx, gy) + prod(mu, gy, gx)
        K5[:, :, 1, :, 0] = prod(lam, gy, gx) + prod(mu, gx, gy)
        K5[:, :, 1, :, 1] = prod(M, gy, gy) + prod(mu, gx, gx)
    if np.any(gam != 0.0):
        N = np.stack([np.broadcast_to(np.asarray(b.basis[i][0]), sw.shape)
                      for i in range(nb)], axis=2) * sw[:, :, None]
        G = N * np.broadcast_to(gam, sw.shape)[:, :, None]
        Mg = np.matmul(G.transpose(0, 2, 1), N)  # sum_q Gamma N_i N_j w
        K5[:, :, 0, :, 0] -= Mg
        K5[:, :, 1, :, 1] -= Mg
    K = K5.reshape(nel, 2 * nb, 2 * nb)
    dofs = b.element_dofs.T  # (nel, nb)
    gd = (2 * dofs[:, :, None] + np.arange(2)[None, None, :]).reshape(nel, 2 * nb)
    return K, gd


def local_matrices_blocked(b, material):
    """Element matrices of high-order cells (Q_p: (p+1)^2 basis functions) in
    component-major layout (local dof ``a nb + i`` is component ``a`` of basis
    function ``i``), one BLAS product per cell: for cells this large the batched
    products of :func:`local_matrices` are several times slower."""
    nb = b.Nbfun
    sw = np.sqrt(b.dx)
    nel, nq = sw.shape
    G = np.empty((nel, nq, 2 * nb))
    for i in range(nb):
        g = b.basis[i][0].grad
        G[:, :, i] = g[0] * sw
        G[:, :, nb + i] = g[1] * sw
    if material.homogeneous:
        lam, mu, gam = material.lam, material.mu, material.gamma
        coef = None
    else:
        x = b.mapping.F(b.X)
        lam, mu, gam = material.values(np.hypot(x[0], x[1]))
        coef = (lam + 2 * mu, lam, mu)
    has_gamma = bool(np.any(gam != 0.0))
    if has_gamma:
        N = np.empty((nel, nq, nb))
        for i in range(nb):
            N[:, :, i] = np.broadcast_to(np.asarray(b.basis[i][0]), sw.shape) * sw
        gq = np.broadcast_to(gam, sw.shape)
    K = np.empty((nel, 2 * nb, 2 * nb))
    x_, y_ = slice(0, nb), slice(nb, 2 * nb)
    for e in range(nel):
        Ge = G[e]
        Ke = K[e]
        if coef is None:
            S = Ge.T @ Ge
            sxx, sxy, syy = S[x_, x_], S[x_, y_], S[y_, y_]
            Ke[x_, x_] = (lam + 2 * mu) * sxx + mu * syy
            Ke[x_, y_] = lam * sxy + mu * sxy.T
            Ke[y_, y_] = (lam + 2 * mu) * syy + mu * sxx
        else:
            SM, SL, Su = (Ge.T @ (Ge * c[e][:, None]) for c in coef)
            Ke[x_, x_] = SM[x_, x_] + Su[y_, y_]
            Ke[x_, y_] = SL[x_, y_] + Su[y_, x_]
            Ke[y_, y_] = SM[y_, y_] + Su[x_, x_]
        Ke[y_, x_] = Ke[x_, y_].T
        if has_gamma:
            Ne = N[e]
            Me = Ne.T @ (Ne * gq[e][:, None])
            Ke[x_, x_] -= Me
            Ke[y_, y_] -= Me
    dofs = b.element_dofs.T  # (nel, nb)
    gd = np.concatenate([2 * dofs, 2 * dofs + 1], axis=1)
    return K, gd


def assemble(b, material):
    r"""Stiffness matrix of :func:`screening.fem.forms.screened_elasticity` on the
    vector space of ``b``.

    Parameters
    ----------
    b : skfem.CellBasis
        *Scalar* basis; the vector space is its square, dofs interleaved.
    material : Material

    Returns
    -------
    scipy.sparse.csr_matrix, shape (2 N, 2 N)

    Notes
    -----
    Element matrices come from one batched matrix product each instead of
    scikit-fem's per-(i, j) form evaluation (several times faster for P3): with
    :math:`B` the strain-displacement matrix (rows :math:`\varepsilon_{xx},
    \varepsilon_{yy}, 2\varepsilon_{xy}`) at each quadrature point, :math:`D = LL^T`
    the plane elasticity matrix and :math:`w` the weights,
    :math:`K_e = \sum_q w_q (L^T B_q)^T (L^T B_q) - \Gamma M_e`.
    """
    K, gd = local_matrices(b, material)
    nel, m = gd.shape
    rows = np.broadcast_to(gd[:, :, None], (nel, m, m)).ravel()
    cols = np.broadcast_to(gd[:, None, :], (nel, m, m)).ravel()
    n = 2 * b.N
    return sp.csr_matrix((K.ravel(), (rows, cols)), shape=(n, n))


def condense(b, K, gd):
    """Static condensation of the cell-interior dofs (Q_p: (p-1)^2 per component),
    which couple to nothing outside their cell: the Schur complements on the cell
    skeleton, their dofs, and ``(X, interior dofs, skeleton dofs)`` to recover the
    interior values as ``u_i = -X u_b`` (no body force)."""
    nb = b.Nbfun
    n_int = b.elem.interior_dofs
    local = np.arange(2 * nb).reshape(2, nb)  # component-major (blocked) layout
    li = local[:, nb - n_int:].ravel()
    lb = local[:, :nb - n_int].ravel()
    Kii = K[:, li][:, :, li]
    Kib = K[:, li][:, :, lb]
    Kbb = K[:, lb][:, :, lb]
    X = np.linalg.solve(Kii, Kib)  # (nel, mi, mb)
    S = Kbb - np.matmul(Kib.transpose(0, 2, 1), X)
    S = 0.5 * (S + S.transpose(0, 2, 1))
    return S, gd[:, lb], (X, gd[:, li], gd[:, lb])


def free_system(K, gd, n, fixed, x, upper):
    """Global matrix on the unknown dofs (those of ``gd`` not in ``fixed``) from the
    element matrices ``K`` (nel, m, m), and the load vector from ``x`` on ``fixed``."""
    nel, m = gd.shape
    is_fixed = np.ones(n, dtype=bool)
    is_fixed[gd.ravel()] = False
    is_fixed[fixed] = True
    free_index = np.full(n, -1, dtype=np.int64)
    free = np.nonzero(~is_fixed)[0]
    free_index[free] = np.arange(len(free))
    xl = np.where(is_fixed, x, 0.0)[gd]  # (nel, m)
    floc = -np.matmul(K, xl[:, :, None])[:, :, 0]
    fi = free_index[gd]
    keep = fi >= 0
    rhs = np.bincount(fi[keep], weights=floc[keep], minlength=len(free))
    r = np.broadcast_to(fi[:, :, None], (nel, m, m))
    c = np.broadcast_to(fi[:, None, :], (nel, m, m))
    mask = (r >= 0) & (c >= 0)
    if upper:
        mask &= r <= c
    A = sp.csr_matrix((K[mask], (r[mask], c[mask])), shape=(len(free), len(free)))
    A.sum_duplicates()
    return A, rhs, free
