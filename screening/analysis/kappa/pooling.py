r"""Several samples' estimates of one quantity pooled: :func:`pool_values`.

For n samples of one scene with estimates :math:`k_i \pm \sigma_i` (each σ from that
sample's own sector bootstrap), the samples agree when the spread of the :math:`k_i`
is what their σ allow; otherwise a between-sample variance :math:`\tau^2` (the
sample-to-sample scatter of the quantity itself: a different packing, a different
plastic history) has to enter the error of the pooled value.

* **Heterogeneity** (Cochran's Q): :math:`w_i = 1/\sigma_i^2`, :math:`\bar k =
  \sum w_i k_i / \sum w_i`, :math:`Q = \sum w_i (k_i - \bar k)^2`, against
  :math:`\chi^2_{n-1}` (p, the samples disagree when p < α); :math:`I^2 = \max(0,
  (Q - (n-1))/Q)`, the share of the spread that is between samples.
* **τ²** by the method of moments (DerSimonian–Laird): :math:`\hat\tau^2 = \max(0,
  (Q - (n-1)) / (\sum w - \sum w^2/\sum w))`.
* **Pooled value** with random-effects weights :math:`w^*_i = 1/(\sigma_i^2 +
  \hat\tau^2)`: :math:`\hat k = \sum w^* k / \sum w^*`, error :math:`(\sum w^*)^{-1/2}`;
  with :math:`\hat\tau^2 = 0` it is the inverse-variance mean.
* **Hartung–Knapp error** (``err_hk``): the spread of the :math:`k_i` themselves about
  :math:`\hat k`, :math:`\sigma^2_{HK} = \sum w^*_i (k_i - \hat k)^2 / ((n-1)\sum
  w^*_i)`, times the t quantile :math:`t_{n-1}(0.8413)` so that ±err_hk is a 68.27 %
  interval (the pivot is :math:`t_{n-1}`).
* **Errors.**  ``err_hk`` is the error whose coverage holds: measured on synthetic
  groups of three samples (300 fresh groups per cell, docs/kappa.md) the t-interval
  covered 213, 196 and 195 of 300 (band [184, 225]) with and without a between-sample
  spread, and it is the reported error of a pooled analysis
  (:mod:`~screening.analysis.kappa.pooled`).  The DerSimonian–Laird error alone is short
  where the samples scatter (τ̂² is often 0 or small by chance with few samples).
  ``err`` is the larger of the two (``err_dl`` for one sample), which over-covers where
  the samples agree (227) but never falls below the within-sample error (``err_hk``
  is 0 for identical values): the per-pressure pools of a sweep and the protocol
  study's seed pools report it, as before.

The size of the Q test and the coverage of the error were measured on synthetic
samples (docs/kappa.md, "Pooled samples").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from screening.errors import ParameterError

__all__ = ["PooledValue", "pool_values", "heterogeneity_tau2"]


@dataclass(frozen=True)
class PooledValue:
    r"""Per-sample estimates pooled (:func:`pool_values`).

    Attributes
    ----------
    value, err : float
        Random-effects pooled value and its 1σ error (the unit of the inputs): the
        larger of ``err_dl`` and ``err_hk`` (``err_dl`` for one sample; see the module
        docstring for which one covers).
    err_dl : float
        The DerSimonian–Laird error :math:`(\sum w^*_i)^{-1/2}`.
    err_within : float
        The error with τ² = 0 (inverse-variance mean of independent samples).
    err_hk : float
        The Hartung–Knapp error as a 68.27 % half-width (module docstring; NaN for one
        sample).
    mean_fixed : float
        The inverse-variance (fixed-effect) mean.
    tau2 : float
        Between-sample variance (≥ 0) [unit²].
    q, dof, p_heterogeneity : float, int, float
        Cochran's Q, n − 1, and its χ² p (NaN for one sample).
    i2 : float
        Share of the spread due to the between-sample variance.
    values, errors, weights : tuple of float
        The per-sample inputs and their random-effects weights (summing to 1).
    """

    value: float
    err: float
    err_dl: float
    err_within: float
    err_hk: float
    mean_fixed: float
    tau2: float
    q: float
    dof: int
    p_heterogeneity: float
    i2: float
    values: tuple
    errors: tuple
    weights: tuple

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def _checked(values, errors):
    k = np.asarray(values, float).ravel()
    s = np.asarray(errors, float).ravel()
    if len(k) < 1 or len(k) != len(s):
        raise ParameterError("errors", f"need one error per value, got {len(k)} values and "
                                       f"{len(s)} errors")
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(s)) and np.all(s > 0)):
        raise ParameterError("errors", f"values must be finite and errors finite and > 0, got "
                                       f"{k.tolist()} ± {s.tolist()}")
    return k, s


def heterogeneity_tau2(values, errors):
    """(Q, τ²): Cochran's Q and the DerSimonian–Laird between-sample variance."""
    k, s = _checked(values, errors)
    w = 1 / s**2
    mean = float(np.sum(w * k) / np.sum(w))
    q = float(np.sum(w * (k - mean) ** 2))
    denom = float(np.sum(w) - np.sum(w**2) / np.sum(w))
    tau2 = max(0.0, (q - (len(k) - 1)) / denom) if denom > 0 else 0.0
    return q, tau2


def pool_values(values, errors) -> PooledValue:
    """Pool per-sample estimates ``values`` ± ``errors`` (1σ) of one quantity.

    Parameters
    ----------
    values, errors : sequences of float
        One estimate and its error per sample (errors > 0).

    Returns
    -------
    PooledValue
    """
    k, s = _checked(values, errors)
    n = len(k)
    w = 1 / s**2
    q, tau2 = heterogeneity_tau2(k, s)
    ws = 1 / (s**2 + tau2)
    value = float(np.sum(ws * k) / np.sum(ws))
    p = float(stats.chi2.sf(q, n - 1)) if n > 1 else math.nan
    err_hk = math.nan
    if n > 1:  # the samples' own spread about the pooled value, t-scaled to a 1σ interval
        hk2 = float(np.sum(ws * (k - value) ** 2) / ((n - 1) * np.sum(ws)))
        err_hk = float(stats.t.ppf(stats.norm.cdf(1.0), n - 1)) * math.sqrt(hk2)
    err_dl = float(np.sum(ws) ** -0.5)
    return PooledValue(value=value, err=max(err_dl, err_hk) if n > 1 else err_dl, err_dl=err_dl,
                       err_within=float(np.sum(w) ** -0.5), err_hk=err_hk,
                       mean_fixed=float(np.sum(w * k) / np.sum(w)), tau2=float(tau2), q=q,
                       dof=n - 1, p_heterogeneity=p,
                       i2=float(max(0.0, (q - (n - 1)) / q)) if q > 0 else 0.0,
                       values=tuple(map(float, k)), errors=tuple(map(float, s)),
                       weights=tuple(map(float, ws / np.sum(ws))))
