"""The worlds of the end-to-end κ calibration (:mod:`bench_kappa_e2e`): the particle
field of one seed (or row) of a cell — random disks with white noise, a measured run's
(or a pool's) noise reassembled from its sectors, or one run of the independent-runs
ensemble — each on the exact field."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from benchmarks.calibration.elastic_runs import ensemble_noise, pool_files
from benchmarks.calibration.kappa_e2e_stats import SECTORS
from screening.analysis.kappa.synthetic import scene_for
from screening.continuum.theory import RadialSolution

__all__ = ["D0", "DATA", "REAL_RUNS", "exact_displacement", "world_noise", "field"]

DATA = Path(__file__).resolve().parents[2] / "screening" / "data"
#: the shipped runs a ``real`` cell can draw its noise from (``Cell.run``)
REAL_RUNS = {"P50": "large_N45000_P50.npz", "P0.1": "large_N45000_P0.1.npz"}
#: the imposed displacement of every world [length]
D0 = 1.25


def exact_displacement(r_in, r_out, kappa_r_out, r):
    """u_r [length] of exact Eq. 1 (κ r_out = 0) or Eq. 2 at radii ``r`` (clipped to the annulus), d0 = D0."""
    # particles outside the scene (the real run's outer layer) are not analysed: clip
    r = np.clip(r, r_in, r_out)
    return RadialSolution(r_in, r_out, D0, (kappa_r_out / r_out) ** 2).displacement(r)


def _disks(cell, seed):
    r_in, r_out = scene_for(cell.n)
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, cell.n))
    th = rng.uniform(0, 2 * np.pi, cell.n)
    u = np.c_[np.cos(th), np.sin(th)]
    d = exact_displacement(r_in, r_out, cell.kappa_r_out, r)[:, None] * u
    return r[:, None] * u, d + cell.noise * D0 * rng.standard_normal((cell.n, 2)), r_in, r_out


def world_noise(run):
    """(x, noise, sector, r_in, r_out) of each run a ``real`` world draws its noise from
    (:func:`_run_noise`): one shipped run (a key of ``REAL_RUNS``) or a pool of measured
    elastic runs (a key of :data:`~benchmarks.calibration.elastic_runs.POOLS`)."""
    return [_run_noise(f) for f in ((DATA / REAL_RUNS[run],) if run in REAL_RUNS else pool_files(run))]


@functools.cache
def _run_noise(path):
    """One run's positions, its displacement less its angular mean (radial and
    azimuthal, fine bins linearly interpolated), the sector of each particle, r_in and
    r_out."""
    z = np.load(path)
    x, d = z["x_before"], z["d"]
    r_in, r_out = float(z["r_in"]), float(z["r_out"])
    r = np.hypot(*x.T)
    th = np.arctan2(x[:, 1], x[:, 0]) % (2 * np.pi)
    er, et = np.c_[np.cos(th), np.sin(th)], np.c_[-np.sin(th), np.cos(th)]
    dr, dt = np.sum(d * er, 1), np.sum(d * et, 1)
    edges = np.linspace(r.min(), r.max() + 1e-9, 160)
    mid = 0.5 * (edges[1:] + edges[:-1])
    idx = np.clip(np.digitize(r, edges) - 1, 0, len(mid) - 1)
    mr = np.bincount(idx, dr, len(mid)) / np.maximum(np.bincount(idx, None, len(mid)), 1)
    mt = np.bincount(idx, dt, len(mid)) / np.maximum(np.bincount(idx, None, len(mid)), 1)
    noise = (dr - np.interp(r, mid, mr))[:, None] * er + (dt - np.interp(r, mid, mt))[:, None] * et
    sector = np.minimum((th / (2 * np.pi / SECTORS)).astype(int), SECTORS - 1)
    return x, noise, sector, r_in, r_out


def _rotate(v, a):
    c, s = np.cos(a), np.sin(a)
    return np.c_[c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]]


def _real(cell, seed):
    runs = world_noise(cell.run)
    # the scene of the first run (a pool's runs agree on r_in, r_out to 1e-3)
    r_in, r_out = runs[0][3], runs[0][4]
    rng = np.random.default_rng(seed)
    # blocks of ``cell.block`` adjacent sectors move together, so the noise's correlation
    # between neighbouring sectors survives inside a block (measured: +0.45 at lag 1 of 16
    # for the per-sector κ²); i.i.d. sectors (block 1) destroy it.  A pool's blocks come
    # from any of its runs: source j is sector (or block) j % starts of run j // starts,
    # so a one-run world draws exactly as before
    blocks, L = SECTORS // cell.block, cell.block
    starts = SECTORS if cell.circular else blocks
    src = rng.integers(0, starts * len(runs), blocks)
    xs, ns = [], []
    for target, j in enumerate(src):
        x, noise, sector = runs[j // starts][:3]
        first = j % starts if cell.circular else (j % starts) * L
        sel = np.isin(sector, (first + np.arange(L)) % SECTORS)
        a = (target * L - first) * 2 * np.pi / SECTORS
        xs.append(_rotate(x[sel], a))
        ns.append(_rotate(noise[sel], a))
    xs, ns = np.concatenate(xs), np.concatenate(ns)
    rr = np.hypot(*xs.T)
    d = exact_displacement(r_in, r_out, cell.kappa_r_out, rr)[:, None] * xs / rr[:, None] + ns
    return xs, d, r_in, r_out


def _runs(cell, index):
    """Run ``index`` of the independent-runs ensemble: its own noise (the ensemble's
    mean profile without it taken off, :func:`~benchmarks.calibration.elastic_runs.ensemble_noise`)
    on the exact field."""
    x, noise, r_in, r_out = ensemble_noise(cell.seeds * cell.group + 1, cell.ensemble)[index]
    r = np.hypot(*x.T)
    return x, exact_displacement(r_in, r_out, cell.kappa_r_out, r)[:, None] * x / r[:, None] + noise, r_in, r_out


def field(cell, seed, index=None):
    """(positions, displacements, r_in, r_out) of one seed of ``cell`` (``runs``: its
    row ``index``, the run of ensemble seed ``index + 1``; the seed is the rule's)."""
    if cell.kind == "runs":
        return _runs(cell, index)
    return (_disks if cell.kind == "disks" else _real)(cell, seed)
