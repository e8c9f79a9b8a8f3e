"""Validation of the κ estimators on synthetic data (issue: coarse-graining and κ).

For κ in {0, 0.015, 0.023 (next to the first resonance 0.02233), 0.04} and κ² = -0.02²,
``SEEDS`` noise seeds of 80 000 random disk positions in the paper's annulus carry the
exact field plus non-affine noise of the size seen in real runs (per-disk std of d_r
0.6 → 0.1 from the centre to the wall, azimuthal 0.26), at 1× and 2× that noise.
Reported: the verdict frequencies, the median and 90th percentile of |κ/κ_true - 1| by
the fit and by the dipole ratio, and the coverage of the bootstrap 1σ error bars.
Writes ``benchmarks/results/kappa.json`` and ``kappa.md``.
Run: ``python -m benchmarks.perf.bench_kappa``.
"""

import time

import numpy as np

from benchmarks import record
from screening.analysis.kappa import KappaOptions, estimate_kappa
from tests.synthetic import SCENE, inflation

__all__ = ["run_case", "main"]

SEEDS = 20
CASES = [0.0, 0.015**2, 0.023**2, 0.04**2, -(0.02**2)]


def run_case(kappa2, noise):
    opts = KappaOptions(fe_check=False, exclude_layers=(), node_offsets=())
    rows = []
    t = time.perf_counter()
    for seed in range(SEEDS):
        x, xa = inflation(kappa2, seed=1000 + seed, noise=noise)
        res = estimate_kappa(x, xa - x, r_in=SCENE["r_in"], r_out=SCENE["r_out"],
                             options=KappaOptions(**{**opts.__dict__, "seed": seed}))
        rows.append((res.model, res.fit.kappa2, res.fit.kappa2_err,
                     res.dipole.kappa2, res.dipole.kappa2_err))
    elapsed = time.perf_counter() - t
    models = [r[0] for r in rows]
    fit_k2 = np.array([r[1] for r in rows])
    fit_err = np.array([r[2] for r in rows])
    dip_k2 = np.array([r[3] for r in rows])
    dip_err = np.array([r[4] for r in rows])
    out = {"kappa2_true": kappa2, "noise": noise, "seeds": SEEDS,
           "seconds_per_estimate": elapsed / SEEDS,
           "verdicts": {m: models.count(m) / SEEDS for m in sorted(set(models))},
           "coverage_fit_1sigma": float(np.mean(np.abs(fit_k2 - kappa2) <= fit_err)),
           "coverage_dipole_1sigma": float(np.mean(np.abs(dip_k2 - kappa2) <= dip_err))}
    if kappa2 != 0:
        k = np.sqrt(abs(kappa2))
        for name, est in (("fit", fit_k2), ("dipole", dip_k2)):
            rel = np.abs(np.sqrt(np.abs(est)) * np.sign(est) * np.sign(kappa2) / k - 1)
            out[f"{name}_rel_error_median"] = float(np.median(rel))
            out[f"{name}_rel_error_p90"] = float(np.percentile(rel, 90))
            out[f"{name}_rel_error_max"] = float(np.max(rel))
    else:
        out["fit_kappa2_spread"] = float(np.std(fit_k2))
        out["dipole_kappa2_spread"] = float(np.std(dip_k2))
    return out


def main():
    cases = []
    for noise in (1.0, 2.0):
        for k2 in CASES:
            c = run_case(k2, noise)
            print(c, flush=True)
            cases.append(c)
    result = {**record.header(), "cases": cases,
              "scene": SCENE, "n_particles": 80000}
    lines = ["# κ estimators on synthetic data", "",
             f"80 000 disks, r_in = 5, r_out = 172, d0 = 1.25; {SEEDS} noise seeds per case; "
             "noise 1× = the non-affine scatter of real runs. Machine: "
             f"{record.machine_line(result['machine'])}.", "",
             "| κ² true | noise | verdicts | fit: median / p90 / max rel. err of κ | "
             "dipole: median / p90 / max | 1σ coverage fit / dipole | s per estimate |",
             "|---|---|---|---|---|---|---|"]
    for c in cases:
        verd = ", ".join(f"{m} {v:.0%}" for m, v in c["verdicts"].items())
        if c["kappa2_true"] != 0:
            f = (f"{c['fit_rel_error_median']:.3f} / {c['fit_rel_error_p90']:.3f} / "
                 f"{c['fit_rel_error_max']:.3f}")
            d = (f"{c['dipole_rel_error_median']:.3f} / {c['dipole_rel_error_p90']:.3f} / "
                 f"{c['dipole_rel_error_max']:.3f}")
        else:
            f = f"spread of κ² {c['fit_kappa2_spread']:.1e}"
            d = f"spread of κ² {c['dipole_kappa2_spread']:.1e}"
        lines.append(f"| {c['kappa2_true']:.3g} | {c['noise']:g}× | {verd} | {f} | {d} | "
                     f"{c['coverage_fit_1sigma']:.0%} / {c['coverage_dipole_1sigma']:.0%} | "
                     f"{c['seconds_per_estimate']:.2f} |")
    record.write_result("kappa", result, lines)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
