"""Statistics of the end-to-end calibration (:mod:`bench_kappa_e2e`) over a cell's rows:
the coverage summary of κ² ± err about the truth, and the extreme-sector split of the
real-noise cells (which sectors of the world's runs a resample was built from, and the
z of the estimates with and without the run's most influential sector)."""

from __future__ import annotations

import numpy as np

__all__ = ["SECTORS", "coverage", "source_sectors", "extreme_split"]

#: sectors of the rule, and of the shipped runs' resamples
SECTORS = 16


def source_sectors(cell, seed, runs=1):
    """(runs × SECTORS,) how often each sector of the world's ``runs`` runs (run-major)
    went into the resample of ``seed`` (the draw of :func:`kappa_e2e_worlds._real`,
    repeated)."""
    blocks, L = SECTORS // cell.block, cell.block
    starts = SECTORS if cell.circular else blocks
    src = np.random.default_rng(seed).integers(0, starts * runs, blocks)
    out = np.zeros(SECTORS * runs, int)
    for j in src:
        first = j % starts if cell.circular else (j % starts) * L
        out[(j // starts) * SECTORS + (first + np.arange(L)) % SECTORS] += 1
    return out


def extreme_split(cell, rows, runs=1):
    """The world's most influential sector and the coverage with and without it: each
    source sector's influence on the combined κ² − κ²_true, least squares over the rows
    on how often it was drawn (:func:`source_sectors`); the sector of the most negative
    influence (in sd of the others'; in a pool of ``runs`` runs, run × SECTORS + sector);
    then the z of every estimate in the resamples that did not draw it and in those that
    did.  A rule that sees only its sample cannot tell a resample without that sector
    from a clean run."""
    C = np.array([source_sectors(cell, r.get("seed_used", r["seed"]), runs) for r in rows], float)
    dev = np.array([r["kappa2"] - r["kappa2_true"] for r in rows])
    beta = np.linalg.lstsq(C - C.mean(0), dev - dev.mean(), rcond=None)[0]
    s = int(np.argmin(beta))
    rest = np.delete(beta, s)
    out = {"sector": s, "influence_sd": float((beta[s] - np.median(rest)) / np.std(rest))}
    without = C[:, s] == 0
    for name, key in (("combined", "kappa2"), ("fit", "fit_kappa2"), ("dipole", "dipole_kappa2")):
        z = np.array([(r[key] - r["kappa2_true"]) / r[f"{key}_err"] for r in rows])
        for part, m in (("without", without), ("with", ~without)):
            zz = z[m & np.isfinite(z)]
            out[f"{name}_{part}"] = {"n": int(len(zz)), "z_mean": float(np.mean(zz)),
                                     "z_std": float(np.std(zz, ddof=1)),
                                     "above": int(np.sum(zz > 1)), "below": int(np.sum(zz < -1))}
    return out


def coverage(dev, err):
    """Coverage of κ² ± err about the truth, and what separates a biased κ² from an error
    that moves with the estimate: the mean deviation and its standard error, the spread
    of the deviation against the rms error, and their correlation."""
    ok = np.isfinite(dev / err)
    dev, err = dev[ok], err[ok]
    z, m = dev / err, len(dev)
    return {"inside": int(np.sum(np.abs(z) <= 1)), "above": int(np.sum(z > 1)),
            "below": int(np.sum(z < -1)), "z_std": float(np.std(z, ddof=1)),
            # sd of a sample sd of m normal values: sd / sqrt(2 (m - 1))
            "z_std_se": float(np.std(z, ddof=1) / np.sqrt(2 * (m - 1))),
            "z_mean": float(np.mean(z)), "dev_mean": float(np.mean(dev)),
            "dev_mean_se": float(np.std(dev, ddof=1) / np.sqrt(m)),
            "dev_sd": float(np.std(dev, ddof=1)), "err_rms": float(np.sqrt(np.mean(err**2))),
            "corr_dev_err": float(np.corrcoef(dev, err)[0, 1])}
