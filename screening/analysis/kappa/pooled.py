r"""Pooled inference over several samples of one scene: :func:`analyse_pooled`.

The samples share the bins (one r_in, r_out, range and binning); each is analysed on its
own (its verdict, κ² ± σ from its own sector bootstrap), and all together:

1. **Pooled profile**: the per-sector sums of all samples side by side (n·S clusters),
   the pooled profile their sum.  The fit, the dipole ratio, their combination and the
   rule run on it as for one sample, with **stratified** sector draws: each replicate
   resamples every sample's S sectors within that sample
   (:func:`~screening.analysis.kappa.bootstrap.stratified_draws`), so the spread is the
   within-sample noise of the pooled estimate (``kappa2_err_within``).
2. **Do the samples agree?**  Cochran's Q of the per-sample combined κ² about their
   inverse-variance mean, against χ²_{n−1}, and the between-sample variance τ²
   (:func:`~screening.analysis.kappa.pooling.pool_values`).
3. **Error with the sample-to-sample spread**: the Hartung–Knapp error of the
   per-sample κ² as a 68.27 % half-width
   (:attr:`~screening.analysis.kappa.pooling.PooledValue.err_hk`, t with n − 1 degrees
   of freedom): their own spread about the pooled value.  Measured on 300 fresh groups
   per cell it covers inside its band with and without a between-sample spread (three
   samples: 219 and 202 of 300, band [184, 225]); the larger of it and the
   DerSimonian–Laird error (the previous rule) over-covered where the samples agree
   (227), the DerSimonian–Laird error alone is short where they scatter.
4. **One verdict**: the rule's statistic T of the pooled profile against its
   null-world replicates, their noise widened by :math:`f = \sigma_{HK}/\sigma_{within}`
   (σ_HK the Hartung–Knapp 1σ without the t factor; T is quadratic in the noise, so
   T/f² is compared with the replicates' T*) and the scale of that comparison mixed
   over the n − 1 degrees of freedom of the samples' spread
   (:func:`~screening.analysis.kappa.selection.bootstrap_p`, 1/ν = 1/(n − 1) + 1/ν_within):
   a t test on the samples' scatter, so a common deviation from Eq. 1 must stand out of
   the sample-to-sample spread.  Measured: three samples with τ = 1e-4 and κ = 0, size
   0 and 8 of 300 (bands [0, 8], [6, 25]; the previous verdict, f from the larger error
   and the bootstrap's ν only: 10 and 26); three agreeing samples at κ r_out = 2 are
   screened in 228 of 300 at α = 0.01 (a t₂ needs |t| > 9.9).

The size of the rule and of the Q test and the coverage of the error are measured on
synthetic samples in ``tests/analysis/kappa/test_kappa_pooled.py`` and docs/kappa.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import stats

from screening.analysis.kappa.binned import binned_analysis
from screening.analysis.kappa.bootstrap import stratified_draws
from screening.analysis.kappa.fitting import kappa_err, kappa_of
from screening.analysis.kappa.models import ProfileFitter
from screening.analysis.kappa.options import KappaOptions
from screening.analysis.kappa.pooling import PooledValue, pool_values
from screening.analysis.kappa.result import KappaResult
from screening.analysis.kappa.selection import ALTERNATIVES, bootstrap_p
from screening.errors import ParameterError
from screening.provenance import _jsonable

__all__ = ["SampleSummary", "PooledKappaResult", "analyse_pooled", "POOLED_RULE"]

POOLED_RULE = ("samples pooled: per-sector sums side by side, stratified sector bootstrap "
               "(each sample's sectors resampled within it); err: the Hartung-Knapp error "
               "t_(n-1)(0.8413) sigma_HK of the per-sample kappa2; the rule's T of the pooled "
               "profile against its null-world replicates, T / f^2 with f = sigma_HK / "
               "err_within, the scale mixed over nu, 1/nu = 1/(n-1) + 1/nu_within; "
               "heterogeneity: Cochran's Q of the per-sample kappa2 against chi2_(n-1)")


@dataclass(frozen=True)
class SampleSummary:
    """One sample's own analysis, as the pooled result lists it.

    Attributes
    ----------
    label : str
    model : str
        Its own verdict.
    p_value : float
    kappa2, kappa2_err : float
        Its combined (fit and dipole) κ² and 1σ error [1/length²].
    fit_kappa2, fit_kappa2_err, dipole_kappa2, dipole_kappa2_err : float
    particles : int or None
        Particles analysed (None from sums).
    """

    label: str
    model: str
    p_value: float
    kappa2: float
    kappa2_err: float
    fit_kappa2: float
    fit_kappa2_err: float
    dipole_kappa2: float
    dipole_kappa2_err: float
    particles: int | None = None

    @classmethod
    def of(cls, label, res: KappaResult):
        return cls(label, res.model, res.p_value, res.combined.kappa2, res.combined.kappa2_err,
                   res.fit.kappa2, res.fit.kappa2_err, res.dipole.kappa2, res.dipole.kappa2_err,
                   None if res.selection is None else res.selection.analysed)


@dataclass(frozen=True)
class PooledKappaResult:
    """Outcome of a pooled analysis (lengths in the unit of the positions).

    Attributes
    ----------
    model : str
        The one verdict for all samples (as :attr:`KappaResult.model`).
    p_value : float
        Its p (the rule on the pooled profile, noise widened by ``null_inflation``).
    p_value_within : float
        The rule's p with the within-sample noise only.
    kappa2, kappa2_err : float
        Pooled combined κ² [1/length²] and its error with the sample-to-sample spread.
    kappa2_err_within : float
        The error from the stratified sector bootstrap alone.
    kappa, kappa_err : float or None
        √κ² and its error for a ``screened`` verdict, else None.
    null_inflation : float
        f = kappa2_err / kappa2_err_within (1: the samples agree within their errors).
    kappa2_upper_95 : float
        One-sided 95 % bound κ² + 1.645 σ (σ with the sample-to-sample spread).
    inconclusive : bool or None
        An ``elastic`` verdict where the pooled profile's ``kappa_detectable`` exceeds
        the κ of interest (None without ``resolution``).
    heterogeneity : PooledValue
        The per-sample κ², Q, its p, τ², I² (:func:`~screening.analysis.kappa.pooling.pool_values`).
    heterogeneous : bool
        Q's p below α: the samples disagree beyond their errors.
    samples : tuple of SampleSummary
    pooled : KappaResult
        The full analysis of the pooled profile (fit, dipole, graded, resolution; no
        per-sector table).
    results : tuple of KappaResult
        Each sample's own full analysis (not in :meth:`to_dict`).
    alpha : float
    rule : str
    warnings : tuple of str
    """

    model: str
    p_value: float
    p_value_within: float
    kappa2: float
    kappa2_err: float
    kappa2_err_within: float
    kappa: float | None
    kappa_err: float | None
    null_inflation: float
    kappa2_upper_95: float
    inconclusive: bool | None
    heterogeneity: PooledValue
    heterogeneous: bool
    samples: tuple
    pooled: KappaResult
    results: tuple = ()
    alpha: float = 0.01
    rule: str = POOLED_RULE
    warnings: tuple = ()

    def to_dict(self) -> dict:
        """JSON-able dict: the verdict and κ², ``heterogeneity``, ``samples`` (summaries)
        and ``pooled`` (:meth:`KappaResult.to_dict` of the pooled profile)."""
        out = {k: getattr(self, k) for k in ("model", "p_value", "p_value_within", "kappa2",
                                             "kappa2_err", "kappa2_err_within", "kappa",
                                             "kappa_err", "null_inflation", "kappa2_upper_95",
                                             "inconclusive", "heterogeneous",
                                             "alpha", "rule")}
        out["heterogeneity"] = self.heterogeneity.to_dict()
        out["samples"] = [dict(s.__dict__) for s in self.samples]
        out["warnings"] = list(self.warnings)
        out = _jsonable(out)
        out["pooled"] = self.pooled.to_dict()
        return out


def _stack(parts):
    """Per-sector sums of several samples side by side (sector axis first)."""
    return [np.concatenate([p[j] for p in parts], axis=0) for j in range(len(parts[0]))]


def _verdict(main, f, alpha, dof):
    """(model, p): the rule with T / f² against the null-world T*, on the pooled fits,
    the scale mixed over ``dof`` (:func:`~screening.analysis.kappa.selection.bootstrap_p`)."""
    res, dec = main.result, main.decision
    if res.options.method == "dipole":
        return res.model, res.p_value  # the dipole rule is not widened (documented)
    p = bootstrap_p(dec.statistic / f**2, dec.null, dof)
    if res.model == "no_fit":
        return "no_fit", p
    model = "elastic"
    if np.isfinite(p) and p < alpha:
        model = min(ALTERNATIVES, key=lambda m: main.fits[m].chi2)
    return model, p


def analyse_pooled(edges, sums, fine, fine_sums, *, r_in, r_out, d0=None, options=None,
                   labels=None, pressure=None, selections=None) -> PooledKappaResult:
    """Pooled analysis of several samples' per-sector sums on shared bins.

    Parameters
    ----------
    edges, fine : arrays
        Fit and dipole bin edges shared by the samples [length].
    sums, fine_sums : sequences (one per sample)
        Each sample's per-sector sums (:func:`screening.analysis.coarse.sector_sums`) on
        those edges, ``options.sectors`` sectors each.
    r_in, r_out : float
        Scene radii [length].
    d0 : float, optional
    options : KappaOptions
    labels : sequence of str, optional
    pressure : optional
        As for :func:`~screening.analysis.kappa.estimator.estimate_kappa` (one profile
        for the scene).
    selections : sequence of Selection, optional
        The particle selections of the samples (for the summaries).

    Returns
    -------
    PooledKappaResult
    """
    o = options or KappaOptions()
    n = len(sums)
    if n < 2 or len(fine_sums) != n:
        raise ParameterError("samples", f"a pooled analysis needs at least 2 samples with both "
                                        f"binnings, got {n} and {len(fine_sums)}")
    labels = tuple(labels or (f"sample {i}" for i in range(n)))
    S = int(o.sectors)
    shape = (S, len(edges) - 1)
    bad = [i for i in range(n) if np.shape(sums[i][0]) != shape]
    if bad:
        raise ParameterError("sums", f"every sample needs ({S} sectors, {shape[1]} bins) sums on "
                                     f"the shared edges; samples {bad} do not")
    fitter = ProfileFitter(edges, r_in, r_out)
    own = []
    for i in range(n):
        res = binned_analysis(edges, sums[i], fine, fine_sums[i], r_in, r_out, d0,
                              replace(o, seed=o.seed + 1 + i), fitter, None, pressure).result
        if selections is not None:
            res = replace(res, selection=selections[i])
        own.append(res)
    draws = stratified_draws(n, S, int(o.bootstrap), o.seed)
    main = binned_analysis(edges, _stack(sums), fine, _stack(fine_sums), r_in, r_out, d0, o,
                           fitter, None, pressure, draws=draws)
    return _pooled_result(main, own, labels, o)


def _pooled_result(main, own, labels, o) -> PooledKappaResult:
    comb = main.result.combined
    k, e = (np.array([getattr(r.combined, a) for r in own], float) for a in ("kappa2", "kappa2_err"))
    ok = np.isfinite(k) & np.isfinite(e) & (e > 0)
    if not np.any(ok):  # no sample's combination: their fit kappa2 instead
        k, e = (np.array([getattr(r.fit, a) for r in own], float) for a in ("kappa2", "kappa2_err"))
        ok = np.isfinite(k) & np.isfinite(e) & (e > 0)
    het = pool_values(k[ok], e[ok])
    within = comb.kappa2_err
    err, f, dof = within, 1.0, main.decision.dof
    if math.isfinite(het.err_hk) and within > 0:
        # the samples' own spread: the Hartung-Knapp t-interval as the error, and for the
        # verdict the replicates' noise widened to σ_HK (its 1σ, without the t factor),
        # whose scale carries n - 1 degrees of freedom beside the bootstrap's own
        err = het.err_hk
        f = het.err_hk / float(stats.t.ppf(stats.norm.cdf(1.0), het.dof)) / within
        dof = 1.0 / (1.0 / het.dof + (1.0 / dof if dof else 0.0))
    model, p = _verdict(main, f, o.alpha, dof)
    kappa2 = comb.kappa2
    screened = model == "screened" and kappa2 is not None and kappa2 > 0
    warnings = tuple(w_ for r in own for w_ in r.warnings)
    rb = main.result.resolution
    inconclusive = None if rb is None else bool(
        model == "elastic" and (rb.kappa_detectable is None
                                or rb.kappa_detectable > rb.kappa_of_interest))
    return PooledKappaResult(
        model=model, p_value=p, p_value_within=main.result.p_value, kappa2=kappa2,
        kappa2_err=err, kappa2_err_within=within,
        kappa=kappa_of(kappa2) if screened else None,
        kappa_err=kappa_err(kappa2, err) if screened else None, null_inflation=f,
        kappa2_upper_95=kappa2 + 1.645 * err, inconclusive=inconclusive,
        heterogeneity=het, heterogeneous=bool(het.p_heterogeneity < o.alpha),
        samples=tuple(SampleSummary.of(lab, r) for lab, r in zip(labels, own)),
        pooled=main.result, results=tuple(own), alpha=o.alpha, warnings=warnings)

