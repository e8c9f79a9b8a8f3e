r"""Isotropic screened materials, homogeneous or graded in the radius.

The material law is :math:`\sigma(d) = \lambda\,\mathrm{tr}\,\varepsilon(d)\,I +
2\mu\,\varepsilon(d)` and the screened equation :math:`\nabla\cdot\sigma(d) + \Gamma d
= 0`.  Each of :math:`\lambda, \mu, \Gamma` is either a number or a *vectorised
callable of the radius* :math:`r = |x|` (distance from the wall centre, the origin),
``f(r: ndarray) -> ndarray`` of the same shape.  Values tabulated on radii become
such a callable through :func:`tabulated` (a C² cubic spline).

A homogeneous material has the constants

.. math::  \kappa_L^2 = \Gamma/(\lambda+2\mu), \qquad \kappa_T^2 = \Gamma/\mu

(radial fields see :math:`\kappa_L`, rotational ones :math:`\kappa_T`).  A graded
material has them as functions of r (:meth:`Material.kappa2_at`); it has no closed
form and is solved by the radial model (:mod:`screening.continuum.radial`) or the 2D FEM
(:mod:`screening.fem.solver`).

This module imports only numpy (and SciPy for :func:`tabulated`), so that the
radial model does not pay for scikit-fem.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Union

import numpy as np

from screening.errors import ParameterError, require_finite, require_positive

__all__ = ["Material", "tabulated"]

Coefficient = Union[float, Callable[[np.ndarray], np.ndarray]]


def _coefficient(name, value):
    if callable(value):
        return value
    return require_finite(name, value)


@dataclass(frozen=True)
class Material:
    r"""Isotropic screened material: Lamé :math:`\lambda, \mu` and screening
    :math:`\Gamma` (signed), each constant or graded in r.

    Parameters
    ----------
    lam, mu : float or callable
        Lamé moduli [force/length in 2D]; ``mu > 0`` and ``lam + mu > 0`` (positive
        2D bulk modulus) at every radius, so that the unscreened operator is
        elliptic.  Callables are checked where they are evaluated (at the
        collocation points or quadrature points of a solve).
    gamma : float or callable
        Dipole screening :math:`\Gamma = \mu_1^2/\mu_2` [force/length³]; 0 is
        classical, ``< 0`` gives the localised (κ² < 0) response.

    Examples
    --------
    >>> Material(lam=1.0, mu=lambda r: 1 + 0.1 * r, gamma=0.0).homogeneous
    False
    """

    lam: Coefficient = 1.0
    mu: Coefficient = 1.0
    gamma: Coefficient = 0.0

    def __post_init__(self):
        lam = _coefficient("lam", self.lam)
        mu = self.mu if callable(self.mu) else require_positive("mu", self.mu)
        gamma = _coefficient("gamma", self.gamma)
        if not callable(lam) and not callable(mu) and not lam + mu > 0:
            raise ParameterError("lam", f"must satisfy lam + mu > 0, got lam={lam!r}, "
                                        f"mu={mu!r}")
        object.__setattr__(self, "lam", lam)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "gamma", gamma)

    # ------------------------------------------------------------------ kinds
    @property
    def homogeneous(self) -> bool:
        """True when λ, μ and Γ are all numbers."""
        return not any(callable(c) for c in (self.lam, self.mu, self.gamma))

    @property
    def graded(self) -> bool:
        return not self.homogeneous

    @classmethod
    def from_kappa(cls, kappa2, kappa_t2=None):
        r"""Homogeneous material with :math:`\kappa_L^2` (and optionally
        :math:`\kappa_T^2`).

        Units are fixed by :math:`\lambda + 2\mu = 1`.  Without ``kappa_t2`` the
        material has :math:`\lambda = \mu = 1/3`, so :math:`\kappa_T^2 =
        3\kappa_L^2`.  With it, :math:`\mu = \kappa_L^2/\kappa_T^2`, which needs
        :math:`\kappa_T^2` of the same sign as :math:`\kappa_L^2` and
        :math:`|\kappa_T^2| > |\kappa_L^2|` (i.e. ``lam + mu > 0``).

        Parameters
        ----------
        kappa2 : float
            Signed :math:`\kappa_L^2 = \Gamma/(\lambda+2\mu)` [1/length²].
        kappa_t2 : float, optional
            Signed :math:`\kappa_T^2 = \Gamma/\mu` [1/length²].
        """
        k2 = require_finite("kappa2", kappa2)
        if kappa_t2 is None:
            return cls(lam=1.0 / 3.0, mu=1.0 / 3.0, gamma=k2)
        kt2 = require_finite("kappa_t2", kappa_t2)
        if k2 == 0.0:
            if kt2 != 0.0:
                raise ParameterError("kappa_t2", "must be 0 when kappa2 is 0 (both are "
                                                 f"Gamma over a modulus), got {kt2!r}")
            return cls(lam=1.0 / 3.0, mu=1.0 / 3.0, gamma=0.0)
        if kt2 == 0.0 or (kt2 > 0) != (k2 > 0) or not abs(kt2) > abs(k2):
            raise ParameterError("kappa_t2", "must have the sign of kappa2 and "
                                             f"|kappa_t2| > |kappa2| = {abs(k2)!r} "
                                             f"(lam + mu > 0), got {kt2!r}")
        mu = k2 / kt2
        return cls(lam=1.0 - 2.0 * mu, mu=mu, gamma=k2)

    # ------------------------------------------------------------------ values
    def values(self, r):
        r"""``(lam, mu, gamma)`` at radii ``r`` (arrays of ``r``'s shape).

        Raises
        ------
        ParameterError
            A callable returned the wrong shape, a non-finite value, ``mu <= 0`` or
            ``lam + mu <= 0`` (naming the parameter and the first bad radius).
        """
        r = np.asarray(r, dtype=float)
        out = []
        for name in ("lam", "mu", "gamma"):
            c = getattr(self, name)
            if callable(c):
                v = np.asarray(c(r), dtype=float)
                if v.shape != r.shape:
                    try:
                        v = np.broadcast_to(v, r.shape).copy()
                    except ValueError:
                        raise ParameterError(name, f"callable must be vectorised: got "
                                                   f"shape {v.shape} for radii of shape "
                                                   f"{r.shape}") from None
                bad = ~np.isfinite(v)
                if bad.any():
                    raise ParameterError(name, f"must be finite; {name}(r) = "
                                               f"{v[bad].flat[0]!r} at r = "
                                               f"{r[bad].flat[0]!r}")
            else:
                v = np.full(r.shape, float(c))
            out.append(v)
        lam, mu, gamma = out
        for bad, name, what in ((~(mu > 0), "mu", "mu > 0"),
                                (~(lam + mu > 0), "lam", "lam + mu > 0")):
            if bad.any():
                i = np.flatnonzero(bad)[0]
                raise ParameterError(name, f"must satisfy {what} at every radius; fails "
                                           f"at r = {r.flat[i]!r} (lam = {lam.flat[i]!r},"
                                           f" mu = {mu.flat[i]!r})")
        return lam, mu, gamma

    def kappa2_at(self, r):
        r""":math:`\kappa_L^2(r) = \Gamma/(\lambda+2\mu)` [1/length²]."""
        lam, mu, g = self.values(r)
        return g / (lam + 2 * mu)

    def kappa_t2_at(self, r):
        r""":math:`\kappa_T^2(r) = \Gamma/\mu` [1/length²]."""
        _, mu, g = self.values(r)
        return g / mu

    def _constant(self, what):
        if self.graded:
            raise ParameterError("material", f"is graded: {what} depends on r; use "
                                             f"{what}_at(r)")

    @property
    def kappa2(self):
        r""":math:`\kappa_L^2 = \Gamma/(\lambda + 2\mu)` [1/length²] (homogeneous
        only)."""
        self._constant("kappa2")
        return self.gamma / (self.lam + 2 * self.mu)

    @property
    def kappa_t2(self):
        r""":math:`\kappa_T^2 = \Gamma/\mu` [1/length²] (homogeneous only)."""
        self._constant("kappa_t2")
        return self.gamma / self.mu

    def max_abs_kappa2(self, r_in, r_out, load=None, n=257):
        r"""Largest :math:`|\kappa_L^2|` (``load="radial"``), :math:`|\kappa_T^2|`
        (``"rotation"``) or both (None) on ``n`` radii of ``[r_in, r_out]``
        [1/length²]: the shortest screening length a discretisation must resolve."""
        r = np.geomspace(r_in, r_out, n)
        k = []
        if load != "rotation":
            k.append(np.max(np.abs(self.kappa2_at(r))))
        if load != "radial":
            k.append(np.max(np.abs(self.kappa_t2_at(r))))
        return float(max(k))


def tabulated(r, values, name="values"):
    r"""A vectorised callable of r through values tabulated on radii.

    A C² cubic spline with not-a-knot ends (:class:`scipy.interpolate.CubicSpline`):
    its error on a smooth profile is :math:`O(\Delta r^4)`, so the solution of a
    graded problem is as accurate as the table allows, not more.  Evaluating it
    outside ``[r.min(), r.max()]`` raises instead of extrapolating.

    Parameters
    ----------
    r : array_like, shape (n,)
        Strictly increasing radii [length], ``n >= 4``.
    values : array_like, shape (n,)
        Finite values at those radii (any unit: λ, μ or Γ).
    name : str
        Used in error messages.

    Returns
    -------
    callable
        ``f(r) -> ndarray``, for :class:`Material`.
    """
    from scipy.interpolate import CubicSpline

    r = np.asarray(r, dtype=float)
    v = np.asarray(values, dtype=float)
    if r.ndim != 1 or r.shape != v.shape or len(r) < 4:
        raise ParameterError(name, f"r and values must be 1D of equal length >= 4, got "
                                   f"shapes {r.shape} and {v.shape}")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
        raise ParameterError(name, "r and values must be finite")
    if not np.all(np.diff(r) > 0):
        raise ParameterError(name, "r must be strictly increasing")
    spline = CubicSpline(r, v, bc_type="not-a-knot", extrapolate=False)
    lo, hi = float(r[0]), float(r[-1])

    def f(x):
        x = np.asarray(x, dtype=float)
        if x.size and (x.min() < lo * (1 - 1e-12) - 1e-300 or
                       x.max() > hi * (1 + 1e-12)):
            raise ParameterError(name, f"tabulated on [{lo!r}, {hi!r}]; asked at r in "
                                       f"[{x.min()!r}, {x.max()!r}]")
        return spline(np.clip(x, lo, hi))

    f.r_range = (lo, hi)
    return f
