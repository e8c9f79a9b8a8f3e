r"""κ of a displacement field: :func:`estimate_kappa` and its :class:`KappaResult`.

Pipeline (each step in its own module):

1. **Selection of particles** (here): the centre (given, or the circle fitted to the
   convex hull of the positions, i.e. a circular container's wall), the user's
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

import functools
import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from screening.analysis import coarse
from screening.errors import ParameterError, require_annulus, require_finite, require_positive
from screening.provenance import _jsonable
from screening.continuum.theory import RadialSolution
from screening.analysis.kappa.bootstrap import (Replicates, combine, profiles_many, sector_draws, signed_err)
from screening.analysis.kappa.dipole import DipoleWindows
from screening.analysis.kappa.graded import GradedFitter, _pressure_table, graded_block, nu_of
from screening.analysis.kappa.models import KAPPA_MODELS, MODELS, Bins, ProfileFitter
from screening.analysis.kappa.selection import (ALTERNATIVES, NO_FIT_P, RULE, decide, decide_dipole, goodness, goodness_bootstrap, min_replicates, null_world)

__all__ = ["KappaOptions", "KappaResult", "estimate_kappa", "analyse_binned", "fit_centre",
           "mean_spacing", "fe_cross_check", "inject_screened"]


@dataclass(frozen=True)
class KappaOptions:
    """Settings of :func:`estimate_kappa`.  Lengths named ``*_layers`` are in units of
    the mean nearest-neighbour spacing s of the data; ``r_min``/``r_max`` are lengths.

    Attributes
    ----------
    method : {"both", "fit", "dipole"}
        Which estimator gives the verdict ("both": the fit's; κ² combines both).
    d0_mode : {"free", "fixed"}
        Amplitude of the fitted models: free (default: the first disk layers next to
        the inflated disk are not linear-elastic, so the imposed d0 is not the amplitude
        of the far field — measured on an N = 45 000, P = 50 run, fixing it pushes Eq. 1
        to χ²/dof = 54 where a free amplitude gives 2.1), or the imposed ``d0``.
    bins : int or None
        Fit bins over [r_min, r_max]; None: as many as keep each bin ``bin_layers``
        wide and ``min_per_bin`` full, at most ``max_bins``.
    r_min, r_max : float or None
        Analysed range [length]; default ``r_in + inner_layers s``, ``r_out -
        outer_layers s``.
    inner_layers, outer_layers, bin_layers, dipole_bin_layers : float
        See above; dipole bins are ``dipole_bin_layers s`` wide.
    min_per_bin, max_bins : int
    exclude_layers : tuple of float
        Extra exclusions next to r_min for the range scan [s].
    node_offsets : tuple of float
        Offsets of the node r_out for the node scan [s].
    windows : int
        Sliding windows for the local dipole ratio against r (Fig. 4).
    sectors, bootstrap, seed : int
        Angular sectors, bootstrap replicates (at least ``2/alpha``), random seed.
    alpha : float
        Significance level of the rule (:mod:`~screening.analysis.kappa.selection`).
    fe_check : bool
        Solve the screened and elastic FE problems and compare them with the
        coarse-grained 2D field (:func:`fe_cross_check`).
    cg_width_layers, fe_h_layers : float
        Kernel width and mesh size of that check [s].
    graded : bool
        Also fit the graded-elastic and two-zone models (:mod:`~screening.analysis.kappa.graded`).
    lam_over_mu : float
        λ/μ of those models (> −1); a radial graded profile depends on it through
        ν = λ/(λ + 2μ), a homogeneous one (Eq. 1) does not.
    """

    method: str = "both"
    d0_mode: str = "free"
    bins: int | None = None
    r_min: float | None = None
    r_max: float | None = None
    inner_layers: float = 2.0
    outer_layers: float = 1.0
    bin_layers: float = 1.0
    dipole_bin_layers: float = 0.9
    min_per_bin: int = 30
    max_bins: int = 30
    exclude_layers: tuple = (0.0, 5.0, 10.0)
    node_offsets: tuple = (-1.0, -0.5, 0.5, 1.0)
    windows: int = 8
    sectors: int = 16
    bootstrap: int = 200
    seed: int = 0
    alpha: float = 0.01
    fe_check: bool = True
    cg_width_layers: float = 2.7
    fe_h_layers: float = 3.6
    graded: bool = True
    lam_over_mu: float = 1.0

    def __post_init__(self):
        nu_of(self.lam_over_mu)
        if self.method not in ("both", "fit", "dipole"):
            raise ParameterError("method", f"must be fit, dipole or both, got {self.method!r}")
        if self.d0_mode not in ("fixed", "free"):
            raise ParameterError("d0", f"must be fixed or free, got {self.d0_mode!r}")
        if self.bins is not None and (isinstance(self.bins, bool) or int(self.bins) != self.bins
                                      or self.bins < 4):
            raise ParameterError("bins", f"must be an integer >= 4, got {self.bins!r}")
        if int(self.sectors) != self.sectors or self.sectors < 4:
            raise ParameterError("sectors", f"must be an integer >= 4, got {self.sectors}")
        if not 0 < self.alpha < 1:
            raise ParameterError("alpha", f"must be in (0, 1), got {self.alpha}")
        need = min_replicates(self.alpha)
        if int(self.bootstrap) != self.bootstrap or self.bootstrap < need:
            raise ParameterError("bootstrap", f"must be an integer >= {need} for alpha = "
                                              f"{self.alpha} (the smallest bootstrap p is "
                                              f"1/(1 + B); it must stay below alpha), got "
                                              f"{self.bootstrap}")
        for name in ("bin_layers", "dipole_bin_layers", "cg_width_layers", "fe_h_layers"):
            require_positive(name, getattr(self, name))
        for name in ("inner_layers", "outer_layers"):
            if require_finite(name, getattr(self, name)) < 0:
                raise ParameterError(name, f"must be >= 0, got {getattr(self, name)}")
        if int(self.min_per_bin) != self.min_per_bin or self.min_per_bin < 3:
            raise ParameterError("min_per_bin", f"must be an integer >= 3, got {self.min_per_bin}")
        if int(self.max_bins) != self.max_bins or self.max_bins < 4:
            raise ParameterError("max_bins", f"must be an integer >= 4, got {self.max_bins}")
        if any(not math.isfinite(v) or v < 0 for v in self.exclude_layers):
            raise ParameterError("exclude_layers", f"must be finite and >= 0, got "
                                                   f"{self.exclude_layers}")
        if any(not math.isfinite(v) for v in self.node_offsets):
            raise ParameterError("node_offsets", f"must be finite, got {self.node_offsets}")


@dataclass(frozen=True)
class KappaResult:
    """Outcome of :func:`estimate_kappa` (lengths in the unit of the positions).

    Attributes
    ----------
    model : str
        Verdict: ``"elastic"``, ``"elastic_compliant"``, ``"screened"``,
        ``"localised"``, or ``"no_fit"`` when the chosen model's goodness-of-fit p is
        below 1e-3 (then ``best_model`` is the one chosen and ``sectors`` says where it fails).
    kappa : float or None
        κ [1/length]: sqrt(kappa2) for ``"screened"``, 0 for the elastic verdicts, None
        for ``"localised"`` (κ² < 0) and ``"no_fit"``.
    kappa2 : float or None
        Signed κ² [1/length²] of the verdict (combined estimate), 0 for elastic, None
        for ``"no_fit"``.
    kappa2_err : float
        1σ error of the combined κ² of the best κ family [1/length²] (also for an
        elastic verdict: the resolution).
    kappa_err : float or None
        Error of κ from that of κ².
    p_value : float
        Bootstrap p of the verdict's test against Eq. 1.
    best_model : str
        The model the rule chose (= ``model`` unless ``"no_fit"``).
    goodness_p : float
        Goodness-of-fit p of ``best_model`` against its own null-world replicates
        (:func:`~screening.analysis.kappa.selection.goodness_bootstrap`).
    fit, dipole, combined : dict
        The two estimators and their per-replicate combination.
    sectors : dict
        κ² and the residual of ``best_model`` per angular sector, with the sector angles.
    range_scan, node_scan : list of dict
        The rule with more inner layers excluded, and with the node r_out moved.
    profile : dict
        The binned profile.
    scene : dict
        centre, r_in, r_out, d0, spacing, range.
    selection : dict
        Particles given, masked, in the annulus, analysed; the removed rotation.
    fe_check : dict or None
        FE residuals of the screened and elastic solutions.
    graded : dict
        The graded-elastic (``graded_power``: α; ``graded_pressure``: moduli ∝ P(r)^(1/3),
        only with a pressure profile) and ``two_zone`` (r_p, ratio) fits, each with
        χ²/dof and its p against Eq. 1 (:func:`~screening.analysis.kappa.graded.graded_block`);
        empty with ``graded=False``.
    options : dict
        The settings.
    rule : str
        The significance rule.
    """

    model: str
    kappa: float | None
    kappa2: float | None
    kappa2_err: float
    kappa_err: float | None
    p_value: float
    best_model: str
    goodness_p: float
    fit: dict
    dipole: dict
    combined: dict
    sectors: dict = field(default_factory=dict)
    range_scan: list = field(default_factory=list)
    node_scan: list = field(default_factory=list)
    profile: dict = field(default_factory=dict)
    scene: dict = field(default_factory=dict)
    selection: dict = field(default_factory=dict)
    fe_check: dict | None = None
    graded: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    rule: str = RULE

    def to_dict(self) -> dict:
        """JSON-able dict (numpy arrays as lists, NaN as None), with ``r_in``, ``r_out``,
        ``d0`` and ``rotation_removed`` also at the top level."""
        out = _jsonable(asdict(self))
        out.update(r_in=self.scene.get("r_in"), r_out=self.scene.get("r_out"),
                   d0=self.scene.get("d0"), n_particles=self.selection.get("analysed"),
                   rotation_removed=_jsonable(self.selection.get("rotation_removed")))
        return out


def _points(name, x, n=None):
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ParameterError(name, f"must be an (N, 2) array, got shape {x.shape}")
    if n is not None and len(x) != n:
        raise ParameterError(name, f"must have the N = {n} rows of positions, got {len(x)}")
    if not np.all(np.isfinite(x)):
        raise ParameterError(name, "must be finite")
    return x


def mean_spacing(x):
    """Mean nearest-neighbour distance of the points ``x`` (N, 2) [length]."""
    x = _points("positions", x)
    if len(x) < 2:
        raise ParameterError("positions", f"need at least 2 points, got {len(x)}")
    d, _ = cKDTree(x).query(x, k=2)
    s = float(np.mean(d[:, 1]))
    if not s > 0:
        raise ParameterError("positions", "all points coincide")
    return s


def fit_centre(x):
    """Centre [length] of the least-squares circle (Kåsa) through the convex-hull
    vertices of ``x`` (N, 2): the centre of a circular container."""
    x = _points("positions", x)
    if len(x) < 3:
        raise ParameterError("positions", f"need at least 3 points to fit a centre, got {len(x)}")
    m = x.mean(axis=0)
    p = x[ConvexHull(x).vertices] - m
    A = np.column_stack([2 * p, np.ones(len(p))])
    sol, *_ = np.linalg.lstsq(A, np.sum(p * p, axis=1), rcond=None)
    return tuple(float(v) for v in sol[:2] + m)


def _kappa_of(kappa2):
    return None if kappa2 is None or not np.isfinite(kappa2) or kappa2 < 0 else math.sqrt(kappa2)


def _kappa_err(kappa2, kappa2_err):
    """Error of κ = sqrt(κ²) from that of κ² (None for κ² < 0 or unknown)."""
    if kappa2 is None or not np.isfinite(kappa2_err) or not np.isfinite(kappa2) or kappa2 < 0:
        return None
    if kappa2 == 0:
        return math.sqrt(kappa2_err)
    return kappa2_err / (2 * math.sqrt(kappa2))


def _err(p):
    return _floor(p.d_r, p.d_r_err)


def _floor(values, errors):
    # A bin with identical values (exact synthetic data) has zero scatter: floor it.
    scale = np.maximum(np.max(np.abs(values), axis=-1, keepdims=True), 1e-300)
    return np.maximum(errors, 1e-12 * scale)


def _fit_rule(prof, edges, sums, fitter, d0_fit, draws, sectors, alpha):
    """Fit the data, then the replicates and their null-world twins on ``draws``.

    Returns fits, decision, the per-family replicate κ² (aligned with ``draws``)."""
    fits = fitter.fit(prof.d_r, _err(prof), d0_fit)
    mu0 = fitter.curve(fits["elastic"])
    Y, E = profiles_many(draws, *sums)
    E = _floor(Y, E)
    boot = fitter.fit_many(Y, E, d0_fit)
    Z = null_world(Y, prof.d_r[None, :], mu0[None, :], sectors)
    nf = fitter.fit_many(Z, E, d0_fit)
    null = [{m: max(nf["elastic"][0][i] - nf[m][0][i], 0.0) for m in ALTERNATIVES}
            for i in range(len(draws))]
    return fits, decide(fits, null, alpha), {m: boot[m][1] for m in KAPPA_MODELS}, (Y, E)


def _goodness(fits, model, fitter, prof, Y, E, d0_fit, sectors):
    """Null-world goodness of fit of ``model`` (replicates built on its own curve)."""
    Z = null_world(Y, prof.d_r[None, :], fitter.curve(fits[model])[None, :], sectors)
    return goodness_bootstrap(fits[model].chi2, fitter.fit_many(Z, E, d0_fit)[model][0])


def _sector_table(edges, sums, fitter, fits, model, d0_fit, sectors):
    """Signed κ² (the better κ family in each sector) and residual of ``model`` per
    angular sector."""
    fam = model if model in KAPPA_MODELS else min(KAPPA_MODELS, key=lambda m: fits[m].chi2)
    mu = fitter.curve(fits[model]) if model in MODELS else None
    rows = []
    for s in range(sectors):
        w = np.zeros(sectors)
        w[s] = 1.0
        p = coarse.profile_from_sums(edges, *sums, weights=w)
        ok = p.count >= 2
        e = _err(p)
        res = float(np.mean(((p.d_r[ok] - mu[ok]) / e[ok]) ** 2)) if ok.any() else math.nan
        k2 = math.nan
        if ok.all():  # signed κ² of whichever κ family fits this sector better
            f = fitter.fit(p.d_r, e, d0_fit, refine=False)
            k2 = min((f[m] for m in KAPPA_MODELS), key=lambda g: g.chi2).kappa2
        rows.append({"sector": s, "theta_deg": [-180 + 360 * s / sectors,
                                                -180 + 360 * (s + 1) / sectors],
                     "kappa2": k2, "residual_chi2_per_bin": res, "count": int(p.count.sum())})
    # Angular heterogeneity: sector profiles about the mean profile, bins independent.
    mean = coarse.profile_from_sums(edges, *sums)
    chi2_het, dof = 0.0, -len(edges) + 1
    for s in range(sectors):
        w = np.zeros(sectors)
        w[s] = 1.0
        p = coarse.profile_from_sums(edges, *sums, weights=w)
        ok = p.count >= 2
        chi2_het += float(np.sum(((p.d_r[ok] - mean.d_r[ok]) / _err(p)[ok]) ** 2))
        dof += int(ok.sum())
    # No p-value: the ratio is 1 only for independent particles; real non-affine fields
    # are spatially correlated (measured 170 and 72 on the shipped N = 45 000 runs).
    het = {"chi2_dof": chi2_het / dof if dof > 0 else math.nan,
           "meaning": "chi2 per bin of the sector profiles about the mean profile with "
                      "independent-particle errors: 1 for independent noise, larger for "
                      "spatially correlated noise or a misfit in some directions; compare "
                      "the sectors' residuals with each other"}
    med = float(np.nanmedian([row["residual_chi2_per_bin"] for row in rows]))
    for row in rows:
        row["residual_relative"] = row["residual_chi2_per_bin"] / med if med > 0 else math.nan
    return {"kappa_model": "signed: the better of screened/localised in each sector",
            "global_kappa_model": fam, "residual_model": model, "rows": rows,
            "heterogeneity": het,
            "angles": "theta = atan2(y - y_c, x - x_c) in degrees, sector s covers "
                      "[-180 + 360 s/S, -180 + 360 (s+1)/S)"}


def _check_counts(prof, fine_prof, bins, r_min, r_max, fine):
    if np.any(prof.count < 3):
        raise ParameterError("bins", f"too many for the data: some of the {bins} bins in "
                                     f"[{r_min:.3g}, {r_max:.3g}] hold fewer than 3 particles")
    if np.any(fine_prof.count < 1):
        raise ParameterError("dipole_bin_layers", f"too small for the data: some of the "
                                                  f"{len(fine) - 1} dipole bins are empty")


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
        :func:`estimate_kappa`.

    Returns
    -------
    KappaResult
        Without range and node scans (those need the particles).
    """
    return _analyse_binned(edges, sums, fine, fine_sums, r_in, r_out, d0, options, fitter,
                           progress, pressure)[0]


@functools.lru_cache(maxsize=8)
def _graded_fitter(edges, r_in, r_out, lam_over_mu):
    # calibration loops analyse many profiles on the same bins: build the grids once
    return GradedFitter(np.frombuffer(edges), r_in, r_out, lam_over_mu)


def _pressure_arg(pressure):
    """(r, P) arrays from a pair or a :func:`~screening.analysis.kappa.graded.pressure_profile` dict."""
    if pressure is None:
        return None
    if isinstance(pressure, dict):
        if not {"r", "pressure"} <= set(pressure):
            raise ParameterError("pressure", f"a dict needs keys 'r' and 'pressure', got "
                                             f"{sorted(pressure)}")
        return np.asarray(pressure["r"], float), np.asarray(pressure["pressure"], float)
    try:
        r, p = pressure
    except (TypeError, ValueError):
        raise ParameterError("pressure", "must be a pair (r, P) of arrays or a dict with "
                                         "'r' and 'pressure'") from None
    return np.asarray(r, float), np.asarray(p, float)


def _analyse_binned(edges, sums, fine, fine_sums, r_in, r_out, d0, options, fitter, progress,
                    pressure=None):
    o = options or KappaOptions()
    r_in, r_out = require_annulus(r_in, r_out)
    d0_fit = _d0_fit(o, d0)
    S = int(o.sectors)
    prof = coarse.profile_from_sums(edges, *sums)
    fprof = coarse.profile_from_sums(fine, *fine_sums)
    _check_counts(prof, fprof, len(edges) - 1, edges[0], edges[-1], fine)
    fitter = fitter or ProfileFitter(edges, r_in, r_out)
    draws = sector_draws(S, int(o.bootstrap), o.seed)
    reps = Replicates(draws, {"fit": (edges, sums), "fine": (fine, fine_sums)},
                      {"fit": 2, "fine": 1})
    valid = draws[reps.valid]
    fits, dec, boot, (Y, E) = _fit_rule(prof, edges, sums, fitter, d0_fit, valid, S, o.alpha)
    graded = {}
    if o.graded:
        pr, note = _pressure_arg(pressure), None
        gfit = _graded_fitter(np.asarray(edges, float).tobytes(), r_in, r_out, o.lam_over_mu)
        if pr is not None:
            try:
                gfit = GradedFitter(edges, r_in, r_out, o.lam_over_mu, pr)
            except ParameterError as exc:
                # the radial solve of a rough measured table: report it, keep the rest
                note, pr = f"graded_pressure not fitted: {exc}", None
        graded = graded_block(gfit, prof.d_r, _err(prof), fitter.eq1, Y, E, d0_fit, S, o.alpha)
        graded["pressure_profile"] = None if pr is None else {"r": pr[0], "pressure": pr[1]}
        if note:
            graded["note"] = note
        graded["range"] = [float(edges[0]), float(edges[-1])]

    # Dipole on the same draws; its null world is the Eq. 1 fit on the fine bins.
    windows = DipoleWindows.multiscale(fine)
    sliding = DipoleWindows.sliding(fine, o.windows)
    mu0_fine = fitter.curve(fits["elastic"], Bins(fine))
    dip_k2, _ = windows.kappa2(fprof.d_r)
    _, dip_local = sliding.kappa2(fprof.d_r)
    dip_N, dip_P = sliding.fluxes(fprof.d_r)
    G, _ = profiles_many(valid, *fine_sums)
    boot_dip = windows.kappa2_many(G)
    null_dip = windows.kappa2_many(null_world(G, fprof.d_r[None, :], mu0_fine[None, :], S))
    boot_slide = sliding.fluxes_many(G)[0]
    if progress:
        progress(len(valid), len(valid))
    dip_model, dip_p = decide_dipole(dip_k2, null_dip, o.alpha)

    fam = dec.model if dec.model in KAPPA_MODELS else min(KAPPA_MODELS,
                                                          key=lambda m: fits[m].chi2)
    scale = math.sqrt(S / (S - 1))  # cluster-bootstrap correction, S sectors
    fit_k2, fit_err = fits[fam].kappa2, scale * signed_err(boot[fam])
    dip_err = scale * signed_err(boot_dip)
    if o.method == "both":
        comb = combine(fit_k2, dip_k2, boot[fam], boot_dip, scale)
    elif o.method == "fit":
        comb = {"kappa2": fit_k2, "kappa2_err": fit_err, "weights": [1.0, 0.0],
                "correlation": math.nan, "replicates": len(valid)}
    else:
        comb = {"kappa2": dip_k2, "kappa2_err": dip_err, "weights": [0.0, 1.0],
                "correlation": math.nan, "replicates": len(valid)}
    comb["rule"] = ("inverse-variance mean of the signed kappa2 of fit and dipole; error "
                    "from the combined values of the shared replicates, times sqrt(S/(S-1))")

    chosen, p_value = (dec.model, dec.p_value) if o.method != "dipole" else (dip_model, dip_p)
    gof = _goodness(fits, chosen if o.method != "dipole" else "elastic", fitter, prof, Y, E,
                    d0_fit, S)
    model = "no_fit" if (np.isfinite(gof) and gof < NO_FIT_P and o.method != "dipole") \
        else chosen
    if model in KAPPA_MODELS:
        kappa2 = comb["kappa2"]
        if kappa2 is not None and np.isfinite(kappa2) and np.sign(kappa2) != (
                1 if model == "screened" else -1):
            kappa2 = fit_k2 if o.method != "dipole" else dip_k2  # combination crossed 0
    elif model == "no_fit":
        kappa2 = None
    else:
        kappa2 = 0.0
    kappa = 0.0 if kappa2 == 0.0 else (_kappa_of(kappa2) if model == "screened" else None)

    fit_block = {
        "model": dec.model, "kappa2": fit_k2, "kappa": _kappa_of(fit_k2),
        "kappa2_err": fit_err, "kappa_err": _kappa_err(fit_k2, fit_err),
        "kappa_model": fam, "kappa_at_search_edge": bool(fits[fam].at_search_edge),
        "score": dec.p_value, "p_value": dec.p_value, "statistic": dec.statistic,
        "p_values": dec.p_values, "test": RULE, "replicates": dec.replicates,
        "p_min": 1.0 / (1 + dec.replicates),  # the smallest p these replicates can give
        "chi2": {m: f.chi2 for m, f in fits.items()},
        "chi2_dof": {m: f.chi2_dof for m, f in fits.items()},
        "goodness_p": {m: goodness(f) for m, f in fits.items()},  # plain chi2, independent bins
        "goodness_p_null_world": gof,
        "amplitude": {m: f.amplitude for m, f in fits.items()},
        "elastic_compliant_coefficients": list(fits["elastic_compliant"].coefficients),
        "range": [float(edges[0]), float(edges[-1])], "bins": len(edges) - 1,
        "d0": o.d0_mode,
    }
    dip_block = {
        "model": dip_model, "p_value": dip_p,
        "kappa2": dip_k2, "kappa": _kappa_of(dip_k2), "kappa2_err": dip_err,
        "kappa_err": _kappa_err(dip_k2, dip_err), "range": [float(fine[0]), float(fine[-1])],
        "bin_width": float(fine[1] - fine[0]),
        "window_centres": sliding.centres, "window_half_width": sliding.halves,
        "local_kappa2": dip_local, "dipole_flux": dip_N, "displacement_flux": dip_P,
        "dipole_flux_err": np.std(boot_slide, axis=0, ddof=1) if len(boot_slide) > 1
        else np.full(len(dip_N), np.nan),
        "method": "weak-form ratio of window-weighted dipole and displacement fluxes; "
                  "aggregate over one full-range and two half-range windows",
    }
    best = chosen if chosen in MODELS else "elastic"
    return KappaResult(
        model=model, kappa=kappa, kappa2=kappa2, kappa2_err=comb["kappa2_err"],
        kappa_err=_kappa_err(kappa2, comb["kappa2_err"]) if model == "screened" else None,
        p_value=p_value, best_model=best, goodness_p=gof, fit=fit_block,
        dipole=dip_block, combined=comb,
        sectors=_sector_table(edges, sums, fitter, fits, best, d0_fit, S), graded=graded,
        profile={"r": prof.r, "d_r": prof.d_r, "d_r_err": prof.d_r_err,
                 "d_theta": prof.d_theta, "d_theta_err": prof.d_theta_err,
                 "count": prof.count, "edges": prof.edges},
        scene={"r_in": r_in, "r_out": r_out, "d0": d0, "range": [float(edges[0]),
                                                                float(edges[-1])]},
        options={k: getattr(o, k) for k in o.__dataclass_fields__},
    ), (fits, dec, fitter, prof, valid)


def _d0_fit(o, d0):
    if o.d0_mode == "fixed":
        if d0 is None:
            raise ParameterError("d0", "is needed with d0_mode='fixed' (the imposed d(r_in))")
        return require_finite("d0", d0)
    return None


def _scan_entry(prof, edges, sums, fitter, d0_fit, draws, o, **where):
    fits, dec, _, (Y, E) = _fit_rule(prof, edges, sums, fitter, d0_fit, draws, int(o.sectors),
                                     o.alpha)
    fam = dec.model if dec.model in KAPPA_MODELS else min(KAPPA_MODELS,
                                                          key=lambda m: fits[m].chi2)
    return {**where, "model": dec.model, "score": dec.p_value, "p_value": dec.p_value,
            "kappa2": fits[dec.model].kappa2 if dec.model in KAPPA_MODELS else 0.0,
            "kappa2_best_family": fits[fam].kappa2, "kappa_model": fam,
            "goodness_p": _goodness(fits, dec.model, fitter, prof, Y, E, d0_fit, int(o.sectors)),
            "chi2_dof": {m: f.chi2_dof for m, f in fits.items()}}


def estimate_kappa(positions, displacements, *, r_in, r_out, centre=None, d0=None, mask=None,
                   options: KappaOptions | None = None, progress=None,
                   pressure=None) -> KappaResult:
    r"""κ by fit and by dipoles, with bootstrap errors, the verdict and its diagnostics.

    Parameters
    ----------
    positions : (N, 2) array
        Reference positions (before the perturbation) [length].
    displacements : (N, 2) array
        Displacements [length].
    r_in : float
        Radius from the centre where the perturbation is imposed [length] (an
        inflation run: r_c + mean disk radius).
    r_out : float
        Radius of the node d = 0 [length] (an inflation run: wall − mean disk radius).
    centre : (2,) sequence, optional
        Centre of the scene [length]; default :func:`fit_centre` of the positions.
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
        :func:`~screening.analysis.kappa.graded.pressure_profile` (``ParticleData.pressure`` of
        an inflation run): enables the ``graded_pressure`` model (moduli ∝ P^(1/3)).
        Without it only the power-law graded model and the two-zone model are fitted.

    Returns
    -------
    KappaResult
    """
    o = options or KappaOptions()
    pressure = _pressure_arg(pressure)
    if pressure is not None:
        pressure = _pressure_table(*pressure)
    x = _points("positions", positions)
    d = _points("displacements", displacements, len(x))
    r_in, r_out = require_annulus(r_in, r_out)
    d0_fit = _d0_fit(o, d0)
    if d0 is not None:
        d0 = require_finite("d0", d0)
    if mask is None:
        keep = np.ones(len(x), bool)
    else:
        keep = np.asarray(mask)
        if keep.shape != (len(x),) or keep.dtype != bool:
            raise ParameterError("mask", f"must be a boolean array of shape ({len(x)},), got "
                                         f"{keep.dtype} {keep.shape}")
    if centre is None:
        c = np.array(fit_centre(x))
        centre_rule = "fitted: circle through the convex hull of the positions"
    else:
        c = np.asarray(centre, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ParameterError("centre", f"must be two finite numbers, got {centre!r}")
        centre_rule = "given"
    for name, v in (("r_min", o.r_min), ("r_max", o.r_max)):
        if v is not None:
            require_finite(name, v)
    s = mean_spacing(x)
    r_min = r_in + o.inner_layers * s if o.r_min is None else float(o.r_min)
    r_max = r_out - o.outer_layers * s if o.r_max is None else float(o.r_max)
    if not (r_in <= r_min < r_max <= r_out):
        raise ParameterError("r_min/r_max", f"must satisfy r_in <= r_min < r_max <= r_out, got "
                                            f"[{r_min:.6g}, {r_max:.6g}] in [{r_in}, {r_out}]")

    xc = x - c
    rad = np.hypot(xc[:, 0], xc[:, 1])
    sel = keep & (rad >= r_in) & (rad <= r_out)
    if np.count_nonzero(sel) < 10:
        raise ParameterError("r_in/r_out", f"only {np.count_nonzero(sel)} particles inside "
                                           f"[{r_in}, {r_out}] about the centre {tuple(c)}")
    dsel, phi = coarse.remove_rigid_rotation(xc[sel], xc[sel] + d[sel])
    r, theta, d_r, d_t = coarse.polar(xc[sel], dsel)

    n_range = int(np.count_nonzero((r >= r_min) & (r <= r_max)))
    bins = o.bins or int(max(4, min(o.max_bins, (r_max - r_min) // (o.bin_layers * s),
                                    n_range // o.min_per_bin)))
    S = int(o.sectors)
    edges = coarse.bin_edges(r_min, r_max, bins=bins)
    fine = coarse.bin_edges(r_min, r_max, width=o.dipole_bin_layers * s)
    sums = coarse.sector_sums(r, theta, (d_r, d_t), edges, S)
    fsums = coarse.sector_sums(r, theta, (d_r, d_t), fine, S)
    res, (fits, dec, fitter, prof, draws) = _analyse_binned(edges, sums, fine, fsums, r_in,
                                                            r_out, d0, o, None, progress,
                                                            pressure)

    range_scan = []
    for extra in o.exclude_layers:
        lo = r_min + extra * s
        if lo >= r_max - 4 * (r_max - r_min) / bins:
            continue
        if extra == 0:
            e2, sums2, f2, p2 = edges, sums, fitter, prof
        else:
            e2 = coarse.bin_edges(lo, r_max, bins=max(4, int(round(bins * (r_max - lo) /
                                                                 (r_max - r_min)))))
            sums2 = coarse.sector_sums(r, theta, (d_r, d_t), e2, S)
            p2 = coarse.profile_from_sums(e2, *sums2)
            f2 = ProfileFitter(e2, r_in, r_out)
        ok = Replicates(draws, {"f": (e2, sums2)}, {"f": 2}).valid
        range_scan.append(_scan_entry(p2, e2, sums2, f2, d0_fit, draws[ok], o, r_min=lo,
                                      exclude_layers=extra))
    node_scan = []
    for off in o.node_offsets:
        node = r_out + off * s
        if node < r_max or node <= r_in:
            continue
        node_scan.append(_scan_entry(prof, edges, sums, ProfileFitter(edges, r_in, node),
                                     d0_fit, draws, o, r_out=node, offset_layers=off))

    fe = None
    if o.fe_check:
        km = res.fit["kappa_model"]
        k2 = res.kappa2 if res.model in KAPPA_MODELS else fits[km].kappa2
        fe = fe_cross_check(xc[sel], dsel, r_in, r_out, k2, fits[km].amplitude,
                            fits["elastic"].amplitude, width=o.cg_width_layers * s,
                            h=o.fe_h_layers * s)
    scene = {**res.scene, "centre": [float(c[0]), float(c[1])], "centre_rule": centre_rule,
             "spacing": s, "d0": d0}
    selection = {"given": int(len(x)), "masked_out": int(np.count_nonzero(~keep)),
                 "in_annulus": int(np.count_nonzero(sel)), "analysed": int(len(r)),
                 "in_range": n_range,
                 "rotation_removed": {"angle": phi, "mean_d_theta": float(np.mean(d_t)),
                                      "fitted_on": "particles inside [r_in, r_out]"}}
    from dataclasses import replace

    return replace(res, range_scan=range_scan, node_scan=node_scan, scene=scene,
                   selection=selection, fe_check=fe)


def fe_cross_check(x, d, r_in, r_out, kappa2, amplitude_screened, amplitude_elastic,
                   width=3.0, h=4.0, order=2):
    r"""Relative L2 residual between FE solutions and the coarse-grained particle field.

    The displacements of the particles inside the annulus (``x`` relative to the
    centre) are coarse-grained onto a curved P2 mesh of it
    (:func:`screening.analysis.coarse.onto_mesh`, kernel width ``width``); on the same mesh the
    screened problem with ``kappa2`` and amplitude ``amplitude_screened`` at r_in, and
    the classical one with ``amplitude_elastic``, are solved.  The residual of each is
    :math:`\|d_{FE} - d_{CG}\|_{L^2} / \|d_{CG}\|_{L^2}` over the annulus.

    Parameters
    ----------
    width, h : float
        Kernel width and mesh size [length].

    Returns
    -------
    dict
        ``screened``, ``elastic`` (residuals; None on a resonance), ``kappa2``,
        ``dofs``, ``width``.
    """
    from skfem import BilinearForm, asm

    from screening.continuum.material import Material
    from screening.fem import solver as fem
    from screening.fem.loads import radial_load

    mesh = coarse.cg_mesh(r_in, r_out, h)
    keep = coarse.inside_annulus(x, r_in, r_out)
    cg, info = coarse.onto_mesh(x[keep], d[keep], mesh, order=order, method="kernel",
                                width=width)
    M = asm(BilinearForm(lambda u, v, w: u * v), cg.basis)

    def norm2(u):
        return float(sum(u[a] @ (M @ u[a]) for a in range(2)))

    ref = norm2(cg.u)
    out = {"kappa2": float(kappa2), "dofs": info["dofs"], "width": float(width), "h": float(h)}
    for name, k2, amp in (("screened", kappa2, amplitude_screened),
                          ("elastic", 0.0, amplitude_elastic)):
        try:
            sol = fem.solve(mesh, order, Material.from_kappa(k2), radial_load(amp))
            out[name] = math.sqrt(norm2(sol.u - cg.u) / ref)
        except ParameterError:  # e.g. exactly on a resonance
            out[name] = None
    return out


def inject_screened(x_before, x_after, r_in, r_out, amplitude, kappa2, centre=(0.0, 0.0)):
    r"""``x_after`` plus a screened radial signal, for testing an estimator on real noise.

    Adds :math:`[u_{\kappa}(r) - u_0(r)]\,\hat r` at each disk's initial position, with
    :math:`u_\kappa` Eq. 2 (:math:`\kappa^2 < 0`: the localised form) and :math:`u_0`
    Eq. 1, both of amplitude ``amplitude`` at ``r_in``.  A run that answers like Eq. 1
    then answers like Eq. 2 with the given κ², keeping its own non-affine noise; disks
    outside ``[r_in, r_out]`` are not moved.

    Parameters
    ----------
    x_before, x_after : (N, 2) arrays
        Positions before and after [length].
    r_in, r_out : float
        Radii of the scene [length].
    amplitude : float
        Amplitude of both fields at r_in [length]: the run's fitted Eq. 1 amplitude
        (``result.fit["amplitude"]["elastic"]``) makes the sum an Eq. 2 field.
    kappa2 : float
        Signed κ² of the injected field [1/length²]; not on a resonance.
    centre : (2,) sequence
        Centre of the scene [length].

    Returns
    -------
    (N, 2) array: the new ``x_after``.
    """
    x_before = np.asarray(x_before, float) - np.asarray(centre, float)
    r_in, r_out = require_annulus(r_in, r_out)
    amplitude = require_finite("amplitude", amplitude)
    kappa2 = require_finite("kappa2", kappa2)
    r = np.hypot(x_before[:, 0], x_before[:, 1])
    inside = (r >= r_in) & (r <= r_out)
    du = np.zeros_like(r)
    du[inside] = (RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r[inside])
                  - RadialSolution(r_in, r_out, amplitude, 0.0).displacement(r[inside]))
    return np.asarray(x_after, float) + du[:, None] * x_before / np.where(r > 0, r, 1.0)[:, None]
