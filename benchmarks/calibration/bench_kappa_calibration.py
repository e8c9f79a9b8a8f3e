"""Calibration of the κ significance rule and error bars on binned synthetic profiles.

The per-sector, per-bin sums of inflation data are drawn directly
(:func:`screening.analysis.kappa.synthetic.binned_sums`: Poisson counts, the exact Eq. 1 / Eq. 2
field as bin means plus the measured non-affine noise, 0.6 → 0.1 in d_r and 0.26 in
d_θ per disk) for packings of N = 20 000, 45 000 and 80 000 disks at the measured
density (r_c = 5, r_in = r_c + 0.55, r_out = wall − 0.55), binned as
:func:`screening.analysis.kappa.estimate_kappa` bins by default with the measured mean
neighbour spacing of the shipped N = 45 000 runs (1.01).  Each seed goes through
:func:`screening.analysis.kappa.analyse_binned` with the default settings (α = 0.01, 200 sector
bootstrap replicates).

Measured:

* **false-positive rate** on elastic (Eq. 1) data: the verdict is not ``elastic`` —
  500 seeds at N = 80 000, 200 at the two smaller sizes — against the binomial 99 %
  band of the nominal α; also at α = 0.05 from the same p-values, for the dipole rule,
  and the rate of ``no_fit``;
* **power** against κ: the fraction of seeds with a ``screened`` verdict for
  κ r_out = 0.5 … 3.0 (50 seeds each) at each N;
* **two-sided coverage** of the 1σ bootstrap interval of κ² (combined, fit, dipole):
  the fractions with the truth inside, above and below, against 68.3 / 15.9 / 15.9 %
  (200 seeds at N = 45 000, κ r_out = 2 and 3).

Writes ``benchmarks/results/kappa_calibration.json`` and ``kappa_calibration.md``.
Run: ``OMP_NUM_THREADS=1 python -m benchmarks.calibration.bench_kappa_calibration`` (about 5 min
on one core).
"""

import time

import numpy as np

from benchmarks import record
from screening.analysis.kappa import KappaOptions, ProfileFitter, analyse_binned
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for

__all__ = ["Scene", "false_positives", "power", "coverage", "main", "report"]

SPACING = 1.01
SIZES = (20000, 45000, 80000)
FPR_SEEDS = {20000: 200, 45000: 200, 80000: 500}
POWER_KR = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
POWER_SEEDS = 50
COVERAGE = {"n": 45000, "kappa_r_out": (2.0, 3.0), "seeds": 200}
OPTIONS = KappaOptions(fe_check=False)


class Scene:
    def __init__(self, n):
        self.n = n
        self.r_in, self.r_out = scene_for(n)
        self.fine, self.group = default_binning(self.r_in, self.r_out, SPACING)
        self.fitter = ProfileFitter(self.fine[::self.group], self.r_in, self.r_out)

    def run(self, kappa2, seed, options=OPTIONS):
        edges, sums, fsums = binned_sums(kappa2, self.n, self.r_in, self.r_out, self.fine,
                                         self.group, seed=seed)
        return analyse_binned(edges, sums, self.fine, fsums, r_in=self.r_in, r_out=self.r_out,
                              options=KappaOptions(**{**options.__dict__, "seed": seed}),
                              fitter=self.fitter)


def false_positives(scene, seeds):
    rows = [scene.run(0.0, 10_000 + s) for s in range(seeds)]
    p_fit = np.array([r.fit.p_value for r in rows])
    p_dip = np.array([r.dipole.p_value for r in rows])
    out = {"n": scene.n, "seeds": seeds,
           "not_elastic": int(sum(r.model != "elastic" for r in rows)),
           "verdicts": {m: int(sum(r.model == m for r in rows))
                        for m in ("elastic", "elastic_compliant", "screened", "localised",
                                  "no_fit")},
           "fit_p_below_0.05": int(np.sum(p_fit < 0.05)),
           "dipole_p_below_0.01": int(np.sum(p_dip < 0.01)),
           "dipole_p_below_0.05": int(np.sum(p_dip < 0.05)),
           "band_0.01": record.binomial_band(seeds, 0.01), "band_0.05": record.binomial_band(seeds, 0.05)}
    # the verdict "elastic" fails either by p < alpha or by no_fit (chi2 p < 1e-3)
    out["rejections_0.01"] = int(np.sum(p_fit < 0.01))
    return out


def power(scene):
    out = []
    for kr in POWER_KR:
        k2 = (kr / scene.r_out) ** 2
        rows = [scene.run(k2, 20_000 + s) for s in range(POWER_SEEDS)]
        out.append({"kappa_r_out": kr, "kappa": kr / scene.r_out, "seeds": POWER_SEEDS,
                    "screened": int(sum(r.model == "screened" for r in rows)),
                    "fit_p_below_0.01": int(sum(r.fit.p_value < 0.01 for r in rows)),
                    "dipole_screened": int(sum(r.dipole.model == "screened" for r in rows))})
    return out


def coverage(scene, kr, seeds):
    k2 = (kr / scene.r_out) ** 2
    rows = [scene.run(k2, 30_000 + s) for s in range(seeds)]
    out = {"kappa_r_out": kr, "kappa2": k2, "seeds": seeds}
    for name, get in (("combined", lambda r: (r.combined.kappa2, r.combined.kappa2_err)),
                      ("fit", lambda r: (r.fit.kappa2, r.fit.kappa2_err)),
                      ("dipole", lambda r: (r.dipole.kappa2, r.dipole.kappa2_err))):
        v = np.array([get(r) for r in rows])
        z = (v[:, 0] - k2) / v[:, 1]
        out[name] = {"inside": int(np.sum(np.abs(z) <= 1)), "above": int(np.sum(z > 1)),
                     "below": int(np.sum(z < -1)), "z_std": float(np.std(z, ddof=1)),
                     "z_mean": float(np.mean(z))}
    out["band_inside"] = record.binomial_band(seeds, 0.6827)
    out["band_tail"] = record.binomial_band(seeds, 0.1587)
    return out


def main():
    t0 = time.perf_counter()
    scenes = {n: Scene(n) for n in SIZES}
    fpr = []
    for n in SIZES:
        fpr.append(false_positives(scenes[n], FPR_SEEDS[n]))
        print("fpr", fpr[-1], flush=True)
    pw = {}
    for n in SIZES:
        pw[n] = power(scenes[n])
        print("power", n, pw[n], flush=True)
    cov = [coverage(scenes[COVERAGE["n"]], kr, COVERAGE["seeds"])
           for kr in COVERAGE["kappa_r_out"]]
    print("coverage", cov, flush=True)
    result = {**record.header(), "spacing": SPACING,
              "options": {k: v for k, v in OPTIONS.__dict__.items()
                          if isinstance(v, (int, float, str, type(None)))},
              "scenes": {n: {"r_in": s.r_in, "r_out": s.r_out, "fit_bins": (len(s.fine) - 1)
                             // s.group, "dipole_bins": len(s.fine) - 1}
                         for n, s in scenes.items()},
              "false_positives": fpr, "power": pw, "coverage": cov,
              "seconds": time.perf_counter() - t0}
    record.write_result("kappa_calibration", result, report(result))
    print(f"done in {result['seconds']:.0f} s")


def report(res):
    m = res["machine"]
    lines = ["# Calibration of the κ rule on binned synthetic profiles", "",
             f"Machine: {record.machine_line(m)}; "
             f"{res['seconds']:.0f} s on one core.  Command: "
             "`OMP_NUM_THREADS=1 python -m benchmarks.calibration.bench_kappa_calibration`.", "",
             "Exact Eq. 1 / Eq. 2 bin means plus the measured per-disk noise, binned as "
             "`estimate_kappa` does by default (mean spacing 1.01, as in the shipped "
             "N = 45 000 runs); default settings: α = 0.01, 200 sector-bootstrap "
             "replicates.  White per-disk noise: real non-affine noise is also correlated "
             "over sectors, which the null-world bootstrap resamples but this benchmark "
             "does not contain.", "",
             "## False positives on elastic data", "",
             "| N | seeds | verdict not elastic | 99 % band at α = 0.01 | fit p < 0.05 | "
             "99 % band at 0.05 | dipole p < 0.01 | dipole p < 0.05 | no_fit |",
             "|---|---|---|---|---|---|---|---|---|"]
    for f in res["false_positives"]:
        lines.append(f"| {f['n']} | {f['seeds']} | {f['not_elastic']} "
                     f"({f['not_elastic'] / f['seeds']:.1%}) | {f['band_0.01']} | "
                     f"{f['fit_p_below_0.05']} | {f['band_0.05']} | {f['dipole_p_below_0.01']} "
                     f"| {f['dipole_p_below_0.05']} | {f['verdicts']['no_fit']} |")
    lines += ["", "## Power: fraction of seeds called `screened`", "",
              "| κ r_out | " + " | ".join(f"N = {n}" for n in res["power"]) + " |",
              "|---|" + "---|" * len(res["power"])]
    for i, kr in enumerate(POWER_KR):
        cells = []
        for n, rows in res["power"].items():
            r = rows[i]
            cells.append(f"{r['screened'] / r['seeds']:.0%} (κ = {r['kappa']:.4f})")
        lines.append(f"| {kr:g} | " + " | ".join(cells) + " |")
    lines += ["", f"{POWER_SEEDS} seeds per cell.", "",
              "## Two-sided coverage of the 1σ interval of κ²", "",
              "| κ r_out | estimate | inside | above (+1σ) | below (−1σ) | std of z | mean z |",
              "|---|---|---|---|---|---|---|"]
    for c in res["coverage"]:
        for name in ("combined", "fit", "dipole"):
            e = c[name]
            lines.append(f"| {c['kappa_r_out']:g} | {name} | {e['inside']}/{c['seeds']} | "
                         f"{e['above']} | {e['below']} | {e['z_std']:.2f} | "
                         f"{e['z_mean']:+.2f} |")
    c = res["coverage"][0]
    lines += ["", f"Nominal 68.3 % inside, 15.9 % in each tail; 99 % binomial bands for "
              f"{c['seeds']} seeds: inside {c['band_inside']}, each tail {c['band_tail']}.",
              f"N = {COVERAGE['n']}, z = (κ² − κ²_true) / σ."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
