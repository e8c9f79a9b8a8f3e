r"""The radial profile of the local pressure of a packing, P(r).

:func:`pressure_profile` measures it from the Hertz contact forces of a packing;
:func:`pressure_table` checks a table (r, P) before the ``"graded_pressure"`` model of
:mod:`~screening.analysis.kappa.graded` (moduli ∝ P(r)^(1/3)) is built on it.
"""

from __future__ import annotations

import numpy as np

from screening.errors import ParameterError

__all__ = ["pressure_table", "pressure_arg", "pressure_profile"]


def pressure_table(r_table, pressure):
    rt = np.asarray(r_table, float)
    p = np.asarray(pressure, float)
    if rt.ndim != 1 or rt.shape != p.shape or len(rt) < 4:
        raise ParameterError("pressure", f"must be radii and values, 1D of equal length >= 4, "
                                         f"got shapes {rt.shape} and {p.shape}")
    if not (np.all(np.isfinite(rt)) and np.all(np.isfinite(p))):
        raise ParameterError("pressure", "radii and values must be finite")
    if not np.all(np.diff(rt) > 0):
        raise ParameterError("pressure", "radii must be strictly increasing")
    if not np.all(p > 0):
        raise ParameterError("pressure", f"must be > 0 at every radius (moduli ~ P^(1/3)); "
                                         f"P = {p[~(p > 0)][0]!r} at r = {rt[~(p > 0)][0]!r}")
    return rt, p


def pressure_arg(pressure):
    """(r, P) arrays from a pair or a :func:`pressure_profile` dict (None: None)."""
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


def pressure_profile(x, radius, r_wall, r_c, kn, kn_wall, *, width=None, centre=(0.0, 0.0)):
    r"""Radial profile of the local pressure of a packing, from its Hertz contact forces.

    Each contact's virial :math:`f\,l` (force magnitude times branch length,
    :func:`screening.particles.contacts.contacts`) is shared equally by the two disks of a pair and
    given wholly to the disk of a boundary contact; the disks' sums are binned by the
    radius of the disk centre and divided by twice the bin's area:

    .. math:: P(r_j) = \frac{1}{2 A_j} \sum_{i \in j} \sum_{c \ni i} w_{ic} f_c l_c
              = -\tfrac12 \mathrm{tr}\,\bar\sigma_j,

    the mean of :math:`-\mathrm{tr}\,\sigma/2` (2D) over the annulus of bin j.  The sum
    over all bins is the container pressure of :func:`screening.particles.contacts.summary` times
    its area.

    Parameters
    ----------
    x : (N, 2) array
        Disk centres [length], the central disk at ``centre``.
    radius : (N,) array
        Disk radii [length].
    r_wall, r_c : float
        Wall and central-disk radii [length].
    kn, kn_wall : float
        Hertz stiffnesses [force/length^(3/2)].
    width : float, optional
        Bin width [length]; default two mean disk diameters, or an eighth of the
        annulus where that is narrower (a small packing still gets a profile).
    centre : (2,) sequence
        Centre of the container [length].

    Returns
    -------
    dict
        ``r`` (mean radius of the disks of each bin) [length], ``pressure``
        [force/length], ``count``, ``edges`` [length].
    """
    from screening.particles.contacts import contacts
    from screening.particles.container import Container

    x = np.asarray(x, float)[:, :2] - np.asarray(centre, float)
    radius = np.asarray(radius, float)
    if radius.shape != (len(x),):
        raise ParameterError("radius", f"must have one value per disk ({len(x)}), got shape "
                                       f"{radius.shape}")
    width = _bin_width(width, radius, r_wall, r_c)
    c = contacts(x, radius, Container(r_wall, r_c, kn, kn_wall))
    rho = np.hypot(x[:, 0], x[:, 1])
    s = _disk_virials(c, rho, r_wall, r_c)
    nb = max(1, int(round((r_wall - r_c) / width)))
    edges = np.linspace(r_c, r_wall, nb + 1)
    j = np.clip(np.searchsorted(edges, rho, side="right") - 1, 0, nb - 1)
    count = np.bincount(j, minlength=nb)
    vir = np.bincount(j, weights=s, minlength=nb)
    rbar = np.bincount(j, weights=rho, minlength=nb) / np.maximum(count, 1)
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    keep = count > 0
    return {"r": rbar[keep], "pressure": vir[keep] / (2 * area[keep]),
            "count": count[keep], "edges": edges, "virial": float(c.virial)}



def _disk_virials(c, rho, r_wall, r_c):
    """Per-disk sums of the contact virials f l of contacts ``c`` (half of each pair's to
    either disk, a boundary contact's wholly to its disk); ``rho`` the disks' radii from
    the centre [length]."""
    s = np.zeros(len(rho))
    if len(c.pairs):
        np.add.at(s, c.pairs[:, 0], 0.5 * c.f_pair * c.l_pair)
        np.add.at(s, c.pairs[:, 1], 0.5 * c.f_pair * c.l_pair)
    np.add.at(s, c.wall, c.f_wall * (r_wall - rho[c.wall]))
    np.add.at(s, c.centre, c.f_centre * (rho[c.centre] - r_c))
    return s


def _bin_width(width, radius, r_wall, r_c):
    """``width`` checked, or two mean disk diameters (at most an eighth of the annulus)."""
    if width is None:
        width = min(4.0 * float(np.mean(radius)), (r_wall - r_c) / 8.0)
    width = float(width)
    if not width > 0:
        raise ParameterError("width", f"must be > 0, got {width!r}")
    return width
