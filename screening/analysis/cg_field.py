r"""Coarse-grained displacement fields on a finite-element mesh.

Particle displacements become a 2D field at arbitrary target points (the FE degrees of
freedom), either by a normalised, boundary-aware Gaussian kernel average
(:func:`kernel_average`) or by a smoothed least-squares projection onto a
finite-element space (:func:`projection`); :func:`onto_mesh` does either on a mesh such
as :func:`cg_mesh` and returns the field as an FE solution.

Both methods reproduce an affine displacement exactly and conserve the mean
displacement in the sense used throughout: the mean of the coarse-grained field over the
particle positions equals the mean particle displacement.  The angular profiles are in
:mod:`screening.analysis.coarse`.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from dataclasses import dataclass, fields

from screening.analysis.coarse import points
from screening.errors import ParameterError, require_positive

__all__ = ["kernel_average", "projection", "MeshFieldInfo", "onto_mesh", "cg_mesh"]


@dataclass(frozen=True)
class MeshFieldInfo:
    """How :func:`onto_mesh` made a field: the method, its kernel width [length] or
    projection weight α (the other None), and the vector dofs of the space."""

    method: str
    width: float | None = None
    alpha: float | None = None
    dofs: int = 0

    def to_dict(self) -> dict:
        """``method``, ``width`` or ``alpha``, ``dofs`` (the keys of ``screening cg --json``)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}


def _local_linear_weights(targets, points, width, radius=3.5):
    """Sparse matrix W (targets × points) of local-linear Gaussian-kernel regression:
    W @ v is the intercept of the kernel-weighted affine fit of v about each target,
    so rows sum to 1 and W @ x_i = target exactly (affine exactness)."""
    tree = cKDTree(points)
    lists = tree.query_ball_point(targets, radius * width)
    rows = np.repeat(np.arange(len(targets)), [len(l) for l in lists])
    cols = np.concatenate([np.asarray(l, dtype=int) for l in lists]) if len(rows) else \
        np.zeros(0, int)
    dx = points[cols] - targets[rows]
    k = np.exp(-0.5 * np.sum(dx * dx, axis=1) / width**2)
    nt = len(targets)
    s0 = np.bincount(rows, k, minlength=nt)
    s1 = np.stack([np.bincount(rows, k * dx[:, j], minlength=nt) for j in range(2)], 1)
    s2 = np.empty((nt, 2, 2))
    for a in range(2):
        for b in range(2):
            s2[:, a, b] = np.bincount(rows, k * dx[:, a] * dx[:, b], minlength=nt)
    # Intercept of the weighted LS fit: a = (T0 - S1ᵀ S2⁻¹ T1) / (S0 - S1ᵀ S2⁻¹ S1).
    det = s2[:, 0, 0] * s2[:, 1, 1] - s2[:, 0, 1] ** 2
    ok = (s0 > 0) & (det > 1e-12 * np.maximum(s0, 1e-300) ** 2 * width**4)
    if not np.all(ok):
        raise ParameterError("width", f"too small: {np.count_nonzero(~ok)} target points have "
                                      "too few particles within 3.5 widths for an affine fit")
    inv = np.empty_like(s2)
    inv[:, 0, 0], inv[:, 1, 1] = s2[:, 1, 1] / det, s2[:, 0, 0] / det
    inv[:, 0, 1] = inv[:, 1, 0] = -s2[:, 0, 1] / det
    c = np.einsum("nab,nb->na", inv, s1)  # S2⁻¹ S1
    denom = s0 - np.sum(s1 * c, axis=1)
    w = k * (1.0 - np.sum(dx * c[rows], axis=1)) / denom[rows]
    return sparse.csr_matrix((w, (rows, cols)), shape=(nt, len(points)))


def _conserve_mean(field_at_particles, values):
    """Constant shift making the mean over particles of the field equal the data mean
    (zero for affine data, which the smoothers reproduce exactly)."""
    return np.mean(values, axis=0) - np.mean(field_at_particles, axis=0)


def kernel_average(x, d, targets, width, conserve=True):
    r"""Normalised, boundary-aware Gaussian kernel average at ``targets``.

    At each target :math:`y` the field is the intercept :math:`a` of the local affine
    fit minimising :math:`\sum_i K(x_i - y)\,|d_i - a - B(x_i - y)|^2` with
    :math:`K(u) = e^{-|u|^2/(2w^2)}` truncated at 3.5 w (local-linear regression: the
    Nadaraya–Watson average with the first-order bias removed, which near a boundary,
    where the neighbourhood is one-sided, is what makes it boundary-aware).  A global
    constant then makes the mean over the particles equal the mean displacement.

    Parameters
    ----------
    x : (N, 2) array
        Particle positions [length].
    d : (N,) or (N, k) array
        Values to coarse-grain (e.g. displacements, k = 2) [length].
    targets : (M, 2) array
        Where to evaluate (FE degree-of-freedom locations) [length].
    width : float
        Kernel width w [length], > 0.
    conserve : bool
        Apply the mean-conserving constant (costs a second smoothing at the particles).

    Returns
    -------
    (M,) or (M, k) array
        The coarse-grained field at the targets.
    """
    x, targets = points("x", x), points("targets", targets)
    width = require_positive("width", width)
    d = np.asarray(d, dtype=float)
    if d.shape[0] != x.shape[0]:
        raise ParameterError("d", f"must have one row per particle ({x.shape[0]}), got "
                                  f"{d.shape[0]}")
    field = _local_linear_weights(targets, x, width) @ d
    if conserve:
        field = field + _conserve_mean(_local_linear_weights(x, x, width) @ d, d)
    return field


def _gcv(fit, P, d):
    """(α, u) of the smallest generalised cross-validation score over a log grid of α,
    the trace of the hat matrix by Hutchinson's method (8 fixed ±1 probes)."""
    rng = np.random.default_rng(0)
    z = rng.choice([-1.0, 1.0], size=(P.shape[0], 8))
    best = None
    for alpha in np.logspace(-6, 2, 17):
        lu, u = fit(alpha)
        resid = P @ u - d
        trace = np.mean(np.sum(z * (P @ lu.solve(P.T @ z)), axis=0))
        gcv = P.shape[0] * np.sum(resid**2) / max(P.shape[0] - trace, 1.0) ** 2
        if best is None or gcv < best[0]:
            best = (gcv, alpha, u)
    return best[1], best[2]


def projection(x, d, evaluation, stiffness, mass_diagonal, interior, smoothing="gcv"):
    r"""Smoothed least-squares projection of particle values onto a finite-element space.

    Minimises :math:`\|P u - d\|^2 + \alpha\, \|L u\|^2` over FE coefficient vectors u,
    where P (N × n) evaluates the FE basis at the particle positions and
    :math:`L = D^{-1/2} K` restricted to interior nodes is a discrete Laplacian (K the
    stiffness matrix, D a lumped mass).  K annihilates affine fields at interior nodes
    and constants everywhere, so an affine displacement is reproduced exactly and the
    mean over the particles is conserved (sum the normal equations against the
    partition of unity).  The weight α is chosen by generalised cross-validation
    (minimum of :math:`n\,\|Pu-d\|^2 / (n - \operatorname{tr} H)^2` over a log grid,
    with the trace of the hat matrix H estimated by Hutchinson's method), or given.

    Parameters
    ----------
    x : (N, 2) array
        Particle positions (only for validation of sizes) [length].
    d : (N,) or (N, k) array
        Values to project.
    evaluation : sparse (N, n) matrix
        FE basis evaluated at the particles.
    stiffness : sparse (n, n) matrix
        Scalar stiffness matrix K (Laplacian) of the FE space.
    mass_diagonal : (n,) array
        Lumped mass (positive; e.g. HRZ).
    interior : (n,) bool array
        Interior degrees of freedom (rows of K that annihilate affine fields).
    smoothing : "gcv" or float
        α, or ``"gcv"``.

    Returns
    -------
    coefficients : (n,) or (n, k) array
    alpha : float
        The smoothing weight used.
    """
    from scipy.sparse.linalg import splu

    x = points("x", x)
    d = np.asarray(d, dtype=float)
    P = sparse.csr_matrix(evaluation)
    if P.shape[0] != x.shape[0] or d.shape[0] != x.shape[0]:
        raise ParameterError("evaluation", "must have one row per particle")
    n = P.shape[1]
    Dm = sparse.diags(1.0 / np.sqrt(np.asarray(mass_diagonal, dtype=float)))
    L = (Dm @ sparse.csr_matrix(stiffness))[np.asarray(interior, dtype=bool)]
    PtP, R = (P.T @ P).tocsc(), (L.T @ L).tocsc()
    # Scale α to the ratio of the two operators so that the grid is problem-independent.
    scale = PtP.diagonal().mean() / max(R.diagonal().mean(), 1e-300)
    rhs = P.T @ d

    def fit(alpha):
        lu = splu((PtP + alpha * scale * R).tocsc())
        return lu, lu.solve(rhs)

    if smoothing == "gcv":
        alpha, u = _gcv(fit, P, d)
    else:
        alpha = float(smoothing)
        if not alpha >= 0:
            raise ParameterError("smoothing", f"must be 'gcv' or a number >= 0, got {smoothing!r}")
        _, u = fit(alpha)
    if n == 0:
        raise ParameterError("evaluation", "the FE space has no degrees of freedom")
    return u, float(alpha * scale)


def onto_mesh(x, d, mesh, order=2, method="kernel", width=3.0, smoothing="gcv"):
    r"""Coarse-grain particle displacements onto a finite-element space.

    Parameters
    ----------
    x : (N, 2) array
        Particle reference positions [length].
    d : (N, 2) array
        Displacements [length].
    mesh : skfem mesh
        E.g. :func:`screening.fem.mesh.annulus` (curved, boundaries ``inner``/``outer``).
    order : {1, 2, 3}
        Lagrange order of the FE space.
    method : {"kernel", "projection"}
        :func:`kernel_average` at the degree-of-freedom locations (then interpolated),
        or the smoothed least-squares :func:`projection`.
    width : float
        Kernel width w [length] (kernel method).
    smoothing : "gcv" or float
        Projection weight α (projection method).

    Returns
    -------
    solution : screening.fem.solver.Solution
        The coarse-grained field (evaluate, average on circles, export to .vtu).
    info : MeshFieldInfo
    """
    from skfem import asm
    from skfem.models.poisson import laplace, mass

    from screening.continuum.material import Material
    from screening.fem.elements import basis
    from screening.fem.solution import Solution
    from screening.fem.locator import PointLocator

    x, d = points("x", x), points("d", d)
    if method not in ("kernel", "projection"):
        raise ParameterError("method", f"must be kernel or projection, got {method!r}")
    b = basis(mesh, order)
    probe = PointLocator(mesh, b).probe(x.T)[0]
    P, outside = probe.m, np.isnan(probe.nanrows)
    if np.any(outside):
        raise ParameterError("x", f"{np.count_nonzero(outside)} particles lie outside "
                                  "the mesh")
    if method == "kernel":
        u = kernel_average(x, d, b.doflocs.T, width, conserve=False)
        # Conserve the mean for the interpolated field itself (constants are in the space).
        u = (u + _conserve_mean(P @ u, d)).T
        info = MeshFieldInfo("kernel", width=float(width), dofs=int(2 * b.N))
    else:
        K = asm(laplace, b)
        M = asm(mass, b)
        interior = np.ones(b.N, dtype=bool)
        interior[b.get_dofs().all()] = False
        # HRZ lumping (diagonal scaled to the total area): row sums vanish at P2 vertices.
        lumped = M.diagonal() * (M.sum() / M.diagonal().sum())
        u, alpha = projection(x, d, P, K, lumped, interior, smoothing)
        u = u.T
        info = MeshFieldInfo("projection", alpha=alpha, dofs=int(2 * b.N))
    return Solution(mesh, b, u, Material()), info


def cg_mesh(r_in, r_out, h=4.0):
    """Curved P2-ready annulus mesh for coarse-grained fields: uniform size ``h``
    [length], refined near a small inner circle to keep >= 10 edges on it."""
    from screening.fem.mesh import annulus

    h = require_positive("h", h)
    return annulus(r_in, r_out, h=min(h, 2 * np.pi * r_in / 10), geometry=2, grading=0.0,
                   generator="gmsh")
