r"""A screened signal injected into a measured run: :func:`inject_screened`.

Testing the estimator on real non-affine noise: the run's own displacements plus the
difference between Eq. 2 and Eq. 1 of the same amplitude.
"""

from __future__ import annotations

import numpy as np

from screening.continuum.theory import RadialSolution
from screening.errors import require_annulus, require_finite

__all__ = ["inject_screened"]


def inject_screened(x_before, x_after, r_in, r_out, amplitude, kappa2, centre=(0.0, 0.0)):
    r"""``x_after`` plus a screened radial signal, for testing an estimator on real noise.

    Adds :math:`[u_{\kappa}(r) - u_0(r)]\,\hat r` at each disk's initial position, with
    :math:`u_\kappa` Eq. 2 (:math:`\kappa^2 < 0`: the localised form) and :math:`u_0`
    Eq. 1, both of amplitude ``amplitude`` at ``r_in``.  A run that answers like Eq. 1
    then answers like Eq. 2 with the given κ², keeping its own non-affine noise; disks
    outside ``[r_in, r_out]`` are not moved.

    Parameters
    ----------
    x_before, x_after : (N, 2) arrays
        Positions before and after [length].
    r_in, r_out : float
        Radii of the scene [length].
    amplitude : float
        Amplitude of both fields at r_in [length]: the run's fitted Eq. 1 amplitude
        (``result.fit.amplitude["elastic"]``) makes the sum an Eq. 2 field.
    kappa2 : float
        Signed κ² of the injected field [1/length²]; not on a resonance.
    centre : (2,) sequence
        Centre of the scene [length].

    Returns
    -------
    (N, 2) array: the new ``x_after``.
    """
    x_before = np.asarray(x_before, float) - np.asarray(centre, float)
    r_in, r_out = require_annulus(r_in, r_out)
    amplitude = require_finite("amplitude", amplitude)
    kappa2 = require_finite("kappa2", kappa2)
    r = np.hypot(x_before[:, 0], x_before[:, 1])
    inside = (r >= r_in) & (r <= r_out)
    du = np.zeros_like(r)
    du[inside] = (RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r[inside])
                  - RadialSolution(r_in, r_out, amplitude, 0.0).displacement(r[inside]))
    return np.asarray(x_after, float) + du[:, None] * x_before / np.where(r > 0, r, 1.0)[:, None]
