r"""Resonances of the annulus: where the Dirichlet problem of the screened radial
ODE has no solution.

For :math:`\kappa^2 > 0` the problem :math:`f'' + f'/r - f/r^2 + \kappa^2 f = 0`,
:math:`f(r_{in}) = d_0`, :math:`f(r_{out}) = 0` is singular where
:math:`D(\kappa) = Y_1(\kappa r_{in}) J_1(\kappa r_{out}) - J_1(\kappa r_{in})
Y_1(\kappa r_{out}) = 0` (:func:`resonance_determinant`); its positive zeros
:math:`\kappa_n` are :func:`resonances`.  Near one the response grows like
:math:`1/|\kappa/\kappa_n - 1|`, and so do rounding errors of any solve
(:func:`resonance_amplification`).  :math:`\kappa` in 1/length.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from screening.errors import ParameterError, require_annulus

__all__ = [
    "resonance_determinant",
    "resonances",
    "resonance_roots",
    "resonance_terms",
    "resonance_amplification",
    "RESONANCE_ULPS",
]

_EPS = np.finfo(float).eps
# D is "zero to rounding" when below this many times its rounding estimate
# (see resonance_terms).
RESONANCE_ULPS = 8.0


def resonance_terms(kappa, r_in, r_out):
    """(t1, t2, bound): the two products of D(κ) = t1 - t2 and a rounding bound on D
    (vectorised, κ > 0 [1/length])."""
    kappa = np.asarray(kappa, dtype=float)
    x_in, x_out = kappa * r_in, kappa * r_out
    j_in, y_in = special.j1(x_in), special.y1(x_in)
    j_out, y_out = special.j1(x_out), special.y1(x_out)

    def err(z, x, modulus):
        # Relative precision for x <= 1; beyond, the rounding of κ r shifts the phase by
        # ~ε x, an absolute error ~ε x times the envelope (which dominates near zeros).
        return _EPS * (np.abs(z) + np.where(x > 1, (1.0 + x) * modulus, 0.0))

    m_in, m_out = np.hypot(j_in, y_in), np.hypot(j_out, y_out)
    bound = RESONANCE_ULPS * (
        np.abs(y_in) * err(j_out, x_out, m_out) + err(y_in, x_in, m_in) * np.abs(j_out)
        + np.abs(j_in) * err(y_out, x_out, m_out) + err(j_in, x_in, m_in) * np.abs(y_out))
    return y_in * j_out, j_in * y_out, bound


def resonance_determinant(kappa, r_in, r_out):
    r"""The resonance determinant :math:`D(\kappa)` of the annulus.

    Parameters
    ----------
    kappa : float or array_like
        Real :math:`\kappa > 0` [1/length].
    r_in, r_out : float
        Radii of the annulus [length], ``0 < r_in < r_out``.

    Returns
    -------
    ndarray
        :math:`D = Y_1(\kappa r_{in}) J_1(\kappa r_{out}) - J_1(\kappa r_{in})
        Y_1(\kappa r_{out})`, whose positive zeros are the resonances.
    """
    r_in, r_out = require_annulus(r_in, r_out)
    t1, t2, _ = resonance_terms(kappa, r_in, r_out)
    return t1 - t2


def resonances(r_in, r_out, count):
    r"""The first ``count`` resonances :math:`\kappa_n > 0` of the annulus.

    They are the Dirichlet eigenvalues :math:`\kappa_n^2` of the radial operator, i.e.
    the zeros of :func:`resonance_determinant`.  With :math:`u = \sqrt{r} f` the ODE is
    :math:`u'' + (\kappa^2 - 3/(4r^2)) u = 0`, so the zeros are simple and spaced by
    about :math:`\pi/(r_{out} - r_{in})`; they are bracketed on a grid eight times finer
    than that and refined by Brent's method to a relative accuracy of a few ulps.

    Parameters
    ----------
    r_in, r_out : float
        Radii of the annulus [length], ``0 < r_in < r_out``.
    count : int
        Number of resonances, ``count >= 1``.

    Returns
    -------
    ndarray, shape (count,)
        Increasing :math:`\kappa_1 < \kappa_2 < \dots` [1/length].

    Notes
    -----
    Relative accuracy is about :math:`10^{-15}` for moderate :math:`r_{in}/r_{out}`;
    for thin annuli the rounding of :math:`\kappa r` in double precision limits it to
    about :math:`\epsilon\, r_{in}/(r_{out}-r_{in})`.
    """
    r_in, r_out = require_annulus(r_in, r_out)
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise ParameterError("count", f"must be an integer >= 1, got {count!r}")
    count = int(count)
    return resonance_roots(r_in, r_out, count=count)


def resonance_roots(r_in, r_out, count=None, below=None):
    """Resonances [1/length], either the first ``count`` or all below ``below``
    (unchecked arguments: :func:`resonances` is the checked form)."""
    length = r_out - r_in
    step = math.pi / length / 8.0
    # Sturm bound: κ_1² >= (π/L)² + 3/(4 r_out²); start a little below it.
    start = 0.5 * math.sqrt((math.pi / length) ** 2 + 0.75 / r_out**2)

    def det(k):
        t1, t2, _ = resonance_terms(k, r_in, r_out)
        return t1 - t2

    roots: list[float] = []
    lo = start
    chunk = 512
    while True:
        grid = lo + step * np.arange(chunk + 1)
        values = det(grid)
        for i in np.nonzero(np.signbit(values[:-1]) != np.signbit(values[1:]))[0]:
            a, b = grid[i], grid[i + 1]
            if values[i] == 0.0:
                root = a
            else:
                from scipy import optimize  # lazily: ~0.2 s of imports

                root = optimize.brentq(det, a, b, xtol=1e-300, rtol=4 * _EPS, maxiter=200)
            if below is not None and root > below:
                return np.array(roots)
            roots.append(root)
            if count is not None and len(roots) == count:
                return np.array(roots)
        if below is not None and grid[-1] > below:
            return np.array(roots)
        lo = grid[-1]



def resonance_amplification(r_in, r_out, kappa2):
    r""":math:`A = \max(1, 1/\min_n |1 - \kappa^2/\kappa_n^2|)`: how much a resonance
    amplifies rounding errors of a solve at signed ``kappa2`` [1/length²] (1 for
    :math:`\kappa^2 \le 0`, which has no resonance)."""
    if kappa2 <= 0:
        return 1.0
    k = math.sqrt(kappa2)
    roots = resonance_roots(r_in, r_out, below=1.5 * k)
    if len(roots) == 0:
        return 1.0
    return max(1.0, 1.0 / float(np.min(np.abs(1.0 - kappa2 / roots**2))))
