r"""Coarse-graining particle displacements: angular profiles in radial bins.

Particles sit at reference positions :math:`x_i` (before inflation) with displacements
:math:`d_i = x_i^{after} - x_i^{before}`.  This module turns them into the angular
profile :math:`d_r(r)` in radial bins, with a standard error per bin, and the mean
:math:`d_\theta(r)` (:func:`angular_profile`), through per-sector sums
(:func:`sector_sums`, :func:`profile_from_sums`) that a sector bootstrap reweights.
Fields on a finite-element mesh are in :mod:`screening.analysis.cg_field`.

The rigid-rotation zero mode of a frictionless packing in a circular wall is removed
first (:func:`remove_rigid_rotation`): it costs no energy, so relaxation leaves an
arbitrary small rotation in the displacement field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError, require_annulus, require_positive

__all__ = ["RadialProfile", "points", "polar", "remove_rigid_rotation", "bin_edges",
           "sector_sums", "profile_from_sums", "angular_profile", "inside_annulus"]


def points(name, x, n=None):
    """``x`` as a finite (N, 2) float array [length] (N = ``n`` if given); ``name`` is the
    parameter named in the error."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ParameterError(name, f"must be an (N, 2) array, got shape {x.shape}")
    if n is not None and len(x) != n:
        raise ParameterError(name, f"must have the N = {n} rows of positions, got {len(x)}")
    if not np.all(np.isfinite(x)):
        raise ParameterError(name, "must be finite")
    return x


def polar(x, d):
    r"""Polar decomposition of displacements.

    Parameters
    ----------
    x : (N, 2) array
        Reference positions [length], centre at the origin.
    d : (N, 2) array
        Displacements [length].

    Returns
    -------
    r, theta, d_r, d_theta : (N,) arrays
        Radius [length], angle [rad], radial and azimuthal components [length].
    """
    x, d = points("x", x), points("d", d)
    r = np.hypot(x[:, 0], x[:, 1])
    theta = np.arctan2(x[:, 1], x[:, 0])
    c, s = np.cos(theta), np.sin(theta)
    return r, theta, c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]


def remove_rigid_rotation(x_before, x_after):
    r"""Remove the rigid rotation about the origin that best maps before onto after.

    The angle minimises :math:`\sum_i |R(\phi) x_i^{before} - x_i^{after}|^2`
    (2D Procrustes): :math:`\phi = \operatorname{atan2}(\sum x\times x',\,\sum x\cdot x')`.

    Returns
    -------
    d : (N, 2) array
        Displacement with the rotation removed, :math:`R(-\phi)x^{after} - x^{before}`.
    phi : float
        The removed angle [rad]; :math:`\phi\,\langle r\rangle` is the mean azimuthal
        displacement it accounted for (a diagnostic worth reporting).
    """
    a, b = points("x_before", x_before), points("x_after", x_after)
    if a.shape != b.shape:
        raise ParameterError("x_after", f"must have the shape of x_before {a.shape}, "
                                        f"got {b.shape}")
    cross = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    dot = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
    phi = float(np.arctan2(cross, dot))
    c, s = np.cos(phi), np.sin(phi)
    back = np.column_stack([c * b[:, 0] + s * b[:, 1], -s * b[:, 0] + c * b[:, 1]])
    return back - a, phi


@dataclass(frozen=True)
class RadialProfile:
    r"""Angular profile of a displacement field in radial bins.

    Attributes
    ----------
    edges : (B+1,) array
        Bin edges [length].
    r : (B,) array
        Mean radius of the particles in each bin [length].
    d_r, d_r_err : (B,) arrays
        Mean radial displacement and its standard error (std / sqrt(n)) [length].
    d_theta, d_theta_err : (B,) arrays
        Mean azimuthal displacement and its standard error [length]; a non-zero mean
        rotation is a diagnostic (rigid rotation, or a shear mode).
    count : (B,) int array
        Particles per bin.
    """

    edges: np.ndarray
    r: np.ndarray
    d_r: np.ndarray
    d_r_err: np.ndarray
    d_theta: np.ndarray
    d_theta_err: np.ndarray
    count: np.ndarray


def bin_edges(r_in, r_out, bins=None, width=None):
    """Equal-width radial bin edges on [r_in, r_out], by count or by width [length]."""
    r_in, r_out = require_annulus(r_in, r_out)
    if (bins is None) == (width is None):
        raise ParameterError("bins/width", "give exactly one of bins (>= 2) or width (> 0)")
    if width is not None:
        width = require_positive("width", width)
        bins = max(int(round((r_out - r_in) / width)), 1)
    if isinstance(bins, bool) or int(bins) != bins or bins < 2:
        raise ParameterError("bins", f"must be an integer >= 2, got {bins!r}")
    return np.linspace(r_in, r_out, int(bins) + 1)


def sector_sums(r, theta, values, edges, sectors):
    """Per (sector, bin) sums of 1, r, v, v² for each value array: the sufficient
    statistics from which bootstrap replicates of a binned profile are formed."""
    b = np.searchsorted(edges, r, side="right") - 1
    inside = (b >= 0) & (b < len(edges) - 1)
    s = np.floor((theta + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
    idx = s[inside] * (len(edges) - 1) + b[inside]
    shape = (sectors, len(edges) - 1)
    n = np.bincount(idx, minlength=shape[0] * shape[1]).reshape(shape)
    sr = np.bincount(idx, r[inside], minlength=n.size).reshape(shape)
    out = [n, sr]
    for v in values:
        v = v[inside]
        out.append(np.bincount(idx, v, minlength=n.size).reshape(shape))
        out.append(np.bincount(idx, v * v, minlength=n.size).reshape(shape))
    return out


def profile_from_sums(edges, n, sr, s1, s2, t1, t2, weights=None):
    """A :class:`RadialProfile` from per-sector sums, sectors weighted by ``weights``
    (counts of a bootstrap resample; all ones for the data itself)."""
    w = np.ones(n.shape[0]) if weights is None else np.asarray(weights, dtype=float)
    N = w @ n
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (w @ sr) / N
        mean_r, mean_t = (w @ s1) / N, (w @ t1) / N
        var_r = np.maximum((w @ s2) / N - mean_r**2, 0.0) * N / np.maximum(N - 1, 1)
        var_t = np.maximum((w @ t2) / N - mean_t**2, 0.0) * N / np.maximum(N - 1, 1)
        return RadialProfile(edges, r, mean_r, np.sqrt(var_r / N), mean_t,
                             np.sqrt(var_t / N), N.astype(int))


def angular_profile(x, d, r_in, r_out, bins=None, width=None):
    r"""Binned angular average of the radial and azimuthal displacement.

    Parameters
    ----------
    x, d : (N, 2) arrays
        Reference positions and displacements [length].
    r_in, r_out : float
        Radial range binned [length].
    bins : int, optional
        Number of equal-width bins (``>= 2``); or
    width : float, optional
        Bin width [length].

    Returns
    -------
    RadialProfile
        Bins with fewer than 2 particles have NaN means.
    """
    r, theta, d_r, d_t = polar(x, d)
    edges = bin_edges(r_in, r_out, bins, width)
    sums = sector_sums(r, theta, (d_r, d_t), edges, 1)
    return profile_from_sums(edges, *sums)


def inside_annulus(x, r_in, r_out):
    """Mask of the points with r_in <= |x| <= r_out (those a mesh of the annulus holds)."""
    r = np.hypot(x[:, 0], x[:, 1])
    return (r >= r_in) & (r <= r_out)
