"""Could the measured N = 45 000 runs have shown κ = 0.023?  Signal injection on real noise.

Each shipped large run (``screening/data/large_*.npz``, made by the measured sweep) is
analysed as measured, then again with a screened radial field added to its particle
displacements::

    d  →  d + [u_κ(r) − u_0(r)] r̂,     u_κ = Eq. 2 (u_0 = Eq. 1) with amplitude A,

evaluated at each disk's initial position (:func:`screening.analysis.kappa.inject_screened`),
where A is the Eq. 1 amplitude fitted to the run itself.  The particle noise (non-affine
motion, plastic events, sector-to-sector correlations) is the run's own, so the
recovered κ and the verdict show what the estimator does with a screened response in
this system, in this noise, at r_out = 129.
Reported per (run, injected κ): the verdict, κ² by fit and by dipole ratio with their
sector-bootstrap errors, and the time.  Writes ``benchmarks/results/injection.json`` and
``injection.md``.

Run: ``python -m benchmarks.studies.bench_injection``  (≈ 5 s per case on one core).
"""

import time

import numpy as np

from benchmarks import record
from screening.analysis.kappa import KappaOptions, estimate_kappa, inject_screened, read
from screening.pipelines.demo import shipped_large_runs

__all__ = ["run_case", "main"]

KAPPAS = [0.0, 0.01, 0.015, 0.02, 0.023]
OPTIONS = KappaOptions(bootstrap=200, fe_check=False, seed=0)


def run_case(data, kappa, amplitude):
    t = time.perf_counter()
    x = data.positions
    d = (inject_screened(x, x + data.displacements, data.r_in, data.r_out, amplitude,
                         kappa**2, centre=data.centre) - x if kappa else data.displacements)
    k = estimate_kappa(x, d, r_in=data.r_in, r_out=data.r_out, centre=data.centre,
                       mask=data.mask, options=OPTIONS)
    return {"kappa_injected": kappa, "model": k.model, "kappa": k.kappa,
            "p_value": k.p_value, "goodness_p": k.goodness_p, "best_model": k.best_model,
            "kappa2_fit": k.fit.kappa2, "kappa2_fit_err": k.fit.kappa2_err,
            "kappa2_dipole": k.dipole.kappa2,
            "kappa2_dipole_err": k.dipole.kappa2_err,
            "amplitude_elastic": k.fit.amplitude["elastic"],
            "time_s": time.perf_counter() - t}


def main():
    runs = []
    for f in shipped_large_runs():
        data = read(f)
        with np.load(f) as z:
            sc = {k: float(z[k]) for k in ("pressure_target", "n")}
        cases = [run_case(data, 0.0, None)]
        amplitude = cases[0]["amplitude_elastic"]
        for kappa in KAPPAS[1:]:
            cases.append(run_case(data, kappa, amplitude))
            c = cases[-1]
            print(f"{f.name}: kappa {kappa:g} -> {c['model']}, kappa2 fit "
                  f"{c['kappa2_fit']:.3g} ± {c['kappa2_fit_err']:.2g} ({c['time_s']:.0f} s)",
                  flush=True)
        runs.append({"file": f.name, "pressure_target": sc["pressure_target"],
                     "n": int(sc["n"]), "r_in": data.r_in, "r_out": data.r_out,
                     "amplitude": amplitude, "cases": cases})
    result = {**record.header(), "kappas": KAPPAS,
              "options": {k: v for k, v in OPTIONS.__dict__.items()
                          if isinstance(v, (int, float, str, type(None)))},
              "runs": runs}
    lines = ["# Signal injection into the measured N = 45 000 runs", "",
             f"Machine: {record.machine_line(result['machine'])}.  "
             "Command: `python -m benchmarks.studies.bench_injection`.", "",
             "A·(Eq. 2 − Eq. 1) r̂ added to each run's own particle displacements; A is the "
             "run's fitted Eq. 1 amplitude.  Errors: sector bootstrap, 1σ.", ""]
    lines += record.table(
        ["run", "κ injected", "κ² injected", "verdict (p; goodness p of the model)", "κ² fit ± err",
         "κ² dipole ± err", "s"],
        [(f"P = {run['pressure_target']:g}", f"{c['kappa_injected']:g}", f"{c['kappa_injected'] ** 2:.2e}",
          f"{c['model']} ({c['p_value']:.2g}; {c['goodness_p']:.1g})",
          f"{c['kappa2_fit']:.2e} ± {c['kappa2_fit_err']:.1e}",
          f"{c['kappa2_dipole']:.2e} ± {c['kappa2_dipole_err']:.1e}", f"{c['time_s']:.0f}")
         for run in runs for c in run["cases"]])
    record.write_result("injection", result, lines)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
