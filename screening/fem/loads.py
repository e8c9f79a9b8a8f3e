r"""Dirichlet data on the inner circle and the exact axisymmetric fields they drive.

:func:`radial_load` and :func:`rotation_load` are the data :func:`screening.fem.solver.solve`
imposes on the boundary ``inner`` [length]; :func:`axisymmetric_field` turns a radial
profile (closed form or radial model) into the 2D field and gradient that the error
norms of :class:`screening.fem.solution.Solution` compare against.
"""

from __future__ import annotations

import numpy as np

from screening.errors import require_finite

__all__ = ["radial_load", "rotation_load", "axisymmetric_field"]


def radial_load(d0, centre=(0.0, 0.0)):
    r"""Inner datum :math:`d = d_0\hat r` [length] about ``centre`` (a callable
    x ↦ d(x))."""
    return _unit_vector_load(require_finite("d0", d0), centre, rotated=False)


def rotation_load(d0, centre=(0.0, 0.0)):
    r"""Inner datum :math:`d = d_0\hat\theta` [length] about ``centre``."""
    return _unit_vector_load(require_finite("d0", d0), centre, rotated=True)


def _unit_vector_load(d0, centre, rotated):
    """x ↦ d0 r̂(x) about ``centre``, or d0 θ̂(x) when ``rotated``."""
    cx, cy = centre

    def load(x):
        dx, dy = x[0] - cx, x[1] - cy
        r = np.hypot(dx, dy)
        if rotated:
            return d0 * np.vstack([-dy / r, dx / r])
        return d0 * np.vstack([dx / r, dy / r])

    return load


def axisymmetric_field(profile, load="radial", centre=(0.0, 0.0)):
    r"""Exact 2D field and gradient of an axisymmetric profile, for error norms.

    Parameters
    ----------
    profile : object
        With ``displacement(r)`` and ``derivative(r)`` (a
        :class:`screening.continuum.theory.RadialSolution` or
        :class:`screening.continuum.radial.RadialField`).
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
