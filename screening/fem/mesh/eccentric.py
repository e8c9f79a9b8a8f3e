r"""Eccentric annuli: the polar quadrilaterals of a concentric image annulus, carried
onto two non-concentric circles by a Möbius map (bipolar coordinates).

The wall :math:`|z| = R` and the hole :math:`|z - a| = r` (``a`` real,
:math:`|a| + r < R`) become the concentric circles :math:`|w| = 1` and
:math:`|w| = \rho` under the disk automorphism

.. math::  w = \frac{z/R - \beta}{1 - \beta z/R}, \qquad
           z = R\,\frac{w + \beta}{1 + \beta w},

with :math:`\beta` the point inside the hole that is symmetric (inverse) with respect
to both circles: :math:`c\beta^2 - (1 + c^2 - s^2)\beta + c = 0`, :math:`c = a/R`,
:math:`s = r/R`, the root of modulus < 1, :math:`\beta = 2c/(B + \sqrt{B^2 - 4c^2})`,
:math:`B = 1 + c^2 - s^2`; then :math:`\rho = |(c + s - \beta)/(1 - \beta(c + s))|`.
Every cell of :func:`eccentric_quads` is the polar cell of the image annulus composed
with the inverse map, so the geometry is exact at any element order and the
Jacobian is analytic (:class:`MappingMobius`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError, require_annulus, require_finite
from screening.fem.mesh.layout import polar_quad_dofs
from screening.fem.mesh.quads import PolarQuadMesh, node_quads, polar_quads

__all__ = ["MobiusMap", "MappingMobius", "EccentricQuadMesh", "eccentric_quads", "eccentric_grid",
           "eccentric_dofs"]


@dataclass(frozen=True)
class MobiusMap:
    r"""The Möbius map of the module docstring: wall radius ``r_out`` [length], the
    real pole ``beta`` (dimensionless, :math:`|\beta| < 1`) and the image hole
    radius ``rho`` (the image annulus is :math:`\rho < |w| < 1`)."""

    r_out: float
    beta: float
    rho: float

    @classmethod
    def from_circles(cls, r_in, r_out, offset):
        """The map of the hole (radius ``r_in``, centre (``offset``, 0)) inside the
        wall (radius ``r_out``, centre 0) [length]."""
        r_in, r_out = require_annulus(r_in, r_out)
        offset = require_finite("offset", offset)
        if abs(offset) + r_in >= r_out:
            raise ParameterError("offset", "the hole must lie inside the wall: "
                                           f"|offset| + r_in < r_out, got {offset!r}")
        c, s = offset / r_out, r_in / r_out
        B = 1.0 + c * c - s * s
        # the small root of c b^2 - B b + c = 0 in the cancellation-free form
        beta = 2.0 * c / (B + math.sqrt((B - 2 * c) * (B + 2 * c)))
        rho = abs((c + s - beta) / (1.0 - beta * (c + s)))
        return cls(r_out, beta, rho)

    def to_image(self, x):
        """Image points ``w`` (2, ...) of physical points ``x`` (2, ...) [length]."""
        z = (x[0] + 1j * x[1]) / self.r_out
        w = (z - self.beta) / (1.0 - self.beta * z)
        return np.array([w.real, w.imag])

    def from_image(self, w):
        """Physical points [length] of image points ``w`` (2, ...)."""
        wc = w[0] + 1j * w[1]
        z = self.r_out * (wc + self.beta) / (1.0 + self.beta * wc)
        return np.array([z.real, z.imag])

    def derivative(self, w):
        r"""Complex :math:`dz/dw = R (1 - \beta^2)/(1 + \beta w)^2` [length] at image
        points ``w`` (2, ...)."""
        wc = w[0] + 1j * w[1]
        return self.r_out * (1.0 - self.beta**2) / (1.0 + self.beta * wc) ** 2

    def stretch(self):
        """(min, max) of :math:`|dz/dw|` over the image annulus [length]: on
        :math:`|w| = 1` at w = ±1."""
        b = abs(self.beta)
        return self.r_out * (1 - b) / (1 + b), self.r_out * (1 + b) / (1 - b)


class MappingMobius:
    r"""The exact cell maps of :func:`eccentric_quads` (a scikit-fem mapping): the
    polar map of the image cell (:class:`~screening.fem.mesh.quads.MappingPolar`)
    followed by :math:`z(w)` of a :class:`MobiusMap`.  The Jacobian is the product
    of the polar one and the conformal :math:`\begin{pmatrix}\Re f' & -\Im f'\\
    \Im f' & \Re f'\end{pmatrix}`, :math:`f' = dz/dw`."""

    def __init__(self, polar, mobius):
        self.polar, self.mobius = polar, mobius
        self._inv = None  # (X, invDF) of the last whole-mesh call

    def _cached_inv(self, X):
        c = self._inv
        return c[1] if c is not None and c[0].shape == X.shape and np.array_equal(c[0], X) \
            else None

    def F(self, X, tind=None):
        return self.mobius.from_image(self.polar.F(X, tind))

    def _conformal(self, X, tind):
        d = self.mobius.derivative(self.polar.F(X, tind))
        return d.real, d.imag

    def DF(self, X, tind=None):
        a, b = self._conformal(X, tind)
        P = self.polar.DF(X, tind)
        return np.array([[a * P[0, 0] - b * P[1, 0], a * P[0, 1] - b * P[1, 1]],
                         [b * P[0, 0] + a * P[1, 0], b * P[0, 1] + a * P[1, 1]]])

    def detDF(self, X, tind=None):
        a, b = self._conformal(X, tind)
        return (a * a + b * b) * self.polar.detDF(X, tind)

    def invDF(self, X, tind=None):
        # CellBasis asks for invDF once per basis function: keep the last one
        hit = self._cached_inv(X) if tind is None else None
        if hit is not None:
            return hit
        a, b = self._conformal(X, tind)
        n = a * a + b * b
        Q = self.polar.invDF(X, tind)
        # inverse of the conformal part: [[a, b], [-b, a]] / |f'|^2, applied on the right
        out = np.array([[(Q[0, 0] * a - Q[0, 1] * b) / n, (Q[0, 0] * b + Q[0, 1] * a) / n],
                        [(Q[1, 0] * a - Q[1, 1] * b) / n, (Q[1, 0] * b + Q[1, 1] * a) / n]])
        if tind is None:
            self._inv = (np.array(X), out)
        return out

    def invF(self, x, tind=None):
        """Reference coordinates of physical points ``x`` (2, ncells, n) in the cells."""
        return self.polar.invF(self.mobius.to_image(x), tind)


@dataclass(repr=False)
class EccentricQuadMesh(PolarQuadMesh):
    """A :class:`~screening.fem.mesh.quads.PolarQuadMesh` whose ``polar_map`` is a
    :class:`MappingMobius` and whose ``polar_layout`` describes the *image* grid
    (radii ``rho .. 1``); ``mobius`` maps physical points onto it."""

    mobius: MobiusMap | None = None


def eccentric_quads(r_in, r_out, offset, n_theta, step, h_max=None):
    r"""Polar quadrilaterals of the eccentric annulus (module docstring).

    Parameters
    ----------
    r_in, r_out, offset : float
        Hole radius, wall radius, x of the hole centre [length].
    n_theta : int
        Angles of the image grid (uniform in :math:`\arg w`).
    step : float
        Log-step of the geometric image layers (dimensionless).
    h_max : float, optional
        Radial size cap of the image layers (units of the image, where the wall
        radius is 1).

    Returns
    -------
    EccentricQuadMesh
        Boundaries ``inner`` (the hole) and ``outer`` (the wall); nodes exactly on
        both circles.
    """
    mob = MobiusMap.from_circles(r_in, r_out, offset)
    return _onto(polar_quads(mob.rho, 1.0, n_theta, step, h_max), mob)


def eccentric_grid(r_in, r_out, offset, radii, angles):
    """:func:`eccentric_quads` on given image nodes: ``radii`` from ``rho`` to 1 and
    ``angles`` in [0, 2 pi) of the image annulus (dimensionless; e.g. the graded
    ones of :class:`screening.fem.mesh.grading.ImageGrading`), the geometry exact
    as well (:func:`screening.fem.mesh.quads.node_quads`)."""
    mob = MobiusMap.from_circles(r_in, r_out, offset)
    radii = np.asarray(radii, dtype=float)
    if len(radii) < 2 or abs(radii[0] - mob.rho) > 1e-12 or abs(radii[-1] - 1.0) > 1e-12:
        raise ParameterError("radii", f"must run from the image hole radius {mob.rho!r} to 1")
    return _onto(node_quads(radii, angles), mob)


def _onto(img, mob):
    """The image grid ``img`` carried onto the physical plane by ``mob``."""
    return EccentricQuadMesh(mob.from_image(img.doflocs), img.t,
                             _boundaries=dict(img.boundaries),
                             polar_map=MappingMobius(img.polar_map, mob),
                             polar_layout=img.polar_layout, mobius=mob)


def eccentric_dofs(r_in, r_out, offset, n_theta, step, order, h_max=None):
    """Vector dofs (free and fixed) of a Q``order`` field on :func:`eccentric_quads`."""
    mob = MobiusMap.from_circles(r_in, r_out, offset)
    return polar_quad_dofs(mob.rho, 1.0, n_theta, step, order, h_max)

