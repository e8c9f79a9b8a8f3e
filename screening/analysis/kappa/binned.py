"""The estimators, bootstrap and verdict on per-sector sums: :func:`analyse_binned`.

No particles are needed: the fit and dipole bins' per-sector sums
(:func:`screening.analysis.coarse.sector_sums`) carry everything.  In order: the four
models and the rule on shared sector-bootstrap draws
(:mod:`~screening.analysis.kappa.fitting`), the graded and two-zone tests beside them
(:mod:`~screening.analysis.kappa.graded_block`), the dipole ratio on the same draws, the
per-replicate combination of both, the verdict with its null-world goodness of fit, and
the per-sector table (:mod:`~screening.analysis.kappa.sectors`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from screening.analysis import coarse
from screening.errors import ParameterError, require_annulus
from screening.analysis.kappa.angular import SectorBlock, block_draws, check_block, choose_block
from screening.analysis.kappa.blocks import Combined, DipoleBlock, FitBlock, SceneBlock
from screening.analysis.kappa.bootstrap import (Replicates, combine, error_scale,
                                                inverse_variance_weights, profiles_many,
                                                scale_dof, sector_draws, signed_err)
from screening.analysis.kappa.dipole import DipoleWindows
from screening.analysis.kappa.fitting import (d0_of, fit_rule, goodness_null_world, kappa_err,
                                              kappa_family, kappa_of, profile_errors,
                                              signed_kappa2)
from screening.analysis.kappa.graded import GradedFitter
from screening.analysis.kappa.graded_block import graded_block
from screening.analysis.kappa.models import KAPPA_MODELS, MODELS, Bins, ProfileFitter
from screening.analysis.kappa.options import KappaOptions
from screening.analysis.kappa.pressure import pressure_arg
from screening.analysis.kappa.resolution import resolution
from screening.analysis.kappa.result import KappaResult
from screening.analysis.kappa.sectors import sector_table
from screening.analysis.kappa.studentized import bootstrap_t
from screening.analysis.kappa.selection import (NO_FIT_P, RULE, Decision, decide_dipole, goodness,
                                                null_world, smallest_p)

__all__ = ["analyse_binned", "BinnedAnalysis", "binned_analysis", "check_counts"]


@dataclass(frozen=True)
class BinnedAnalysis:
    """:func:`binned_analysis`'s result and what the scans and the FE check reuse.

    Attributes
    ----------
    result : KappaResult
    fits : dict
        Model -> :class:`~screening.analysis.kappa.models.ModelFit` of the data.
    fitter : ProfileFitter
    profile : RadialProfile
        The fit bins' profile.
    draws : (B, S) array
        The bootstrap draws valid on both binnings.
    decision : Decision
        The rule's outcome, with the null-world statistics.
    """

    result: KappaResult
    fits: dict
    fitter: ProfileFitter
    profile: coarse.RadialProfile
    draws: np.ndarray
    decision: Decision | None = None


@dataclass(frozen=True)
class _Verdict:
    model: str
    chosen: str
    p_value: float
    goodness_p: float
    kappa2: float | None
    kappa: float | None


def analyse_binned(edges, sums, fine, fine_sums, *, r_in, r_out, d0=None, options=None,
                   fitter=None, progress=None, pressure=None) -> KappaResult:
    """The estimators, bootstrap and verdict on per-sector sums (no particles needed).

    Parameters
    ----------
    edges, fine : arrays
        Fit and dipole bin edges [length].
    sums, fine_sums : lists
        Per-sector sums from :func:`screening.analysis.coarse.sector_sums` (with the radial and
        azimuthal displacement as values) for each binning.
    r_in, r_out : float
        Scene radii [length].
    d0 : float, optional
        Imposed d(r_in) [length]; needed with ``d0_mode="fixed"``.
    options : KappaOptions
    fitter : ProfileFitter, optional
        Reused for the same edges and radii (it caches the κ grid).
    pressure : optional
        Radial pressure profile for the ``graded_pressure`` model, as in
        :func:`~screening.analysis.kappa.estimator.estimate_kappa`.

    Returns
    -------
    KappaResult
        Without range and node scans (those need the particles).
    """
    return binned_analysis(edges, sums, fine, fine_sums, r_in, r_out, d0, options, fitter,
                           progress, pressure).result


@functools.lru_cache(maxsize=8)
def _graded_fitter(edges, r_in, r_out, lam_over_mu):
    # calibration loops analyse many profiles on the same bins: build the grids once
    return GradedFitter(np.frombuffer(edges), r_in, r_out, lam_over_mu)


def check_counts(prof, fine_prof, bins, r_min, r_max, fine):
    """Refuse fit bins with fewer than 3 particles or empty dipole bins."""
    if np.any(prof.count < 3):
        raise ParameterError("bins", f"too many for the data: some of the {bins} bins in "
                                     f"[{r_min:.3g}, {r_max:.3g}] hold fewer than 3 particles")
    if np.any(fine_prof.count < 1):
        raise ParameterError("dipole_bin_layers", f"too small for the data: some of the "
                                                  f"{len(fine) - 1} dipole bins are empty")


def _graded(o, edges, prof, fitter, reps, d0_fit, r_in, r_out, pressure, scale, block):
    """The graded and two-zone block (None with ``graded=False``)."""
    if not o.graded:
        return None
    pr, note = pressure_arg(pressure), None
    gfit = _graded_fitter(np.asarray(edges, float).tobytes(), r_in, r_out, o.lam_over_mu)
    if pr is not None:
        try:
            gfit = GradedFitter(edges, r_in, r_out, o.lam_over_mu, pr)
        except ParameterError as exc:
            # the radial solve of a rough measured table: report it, keep the rest
            note, pr = f"graded_pressure not fitted: {exc}", None
    Y, E = reps
    block = graded_block(gfit, prof.d_r, profile_errors(prof), fitter.eq1, Y, E, d0_fit,
                         int(o.sectors), o.alpha, scale, block)
    return replace(block, pressure_profile=None if pr is None else {"r": pr[0], "pressure": pr[1]},
                   note=note, range=[float(edges[0]), float(edges[-1])])


def _dipole(o, fine, fine_sums, fprof, fitter, fits, valid, progress, scale, dof, block):
    """The dipole block on the valid draws; its null world is the Eq. 1 fit on the fine
    bins.  Returns the block and the replicates' aggregate κ²."""
    S = int(o.sectors)
    windows = DipoleWindows.multiscale(fine)
    sliding = DipoleWindows.sliding(fine, o.windows)
    mu0_fine = fitter.curve(fits["elastic"], Bins(fine))
    dip_k2, _ = windows.kappa2(fprof.d_r)
    _, dip_local = sliding.kappa2(fprof.d_r)
    dip_N, dip_P = sliding.fluxes(fprof.d_r)
    G, _ = profiles_many(valid, *fine_sums)
    boot_dip = windows.kappa2_many(G)
    null_dip = windows.kappa2_many(null_world(G, fprof.d_r[None, :], mu0_fine[None, :], S, block))
    boot_slide = sliding.fluxes_many(G)[0]
    if progress:
        progress(len(valid), len(valid))
    dip_model, dip_p = decide_dipole(dip_k2, null_dip, o.alpha, dof)
    dip_err = scale * signed_err(boot_dip)
    block = DipoleBlock(
        model=dip_model, p_value=dip_p, kappa2=dip_k2, kappa=kappa_of(dip_k2),
        kappa2_err=dip_err, kappa_err=kappa_err(dip_k2, dip_err),
        range=[float(fine[0]), float(fine[-1])], bin_width=float(fine[1] - fine[0]),
        window_centres=sliding.centres, window_half_width=sliding.halves,
        local_kappa2=dip_local, dipole_flux=dip_N, displacement_flux=dip_P,
        dipole_flux_err=np.std(boot_slide, axis=0, ddof=1) if len(boot_slide) > 1
        else np.full(len(dip_N), np.nan))
    return block, boot_dip


#: the random stream of the parametric world (its seed is ``[options.seed, this]``)
PARAMETRIC_STREAM = 26


def parametric_variances(o, prof, fprof, fitter, d0_fit):
    """(var fit κ², var dipole κ²) in the parametric world: the data's fit and dipole
    profiles plus independent normal noise of each bin's own (independent-particle)
    error, ``options.bootstrap`` draws on a seed of its own; the fit's replicates take
    their better κ family as the data's does.  They set the combination's weights
    (:func:`~screening.analysis.kappa.bootstrap.inverse_variance_weights`): unlike the
    sector bootstrap's spreads they do not depend on which sectors the sample happened
    to draw (module docstring of :mod:`~screening.analysis.kappa.bootstrap`)."""
    B = int(o.bootstrap)
    rng = np.random.default_rng([int(o.seed), PARAMETRIC_STREAM])
    e_fit = profile_errors(prof)
    Y = prof.d_r[None, :] + e_fit[None, :] * rng.standard_normal((B, len(e_fit)))
    var_fit = float(np.var(signed_kappa2(fitter.fit_many(Y, np.broadcast_to(e_fit, Y.shape),
                                                          d0_fit)), ddof=1))
    e_dip = np.nan_to_num(fprof.d_r_err, nan=0.0)
    G = fprof.d_r[None, :] + e_dip[None, :] * rng.standard_normal((B, len(e_dip)))
    k2 = DipoleWindows.multiscale(fprof.edges).kappa2_many(G)
    return var_fit, float(np.var(k2[np.isfinite(k2)], ddof=1))


def _combined(o, fit_k2, fit_err, dip, boot_fit, boot_dip, n_valid, scale, weights=None):
    """Fit and dipole combined per replicate ("both"), or the one the method names;
    ``weights`` (fit, dipole) fixed, default the replicates' inverse variances."""
    S = int(o.sectors)
    if o.method == "both":
        comb = combine(fit_k2, dip.kappa2, boot_fit, boot_dip, scale, weights)
    elif o.method == "fit":
        comb = {"kappa2": fit_k2, "kappa2_err": fit_err, "weights": [1.0, 0.0],
                "correlation": math.nan, "replicates": n_valid}
    else:
        comb = {"kappa2": dip.kappa2, "kappa2_err": dip.kappa2_err, "weights": [0.0, 1.0],
                "correlation": math.nan, "replicates": n_valid}
    return Combined(**comb)


def _verdict(o, dec, dip, comb, fits, fitter, prof, reps, d0_fit, fit_k2, block):
    """The verdict: the rule's model (the dipole's with ``method="dipole"``), ``no_fit``
    where its null-world goodness p is below NO_FIT_P, and its κ², κ."""
    fit_method = o.method != "dipole"
    chosen, p_value = (dec.model, dec.p_value) if fit_method else (dip.model, dip.p_value)
    gof = goodness_null_world(fits, chosen if fit_method else "elastic", fitter, prof, *reps,
                              d0_fit, int(o.sectors), block)
    model = "no_fit" if (np.isfinite(gof) and gof < NO_FIT_P and fit_method) else chosen
    if model in KAPPA_MODELS:
        kappa2 = comb.kappa2
        if kappa2 is not None and np.isfinite(kappa2) and np.sign(kappa2) != (
                1 if model == "screened" else -1):
            kappa2 = fit_k2 if fit_method else dip.kappa2  # combination crossed 0
    elif model == "no_fit":
        kappa2 = None
    else:
        kappa2 = 0.0
    kappa = 0.0 if kappa2 == 0.0 else (kappa_of(kappa2) if model == "screened" else None)
    return _Verdict(model, chosen, p_value, gof, kappa2, kappa)


def _fit_block(o, dec, fits, fam, fit_err, gof, edges, blk):
    fit_k2 = fits[fam].kappa2
    return FitBlock(
        model=dec.model, kappa2=fit_k2, kappa=kappa_of(fit_k2), kappa2_err=fit_err,
        kappa_err=kappa_err(fit_k2, fit_err), kappa_model=fam,
        kappa_at_search_edge=bool(fits[fam].at_search_edge), score=dec.p_value,
        p_value=dec.p_value, statistic=dec.statistic, p_values=dec.p_values, test=RULE,
        replicates=dec.replicates,
        p_min=smallest_p(dec.replicates, dec.dof),  # the smallest p these replicates give
        chi2={m: f.chi2 for m, f in fits.items()},
        chi2_dof={m: f.chi2_dof for m, f in fits.items()},
        goodness_p={m: goodness(f) for m, f in fits.items()},  # plain chi2, independent bins
        goodness_p_null_world=gof, amplitude={m: f.amplitude for m, f in fits.items()},
        elastic_compliant_coefficients=list(fits["elastic_compliant"].coefficients),
        range=[float(edges[0]), float(edges[-1])], bins=len(edges) - 1, d0=o.d0_mode,
        sector_block=blk)


def _intervals(valid, boot_fit, fit_k2, boot_dip, dip, comb):
    """The studentised intervals (:mod:`~screening.analysis.kappa.studentized`) of the
    fit's, the dipole's and the combined κ² on the verdict's draws."""
    w = comb.weights
    both = np.asarray(boot_fit, float) * w[0] + np.asarray(boot_dip, float) * w[1]
    return (bootstrap_t(valid, boot_fit, fit_k2),
            replace(dip, interval=bootstrap_t(valid, boot_dip, dip.kappa2)),
            replace(comb, interval=bootstrap_t(valid, both, comb.kappa2)))


def _draws(o, fine, fine_sums, S):
    """The rule's bootstrap draws and how the sectors are resampled
    (:mod:`~screening.analysis.kappa.angular`): the i.i.d. draws, or, where the
    sectors' influence on the dipole κ² is correlated between neighbours (``"auto"``)
    or a block is given, circular blocks on the same seed."""
    base = sector_draws(S, int(o.bootstrap), o.seed)
    ok = base[Replicates(base, {"fine": (fine, fine_sums)}, {"fine": 1}).valid]
    k2 = DipoleWindows.multiscale(fine).kappa2_many(profiles_many(ok, *fine_sums)[0])
    blk = choose_block(ok, k2, S)  # the correlation is reported with a given block too
    if o.sector_block != "auto":
        L = check_block(o.sector_block, S)
        blk = replace(blk, block=L, blocks=S // L, rule="given")
    return (base if blk.block == 1 else block_draws(S, blk.block, int(o.bootstrap), o.seed)), blk


def binned_analysis(edges, sums, fine, fine_sums, r_in, r_out, d0, options, fitter, progress,
                    pressure=None, draws=None) -> BinnedAnalysis:
    """:func:`analyse_binned` (arguments as there), with what the scans reuse.

    ``draws`` (B, columns of ``sums``): the bootstrap draws to use instead of
    ``options.sectors`` resampled with replacement, e.g. the stratified draws of a
    pooled analysis (:func:`~screening.analysis.kappa.bootstrap.stratified_draws`), whose
    sums hold several samples' sectors; ``options.sectors`` stays the sectors per sample
    (the √(S/(S−1)) factors), and the per-sector table is left out (None)."""
    o = options or KappaOptions()
    r_in, r_out = require_annulus(r_in, r_out)
    d0_fit = d0_of(o, d0)
    S = int(o.sectors)
    prof = coarse.profile_from_sums(edges, *sums)
    fprof = coarse.profile_from_sums(fine, *fine_sums)
    check_counts(prof, fprof, len(edges) - 1, edges[0], edges[-1], fine)
    fitter = fitter or ProfileFitter(edges, r_in, r_out)
    pooled = draws is not None
    # a pooled analysis resamples i.i.d. sectors within each sample (its own draws)
    draws, blk = (np.asarray(draws), SectorBlock(block=1, blocks=S, rule="pooled")) if pooled \
        else _draws(o, fine, fine_sums, S)
    L = blk.block
    valid = draws[Replicates(draws, {"fit": (edges, sums), "fine": (fine, fine_sums)},
                             {"fit": 2, "fine": 1}).valid]
    fits, dec, boot, reps = fit_rule(prof, sums, fitter, d0_fit, valid, S, o.alpha, L)
    strata = len(sums[0]) // S  # the samples of a pooled analysis
    scale, dof = error_scale(S, strata, L), scale_dof(S, strata, L)
    graded = _graded(o, edges, prof, fitter, reps, d0_fit, r_in, r_out, pressure, scale, L)
    dip, boot_dip = _dipole(o, fine, fine_sums, fprof, fitter, fits, valid, progress, scale, dof, L)

    fam = kappa_family(fits, dec.model)
    # the replicates' own better κ family, as the data's fit_k2 (cluster bootstrap, S sectors)
    fit_err = scale * signed_err(boot["signed"])
    fit_k2 = fits[fam].kappa2
    weights = (inverse_variance_weights(*parametric_variances(o, prof, fprof, fitter, d0_fit))
               if o.method == "both" else None)
    comb = _combined(o, fit_k2, fit_err, dip, boot["signed"], boot_dip, len(valid), scale,
                     weights)
    fit_iv, dip, comb = _intervals(valid, boot["signed"], fit_k2, boot_dip, dip, comb)
    v = _verdict(o, dec, dip, comb, fits, fitter, prof, reps, d0_fit, fit_k2, L)
    res_block = resolution(fits, fitter, prof, reps, d0_fit, S, o.alpha, comb.kappa2,
                           comb.kappa2_err, v.model, o.kappa_of_interest,
                           dec.dof, L) if o.resolution else None
    best = v.chosen if v.chosen in MODELS else "elastic"
    result = KappaResult(
        model=v.model, kappa=v.kappa, kappa2=v.kappa2, kappa2_err=comb.kappa2_err,
        kappa_err=kappa_err(v.kappa2, comb.kappa2_err) if v.model == "screened" else None,
        p_value=v.p_value, best_model=best, goodness_p=v.goodness_p,
        fit=replace(_fit_block(o, dec, fits, fam, fit_err, v.goodness_p, edges, blk),
                    interval=fit_iv), dipole=dip,
        combined=comb,
        sectors=None if pooled else sector_table(edges, sums, fitter, fits, best, d0_fit, S),
        graded=graded, profile=prof,
        scene=SceneBlock(r_in=r_in, r_out=r_out, d0=d0,
                         range=[float(edges[0]), float(edges[-1])]),
        options=o, resolution=res_block)
    return BinnedAnalysis(result, fits, fitter, prof, valid, dec)
