r"""The dipole estimator: weak-form ratio of the dipole and displacement fluxes.

On circles, :math:`\oint\nabla(\nabla\cdot d)\cdot n\,dl = -\kappa^2\oint d\cdot n\,dl`.
With :math:`g(r)` the angular mean of :math:`d_r`, the displacement flux is
:math:`\Phi = 2\pi r g` and the dipole flux is :math:`2\pi r\,(g'' + g'/r - g/r^2)`.
Weighting both with a smooth window :math:`\phi(r)` vanishing with its derivative at
both ends and integrating by parts twice moves every derivative onto the window:

.. math:: \kappa^2_\phi = -\frac{\int g\,(\phi'' + \phi'/r - \phi/r^2)\, r\,dr}
                                {\int g\,\phi\, r\,dr},

the window-averaged ratio of the two line integrals of the coarse-grained field,
computed from the fine-binned profile without differentiating noisy data.  Several
overlapping windows over the range give the local ratio against r (the paper's Fig. 4);
the aggregate is the least-squares slope :math:`-\sum N_j\Phi_j/\sum\Phi_j^2`.  Every
window is a fraction of the analysed range, so the estimate is invariant under a change
of length unit.
"""

from __future__ import annotations

import numpy as np

from screening.errors import ParameterError
from screening.analysis.kappa.models import Bins, _GL_W

__all__ = ["DipoleWindows"]


def _window(u):
    """φ(u) = (1 - u²)³ on |u| < 1 and its first two derivatives in u."""
    inside = np.abs(u) < 1
    t = np.where(inside, 1 - u * u, 0.0)
    phi = t**3
    dphi = -6 * u * t**2
    ddphi = np.where(inside, -6 * t**2 + 24 * u * u * t, 0.0)
    return phi, dphi, ddphi


class DipoleWindows:
    """Window integrals for the weak-form dipole ratio on fine bins of a profile.

    Parameters
    ----------
    edges : array
        Fine bin edges covering the analysed range [length].
    centres, halves : arrays
        Centre and half-width of each window [length]; each must lie in the range.

    Use :meth:`multiscale` for the aggregate estimate (one window over the whole range
    plus two over its halves: measured on synthetic data at the paper's noise level, it
    has the smallest spread of the layouts tried; more, narrower windows amplify the
    noise as 1/half²) and :meth:`sliding` for the local ratio against r (Fig. 4).
    """

    def __init__(self, edges, centres, halves):
        self.edges = np.asarray(edges, dtype=float)
        self.centres = np.asarray(centres, dtype=float)
        self.halves = np.asarray(halves, dtype=float)
        bins = Bins(self.edges)
        r = bins.nodes  # (B, 4)
        dr = np.diff(self.edges)[:, None] * 0.5 * _GL_W
        # I_phi[j, b] = ∫_b φ_j r dr ; I_L[j, b] = ∫_b (φ'' + φ'/r - φ/r²) r dr.
        self.I_phi = np.empty((len(self.centres), len(dr)))
        self.I_L = np.empty_like(self.I_phi)
        for j, (c, half) in enumerate(zip(self.centres, self.halves)):
            phi, d1, d2 = _window((r - c) / half)
            Lphi = d2 / half**2 + d1 / (half * r) - phi / r**2
            self.I_phi[j] = np.sum(phi * r * dr, axis=1)
            self.I_L[j] = np.sum(Lphi * r * dr, axis=1)

    @classmethod
    def sliding(cls, edges, windows=8):
        """``windows`` overlapping windows of equal width tiling the range."""
        windows = int(windows)
        if windows < 1:
            raise ParameterError("windows", f"must be >= 1, got {windows}")
        lo, hi = edges[0], edges[-1]
        half = (hi - lo) / (windows + 1)
        return cls(edges, lo + half * (1 + np.arange(windows)), np.full(windows, half))

    @classmethod
    def multiscale(cls, edges, scales=(1, 2)):
        """For each n in ``scales``, n windows splitting the range into equal parts."""
        lo, hi = edges[0], edges[-1]
        centres, halves = [], []
        for n in scales:
            half = (hi - lo) / (2 * n)
            centres += list(lo + half * (1 + 2 * np.arange(n)))
            halves += [half] * n
        return cls(edges, centres, halves)

    def fluxes(self, g):
        """(dipole, displacement) window integrals ×2π for bin means g [length²]."""
        g = np.asarray(g, dtype=float)
        if not np.all(np.isfinite(g)):
            raise ParameterError("g", "every fine bin needs a finite mean (an empty bin?)")
        return 2 * np.pi * (self.I_L @ g), 2 * np.pi * (self.I_phi @ g)

    def kappa2(self, g):
        """Aggregate signed κ² [1/length²] (least-squares slope) and the local ratios
        per window."""
        N, P = self.fluxes(g)
        with np.errstate(invalid="ignore", divide="ignore"):
            local = -N / P
        return float(-np.sum(N * P) / np.sum(P * P)), local

    def fluxes_many(self, G):
        """:meth:`fluxes` of many profiles at once: (B, windows) arrays."""
        G = np.asarray(G, dtype=float)
        return 2 * np.pi * (G @ self.I_L.T), 2 * np.pi * (G @ self.I_phi.T)

    def kappa2_many(self, G):
        """Aggregate κ² of many profiles (rows of G) [1/length²]."""
        N, P = self.fluxes_many(G)
        return -np.sum(N * P, axis=1) / np.sum(P * P, axis=1)
