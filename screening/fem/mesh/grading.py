r"""Graded image grids of eccentric annuli: node circles and rays of the Möbius image
annulus placed from the map's metric and an a priori length scale of the field.

A cell of the image grid at :math:`w = r e^{i\theta}` with angle :math:`\delta\theta`
and log-step :math:`\delta\ln r` has the physical sides :math:`|z'(w)|\,r\,\delta\theta`
and :math:`|z'(w)|\,r\,\delta\ln r` (the map is conformal, so a square image cell is
a square physical one).  The a priori model asks for physical sides
:math:`s\,L(x)`, with :math:`L` the length the field varies on (:class:`LengthScale`)
and :math:`s` the relative size, i.e. the image densities

.. math::  q(r, \theta) = \frac{|z'(w)|\, r}{L(z(w))},

in cells per radian and per unit of :math:`\ln r` at :math:`s = 1`.  A tensor grid
has one angular spacing per ray and one radial spacing per circle, so each takes the
largest density across the other direction: :math:`D_\theta(\theta) = \max_r q`,
:math:`D_r(\ln r) = \max_\theta q`, and the nodes equidistribute them
(:meth:`ImageGrading.nodes`).  On a concentric elastic scene :math:`q \equiv 1`: the
uniform log-polar grid of :func:`screening.fem.mesh.polar_quads`.  Off centre the
uniform grid has :math:`\max q / \min q \approx (1 + |\beta|)/(1 - |\beta|)` (its far
cells are that much coarser, relative to the field, than the ones in the gap); the
graded one spends its cells where :math:`q` is large.  The cell maps stay exact
(:func:`screening.fem.mesh.quads.node_quads`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LengthScale", "ImageGrading"]

# tabulation of the densities: enough that the equidistributed nodes move by far less
# than a cell when it is refined
_N_THETA_TAB, _N_R_TAB = 1441, 241


@dataclass(frozen=True)
class LengthScale:
    r"""The length [length] a screened field varies on at distance ``d`` from the hole
    centre: ``d`` (the :math:`1/r` part), capped by the screening length
    :math:`1/\kappa` (``kappa`` [1/length], None for an elastic field); for a
    decaying field (``decaying``, :math:`\kappa^2 < 0`) the cap grows with the decay
    of the amplitude, :math:`\kappa^{-1} e^{\kappa (d - r_{in})/(p + 1)}`, which
    equidistributes the error :math:`e^{-\kappa d} (h \kappa)^{p+1}` of an order
    ``order`` element (a boundary layer of width :math:`1/\kappa` at the hole)."""

    r_in: float
    kappa: float | None = None
    decaying: bool = False
    order: int = 4

    def __call__(self, d):
        d = np.asarray(d, dtype=float)
        if self.kappa is None:
            return d
        cap = np.full_like(d, 1.0 / self.kappa)
        if self.decaying:
            cap = cap * np.exp(np.minimum(self.kappa * (d - self.r_in) / (self.order + 1), 50.0))
        return np.minimum(d, cap)


@dataclass(frozen=True)
class ImageGrading:
    """The graded image grid of the eccentric annulus of ``mobius`` (a
    :class:`~screening.fem.mesh.eccentric.MobiusMap`) whose hole is centred at
    (``offset``, 0), for a field of length scale ``length`` (module docstring)."""

    mobius: object
    offset: float
    length: LengthScale

    def totals(self):
        r"""(:math:`\int D_\theta\,d\theta`, :math:`\int D_r\,d\ln r`): the angles and
        layers of the grid at relative size s = 1 (divide by s)."""
        t = _tables(self)
        return float(t[1][-1]), float(t[3][-1])

    def nodes(self, n_theta, n_r):
        """(image radii, rho..1, n_r + 1 of them; image angles in [0, 2 pi), n_theta of
        them, the first 0) equidistributing the densities."""
        th, cth, lr, clr = _tables(self)
        angles = np.interp(np.arange(n_theta) * cth[-1] / n_theta, cth, th)
        radii = np.exp(np.interp(np.arange(n_r + 1) * clr[-1] / n_r, clr, lr))
        radii[0], radii[-1] = self.mobius.rho, 1.0
        return radii, angles

    def densities(self, r, theta):
        """q (module docstring) at image points of modulus ``r`` and argument ``theta``
        (broadcast)."""
        w = np.array([r * np.cos(theta), r * np.sin(theta)])
        z = self.mobius.from_image(w)
        d = np.hypot(z[0] - self.offset, z[1])
        return np.abs(self.mobius.derivative(w)) * r / self.length(d)


@functools.cache
def _tables(grading):
    """(theta, cumulative D_theta, ln r, cumulative D_r) on the tabulation grid."""
    th = np.linspace(0.0, 2 * math.pi, _N_THETA_TAB)
    lr = np.linspace(math.log(grading.mobius.rho), 0.0, _N_R_TAB)
    q = grading.densities(np.exp(lr)[:, None], th[None, :])
    return th, _cumulative(q.max(axis=0), th), lr, _cumulative(q.max(axis=1), lr)


def _cumulative(f, x):
    return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(x))])
