r"""κ from a displacement field: profile fit, dipole ratio, combined estimate.

Two estimators, as in the paper, both on the angular profile of the radial
displacement after the rigid rotation is removed (:mod:`screening.coarse`):

**Fit** (:class:`ProfileFitter`, :func:`select_model`).  Weighted least squares of the binned profile
:math:`\bar d_r(r_j) \pm \sigma_j` against four candidate models, each predicted as the
area average over its bin (4-point Gauss–Legendre in r, weight r):

``"elastic"``
    Eq. 1 (classical elasticity with d = 0 at the wall).
``"elastic_compliant"``
    the general elastic solution :math:`A r + B/r` (the wall is compliant, so
    :math:`d(r_{out})` need not vanish).
``"screened"``
    Eq. 2 with :math:`\kappa^2 > 0` (dipole screening).
``"localised"``
    the :math:`\kappa^2 < 0` solution (I1/K1): monotone, more localised than elasticity.

With ``d0="fixed"`` the amplitude is the imposed :math:`d(r_{in}) = d_0`; with
``d0="free"`` it is a fitted parameter, eliminated by variable projection.  κ is found
by a global search on a grid in :math:`\kappa r_{out}` (resolving the resonance poles of
the fixed-amplitude model) and refined by Brent's method between the neighbouring grid
points.  Model selection: each alternative is compared with ``"elastic"`` by an F-test
of the χ² reduction per extra parameter against the residual variance of the
alternative (:math:`F = \Delta\chi^2/\Delta k \,/\, (\chi^2/\nu)`, which stays valid
when the bin errors are under- or over-estimated); alternatives significant at
``alpha`` (default 0.01) compete on χ² (all have the same number of parameters) and the
best one is the verdict, otherwise ``"elastic"``.  With at least 20 bootstrap
replicates a κ model must also have :math:`|\kappa^2|` at least 2.58 (for α = 0.01)
times its bootstrap error: the F-test treats bins as independent, while real non-affine
noise is correlated over angular sectors.  The score is the F-test p-value of
the verdict against ``"elastic"`` (for ``"elastic"``: the smallest p of the
alternatives).

**Dipole** (:class:`DipoleWindows`).  On circles,
:math:`\oint\nabla(\nabla\cdot d)\cdot n\,dl = -\kappa^2\oint d\cdot n\,dl`.  With
:math:`g(r)` the angular mean of :math:`d_r`, the displacement flux is
:math:`\Phi = 2\pi r g` and the dipole flux is
:math:`2\pi r\,(g'' + g'/r - g/r^2)`.  Weighting both with a smooth window
:math:`\phi(r)` vanishing with its derivative at both ends and integrating by parts
twice moves every derivative onto the window:

.. math:: \kappa^2_\phi = -\frac{\int g\,(\phi'' + \phi'/r - \phi/r^2)\, r\,dr}
                                {\int g\,\phi\, r\,dr},

the window-averaged ratio of the two line integrals of the coarse-grained field,
computed from the fine-binned profile without differentiating noisy data.  Several
overlapping windows over the stated range give the local ratio against r (the paper's
Fig. 4); the aggregate is the least-squares slope :math:`-\sum N_j\Phi_j/\sum\Phi_j^2`.

**Uncertainty**: bootstrap over angular sectors (default 16 sectors, 200 replicates):
sectors are resampled with replacement and every estimator is recomputed, which keeps
the angular correlations of the non-affine noise.  The combined estimate is the
inverse-variance weighted mean of the signed κ² of the two methods, its error inflated
by the Birge ratio when they disagree.

**Which radius plays r_in** for an inflation run: the radius of the first layer of disk
centres, :math:`r_{in} = r_c + \bar a` (central-disk radius plus the mean disk radius),
because those are the material points whose displacement is the imposed
:math:`d_0 = r_c^{after} - r_c`; the continuum description starts there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from . import coarse
from .errors import ParameterError, require_annulus, require_finite, require_positive
from .theory import RadialSolution

__all__ = ["MODELS", "ModelFit", "ProfileFitter", "select_model", "DipoleWindows",
           "KappaOptions", "estimate", "fe_cross_check", "load_inflation", "inject_screened"]

MODELS = ("elastic", "elastic_compliant", "screened", "localised")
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
        (A, B) of A r + B/r for ``"elastic_compliant"``, else ().
    chi2 : float
        Weighted sum of squared residuals.
    n_params : int
        Free parameters.
    dof : int
        Bins minus free parameters.
    """

    model: str
    kappa2: float
    amplitude: float
    coefficients: tuple
    chi2: float
    n_params: int
    dof: int

    @property
    def chi2_dof(self):
        return self.chi2 / self.dof if self.dof > 0 else math.nan


class _Bins:
    """Bin-averaging operator: model values at Gauss nodes → area-weighted bin means."""

    def __init__(self, edges):
        a, b = edges[:-1], edges[1:]
        self.nodes = (0.5 * (b - a)[:, None] * _GL_X + 0.5 * (a + b)[:, None])
        w = _GL_W * self.nodes
        self.weights = w / w.sum(axis=1, keepdims=True)

    def average(self, values):
        return np.sum(values.reshape(values.shape[:-1] + self.nodes.shape) * self.weights, -1)


def _shape(kappa2, r_in, r_out, nodes):
    """Unit-amplitude profile (d(r_in) = 1) at the nodes; NaN on a resonance."""
    return RadialSolution(r_in, r_out, 1.0, kappa2, on_resonance="nan").displacement(nodes)


def _chi2_profile(M, y, w, d0):
    """χ² for each row of M (bin-averaged unit shapes): amplitude d0, or free (None)."""
    with np.errstate(invalid="ignore", over="ignore"):
        if d0 is None:
            mwy, mwm = M @ (w * y), (M * M) @ w
            chi2 = np.sum(w * y * y) - mwy**2 / mwm
            amp = mwy / mwm
        else:
            chi2 = np.sum(w * (y[None, :] - d0 * M) ** 2, axis=1)
            amp = np.full(len(M), d0)
    chi2 = np.where(np.isfinite(chi2), chi2, np.inf)
    return chi2, amp


@dataclass
class _Family:
    """Grid of unit shapes for one κ family, reused across bootstrap replicates."""

    sign: int
    s: np.ndarray
    M: np.ndarray
    bins: _Bins
    r_in: float
    r_out: float

    def kappa2(self, s):
        return self.sign * (s / self.r_out) ** 2

    def best(self, y, w, d0):
        chi2, _ = _chi2_profile(self.M, y, w, d0)
        k = int(np.argmin(chi2))
        lo, hi = self.s[max(k - 1, 0)], self.s[min(k + 1, len(self.s) - 1)]

        def objective(s):
            m = self.bins.average(_shape(self.kappa2(s), self.r_in, self.r_out,
                                         self.bins.nodes.ravel()))
            return float(_chi2_profile(m[None, :], y, w, d0)[0][0])

        res = optimize.minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-7 * hi})
        s_best, c_best = (res.x, res.fun) if res.fun <= chi2[k] else (self.s[k], chi2[k])
        m = self.bins.average(_shape(self.kappa2(s_best), self.r_in, self.r_out,
                                     self.bins.nodes.ravel()))
        _, amp = _chi2_profile(m[None, :], y, w, d0)
        return self.kappa2(s_best), float(amp[0]), float(c_best), s_best >= self.s[-1]


class ProfileFitter:
    r"""Fits the four models to binned profiles sharing one set of bin edges.

    Parameters
    ----------
    edges : array
        Bin edges of the fitted range [length].
    r_in, r_out : float
        Scene radii: d = d0 at r_in, the wall at r_out [length].
    kappa_r_out_max : float, optional
        Upper end of the κ search in units of 1/r_out.  Default: half the bin Nyquist
        limit, :math:`\pi r_{out}/(4\Delta r)`, capped at 400.
    """

    def __init__(self, edges, r_in, r_out, kappa_r_out_max=None, step=0.02):
        self.edges = np.asarray(edges, dtype=float)
        self.r_in, self.r_out = float(r_in), float(r_out)
        self.bins = _Bins(self.edges)
        width = float(np.min(np.diff(self.edges)))
        s_max = kappa_r_out_max or min(math.pi * r_out / (4 * width), 400.0)
        s = np.arange(step, s_max + step, step)
        nodes = self.bins.nodes.ravel()
        self.families = {}
        for name, sign in (("screened", 1), ("localised", -1)):
            M = np.array([self.bins.average(_shape(sign * (si / r_out) ** 2, r_in, r_out,
                                                   nodes)) for si in s])
            self.families[name] = _Family(sign, s, M, self.bins, self.r_in, self.r_out)
        self.eq1 = self.bins.average(_shape(0.0, r_in, r_out, nodes))
        self.lin = np.stack([self.bins.average(nodes), self.bins.average(1.0 / nodes)])

    def fit(self, y, err, d0=None):
        """Dict model -> :class:`ModelFit` for profile values y ± err (d0 None: free)."""
        y, err = np.asarray(y, float), np.asarray(err, float)
        w = 1.0 / err**2
        n = len(y)
        free = d0 is None
        out = {}
        chi2, amp = _chi2_profile(self.eq1[None, :], y, w, d0)
        out["elastic"] = ModelFit("elastic", 0.0, float(amp[0]), (), float(chi2[0]),
                                  int(free), n - int(free))
        # A r + B/r; with d0 fixed, A r_in + B / r_in = d0 leaves one parameter.
        if free:
            X = self.lin.T * np.sqrt(w)[:, None]
            coef, *_ = np.linalg.lstsq(X, y * np.sqrt(w), rcond=None)
        else:
            base = d0 * self.r_in * self.lin[1]         # d0 r_in / r
            dirn = self.lin[0] - self.r_in**2 * self.lin[1]  # r - r_in²/r
            A = np.sum(w * dirn * (y - base)) / np.sum(w * dirn * dirn)
            coef = np.array([A, d0 * self.r_in - A * self.r_in**2])
        resid = y - coef @ self.lin
        A, B = float(coef[0]), float(coef[1])
        out["elastic_compliant"] = ModelFit("elastic_compliant", 0.0, A * self.r_in + B / self.r_in,
                                            (A, B), float(np.sum(w * resid**2)), 1 + int(free),
                                            n - 1 - int(free))
        self.at_edge = {}
        for name, fam in self.families.items():
            k2, a, c, edge = fam.best(y, w, d0)
            self.at_edge[name] = edge
            out[name] = ModelFit(name, k2, a, (), c, 1 + int(free), n - 1 - int(free))
        return out


def select_model(fits, alpha=0.01, kappa2_err=None):
    r"""Verdict and score (see the module docstring): (model, p_value, p_values).

    ``kappa2_err`` (optional, per κ family: {"screened": σ, "localised": σ}) are
    bootstrap errors of κ²; a κ family then also needs :math:`|\kappa^2| \ge z\sigma`
    with z the two-sided normal quantile of ``alpha`` (2.58 for 0.01).  The F-test treats
    the bins as independent; the sector bootstrap keeps the angular correlations of
    real non-affine noise, which can make a χ² improvement look far more significant
    than the scatter between sectors allows.
    """
    null = fits["elastic"]
    pvals = {}
    for name in ("elastic_compliant", "screened", "localised"):
        alt = fits[name]
        dk = alt.n_params - null.n_params
        if alt.dof <= 0 or dk <= 0:
            pvals[name] = 1.0
            continue
        F = max(null.chi2 - alt.chi2, 0.0) / dk / max(alt.chi2 / alt.dof, 1e-300)
        pvals[name] = float(stats.f.sf(F, dk, alt.dof))
    z = stats.norm.isf(alpha / 2)
    significant = []
    for m, p in pvals.items():
        if p >= alpha:
            continue
        err = (kappa2_err or {}).get(m)
        if err is not None and np.isfinite(err) and abs(fits[m].kappa2) < z * err:
            continue
        significant.append(m)
    if not significant:
        return "elastic", min(pvals.values()), pvals
    best = min(significant, key=lambda m: fits[m].chi2)
    return best, pvals[best], pvals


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
        bins = _Bins(self.edges)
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
        """(dipole, displacement) window integrals ×2π for bin means g."""
        g = np.nan_to_num(np.asarray(g, dtype=float))
        return 2 * np.pi * (self.I_L @ g), 2 * np.pi * (self.I_phi @ g)

    def kappa2(self, g):
        """Aggregate signed κ² (least-squares slope) and the local ratios per window."""
        N, P = self.fluxes(g)
        with np.errstate(invalid="ignore", divide="ignore"):
            local = -N / P
        return float(-np.sum(N * P) / np.sum(P * P)), local


def _require_range(name, lo, hi, r_in, r_out):
    if not (r_in <= lo < hi <= r_out):
        raise ParameterError(name, f"must satisfy r_in <= r_min < r_max <= r_out, got "
                                   f"[{lo}, {hi}] in [{r_in}, {r_out}]")


@dataclass(frozen=True)
class KappaOptions:
    """Settings of :func:`estimate` (all lengths in the unit of the positions).

    Attributes
    ----------
    method : {"both", "fit", "dipole"}
    d0_mode : {"free", "fixed"}
        Amplitude of the fitted models: a free parameter (default: the first disk layers
        next to the inflated disk are not linear-elastic, so the imposed d0 at r_in is
        not the amplitude of the linear far field — measured on an N = 45 000, P = 50
        run, fixing it pushes Eq. 1 to χ²/dof = 54 where a free amplitude gives 2.1), or
        the imposed d0.
    bins : int or None
        Bins of the fitted profile over [r_min, r_max]; None: as many as keep each bin
        at least one disk diameter (1.1) wide and 30 particles full, at most 30.
    r_min, r_max : float or None
        Analysed range; default r_in + 2 disk diameters (the first layers next to the
        inflated disk are not linear-elastic) and r_out - 1.
    exclude_layers : tuple of float
        Extra exclusions next to r_in [length] for the robustness scan of the verdict.
    dipole_bin_width : float
        Fine bins of the dipole estimator [length].
    windows : int
        Sliding windows for the local dipole ratio against r (Fig. 4).
    sectors, bootstrap, seed : int
        Angular sectors, bootstrap replicates, random seed.
    alpha : float
        Significance level of the model selection.
    fe_check : bool
        Solve the screened and the elastic FE problems and compare them with the
        coarse-grained 2D field (:func:`fe_cross_check`).
    cg_width : float
        Kernel width of that coarse-grained field [length].
    """

    method: str = "both"
    d0_mode: str = "free"
    bins: int | None = None
    r_min: float | None = None
    r_max: float | None = None
    exclude_layers: tuple = (0.0, 5.0, 10.0)
    dipole_bin_width: float = 1.0
    windows: int = 8
    sectors: int = 16
    bootstrap: int = 200
    seed: int = 0
    alpha: float = 0.01
    fe_check: bool = True
    cg_width: float = 3.0

    def __post_init__(self):
        if self.method not in ("both", "fit", "dipole"):
            raise ParameterError("method", f"must be fit, dipole or both, got {self.method!r}")
        if self.d0_mode not in ("fixed", "free"):
            raise ParameterError("d0", f"must be fixed or free, got {self.d0_mode!r}")
        if self.bins is not None and (int(self.bins) != self.bins or self.bins < 4):
            raise ParameterError("bins", f"must be an integer >= 4, got {self.bins!r}")
        if self.sectors < 4:
            raise ParameterError("sectors", f"must be >= 4, got {self.sectors}")
        if self.bootstrap < 0:
            raise ParameterError("bootstrap", f"must be >= 0, got {self.bootstrap}")
        if not 0 < self.alpha < 1:
            raise ParameterError("alpha", f"must be in (0, 1), got {self.alpha}")
        require_positive("dipole_bin_width", self.dipole_bin_width)
        require_positive("cg_width", self.cg_width)


def _kappa_of(kappa2):
    return math.sqrt(kappa2) if kappa2 >= 0 else None


def _signed_err(values):
    v = np.asarray([x for x in values if np.isfinite(x)])
    return float(np.std(v, ddof=1)) if len(v) > 1 else math.nan


def _kappa_err(kappa2, kappa2_err):
    """Error of κ = sqrt(κ²) from that of κ² (None for κ² < 0)."""
    if kappa2 is None or not np.isfinite(kappa2_err) or kappa2 < 0:
        return None
    if kappa2 == 0:
        return math.sqrt(kappa2_err)
    return kappa2_err / (2 * math.sqrt(kappa2))


def estimate(x_before, x_after, r_in, r_out, d0, options: KappaOptions | None = None,
             progress=None):
    r"""κ by fit and by dipoles, with bootstrap errors and the model verdict.

    Parameters
    ----------
    x_before, x_after : (N, 2) arrays
        Particle positions before and after inflation [length], centre at the origin.
    r_in : float
        Radius where d0 is imposed (for an inflation run: r_c + mean disk radius).
    r_out : float
        Radius where d = 0 [length] (for an inflation run: wall radius − mean disk
        radius, the layer of centres touching the wall).
    d0 : float
        Imposed radial displacement at r_in [length].
    options : KappaOptions
        Settings; defaults if None.
    progress : callable, optional
        Called as progress(i, total) during the bootstrap.

    Returns
    -------
    dict
        JSON-able result (see the ``screening kappa`` contract): ``model``, ``kappa``,
        ``kappa2``, ``kappa_err``, ``fit``, ``dipole``, ``fe_residual``, plus
        ``combined``, ``profile``, ``rotation_removed``, ``range_scan``, ``fe_check`` and
        the settings.
    """
    o = options or KappaOptions()
    r_in, r_out = require_annulus(r_in, r_out)
    d0 = require_finite("d0", d0)
    r_min = r_in + 2.2 if o.r_min is None else float(o.r_min)
    r_max = r_out - 1.0 if o.r_max is None else float(o.r_max)
    _require_range("r_min/r_max", r_min, r_max, r_in, r_out)
    d, phi = coarse.remove_rigid_rotation(x_before, x_after)
    r, theta, d_r, d_t = coarse.polar(x_before, d)
    d0_fit = d0 if o.d0_mode == "fixed" else None

    n_range = int(np.count_nonzero((r >= r_min) & (r <= r_max)))
    bins = o.bins or int(max(4, min(30, (r_max - r_min) // 1.1, n_range // 30)))
    edges = coarse.bin_edges(r_min, r_max, bins=bins)
    sums = coarse.sector_sums(r, theta, (d_r, d_t), edges, o.sectors)
    if np.any(sums[0].sum(axis=0) < 3):
        raise ParameterError("bins", f"too many for the data: some of the {bins} bins in "
                                     f"[{r_min:.3g}, {r_max:.3g}] hold fewer than 3 particles")
    prof = coarse.profile_from_sums(edges, *sums)
    fine = coarse.bin_edges(r_min, r_max, width=o.dipole_bin_width)
    fsums = coarse.sector_sums(r, theta, (d_r, d_t), fine, o.sectors)
    windows = DipoleWindows.multiscale(fine)
    sliding = DipoleWindows.sliding(fine, o.windows)

    fitter = ProfileFitter(edges, r_in, r_out)

    def run_fit(p, f=fitter):
        # A bin with identical values (exact synthetic data) has zero scatter: floor it.
        err = np.maximum(p.d_r_err, 1e-12 * max(np.max(np.abs(p.d_r)), 1e-300))
        return f.fit(p.d_r, err, d0_fit)

    fits = run_fit(prof)
    fprof = coarse.profile_from_sums(fine, *fsums)
    dip_k2, _ = windows.kappa2(fprof.d_r)
    _, dip_local = sliding.kappa2(fprof.d_r)
    dip_N, dip_P = sliding.fluxes(fprof.d_r)

    # Bootstrap over angular sectors (the same draws serve the range scan below).
    rng = np.random.default_rng(o.seed)
    draws = [np.bincount(rng.integers(0, o.sectors, o.sectors), minlength=o.sectors)
             for _ in range(o.bootstrap)]
    boot_fit = {m: [] for m in ("screened", "localised")}
    boot_choice, boot_dip, boot_slide = [], [], []
    for i, wts in enumerate(draws):
        if o.method in ("both", "fit"):
            bp = coarse.profile_from_sums(edges, *sums, weights=wts)
            if np.all(np.isfinite(bp.d_r)):  # every bin still populated
                bf = run_fit(bp)
                boot_choice.append(select_model(bf, o.alpha)[0])
                for m in boot_fit:
                    boot_fit[m].append(bf[m].kappa2)
        if o.method in ("both", "dipole"):
            g = coarse.profile_from_sums(fine, *fsums, weights=wts).d_r
            boot_dip.append(windows.kappa2(g)[0])
            boot_slide.append(sliding.fluxes(g)[0])
        if progress:
            progress(i + 1, o.bootstrap)

    family_err = {m: _signed_err(v) for m, v in boot_fit.items()} if o.bootstrap >= 20 else None
    model, score, pvals = select_model(fits, o.alpha, family_err)
    best_kappa_model = model if model in ("screened", "localised") else min(
        ("screened", "localised"), key=lambda m: fits[m].chi2)
    fit_k2 = fits[best_kappa_model].kappa2
    fit_k2_err = _signed_err(boot_fit[best_kappa_model])
    fit_block = {
        "model": model,
        "kappa2": fit_k2,
        "kappa": _kappa_of(fit_k2),
        "kappa2_err": fit_k2_err,
        "kappa_err": _kappa_err(fit_k2, fit_k2_err),
        "kappa_model": best_kappa_model,
        "kappa_at_search_edge": bool(fitter.at_edge[best_kappa_model]),
        "score": score,
        "test": f"F-test against 'elastic', alpha={o.alpha}"
                + (", and |kappa2| >= z(alpha) x bootstrap error" if family_err else ""),
        "p_values": pvals,
        "chi2": {m: f.chi2 for m, f in fits.items()},
        "chi2_dof": {m: f.chi2_dof for m, f in fits.items()},
        "amplitude": {m: f.amplitude for m, f in fits.items()},
        "elastic_compliant_coefficients": list(fits["elastic_compliant"].coefficients),
        "bootstrap_model_frequency": {m: boot_choice.count(m) / max(len(boot_choice), 1)
                                      for m in MODELS},
        "range": [r_min, r_max],
        "bins": bins,
        "d0": o.d0_mode,
    }
    dip_err = _signed_err(boot_dip)
    dip_block = {
        "kappa2": dip_k2, "kappa": _kappa_of(dip_k2), "kappa2_err": dip_err,
        "kappa_err": _kappa_err(dip_k2, dip_err), "range": [r_min, r_max],
        "window_centres": sliding.centres, "window_half_width": sliding.halves,
        "local_kappa2": dip_local, "dipole_flux": dip_N, "displacement_flux": dip_P,
        "dipole_flux_err": np.std(boot_slide, axis=0, ddof=1) if len(boot_slide) > 1
        else np.full(len(dip_N), np.nan),
        "method": "weak-form ratio of window-weighted dipole and displacement fluxes; "
                  "aggregate over one full-range and two half-range windows",
    }

    # Combined: inverse-variance mean of the signed κ², Birge-inflated.
    parts = []
    if o.method in ("both", "fit"):
        parts.append((fit_k2, fit_k2_err))
    if o.method in ("both", "dipole"):
        parts.append((dip_k2, dip_err))
    vals = np.array([p[0] for p in parts])
    errs = np.array([p[1] for p in parts])
    if np.all(np.isfinite(errs)) and np.all(errs > 0):
        w = 1 / errs**2
        comb = float(np.sum(w * vals) / np.sum(w))
        comb_err = float(1 / math.sqrt(np.sum(w)))
        if len(vals) > 1:
            birge = math.sqrt(np.sum(w * (vals - comb) ** 2) / (len(vals) - 1))
            comb_err *= max(1.0, birge)
    else:
        comb, comb_err = float(np.mean(vals)), math.nan

    if o.method == "dipole":
        verdict = "screened" if dip_k2 > 0 and dip_k2 > 3 * dip_err else (
            "localised" if dip_k2 < 0 and -dip_k2 > 3 * dip_err else "elastic")
    else:
        verdict = model
    if verdict in ("screened", "localised"):
        kappa2 = comb
        kappa = _kappa_of(kappa2)
    else:
        kappa2, kappa = 0.0, 0.0

    scan = []
    for extra in o.exclude_layers:
        lo = r_min + extra
        if lo >= r_max - 4 * (r_max - r_min) / bins:
            continue
        e2 = coarse.bin_edges(lo, r_max, bins=max(4, int(round(bins * (r_max - lo) / (r_max - r_min)))))
        sums2 = coarse.sector_sums(r, theta, (d_r, d_t), e2, o.sectors)
        fitter2 = ProfileFitter(e2, r_in, r_out)
        p2 = coarse.profile_from_sums(e2, *sums2)
        f2 = run_fit(p2, fitter2)
        err2 = None
        if family_err is not None:
            # the verdict rule of the full range, bootstrap condition included
            b2 = {m: [] for m in ("screened", "localised")}
            for wts in draws:
                bp = coarse.profile_from_sums(e2, *sums2, weights=wts)
                if np.all(np.isfinite(bp.d_r)):
                    bf = run_fit(bp, fitter2)
                    for m in b2:
                        b2[m].append(bf[m].kappa2)
            err2 = {m: _signed_err(v) for m, v in b2.items()}
        m2, s2, _ = select_model(f2, o.alpha, err2)
        scan.append({"r_min": lo, "model": m2, "score": s2,
                     "kappa2": f2[m2].kappa2 if m2 in ("screened", "localised") else 0.0,
                     "chi2_dof": {m: f.chi2_dof for m, f in f2.items()}})

    fe = None
    if o.fe_check:
        screened_fit = fits[best_kappa_model]
        fe = fe_cross_check(x_before, d, r_in, r_out, kappa2 if verdict in (
            "screened", "localised") else screened_fit.kappa2,
            screened_fit.amplitude, fits["elastic"].amplitude, width=o.cg_width)

    return {
        "model": verdict,
        "kappa": kappa,
        "kappa2": kappa2,
        "kappa_err": _kappa_err(comb, comb_err) if verdict != "localised" else None,
        "kappa2_err": comb_err,
        "combined": {"kappa2": comb, "kappa2_err": comb_err,
                     "rule": "inverse-variance mean of signed kappa2, Birge-inflated"},
        "fit": fit_block,
        "dipole": dip_block,
        "r_in": r_in, "r_out": r_out, "d0": d0,
        "rotation_removed": {"angle": phi, "mean_d_theta": float(np.mean(d_t))},
        "profile": {"r": prof.r, "d_r": prof.d_r, "d_r_err": prof.d_r_err,
                    "d_theta": prof.d_theta, "d_theta_err": prof.d_theta_err,
                    "count": prof.count, "edges": prof.edges},
        "range_scan": scan,
        "fe_residual": None if fe is None else {"screened": fe["screened"],
                                                "elastic": fe["elastic"]},
        "fe_check": fe,
        "options": {k: getattr(o, k) for k in o.__dataclass_fields__},
        "n_particles": int(len(r)),
    }


def fe_cross_check(x, d, r_in, r_out, kappa2, amplitude_screened, amplitude_elastic,
                   width=3.0, h=4.0, order=2):
    r"""Relative L2 residual between FE solutions and the coarse-grained particle field.

    The displacements of the particles inside the annulus are coarse-grained onto a
    curved P2 mesh of it
    (:func:`screening.coarse.onto_mesh`, kernel width ``width``); on the same mesh the
    screened problem with ``kappa2`` and amplitude ``amplitude_screened`` at r_in, and
    the classical one with ``amplitude_elastic``, are solved.  The residual of each is
    :math:`\|d_{FE} - d_{CG}\|_{L^2} / \|d_{CG}\|_{L^2}` over the annulus.

    Returns
    -------
    dict
        ``screened``, ``elastic`` (residuals), ``kappa2``, ``dofs``, ``width``,
        ``solution`` kept out (JSON-able only).
    """
    from skfem import BilinearForm, asm

    from . import fem

    mesh = coarse.cg_mesh(r_in, r_out, h)
    keep = coarse.inside_annulus(x, r_in, r_out)
    cg, info = coarse.onto_mesh(x[keep], d[keep], mesh, order=order, method="kernel",
                                width=width)
    M = asm(BilinearForm(lambda u, v, w: u * v), cg.basis)

    def norm2(u):
        return float(sum(u[a] @ (M @ u[a]) for a in range(2)))

    ref = norm2(cg.u)
    out = {"kappa2": float(kappa2), "dofs": info["dofs"], "width": float(width)}
    for name, k2, amp in (("screened", kappa2, amplitude_screened),
                          ("elastic", 0.0, amplitude_elastic)):
        try:
            sol = fem.solve(mesh, order, fem.Material.from_kappa(k2), fem.radial_load(amp))
            out[name] = math.sqrt(norm2(sol.u - cg.u) / ref)
        except ParameterError:  # e.g. exactly on a resonance
            out[name] = None
    return out


def inject_screened(x_before, x_after, r_in, r_out, amplitude, kappa2):
    r"""``x_after`` plus a screened radial signal, for testing an estimator on real noise.

    Adds :math:`[u_{\kappa}(r) - u_0(r)]\,\hat r` at each disk's initial position, with
    :math:`u_\kappa` Eq. 2 (:math:`\kappa^2 < 0`: the localised form) and :math:`u_0`
    Eq. 1, both of amplitude ``amplitude`` at ``r_in``.  A run that answers like Eq. 1
    then answers like Eq. 2 with the given κ², keeping its own non-affine noise; disks
    outside ``[r_in, r_out]`` are not moved.

    Parameters
    ----------
    x_before, x_after : (N, 2) arrays
        Positions before and after inflation [length], centre at the origin.
    r_in, r_out : float
        Radii of the scene [length], as given to :func:`estimate`.
    amplitude : float
        Amplitude of both fields at r_in [length]: the run's fitted Eq. 1 amplitude
        (``estimate(...)["fit"]["amplitude"]["elastic"]``) makes the sum an Eq. 2 field.
    kappa2 : float
        Signed κ² of the injected field [1/length²]; not on a resonance.

    Returns
    -------
    (N, 2) array: the new ``x_after``.
    """
    x_before = np.asarray(x_before, float)
    r_in, r_out = require_annulus(r_in, r_out)
    amplitude = require_finite("amplitude", amplitude)
    kappa2 = require_finite("kappa2", kappa2)
    r = np.hypot(x_before[:, 0], x_before[:, 1])
    inside = (r >= r_in) & (r <= r_out)
    du = np.zeros_like(r)
    du[inside] = (RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r[inside])
                  - RadialSolution(r_in, r_out, amplitude, 0.0).displacement(r[inside]))
    return np.asarray(x_after, float) + du[:, None] * x_before / np.where(r > 0, r, 1.0)[:, None]


def load_inflation(path):
    r"""Positions and scene radii from an inflation run or a plain ``.npz``.

    ``path`` is an inflation folder (holding ``inflation.npz`` from
    ``screening inflate``) or an ``.npz`` with ``x_before``, ``x_after`` (N×2) and
    scalars ``r_in``, ``r_out``, ``d0``.  For an inflation run, r_in is the first layer
    of disk centres, :math:`r_c + \bar a`, where the imposed :math:`d_0 = r_c^{after} -
    r_c` is the displacement of material points (see the module docstring), and r_out
    is the layer of centres touching the wall, :math:`r_{wall} - \bar a`.

    Returns
    -------
    dict with ``x_before``, ``x_after``, ``r_in``, ``r_out``, ``d0`` and ``source``.
    """
    from pathlib import Path

    p = Path(path)
    if p.is_dir():
        p = p / "inflation.npz"
    if not p.exists():
        raise ParameterError("PATH", f"{path}: no such inflation folder or .npz file")
    with np.load(p) as z:
        keys = set(z.files)
        need = {"x_before", "x_after"}
        if not need <= keys:
            raise ParameterError("PATH", f"{p}: needs arrays x_before and x_after, has "
                                         f"{sorted(keys)}")
        xb, xa = np.asarray(z["x_before"], float), np.asarray(z["x_after"], float)
        if {"r_in", "r_out", "d0"} <= keys:
            r_in, r_out, d0 = (float(z[k]) for k in ("r_in", "r_out", "d0"))
            rule = "given"
        elif {"r_c", "r_out", "d0", "radius"} <= keys:
            a = float(np.mean(z["radius"]))
            r_in, r_out, d0 = float(z["r_c"]) + a, float(z["r_out"]) - a, float(z["d0"])
            rule = "r_in = r_c + mean disk radius, r_out = r_wall - mean disk radius"
        else:
            raise ParameterError("PATH", f"{p}: needs scalars r_in, r_out, d0 (or r_c, "
                                         f"r_out, d0 and radius of an inflation run)")
    return {"x_before": xb, "x_after": xa, "r_in": r_in, "r_out": r_out, "d0": d0,
            "source": str(p), "radii_rule": rule}
