r"""Elastic null models with moduli that vary with r: graded and two-zone.

The κ² < 0 form describes profiles that decay faster than Eq. 1.  Before reading that as
dipole screening, two *elastic* explanations must be ruled out: moduli that vary with
the local pressure (a graded medium), and a core near the inflated disk with
its own effective modulus (plastic quadrupoles confined to the perturbation's size,
Tarjus, Ozawa & Biroli).  All three models here are classical elasticity,
:math:`\nabla\cdot\sigma = 0`, with the scene's boundary conditions (d = d0 at r_in,
d = 0 at the node r_out, as Eq. 1 in :mod:`~screening.analysis.kappa.models`).

**What a radial solution depends on.**  For a radial field :math:`f(r)\hat r` in a
medium with :math:`\lambda(r) = q\,g(r)`, :math:`\mu(r) = g(r)` (a fixed ratio
:math:`q = \lambda/\mu`, any scale :math:`g`), the equilibrium
:math:`(M f' + \lambda f/r)' + 2\mu(f' - f/r)/r = 0`, :math:`M = \lambda + 2\mu`,
divided by :math:`M` is

.. math::  f'' + f'/r - f/r^2 + \frac{g'}{g}\Bigl(f' + \nu\frac fr\Bigr) = 0,
           \qquad \nu = \frac{\lambda}{\lambda+2\mu} = \frac{q}{q+2}.

So the profile depends on the *logarithmic gradient* of the moduli, :math:`g'/g` (not on
their scale), and on the ratio :math:`\lambda/\mu` through ν.  A homogeneous medium
(:math:`g' = 0`) gives Eq. 1 whatever λ/μ; a graded one does not.  The ratio is an
option (``lam_over_mu``, default 1, i.e. ν = 1/3, as :meth:`Material.from_kappa
<screening.continuum.material.Material.from_kappa>`); near jamming μ/K → 0, i.e. ν → 1, and the
graded models should be refitted with that ratio before a conclusion rests on them.

Models (``d0`` fixed or a free amplitude, as the other models):

``"graded_power"``
    :math:`\lambda, \mu \propto (r/r_{in})^{-\alpha}`, one shape parameter α
    (dimensionless): α > 0 is a medium stiffer near the inflated disk, which carries
    the displacement *further* than Eq. 1; α < 0 (stiffer outward) localises it.  Closed
    form :math:`f = a\,x^{s_+} + b\,x^{s_-}`, :math:`x = r/r_{in}`, with
    :math:`s^2 - \alpha s - (1 + \alpha\nu) = 0` (discriminant
    :math:`(\alpha + 2\nu)^2 + 4(1-\nu^2) > 0`); α = 0 is Eq. 1 exactly.
``"graded_pressure"``
    :math:`\lambda, \mu \propto P(r)^{1/3}` (Hertz contacts: moduli grow like
    :math:`P^{1/3}`), with P(r) the radial profile of the local pressure measured from
    the contact forces of the inflated packing
    (:func:`~screening.analysis.kappa.pressure.pressure_profile`).  No free shape
    parameter; solved by the radial model (:func:`screening.continuum.radial.solve_radial`)
    with P^(1/3) tabulated (:func:`screening.continuum.material.tabulated`).  Only where
    the data give P(r) (radii and the container).
``"two_zone"``
    a core :math:`r_{in} < r < r_p` with moduli ``ratio`` times those beyond it, both
    zones homogeneous: :math:`f = A_i r + B_i/r` in each, d and the radial traction
    :math:`\sigma_{rr} = 2(\lambda+\mu)A - 2\mu B/r^2` continuous at :math:`r_p`, d = 0
    at r_out.  Two shape parameters: :math:`r_p` [length] and ``ratio`` (< 1: a soft,
    e.g. plastic, core; > 1 stiff).  ratio = 1, or :math:`r_p` inside the first fit bin
    with a free amplitude, is Eq. 1.  The traction depends on
    :math:`(\lambda+\mu)/\mu = q + 1`.

Each is predicted as the area average over its bin, like the models of
:mod:`~screening.analysis.kappa.models` (exactly for the piecewise A r + B/r of the two-zone
model, by the same 4-point Gauss rule otherwise).  α is searched on a grid (step 0.02 in
[−8, 8]), refined by Brent's method; (r_p, ratio) on a grid (64 radii geometric over
the fit range × 41 ratios log-uniform in [10⁻², 10²]), refined by Nelder–Mead.
Bootstrap replicates use the grid minimum with a parabolic vertex along each axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from screening.errors import ParameterError, require_finite
from screening.analysis.kappa.models import Bins, _chi2_rows
from screening.analysis.kappa.pressure import pressure_table

__all__ = ["GRADED_MODELS", "GradedFit", "GradedFitter", "nu_of", "power_law_shape",
           "two_zone_coefficients", "two_zone_shape", "pressure_shape"]

GRADED_MODELS = ("graded_power", "graded_pressure", "two_zone")
ALPHA_MAX, ALPHA_STEP = 8.0, 0.02
RATIO_LOG10_MAX, N_RATIO, N_RP = 2.0, 41, 64


def nu_of(lam_over_mu):
    r""":math:`\nu = \lambda/(\lambda + 2\mu)` from :math:`q = \lambda/\mu > -1`."""
    q = require_finite("lam_over_mu", lam_over_mu)
    if not q > -1:
        raise ParameterError("lam_over_mu", f"must be > -1 (positive bulk modulus "
                                            f"lam + mu > 0 with mu > 0), got {q!r}")
    return q / (q + 2.0)


def power_law_shape(alpha, r_in, r_out, r, lam_over_mu=1.0):
    r"""Unit-amplitude radial profiles of :math:`\lambda,\mu \propto (r/r_{in})^{-\alpha}`.

    Parameters
    ----------
    alpha : float or (G,) array
        Exponents (dimensionless).
    r_in, r_out : float
        f(r_in) = 1, f(r_out) = 0 [length].
    r : array
        Radii [length].
    lam_over_mu : float
        λ/μ (the profile depends on it through ν, module docstring).

    Returns
    -------
    (G, len(r)) array (a 1D array for a scalar ``alpha``).
    """
    nu = nu_of(lam_over_mu)
    scalar = np.ndim(alpha) == 0
    a = np.atleast_1d(np.asarray(alpha, float))[:, None]
    disc = np.sqrt((a + 2 * nu) ** 2 + 4 * (1 - nu * nu))
    sp, sm = 0.5 * (a + disc), 0.5 * (a - disc)
    lx = np.log(np.asarray(r, float) / r_in)[None, :]
    lX = math.log(r_out / r_in)
    # divided through by X^{s+}: no overflow for large |alpha| ln X
    e = np.exp((sm - sp) * lX)
    out = (np.exp(sp * lx) * e - np.exp(sm * lx)) / (e - 1.0)
    return out[0] if scalar else out


def two_zone_coefficients(r_p, ratio, r_in, r_out, lam_over_mu=1.0):
    r"""(A1, B1, A2, B2) of the unit-amplitude two-zone profile (module docstring).

    ``r_p`` [length] and ``ratio`` (core over outer moduli) broadcast to one shape; A
    [1], B [length²].  Zone 1 is :math:`[r_{in}, r_p]`, zone 2 :math:`[r_p, r_{out}]`.
    """
    nu_of(lam_over_mu)
    k = lam_over_mu + 1.0  # (lambda + mu) / mu, the traction's ratio of A to B/r^2 terms
    rp, c = np.broadcast_arrays(np.asarray(r_p, float), np.asarray(ratio, float))
    shape = rp.shape
    rp, c = rp.ravel(), c.ravel()
    M = np.zeros((len(rp), 3, 3))
    M[:, 0, 0], M[:, 0, 1] = r_in, 1.0 / r_in
    M[:, 1, 0], M[:, 1, 1], M[:, 1, 2] = rp, 1.0 / rp, -(rp - r_out**2 / rp)
    M[:, 2, 0], M[:, 2, 1], M[:, 2, 2] = c * k, -c / rp**2, -(k + r_out**2 / rp**2)
    rhs = np.zeros((len(rp), 3))
    rhs[:, 0] = 1.0
    sol = np.linalg.solve(M, rhs[..., None])[..., 0]
    A1, B1, A2 = sol.T
    return tuple(v.reshape(shape) for v in (A1, B1, A2, -A2 * r_out**2))


def two_zone_shape(r_p, ratio, r_in, r_out, r, lam_over_mu=1.0):
    """Unit-amplitude two-zone profile at radii ``r`` [length] for scalar r_p, ratio."""
    A1, B1, A2, B2 = (float(v) for v in two_zone_coefficients(r_p, ratio, r_in, r_out,
                                                              lam_over_mu))
    r = np.asarray(r, float)
    return np.where(r <= r_p, A1 * r + B1 / r, A2 * r + B2 / r)


def _two_zone_bins(edges, rp, A1, B1, A2, B2):
    """Exact area averages over bins of the piecewise A r + B/r: (G, bins)."""
    a, b = edges[:-1][None, :], edges[1:][None, :]
    rp = rp[:, None]

    def integral(A, B, lo, hi):  # ∫ (A r + B/r) r dr
        return A[:, None] * (hi**3 - lo**3) / 3 + B[:, None] * (hi - lo)

    lo1, hi1 = np.minimum(a, rp), np.minimum(b, rp)
    lo2, hi2 = np.maximum(a, rp), np.maximum(b, rp)
    return (integral(A1, B1, lo1, hi1) + integral(A2, B2, lo2, hi2)) / (0.5 * (b**2 - a**2))



def pressure_shape(r_table, pressure, r_in, r_out, r, lam_over_mu=1.0, tol=1e-7):
    r"""Unit-amplitude profile of the medium with :math:`\lambda,\mu \propto P(r)^{1/3}`.

    Parameters
    ----------
    r_table, pressure : (n,) arrays
        Radial profile of the local pressure: increasing radii [length] and P > 0
        [force/length] (its scale does not matter).  It is held constant beyond its
        ends, down to r_in and up to r_out, and interpolated by a cubic spline of
        ln P (:func:`~screening.continuum.material.tabulated`), which keeps the moduli positive.
    r_in, r_out : float
        f(r_in) = 1, f(r_out) = 0 [length].
    r : array
        Radii at which to evaluate [length].
    lam_over_mu : float
    tol : float
        Tolerance of :func:`~screening.continuum.radial.solve_radial`.  A spline through a
        measured table is only C², so the spectral solve converges algebraically
        (measured on an N = 45 000 run's table: 0.03 s to 1e-6, 0.4 s to 1e-8); the
        table itself is known to a few per cent, so 1e-7 is ample.

    Returns
    -------
    array of ``r``'s shape.
    """
    from screening.continuum.material import Material, tabulated
    from screening.continuum.radial import solve_radial

    q = require_finite("lam_over_mu", lam_over_mu)
    nu_of(q)
    rt, p = pressure_table(r_table, pressure)
    if rt[0] > r_in:
        rt, p = np.r_[r_in, rt], np.r_[p[0], p]
    if rt[-1] < r_out:
        rt, p = np.r_[rt, r_out], np.r_[p, p[-1]]
    # spline of ln P^(1/3): the moduli stay positive between the table's points
    h = tabulated(rt, np.log(p) / 3.0, name="pressure")

    def g(x):
        return np.exp(h(x))

    f = solve_radial(r_in, r_out, 1.0, material=Material(lam=lambda x: q * g(x), mu=g),
                     tol=tol)
    return f.displacement(np.asarray(r, float))


@dataclass(frozen=True)
class GradedFit:
    """Best fit of one graded or two-zone model.

    Attributes
    ----------
    model : str
        One of :data:`GRADED_MODELS`.
    params : dict
        ``alpha`` [1] (graded_power); ``r_p`` [length] and ``ratio`` [1] (two_zone);
        empty for graded_pressure.
    amplitude : float
        d(r_in) of the fitted curve [length].
    chi2 : float
        Weighted sum of squared residuals.
    n_params, dof : int
        Free parameters (the amplitude included when free); bins minus those.
    at_search_edge : bool
        A parameter sits at the end of its search range.
    """

    model: str
    params: dict
    amplitude: float
    chi2: float
    n_params: int
    dof: int
    at_search_edge: bool = False

    @property
    def chi2_dof(self):
        """χ² per degree of freedom (NaN without any)."""
        return self.chi2 / self.dof if self.dof > 0 else math.nan


def _vertex(c, k, last):
    """Parabolic vertex offsets (in grid steps) and values at minima ``k`` of rows of c."""
    rows = np.arange(len(c))
    km, kp = np.clip(k - 1, 0, last), np.clip(k + 1, 0, last)
    c0, c1, c2 = c[rows, km], c[rows, k], c[rows, kp]
    curv = c0 - 2 * c1 + c2
    inner = (k > 0) & (k < last) & np.isfinite(c0) & np.isfinite(c2) & (curv > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(inner, 0.5 * (c0 - c2) / np.where(inner, curv, 1.0), 0.0)
    return t, np.where(inner, c1 - 0.25 * (c0 - c2) * t, c1)


class GradedFitter:
    r"""Fits the graded and two-zone models to binned profiles on one set of bin edges.

    Parameters
    ----------
    edges : array
        Bin edges of the fitted range [length].
    r_in, r_out : float
        Scene radii [length].
    lam_over_mu : float
        λ/μ of the graded media (module docstring).
    pressure : (r, P) pair of arrays, optional
        Radial pressure profile [length], [force/length] for ``"graded_pressure"``
        (e.g. :func:`~screening.analysis.kappa.pressure.pressure_profile`); without it
        that model is not fitted.
    """

    def __init__(self, edges, r_in, r_out, lam_over_mu=1.0, pressure=None):
        self.edges = np.asarray(edges, float)
        self.r_in, self.r_out = float(r_in), float(r_out)
        self.lam_over_mu = float(lam_over_mu)
        nu_of(self.lam_over_mu)
        self.bins = Bins(self.edges)
        nodes = self.bins.nodes.ravel()
        n = int(round(ALPHA_MAX / ALPHA_STEP))
        self.alpha = ALPHA_STEP * np.arange(-n, n + 1)
        self.M_pow = self.bins.average(power_law_shape(self.alpha, self.r_in, self.r_out,
                                                       nodes, self.lam_over_mu))
        self.r_p = np.geomspace(self.edges[0], self.edges[-1], N_RP)
        self.log_ratio = np.linspace(-RATIO_LOG10_MAX, RATIO_LOG10_MAX, N_RATIO)
        RP, LC = np.meshgrid(self.r_p, self.log_ratio, indexing="ij")
        self.M_tz = self._tz_bins(RP.ravel(), 10.0 ** LC.ravel(), self.edges)
        self.M2_pow, self.M2_tz = self.M_pow**2, self.M_tz**2
        self.pressure = None
        self.M_p = None
        if pressure is not None:
            rt, p = pressure_table(*pressure)
            self.pressure = (rt, p)
            self.M_p = self.bins.average(pressure_shape(rt, p, self.r_in, self.r_out, nodes,
                                                        self.lam_over_mu))[None, :]

    @property
    def models(self):
        return GRADED_MODELS if self.M_p is not None else ("graded_power", "two_zone")

    def _tz_bins(self, rp, ratio, edges):
        coef = two_zone_coefficients(rp, ratio, self.r_in, self.r_out, self.lam_over_mu)
        return _two_zone_bins(np.asarray(edges, float), np.atleast_1d(rp), *coef)

    def _pow_at(self, a, y, w, d0):
        m = self.bins.of(lambda r: power_law_shape(a, self.r_in, self.r_out, r,
                                                   self.lam_over_mu))
        c, amp = _chi2_rows(m[None, :], y, w, d0)
        return float(c[0]), float(amp[0])

    def _tz_at(self, rp, log_ratio, y, w, d0):
        m = self._tz_bins(np.array([rp]), np.array([10.0 ** log_ratio]), self.edges)
        c, amp = _chi2_rows(m, y, w, d0)
        return float(c[0]), float(amp[0])

    def fit(self, y, err, d0=None):
        """Dict model -> :class:`GradedFit` for profile values y ± err [length]; ``d0``
        None (free amplitude) or the imposed d(r_in) [length]."""
        y, err = np.asarray(y, float), np.asarray(err, float)
        w = 1.0 / err**2
        n, free = len(y), int(d0 is None)
        out = {}
        # power law: grid, then Brent between the grid neighbours of the minimum
        c, amp = _chi2_rows(self.M_pow, y, w, d0)
        k = int(np.argmin(c))
        last = len(self.alpha) - 1
        lo, hi = self.alpha[max(k - 1, 0)], self.alpha[min(k + 1, last)]
        res = optimize.minimize_scalar(lambda a: self._pow_at(a, y, w, d0)[0], bounds=(lo, hi),
                                       method="bounded", options={"xatol": 1e-6})
        a_best = float(res.x) if res.fun <= c[k] else float(self.alpha[k])
        c_best, amp_best = self._pow_at(a_best, y, w, d0)
        out["graded_power"] = GradedFit("graded_power", {"alpha": a_best}, amp_best, c_best,
                                        1 + free, n - 1 - free, bool(k in (0, last)))
        # two zones: grid, then Nelder–Mead in (r_p, log10 ratio) inside the grid's box
        c, amp = _chi2_rows(self.M_tz, y, w, d0)
        k = int(np.argmin(c))
        i, j = np.unravel_index(k, (N_RP, N_RATIO))
        box = [(self.r_in * (1 + 1e-9), self.r_out * (1 - 1e-9)),
               (-RATIO_LOG10_MAX, RATIO_LOG10_MAX)]
        res = optimize.minimize(lambda v: self._tz_at(v[0], v[1], y, w, d0)[0],
                                x0=[self.r_p[i], self.log_ratio[j]], method="Nelder-Mead",
                                bounds=box, options={"xatol": 1e-3, "fatol": 1e-3})
        rp, lc = (float(res.x[0]), float(res.x[1])) if res.fun <= c[k] else \
            (float(self.r_p[i]), float(self.log_ratio[j]))
        c_best, amp_best = self._tz_at(rp, lc, y, w, d0)
        edge = bool(j in (0, N_RATIO - 1) or i in (0, N_RP - 1))
        out["two_zone"] = GradedFit("two_zone", {"r_p": rp, "ratio": 10.0 ** lc}, amp_best,
                                    c_best, 2 + free, n - 2 - free, edge)
        if self.M_p is not None:
            c, amp = _chi2_rows(self.M_p, y, w, d0)
            out["graded_pressure"] = GradedFit("graded_pressure", {}, float(amp[0]),
                                               float(c[0]), free, n - free)
        return out

    def fit_many(self, Y, E, d0=None):
        """Vectorised fits of many profiles (B, bins) ± (B, bins) on the grids.

        Returns
        -------
        dict
            model -> (chi2 (B,), params dict of (B,) arrays).
        """
        Y, W = np.asarray(Y, float), 1.0 / np.asarray(E, float) ** 2
        yWy, WY = np.sum(W * Y * Y, axis=1), W * Y

        def grid(M, M2):
            a, b = WY @ M.T, W @ M2.T
            with np.errstate(invalid="ignore", divide="ignore"):
                c = yWy[:, None] - a**2 / b if d0 is None else \
                    yWy[:, None] - 2 * d0 * a + d0**2 * b
            return np.where(np.isfinite(c), c, np.inf)

        out = {}
        c = grid(self.M_pow, self.M2_pow)
        k = np.argmin(c, axis=1)
        t, cmin = _vertex(c, k, c.shape[1] - 1)
        out["graded_power"] = (cmin, {"alpha": self.alpha[k] + t * ALPHA_STEP})
        c = grid(self.M_tz, self.M2_tz).reshape(len(Y), N_RP, N_RATIO)
        flat = np.argmin(c.reshape(len(Y), -1), axis=1)
        i, j = np.unravel_index(flat, (N_RP, N_RATIO))
        rows = np.arange(len(Y))
        ti, ci = _vertex(c[rows, :, j], i, N_RP - 1)      # along r_p at the best ratio
        tj, cj = _vertex(c[rows, i, :], j, N_RATIO - 1)   # along the ratio at the best r_p
        step_lr = self.log_ratio[1] - self.log_ratio[0]
        lrp = np.log(self.r_p)
        out["two_zone"] = (np.minimum(ci, cj),
                           {"r_p": np.exp(lrp[i] + ti * (lrp[1] - lrp[0])),
                            "ratio": 10.0 ** (self.log_ratio[j] + tj * step_lr)})
        if self.M_p is not None:
            out["graded_pressure"] = (grid(self.M_p, self.M_p**2)[:, 0], {})
        return out

    def curve(self, f: GradedFit, bins: Bins | None = None):
        """Bin means of the fitted curve ``f`` on these bins or on ``bins``."""
        b = bins or self.bins
        if f.model == "graded_power":
            return f.amplitude * b.of(lambda r: power_law_shape(
                f.params["alpha"], self.r_in, self.r_out, r, self.lam_over_mu))
        if f.model == "two_zone":
            return f.amplitude * self._tz_bins(np.array([f.params["r_p"]]),
                                               np.array([f.params["ratio"]]), b.edges)[0]
        return f.amplitude * b.of(lambda r: pressure_shape(*self.pressure, self.r_in,
                                                           self.r_out, r, self.lam_over_mu))
