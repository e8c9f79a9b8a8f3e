r"""Finite elements for classical and dipole-screened elasticity (scikit-fem).

The material law is :math:`\sigma(d) = \lambda\,\mathrm{tr}\,\varepsilon(d)\,I +
2\mu\,\varepsilon(d)` and the screened equation :math:`\nabla\cdot\sigma(d) + \Gamma d
= 0` (``Γ = 0`` is classical elasticity).  Its weak form, for test fields :math:`v`
vanishing on the Dirichlet boundary,

.. math::  a(d, v) = \int \sigma(d) : \varepsilon(v)\,dx - \Gamma \int d\cdot v\,dx = 0,

is symmetric; it is indefinite once :math:`\Gamma` passes the first Dirichlet
eigenvalue, so the solvers here are direct (LU / LDLᵀ), never plain CG.

Radial fields only see :math:`\kappa_L^2 = \Gamma/(\lambda+2\mu)`, rotational ones
:math:`\kappa_T^2 = \Gamma/\mu` (:class:`Material`).

Elements are vector Lagrange P1-P4 on the meshes of :mod:`screening.fem.mesh`
(isoparametric when the geometry is curved).  Vector dofs are interleaved:
component ``a`` of scalar dof ``i`` is global dof ``2 i + a``.

Main entry points: :func:`solve` (mesh + material + load → :class:`Solution`) and the
weak-form factories :func:`linear_elasticity`, :func:`screened_elasticity` (in the
style of ``skfem.models.elasticity``), with :func:`assemble` the fast vectorised
equivalent used by :func:`solve`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm
from skfem.element import (ElementH1, ElementTriP1, ElementTriP2, ElementTriP3,
                           ElementTriP4)
from skfem.helpers import ddot, dot, sym_grad, trace
from skfem.refdom import RefQuad

from screening.errors import ParameterError, require_finite
from screening.blas import one_blas_thread
from screening.continuum.material import Material

__all__ = [
    "Material",
    "linear_elasticity",
    "screened_elasticity",
    "element",
    "ElementQuadGLL",
    "basis",
    "assemble",
    "radial_load",
    "rotation_load",
    "solve_linear",
    "axisymmetric_field",
    "solve",
    "Solution",
    "SOLVERS",
]

_ELEMENTS = {1: ElementTriP1, 2: ElementTriP2, 3: ElementTriP3, 4: ElementTriP4}


# --------------------------------------------------------------------------- forms
def linear_elasticity(lam=1.0, mu=1.0):
    r"""Bilinear form :math:`\int \sigma(u):\varepsilon(v)` for vector elements
    (scikit-fem's own :func:`skfem.models.elasticity.linear_elasticity`)."""
    from skfem.models.elasticity import linear_elasticity as skfem_elasticity

    return skfem_elasticity(lam, mu)


def screened_elasticity(material):
    r"""Bilinear form :math:`\int \sigma(u):\varepsilon(v) - \int \Gamma\,u\cdot v`
    of ``material`` (constant or graded: coefficients evaluated at the quadrature
    points' radius :math:`|x|`).

    For :class:`skfem.ElementVector` bases; the reference implementation that
    :func:`assemble` is tested against (per-(i, j) form evaluation, slow for P3).
    """
    if material.homogeneous:
        from skfem.models.elasticity import linear_elasticity as skfem_elasticity

        el = skfem_elasticity(material.lam, material.mu)
        gamma = material.gamma

        @BilinearForm
        def weakform(u, v, w):
            return el.form(u, v, w) - gamma * dot(u, v)

        return weakform

    @BilinearForm
    def graded(u, v, w):
        lam, mu, gam = material.values(np.hypot(w.x[0], w.x[1]))
        eu, ev = sym_grad(u), sym_grad(v)
        return lam * trace(eu) * trace(ev) + 2 * mu * ddot(eu, ev) - gam * dot(u, v)

    return graded


# --------------------------------------------------------------------------- bases
class ElementQuadGLL(ElementH1):
    r"""Nodal tensor-product Lagrange element :math:`Q_p` on the reference square,
    nodes at the Gauss-Lobatto-Legendre points (any order ``p >= 2``).

    scikit-fem's :class:`~skfem.element.ElementQuadP` is hierarchical (integrated
    Legendre modes), so Dirichlet data would need a boundary projection; nodal
    dofs take the datum by interpolation.  Facet dofs are ordered along the local
    coordinate (x on facets 0 and 2, y on 1 and 3), which is conforming on grids
    whose cells share one orientation (:func:`screening.fem.mesh.polar_quads`).
    """

    nodal_dofs = 1
    refdom = RefQuad

    def __init__(self, p):
        if isinstance(p, bool) or int(p) != p or p < 2:
            raise ParameterError("order", f"Q_p needs an integer p >= 2, got {p!r}")
        p = int(p)
        self.p = p
        self.facet_dofs = p - 1
        self.interior_dofs = (p - 1) ** 2
        self.maxdeg = 2 * p
        self.dofnames = (1 + self.facet_dofs + self.interior_dofs) * ["u"]
        c = np.zeros(p + 1)
        c[p] = 1.0
        inner = np.sort(np.polynomial.legendre.Legendre(c).deriv().roots().real)
        self.nodes = (np.concatenate([[-1.0], inner, [1.0]]) + 1.0) / 2.0
        ab = [(0, 0), (p, 0), (p, p), (0, p)]
        ab += [(a, 0) for a in range(1, p)]
        ab += [(p, b) for b in range(1, p)]
        ab += [(a, p) for a in range(1, p)]
        ab += [(0, b) for b in range(1, p)]
        ab += [(a, b) for a in range(1, p) for b in range(1, p)]
        self.ab = np.array(ab)
        self.doflocs = self.nodes[self.ab]
        xn = self.nodes
        self._bw = np.array([1.0 / np.prod([xn[k] - xn[j] for j in range(p + 1) if j != k])
                             for k in range(p + 1)])
        self._last = None

    def _lagrange(self, x):
        """1D Lagrange basis and derivative at ``x``: arrays (p + 1, *x.shape)."""
        d = x[None] - self.nodes.reshape((-1,) + (1,) * x.ndim)
        L = np.empty_like(d)
        dL = np.empty_like(d)
        for k in range(self.p + 1):
            prod, dprod = np.ones_like(x), np.zeros_like(x)
            for j in range(self.p + 1):
                if j != k:
                    dprod = dprod * d[j] + prod
                    prod = prod * d[j]
            L[k], dL[k] = prod * self._bw[k], dprod * self._bw[k]
        return L, dL

    def lbasis(self, X, i):
        last = self._last
        if last is None or last[0].shape != X.shape or not np.array_equal(last[0], X):
            last = self._last = (np.array(X),) + self._lagrange(X[0]) \
                + self._lagrange(X[1])
        _, Lx, dLx, Ly, dLy = last
        a, b = self.ab[i]
        return Lx[a] * Ly[b], np.array([dLx[a] * Ly[b], Lx[a] * dLy[b]])


def element(order):
    """Scalar Lagrange element of ``order`` 1, 2, 3 or 4."""
    if isinstance(order, bool) or order not in _ELEMENTS:
        raise ParameterError("order", f"must be 1, 2, 3 or 4, got {order!r}")
    return _ELEMENTS[int(order)]()


def basis(mesh, order, intorder=None):
    """Scalar :class:`skfem.CellBasis` of ``order`` on ``mesh`` (Lagrange P1-P4 on
    triangles; :class:`ElementQuadGLL` Q_p of any order on the polar quadrilaterals
    of :func:`screening.fem.mesh.polar_quads`, with their exact map).

    The default quadrature (degree ``2 order``) integrates the mass term exactly on
    straight elements; on curved ones the integrand is rational and the extra error
    is below the discretisation error (checked in the tests' convergence rates).
    """
    mapping = getattr(mesh, "_polar_map", None)
    if mapping is not None:  # screening.fem.mesh.polar_quads: Q_p on the exact polar map
        return Basis(mesh, ElementQuadGLL(order), mapping=mapping,
                     intorder=2 * int(order) if intorder is None else intorder)
    e = element(order)
    return Basis(mesh, e, intorder=2 * int(order) if intorder is None else intorder)


def _local_matrices(b, material):
    """Element matrices (nel, 2 nb, 2 nb) and their global dofs (nel, 2 nb)."""
    nb = b.Nbfun
    sw = np.sqrt(b.dx)  # (nel, nq): quadrature weight times |det DF|, > 0
    nel, nq = sw.shape
    gx = np.stack([b.basis[i][0].grad[0] for i in range(nb)], axis=2) * sw[:, :, None]
    gy = np.stack([b.basis[i][0].grad[1] for i in range(nb)], axis=2) * sw[:, :, None]
    K5 = np.empty((nel, nb, 2, nb, 2))
    if material.homogeneous:
        lam, mu, gam = material.lam, material.mu, material.gamma
        # three scalar products per element, then the 2x2 block pattern (module
        # notes): 3 small products instead of one (2nb x 3nq) @ (3nq x 2nb)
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


def _local_matrices_blocked(b, material):
    """Element matrices of high-order cells (Q_p: (p+1)^2 basis functions) in
    component-major layout (local dof ``a nb + i`` is component ``a`` of basis
    function ``i``), one BLAS product per cell: for cells this large the batched
    products of :func:`_local_matrices` are several times slower."""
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
    r"""Stiffness matrix of :func:`screened_elasticity` on the vector space of ``b``.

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
    K, gd = _local_matrices(b, material)
    nel, m = gd.shape
    rows = np.broadcast_to(gd[:, :, None], (nel, m, m)).ravel()
    cols = np.broadcast_to(gd[:, None, :], (nel, m, m)).ravel()
    n = 2 * b.N
    return sp.csr_matrix((K.ravel(), (rows, cols)), shape=(n, n))


def _assemble_free(b, material, fixed, x, upper):
    """Matrix on the free dofs and the load vector from the fixed values ``x``,
    eliminating the Dirichlet dofs element by element (no global slicing)."""
    K, gd = _local_matrices(b, material)
    return _free_system(K, gd, 2 * b.N, fixed, x, upper)


def _condense(b, K, gd):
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


def _free_system(K, gd, n, fixed, x, upper):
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


def mass(b):
    r"""Scalar mass matrix of ``b`` (scikit-fem's :func:`skfem.models.poisson.mass`),
    for recovering :math:`\nabla\cdot d`."""
    from skfem import asm
    from skfem.models.poisson import mass as mass_form

    return asm(mass_form, b).tocsr()


# --------------------------------------------------------------------------- loads
def radial_load(d0, centre=(0.0, 0.0)):
    r"""Inner datum :math:`d = d_0\hat r` about ``centre`` (a callable x ↦ d(x))."""
    d0 = require_finite("d0", d0)
    cx, cy = centre

    def load(x):
        dx, dy = x[0] - cx, x[1] - cy
        r = np.hypot(dx, dy)
        return d0 * np.vstack([dx / r, dy / r])

    return load


def rotation_load(d0, centre=(0.0, 0.0)):
    r"""Inner datum :math:`d = d_0\hat\theta` about ``centre``."""
    d0 = require_finite("d0", d0)
    cx, cy = centre

    def load(x):
        dx, dy = x[0] - cx, x[1] - cy
        r = np.hypot(dx, dy)
        return d0 * np.vstack([-dy / r, dx / r])

    return load


def axisymmetric_field(profile, load="radial", centre=(0.0, 0.0)):
    r"""Exact 2D field and gradient of an axisymmetric profile, for error norms.

    Parameters
    ----------
    profile : object
        With ``displacement(r)`` and ``derivative(r)`` (a
        :class:`screening.continuum.theory.RadialSolution` or :class:`screening.continuum.radial.RadialField`).
    load : {"radial", "rotation"}
        :math:`d = f(r)\hat r` or :math:`f(r)\hat\theta`.

    Returns
    -------
    exact, exact_grad : callable
        ``x (2, ...) -> d (2, ...)`` and ``-> ∂_j d_i (2, 2, ...)``, with
        :math:`\partial_j (f n_i) = f' n_i n_j + f (\delta_{ij} - n_i n_j)/r` for
        :math:`n = \hat r` (rotated by 90° for the rotational load).
    """
    cx, cy = centre
    r_in, r_out = profile.r_in, profile.r_out

    def parts(x):
        X, Y = x[0] - cx, x[1] - cy
        r = np.hypot(X, Y)
        rc = np.clip(r, r_in, r_out)  # quadrature points of curved cells may overshoot
        return X / r, Y / r, r, profile.displacement(rc), profile.derivative(rc)

    def rot(nx, ny):
        return (-ny, nx) if load == "rotation" else (nx, ny)

    def exact(x):
        nx, ny, r, f, _ = parts(x)
        ex, ey = rot(nx, ny)
        return np.array([f * ex, f * ey])

    def exact_grad(x):
        nx, ny, r, f, fp = parts(x)
        n = (nx, ny)
        g = np.empty((2, 2) + np.shape(r))
        # gradient of f(r) n_k, then rotate the first index for the rotational load
        G = [[fp * n[k] * n[j] + f * ((k == j) - n[k] * n[j]) / r for j in range(2)]
             for k in range(2)]
        if load == "rotation":
            g[0] = [-G[1][0], -G[1][1]]
            g[1] = [G[0][0], G[0][1]]
        else:
            g[0] = G[0]
            g[1] = G[1]
        return g

    return exact, exact_grad


# --------------------------------------------------------------------------- solvers
def _import_pypardiso():
    """``import pypardiso``, which builds a solver at import and so globs the whole
    environment for mkl_rt (0.2 s idle, seconds under load) unless
    ``PYPARDISO_MKL_RT`` (pypardiso's documented override) names it."""
    def imp():
        import pypardiso

        return pypardiso

    return _with_mkl_env(imp)


def _have_pardiso():
    try:
        _import_pypardiso()
    except Exception:  # pragma: no cover - depends on the machine
        return False
    return True


SOLVERS = ("auto", "pardiso", "superlu", "superlu-colamd")
_SMALL_SYSTEM = 4000  # unknowns: "auto" takes SuperLU below (fem.solve)


_PARDISO = []


def _pardiso():
    # one symmetric-indefinite solver for the process (its construction looks the
    # MKL library up again); the module-level one of pypardiso is unsymmetric
    if not _PARDISO:
        pypardiso = _import_pypardiso()
        _PARDISO.append(_with_mkl_env(lambda: pypardiso.PyPardisoSolver(mtype=-2)))
    return _PARDISO[0]


def _with_mkl_env(make):
    """``make()`` with ``PYPARDISO_MKL_RT`` naming the mkl wheel's library (from its
    file list) unless the user set it."""
    import os

    ours = "PYPARDISO_MKL_RT" not in os.environ and _mkl_rt()
    if ours:
        os.environ["PYPARDISO_MKL_RT"] = ours
    try:
        return make()
    finally:
        if ours:
            del os.environ["PYPARDISO_MKL_RT"]


_MKL_RT = []


def _mkl_rt():
    """Path of the mkl wheel's libmkl_rt, or None (looked up once per process)."""
    if not _MKL_RT:
        _MKL_RT.append(_find_mkl_rt())
    return _MKL_RT[0]


def _find_mkl_rt():
    from importlib import metadata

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


def _resolve_solver(solver):
    if solver not in SOLVERS:
        raise ParameterError("solver", f"must be one of {SOLVERS}, got {solver!r}")
    if solver == "auto":
        return "pardiso" if _have_pardiso() else "superlu"
    if solver == "pardiso" and not _have_pardiso():
        raise ParameterError("solver", "pardiso needs the pypardiso package")
    return solver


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
        installed (benchmarks/results), else superlu; :func:`solve` takes
        superlu for systems under ``_SMALL_SYSTEM`` unknowns.

    Returns
    -------
    x : ndarray
    name : str
        The solver used.
    """
    solver = _resolve_solver(solver)
    if solver == "pardiso":
        ps = _pardiso()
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


# --------------------------------------------------------------------------- solve
def _boundary_dofs(b, name):
    if name not in (b.mesh.boundaries or {}):
        raise ParameterError("mesh", f"has no boundary named {name!r} (has "
                                     f"{sorted(b.mesh.boundaries or {})})")
    return b.get_dofs(name).all()


def solve(mesh, order, material, load, solver="auto"):
    r"""Solve :math:`\nabla\cdot\sigma(d) + \Gamma d = 0` with Dirichlet data.

    Parameters
    ----------
    mesh : skfem.MeshTri1 or MeshTri2 or MeshTri3
        With boundaries ``inner`` and ``outer``.
    order : {1, 2, 3}
        Lagrange order of each displacement component.
    material : Material
    load : callable
        ``x (2, n) -> d (2, n)``, the datum on ``inner`` (e.g. :func:`radial_load`);
        ``d = 0`` on ``outer``.
    solver : str
        See :func:`solve_linear`.

    Returns
    -------
    Solution
        With ``timings`` (s) for ``assemble`` and ``solve``.
    """
    t0 = time.perf_counter()
    if solver != "auto":
        solver = _resolve_solver(solver)
    b = basis(mesh, order)
    inner = _boundary_dofs(b, "inner")
    outer = _boundary_dofs(b, "outer")
    u = np.zeros((b.N, 2))
    u[inner] = np.asarray(load(b.doflocs[:, inner]), dtype=float).T
    fixed = np.concatenate([inner, outer])
    D = np.unique(np.concatenate([2 * fixed, 2 * fixed + 1]))
    x = u.ravel()
    condensed = isinstance(b.elem, ElementQuadGLL)
    if condensed:
        with one_blas_thread():
            K, gd, (Xc, gi, gb) = _condense(b, *_local_matrices_blocked(b, material))
    else:
        K, gd = _local_matrices(b, material)
    if solver == "auto":
        # below a few thousand unknowns SuperLU is faster than PARDISO (its fixed
        # cost, and loading MKL at all in a fresh process); measured on the
        # condensed Q8 systems: 0.06 s vs 0.09-0.15 s at 1800 unknowns, even at 3700,
        # PARDISO ahead from ~8000 (2x at 40 000)
        n_unknown = len(np.setdiff1d(np.unique(gd), D, assume_unique=True))
        solver = "superlu" if n_unknown < _SMALL_SYSTEM else _resolve_solver("auto")
    upper = solver == "pardiso"
    A, rhs, free = _free_system(K, gd, 2 * b.N, D, x, upper)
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


# --------------------------------------------------------------------------- solution
class Solution:
    r"""A finite-element displacement field.

    Attributes
    ----------
    mesh, basis
        The mesh and the scalar basis; ``u[a, i]`` is component ``a`` of scalar
        dof ``i``.
    material : Material
    solver : str
    timings : dict
        Seconds per stage.
    ndofs : int
        Number of free (unknown) vector dofs.

    Point evaluation locates each point in O(1) amortised time (a trapezoid-map
    search on the straight corner triangulation, then a Newton inverse of the
    isoparametric map; points in the slivers between a chord and its arc are found
    among the boundary cells).  Points outside the domain give NaN.
    """

    def __init__(self, mesh, basis, u, material, solver="", timings=None, ndofs=None):
        self.mesh, self.basis, self.u = mesh, basis, u
        self.material, self.solver = material, solver
        self.timings = dict(timings or {})
        self.ndofs = ndofs if ndofs is not None else 2 * basis.N
        self._locator = None
        self._divergence_dofs = None

    @property
    def order(self):
        if isinstance(self.basis.elem, ElementQuadGLL):
            return self.basis.elem.p
        return {v: k for k, v in _ELEMENTS.items()}[type(self.basis.elem)]

    @property
    def locator(self):
        """The :class:`screening.fem.locator.PointLocator` of this mesh and basis."""
        if self._locator is None:
            from screening.fem.locator import PointLocator

            self._locator = PointLocator(self.mesh, self.basis)
        return self._locator

    def locate(self, x):
        """Cell index (-1 outside) and reference coordinates of points ``x`` (2, n)
        (:meth:`screening.fem.locator.PointLocator.locate`)."""
        return self.locator.locate(x)

    def probe(self, x):
        """Sparse ``(P, Px, Py)``: values and x/y-derivatives of the scalar basis at
        points ``x`` (2, n); NaN rows outside the domain
        (:meth:`screening.fem.locator.PointLocator.probe`)."""
        return self.locator.probe(x)

    # ------------------------------------------------------------------ fields
    def __call__(self, x):
        """Displacement at points ``x`` (2, n) → (2, n); NaN outside the domain."""
        P, _, _ = self.probe(x)
        return np.vstack([P @ self.u[0], P @ self.u[1]])

    def gradient(self, x):
        r""":math:`\partial_j d_i` at points ``x`` → (2, 2, n)."""
        _, Px, Py = self.probe(x)
        return np.array([[Px @ self.u[0], Py @ self.u[0]],
                         [Px @ self.u[1], Py @ self.u[1]]])

    def divergence(self, x):
        r""":math:`\nabla\cdot d` of the FE field at points ``x`` → (n,)."""
        g = self.gradient(x)
        return g[0, 0] + g[1, 1]

    def _circle(self, r, n_theta, centre):
        r = np.atleast_1d(np.asarray(r, dtype=float))
        if n_theta is None:
            # several points per boundary-cell edge so the trapezoid rule sees the
            # piecewise-polynomial field finely enough (error << FE error)
            nb = len(self.mesh.boundaries.get("inner", ())) or 64
            n_theta = int(max(256, 8 * nb))
        theta = 2 * np.pi * (np.arange(n_theta) + 0.5) / n_theta
        c = np.asarray(centre, dtype=float)
        ct, st = np.cos(theta), np.sin(theta)
        x = np.vstack([(c[0] + r[:, None] * ct).ravel(), (c[1] + r[:, None] * st).ravel()])
        return r, n_theta, x, np.tile(ct, len(r)), np.tile(st, len(r))

    def angular_average(self, r, component="radial", n_theta=None, centre=(0.0, 0.0)):
        r"""Angular average :math:`(2\pi)^{-1}\oint d\cdot\hat r\,d\theta` (or
        :math:`d\cdot\hat\theta` for ``component="azimuthal"``) on circles of radii
        ``r`` about ``centre``; midpoint rule with ``n_theta`` points."""
        if component not in ("radial", "azimuthal"):
            raise ParameterError("component", "must be 'radial' or 'azimuthal', got "
                                              f"{component!r}")
        r, n, x, ct, st = self._circle(r, n_theta, centre)
        d = self(x)
        proj = d[0] * ct + d[1] * st if component == "radial" else -d[0] * st + d[1] * ct
        return proj.reshape(len(r), n).mean(axis=1)

    def divergence_average(self, r, n_theta=None, centre=(0.0, 0.0)):
        r"""Angular average of :math:`\nabla\cdot d` on circles of radii ``r``."""
        r, n, x, _, _ = self._circle(r, n_theta, centre)
        return self.divergence(x).reshape(len(r), n).mean(axis=1)

    def recovered_divergence(self):
        r"""Dof vector of the L2 projection of :math:`\nabla\cdot d` onto the scalar
        space (continuous, same order): the field whose gradient is the dipole density
        :math:`\mathcal P = \nabla(\nabla\cdot d)` used by :meth:`dipole_flux`."""
        if self._divergence_dofs is None:
            b = self.basis
            du = b.interpolate(self.u[0]).grad
            dv = b.interpolate(self.u[1]).grad
            div = du[0] + dv[1]  # (nel, nq)
            vals = np.stack([np.broadcast_to(np.asarray(b.basis[i][0]), b.dx.shape)
                             for i in range(b.Nbfun)], axis=1)
            loc = np.einsum("eiq,eq->ei", vals, div * b.dx)
            rhs = np.zeros(b.N)
            np.add.at(rhs, b.element_dofs.T, loc)
            self._divergence_dofs = spla.splu(mass(b).tocsc(),
                                              permc_spec="MMD_AT_PLUS_A").solve(rhs)
        return self._divergence_dofs

    def dipole_flux(self, r, n_theta=None, centre=(0.0, 0.0)):
        r"""Dipole flux :math:`\oint_{|x-c|=r}\nabla(\nabla\cdot d)\cdot n\,dl` from the
        recovered divergence (:meth:`recovered_divergence`) [dimensionless].

        For P1 the recovered divergence is only piecewise linear and the flux is
        O(1)-inaccurate; use P2 or P3 for dipoles.
        """
        r, n, x, ct, st = self._circle(r, n_theta, centre)
        g = self.recovered_divergence()
        _, Px, Py = self.probe(x)
        flux = (Px @ g) * ct + (Py @ g) * st
        return 2 * np.pi * r * flux.reshape(len(r), n).mean(axis=1)

    def displacement_flux(self, r, n_theta=None, centre=(0.0, 0.0)):
        r""":math:`\oint d\cdot n\,dl = 2\pi r\,\langle d\cdot\hat r\rangle` [length²]."""
        return 2 * np.pi * np.atleast_1d(r) * self.angular_average(r, "radial", n_theta,
                                                                   centre)

    # ------------------------------------------------------------------ errors
    def errors(self, exact, exact_grad=None, intorder=None, per_cell=False):
        r"""Absolute and relative L2 (and H1-seminorm) errors against a field.

        Parameters
        ----------
        exact : callable
            ``x (2, ...) -> d (2, ...)``.
        exact_grad : callable, optional
            ``x -> ∂_j d_i`` of shape (2, 2, ...).
        intorder : int or "solve"
            Quadrature degree (default ``2 order + 4``); ``"solve"`` reuses the
            solve's basis (degree ``2 order``, no new basis: cheaper, and measured
            to underestimate the L2 error by up to 10 %).
        per_cell : bool
            Also return ``l2_cells``, the squared L2 error of each cell.

        Returns
        -------
        dict
            ``l2``, ``l2_rel`` and, with ``exact_grad``, ``h1``, ``h1_rel``.
        """
        if intorder == "solve":
            b = self.basis
        else:
            b = Basis(self.mesh, self.basis.elem, mapping=self.basis.mapping,
                      intorder=2 * self.order + 4 if intorder is None else intorder)
        x = b.mapping.F(b.X)  # (2, nel, nq)
        du = b.interpolate(self.u[0])
        dv = b.interpolate(self.u[1])
        ex = exact(x)
        e2 = (np.asarray(du) - ex[0]) ** 2 + (np.asarray(dv) - ex[1]) ** 2
        out = {"l2": float(np.sqrt(np.sum(e2 * b.dx)))}
        if per_cell:
            out["l2_cells"] = np.sum(e2 * b.dx, axis=1)
        out["l2_rel"] = out["l2"] / float(np.sqrt(np.sum((ex[0] ** 2 + ex[1] ** 2) * b.dx)))
        if exact_grad is not None:
            g = exact_grad(x)
            eg = ((du.grad[0] - g[0, 0]) ** 2 + (du.grad[1] - g[0, 1]) ** 2
                  + (dv.grad[0] - g[1, 0]) ** 2 + (dv.grad[1] - g[1, 1]) ** 2)
            out["h1"] = float(np.sqrt(np.sum(eg * b.dx)))
            out["h1_rel"] = out["h1"] / float(np.sqrt(np.sum(
                (g[0, 0] ** 2 + g[0, 1] ** 2 + g[1, 0] ** 2 + g[1, 1] ** 2) * b.dx)))
        return out

    def l2_error(self, exact, points=None):
        r"""Relative L2 error against ``exact`` from the field's *values* only:
        :math:`u_h(x_q) = \sum_i u_i \hat\phi_i(X_q)` (Lagrange values need no
        mapping), on a tensor/simplex Gauss rule with ``points`` per direction
        (default ``order + 3``, exact for polynomials of degree ``2 order + 5``) --
        no second basis is built, so it costs one small matrix product per
        component.  The error check of :func:`screening.scene.core.solve` (fem2d on the
        polar quadrilaterals)."""
        from skfem.quadrature import get_quadrature

        b = self.basis
        deg = 2 * (self.order + 3 if points is None else int(points)) - 1
        X, W = get_quadrature(b.elem.refdom, deg)
        phi = np.array([np.asarray(b.elem.lbasis(X, i)[0]) for i in range(b.Nbfun)])
        dofs = b.element_dofs  # (nb, nel)
        uh = [self.u[a][dofs].T @ phi for a in range(2)]  # (nel, nq)
        x = b.mapping.F(X)
        dx = np.abs(b.mapping.detDF(X)) * W[None, :]
        ex = exact(x)
        e2 = np.sum(((uh[0] - ex[0]) ** 2 + (uh[1] - ex[1]) ** 2) * dx)
        n2 = np.sum((ex[0] ** 2 + ex[1] ** 2) * dx)
        return float(np.sqrt(e2 / n2))

    def l2_norm(self):
        """L2 norm of the field [length²]."""
        b = self.basis
        du, dv = b.interpolate(self.u[0]), b.interpolate(self.u[1])
        return float(np.sqrt(np.sum((np.asarray(du) ** 2 + np.asarray(dv) ** 2) * b.dx)))

    # ------------------------------------------------------------------ export
    def export(self, path):
        """Write the field for ParaView: ``.vtu`` or ``.xdmf`` (XML, no HDF5).

        Each cell is split into ``order²`` straight sub-triangles through the points of
        its order-``p`` reference lattice mapped by the (curved) geometry, so curved
        cells and P2/P3 fields are shown at their nodes.  Point data ``d`` (vector,
        with a zero z component) and ``div_d``.
        """
        import meshio

        path = Path(path)
        if path.suffix not in (".vtu", ".xdmf"):
            raise ParameterError("path", f"must end in .vtu or .xdmf, got {path.name!r}")
        p = self.order
        if isinstance(self.basis.elem, ElementQuadGLL):
            return self._export_quads(path, p, meshio)
        lat = [(i, j) for j in range(p + 1) for i in range(p + 1 - j)]
        index = {ij: k for k, ij in enumerate(lat)}
        Xref = np.array(lat, dtype=float).T / p  # (2, nlat)
        subtri = []
        for j in range(p):
            for i in range(p - j):
                subtri.append((index[i, j], index[i + 1, j], index[i, j + 1]))
                if i + j + 1 < p:
                    subtri.append((index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]))
        subtri = np.array(subtri)
        b = Basis(self.mesh, self.basis.elem, quadrature=(Xref, np.ones(Xref.shape[1])))
        return self._write_lattice(path, b, Xref, subtri, "triangle", meshio)

    def _export_quads(self, path, p, meshio):
        """:meth:`export` for Q_p cells: ``p x p`` straight sub-quadrilaterals
        through a uniform lattice mapped by the exact polar map."""
        g = np.arange(p + 1) / p
        Xref = np.array(np.meshgrid(g, g, indexing="ij")).reshape(2, -1)  # k = a (p+1) + b
        k = (np.arange(p)[:, None] * (p + 1) + np.arange(p)[None, :]).ravel()
        sub = np.stack([k, k + p + 1, k + p + 2, k + 1], axis=1)
        b = Basis(self.mesh, self.basis.elem, mapping=self.basis.mapping,
                  quadrature=(Xref, np.ones(Xref.shape[1])))
        return self._write_lattice(path, b, Xref, sub, "quad", meshio)

    def _write_lattice(self, path, b, Xref, sub, cell_type, meshio):
        """Write d and div d at the reference lattice ``Xref`` of every cell (basis
        ``b`` evaluates there), cut into the sub-cells ``sub`` (local lattice indices)."""
        x = b.mapping.F(Xref)  # (2, nel, nlat)
        du, dv = b.interpolate(self.u[0]), b.interpolate(self.u[1])
        nel, nlat = x.shape[1], x.shape[2]
        pts = np.vstack([x[0].ravel(), x[1].ravel(), np.zeros(nel * nlat)]).T
        d = np.vstack([np.asarray(du).ravel(), np.asarray(dv).ravel(),
                       np.zeros(nel * nlat)]).T
        div = (du.grad[0] + dv.grad[1]).ravel()
        cells = (np.arange(nel)[:, None, None] * nlat + sub[None]).reshape(-1, sub.shape[1])
        mio = meshio.Mesh(pts, [(cell_type, cells)], point_data={"d": d, "div_d": div})
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".xdmf":
            mio.write(path, file_format="xdmf", data_format="XML")
        else:
            mio.write(path)
        return path
