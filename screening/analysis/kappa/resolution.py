r"""What a run can resolve: :func:`resolution`, the smallest detectable κ and the κ² bound.

**Detectable κ, by simulation on the run's own noise.**  The rule's null-world
replicates :math:`z^*_i = \mu^{(0)} + \sqrt{S/(S-1)}(y^*_i - y)`
(:mod:`~screening.analysis.kappa.selection`) carry the measured noise around Eq. 1.
Adding the difference between Eq. 2 of a given κ and Eq. 1, both of the fitted Eq. 1
amplitude, makes them replicates of a run whose true field is Eq. 2 with that κ; the
rule's statistic :math:`T` on each, compared with the same null distribution
:math:`T^*` the verdict used, says whether the rule would have fired (its p, with the
bootstrap's scale mixed over ν degrees of freedom, below α:
:func:`~screening.analysis.kappa.selection.critical_statistic`).  The power at κ is the fraction of
replicates on which it fires; ``kappa_detectable`` is the smallest κ with power ≥ 80 %,
found on a log grid of :math:`\kappa r_{out}` in [0.05, 50] refined by bisection (None:
reached nowhere on it; the power falls again at large κ, where Eq. 2 decays inside the
excluded inner layers).  "Fires" means the rule rejects Eq. 1 (any alternative):
the question is whether a deviation of that size can be told from the noise at all.

**Checked against independent runs.**  The replicate world is the sector bootstrap's,
whose standardised errors spread by 1.09–1.17 (:mod:`~screening.analysis.kappa.bootstrap`),
so the 80 % point is an estimate: on binned synthetic data the rule fired, at
``kappa_detectable``, in 62 % of 60 independent runs (N = 20 000, measured noise ×1; 80 %
at 1.15 times it, 98 % at 1.3 times) and in 88 % of 40 (N = 10 000, noise ×2; 35 % at 0.8
times it).  Read it as the κ detected with 80 % power to within about ±15 %; the slow
test ``test_kappa_detectable_brackets_the_80_percent_point`` checks the bracket
(power < 50 % at 0.7 times it, > 90 % at 1.3 times).

**Upper bound.**  ``kappa2_upper_95`` is the one-sided 95 % bound
:math:`\kappa^2 + 1.645\,\sigma_{\kappa^2}` of the measured (combined, signed) κ².

**Inconclusive.**  An ``elastic`` verdict with the κ of interest (by default the
paper's κ = 0.023, in the data's length unit: the package's unit is the mean disk
radius scale of :mod:`~screening.analysis.kappa.synthetic`) below ``kappa_detectable``
does not say that κ is 0: the run could not have seen that κ.  The flag says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from screening.analysis.kappa.blocks import Block
from screening.analysis.kappa.models import unit_shape
from screening.analysis.kappa.selection import ALTERNATIVES, critical_statistic, null_world

__all__ = ["Resolution", "POWER", "Z_95", "KR_RANGE", "power_at", "resolution"]

POWER = 0.8
Z_95 = 1.6448536269514722  # one-sided 95 % normal quantile
KR_RANGE = (0.05, 50.0)  # κ r_out searched
METHOD = ("Eq. 2 - Eq. 1 (fitted Eq. 1 amplitude) added to the null-world replicates; power = "
          "fraction on which the rule rejects Eq. 1 against the verdict's null distribution; "
          "kappa_detectable: smallest kappa with power >= 0.8 (bisection in log kappa r_out); "
          "checked on independent synthetic runs to about +-15 %")


@dataclass(frozen=True)
class Resolution(Block):
    """What the run resolves (module docstring): κ [1/length], κ² [1/length²]."""

    kappa_detectable: float | None
    kappa_r_out_detectable: float | None
    power: float
    alpha: float
    kappa2_measured: float
    kappa2_err: float
    kappa2_upper_95: float
    kappa_upper_95: float | None
    kappa_of_interest: float
    inconclusive: bool
    replicates: int
    method: str = METHOD


def _max_stat(nf):
    """Per replicate, max over the alternatives of χ²_elastic − χ²_m (clipped at 0)."""
    return np.max([np.maximum(nf["elastic"][0] - nf[m][0], 0.0) for m in ALTERNATIVES], axis=0)


def power_at(kappa, ctx):
    """Fraction of the null-world replicates of ``ctx`` (from :func:`_context`) on which
    the rule fires with Eq. 2 of ``kappa`` [1/length] injected."""
    fitter, Z, E, d0_fit, amp, t_crit = ctx
    b = fitter.bins
    shape = amp * (b.of(lambda r: unit_shape(kappa**2, fitter.r_in, fitter.r_out, r))
                   - b.of(lambda r: unit_shape(0.0, fitter.r_in, fitter.r_out, r)))
    t = _max_stat(fitter.fit_many(Z + shape[None, :], E, d0_fit))
    return float(np.mean(t > t_crit))


def _context(fits, fitter, prof, Y, E, d0_fit, sectors, alpha, dof, block=1):
    mu0 = fitter.curve(fits["elastic"])
    Z = null_world(Y, prof.d_r[None, :], mu0[None, :], sectors, block)
    t_crit = critical_statistic(_max_stat(fitter.fit_many(Z, E, d0_fit)), alpha, dof)
    return fitter, Z, E, d0_fit, float(fits["elastic"].amplitude), t_crit


def _detectable(ctx, r_out, grid=16, steps=8):
    """Smallest κ [1/length] with power >= POWER: the first of ``grid`` log-spaced κ r_out
    in KR_RANGE that reaches it, refined by bisection in log κ from the one before.  Not
    a bisection over the whole range: the power falls again at large κ, where Eq. 2
    decays inside the excluded inner layers."""
    ks = np.geomspace(*KR_RANGE, grid) / r_out
    hit = next((i for i, k in enumerate(ks) if power_at(k, ctx) >= POWER), None)
    if hit is None:
        return None
    if hit == 0:
        return float(ks[0])
    lo, hi = ks[hit - 1], ks[hit]
    for _ in range(steps):  # ~0.2 % in κ after 8 steps
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if power_at(mid, ctx) < POWER else (lo, mid)
    return float(hi)


def resolution(fits, fitter, prof, reps, d0_fit, sectors, alpha, kappa2, kappa2_err, model,
               kappa_of_interest, dof=None, block=1) -> Resolution:
    """The :class:`Resolution` of a run (module docstring).

    Parameters
    ----------
    fits : dict
        The data's fits; ``fitter``, ``prof`` their fitter and profile.
    reps : (Y, E)
        The replicate profiles and errors on the verdict's draws [length].
    d0_fit, sectors, alpha
        As for the rule.
    kappa2, kappa2_err : float
        Measured (combined, signed) κ² and its 1σ error [1/length²].
    model : str
        The verdict.
    kappa_of_interest : float
        κ whose detectability decides ``inconclusive`` [1/length].
    dof : int, optional
        ν of the rule's scale mixing (the verdict's ``Decision.dof``; default 2 (S − 1),
        :func:`~screening.analysis.kappa.fitting.fit_rule`).
    block : int
        Sectors per block of the verdict's draws (:mod:`~screening.analysis.kappa.angular`).
    """
    Y, E = reps
    ctx = _context(fits, fitter, prof, Y, E, d0_fit, sectors, alpha,
                   2 * (sectors - 1) if dof is None else dof, block)
    k_det = _detectable(ctx, fitter.r_out) if len(Y) else None
    upper = kappa2 + Z_95 * kappa2_err if math.isfinite(kappa2_err) else math.nan
    return Resolution(
        kappa_detectable=k_det, kappa_r_out_detectable=None if k_det is None else
        k_det * fitter.r_out, power=POWER, alpha=float(alpha), kappa2_measured=float(kappa2),
        kappa2_err=float(kappa2_err), kappa2_upper_95=float(upper),
        kappa_upper_95=math.sqrt(upper) if upper >= 0 else (0.0 if math.isfinite(upper) else None),
        kappa_of_interest=float(kappa_of_interest),
        inconclusive=bool(model == "elastic" and (k_det is None or kappa_of_interest < k_det)),
        replicates=int(len(Y)))
