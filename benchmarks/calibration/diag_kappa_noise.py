r"""What the real non-affine noise does to the κ rule: its per-sector κ² and its angular
correlation, measured on the two shipped N = 45 000 runs (white-noise disks beside them).

* **Per-sector κ²**: each run with its angular mean replaced by exact Eq. 1 (the
  ``real`` cells of ``bench_kappa_e2e``, no resampling), analysed once; the signed κ² of
  each of its 16 sectors (``KappaResult.sectors``), their sd and skewness.  One sector
  far out in one direction makes the resampled estimate and its sector-bootstrap error
  move together (corr(Δ, err) in ``kappa_calibration_e2e.md``).
* **Angular correlation**: each sector's radial noise projected on the κ² direction of
  the profile (∂u_r/∂κ² at κ = 0, with the d0 direction removed, since the fit frees
  the amplitude), at S = 8, 16, 32, 64 sectors; the circular autocorrelation at lags
  1–3 against its value for independent sectors, −1/(S − 1).  The sector bootstrap
  treats sectors as independent.

``python -m benchmarks.calibration.diag_kappa_noise`` → ``benchmarks/results/kappa_noise_diag.{json,md}``.
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import record
from benchmarks.calibration import bench_kappa_e2e as e2e
from benchmarks.calibration import kappa_e2e_worlds as worlds
from screening.analysis.kappa import KappaOptions, estimate_kappa
from screening.continuum.theory import RadialSolution

__all__ = ["sector_kappa2", "angular_correlation", "main"]

SECTOR_COUNTS = (8, 16, 32, 64)
DISK_SEEDS = (500_001, 500_002, 500_003)  # none used by any calibration cell


def sector_kappa2(run):
    """Signed κ² of each of the 16 sectors of shipped run ``run`` (exact Eq. 1 + its noise)
    or, for an int ``run``, of that seed of white-noise disks (N = 45 000, 0.4 d0)."""
    if isinstance(run, int):
        x, d, r_in, r_out = e2e.field(e2e.Cell("disks", 45000, 0.4, 0.0, 1), run)
    else:
        x, noise, _, r_in, r_out = e2e.world_noise(run)[0]
        x, noise = x.astype(float), noise.astype(float)
        rr = np.hypot(*x.T)
        d = worlds.exact_displacement(r_in, r_out, 0.0, rr)[:, None] * x / rr[:, None] + noise
    res = estimate_kappa(x, d, r_in=r_in, r_out=r_out, options=KappaOptions(seed=1, **e2e.OPTIONS))
    return np.array([row.kappa2 for row in res.sectors.rows])


def _kappa_direction(r, r_in, r_out):
    """∂u_r/∂κ² at κ = 0 per particle, less its projection on the Eq. 1 field [length³]."""
    h = 1e-6
    u0 = RadialSolution(r_in, r_out, worlds.D0, 0.0).displacement(r)
    g = (RadialSolution(r_in, r_out, worlds.D0, h).displacement(r) - u0) / h
    return g - u0 * np.dot(g, u0) / np.dot(u0, u0), u0


def angular_correlation(x, dr_noise, r_in, r_out):
    """{S: [ρ(1), ρ(2), ρ(3)]}: circular autocorrelation of the sectors' κ²-direction noise."""
    r = np.clip(np.hypot(*x.T), r_in, r_out)
    th = np.arctan2(x[:, 1], x[:, 0]) % (2 * np.pi)
    g, _ = _kappa_direction(r, r_in, r_out)
    out = {}
    for s in SECTOR_COUNTS:
        sec = np.minimum((th / (2 * np.pi / s)).astype(int), s - 1)
        k = np.bincount(sec, g * dr_noise, s)
        k = k - k.mean()
        out[s] = [float(np.mean(k * np.roll(k, -j)) / np.mean(k * k)) for j in (1, 2, 3)]
    return out


def _real_corr(run):
    x, noise, _, r_in, r_out = e2e.world_noise(run)[0]
    x, noise = x.astype(float), noise.astype(float)
    th = np.arctan2(x[:, 1], x[:, 0])
    return angular_correlation(x, np.sum(noise * np.c_[np.cos(th), np.sin(th)], 1), r_in, r_out)


def _disk_corr(seed):
    x, d, r_in, r_out = e2e.field(e2e.Cell("disks", 45000, 0.4, 0.0, 1), seed)
    r, th = np.hypot(*x.T), np.arctan2(x[:, 1], x[:, 0])
    _, u0 = _kappa_direction(r, r_in, r_out)
    return angular_correlation(x, np.sum(d * np.c_[np.cos(th), np.sin(th)], 1) - u0, r_in, r_out)


def _skew(v):
    return float(np.mean((v - v.mean()) ** 3) / np.std(v) ** 3)


def report(res) -> str:
    lines = ["# The real non-affine noise against the κ rule's sector bootstrap", "",
             f"Machine: {record.machine_line(res['machine'])}.  Command: `python -m "
             "benchmarks.calibration.diag_kappa_noise`.", "", "## Per-sector κ² (16 sectors, exact Eq. 1 + the run's noise)", "",
             "| run (or disks seed) | sector κ² [1e-4] | sd [1e-4] | skewness | most extreme / sd |", "|---|---|---|---|---|"]
    for run, s in res["sectors"].items():
        k = np.array(s["kappa2"])
        lines.append(f"| {run} | {' '.join(f'{v * 1e4:.1f}' for v in k)} | {s['sd'] * 1e4:.2f} | "
                     f"{s['skew']:+.2f} | {s['extreme_over_sd']:+.1f} |")
    lines += ["", "## Angular correlation of the κ²-direction noise (lags 1, 2, 3)", "",
              "| source | " + " | ".join(f"S = {s} (null {-1 / (s - 1):+.2f})" for s in SECTOR_COUNTS) + " |",
              "|---|" + "---|" * len(SECTOR_COUNTS)]
    for name, corr in res["correlation"].items():
        lines.append(f"| {name} | " + " | ".join(
            ", ".join(f"{v:+.2f}" for v in corr[str(s)]) for s in SECTOR_COUNTS) + " |")
    return "\n".join(lines) + "\n"


def main(argv):
    res = {**record.header(), "sectors": {}, "correlation": {}}
    for run in (*worlds.REAL_RUNS, *DISK_SEEDS):
        k = sector_kappa2(run)
        res["sectors"][str(run)] = {"kappa2": k.tolist(), "sd": float(np.std(k, ddof=1)), "skew": _skew(k),
                               "extreme_over_sd": float((k[np.argmax(np.abs(k - k.mean()))] - k.mean())
                                                        / np.std(k, ddof=1))}
    for run in worlds.REAL_RUNS:
        res["correlation"][f"real {run}"] = {str(s): v for s, v in _real_corr(run).items()}
    for seed in DISK_SEEDS:
        res["correlation"][f"disks N 45000 noise 0.4 seed {seed}"] = {
            str(s): v for s, v in _disk_corr(seed).items()}
    record.write_result("kappa_noise_diag", res, report(res))
    print(report(res))


if __name__ == "__main__":
    main(sys.argv[1:])
