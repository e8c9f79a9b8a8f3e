"""Where a fit fails: κ² and the residual of the verdict's model per angular sector.

:func:`sector_table` gives ``KappaResult.sectors``: for each of the S angular sectors,
the signed κ² of the better κ family fitted to that sector's profile alone and the
residual χ² per bin of the verdict's model; and the scatter of the sector profiles about
the mean profile (:class:`~screening.analysis.kappa.blocks.Heterogeneity`).
"""

from __future__ import annotations

import math

import numpy as np

from screening.analysis import coarse
from screening.analysis.kappa.blocks import Heterogeneity, SectorRow, SectorTable
from screening.analysis.kappa.fitting import kappa_family, profile_errors
from screening.analysis.kappa.models import KAPPA_MODELS, MODELS

__all__ = ["sector_table"]


def _sector_profile(edges, sums, s, sectors):
    w = np.zeros(sectors)
    w[s] = 1.0
    return coarse.profile_from_sums(edges, *sums, weights=w)


def _sector_row(edges, sums, fitter, mu, d0_fit, s, sectors):
    """(κ², residual χ² per bin, count) of sector ``s``."""
    p = _sector_profile(edges, sums, s, sectors)
    ok = p.count >= 2
    e = profile_errors(p)
    res = float(np.mean(((p.d_r[ok] - mu[ok]) / e[ok]) ** 2)) if ok.any() else math.nan
    k2 = math.nan
    if ok.all():  # signed κ² of whichever κ family fits this sector better
        f = fitter.fit(p.d_r, e, d0_fit, refine=False)
        k2 = min((f[m] for m in KAPPA_MODELS), key=lambda g: g.chi2).kappa2
    return k2, res, int(p.count.sum())


def _heterogeneity(edges, sums, sectors):
    """Angular heterogeneity: sector profiles about the mean profile, bins independent."""
    mean = coarse.profile_from_sums(edges, *sums)
    chi2_het, dof = 0.0, -len(edges) + 1
    for s in range(sectors):
        p = _sector_profile(edges, sums, s, sectors)
        ok = p.count >= 2
        chi2_het += float(np.sum(((p.d_r[ok] - mean.d_r[ok]) / profile_errors(p)[ok]) ** 2))
        dof += int(ok.sum())
    # No p-value: the ratio is 1 only for independent particles; real non-affine fields
    # are spatially correlated (measured 170 and 72 on the shipped N = 45 000 runs).
    return Heterogeneity(chi2_dof=chi2_het / dof if dof > 0 else math.nan)


def sector_table(edges, sums, fitter, fits, model, d0_fit, sectors) -> SectorTable:
    """Signed κ² (the better κ family in each sector) and residual of ``model`` per
    angular sector.

    Parameters
    ----------
    edges, sums
        Fit bin edges [length] and their per-sector sums
        (:func:`screening.analysis.coarse.sector_sums`).
    fitter : ProfileFitter
    fits : dict
        The fits of the whole profile, model -> ModelFit.
    model : str
        The verdict's model, whose residual is reported.
    d0_fit : float or None
        Fixed amplitude [length], or None (free).
    sectors : int

    Returns
    -------
    SectorTable
    """
    mu = fitter.curve(fits[model]) if model in MODELS else None
    raw = [_sector_row(edges, sums, fitter, mu, d0_fit, s, sectors) for s in range(sectors)]
    med = float(np.nanmedian([res for _, res, _ in raw]))
    rows = tuple(SectorRow(sector=s, theta_deg=[-180 + 360 * s / sectors,
                                                -180 + 360 * (s + 1) / sectors],
                           kappa2=k2, residual_chi2_per_bin=res, count=n,
                           residual_relative=res / med if med > 0 else math.nan)
                 for s, (k2, res, n) in enumerate(raw))
    return SectorTable(global_kappa_model=kappa_family(fits, model), residual_model=model,
                       rows=rows, heterogeneity=_heterogeneity(edges, sums, sectors))
