"""Fit the a priori error model of fem2d P4 on the polar map (screening.scene).

    e ~ A_theta (2 pi / n_theta)^5 + A_r s^5 + A_k (kappa dr)^5

For each scene of a calibration family (seed 7, *not* the benchmark's seed 15) one
part is made coarse while the other two are fine, and its constant is read off the
true error (closed form).  Writes ``results/fem_calibration.json`` and prints the
per-part maxima, which ``screening.scene`` uses (with the refinement loop as the
safety net).  Run: ``python benchmarks/calibrate_polar.py [--scenes 10]``.
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_fem_family import RESULTS, family, scene_of  # noqa: E402

from screening import fem, mesh  # noqa: E402
from screening.provenance import machine, write_json  # noqa: E402

P = 4
FINE = {"n_theta": 28, "step": 0.15, "kdr": 0.15}
LEVELS = {"n_theta": (8, 12), "step": (0.8, 0.5), "kdr": (1.0, 0.6)}


def run(s, n_theta, step, kdr):
    sc = scene_of(s, 1e-6)
    k = math.sqrt(abs(s["profile_kappa2"]))
    h = 2 * math.pi * sc.r_in / n_theta
    h_max = kdr / k if k * sc.r_out >= 0.1 else None
    m = mesh.annulus(sc.r_in, sc.r_out, min(h, sc.r_out - sc.r_in), geometry=P,
                     aspect=step / (2 * math.pi / n_theta), h_max=h_max)
    t = time.perf_counter()
    sol = fem.solve(m, P, sc.material, sc.load_function())
    dt = time.perf_counter() - t
    e = sol.errors(fem.axisymmetric_field(sc.closed_form(), sc.load)[0])["l2_rel"]
    return e, sol.ndofs, dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=10)
    args = ap.parse_args()
    rows = []
    for s in family(args.scenes, 7):
        for part, levels in LEVELS.items():
            if part == "kdr" and abs(s["kappa_r_out"]) < 0.1:
                continue
            for v in levels:
                cfg = dict(FINE, **{part: v})
                e, dofs, dt = run(s, **cfg)
                base = (2 * math.pi / v) if part == "n_theta" else v
                rows.append({"scene": s, "part": part, "value": v, "l2_rel": e,
                             "dofs": dofs, "time_s": dt, "constant": e / base**5})
                print(s["load"], f"{s['r_in'] / s['r_out']:.3f}",
                      f"{s['kappa_r_out']:+.2f}", part, v, dofs, f"{e:.2e}",
                      f"A = {e / base**5:.2e}", flush=True)
    fit = {}
    for part in LEVELS:
        c = [r["constant"] for r in rows if r["part"] == part]
        fit[part] = {"max": max(c), "median": sorted(c)[len(c) // 2]}
    print(fit)
    write_json(RESULTS / "fem_calibration.json", {"machine": machine(),
                                                  "load": list(os.getloadavg()),
                                                  "fine": FINE, "fit": fit, "rows": rows})


if __name__ == "__main__":
    main()
