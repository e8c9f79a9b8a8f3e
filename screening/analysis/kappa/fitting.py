"""The four models and the significance rule on a binned profile and its replicates.

Shared by the main analysis (:mod:`~screening.analysis.kappa.binned`), the per-sector
table (:mod:`~screening.analysis.kappa.sectors`) and the scans
(:mod:`~screening.analysis.kappa.scans`): errors with a floor, the fit of the data and of
the sector-bootstrap replicates with their null-world twins, the verdict, the
null-world goodness of fit, and κ from κ².
"""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError, require_finite
from screening.analysis.kappa.bootstrap import profiles_many, scale_dof
from screening.analysis.kappa.models import KAPPA_MODELS
from screening.analysis.kappa.selection import ALTERNATIVES, decide, goodness_bootstrap, null_world

__all__ = ["LR_DOF_DIRECTIONS", "floor_errors", "profile_errors", "d0_of", "fit_rule", "signed_kappa2",
           "goodness_null_world",
           "kappa_family", "kappa_of", "kappa_err"]


def floor_errors(values, errors):
    """``errors`` floored at 1e-12 of the largest |value| of each row [length]."""
    # A bin with identical values (exact synthetic data) has zero scatter: floor it.
    scale = np.maximum(np.max(np.abs(values), axis=-1, keepdims=True), 1e-300)
    return np.maximum(errors, 1e-12 * scale)


def profile_errors(p):
    """Floored errors of the radial displacement of the profile ``p`` [length]."""
    return floor_errors(p.d_r, p.d_r_err)


def d0_of(options, d0):
    """The fixed amplitude of the fits [length], or None for a free one."""
    if options.d0_mode == "fixed":
        if d0 is None:
            raise ParameterError("d0", "is needed with d0_mode='fixed' (the imposed d(r_in))")
        return require_finite("d0", d0)
    return None


LR_DOF_DIRECTIONS = 2  # the rule's ν in units of the sectors' S - 1 (fit_rule)


def signed_kappa2(boot):
    """Per replicate, the κ² of the κ family (screened, κ² ≥ 0, or localised, κ² ≤ 0)
    with the smaller χ²: the signed estimator the data's κ² comes from
    (:func:`kappa_family`), so its spread is that estimator's.  Held to the data's
    family instead, replicates near κ² = 0 could not cross 0 and the error came out
    7–10 % small there (docs/kappa.md)."""
    (c_s, k_s), (c_l, k_l) = boot["screened"], boot["localised"]
    return np.where(c_s <= c_l, k_s, k_l)


def fit_rule(prof, sums, fitter, d0_fit, draws, sectors, alpha, block=1):
    """Fit the data, then the replicates and their null-world twins on ``draws`` (drawn
    in circular blocks of ``block`` sectors: the small-cluster factors count S/block).

    Returns
    -------
    fits, decision, boot, (Y, E)
        The fits of the data (model -> :class:`~screening.analysis.kappa.models.ModelFit`),
        the rule's :class:`~screening.analysis.kappa.selection.Decision` (its p mixed
        over the bootstrap's scale, ν = :data:`LR_DOF_DIRECTIONS` times
        :func:`~screening.analysis.kappa.bootstrap.scale_dof` of the sectors and the
        samples in ``sums``), the replicate κ² (aligned with
        ``draws``) per κ family and ``"signed"`` (:func:`signed_kappa2`), and the
        replicate profiles and errors.
    """
    fits = fitter.fit(prof.d_r, profile_errors(prof), d0_fit)
    mu0 = fitter.curve(fits["elastic"])
    Y, E = profiles_many(draws, *sums)
    E = floor_errors(Y, E)
    boot = fitter.fit_many(Y, E, d0_fit)
    Z = null_world(Y, prof.d_r[None, :], mu0[None, :], sectors, block)
    nf = fitter.fit_many(Z, E, d0_fit)
    null = [{m: max(nf["elastic"][0][i] - nf[m][0][i], 0.0) for m in ALTERNATIVES}
            for i in range(len(draws))]
    # T probes two directions of the profile (the κ families and the compliant one), each
    # with S - 1 degrees of freedom in the bootstrap's covariance: ν = 2 (S - 1), as
    # measured (2/CV² of the mean T* over data sets: 25-32 on white noise, 18.5 on the
    # real noise; docs/kappa.md)
    dof = LR_DOF_DIRECTIONS * scale_dof(sectors, len(sums[0]) // sectors, block)
    reps = {m: boot[m][1] for m in KAPPA_MODELS} | {"signed": signed_kappa2(boot)}
    return fits, decide(fits, null, alpha, dof), reps, (Y, E)


def goodness_null_world(fits, model, fitter, prof, Y, E, d0_fit, sectors, block=1):
    """Null-world goodness of fit of ``model`` (replicates built on its own curve)."""
    Z = null_world(Y, prof.d_r[None, :], fitter.curve(fits[model])[None, :], sectors, block)
    return goodness_bootstrap(fits[model].chi2, fitter.fit_many(Z, E, d0_fit)[model][0])


def kappa_family(fits, model):
    """``model`` if it is a κ family, else the κ family with the smaller χ²."""
    return model if model in KAPPA_MODELS else min(KAPPA_MODELS, key=lambda m: fits[m].chi2)


def kappa_of(kappa2):
    """κ = sqrt(κ²) (None for κ² < 0 or unknown)."""
    return None if kappa2 is None or not np.isfinite(kappa2) or kappa2 < 0 else math.sqrt(kappa2)


def kappa_err(kappa2, kappa2_err):
    """Error of κ = sqrt(κ²) from that of κ² (None for κ² < 0 or unknown)."""
    if kappa2 is None or not np.isfinite(kappa2_err) or not np.isfinite(kappa2) or kappa2 < 0:
        return None
    if kappa2 == 0:
        return math.sqrt(kappa2_err)
    return kappa2_err / (2 * math.sqrt(kappa2))
