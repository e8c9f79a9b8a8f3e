r"""The collocation operator of the graded radial problem in flux form (module
docstring of :mod:`screening.continuum.radial`), its Dirichlet rows and the resonance
amplification of the graded Γ."""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError
from screening.continuum.chebyshev import chebyshev

__all__ = ["body_force_values", "graded_operator", "dirichlet", "graded_amplification"]


def body_force_values(body_force, r):
    """b(r) [force/area] at radii ``r`` (0 without a body force), checked finite."""
    if body_force is None:
        return 0.0
    b = np.asarray(body_force(r), dtype=float)
    if b.shape != np.shape(r):
        b = np.broadcast_to(b, np.shape(r))
    if not np.all(np.isfinite(b)):
        raise ParameterError("body_force", "must be finite on [r_in, r_out]")
    return b


def graded_operator(n, a, b, variable, material, load, body_force):
    """Collocation matrix and right-hand side of the graded flux form (module
    docstring) at n+1 Chebyshev points of [a, b], rows scaled by r^2/M (log) or 1/M
    (linear), M = lam + 2 mu (mu for rotation); Dirichlet rows not yet set.

    Returns (s, r, D, L0, W, rhs, T): the nodes, radii and differentiation matrix,
    the elastic operator L0 and the diagonal W of the Gamma part (the operator is
    L0 + diag(W)), and T, the matrix giving the nodal sigma_rr (or sigma_rtheta)
    from f, times r in the log variable."""
    x, D = chebyshev(n)
    s = 0.5 * (a + b) + 0.5 * (b - a) * x
    D = D * (2.0 / (b - a))
    r = np.exp(s) if variable == "log" else s
    lam, mu, gam = material.values(r)
    bf = body_force_values(body_force, r)
    I = np.eye(n + 1)
    if variable == "log":
        # s = ln r: r q' = q_s, r f' = f_s; multiplied by r^2
        if load == "rotation":
            T = mu[:, None] * (D - I)  # r tau
            L0 = D @ T + T
        else:
            Q = (lam + 2 * mu)[:, None] * D + np.diag(lam)  # r sigma_rr
            L0 = D @ Q - lam[:, None] * D - np.diag(lam + 2 * mu)
            T = Q
        W = gam * r**2
        rhs = -bf * r**2
    else:
        Ri = np.diag(1.0 / r)
        if load == "rotation":
            T = mu[:, None] * (D - Ri)  # tau
            L0 = D @ T + 2 * Ri @ T
        else:
            T = (lam + 2 * mu)[:, None] * D + np.diag(lam / r)  # sigma_rr
            L0 = D @ T + (2 * mu / r)[:, None] * (D - Ri)
        W = gam.copy()
        rhs = -bf * np.ones(n + 1)
    scale = 1.0 / (mu if load == "rotation" else lam + 2 * mu)
    L0 *= scale[:, None]
    W *= scale
    rhs = rhs * scale
    return s, r, D, L0, W, rhs, T


def dirichlet(L, rhs, d0):
    """Rows 0 (r_out: f = 0) and -1 (r_in: f = d0) of L, rhs become the data."""
    L[0, :] = 0.0
    L[0, 0] = 1.0
    L[-1, :] = 0.0
    L[-1, -1] = 1.0
    rhs = np.array(rhs, dtype=float)
    rhs[0], rhs[-1] = 0.0, d0
    return L, rhs


def graded_amplification(L0, W):
    r"""A = max(1, 1/min_n |1 - 1/t_n|) over the generalised eigenvalues t_n of
    L0 v = -t diag(W) v on the interior nodes (module docstring); inf on a
    resonance."""
    if not np.any(W > 0):
        return 1.0  # Gamma <= 0 only adds a positive term: no resonance
    from scipy.linalg import eigvals

    A0 = L0[1:-1, 1:-1]
    B = -np.diag(W[1:-1])
    with np.errstate(all="ignore"):
        t = eigvals(A0, B)
    t = t[np.isfinite(t) & (np.abs(t) > 0)]
    if not len(t):
        return 1.0
    dist = float(np.min(np.abs(1.0 - 1.0 / t)))
    return math.inf if dist == 0 else max(1.0, 1.0 / dist)
