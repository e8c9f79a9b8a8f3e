r"""Chebyshev–Lobatto collocation: the points, the differentiation matrix, and
barycentric interpolation between the points (stable for any degree)."""

from __future__ import annotations

import numpy as np

__all__ = ["chebyshev", "bary_weights", "barycentric"]


def chebyshev(n):
    """Chebyshev–Lobatto points on [-1, 1] (descending) and the differentiation
    matrix (Trefethen, *Spectral Methods in MATLAB*, with the negative-sum trick)."""
    k = np.arange(n + 1)
    x = np.cos(np.pi * k / n)
    c = np.where((k == 0) | (k == n), 2.0, 1.0) * (-1.0) ** k
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def bary_weights(n):
    """Barycentric weights of the n+1 Chebyshev–Lobatto points."""
    w = (-1.0) ** np.arange(n + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    return w


def barycentric(xn, w, values, x):
    """Interpolate nodal ``values`` (…, n+1) at points ``x`` (barycentric form 2)."""
    x = np.asarray(x, dtype=float)
    diff = x[..., None] - xn
    exact = diff == 0
    diff[exact] = 1.0
    q = w / diff
    out = (q @ values.T) / q.sum(axis=-1)[..., None] if values.ndim > 1 else \
        (q @ values) / q.sum(axis=-1)
    hit = exact.any(axis=-1)
    if hit.any():
        idx = np.argmax(exact, axis=-1)
        if values.ndim > 1:
            out[hit] = values[:, idx[hit]].T
        else:
            out[hit] = values[idx[hit]]
    return out
