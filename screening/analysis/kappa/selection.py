r"""The significance rule: when is a profile "screened", "localised" or "compliant"?

One rule serves the fit, the dipole estimator, the range and node scans and the sweep.

**Statistic.**  For the fit, the likelihood-ratio statistic of the best alternative
against Eq. 1, :math:`T = \chi^2_{elastic} - \min_m \chi^2_m` over
``elastic_compliant``, ``screened`` and ``localised`` (the maximum over the alternatives
takes care of there being several); for the dipole estimator, :math:`T = |\kappa^2|`.

**Null distribution: a sector bootstrap in the null world.**  The angular sectors are
resampled with replacement (the same replicates that give the error bars); each
replicate's deviation from the data profile is added to the fitted Eq. 1 curve,

.. math:: z^*_j = \mu^{(0)}_j + \sqrt{S/(S-1)}\,(y^*_j - y_j),

and the statistic is recomputed on :math:`z^*` with the replicate's own bin errors.  The
replicates carry the measured noise with its angular correlations (real non-affine
noise is correlated over sectors, which a χ² or F distribution with independent bins
ignores) and satisfy the null by construction; :math:`\sqrt{S/(S-1)}` corrects the
bootstrap's variance for S sectors.  Because :math:`\kappa^2 = 0` is the edge of each
κ family, the usual χ² asymptotics of T do not hold; the bootstrap needs none.

**p-value and verdict.**  The bootstrap's covariance is estimated from S sectors, so
the scale of the T* distribution is itself uncertain, with S − 1 degrees of freedom per
direction of the profile the statistic probes (n (S − 1) for n samples resampled within
each): ν = 2 (S − 1) for the likelihood ratio (the κ families and the compliant model;
measured 25–32 on white noise, 18.5 on the real noise, as 2/CV² of the mean T* over
data sets), S − 1 for the dipole's single κ².  The counting p
:math:`(1 + \#\{T^* \ge T\})/(1 + B)` then rejects too often, as a normal quantile
used for a t statistic does (measured end to end, N = 80 000: 51 of 500 at α = 0.05).
The rule mixes that scale out (a small-cluster correction, the t/F analogue of the
bootstrap): with :math:`T^* = cX` and :math:`c \sim \chi^2_\nu/\nu` independent of the
data's T,

.. math:: p = \Big(F_{\chi^2_\nu}(\nu) + \sum_i F_{\chi^2_\nu}\big(\nu\,(T^*_i/T)^{2/k}\big)\Big)\Big/(1 + B),

k = 2 for a statistic quadratic in the noise (the likelihood ratio), k = 1 for a linear
one (the dipole's |κ²|) — :func:`bootstrap_p` with ``dof``.  The first term is the
observation's own, as one of B + 1 exchangeable draws (the counting p's "1").  On
simulated worlds whose replicates carry a χ²_ν/ν scale (ν = 8, 15, 30; 6000 worlds,
B = 200) it rejects at 0.73–0.93 % for α = 0.01 and 5.1–5.3 % for 0.05, where the
counting p gives 1.6–3.5 % and 6.3–8.5 %.  For a T beyond all T* it is
F_ν(ν)/(1 + B) (about 0.53/(1 + B)), and 1 for T = 0.

If :math:`p < \alpha` the verdict is the alternative with the smallest χ² (all
alternatives have the same number of parameters), else ``"elastic"``.  The dipole
verdict is the sign of :math:`\kappa^2` when its p is below α.  The counting p cannot
go below :math:`1/(1+B)` (the mixed one below :func:`smallest_p`), so at least
:math:`2/\alpha` replicates are required (200 for α = 0.01).

**Goodness of fit** is a separate question, answered in the same null-world way: the
chosen model's χ² against the χ² of that model refitted to replicates built on its own
curve (:func:`goodness_bootstrap`, a scaled χ² matched to their mean and variance).
The plain χ² distribution with independent bins is reported too (``goodness_p`` per
model in the fit block) but not used: real non-affine noise is correlated over sectors,
which puts χ²/dof near 2 even for the right model (measured: Eq. 2 injected into the
shipped N = 45 000, P = 50 run has plain χ² p = 7e-4).  Below :data:`NO_FIT_P` (1e-3)
the verdict says so (``"no_fit"``) and where: κ² and the residual per angular sector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from screening.analysis.kappa.models import MODELS

__all__ = ["ALTERNATIVES", "NO_FIT_P", "RULE", "Decision", "statistics", "bootstrap_p",
           "smallest_p", "critical_statistic", "decide", "decide_dipole", "goodness", "goodness_bootstrap", "null_world",
           "min_replicates"]

ALTERNATIVES = MODELS[1:]
NO_FIT_P = 1e-3
RULE = ("likelihood ratio vs Eq. 1 (T = chi2_elastic - min chi2 of the alternatives; "
        "dipole: T = |kappa2|), p from a sector bootstrap in the null world "
        "(replicate deviations added to the Eq. 1 fit), its scale mixed over "
        "chi2_nu / nu, nu = 2 (S - 1) (dipole: S - 1): "
        "p = (F_nu(nu) + sum_i F_nu(nu (T*_i / T)^(2/k))) / (1 + B), "
        "k = 2 (likelihood ratio) or 1 (dipole); "
        "significant if p < alpha; goodness of fit: chi2 against the chosen model's "
        "own null-world replicates (scaled chi2), p >= 1e-3")


@dataclass(frozen=True)
class Decision:
    """Outcome of the rule.

    Attributes
    ----------
    model : str
        The verdict (one of :data:`~screening.analysis.kappa.models.MODELS`).
    p_value : float
        Bootstrap p of the global statistic.
    statistic : float
        Its observed value.
    p_values : dict
        Per alternative, the bootstrap p of its own statistic (for information; the
        verdict uses the global one).
    replicates : int
        Valid null-world replicates.
    null : tuple of float
        The global statistic on each null-world replicate (a pooled analysis compares
        a rescaled statistic with them).
    dof : int or None
        ν of the bootstrap's scale (:func:`bootstrap_p`); None: the counting p.
    """

    model: str
    p_value: float
    statistic: float
    p_values: dict
    replicates: int
    null: tuple = ()
    dof: int | None = None


def min_replicates(alpha):
    """Fewest bootstrap replicates allowed: 2/alpha, so that the smallest p,
    1/(1 + B), is half of alpha and stays below it when a few replicates are dropped."""
    return int(math.ceil(2.0 / alpha - 1e-9))


def statistics(fits):
    """Per alternative, :math:`\\chi^2_{elastic} - \\chi^2_m` (clipped at 0)."""
    null = fits["elastic"].chi2
    return {m: max(null - fits[m].chi2, 0.0) for m in ALTERNATIVES}


def bootstrap_p(observed, null_values, dof=None, order=2):
    """Bootstrap p of ``observed`` against ``null_values``; NaN without replicates.

    ``dof`` None: the counting p :math:`(1 + \\#\\{T^* \\ge T\\})/(1 + B)`.  Else the
    scale of the replicates mixed over :math:`\\chi^2_\\nu/\\nu`, ν = ``dof`` (module
    docstring): :math:`(F_\\nu(\\nu) + \\sum_i F_\\nu(\\nu (T^*_i/T)^{2/k}))/(1 + B)`,
    k = ``order`` (2: T quadratic in the noise, 1: linear)."""
    v = np.asarray(null_values, dtype=float)
    if v.size == 0:
        return math.nan
    if dof is None:
        return float((1 + np.count_nonzero(v >= observed)) / (1 + v.size))
    if not observed > 0:
        return 1.0
    ratio = np.maximum(v, 0.0) / observed
    # the observation is one of the B + 1 exchangeable draws: its own term is
    # P(c' <= 1) = F_nu(nu), where the counting p has 1 (with "+1" the mixed p was
    # conservative at alpha = 0.01: 0.55-0.7 %, simulated)
    own = stats.chi2.cdf(dof, dof)
    return float((own + np.sum(stats.chi2.cdf(dof * ratio ** (2.0 / order), dof))) / (1 + v.size))


def smallest_p(replicates, dof=None):
    """The smallest p :func:`bootstrap_p` can give with ``replicates`` replicates."""
    own = 1.0 if dof is None else float(stats.chi2.cdf(dof, dof))
    return own / (1 + replicates)


def critical_statistic(null_values, alpha, dof, order=2):
    """The T above which :func:`bootstrap_p` (scale mixed over ν = ``dof``) is below
    ``alpha``, to a relative 1e-9 (inf if no T gets there): p falls monotonically in T."""
    v = np.asarray(null_values, dtype=float)
    if v.size == 0 or 1.0 / (1 + v.size) >= alpha:
        return math.inf
    lo, hi = 0.0, max(float(np.max(v)), 1e-300)
    while bootstrap_p(hi, v, dof, order) >= alpha:
        lo, hi = hi, 2 * hi
    while hi - lo > 1e-9 * hi:  # bisection
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bootstrap_p(mid, v, dof, order) >= alpha else (lo, mid)
    return hi


def null_world(y_rep, y, mu0, sectors, block=1):
    """Null-world replicate :math:`\\mu_0 + \\sqrt{b/(b-1)}(y^* - y)`, b = S/L blocks of
    L = ``block`` sectors (b = S for i.i.d. sectors: :mod:`~screening.analysis.kappa.angular`)."""
    b = int(sectors) // int(block)
    return mu0 + math.sqrt(b / (b - 1)) * (np.asarray(y_rep) - np.asarray(y))


def decide(fits, null_stats, alpha, dof=None):
    """Verdict of the fit.

    Parameters
    ----------
    fits : dict
        model -> ModelFit of the data.
    null_stats : list of dict
        :func:`statistics` of each null-world replicate.
    alpha : float
        Significance level.
    dof : int, optional
        ν of the replicates' scale (:func:`bootstrap_p`); None: the counting p.

    Returns
    -------
    Decision
    """
    t = statistics(fits)
    t_max = max(t.values())
    star = [max(s.values()) for s in null_stats]
    p = bootstrap_p(t_max, star, dof)
    per = {m: bootstrap_p(t[m], [s[m] for s in null_stats], dof) for m in ALTERNATIVES}
    model = "elastic"
    if np.isfinite(p) and p < alpha:
        model = min(ALTERNATIVES, key=lambda m: fits[m].chi2)
    return Decision(model, p, t_max, per, len(star), tuple(float(v) for v in star), dof)


def decide_dipole(kappa2, null_kappa2, alpha, dof=None):
    """Verdict of the dipole estimator: (model, p) with T = |κ²| (linear in the noise:
    ``order=1`` in :func:`bootstrap_p`)."""
    v = np.abs(np.asarray(null_kappa2, dtype=float))
    p = bootstrap_p(abs(kappa2), v[np.isfinite(v)], dof, order=1)
    if np.isfinite(p) and p < alpha:
        return ("screened" if kappa2 > 0 else "localised"), p
    return "elastic", p


def goodness(fit):
    """χ² p-value of one :class:`~screening.analysis.kappa.models.ModelFit` (independent bins)."""
    if fit.dof <= 0:
        return math.nan
    return float(stats.chi2.sf(fit.chi2, fit.dof))


def goodness_bootstrap(chi2, null_chi2):
    r"""χ² p-value calibrated on replicates generated from the fitted model itself.

    ``null_chi2`` are the model's χ² refitted to :func:`null_world` replicates built on
    its own curve: they carry the measured noise with its angular correlations.  Their
    distribution is matched by a scaled χ², :math:`a\chi^2_\nu` with
    :math:`a = \mathrm{var}/(2\,\mathrm{mean})`, :math:`\nu = 2\,\mathrm{mean}^2/
    \mathrm{var}` (Satterthwaite), whose tail gives p below 1/(1 + B)."""
    v = np.asarray(null_chi2, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) < 10:
        return math.nan
    m, var = float(np.mean(v)), float(np.var(v, ddof=1))
    if not (m > 0 and var > 0):
        return math.nan
    a, nu = var / (2 * m), 2 * m * m / var
    return float(stats.chi2.sf(chi2 / a, nu))
