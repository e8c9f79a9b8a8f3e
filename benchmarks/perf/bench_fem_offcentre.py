"""Off-centre scenes against NGSolve (issue 29, point 5): time to the true error.

Scenes: the issue's four (d0 = 1) and ``--scenes`` seeded random ones
(``tests.scene.eccentric_cases.random_scenes``, seed 31: neither the calibration
family, seed 7, nor the test family, seed 29), x tol in {1e-4, 1e-6, 1e-8}:

* ``screening``: ``solve(scene, tol=tol)`` in this warm process (what a user gets: the
  graded Möbius family, or P3 triangles where it predicts them cheaper), best of 2
  (one run when the first takes > 0.5 s); time ``time_s["total"]``, every attempt and
  the estimate; also the CPU time of the process (``cpu_s``: under a heavy load the
  wall times carry the scheduler's noise, the CPU times much less).
* NGSolve (``benchmarks/perf/ngsolve_worker.py`` in its own warm Python, default
  ``/tmp/ngvenv/bin/python`` or ``$NGSOLVE_PYTHON``): a grid of orders 3-6 x mesh
  sizes, curved to the order, static condensation, sparse Cholesky; its time is
  the *fastest grid point whose true error is <= tol* (an oracle with no estimate),
  that point re-timed once after ours; its CPU time (``cpu``) beside it.

True errors (not timed): relative L2 against one reference per scene, Q10 on the
graded Möbius grid at relative size 0.7 (the Q8 mesh planned for tol 1e-8 has s ~ 0.9,
an error ~3e-9); the reference is checked against an independent NGSolve P10
solution (``reference_check``, relative L2 at NGSolve's quadrature points).  NGSolve's fields are compared at their own degree
2p+4 quadrature points, ours at the reference's.  The solvers run interleaved scene by
scene; the load average is recorded per scene.  ``--concentric`` (2) concentric scenes
of :mod:`benchmarks.perf.bench_fem_family` (seed 15) are re-run at the end of the same
process, to compare with ``fem_family.json``.  Writes ``results/fem_offcentre.json`` and ``.md``
after every scene.  Run: ``python -m benchmarks.perf.bench_fem_offcentre [--scenes 30]``.
"""

import argparse
import math
import os
import tempfile
import time

import numpy as np

from benchmarks import record
from benchmarks.perf import bench_fem_family as family
from screening.fem import solver as fem
from screening.scene.eccentric import EccentricMesh, image_grading
from screening.scene.observed import difference
from screening.scene.scene import Scene
from screening.scene.solve import solve
from tests.scene.eccentric_cases import random_scenes

__all__ = ["ISSUE", "TOLS", "scenes", "reference", "run_ours", "run_ngsolve", "summarise",
           "markdown", "main"]

TOLS = (1e-4, 1e-6, 1e-8)
SEED = 31
NG_ORDERS = (3, 4, 5, 6)
NG_SCALES = (0.6, 0.36, 0.22, 0.13)
ISSUE = (dict(r_in=5.0, r_out=100.0, offset=30.0, kappa2=0.03**2),
         dict(r_in=5.0, r_out=60.0, offset=50.0, kappa2=0.05**2),
         dict(r_in=3.0, r_out=80.0, offset=20.0, kappa2=-0.01),
         dict(r_in=10.0, r_out=100.0, offset=40.0))


def scenes(n):
    """(label, Scene): the issue's four, then ``n`` random ones."""
    out = [(f"issue {i}", Scene(d0=1.0, **kw)) for i, kw in enumerate(ISSUE)]
    return out + [(f"seed {SEED} #{i}", sc) for i, sc in enumerate(random_scenes(n, SEED))]


def reference(sc):
    """Q10 on the graded Möbius grid at relative size 0.7 (a Solution)."""
    tt, tr = image_grading(sc, 10).totals()
    plan = EccentricMesh(sc, 10, max(6, math.ceil(tt / 0.7)), max(3, math.ceil(tr / 0.7)))
    m, _ = plan.build()
    return fem.solve(m, 10, sc.material, sc.load_function())


def run_ours(sc, tol, ref):
    """screening's best of 2 at ``tol``: times, element, dofs, estimate, true error."""
    best, cpu = None, math.inf
    for _ in range(2):
        c0 = time.process_time()
        res = solve(sc, tol=tol)
        cpu = min(cpu, time.process_time() - c0)
        if best is None or res.time_s["total"] < best.time_s["total"]:
            best = res
        if res.time_s["total"] > 0.5:
            break
    gen = best.info.get("generator")
    return {"time_s": best.time_s["total"], "cpu_s": cpu, "dofs": best.dofs,
            "element": f"{'Q' if gen == 'eccentric-quads' else 'P'}{best.info['order']}",
            "attempts": len(best.info["attempts"]), "estimate": best.error_estimate,
            "tol_met": best.tol_met, "l2_rel": difference(ref, best.field).l2,
            "max_error_estimate": best.info.get("max_error_estimate")}


def _query(sc, order, scale, dump=None):
    k = math.sqrt(max(abs(sc.kappa2), abs(sc.kappa_t2)))
    far = sc.r_out / 3 if k * sc.r_out < 0.5 else min(sc.r_out / 3, 2.5 / k)
    return dict(r_in=sc.r_in, r_out=sc.r_out, d0=sc.d0, lam=1 / 3, mu=1 / 3, gamma=sc.kappa2,
                load=sc.load, order=order, h_in=scale * sc.r_in, maxh=scale * far,
                offset=sc.offset, dump=dump, repeat=1)


def _ng_error(path, ref):
    d = np.load(path)
    u_ref = ref(np.vstack([d["x"], d["y"]])).T
    ok = np.all(np.isfinite(u_ref), axis=1)  # points a rounding error outside
    w, e = d["w"][ok], (d["u"] - u_ref)[ok]
    return float(np.sqrt(np.sum(w * np.sum(e**2, 1)) / np.sum(w * np.sum(u_ref[ok] ** 2, 1))))


def run_ngsolve(ng, sc, ref, dump):
    """The grid for one scene (an order stops at an error below 1e-8 / 3 or a run
    over 2 s), each point with its true error."""
    rows = []
    for p in NG_ORDERS:
        for s in NG_SCALES:
            out = ng(**_query(sc, p, s, dump))
            if "error" in out:
                rows.append({"order": p, "scale": s, "error": out["error"]})
                break
            out.update(order=p, scale=s, l2_rel=_ng_error(dump, ref))
            rows.append(out)
            if out["l2_rel"] < min(TOLS) / 3 or out["total"] > 2.0:
                break
    return rows


def _ng_best(ng, sc, rows, tol):
    best = family.ng_best(rows, tol)
    if best is not None:  # the winner re-timed once, right after ours
        again = ng(**_query(sc, best["order"], best["scale"]))
        if "total" in again and again["total"] < best["total"]:
            best = {**best, "total": again["total"]}
        if "cpu" in again and again["cpu"] < best["cpu"]:
            best = {**best, "cpu": again["cpu"]}
    return best


def _scene_row(ng, label, sc, dump):
    load = record.loadavg()
    t0 = time.perf_counter()
    ref = reference(sc)
    check = ng(**_query(sc, 10, 0.6, dump))
    ref_check = _ng_error(dump, ref) if "error" not in check else None
    grid = run_ngsolve(ng, sc, ref, dump)
    row = {"label": label, "scene": {"r_in": sc.r_in, "r_out": sc.r_out, "offset": sc.offset,
                                     "kappa2": sc.kappa2, "load": sc.load},
           "reference_dofs": ref.ndofs, "reference_check": ref_check, "ngsolve_grid": grid,
           "tols": {}, "load_before": load}
    for tol in TOLS:
        ours = run_ours(sc, tol, ref)
        best = _ng_best(ng, sc, grid, tol)
        ratio = ours["time_s"] / best["total"] if best is not None else None
        cpu_ratio = ours["cpu_s"] / best["cpu"] if best is not None else None
        row["tols"][str(tol)] = {"screening": ours, "ngsolve_best": best, "ratio": ratio,
                                 "cpu_ratio": cpu_ratio}
        print(label, tol, f"ours {ours['time_s']:.3f} {ours['element']} {ours['l2_rel']:.1e}",
              f"ng {best['total']:.3f} P{best['order']} {best['l2_rel']:.1e}" if best else "ng -",
              f"ratio {ratio:.2f}" if ratio else "", f"check {ref_check}", flush=True)
    row["wall_s"] = time.perf_counter() - t0
    row["load_after"] = record.loadavg()
    return row


def _concentric(ng, n):
    """n concentric scenes of bench_fem_family (seed 15) re-run here."""
    rows = []
    for s in family.family(30, 15)[:n]:
        grid = family.run_ngsolve(ng, s, min(TOLS) / 3)
        out = {"scene": s, "tols": {}}
        for tol in TOLS:
            ours, best = family.run_screening(s, tol), family.ng_best(grid, tol)
            out["tols"][str(tol)] = {
                "screening_s": ours.get("time_s", {}).get("total"), "element": ours.get("element"),
                "l2_rel": ours.get("l2_rel"), "ngsolve_s": best["total"] if best else None,
                "ratio": ours["time_s"]["total"] / best["total"] if best and "time_s" in ours
                else None}
        rows.append(out)
    return rows


def summarise(rows):
    out = {}
    for tol in map(str, TOLS):
        cells = [r["tols"][tol] for r in rows if tol in r["tols"]]
        ratios = [c["ratio"] for c in cells if c["ratio"] is not None]
        cpu = [c["cpu_ratio"] for c in cells if c.get("cpu_ratio") is not None]
        ours = [c["screening"] for c in cells]
        out[tol] = {"scenes": len(cells), "error_le_tol": sum(o["l2_rel"] <= float(tol) for o in ours),
                    "tol_met": sum(o["tol_met"] for o in ours),
                    "estimate_ge_true": sum(o["estimate"] >= o["l2_rel"] for o in ours),
                    "ngsolve_reached": len(ratios),
                    "ratio_median": float(np.median(ratios)) if ratios else None,
                    "ratio_worst": float(np.max(ratios)) if ratios else None,
                    "ratio_best": float(np.min(ratios)) if ratios else None,
                    "ratio_le_1": sum(r <= 1 for r in ratios),
                    "cpu_ratio_median": float(np.median(cpu)) if cpu else None,
                    "cpu_ratio_worst": float(np.max(cpu)) if cpu else None,
                    "cpu_ratio_le_1": sum(r <= 1 for r in cpu)}
    return out


def markdown(d):
    from benchmarks.perf.fem_offcentre_report import lines

    return lines(d)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=30)
    ap.add_argument("--concentric", type=int, default=2)
    ap.add_argument("--start", type=int, default=0,
                    help="first scene (index into the issue's four + the random ones): a "
                         "second process can take the tail, see fem_offcentre_report.merge")
    ap.add_argument("--only", type=int, nargs="+",
                    help="run only these scenes (indices as --start), e.g. to rerun the "
                         "scenes whose pick changed")
    ap.add_argument("--out", default="fem_offcentre")
    ap.add_argument("--ngsolve-python",
                    default=os.environ.get("NGSOLVE_PYTHON", "/tmp/ngvenv/bin/python"))
    args = ap.parse_args(argv)
    before = record.loadavg()
    ng = family.NGSolve(args.ngsolve_python)
    dump = os.path.join(tempfile.mkdtemp(prefix="ngdump"), "field.npz")
    warm = Scene(4.0, 50.0, 1.0, offset=10.0, kappa2=1e-3)  # imports, JIT, MKL, both sides
    for tol in TOLS:
        solve(warm, tol=tol)
    ng(**_query(warm, 4, 0.6, dump))
    data = {**record.header(), "seed": SEED, "tols": TOLS,
            "ngsolve_grid": {"orders": NG_ORDERS, "scales": NG_SCALES}, "rows": []}
    todo = scenes(args.scenes)
    todo = [todo[i] for i in args.only] if args.only else todo[args.start:]
    for label, sc in todo:
        data["rows"].append(_scene_row(ng, label, sc, dump))
        data["summary"] = summarise(data["rows"])
        data.update(record.load_span(before))
        record.write_result(args.out, data, markdown(data))
    # the concentric rows last, in the same process and run
    data["concentric"] = _concentric(ng, args.concentric)
    data.update(record.load_span(before))
    record.write_result(args.out, data, markdown(data))
    ng.p.stdin.close()


if __name__ == "__main__":
    main()
