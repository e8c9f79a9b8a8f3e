r"""Synthetic inflation data with known κ, for tests, calibration and benchmarks.

:func:`noise_std` is the per-disk non-affine noise measured in a real run (N = 20 000,
P = 30, central disk 5 inflated by 25 %): the standard deviation of d_r about its angular
mean is ~0.6 next to the inflated disk, falling to ~0.1 at the wall; the azimuthal
component scatters by ~0.26 (disk-radius units).

:func:`binned_sums` draws the per-sector, per-bin sums of such data directly (counts
Poisson, bin means normal, sums of squares χ²), which is the same in distribution as
binning the particles and runs in milliseconds: it feeds
:func:`screening.analysis.kappa.analyse_binned` for calibration over hundreds of seeds.
"""

from __future__ import annotations

import numpy as np

from screening.errors import ParameterError, require_annulus
from screening.continuum.theory import RadialSolution
from screening.analysis.kappa.models import Bins

__all__ = ["noise_std", "NOISE_THETA", "DENSITY", "scene_for", "default_binning",
           "binned_sums"]

NOISE_THETA = 0.26
DENSITY = 0.856  # disks per unit area of the 50:50 0.45/0.65 mixture at phi = 0.84


def noise_std(r, r_in=5.0):
    """Measured per-disk std of d_r at radius r [length, disk-radius units]."""
    return 0.1 + 0.5 * np.exp(-(np.asarray(r, float) - r_in) / 39.0)


def scene_for(n, r_c=5.0, mean_radius=0.55):
    """(r_in, r_out) of an N-disk packing at the measured density: r_in = r_c + ā,
    r_out = R_wall − ā with π(R_wall² − r_c²) DENSITY = N."""
    wall = float(np.sqrt(n / (np.pi * DENSITY) + r_c**2))
    return r_c + mean_radius, wall - mean_radius


def default_binning(r_in, r_out, spacing=1.0, max_bins=30, fine_layers=0.9):
    """Fine (dipole) edges and fit-bin grouping as :func:`~screening.analysis.kappa.estimate_kappa`
    chooses them by default for mean spacing ``spacing``: range [r_in + 2s, r_out - s],
    fit bins at least s wide (at most ``max_bins``), fine bins about ``fine_layers`` s,
    nested in the fit bins.  Returns (fine, group)."""
    lo, hi = r_in + 2 * spacing, r_out - spacing
    bins = int(max(4, min(max_bins, (hi - lo) // spacing)))
    group = max(1, int(round((hi - lo) / bins / (fine_layers * spacing))))
    return np.linspace(lo, hi, bins * group + 1), group


def binned_sums(kappa2, n, r_in, r_out, fine, group, *, sectors=16, amplitude=1.25,
                noise=1.0, seed=0, profile=None):
    """Per-sector sums of synthetic data in fine bins and in fit bins of ``group`` fine bins.

    Parameters
    ----------
    kappa2 : float
        Signed κ² of the exact field (Eq. 2 / its κ² < 0 form, 0: Eq. 1) [1/length²].
    n : int
        Disks uniformly in the annulus [r_in, r_out].
    r_in, r_out : float
        Scene [length]; the field has d(r_in) = ``amplitude``, d(r_out) = 0.
    fine : array
        Fine (dipole) bin edges inside [r_in, r_out] [length]; ``len(fine) - 1`` must be
        a multiple of ``group``.
    group : int
        Fine bins per fit bin.
    sectors : int
    amplitude : float
        d(r_in) [length].
    noise : float
        Multiple of the measured noise (:func:`noise_std`, :data:`NOISE_THETA`).
    seed : int
    profile : callable, optional
        Exact field ``profile(r)`` [length] (vectorised) used instead of the Eq. 2 field
        of ``kappa2`` (which must then be 0): e.g. a graded or two-zone profile of
        :mod:`~screening.analysis.kappa.graded` times ``amplitude``.

    Returns
    -------
    edges, sums, fine_sums
        Fit edges and the sums (as :func:`screening.analysis.coarse.sector_sums`) of both binnings.
    """
    r_in, r_out = require_annulus(r_in, r_out)
    fine = np.asarray(fine, float)
    nb = len(fine) - 1
    if group < 1 or nb % group:
        raise ParameterError("group", f"must divide the {nb} fine bins, got {group}")
    rng = np.random.default_rng(seed)
    bins = Bins(fine)
    if profile is None:
        mu = bins.of(lambda r: RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r))
    elif kappa2 != 0:
        raise ParameterError("kappa2", f"must be 0 with a profile, got {kappa2!r}")
    else:
        mu = bins.of(profile)
    rbar = bins.of(lambda r: r)
    sig = noise * noise_std(rbar, r_in)
    sig_t = noise * NOISE_THETA
    lam = n * (fine[1:] ** 2 - fine[:-1] ** 2) / (r_out**2 - r_in**2) / sectors
    c = rng.poisson(np.broadcast_to(lam, (sectors, nb)))
    cs = np.maximum(c, 1)
    out = [c, c * rbar]
    for m, s in ((mu, sig), (np.zeros(nb), np.full(nb, sig_t))):
        mean = m + s * rng.standard_normal((sectors, nb)) / np.sqrt(cs)
        ss = s**2 * rng.chisquare(np.maximum(cs - 1, 1))
        ss = np.where(c > 1, ss, 0.0)
        out += [np.where(c > 0, c * mean, 0.0), np.where(c > 0, c * mean**2 + ss, 0.0)]
    coarse_sums = [a.reshape(sectors, nb // group, group).sum(axis=2) for a in out]
    return fine[::group], coarse_sums, out
