"""Speed and accuracy of the closed-form theory (`screening.continuum.theory`).

Times the evaluation of the radial profile at 1e6 radii for each branch (Eq. 1, Eq. 2,
κ² < 0, thin-annulus series) and measures the worst error against 50-digit mpmath
references on the hard cases.  Writes ``benchmarks/results/theory.json`` and
``theory.md``.  Run: ``python -m benchmarks.perf.bench_theory``.
"""

import time

import numpy as np

from benchmarks import record
from screening.continuum import resonances, theory
from tests.reference import profile as ref_profile

__all__ = ["reference", "timing", "accuracy", "main"]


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
    result = {**record.header(), "timing": timing(),
              "accuracy": accuracy()}
    lines = ["# Closed-form theory: speed and accuracy", "",
             f"Machine: {record.machine_line(result['machine'])}; "
             f"screening {result['versions']['screening']}.", ""]
    lines += record.table(["profile at 1e6 radii", "best [s]", "median [s]"],
                          [(t["case"], f"{t['best_s']:.4f}",
                            f"{t['median_s']:.4f}") for t in result["timing"]])
    lines += ["", "Accuracy against 50-digit mpmath, max |d - d_ref| / max |d_ref|:", ""]
    lines += record.table(["case", "max rel. error"],
                          [(a["case"], f"{a['max_rel_error']:.2e}") for a in result["accuracy"]])
    record.write_result("theory", result, lines)
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
