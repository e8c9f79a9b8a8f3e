r"""Layouts of the log-polar grids, and their sizes without building them.

Radial node layers are geometric, :math:`r_k = r_{in} e^{k\,s}`, up to the radius
:math:`r_c` where the radial size :math:`s r` would pass ``h_max``, then uniform; the
structured triangle annulus and the polar quadrilaterals share this rule
(:func:`radial_layers`) and differ in how the angles and the step are chosen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError, require_positive

__all__ = ["PolarLayout", "structured_layout", "radial_layers", "structured_dofs",
           "quad_layout", "polar_quad_dofs"]


@dataclass(frozen=True)
class PolarLayout:
    """How a log-polar grid is laid out (:func:`screening.fem.mesh.annulus`,
    structured, and :func:`screening.fem.mesh.polar_quads`): radii
    ``r_in * exp(phi * step)`` for ``phi <= n_g`` then ``r_c + (phi - n_g) du``, and
    ``n_theta`` angles; ``param`` is (phi, theta) of every vertex.  Cell
    ``i * n_theta + j`` (+ ``n_r * n_theta`` for the second triangle) covers
    ``i <= phi <= i + 1``, ``j <= theta n_theta / 2 pi <= j + 1``.  A grid on given
    nodes (:func:`screening.fem.mesh.quads.node_quads`) has ``radii`` (n_r + 1) and
    ``angles`` (n_theta): layer ``i`` spans ``radii[i:i + 2]``, angle ``j`` starts
    at ``angles[j]``, and the arithmetic above does not apply."""

    r_in: float
    r_out: float
    n_theta: int
    n_g: int
    step: float
    r_c: float
    n_u: int
    du: float
    param: np.ndarray
    radii: np.ndarray | None = None
    angles: np.ndarray | None = None

    @property
    def n_r(self):
        return max(1, self.n_g + self.n_u)


def structured_layout(r_in, r_out, h, aspect=1.0, h_max=None):
    """(n_theta, n_g, step, r_c, n_u, du) of the structured triangle grid
    (:func:`screening.fem.mesh.annulus`)."""
    n_t = max(8, math.ceil(2 * math.pi * r_in / h))
    step = aspect * 2 * math.pi / n_t  # radial step in log r
    # radial size min(step r, h_max)
    return (n_t, *radial_layers(r_in, r_out, step, h_max))


def radial_layers(r_in, r_out, step, h_max):
    """(n_g, step, r_c, n_u, du): geometric layers of log-step ``step`` up to r_c, then
    uniform ones of size ≤ h_max, with r_c on a node layer so that no cell straddles
    the kink of the radius map."""
    r_c = r_out if h_max is None else min(r_out, max(r_in, h_max / step))
    n_g = math.ceil(math.log(r_c / r_in) / step - 1e-9) if r_c > r_in else 0
    if n_g:
        step = math.log(r_c / r_in) / n_g
    n_u = math.ceil((r_out - r_c) / h_max - 1e-9) if r_c < r_out else 0
    du = (r_out - r_c) / n_u if n_u else 0.0
    return n_g, step, r_c, n_u, du


def structured_dofs(r_in, r_out, h, order, aspect=1.0, h_max=None):
    """Number of vector dofs (free and fixed) of a P``order`` field on
    ``annulus(..., generator="structured")``, without building it."""
    n_t, n_g, _, _, n_u, _ = structured_layout(r_in, r_out, h, aspect, h_max)
    n_r = max(1, n_g + n_u)
    return 2 * (order * n_r + 1) * order * n_t


def quad_layout(r_in, r_out, n_theta, step, h_max):
    """(n_theta, n_g, step, r_c, n_u, du) of :func:`screening.fem.mesh.polar_quads`."""
    n_theta = int(n_theta)
    if n_theta < 3:
        raise ParameterError("n_theta", f"must be >= 3, got {n_theta}")
    step = require_positive("step", step)
    if h_max is not None:
        h_max = require_positive("h_max", h_max)
    return (n_theta, *radial_layers(r_in, r_out, step, h_max))


def polar_quad_dofs(r_in, r_out, n_theta, step, order, h_max=None):
    """Vector dofs (free and fixed) of a Q``order`` field on :func:`polar_quads`,
    without building it."""
    n_t, n_g, _, _, n_u, _ = quad_layout(r_in, r_out, n_theta, step, h_max)
    return 2 * (order * (n_g + n_u) + 1) * order * n_t
