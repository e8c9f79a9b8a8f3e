"""Speed against error of the 2D FEM and the radial model (issue 3 targets).

Reference scene r_in = 5, r_out = 172, d0 = 1.25, kappa = 0.023 (next to the first
resonance 0.02233) and kappa = 0.  Sweeps Q4/Q6/Q8 on the polar quadrilaterals that
``screening.scene.solve.solve`` uses for concentric scenes and P1/P2/P3 x mesh sizes on
the polar-mapped structured triangles (``order``/``h`` given), compares
the linear solvers and the gmsh (boundary-curved) meshes, times the model chosen by
``solve(tol=1e-6, model="fem2d")`` and the radial model, and runs the hard cases.

Writes ``benchmarks/results/fem.json``, ``fem.md`` and ``fem.png``.  Every timing is
the best of ``REPEAT`` runs in this process; the load average before and after is
recorded (another job may share the 2 cores: compare ratios within one run only).
Run: ``python -m benchmarks.perf.bench_fem`` (about 3 minutes).
"""

import os
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.fem_report import markdown
from screening.fem import solver as fem
from screening.fem.linsolve import SOLVERS, direct_solvers
from screening.fem.loads import axisymmetric_field, radial_load
from screening.fem import mesh
from screening.continuum.radial import solve_radial
from screening.scene.estimate import l2_difference as _l2_difference
from screening.scene.planning import size_cap as _h_max
from screening.scene.scene import Scene
from screening.scene.solve import solve
from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution

__all__ = ["sweep", "target", "quad_sweep", "solvers", "gmsh_meshes", "radial_model", "hard_cases",
           "plot", "main"]

REPEAT = 3
R_IN, R_OUT, D0 = 5.0, 172.0, 1.25
KAPPAS = {"kappa=0": 0.0, "kappa=0.023": 0.023**2}


def _best(fn, repeat=REPEAT):
    """(best wall time, last result) of ``repeat`` calls."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _structured_run(kappa2, order, n_theta, solver="auto"):
    """One sweep point: mesh (the solve() rule: aspect 2 and a kappa cap when
    screened), assembly, solve; best of REPEAT; errors against the closed form."""
    sc = Scene(R_IN, R_OUT, D0, kappa2=kappa2, tol=1e-6)
    h = 2 * np.pi * R_IN / n_theta
    screened = kappa2 != 0.0
    # the kappa cap shrinks with h so that the sweep shows the rates (solve() fixes it
    # at the 1e-6 calibration point h = 0.5)
    h_max = _h_max(sc, h, h / 0.5) if screened else None
    aspect = 2.0 if screened else 1.0
    best = None
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        m = mesh.annulus(R_IN, R_OUT, h, geometry=order, aspect=aspect, h_max=h_max)
        t1 = time.perf_counter()
        s = fem.solve(m, order, sc.material, radial_load(D0), solver=solver)
        t2 = time.perf_counter()
        row = {"mesh": t1 - t0, "assemble": s.timings["assemble"],
               "solve": s.timings["solve"], "total": t2 - t0}
        if best is None or row["total"] < best["total"]:
            best = row
    th = RadialSolution(R_IN, R_OUT, D0, kappa2)
    e = s.errors(*axisymmetric_field(th))
    return {"order": order, "n_theta": n_theta, "h": h, "h_max": h_max, "aspect": aspect,
            "elements": int(m.t.shape[1]), "dofs": s.ndofs, "solver": s.solver,
            "time_s": best, "l2_rel": e["l2_rel"], "h1_rel": e["h1_rel"]}


SWEEP = {1: (32, 64, 128, 256), 2: (16, 32, 64, 128), 3: (12, 16, 24, 32, 48, 64, 96)}


def sweep():
    rows = []
    for label, k2 in KAPPAS.items():
        for order, ns in SWEEP.items():
            prev = None
            for n in ns:
                row = _structured_run(k2, order, n)
                row["case"] = label
                if prev is not None:
                    lh = np.log(prev["h"] / row["h"])
                    row["rate_l2"] = float(np.log(prev["l2_rel"] / row["l2_rel"]) / lh)
                    row["rate_h1"] = float(np.log(prev["h1_rel"] / row["h1_rel"]) / lh)
                rows.append(row)
                prev = row
                print(label, order, n, row["dofs"], f"{row['time_s']['total']:.3f}",
                      f"{row['l2_rel']:.2e}", flush=True)
    return rows


def target():
    """What ``solve(scene, tol=1e-6, model="fem2d")`` does on the reference scene."""
    rows = []
    for label, k2 in KAPPAS.items():
        sc = Scene(R_IN, R_OUT, D0, kappa2=k2, tol=1e-6)
        best = None
        for _ in range(REPEAT):
            res = solve(sc, model="fem2d")
            t = res.time_s
            work = t["mesh"] + t["assemble"] + t["solve"]
            if best is None or work < best[0]:
                best = (work, res)
        work, res = best
        true = res.field.errors(axisymmetric_field(sc.closed_form())[0])["l2_rel"]
        fam = "Q" if res.info.get("generator") == "polar-quads" else "P"
        rows.append({"case": label, "dofs": res.dofs, "order": res.info["order"],
                     "element": f"{fam}{res.info['order']}",
                     "h": res.info.get("h"), "n_theta": res.info.get("n_theta"),
                     "step": res.info.get("step"), "h_max": res.info["h_max"],
                     "attempts": len(res.info["attempts"]), "time_s": res.time_s,
                     "mesh_assemble_solve_s": work, "error_estimate": res.error_estimate,
                     "l2_rel_true": true, "meets_1e-6": true <= 1e-6,
                     "meets_0.5s": work <= 0.5})
        print("target", label, res.dofs, f"{work:.3f}", f"{true:.2e}", flush=True)
    return rows


def quad_sweep():
    """Q_p (GLL) on the polar quadrilaterals, what ``solve`` uses for concentric
    scenes: orders x radial sizes s (cells s min(r, 1/kappa)) at n_theta = 8,
    mesh + assembly (with static condensation) + solve, best of REPEAT."""
    rows = []
    for label, k2 in KAPPAS.items():
        sc = Scene(R_IN, R_OUT, D0, kappa2=k2, tol=1e-6)
        k = np.sqrt(k2)
        exact = axisymmetric_field(sc.closed_form())
        for p in (4, 6, 8):
            for s in (1.2, 0.8, 0.5):
                h_max = s / k if k > 0 else None
                best = None
                for _ in range(REPEAT):
                    t0 = time.perf_counter()
                    m = mesh.polar_quads(R_IN, R_OUT, 8, s, h_max)
                    t1 = time.perf_counter()
                    so = fem.solve(m, p, sc.material, radial_load(D0))
                    tot = time.perf_counter() - t0
                    if best is None or tot < best[0]:
                        best = (tot, t1 - t0, so)
                tot, tm, so = best
                e = so.errors(*exact)
                rows.append({"case": label, "order": p, "step": s, "cells": int(m.t.shape[1]),
                             "dofs": so.ndofs, "mesh": tm, "assemble": so.timings["assemble"],
                             "solve": so.timings["solve"], "total": tot,
                             "l2_rel": e["l2_rel"], "h1_rel": e["h1_rel"]})
                print("quad", label, p, s, so.ndofs, f"{tot:.3f}", f"{e['l2_rel']:.2e}",
                      flush=True)
    return rows


def solvers():
    rows = []
    for n in (48, 96, 160):
        for name in SOLVERS[1:]:
            if name == "pardiso" and not direct_solvers().has_pardiso:
                continue
            if name == "superlu-colamd" and n > 96:
                continue  # minutes; the trend is clear below
            row = _structured_run(0.023**2, 3, n, solver=name)
            rows.append({"solver": name, "n_theta": n, "dofs": row["dofs"],
                         "solve_s": row["time_s"]["solve"], "l2_rel": row["l2_rel"]})
            print("solver", n, name, row["time_s"]["solve"], flush=True)
    return rows


def gmsh_meshes(tmp):
    """P3 on gmsh graded meshes (only boundary edges curved): cold and cached."""
    rows = []
    old = os.environ.get("SCREENING_MESH_CACHE")
    os.environ["SCREENING_MESH_CACHE"] = str(tmp)
    try:
        for label, k2 in KAPPAS.items():
            sc = Scene(R_IN, R_OUT, D0, kappa2=k2, tol=1e-6)
            for h in (1.0, 0.6):
                h_max = _h_max(sc, h, 1.0)
                t = time.perf_counter()
                mesh.annulus(R_IN, R_OUT, h, geometry=3, generator="gmsh", h_max=h_max)
                cold = time.perf_counter() - t
                t = time.perf_counter()
                m = mesh.annulus(R_IN, R_OUT, h, geometry=3, generator="gmsh", h_max=h_max)
                cached = time.perf_counter() - t
                s = fem.solve(m, 3, sc.material, radial_load(D0))
                e = s.errors(axisymmetric_field(sc.closed_form())[0])["l2_rel"]
                rows.append({"case": label, "h": h, "h_max": h_max,
                             "elements": int(m.t.shape[1]), "dofs": s.ndofs,
                             "mesh_cold_s": cold, "mesh_cached_s": cached,
                             "assemble_s": s.timings["assemble"],
                             "solve_s": s.timings["solve"], "l2_rel": e})
                print("gmsh", label, h, s.ndofs, f"{e:.2e}", flush=True)
    finally:
        if old is None:
            del os.environ["SCREENING_MESH_CACHE"]
        else:
            os.environ["SCREENING_MESH_CACHE"] = old
    return rows


def radial_model():
    rows = []
    for label, k2 in KAPPAS.items():
        solve_radial(R_IN, R_OUT, D0, k2)
        t, f = _best(lambda: solve_radial(R_IN, R_OUT, D0, k2, tol=1e-10), repeat=7)
        r = np.geomspace(R_IN, R_OUT, 4001)
        ref = RadialSolution(R_IN, R_OUT, D0, k2).displacement(r)
        err = float(np.max(np.abs(f.displacement(r) - ref)) / np.max(np.abs(ref)))
        rows.append({"case": label, "n": f.n, "time_s": t, "max_rel_error": err,
                     "error_estimate": f.error_estimate})
        print("radial", label, f"{t * 1e3:.2f} ms", f"{err:.2e}", flush=True)
    return rows


def hard_cases(tmp):
    k1 = resonances(R_IN, R_OUT, 1)[0]
    cases = [
        ("kappa = 1.01 kappa_1 (resonance +1%)", Scene(R_IN, R_OUT, D0, (1.01 * k1) ** 2), 1e-6),
        ("kappa = 0.99 kappa_1 (resonance -1%)", Scene(R_IN, R_OUT, D0, (0.99 * k1) ** 2), 1e-6),
        ("kappa r_out = 200 (pollution)", Scene(R_IN, R_OUT, D0, (200 / R_OUT) ** 2), 1e-3),
        ("kappa^2 < 0, q r_out = 50", Scene(R_IN, R_OUT, D0, -(50 / R_OUT) ** 2), 1e-5),
        ("thin annulus r_in/r_out = 0.95", Scene(0.95 * R_OUT, R_OUT, D0, 0.023**2), 1e-6),
        ("rotational load (kappa_T^2 = 3 kappa^2)",
         Scene(R_IN, R_OUT, D0, 0.023**2, load="rotation"), 1e-6),
        ("kappa = 1e-8 (kappa -> 0)", Scene(R_IN, R_OUT, D0, 1e-16), 1e-6),
        ("r_in/r_out = 1e-3", Scene(0.172, R_OUT, D0, 0.023**2), 1e-6),
    ]
    rows = []
    for name, sc, tol in cases:
        th = sc.closed_form()
        t_rad, rad = _best(lambda: solve(sc))
        r = np.geomspace(sc.r_in, sc.r_out, 2001)
        ref = th.displacement(r)
        rad_err = float(np.max(np.abs(rad.profile(r) - ref)) / np.max(np.abs(ref)))
        row = {"case": name, "radial": {"n": rad.dofs, "time_s": t_rad,
                                        "max_rel_error": rad_err}}
        try:
            res = solve(sc, model="fem2d", tol=tol)
            true = res.field.errors(axisymmetric_field(th, sc.load)[0])["l2_rel"]
            row["fem2d"] = {"tol": tol, "dofs": res.dofs, "time_s": res.time_s,
                            "error_estimate": res.error_estimate, "l2_rel_true": true,
                            "attempts": len(res.info["attempts"])}
        except Exception as exc:  # report, do not hide, what failed
            row["fem2d"] = {"tol": tol, "failed": f"{type(exc).__name__}: {exc}"}
        rows.append(row)
        print("hard", name, row, flush=True)
    # off-centre hole: no closed form; convergence to a fine reference
    sc = Scene(R_IN, R_OUT, D0, 0.023**2, offset=40.0, tol=1e-4)
    old = os.environ.get("SCREENING_MESH_CACHE")
    os.environ["SCREENING_MESH_CACHE"] = str(tmp)
    try:
        fine = solve(sc, h=0.5)
        hole = {"case": "off-centre hole, offset = 40, kappa = 0.023",
                "reference": {"h": 0.5, "dofs": fine.dofs}, "levels": []}
        for h in (2.0, 1.4, 1.0):
            c = solve(sc, h=h)
            true = _l2_difference(fine.field, c.field)
            hole["levels"].append({"h": h, "dofs": c.dofs, "time_s": c.time_s,
                                   "richardson_estimate": c.error_estimate,
                                   "l2_rel_vs_reference": true})
            print("hole", h, c.dofs, f"{true:.2e}", f"{c.error_estimate:.2e}", flush=True)
        auto = solve(sc)
        hole["auto_tol_1e-4"] = {"dofs": auto.dofs, "time_s": auto.time_s,
                                 "error_estimate": auto.error_estimate,
                                 "l2_rel_vs_reference": _l2_difference(fine.field,
                                                                       auto.field)}
    finally:
        if old is None:
            del os.environ["SCREENING_MESH_CACHE"]
        else:
            os.environ["SCREENING_MESH_CACHE"] = old
    rows.append(hole)
    return rows


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, label in zip(axes, KAPPAS):
        for order in SWEEP:
            rr = [r for r in rows if r["case"] == label and r["order"] == order]
            ax.loglog([r["time_s"]["total"] for r in rr], [r["l2_rel"] for r in rr], "o-",
                      label=f"P{order}")
        ax.axhline(1e-6, color="k", lw=0.5)
        ax.axvline(0.5, color="k", lw=0.5)
        ax.set_title(f"r_in=5, r_out=172, {label}")
        ax.set_xlabel("mesh + assembly + solve [s]")
        ax.grid(True, which="both", lw=0.2)
    axes[0].set_ylabel("relative L2 error of d")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    import tempfile

    # warm-up: imports, MKL and gmsh initialisation are not what we measure
    solve(Scene(R_IN, R_OUT, D0, tol=1e-3), model="fem2d")
    res = {**record.header(), "load_before": record.loadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        res["target"] = target()
        res["radial"] = radial_model()
        res["quad_sweep"] = quad_sweep()
        res["sweep"] = sweep()
        res["solvers"] = solvers()
        res["gmsh"] = gmsh_meshes(tmp)
        res["hard"] = hard_cases(tmp)
    res["load_after"] = record.loadavg()
    text = markdown(res, REPEAT)
    record.write_result("fem", res, text)
    plot(res["sweep"], record.RESULTS / "fem.png")
    print(text)
    worst = max(t["l2_rel_true"] for t in res["target"])
    return worst


if __name__ == "__main__":
    main()
