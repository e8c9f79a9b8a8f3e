"""The verdict's robustness: the rule with more inner layers excluded, or the node moved.

``range_scan`` re-bins the particles from ``r_min + extra s`` (each extra of
``KappaOptions.exclude_layers``) keeping about the same bin width; ``node_scan`` keeps
the bins and moves the node r_out of the models by each of ``node_offsets`` s.  Both
reuse the main analysis' bootstrap draws (those valid on the new bins).
"""

from __future__ import annotations

from screening.analysis import coarse
from screening.analysis.kappa.blocks import ScanEntry
from screening.analysis.kappa.bootstrap import Replicates
from screening.analysis.kappa.fitting import fit_rule, goodness_null_world, kappa_family
from screening.analysis.kappa.models import KAPPA_MODELS, ProfileFitter

__all__ = ["scan_entry", "range_scan", "node_scan"]


def scan_entry(prof, sums, fitter, d0_fit, draws, options, block=1, **where) -> ScanEntry:
    """The rule on the profile ``prof`` (sums ``sums``) with ``fitter`` on ``draws`` (in
    blocks of ``block`` sectors); ``where`` names the change (``r_min``/``exclude_layers``
    or ``r_out``/``offset_layers``)."""
    S = int(options.sectors)
    fits, dec, _, (Y, E) = fit_rule(prof, sums, fitter, d0_fit, draws, S, options.alpha, block)
    fam = kappa_family(fits, dec.model)
    return ScanEntry(**where, model=dec.model, score=dec.p_value, p_value=dec.p_value,
                     kappa2=fits[dec.model].kappa2 if dec.model in KAPPA_MODELS else 0.0,
                     kappa2_best_family=fits[fam].kappa2, kappa_model=fam,
                     goodness_p=goodness_null_world(fits, dec.model, fitter, prof, Y, E, d0_fit, S,
                                                    block),
                     chi2_dof={m: f.chi2_dof for m, f in fits.items()})


def range_scan(polar, binning, main, d0_fit, options, spacing):
    """Entries with ``exclude_layers`` more spacings excluded next to r_min.

    Parameters
    ----------
    polar : (r, theta, d_r, d_theta) arrays
        The analysed particles about the centre [length], [rad], [length], [length].
    binning : Binning
        The main analysis' bins (:mod:`~screening.analysis.kappa.estimator`).
    main : (prof, fitter, draws, block)
        Its profile, fitter, valid bootstrap draws and their sectors per block.
    d0_fit : float or None
    options : KappaOptions
    spacing : float
        Mean spacing s [length].

    Returns
    -------
    list of ScanEntry
    """
    r, theta, d_r, d_t = polar
    prof, fitter, draws, block = main
    r_min, r_max, bins = binning.r_min, binning.r_max, binning.bins
    out = []
    for extra in options.exclude_layers:
        lo = r_min + extra * spacing
        if lo >= r_max - 4 * (r_max - r_min) / bins:
            continue
        if extra == 0:
            e2, sums2, f2, p2 = binning.edges, binning.sums, fitter, prof
        else:
            e2 = coarse.bin_edges(lo, r_max, bins=max(4, int(round(bins * (r_max - lo) /
                                                                 (r_max - r_min)))))
            sums2 = coarse.sector_sums(r, theta, (d_r, d_t), e2, int(options.sectors))
            p2 = coarse.profile_from_sums(e2, *sums2)
            f2 = ProfileFitter(e2, binning.r_in, binning.r_out)
        ok = Replicates(draws, {"f": (e2, sums2)}, {"f": 2}).valid
        out.append(scan_entry(p2, sums2, f2, d0_fit, draws[ok], options, block, r_min=lo,
                              exclude_layers=extra))
    return out


def node_scan(binning, main, d0_fit, options, spacing):
    """Entries with the node r_out moved by each of ``node_offsets`` spacings (arguments
    as :func:`range_scan`)."""
    prof, _, draws, block = main
    out = []
    for off in options.node_offsets:
        node = binning.r_out + off * spacing
        if node < binning.r_max or node <= binning.r_in:
            continue
        out.append(scan_entry(prof, binning.sums, ProfileFitter(binning.edges, binning.r_in, node),
                              d0_fit, draws, options, block, r_out=node, offset_layers=off))
    return out
