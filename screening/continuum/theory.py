r"""Closed-form radial solutions of the annulus scene.

The scene is the annulus :math:`r_{in} < r < r_{out}` with the inner circle displaced
by :math:`d_0` and the outer circle fixed.  For the radial load
:math:`d = d_0 \hat r` at :math:`r_{in}` (``load="radial"``) the displacement is
:math:`d = d_r(r) \hat r`; for the rotational load :math:`d = d_0 \hat\theta`
(``load="rotation"``) it is :math:`d = d_\theta(r) \hat\theta`.  In both cases the
profile :math:`f = d_r` or :math:`d_\theta` solves

.. math::  f'' + f'/r - f/r^2 + \kappa^2 f = 0,\qquad f(r_{in}) = d_0,\; f(r_{out}) = 0,

with :math:`\kappa^2 = \kappa_L^2 = \Gamma/(\lambda+2\mu)` for the radial load and
:math:`\kappa^2 = \kappa_T^2 = \Gamma/\mu` for the rotational one.  The solutions:

* :math:`\kappa^2 = 0` (Eq. 1):
  :math:`f = d_0\, r_{in} (r_{out}^2 - r^2) / (r (r_{out}^2 - r_{in}^2))`;
* :math:`\kappa^2 > 0` (Eq. 2): :math:`f = d_0 F(r)/F(r_{in})` with
  :math:`F(r) = Y_1(\kappa r) J_1(\kappa r_{out}) - J_1(\kappa r) Y_1(\kappa r_{out})`;
* :math:`\kappa^2 = -q^2 < 0`: the same with
  :math:`F(r) = K_1(q r) I_1(q r_{out}) - I_1(q r) K_1(q r_{out})`, evaluated with the
  exponentially scaled functions so that nothing overflows for any :math:`q r_{out}`.

The direct Bessel forms stay accurate as :math:`\kappa \to 0` (down to
:math:`\kappa r_{out} = 10^{-300}`): every product in :math:`F` keeps full relative
precision there and no term cancels against a larger one, so no series switch is
needed.  :math:`\kappa^2 = 0` exactly uses Eq. 1.

Dipoles (radial load).  :math:`\nabla\cdot d = r^{-1}\partial_r (r d_r)`, and the ODE
is :math:`\partial_r(\nabla\cdot d) = -\kappa^2 d_r`.  On a circle of radius
:math:`r`: :math:`\oint d\cdot n\,dl = 2\pi r d_r` and
:math:`\oint \nabla(\nabla\cdot d)\cdot n\,dl = 2\pi r\,\partial_r(\nabla\cdot d)`,
so their ratio is :math:`-\kappa^2` at every :math:`r`; for Eq. 1 the dipole flux is
exactly zero.  The rotational field is divergence-free: both its divergence and its
dipole flux vanish, and :meth:`RadialSolution.curl` gives
:math:`\omega = r^{-1}\partial_r(r d_\theta)`.

Resonances.  For :math:`\kappa^2 > 0` the Dirichlet problem has no solution where
:math:`D(\kappa) = Y_1(\kappa r_{in}) J_1(\kappa r_{out}) - J_1(\kappa r_{in})
Y_1(\kappa r_{out}) = 0` (:mod:`screening.continuum.resonances`).  Near one the response
grows like :math:`1/|\kappa/\kappa_n - 1|`; exactly on one (``D`` zero to rounding)
:class:`~screening.errors.ResonanceError` is raised, or NaN returned with
``on_resonance="nan"``.

All lengths share one unit (the disk diameter scale of the particle runs);
:math:`\kappa` has units of 1/length, :math:`\kappa^2` of 1/length².
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy import special

from screening.errors import ParameterError, ResonanceError, require_annulus, require_finite
from screening.continuum.resonances import resonance_roots, resonance_terms

__all__ = [
    "RadialSolution",
    "radial_displacement",
    "LOADS",
]

LOADS = ("radial", "rotation")
_EPS = np.finfo(float).eps


# Thin annuli with |κ|(r_out - r_in) <= 1 use the Taylor series about r_out, where the
# Bessel cross products would cancel to ~ε r_out/(r_out - r_in).  No resonance lies in
# that regime (κ_1 (r_out - r_in) > π).
_SERIES_WIDTH = 0.05


def _taylor_profile(r, r_in, r_out, k2, want_div):
    r"""Profile and divergence from the power series in :math:`t = r/r_{out} - 1`.

    With :math:`K = \kappa^2 r_{out}^2` the ODE reads
    :math:`(1+t)^2 f'' + (1+t) f' + (K(1+t)^2 - 1) f = 0`; its solution with
    :math:`f(0) = 0`, :math:`f'(0) = 1` is :math:`\sum a_n t^n` with

    .. math:: (m+2)(m+1) a_{m+2} = -(m+1)(2m+1) a_{m+1} - (m^2 - 1 + K) a_m
              - 2K a_{m-1} - K a_{m-2},

    convergent for :math:`|t| < 1` (the singular point r = 0).
    """
    K = k2 * r_out**2
    t_in = (r_in - r_out) / r_out
    a = [0.0, 1.0]
    while True:
        m = len(a) - 2
        nxt = (-(m + 1) * (2 * m + 1) * a[m + 1] - (m * m - 1 + K) * a[m]
               - (2 * K * a[m - 1] if m >= 1 else 0.0)
               - (K * a[m - 2] if m >= 2 else 0.0)) / ((m + 2) * (m + 1))
        a.append(nxt)
        scale = max(abs(c) * abs(t_in) ** n for n, c in enumerate(a))
        tail = [abs(c) * abs(t_in) ** n for n, c in enumerate(a[-3:], start=len(a) - 3)]
        if max(tail) <= 1e-3 * _EPS * scale or len(a) > 400:
            break

    def horner(coeffs, t):
        acc = np.zeros_like(t)
        for c in reversed(coeffs):
            acc = acc * t + c
        return acc

    def series(rr):
        t = (rr - r_out) / r_out
        return horner(a, t)

    det = series(np.float64(r_in))
    f = series(r) / det
    div = None
    if want_div:
        t = (r - r_out) / r_out
        df = horner([n * c for n, c in enumerate(a)][1:], t) / (r_out * det)
        div = df + f / r
    return f, div


@dataclass(frozen=True)
class RadialSolution:
    r"""Closed-form solution of one annulus scene (compute object).

    Parameters
    ----------
    r_in, r_out : float
        Inner and outer radius [length], ``0 < r_in < r_out``.
    d0 : float
        Imposed displacement of the inner circle [length] (any sign).
    kappa2 : float
        Signed :math:`\kappa^2` [1/length²]: :math:`\kappa_L^2` for the radial load,
        :math:`\kappa_T^2` for the rotational load.  ``0`` is classical elasticity
        (Eq. 1), ``> 0`` dipole screening (Eq. 2), ``< 0`` the localised I1/K1 form.
    load : {"radial", "rotation"}
        Inner boundary datum :math:`d_0\hat r` or :math:`d_0\hat\theta`.
    on_resonance : {"raise", "nan"}
        What to do exactly on a resonance: raise
        :class:`~screening.errors.ResonanceError` (default) or return NaN from every
        method (for fitting code that scans κ; check :attr:`at_resonance`).

    Notes
    -----
    Accuracy (measured against 50-digit references in the test suite), as
    :math:`|f - f_{ref}|/\max_r |f_{ref}|`: about :math:`10^{-15}` for
    :math:`\kappa r_{out}` up to :math:`10^3` (real or imaginary) and
    :math:`r_{in}/r_{out} \in [10^{-4}, 0.999]`; within :math:`\delta =
    |\kappa/\kappa_n - 1|` of a resonance the error grows like
    :math:`\epsilon/\delta`; thin annuli lose about :math:`\epsilon
    r_{in}/(r_{out}-r_{in})`.
    """

    r_in: float
    r_out: float
    d0: float
    kappa2: float = 0.0
    load: Literal["radial", "rotation"] = "radial"
    on_resonance: Literal["raise", "nan"] = "raise"
    at_resonance: bool = field(init=False, default=False)
    _scale: float = field(init=False, repr=False, default=1.0)

    def __post_init__(self):
        r_in, r_out = require_annulus(self.r_in, self.r_out)
        object.__setattr__(self, "r_in", r_in)
        object.__setattr__(self, "r_out", r_out)
        object.__setattr__(self, "d0", require_finite("d0", self.d0))
        object.__setattr__(self, "kappa2", require_finite("kappa2", self.kappa2))
        if self.load not in LOADS:
            raise ParameterError("load", f"must be one of {LOADS}, got {self.load!r}")
        if self.on_resonance not in ("raise", "nan"):
            raise ParameterError("on_resonance", f"must be 'raise' or 'nan', got "
                                                 f"{self.on_resonance!r}")
        if self.kappa2 > 0:
            k = math.sqrt(self.kappa2)
            t1, t2, bound = resonance_terms(k, r_in, r_out)
            if abs(float(t1 - t2)) <= float(bound):
                object.__setattr__(self, "at_resonance", True)
                if self.on_resonance == "raise":
                    roots = resonance_roots(r_in, r_out, below=k * (1 + 1e-9))
                    n = int(np.argmin(np.abs(roots - k))) + 1 if len(roots) else None
                    kn = float(roots[n - 1]) if n else None
                    name = "kappa_T" if self.load == "rotation" else "kappa"
                    raise ResonanceError(
                        name,
                        f"{name}={k!r} is on resonance n={n} (kappa_{n}={kn!r}) of the "
                        f"annulus r_in={r_in!r}, r_out={r_out!r}: D(kappa)=0, the "
                        f"Dirichlet problem has no solution; move kappa off it",
                        index=n, kappa_res=kn)

    # -- internals ---------------------------------------------------------------
    def _radii(self, r):
        r = np.asarray(r, dtype=float)
        if r.size and not (np.all(np.isfinite(r)) and r.min() >= self.r_in
                           and r.max() <= self.r_out):
            bad = float(r[~(np.isfinite(r) & (r >= self.r_in) & (r <= self.r_out))].flat[0])
            raise ParameterError("r", f"must lie in [r_in, r_out] = [{self.r_in!r}, "
                                      f"{self.r_out!r}], got {bad!r}")
        return r

    def _nan(self, r):
        return np.full(np.shape(r), np.nan)

    def _profile_and_divergence(self, r, want_div):
        """(f(r), (1/r) d(r f)/dr) as arrays, both in units of d0."""
        r_in, r_out, k2 = self.r_in, self.r_out, self.kappa2
        if k2 == 0.0:
            # Eq. 1 with differences formed first: no cancellation in thin annuli.
            c = r_in / ((r_out - r_in) * (r_out + r_in))
            f = c * (r_out - r) * (r_out + r) / r
            return f, (np.full(r.shape, -2.0 * c) if want_div else None)
        if abs(k2) * (r_out - r_in) ** 2 <= 1.0 and r_out - r_in <= _SERIES_WIDTH * r_out:
            return _taylor_profile(r, r_in, r_out, k2, want_div)
        if k2 > 0:
            k = math.sqrt(k2)
            j1_out, y1_out = special.j1(k * r_out), special.y1(k * r_out)

            def cross(x):
                return special.y1(x) * j1_out - special.j1(x) * y1_out

            det = cross(k * r_in)
            x = k * r
            f = cross(x) / det
            div = None
            if want_div:
                div = k * (special.y0(x) * j1_out - special.j0(x) * y1_out) / det
            return f, div
        q = math.sqrt(-k2)
        i1_out, k1_out = special.i1e(q * r_out), special.k1e(q * r_out)

        def scaled(rr, z_k, z_i):
            # F(r) / e^{q (r_out - r_in)}; both exponents are <= 0.
            e_k = np.exp(-q * (rr - r_in))
            e_i = np.exp(-q * ((r_out - rr) + (r_out - r_in)))
            return z_k(q * rr) * i1_out * e_k, z_i(q * rr) * k1_out * e_i

        a, b = scaled(np.float64(r_in), special.k1e, special.i1e)
        det = a - b
        a, b = scaled(r, special.k1e, special.i1e)
        f = (a - b) / det
        div = None
        if want_div:
            a, b = scaled(r, special.k0e, special.i0e)
            div = -q * (a + b) / det
        return f, div

    # -- public API --------------------------------------------------------------
    def displacement(self, r):
        r"""Profile :math:`f(r)`: :math:`d_r` (radial load) or :math:`d_\theta`
        (rotational load) [length], at radii ``r`` in ``[r_in, r_out]``."""
        r = self._radii(r)
        if self.at_resonance:
            return self._nan(r)
        f, _ = self._profile_and_divergence(r, want_div=False)
        return self.d0 * f

    def derivative(self, r):
        r"""Radial derivative :math:`f'(r)` of the profile [dimensionless]."""
        r = self._radii(r)
        if self.at_resonance:
            return self._nan(r)
        f, div = self._profile_and_divergence(r, want_div=True)
        return self.d0 * (div - f / r)

    def _radial_only(self, r, values):
        return values if self.load == "radial" else np.zeros(np.shape(r))

    def divergence(self, r):
        r""":math:`\nabla\cdot d = r^{-1}\partial_r(r d_r)` [dimensionless]; zero for
        the rotational load."""
        r = self._radii(r)
        if self.load == "rotation":
            return np.zeros(r.shape)
        return self._curl_or_div(r)

    def curl(self, r):
        r""":math:`\omega = r^{-1}\partial_r(r d_\theta)` [dimensionless] for the
        rotational load; zero for the radial load."""
        r = self._radii(r)
        if self.load == "radial":
            return np.zeros(r.shape)
        return self._curl_or_div(r)

    def _curl_or_div(self, r):
        if self.at_resonance:
            return self._nan(r)
        _, div = self._profile_and_divergence(r, want_div=True)
        return self.d0 * div

    def divergence_gradient(self, r):
        r""":math:`\partial_r(\nabla\cdot d) = -\kappa^2 d_r` [1/length]; zero for the
        rotational load and, exactly, for Eq. 1."""
        r = self._radii(r)
        # "+ 0.0" turns the -0.0 of Eq. 1 into +0.0.
        return self._radial_only(r, -self.kappa2 * self.displacement(r) + 0.0)

    def displacement_flux(self, r):
        r""":math:`\oint d\cdot n\,dl = 2\pi r d_r` on the circle of radius r
        [length²]; zero for the rotational load."""
        r = self._radii(r)
        return self._radial_only(r, 2 * np.pi * r * self.displacement(r))

    def dipole_flux(self, r):
        r""":math:`\oint \nabla(\nabla\cdot d)\cdot n\,dl = 2\pi r\,\partial_r(\nabla
        \cdot d)` on the circle of radius r [dimensionless]."""
        r = self._radii(r)
        return 2 * np.pi * r * self.divergence_gradient(r)

    def dipole_ratio(self, r):
        r"""Ratio :math:`\oint\nabla(\nabla\cdot d)\cdot n\,dl / \oint d\cdot n\,dl`
        [1/length²]; equals :math:`-\kappa^2` wherever :math:`d_r \ne 0` (NaN at zeros
        of :math:`d_r` and for the rotational load, where both fluxes vanish)."""
        r = self._radii(r)
        num, den = self.dipole_flux(r), self.displacement_flux(r)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den != 0, num / np.where(den != 0, den, 1.0), np.nan)


def radial_displacement(r, r_in, r_out, d0, kappa2=0.0, on_resonance="raise"):
    r"""Radial profile :math:`d_r(r)` of the annulus scene (see :class:`RadialSolution`).

    Parameters
    ----------
    r : array_like
        Radii in ``[r_in, r_out]`` [length].
    r_in, r_out, d0 : float
        Geometry and inner displacement [length].
    kappa2 : float
        Signed :math:`\kappa^2` [1/length²]; 0 gives Eq. 1.
    on_resonance : {"raise", "nan"}
        Behaviour exactly on a resonance.

    Returns
    -------
    ndarray
        :math:`d_r(r)` [length].
    """
    return RadialSolution(r_in, r_out, d0, kappa2, on_resonance=on_resonance).displacement(r)
