"""The sparse Hessian of the frictionless Hertz energy of disks in the annular container.

Same contact law as :mod:`screening.particles.contacts` (its independent numpy calculator)::

    U = Σ_c (2/5) k_c √R_eff,c δ_c^{5/2}

over disk–disk contacts (``k = kn``, ``R_eff = R_i R_j / (R_i + R_j)``), contacts with the
fixed central disk (``k = kn``, ``R_eff = R_i r_c / (R_i + r_c)``) and with the concave
wall (``k = kn_wall``, ``R_eff = R_i r_out / (r_out − R_i)``); the radii are fixed.

Every contact is a function ``φ(r)`` of one distance ``r`` (centre to centre, or the
disk's distance ``ρ`` from the origin for a boundary contact) with ``φ' = ∓f`` and
``φ'' = (3/2) k √R_eff δ^{1/2}``.  Its 2×2 stiffness block is::

    K = φ'' n nᵀ + (φ' / r) (I − n nᵀ)

(``n`` the unit branch vector): ``+K`` on the diagonal blocks of both disks and ``−K``
off the diagonal for a pair, ``+K`` on the disk's diagonal block for a boundary contact.

Rotation about the origin leaves ``U`` unchanged (both boundary circles are centred
there), so ``H t = −Jᵀ ∇U`` for the rotation field ``t_i = J x_i = (−y_i, x_i)`` at any
configuration: the rotation is a zero mode of ``H`` in balance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from screening.particles.container import Container

__all__ = ["ContactGeometry", "contact_geometry", "hessian", "rotation_field"]


@dataclass(frozen=True, eq=False)
class ContactGeometry:
    """The contacts of a configuration with what the energy, force and Hessian need.

    Attributes
    ----------
    pairs : (M, 2) int array
        Touching disks ``i < j``.
    n_pair : (M, 2) float array
        Unit vectors from ``j`` to ``i``.
    r_pair : (M,) float array
        Centre distances (length units).
    d1_pair, d2_pair : (M,) float arrays
        ``φ'(r) = −f`` (force units) and ``φ''(r)`` (force/length) of each pair.
    disk : (K,) int array
        Disks touching a boundary circle (the wall first, then the central disk).
    n_disk : (K, 2) float array
        Their unit radial vectors.
    rho_disk : (K,) float array
        Their distances from the origin (length units).
    d1_disk, d2_disk : (K,) float arrays
        ``dφ/dρ`` (``+f`` at the wall, ``−f`` at the central disk) and ``d²φ/dρ²``.
    energy : float
        Total Hertz energy (energy units).
    gradient : (N, 2) float array
        ``∇U`` (force units): minus the net contact force on every disk.
    degree : (N,) int array
        Contacts of every disk, boundary contacts included.
    """

    pairs: np.ndarray
    n_pair: np.ndarray
    r_pair: np.ndarray
    d1_pair: np.ndarray
    d2_pair: np.ndarray
    disk: np.ndarray
    n_disk: np.ndarray
    rho_disk: np.ndarray
    d1_disk: np.ndarray
    d2_disk: np.ndarray
    energy: float
    gradient: np.ndarray
    degree: np.ndarray


def _law(k, r_eff, delta):
    """(f, φ'', energy) of Hertz contacts: ``f = k√R δ^{3/2}``."""
    s = k * np.sqrt(r_eff)
    root = np.sqrt(delta)
    return s * delta * root, 1.5 * s * root, 0.4 * s * delta * delta * root


def _pair_terms(x, radius, kn):
    pairs = cKDTree(x).query_pairs(2.0 * float(radius.max()), output_type="ndarray")
    pairs = pairs.reshape(-1, 2)
    d = x[pairs[:, 0]] - x[pairs[:, 1]]
    r = np.hypot(d[:, 0], d[:, 1])
    delta = radius[pairs[:, 0]] + radius[pairs[:, 1]] - r
    keep = delta > 0
    pairs, d, r, delta = pairs[keep], d[keep], r[keep], delta[keep]
    ri, rj = radius[pairs[:, 0]], radius[pairs[:, 1]]
    f, d2, e = _law(kn, ri * rj / (ri + rj), delta)
    return pairs, d / r[:, None], r, -f, d2, e


def _boundary_terms(x, radius, container: Container):
    r_out, r_c = container.r_out, container.r_c
    rho = np.hypot(x[:, 0], x[:, 1])
    wall = np.flatnonzero(rho + radius > r_out)
    rw = radius[wall]
    fw, d2w, ew = _law(container.kn_wall, rw * r_out / (r_out - rw), rho[wall] + rw - r_out)
    if r_c > 0:
        cen = np.flatnonzero(rho - radius < r_c)
        rc_ = radius[cen]
        fc, d2c, ec = _law(container.kn, rc_ * r_c / (rc_ + r_c), rc_ + r_c - rho[cen])
    else:
        cen, fc, d2c, ec = np.zeros(0, int), np.zeros(0), np.zeros(0), np.zeros(0)
    disk = np.concatenate([wall, cen])
    rho_d = rho[disk]
    # a disk exactly at the origin has no radial direction: any unit vector will do
    n = x[disk] / np.where(rho_d > 0, rho_d, 1.0)[:, None]
    n[rho_d == 0] = (1.0, 0.0)
    return disk, n, rho_d, np.concatenate([fw, -fc]), np.concatenate([d2w, d2c]), np.concatenate([ew, ec])


def contact_geometry(x, radius, container: Container) -> ContactGeometry:
    """Contacts, energy and gradient of disks ``x`` (N, 2) of ``radius`` (N,) in ``container``.

    Parameters
    ----------
    x : (N, 2) array
        Disk centres (length units); the central disk sits at the origin.
    radius : (N,) array
        Disk radii (length units).
    container : Container

    Returns
    -------
    ContactGeometry
    """
    x = np.asarray(x, dtype=float)[:, :2]
    radius = np.asarray(radius, dtype=float)
    n_disks = len(x)
    pairs, n_p, r_p, d1_p, d2_p, e_p = _pair_terms(x, radius, container.kn)
    disk, n_d, rho_d, d1_d, d2_d, e_d = _boundary_terms(x, radius, container)
    grad = np.zeros((n_disks, 2))
    gp = d1_p[:, None] * n_p  # ∂φ/∂x_i of each pair; −that on x_j
    np.add.at(grad, pairs[:, 0], gp)
    np.add.at(grad, pairs[:, 1], -gp)
    np.add.at(grad, disk, d1_d[:, None] * n_d)
    degree = np.bincount(pairs.ravel(), minlength=n_disks) + np.bincount(disk, minlength=n_disks)
    return ContactGeometry(pairs, n_p, r_p, d1_p, d2_p, disk, n_d, rho_d, d1_d, d2_d,
                           float(np.sum(e_p) + np.sum(e_d)), grad, degree)


def _blocks(n, r, d1, d2):
    """(K, 2, 2) stiffness blocks ``φ'' n nᵀ + (φ'/r)(I − n nᵀ)``."""
    nn = n[:, :, None] * n[:, None, :]
    t = (d1 / r)[:, None, None]
    return d2[:, None, None] * nn + t * (np.eye(2)[None] - nn)


def _scatter(rows, cols, blocks):
    """COO triplets of 2×2 ``blocks`` placed at block rows/cols (disk indices)."""
    a = np.array([0, 0, 1, 1])
    b = np.array([0, 1, 0, 1])
    ii = (2 * rows[:, None] + a[None]).ravel()
    jj = (2 * cols[:, None] + b[None]).ravel()
    return ii, jj, blocks.reshape(-1, 4).ravel()


def hessian(geometry: ContactGeometry) -> sp.csr_matrix:
    """The Hessian ``∂²U/∂x∂x`` (2N × 2N, CSR; dof ``2i + a`` is component ``a`` of disk ``i``)
    at the configuration of ``geometry`` (force/length).

    Parameters
    ----------
    geometry : ContactGeometry
        From :func:`contact_geometry`.

    Returns
    -------
    scipy.sparse.csr_matrix
        Symmetric; positive semi-definite at a stable packing, up to the rattlers.
    """
    n_dof = 2 * len(geometry.degree)
    i, j = geometry.pairs[:, 0], geometry.pairs[:, 1]
    kp = _blocks(geometry.n_pair, geometry.r_pair, geometry.d1_pair, geometry.d2_pair)
    kd = _blocks(geometry.n_disk, geometry.rho_disk, geometry.d1_disk, geometry.d2_disk)
    parts = [_scatter(i, i, kp), _scatter(j, j, kp), _scatter(i, j, -kp), _scatter(j, i, -kp),
             _scatter(geometry.disk, geometry.disk, kd)]
    rows = np.concatenate([p[0] for p in parts])
    cols = np.concatenate([p[1] for p in parts])
    vals = np.concatenate([p[2] for p in parts])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n_dof, n_dof))


def rotation_field(x) -> np.ndarray:
    """The rigid rotation about the origin, ``t_i = (−y_i, x_i)`` (N, 2; length units per radian)."""
    x = np.asarray(x, dtype=float)[:, :2]
    return np.column_stack([-x[:, 1], x[:, 0]])
