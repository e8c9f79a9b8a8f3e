r"""The elastic annulus answering a radial eigenstrain: what a distributed source does
to a classical (unscreened) solid.

A source spread over the body — every disk grown by a factor :math:`1 + e(r)` — is an
isotropic eigenstrain :math:`\varepsilon^* = e(r)\,I` of the continuum, with
:math:`\sigma = \lambda\,\mathrm{tr}(\varepsilon - \varepsilon^*) I + 2\mu(\varepsilon -
\varepsilon^*)`.  For a radial field the equilibrium
:math:`\partial_r\sigma_{rr} + (\sigma_{rr} - \sigma_{\theta\theta})/r = 0` becomes

.. math::  \partial_r\!\left[\frac{1}{r}\,\partial_r(r\,d_r)\right] = \beta\,e'(r),
           \qquad \beta = \frac{2(\lambda + \mu)}{\lambda + 2\mu} = \frac{2K}{K + \mu},

(2D, :math:`K = \lambda + \mu`), so that

.. math::  d_r(r) = \beta\left[\frac{1}{r}\int_{r_{in}}^{r} e(s)\,s\,ds + C r + \frac{B}{r}\right],

with :math:`C, B` fixed by :math:`d_r(r_{in}) = d_r(r_{out}) = 0` (a central disk that
does not grow, a fixed wall).  The field is linear in :math:`\beta`: its *shape* does not
depend on the moduli, only its amplitude, and :math:`1 < \beta \le 2` (β → 2 as
μ/K → 0, a packing near jamming).  Nothing here is screened: the d_r(r) of a
distributed source differs from Eq. 1 because the source lies inside the annulus, and
Eq. 1 / Eq. 2 hold only outside a source.

For the research group's profile :math:`1 + e = g(r) = \sqrt{2 R_c\sqrt{D}/(r^2 + D)}`
(:mod:`screening.particles.inflation.distributed`) the integral is closed:
:math:`\int e\,s\,ds = \sqrt{2R_c\sqrt D}\,\sqrt{s^2 + D} - s^2/2`.
"""

from __future__ import annotations

import numpy as np

from screening.errors import ParameterError, require_positive

__all__ = ["distributed_source_profile"]


def _moment(r, r_wall: float, rc_factor: float):
    """∫₀^r e(s) s ds for e = g − 1 of the group's profile (up to a constant)."""
    rc = rc_factor * r_wall
    d = 4.0 * rc ** 2 - r_wall ** 2
    return np.sqrt(2.0 * rc * np.sqrt(d)) * np.sqrt(np.asarray(r, float) ** 2 + d) - np.asarray(r, float) ** 2 / 2


def distributed_source_profile(r, r_in: float, r_out: float, r_wall: float, beta: float = 2.0,
                               rc_factor: float = 1.5) -> np.ndarray:
    """d_r(r) of the elastic annulus under the group's distributed source [length].

    Parameters
    ----------
    r : array_like
        Radii [length], ``r_in <= r <= r_out``.
    r_in, r_out : float
        Where d_r = 0: the fixed central disk and the wall (for disks: the first and last
        layers of centres) [length], 0 < r_in < r_out.
    r_wall : float
        The container radius R of the profile g(r) [length].
    beta : float
        2K/(K + μ), in (0, 2]; default 2 (μ ≪ K).
    rc_factor : float
        R_c / R of the profile (the group's 1.5).
    """
    r_in, r_out = require_positive("r_in", r_in), require_positive("r_out", r_out)
    if not r_in < r_out:
        raise ParameterError("r_out", f"must exceed r_in = {r_in:g}, got {r_out:g}")
    require_positive("r_wall", r_wall)
    if not 0 < beta <= 2:
        raise ParameterError("beta", f"must be in (0, 2] (2K/(K + mu)), got {beta!r}")
    r = np.asarray(r, dtype=float)
    if np.any(r < r_in * (1 - 1e-12)) or np.any(r > r_out * (1 + 1e-12)):
        raise ParameterError("r", f"must lie in [r_in, r_out] = [{r_in:g}, {r_out:g}]")
    m0 = _moment(r_in, r_wall, rc_factor)
    particular = (_moment(r, r_wall, rc_factor) - m0) / r
    p_out = (_moment(r_out, r_wall, rc_factor) - m0) / r_out
    # C r + B/r vanishing at r_in and cancelling the particular part at r_out
    c, b = np.linalg.solve([[r_in, 1.0 / r_in], [r_out, 1.0 / r_out]], [0.0, -p_out])
    return beta * (particular + c * r + b / r)
