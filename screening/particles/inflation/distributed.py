"""The distributed source: every disk rescaled by a smooth function of its radius.

An alternative to inflating the central disk, taken from the research group's
published inflation script, which does not inflate one disk but rescales the
diameter of *every* disk by

    g(r) = sqrt(2 R_c sqrt(D) / (r² + D)),   R_c = 1.5 R,   D = 4 R_c² − R²,

with r the disk's distance from the centre and R the container radius (here the wall
radius ``r_out``; the script's own name for it is ambiguous, this is our reading).
The disk areas change by g² − 1: +6.1 % at the centre, −5.7 % at the wall, zero at
r ≈ 0.70 R.  The areas added inside cancel those removed outside to 0.06 % of the
container area (−5.8e-4, :func:`net_area_change`), so the source is a dipole-like
redistribution of area rather than a net inflation, and its displacement field is not
the central-disk problem of docs/physics.md: Eq. 1 and Eq. 2 describe the field
outside a source, and this source is everywhere.

Pure functions of the geometry; :mod:`screening.particles.inflation.driver` applies them
with ``InflateParams(growth="distributed")``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RC_FACTOR", "net_area_change", "radius_factor"]

RC_FACTOR = 1.5
"""R_c / R of the group's script."""


def _constants(r_out: float) -> tuple[float, float]:
    rc = RC_FACTOR * r_out
    return rc, 4.0 * rc ** 2 - r_out ** 2


def radius_factor(r, r_out: float) -> np.ndarray:
    """g(r): the factor every disk radius is multiplied by (dimensionless).

    Parameters
    ----------
    r : array_like
        Distance of each disk centre from the container centre [length], 0 <= r.
    r_out : float
        Container (wall) radius [length], > 0.
    """
    rc, d = _constants(float(r_out))
    return np.sqrt(2.0 * rc * np.sqrt(d) / (np.asarray(r, dtype=float) ** 2 + d))


def net_area_change(r_out: float) -> float:
    """∫₀^R (g² − 1) 2πr dr / (π R²): the net relative area the source adds to a
    uniformly filled container (closed form; dimensionless, −5.78e-4 for R_c = 1.5 R)."""
    rc, d = _constants(float(r_out))
    return 2.0 * rc * np.sqrt(d) * np.log1p(r_out ** 2 / d) / r_out ** 2 - 1.0
