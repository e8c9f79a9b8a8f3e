r"""The four candidate radial models and their weighted least-squares fit.

A binned profile :math:`\bar d_r(r_j) \pm \sigma_j` is fitted against

``"elastic"``
    Eq. 1 (classical elasticity with d = 0 at the node r_out).
``"elastic_compliant"``
    the general elastic solution :math:`A r + B/r` (a compliant wall: :math:`d(r_{out})`
    need not vanish).
``"screened"``
    Eq. 2 with :math:`\kappa^2 > 0` (dipole screening).
``"localised"``
    the :math:`\kappa^2 < 0` solution (I1/K1): monotone, more localised than elasticity.

Each model is predicted as the area average over its bin (4-point Gauss–Legendre in r,
weight r).  With a fixed amplitude the model has :math:`d(r_{in}) = d_0`; with a free
amplitude (``d0=None``) the amplitude is eliminated by variable projection.  κ is found
on a grid in :math:`\kappa r_{out}` (step 0.02, which resolves the resonance poles of
the fixed-amplitude model), then refined: by Brent's method for the data, by the vertex
of the parabola through the three grid points around the minimum for bootstrap
replicates (:meth:`ProfileFitter.fit` ``refine``).  Every length here is in the unit of
the positions; κ is searched in :math:`\kappa r_{out}`, so the fit is invariant under a
change of that unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special

from screening.continuum.theory import RadialSolution

__all__ = ["MODELS", "KAPPA_MODELS", "ModelFit", "Bins", "ProfileFitter", "unit_shape",
           "shape_grid"]

MODELS = ("elastic", "elastic_compliant", "screened", "localised")
KAPPA_MODELS = ("screened", "localised")
_GL_X, _GL_W = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class ModelFit:
    """Best fit of one candidate model to a binned profile.

    Attributes
    ----------
    model : str
        One of :data:`MODELS`.
    kappa2 : float
        Signed κ² [1/length²] (0 for the elastic models).
    amplitude : float
        d(r_in) of the fitted curve [length] (= d0 when fixed).
    coefficients : tuple
        (A [1], B [length²]) of A r + B/r for ``"elastic_compliant"``, else ().
    chi2 : float
        Weighted sum of squared residuals.
    n_params : int
        Free parameters.
    dof : int
        Bins minus free parameters.
    at_search_edge : bool
        κ families: the minimum sits at the upper end of the κ search.
    """

    model: str
    kappa2: float
    amplitude: float
    coefficients: tuple
    chi2: float
    n_params: int
    dof: int
    at_search_edge: bool = False

    @property
    def chi2_dof(self):
        """χ² per degree of freedom (NaN without any)."""
        return self.chi2 / self.dof if self.dof > 0 else math.nan


class Bins:
    """Bin-averaging operator: model values at Gauss nodes → area-weighted bin means.

    Parameters
    ----------
    edges : (B+1,) array
        Bin edges [length].
    """

    def __init__(self, edges):
        self.edges = np.asarray(edges, dtype=float)
        a, b = self.edges[:-1], self.edges[1:]
        self.nodes = (0.5 * (b - a)[:, None] * _GL_X + 0.5 * (a + b)[:, None])
        w = _GL_W * self.nodes
        self.weights = w / w.sum(axis=1, keepdims=True)
        self.quad = (b - a)[:, None] * 0.5 * _GL_W  # dr weights of the nodes

    def average(self, values):
        """Area-weighted bin means of ``values`` given at :attr:`nodes` (flattened)."""
        values = np.asarray(values, dtype=float)
        return np.sum(values.reshape(values.shape[:-1] + self.nodes.shape) * self.weights, -1)

    def of(self, f):
        """Bin means of the function ``f(r)``."""
        return self.average(f(self.nodes.ravel()))


def unit_shape(kappa2, r_in, r_out, r):
    """Unit-amplitude profile (d(r_in) = 1) at radii ``r``; NaN on a resonance."""
    return RadialSolution(r_in, r_out, 1.0, kappa2, on_resonance="nan").displacement(r)


def _chi2_rows(M, y, w, d0, M2=None):
    """χ² and amplitude for each row of M (bin-averaged unit shapes; M2 = M², if known):
    amplitude d0, or free (None)."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        if d0 is None:
            mwy, mwm = M @ (w * y), (M * M if M2 is None else M2) @ w
            chi2 = np.sum(w * y * y) - mwy**2 / mwm
            amp = mwy / mwm
        else:
            chi2 = np.sum(w * (y[None, :] - d0 * M) ** 2, axis=1)
            amp = np.full(len(M), d0)
    chi2 = np.where(np.isfinite(chi2), chi2, np.inf)
    return chi2, amp


def shape_grid(sign, kappa, r_in, r_out, r):
    """Unit-amplitude profiles for many κ at once: (len(kappa), len(r)) array.

    Eq. 2 (``sign`` +1) or its κ² = −q² form (``sign`` −1, exponentially scaled Bessel
    functions, so large q r_out does not overflow); NaN where the denominator vanishes
    (a resonance).  Agrees with :class:`~screening.continuum.theory.RadialSolution` (tested).
    """
    k = np.asarray(kappa, float)[:, None]
    r = np.asarray(r, float)[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        if sign > 0:
            jo, yo = special.j1(k * r_out), special.y1(k * r_out)
            num = special.y1(k * r) * jo - special.j1(k * r) * yo
            den = special.y1(k * r_in) * jo - special.j1(k * r_in) * yo
        else:
            io, ko = special.ive(1, k * r_out), special.kve(1, k * r_out)
            num = (special.kve(1, k * r) * io * np.exp(-k * (r - r_in))
                   - special.ive(1, k * r) * ko * np.exp(-k * (2 * r_out - r - r_in)))
            den = (special.kve(1, k * r_in) * io
                   - special.ive(1, k * r_in) * ko * np.exp(-2 * k * (r_out - r_in)))
        out = num / den
    return np.where(np.isfinite(out), out, np.nan)


class _Family:
    """Grid of bin-averaged unit shapes of one κ family (sign of κ²)."""

    def __init__(self, sign, s, bins, r_in, r_out):
        self.sign, self.s, self.bins = sign, s, bins
        self.r_in, self.r_out = r_in, r_out
        self.M = bins.average(shape_grid(sign, s / r_out, r_in, r_out, bins.nodes.ravel()))
        self.M2 = self.M * self.M

    def kappa2(self, s):
        return self.sign * (s / self.r_out) ** 2

    def _at(self, s, y, w, d0):
        m = self.bins.of(lambda r: unit_shape(self.kappa2(s), self.r_in, self.r_out, r))
        c, a = _chi2_rows(m[None, :], y, w, d0)
        return float(c[0]), float(a[0])

    def best(self, y, w, d0, refine=True):
        chi2, amp = _chi2_rows(self.M, y, w, d0, self.M2)
        k = int(np.argmin(chi2))
        last = len(self.s) - 1
        if refine:
            lo, hi = self.s[max(k - 1, 0)], self.s[min(k + 1, last)]
            res = optimize.minimize_scalar(lambda s: self._at(s, y, w, d0)[0], bounds=(lo, hi),
                                           method="bounded", options={"xatol": 1e-7 * hi})
            s_best = res.x if res.fun <= chi2[k] else self.s[k]
            c_best, a_best = self._at(s_best, y, w, d0)
            if not np.isfinite(c_best) or c_best > chi2[k]:
                s_best, c_best, a_best = self.s[k], chi2[k], amp[k]
        else:
            s_best, c_best, a_best = self.s[k], chi2[k], amp[k]
            if 0 < k < last and np.all(np.isfinite(chi2[k - 1:k + 2])):
                c0, c1, c2 = chi2[k - 1:k + 2]
                curv = c0 - 2 * c1 + c2
                if curv > 0:
                    t = 0.5 * (c0 - c2) / curv  # vertex offset in grid steps, |t| <= 1/2
                    s_best = self.s[k] + t * (self.s[k + 1] - self.s[k])
                    c_best = c1 - 0.25 * (c0 - c2) * t
                    j = k + (1 if t > 0 else -1)
                    a_best = amp[k] + abs(t) * (amp[j] - amp[k])
        return self.kappa2(s_best), float(a_best), float(c_best), bool(k == last)


class ProfileFitter:
    r"""Fits the four models to binned profiles sharing one set of bin edges.

    Parameters
    ----------
    edges : array
        Bin edges of the fitted range [length].
    r_in, r_out : float
        Scene radii: the amplitude is d(r_in), the node d = 0 is at r_out [length].
    kappa_r_out_max : float, optional
        Upper end of the κ search in units of 1/r_out.  Default: half the bin Nyquist
        limit, :math:`\pi r_{out}/(4\Delta r)`, capped at 400.
    step : float
        Grid step of the κ search in units of 1/r_out.
    """

    def __init__(self, edges, r_in, r_out, kappa_r_out_max=None, step=0.02):
        self.edges = np.asarray(edges, dtype=float)
        self.r_in, self.r_out = float(r_in), float(r_out)
        self.bins = Bins(self.edges)
        width = float(np.min(np.diff(self.edges)))
        s_max = kappa_r_out_max or min(math.pi * self.r_out / (4 * width), 400.0)
        s = np.arange(step, s_max + step, step)
        self.families = {"screened": _Family(1, s, self.bins, self.r_in, self.r_out),
                         "localised": _Family(-1, s, self.bins, self.r_in, self.r_out)}
        nodes = self.bins.nodes.ravel()
        self.eq1 = self.bins.average(unit_shape(0.0, self.r_in, self.r_out, nodes))
        self.lin = np.stack([self.bins.average(nodes), self.bins.average(1.0 / nodes)])

    def fit(self, y, err, d0=None, refine=True):
        """Dict model -> :class:`ModelFit` for profile values y ± err [length].

        ``d0`` None: free amplitude; else the imposed d(r_in) [length].  ``refine``:
        Brent refinement of κ (else the parabolic vertex on the grid, for bootstrap
        replicates).
        """
        y, err = np.asarray(y, float), np.asarray(err, float)
        w = 1.0 / err**2
        n = len(y)
        free = d0 is None
        out = {}
        chi2, amp = _chi2_rows(self.eq1[None, :], y, w, d0)
        out["elastic"] = ModelFit("elastic", 0.0, float(amp[0]), (), float(chi2[0]),
                                  int(free), n - int(free))
        # A r + B/r; with d0 fixed, A r_in + B / r_in = d0 leaves one parameter.
        if free:
            X = self.lin.T * np.sqrt(w)[:, None]
            coef, *_ = np.linalg.lstsq(X, y * np.sqrt(w), rcond=None)
        else:
            base = d0 * self.r_in * self.lin[1]              # d0 r_in / r
            dirn = self.lin[0] - self.r_in**2 * self.lin[1]  # r - r_in²/r
            A = np.sum(w * dirn * (y - base)) / np.sum(w * dirn * dirn)
            coef = np.array([A, d0 * self.r_in - A * self.r_in**2])
        resid = y - coef @ self.lin
        A, B = float(coef[0]), float(coef[1])
        out["elastic_compliant"] = ModelFit("elastic_compliant", 0.0,
                                            A * self.r_in + B / self.r_in, (A, B),
                                            float(np.sum(w * resid**2)), 1 + int(free),
                                            n - 1 - int(free))
        for name, fam in self.families.items():
            k2, a, c, edge = fam.best(y, w, d0, refine)
            out[name] = ModelFit(name, k2, a, (), c, 1 + int(free), n - 1 - int(free), edge)
        return out

    def fit_many(self, Y, E, d0=None):
        """Vectorised fit of many profiles (bootstrap replicates) on the κ grid.

        Parameters
        ----------
        Y, E : (B, bins) arrays
            Profile values and errors [length].
        d0 : float or None
            Imposed amplitude, or None (free).

        Returns
        -------
        dict
            model -> (chi2, kappa2) arrays of shape (B,); κ at the parabolic vertex of
            the grid minimum (as ``fit(..., refine=False)``).
        """
        from screening.blas import one_blas_thread

        # (B, bins) x (bins, grid) products: with another job on the cores a
        # multithreaded BLAS was measured 10x slower on them than one thread
        with one_blas_thread():
            return self._fit_many(Y, E, d0)

    def _fit_many(self, Y, E, d0):
        Y, W = np.asarray(Y, float), 1.0 / np.asarray(E, float) ** 2
        yWy = np.sum(W * Y * Y, axis=1)
        WY = W * Y
        out = {}

        def grid(M, M2):
            a, b = WY @ M.T, W @ M2.T   # (B, G)
            with np.errstate(invalid="ignore", divide="ignore"):
                c = yWy[:, None] - a**2 / b if d0 is None else yWy[:, None] - 2 * d0 * a + d0**2 * b
            return np.where(np.isfinite(c), c, np.inf)

        out["elastic"] = (grid(self.eq1[None, :], self.eq1[None, :] ** 2)[:, 0], np.zeros(len(Y)))
        if d0 is None:
            X0, X1 = self.lin
            a00, a01, a11 = W @ (X0 * X0), W @ (X0 * X1), W @ (X1 * X1)
            b0, b1 = WY @ X0, WY @ X1
            det = a00 * a11 - a01**2
            # a replicate whose weights cannot tell r from 1/r (det = 0) has no compliant
            # fit: its χ² is infinite below, as for the grid families
            with np.errstate(invalid="ignore", divide="ignore"):
                A, B = (a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det
        else:
            base = d0 * self.r_in * self.lin[1]
            dirn = self.lin[0] - self.r_in**2 * self.lin[1]
            A = ((W * (Y - base)) @ dirn) / (W @ (dirn * dirn))
            B = d0 * self.r_in - A * self.r_in**2
        with np.errstate(invalid="ignore"):
            res = Y - A[:, None] * self.lin[0] - B[:, None] * self.lin[1]
            c = np.sum(W * res * res, axis=1)
        out["elastic_compliant"] = (np.where(np.isfinite(c), c, np.inf), np.zeros(len(Y)))
        rows = np.arange(len(Y))
        for name, fam in self.families.items():
            c = grid(fam.M, fam.M2)
            k = np.argmin(c, axis=1)
            last = c.shape[1] - 1
            km, kp = np.clip(k - 1, 0, last), np.clip(k + 1, 0, last)
            c0, c1, c2 = c[rows, km], c[rows, k], c[rows, kp]
            curv = c0 - 2 * c1 + c2
            inner = (k > 0) & (k < last) & np.isfinite(c0) & np.isfinite(c2) & (curv > 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                t = np.where(inner, 0.5 * (c0 - c2) / np.where(inner, curv, 1.0), 0.0)
            step = fam.s[1] - fam.s[0]
            out[name] = (np.where(inner, c1 - 0.25 * (c0 - c2) * t, c1),
                         fam.kappa2(fam.s[k] + t * step))
        return out

    def curve(self, f: ModelFit, bins: Bins | None = None):
        """Bin means of the fitted curve ``f`` on this fitter's bins or on ``bins``."""
        b = bins or self.bins
        if f.model == "elastic_compliant":
            A, B = f.coefficients
            return b.of(lambda r: A * r + B / r)
        return f.amplitude * b.of(lambda r: unit_shape(f.kappa2, self.r_in, self.r_out, r))
