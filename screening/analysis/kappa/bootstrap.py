r"""Sector bootstrap: shared resamples of the fit and dipole profiles, and their
combination per replicate.

The annulus is cut into S angular sectors; a replicate draws S sectors with
replacement (:func:`sector_draws`, seeded) and every profile is recomputed from the
per-sector sums with those weights (:func:`screening.analysis.coarse.profile_from_sums`).  The
fit profile and the fine dipole profile of one replicate come from the *same* draw, and
a draw that leaves any bin of either too thin (:class:`Replicates`) is dropped from
both, so the replicates of the two estimators line up.

**Combination** (:func:`combine`): the inverse-variance weighted mean of the signed κ²
of the two estimators, :math:`w_i \propto 1/\sigma_i^2`.  The combined value of each
replicate is :math:`w\cdot(\kappa^{2*}_{fit}, \kappa^{2*}_{dip})` and the error is the
standard deviation of those values, which keeps the correlation of two estimates made
from the same particles (about 0.7 here).

**Weights from the parametric world** (round 5, :func:`inverse_variance_weights`).  The
variances :math:`\sigma_i^2` behind the weights are those of the two estimators in a
parametric world — the data's fit and dipole profiles plus independent normal noise
of each bin's own independent-particle error
(:func:`~screening.analysis.kappa.binned.parametric_variances`) — not the sector
bootstrap's spreads.  With the bootstrap's spreads the weights followed the sample:
on real non-affine noise (whose per-sector κ² has a long lower tail, skewness about
−2.5) a sample that drew no extreme sector has a small dipole spread, so it leaned on
the dipole exactly when the dipole overshoots most (round 4, `_cb2` cells:
corr(w_fit, Δκ²) −0.40 and −0.49 at P = 50), and the combined sd(z) (1.32–1.34) came
out worse than either estimate's (fit 1.01–1.06, dipole 1.22–1.25).  The
parametric world's variances depend on the bins' scatter only, not on which sectors a
sample holds; on white noise they are the bootstrap's (median weight of the fit 0.82–0.86
either way; on the real noise 0.84–0.88, where the bootstrap's were 0.69–0.79 and
spread twice as wide).  Any fixed weights leave the combined κ² unbiased; its error
is still the spread of the combined replicates.  Chosen on round 4's seeds
500 000–500 199 (``python -m benchmarks.calibration.bench_kappa_e2e diag 200``, paired
with round 4's rows): combined sd(z) 1.385 → 1.132 and 1.379 → 1.086 (P = 50, κ = 0
and κ r_out = 2), 1.203 → 1.171 and 1.178 → 1.149 (P = 0.1), white noise 0.4 d0
1.052 → 1.000, 0.980 → 0.945, 1.062 → 1.007; the fit, the dipole and every p
unchanged bit for bit.  Checked on fresh seeds 600 000–600 499: combined sd(z)
1.133 / 1.093 (P = 50), 1.138 / 1.095 (P = 0.1), white noise 0.965–0.985 (docs/kappa.md,
round 5, with what still fails and why).  The full-covariance (BLUE) weights were
measured to be optimistic with 16 sectors: on binned synthetic data (N = 45 000,
κ r_out = 2, 150 seeds) the standardised error of the BLUE combination had a standard
deviation of 1.17, of the inverse-variance one 1.09 (fit alone 1.10, dipole 0.99).
**Error scale** (:func:`error_scale`): every bootstrap error is multiplied by
:math:`\sqrt{S/(S-1)}\,\sqrt{\nu/(\nu-2)}`, :math:`\nu = S - 1` (with n samples
resampled within each, :math:`\nu = n(S-1)`).  The first factor is the small-sample
correction of a cluster bootstrap's variance with S clusters; the second makes the
standardised error :math:`z = (\hat\kappa^2 - \kappa^2)/\sigma` have unit variance when
:math:`\sigma^2` is itself estimated from ν degrees of freedom (z is then about
:math:`t_\nu`, of variance ν/(ν − 2)), so that the 1σ interval is read as a 1σ interval.
Measured end to end (random disks through ``estimate_kappa``, 500 seeds per cell,
``benchmarks/results/kappa_calibration_e2e.md``): with the first factor alone sd(z) of
the fit and combined κ² was 1.11–1.13 (S = 16, N = 5 000); both factors (1.109 in all)
bring it to 1.03–1.05 there and to 0.98–0.99 at κ r_out = 2, N = 20 000; at N = 20 000
with κ² ≈ 0 it stayed 1.10–1.15 while the fit's replicates were held to the data's κ
family: each replicate now takes its own better family (:func:`~screening.analysis.kappa.fitting.signed_kappa2`),
as the data's estimate does (docs/kappa.md).
"""

from __future__ import annotations

import math

import numpy as np

from screening.analysis import coarse

__all__ = ["scale_dof", "error_scale", "sector_draws", "stratified_draws", "Replicates", "profiles_many", "inverse_variance_weights", "combine", "signed_err"]


def scale_dof(sectors, strata=1, block=1):
    """ν = strata (b − 1), b = S/L: the degrees of freedom of a sector bootstrap's
    variance with S = ``sectors`` sectors per stratum drawn in circular blocks of
    L = ``block`` (:mod:`~screening.analysis.kappa.angular`; L = 1: i.i.d. sectors,
    b = S) (the errors' t factor, the rule's scale mixing)."""
    return int(strata) * (int(sectors) // int(block) - 1)


def error_scale(sectors, strata=1, block=1):
    """Factor on a bootstrap spread of S = ``sectors`` sectors in blocks of L = ``block``
    (per stratum, ``strata`` strata resampled within each) that makes it a 1σ error:
    √(b/(b−1)) √(ν/(ν−2)), b = S/L, ν = :func:`scale_dof` (see the module docstring)."""
    nu, b = scale_dof(sectors, strata, block), int(sectors) // int(block)
    return math.sqrt(b / (b - 1)) * math.sqrt(nu / (nu - 2))


def sector_draws(sectors, replicates, seed):
    """(replicates, sectors) int array: how often each sector is drawn in each replicate."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, sectors, size=(replicates, sectors))
    return np.stack([np.bincount(i, minlength=sectors) for i in idx]) if replicates else \
        np.zeros((0, sectors), int)


def stratified_draws(strata, sectors, replicates, seed):
    """(replicates, strata * sectors) int array: each stratum's (sample's) ``sectors``
    resampled with replacement within it, independently (a pooled analysis of several
    samples: stratum i owns columns ``i * sectors`` to ``(i + 1) * sectors - 1``)."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, sectors, size=(replicates, strata, sectors))
    out = np.zeros((replicates, strata, sectors), int)
    np.add.at(out, (np.arange(replicates)[:, None, None], np.arange(strata)[None, :, None], idx), 1)
    return out.reshape(replicates, strata * sectors)


class Replicates:
    """Replicate profiles of several binnings of the same particles on shared draws.

    Parameters
    ----------
    draws : (B, S) int array
        From :func:`sector_draws`.
    binnings : dict
        name -> (edges, sums) with sums from :func:`screening.analysis.coarse.sector_sums`.
    min_count : dict
        name -> fewest particles a bin needs in a replicate (2 for a bin error, 1 for a
        mean).

    Attributes
    ----------
    valid : (B,) bool array
        Draws in which every bin of every binning is populated enough.
    """

    def __init__(self, draws, binnings, min_count):
        self.draws = np.asarray(draws)
        self.binnings = binnings
        ok = np.ones(len(self.draws), bool)
        for name, (_, sums) in binnings.items():
            counts = self.draws @ sums[0]  # (B, bins)
            ok &= np.all(counts >= min_count[name], axis=1)
        self.valid = ok

    def profiles(self, name):
        """Replicate :class:`~screening.analysis.coarse.RadialProfile` of ``name``, valid draws only."""
        edges, sums = self.binnings[name]
        return [coarse.profile_from_sums(edges, *sums, weights=w) for w in self.draws[self.valid]]


def profiles_many(draws, n, sr, s1, s2, *_):
    """Replicate bin means and standard errors of the first value (d_r) for all draws at
    once: (B, bins) arrays (NaN where a bin is empty), as
    :func:`screening.analysis.coarse.profile_from_sums` per draw."""
    w = np.asarray(draws, float)
    N = w @ n
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (w @ s1) / N
        var = np.maximum((w @ s2) / N - mean**2, 0.0) * N / np.maximum(N - 1, 1)
        return mean, np.sqrt(var / N)


def signed_err(values):
    """Sample standard deviation of the finite values (NaN with fewer than 2)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    return float(np.std(v, ddof=1)) if len(v) > 1 else math.nan


def inverse_variance_weights(var_fit, var_dip):
    """Inverse-variance weights (fit, dipole) from the two estimators' variances: those
    of the parametric world (:func:`~screening.analysis.kappa.binned.parametric_variances`;
    see the module docstring) or of the replicates; (0.5, 0.5) where either is not a
    positive number."""
    v = np.array([var_fit, var_dip], float)
    if not np.all(np.isfinite(v) & (v > 0)):
        return np.array([0.5, 0.5])
    return (1 / v) / np.sum(1 / v)


def combine(value_fit, value_dip, reps_fit, reps_dip, scale=1.0, weights=None):
    """Inverse-variance combination of two estimates, its error from their paired replicates.

    Parameters
    ----------
    value_fit, value_dip : float
        The two estimates on the data [1/length²].
    reps_fit, reps_dip : (B,) arrays
        Their values on the same replicates.
    scale : float
        Factor on the bootstrap spread (√(S/(S−1)) for S sectors).
    weights : (2,) sequence, optional
        Fixed weights (fit, dipole), e.g. :func:`inverse_variance_weights`; default the
        inverse variances of the replicates themselves.

    Returns
    -------
    dict
        ``kappa2``, ``kappa2_err``, ``weights`` (fit, dipole), ``correlation`` and
        ``replicates``.
    """
    a, b = np.asarray(reps_fit, float), np.asarray(reps_dip, float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if len(a) < 3:
        return {"kappa2": math.nan, "kappa2_err": math.nan, "weights": [math.nan, math.nan],
                "correlation": math.nan, "replicates": int(len(a))}
    cov = np.cov(np.stack([a, b]))
    sd = np.sqrt(np.diag(cov))
    w = inverse_variance_weights(*sd**2) if weights is None else np.asarray(weights, float)
    comb = float(w[0] * value_fit + w[1] * value_dip)
    err = float(scale * np.std(w[0] * a + w[1] * b, ddof=1))
    corr = float(cov[0, 1] / (sd[0] * sd[1])) if np.all(sd > 0) else math.nan
    return {"kappa2": comb, "kappa2_err": err, "weights": [float(w[0]), float(w[1])],
            "correlation": corr, "replicates": int(len(a))}
