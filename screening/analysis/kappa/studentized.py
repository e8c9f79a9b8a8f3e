r"""A skew-aware 1σ interval of κ²: the studentised (bootstrap-t) sector bootstrap.

Real non-affine noise gives a skewed distribution of the sectors' κ² (skewness −2.4 to
−2.6 on the shipped N = 45 000 runs): a few sectors pull κ² far down.  A sample
without such a sector has κ² above the truth *and* a small bootstrap error, one with
two has κ² below and a large error: the error moves with the estimate (correlation
−0.8 measured end to end) and a symmetric ±σ interval misses on one side.

**Studentised replicates.**  Each sector's influence on the estimate is read off the
replicates (:func:`~screening.analysis.kappa.angular.sector_influence`), giving
pseudo-values :math:`u_s = S c_s` whose mean reproduces the replicate deviations to
first order.  A replicate's own standard error is that of its multiset of
pseudo-values, :math:`\hat\sigma^*_b = \mathrm{sd}_b(u)/\sqrt{S}`, the data's is
:math:`\hat\sigma = \mathrm{sd}(u)/\sqrt{S}`, and :math:`t^*_b = (\hat\kappa^{2*}_b -
\hat\kappa^2)/\hat\sigma^*_b`.  The interval is

.. math:: [\hat\kappa^2 - q_{0.8413}\,\hat\sigma,\ \hat\kappa^2 - q_{0.1587}\,\hat\sigma]

with :math:`q_p` the quantiles of :math:`t^*` (:func:`bootstrap_t`): the lower error
is longer where the sectors' values have a long lower tail.  With circular blocks the
numerators carry the blocks' variance and both standard errors are computed the same
(i.i.d.) way, so the ratio stays consistent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from screening.analysis.kappa.angular import sector_influence
from screening.analysis.kappa.blocks import Block

__all__ = ["SkewInterval", "bootstrap_t", "ONE_SIGMA"]

#: the two-sided level of a 1σ interval
ONE_SIGMA = float(stats.norm.cdf(1.0) - stats.norm.cdf(-1.0))


@dataclass(frozen=True)
class SkewInterval(Block):
    """A studentised 1σ interval [κ² − lower, κ² + upper] [1/length²].

    Attributes
    ----------
    lower, upper : float
        Errors below and above the estimate (NaN with too few replicates).
    t_quantiles : list of float
        The quantiles of t* behind them (0.1587, 0.8413).
    skewness : float
        Sample skewness of the sectors' pseudo-values.
    """

    lower: float
    upper: float
    t_quantiles: list
    skewness: float


def bootstrap_t(draws, values, value, level=ONE_SIGMA) -> SkewInterval:
    """The studentised interval of ``value`` from its ``values`` on ``draws`` (module
    docstring); NaN errors with fewer than 20 finite replicates."""
    w = np.asarray(draws, float)
    v = np.asarray(values, float)
    ok = np.isfinite(v)
    S = w.shape[1]
    if ok.sum() < 20 or not math.isfinite(value):
        return SkewInterval(math.nan, math.nan, [math.nan, math.nan], math.nan)
    u = S * sector_influence(w[ok], v[ok])
    m = (w[ok] @ u) / S
    var = np.maximum((w[ok] @ u**2) / S - m**2, 0.0) * S / (S - 1)
    se_b = np.sqrt(var / S)
    se = float(np.std(u, ddof=1) / math.sqrt(S))
    good = se_b > 0
    t = (v[ok][good] - value) / se_b[good]
    lo, hi = np.quantile(t, [(1 - level) / 2, (1 + level) / 2])
    sd = float(np.std(u))
    skew = float(np.mean((u - u.mean()) ** 3) / sd**3) if sd > 0 else math.nan
    return SkewInterval(lower=float(hi * se), upper=float(-lo * se),
                        t_quantiles=[float(lo), float(hi)], skewness=skew)
