r"""κ of a displacement field: :func:`estimate_kappa`, the orchestration of the estimator.

It returns a :class:`~screening.analysis.kappa.result.KappaResult`.  Pipeline (each step
in its own module):

1. **Selection of particles** (:mod:`~screening.analysis.kappa.annulus`): the centre
   (given, or the circle fitted to the convex hull of the positions, i.e. a circular
   container's wall), the user's
   ``mask`` (e.g. rattlers, :mod:`~screening.analysis.kappa.readers`), the annulus
   ``r_in <= r <= r_out``; the rigid rotation about the centre (the zero mode of a
   frictionless packing in a circular wall) is fitted on the particles inside the
   annulus only and removed.
2. **Profiles**: per-sector sums of the radial displacement in fit bins and in fine
   dipole bins (:func:`screening.analysis.coarse.sector_sums`).
3. **Fit** of the four models (:mod:`~screening.analysis.kappa.models`) and the **dipole**
   ratio (:mod:`~screening.analysis.kappa.dipole`); beside them, the elastic null models with
   moduli varying in r (graded, two-zone: :mod:`~screening.analysis.kappa.graded`), each tested
   against Eq. 1 on the same null-world replicates but not part of the verdict.
4. **Bootstrap** over angular sectors on shared draws
   (:mod:`~screening.analysis.kappa.bootstrap`): errors (times √(S/(S−1))), the per-replicate
   combination of fit and dipole, and the null-world replicates of the significance rule
   (:mod:`~screening.analysis.kappa.selection`).
5. **Diagnostics**: goodness of fit, κ² and residual per angular sector, the verdict
   with more of the inner layers excluded (``range_scan``) and with the node r_out moved
   (``node_scan``), and an FE cross-check of the 2D field.

**Units.**  Every default length is a multiple of the mean nearest-neighbour spacing
:math:`s` of the positions (for a dense packing, about one disk diameter): the fit
range :math:`[r_{in} + 2s, r_{out} - s]`, fit bins at least :math:`s` wide, dipole bins
:math:`0.9 s`, range-scan exclusions :math:`5s, 10s`, node offsets
:math:`\pm 0.5s, \pm s`, the FE mesh and kernel width.  The κ search runs in
:math:`\kappa r_{out}` and the dipole windows are fractions of the range.  So the result
is invariant under a change of length unit (κ scales as 1/length) and, with the centre
fitted, under a translation of the data.

**Which radius plays r_in** for an inflation run: the first layer of disk centres,
:math:`r_{in} = r_c + \bar a`, because those are the material points whose displacement
is the imposed :math:`d_0 = r_c^{after} - r_c`; likewise :math:`r_{out} = r_{wall} -
\bar a` (:func:`~screening.analysis.kappa.readers.read_inflation`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from screening.analysis import coarse
from screening.analysis.coarse import points
from screening.analysis.kappa.annulus import (Annulus, centre_of, mask_of, mean_spacing,
                                              select_annulus)
from screening.analysis.kappa.binned import binned_analysis, check_counts
from screening.analysis.kappa.blocks import Selection
from screening.analysis.kappa.fecheck import fe_cross_check
from screening.analysis.kappa.fitting import d0_of
from screening.analysis.kappa.inputs import (OUTER_PART, centre_warning, check_coverage, check_extent,
                                             check_field)
from screening.analysis.kappa.models import KAPPA_MODELS
from screening.analysis.kappa.options import KappaOptions
from screening.analysis.kappa.pooled import PooledKappaResult, analyse_pooled
from screening.analysis.kappa.pressure import pressure_arg, pressure_table
from screening.analysis.kappa.result import KappaResult
from screening.analysis.kappa.samples import Samples
from screening.analysis.kappa.scans import node_scan, range_scan
from screening.errors import ParameterError, require_annulus, require_finite

__all__ = ["estimate_kappa", "Binning"]


@dataclass(frozen=True)
class Binning:
    """The bins of one analysis and the particles' per-sector sums in them.

    Attributes
    ----------
    r_in, r_out : float
        Scene radii [length].
    r_min, r_max : float
        Analysed range [length].
    bins : int
        Fit bins.
    edges, fine : arrays
        Fit and dipole bin edges [length].
    sums, fine_sums : lists
        Their per-sector sums (:func:`screening.analysis.coarse.sector_sums`).
    in_range : int
        Particles inside [r_min, r_max].
    annulus : Annulus
        The analysed particles.
    """

    r_in: float
    r_out: float
    r_min: float
    r_max: float
    bins: int
    edges: np.ndarray
    fine: np.ndarray
    sums: list
    fine_sums: list
    in_range: int
    annulus: Annulus


def _range(o, r_in, r_out, s):
    """(r_min, r_max, s): the analysed range [length], by default ``inner_layers`` and
    ``outer_layers`` mean spacings ``s`` [length] inside the scene."""
    for name, v in (("r_min", o.r_min), ("r_max", o.r_max)):
        if v is not None:
            require_finite(name, v)
    r_min = r_in + o.inner_layers * s if o.r_min is None else float(o.r_min)
    r_max = r_out - o.outer_layers * s if o.r_max is None else float(o.r_max)
    if not (r_in <= r_min < r_max <= r_out):
        raise ParameterError("r_min/r_max", f"must satisfy r_in <= r_min < r_max <= r_out, got "
                                            f"[{r_min:.6g}, {r_max:.6g}] in [{r_in}, {r_out}]")
    return r_min, r_max, s


def _default_bins(o, r_min, r_max, s, n_range):
    """Fit bins at least ``bin_layers`` spacings s wide and ``min_per_bin`` full (at most
    ``max_bins``, at least 4) for ``n_range`` particles in [r_min, r_max]."""
    return int(max(4, min(o.max_bins, (r_max - r_min) // (o.bin_layers * s),
                          n_range // o.min_per_bin)))


def _n_range(a, r_min, r_max):
    r = a.polar[0]
    return int(np.count_nonzero((r >= r_min) & (r <= r_max)))


def _binning(o, r_in, r_out, r_min, r_max, s, a, bins=None) -> Binning:
    """The bins of the annulus ``a`` in [r_min, r_max]: ``bins`` fit bins (default the
    user's, else :func:`_default_bins`), dipole bins ``dipole_bin_layers`` s wide."""
    r, theta, d_r, d_t = a.polar
    n_range = _n_range(a, r_min, r_max)
    bins = bins or o.bins or _default_bins(o, r_min, r_max, s, n_range)
    S = int(o.sectors)
    edges = coarse.bin_edges(r_min, r_max, bins=bins)
    fine = coarse.bin_edges(r_min, r_max, width=o.dipole_bin_layers * s)
    return Binning(r_in, r_out, r_min, r_max, bins, edges, fine,
                   coarse.sector_sums(r, theta, (d_r, d_t), edges, S),
                   coarse.sector_sums(r, theta, (d_r, d_t), fine, S), n_range, a)


def _check_binning(o, binning, c):
    """Before any fit: the user's bin count (that error names what they set), then the
    angular coverage of the outer part of the range about the centre ``c``."""
    r_min, r_max = binning.r_min, binning.r_max
    if o.bins is not None:
        check_counts(*(coarse.profile_from_sums(e, *v) for e, v in (
            (binning.edges, binning.sums), (binning.fine, binning.fine_sums))), binning.bins,
            r_min, r_max, binning.fine)
    check_coverage(binning.annulus.polar[0], binning.annulus.polar[1],
                   r_max - OUTER_PART * (r_max - r_min), r_max, int(o.sectors), c)


def _checked_pressure(pressure):
    """The (r, P) table of ``pressure`` checked up front (None: None)."""
    pressure = pressure_arg(pressure)
    return None if pressure is None else pressure_table(*pressure)


def _selection(n, keep, binning) -> Selection:
    a = binning.annulus
    return Selection(given=int(n), masked_out=int(np.count_nonzero(~keep)),
                     in_annulus=int(np.count_nonzero(a.inside)), analysed=int(len(a.polar[0])),
                     in_range=binning.in_range, rotation_removed=a.rotation)


def _fe_check(o, main, a, r_in, r_out, s):
    """The FE cross-check of the verdict's κ² (the better κ family's for an elastic one)."""
    res = main.result
    km = res.fit.kappa_model
    k2 = res.kappa2 if res.model in KAPPA_MODELS else main.fits[km].kappa2
    return fe_cross_check(a.x, a.d, r_in, r_out, k2, main.fits[km].amplitude,
                          main.fits["elastic"].amplitude, width=o.cg_width_layers * s,
                          h=o.fe_h_layers * s)


def _prepared(sample, r_in, r_out):
    """One sample of a pooled analysis checked as :func:`estimate_kappa` checks its data:
    (n, keep, centre, spacing, warning or None, Annulus)."""
    x = points("positions", sample.positions)
    d = points("displacements", sample.displacements, len(x))
    keep = mask_of(sample.mask, len(x))
    c, rule = centre_of(x, sample.centre)
    s = mean_spacing(x)
    check_field(d, keep, s)
    check_extent(x, keep, c, r_out, s)
    return len(x), keep, c, s, centre_warning(x, keep, c, rule, s), select_annulus(
        x, d, r_in, r_out, c, keep)


def _labelled(label, fn, *args):
    """``fn(*args)`` with a ParameterError's message prefixed by the sample's label."""
    try:
        return fn(*args)
    except ParameterError as exc:
        raise ParameterError(exc.name, f"{label}: {exc.message}") from None


def _estimate_pooled(samples, r_in, r_out, d0, o, pressure) -> PooledKappaResult:
    """The pooled analysis of :class:`Samples` on shared bins (:mod:`~screening.analysis.kappa.pooled`):
    the range and bins from the samples' mean spacing, the fewest default bins of any."""
    labels = samples.labels()
    prep = [_labelled(lab, _prepared, smp, r_in, r_out) for lab, smp in zip(labels, samples.items)]
    s = float(np.mean([p[3] for p in prep]))
    r_min, r_max, _ = _range(o, r_in, r_out, s)
    bins = o.bins or min(_default_bins(o, r_min, r_max, s, _n_range(p[5], r_min, r_max))
                         for p in prep)
    binnings = [_binning(o, r_in, r_out, r_min, r_max, s, p[5], bins) for p in prep]
    for lab, b, p in zip(labels, binnings, prep):
        _labelled(lab, _check_binning, o, b, p[2])
    res = analyse_pooled(binnings[0].edges, [b.sums for b in binnings], binnings[0].fine,
                         [b.fine_sums for b in binnings], r_in=r_in, r_out=r_out, d0=d0,
                         options=o, labels=labels, pressure=pressure,
                         selections=[_selection(p[0], p[1], b) for p, b in zip(prep, binnings)])
    warnings = tuple(f"{lab}: {p[4]}" for lab, p in zip(labels, prep) if p[4])
    return replace(res, warnings=warnings + res.warnings)


def estimate_kappa(positions, displacements=None, *, r_in, r_out, centre=None, d0=None,
                   mask=None, options: KappaOptions | None = None, progress=None,
                   pressure=None) -> KappaResult | PooledKappaResult:
    r"""κ by fit and by dipoles, with bootstrap errors, the verdict and its diagnostics.

    Parameters
    ----------
    positions : (N, 2) array or Samples
        Reference positions (before the perturbation) [length]; or several samples of
        one scene (:class:`~screening.analysis.kappa.samples.Samples`, each with its
        positions, displacements, mask and centre): then they are analysed together
        (:mod:`~screening.analysis.kappa.pooled`) and a
        :class:`~screening.analysis.kappa.pooled.PooledKappaResult` is returned.
    displacements : (N, 2) array
        Displacements [length] (not with Samples).
    r_in : float
        Radius from the centre where the perturbation is imposed [length] (an
        inflation run: r_c + mean disk radius).
    r_out : float
        Radius of the node d = 0 [length] (an inflation run: wall − mean disk radius).
    centre : (2,) sequence, optional
        Centre of the scene [length]; default
        :func:`~screening.analysis.kappa.annulus.fit_centre` of the positions.
    d0 : float, optional
        Imposed d(r_in) [length]; needed only with ``d0_mode="fixed"``.
    mask : (N,) bool array, optional
        Particles to use (e.g. False for rattlers).
    options : KappaOptions
    progress : callable, optional
        ``progress(i, total)`` during the bootstrap.
    pressure : (r, P) pair of arrays or dict, optional
        Radial profile of the local pressure of the perturbed packing, radii from the
        centre [length] and P > 0 [force/length], e.g.
        :func:`~screening.analysis.kappa.pressure.pressure_profile` (``ParticleData.pressure``
        of an inflation run): enables the ``graded_pressure`` model (moduli ∝ P^(1/3)).
        Without it only the power-law graded model and the two-zone model are fitted.

    Returns
    -------
    KappaResult or PooledKappaResult
        With ``warnings`` (a given centre far from the fitted one); a field without
        displacements, ``r_out`` past the particles or empty outer sectors raise
        ParameterError before any fit (:mod:`~screening.analysis.kappa.inputs`).
    """
    o = options or KappaOptions()
    pressure = _checked_pressure(pressure)
    if isinstance(positions, Samples):
        return _pooled_entry(positions, displacements, centre, mask, r_in, r_out, d0, o, pressure)
    if displacements is None:
        raise ParameterError("displacements", "are needed (an (N, 2) array), unless positions "
                                              "is a Samples record")
    return _estimate_one(positions, displacements, r_in, r_out, centre, d0, mask, o, progress,
                         pressure)


def _pooled_entry(samples, displacements, centre, mask, r_in, r_out, d0, o, pressure):
    """:func:`estimate_kappa` of a :class:`Samples` record: the arguments that belong to
    each sample refused, then :func:`_estimate_pooled`."""
    for name, v in (("displacements", displacements), ("centre", centre), ("mask", mask)):
        if v is not None:
            raise ParameterError(name, "belongs to each Sample of a pooled analysis, not "
                                       "to estimate_kappa")
    r_in, r_out = require_annulus(r_in, r_out)
    d0 = samples.d0 if d0 is None else d0
    d0_of(o, d0)
    return _estimate_pooled(samples, r_in, r_out, d0, o, pressure)


def _estimate_one(positions, displacements, r_in, r_out, centre, d0, mask, o, progress,
                  pressure) -> KappaResult:
    """:func:`estimate_kappa` of one sample (arguments as there, options ``o``)."""
    x = points("positions", positions)
    d = points("displacements", displacements, len(x))
    r_in, r_out = require_annulus(r_in, r_out)
    d0_fit = d0_of(o, d0)
    if d0 is not None:
        d0 = require_finite("d0", d0)
    keep = mask_of(mask, len(x))
    c, centre_rule = centre_of(x, centre)
    r_min, r_max, s = _range(o, r_in, r_out, mean_spacing(x))
    check_field(d, keep, s)
    check_extent(x, keep, c, r_out, s)
    warnings = tuple(w for w in (centre_warning(x, keep, c, centre_rule, s),) if w)
    a = select_annulus(x, d, r_in, r_out, c, keep)
    binning = _binning(o, r_in, r_out, r_min, r_max, s, a)
    _check_binning(o, binning, c)
    main = binned_analysis(binning.edges, binning.sums, binning.fine, binning.fine_sums,
                           r_in, r_out, d0, o, None, progress, pressure)
    scan_main = (main.profile, main.fitter, main.draws, main.result.fit.sector_block.block)
    scans = dict(range_scan=tuple(range_scan(a.polar, binning, scan_main, d0_fit, o, s)),
                 node_scan=tuple(node_scan(binning, scan_main, d0_fit, o, s)))
    res = main.result
    scene = replace(res.scene, centre=[float(c[0]), float(c[1])], centre_rule=centre_rule,
                    spacing=s, d0=d0)
    return replace(res, **scans, scene=scene, selection=_selection(len(x), keep, binning),
                   warnings=warnings,
                   fe_check=_fe_check(o, main, a, r_in, r_out, s) if o.fe_check else None)
