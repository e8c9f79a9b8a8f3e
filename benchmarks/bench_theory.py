"""Speed and accuracy of the closed-form theory (`screening.continuum.theory`).

Times the evaluation of the radial profile at 1e6 radii for each branch (Eq. 1, Eq. 2,
κ² < 0, thin-annulus series) and measures the worst error against 50-digit mpmath
references on the hard cases.  Writes ``benchmarks/results/theory.json`` and
``theory.md``.  Run: ``python benchmarks/bench_theory.py``.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from screening.continuum import resonances, theory# noqa: E402
from screening.provenance import machine, versions, write_json, write_text# noqa: E402
from tests.reference import profile as ref_profile  # noqa: E402

RESULTS = Path(__file__).parent / "results"


def reference(r, r_in, r_out, d0, k2):
    return ref_profile(r, r_in, r_out, d0, k2)[0]


def timing(repeat=7):
    rows = []
    cases = [("Eq. 1 (kappa2 = 0)", 5.0, 0.0), ("Eq. 2, kappa = 0.023", 5.0, 0.023**2),
             ("kappa2 < 0, q = 0.023", 5.0, -0.023**2),
             ("thin annulus series, r_in/r_out = 0.95, kappa = 0.005", 0.95 * 172, 0.005**2)]
    for name, r_in, k2 in cases:
        rr = np.linspace(r_in, 172.0, 10**6)
        sol = theory.RadialSolution(r_in, 172.0, 1.25, k2)
        sol.displacement(rr)
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            sol.displacement(rr)
            times.append(time.perf_counter() - t)
        rows.append({"case": name, "radii": rr.size, "best_s": min(times),
                     "median_s": float(np.median(times))})
    return rows


def accuracy():
    rows = []
    r_out = 172.0
    for label, r_in, krs, signs in [
        ("r_in/r_out = 1e-4", 1e-4 * r_out, (1e-300, 1e-3, 3.0, 50.0, 1000.0), (1, -1)),
        ("paper scene r_in = 5", 5.0, (1e-300, 1e-3, 3.0, 50.0, 1000.0), (1, -1)),
        ("r_in/r_out = 0.999", 0.999 * r_out, (1e-300, 1e-3, 3.0, 50.0, 1000.0), (1, -1)),
        ("thin r_in/r_out = 1 - 1e-6", (1 - 1e-6) * r_out, (1e-3, 50.0, 1000.0), (1, -1)),
    ]:
        worst = 0.0
        for kr in krs:
            for s in signs:
                k2 = s * (kr / r_out) ** 2
                r = np.linspace(r_in, r_out, 15)
                d = theory.RadialSolution(r_in, r_out, 1.25, k2).displacement(r)
                ref = reference(r, r_in, r_out, 1.25, k2)
                worst = max(worst, float(np.max(np.abs(d - ref)) / np.max(np.abs(ref))))
        rows.append({"case": label, "kappa_r_out": list(krs), "max_rel_error": worst})
    k1 = resonances.resonances(5.0, r_out, 1)[0]
    for delta in (1e-3, 1e-6, 1e-9, 1e-12):
        k = k1 * (1 + delta)
        r = np.linspace(5.0, r_out, 15)
        d = theory.RadialSolution(5.0, r_out, 1.25, k * k).displacement(r)
        ref = reference(r, 5.0, r_out, 1.25, k * k)
        err = float(np.max(np.abs(d - ref)) / np.max(np.abs(ref)))
        rows.append({"case": f"near resonance 1, delta = {delta:g}", "max_rel_error": err,
                     "bound_1e-14_over_delta": 1e-14 / delta})
    return rows


def main():
    result = {"machine": machine(), "versions": versions(), "timing": timing(),
              "accuracy": accuracy()}
    write_json(RESULTS / "theory.json", result)
    lines = ["# Closed-form theory: speed and accuracy", "",
             f"Machine: {result['machine']['cpu']}, {result['machine']['cores']} cores, "
             f"load {result['machine']['loadavg']}; screening {result['versions']['screening']}.",
             "", "| profile at 1e6 radii | best [s] | median [s] |", "|---|---|---|"]
    lines += [f"| {t['case']} | {t['best_s']:.4f} | {t['median_s']:.4f} |" for t in result["timing"]]
    lines += ["", "Accuracy against 50-digit mpmath, max |d - d_ref| / max |d_ref|:", "",
              "| case | max rel. error |", "|---|---|"]
    lines += [f"| {a['case']} | {a['max_rel_error']:.2e} |" for a in result["accuracy"]]
    write_text(RESULTS / "theory.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
