"""Independent numpy Hertz contact calculator for disks in the annular container.

This module does not use LAMMPS.  It recomputes, from saved positions and radii, the
contact forces, the pressures and the packing statistics that the tests check and
that every result summary reports, so that a number written to disk never rests on
LAMMPS's own bookkeeping alone.

Contact law (all contacts, normal only, frictionless)::

    F = k √R_eff δ^{3/2},   E = (2/5) k √R_eff δ^{5/2}

* disk–disk: ``δ = R_i + R_j − |x_i − x_j|``, ``R_eff = R_i R_j / (R_i + R_j)``, ``k = kn``;
* disk–central disk (radius ``r_c`` at the origin, fixed): ``δ = R_i + r_c − |x_i|``,
  ``R_eff = R_i r_c / (R_i + r_c)``, ``k = kn`` (it is a disk of the same material);
* disk–wall (concave circle of radius ``r_out``): ``δ = |x_i| + R_i − r_out``,
  ``R_eff = R_i r_out / (r_out − R_i)`` (the wall's curvature), ``k = kn_wall``.

Pressure (see ``docs/particles.md``): the 2D virial of *all* contacts over the
container area ``A = π (r_out² − r_c²)``::

    P = (1 / 2A) Σ_c f_c · l_c

with the branch vector ``l`` centre-to-centre for disk pairs and centre-to-contact
point (on the boundary circle) for boundary contacts.  For a packing in mechanical
equilibrium this equals ``(r_out F_wall − r_c F_c) / 2A`` exactly, where
``F_wall = Σ|f|`` over wall contacts and ``F_c`` likewise for the central disk, i.e.
the mean stress of the annulus.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from screening.particles.container import Container

__all__ = ["Contacts", "ContactSummary", "contacts", "rattlers", "summary"]


@dataclass(frozen=True)
class Contacts:
    """All contacts of a configuration, as plain arrays.

    Attributes
    ----------
    pairs : (M, 2) int array
        Indices ``i < j`` (into the position array) of touching disks.
    f_pair : (M,) float array
        Magnitude of the repulsive force of each pair (force units).
    l_pair : (M,) float array
        Centre-to-centre distance of each pair (length units).
    wall, centre : (K,) int arrays
        Indices of disks touching the wall / the central disk.
    f_wall, f_centre : (K,) float arrays
        Force magnitudes of those contacts.
    force : (N, 2) float array
        Net contact force on every disk (force units).
    energy : float
        Total Hertz elastic energy (energy units).
    virial : float
        ``Σ f·l`` over all contacts (energy units), see the module docstring.
    """

    pairs: np.ndarray
    f_pair: np.ndarray
    l_pair: np.ndarray
    wall: np.ndarray
    f_wall: np.ndarray
    centre: np.ndarray
    f_centre: np.ndarray
    force: np.ndarray
    energy: float
    virial: float


@dataclass(frozen=True)
class ContactSummary:
    """Pressures and packing statistics of a configuration (all from numpy).

    Attributes
    ----------
    pressure : float
        Virial pressure of all contacts over the container area (force/length).
    pressure_wall : float
        ``Σ|f_wall| / 2π r_out`` (force/length).
    pressure_centre : float
        ``Σ|f_c| / 2π r_c`` (force/length); NaN without a central disk.
    phi : float
        Packing fraction (disk area over container area).
    z : float
        Mean contacts per non-rattler, boundary contacts included.
    n_rattlers : int
    n_contacts : int
        All contacts, boundary contacts included.
    fmax : float
        Largest |net contact force| on a disk (force units).
    energy : float
        Total Hertz energy (energy units).
    """

    pressure: float
    pressure_wall: float
    pressure_centre: float
    phi: float
    z: float
    n_rattlers: int
    n_contacts: int
    fmax: float
    energy: float

    def to_dict(self) -> dict:
        """The fields as a dict, in the order above (the keys of the result files)."""
        return dataclasses.asdict(self)

    @property
    def p_scale(self) -> float:
        """The larger of the container and the central-disk pressure (force/length): the
        local pressure that sets a stable time step after an inflation step."""
        return max(self.pressure, self.pressure_centre)


def _hertz(k, r_eff, delta):
    sq = np.sqrt(r_eff) * k
    return sq * delta ** 1.5, 0.4 * sq * delta ** 2.5


def _pairs(x, radius, kn, force):
    """Disk–disk contacts: (pairs, f, energies, branch lengths); adds to ``force``."""
    pairs = cKDTree(x).query_pairs(2.0 * radius.max(), output_type="ndarray")
    if not len(pairs):
        return np.zeros((0, 2), dtype=int), np.zeros(0), np.zeros(0), np.zeros(0)
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[i] - x[j]
    r = np.hypot(d[:, 0], d[:, 1])
    delta = radius[i] + radius[j] - r
    keep = delta > 0
    pairs, d, r, delta = pairs[keep], d[keep], r[keep], delta[keep]
    i, j = pairs[:, 0], pairs[:, 1]
    r_eff = radius[i] * radius[j] / (radius[i] + radius[j])
    f, e_pair = _hertz(kn, r_eff, delta)
    fv = (f / r)[:, None] * d
    np.add.at(force, i, fv)
    np.add.at(force, j, -fv)
    return pairs, f, e_pair, r


def contacts(x, radius, container: Container) -> Contacts:
    """Compute every contact force of disks ``x`` (N, 2) with ``radius`` (N,).

    Parameters
    ----------
    x : (N, 2) array
        Disk centres (length units); the central disk is at the origin.
    radius : (N,) array
        Disk radii (length units).
    container : Container
        Wall, central disk (``r_c = 0``: none) and the Hertz stiffnesses.

    Returns
    -------
    Contacts
    """
    r_out, r_c, kn, kn_wall = container.r_out, container.r_c, container.kn, container.kn_wall
    x = np.asarray(x, dtype=float)[:, :2]
    radius = np.asarray(radius, dtype=float)
    force = np.zeros((len(x), 2))
    pairs, f, e_pair, l_pair = _pairs(x, radius, kn, force)
    rho = np.hypot(x[:, 0], x[:, 1])
    unit = x / np.where(rho > 0, rho, 1.0)[:, None]

    wall = np.flatnonzero(rho + radius > r_out)
    dw = rho[wall] + radius[wall] - r_out
    fw, ew = _hertz(kn_wall, radius[wall] * r_out / (r_out - radius[wall]), dw)
    force[wall] -= fw[:, None] * unit[wall]
    # branch vector from the centre to the contact point on the wall: length r_out − ρ
    vir_wall = np.sum(fw * (r_out - rho[wall]))

    if r_c > 0:
        cen = np.flatnonzero(rho - radius < r_c)
        dc = radius[cen] + r_c - rho[cen]
        fc, ec = _hertz(kn, radius[cen] * r_c / (radius[cen] + r_c), dc)
        force[cen] += fc[:, None] * unit[cen]
        vir_c = np.sum(fc * (rho[cen] - r_c))
    else:
        cen = np.zeros(0, dtype=int)
        fc = ec = np.zeros(0)
        vir_c = 0.0
    return Contacts(
        pairs=pairs, f_pair=f, l_pair=l_pair, wall=wall, f_wall=fw, centre=cen, f_centre=fc,
        force=force, energy=float(np.sum(e_pair) + np.sum(ew) + np.sum(ec)),
        virial=float(np.sum(f * l_pair) + vir_wall + vir_c),
    )


def rattlers(n, c: Contacts, min_contacts: int = 3):
    """Boolean mask of rattlers: disks left with fewer than ``min_contacts`` contacts
    after iteratively removing rattlers (boundary contacts count; 3 = d + 1 in 2D)."""
    is_r = np.zeros(n, dtype=bool)
    while True:
        keep = ~(is_r[c.pairs[:, 0]] | is_r[c.pairs[:, 1]]) if len(c.pairs) else np.zeros(0, bool)
        z = np.bincount(c.pairs[keep].ravel(), minlength=n)
        z += np.bincount(c.wall, minlength=n) + np.bincount(c.centre, minlength=n)
        new = (z < min_contacts) & ~is_r
        if not new.any():
            return is_r
        is_r |= new


def summary(x, radius, container: Container) -> ContactSummary:
    """Pressures and packing statistics of a configuration (all from numpy).

    Parameters
    ----------
    x : (N, 2) array
        Disk centres (length units).
    radius : (N,) array
        Disk radii (length units).
    container : Container

    Returns
    -------
    ContactSummary
    """
    r_out, r_c = container.r_out, container.r_c
    c = contacts(x, radius, container)
    n = len(radius)
    area = container.area
    rat = rattlers(n, c)
    keep = ~(rat[c.pairs[:, 0]] | rat[c.pairs[:, 1]]) if len(c.pairs) else np.zeros(0, bool)
    n_real = int(n - rat.sum())
    zsum = 2 * int(keep.sum()) + int((~rat[c.wall]).sum()) + int((~rat[c.centre]).sum())
    fnorm = np.hypot(c.force[:, 0], c.force[:, 1])
    return ContactSummary(
        pressure=c.virial / (2.0 * area),
        pressure_wall=float(np.sum(c.f_wall) / (2 * np.pi * r_out)),
        pressure_centre=float(np.sum(c.f_centre) / (2 * np.pi * r_c)) if r_c > 0 else float("nan"),
        phi=float(np.sum(np.pi * radius ** 2) / area),
        z=zsum / n_real if n_real else 0.0,
        n_rattlers=int(rat.sum()),
        n_contacts=int(len(c.pairs) + len(c.wall) + len(c.centre)),
        fmax=float(fnorm.max()) if n else 0.0,
        energy=c.energy,
    )
