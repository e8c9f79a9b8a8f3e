"""Curved P_p triangles (exact blending, p = 2-6) against the graded Möbius Q_p family on
off-centre scenes (issue 29): time to a given *true* error.

Scenes: the issue's four and the first ``--scenes`` random ones of
:func:`benchmarks.perf.bench_fem_offcentre.scenes` (seed 31), x tol in {1e-4, 1e-6,
1e-8}.  Both families as an oracle grid in this one warm process, interleaved scene by
scene (one solve per point, no error estimate: the best a family can do at that tol):

* ``triangles``: P_p on geometry p, ``p`` in :data:`TRI_ORDERS` (P2 is never close at
  these tols), on the graded gmsh
  mesh of :func:`screening.scene.planning.triangle_mesh` at inner sizes
  :data:`TRI_SCALES` x r_in (1/κ cap scaled with h); time = mesh (gmsh generation
  into a fresh cache for the first order at each h, the cached copy for the others,
  and the blending) + assembly + solve, and ``solve_s`` without the mesh;
* ``mobius``: Q_p, ``p`` in :data:`Q_ORDERS`, on the graded Möbius grid at relative
  sizes :data:`Q_SIZES` (:class:`screening.scene.eccentric.EccentricMesh`); time =
  grid + assembly + solve.

An order stops at an error below 1e-8/3, a point over :data:`MAX_S` seconds or a mesh
over :data:`MAX_DOFS` dofs.  True errors: relative L2 against the Q10 reference of
:func:`benchmarks.perf.bench_fem_offcentre.reference`.  Beside the oracles,
``solve(scene, tol)`` (the package's pick, with its estimate) is timed once.  The load
average is recorded per scene.  Writes ``results/fem_triangles.json`` and ``.md`` after
every scene.  Run: ``python -m benchmarks.perf.bench_fem_triangles [--scenes 4]``.
"""

import argparse
import math
import os
import tempfile
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.bench_fem_offcentre import TOLS, reference, scenes
from screening.fem import solver as fem
from screening.scene.eccentric import EccentricMesh, image_grading
from screening.scene.observed import difference
from screening.scene.planning import TriangleMesh, triangle_mesh
from screening.scene.solve import solve

__all__ = ["TRI_ORDERS", "TRI_SCALES", "Q_ORDERS", "Q_SIZES", "run_scene", "summarise",
           "lines", "main"]

TRI_ORDERS = (3, 4, 5, 6)
TRI_SCALES = (0.7, 0.5, 0.35, 0.25, 0.18, 0.13)
Q_ORDERS = (4, 6, 8)
Q_SIZES = (1.6, 1.2, 0.9, 0.7, 0.5, 0.36)
MAX_S = 8.0
MAX_DOFS = 600_000


def _tri_point(sc, p, scale, ref):
    h = scale * sc.r_in
    plan = TriangleMesh(sc, p, h, scale / 0.35)
    if plan.dofs() > MAX_DOFS:
        return None
    t0 = time.perf_counter()
    m, _ = triangle_mesh(sc, p, h, scale / 0.35)
    t1 = time.perf_counter()
    s = fem.solve(m, p, sc.material, sc.load_function())
    t2 = time.perf_counter()
    return {"order": p, "scale": scale, "dofs": s.ndofs, "total": t2 - t0,
            "solve_s": t2 - t1, "l2_rel": difference(ref, s).l2}


def _q_point(sc, p, size, ref):
    tt, tr = image_grading(sc, p).totals()
    plan = EccentricMesh(sc, p, max(6, math.ceil(tt / size)), max(3, math.ceil(tr / size)))
    if plan.dofs() > MAX_DOFS:
        return None
    t0 = time.perf_counter()
    m, _ = plan.build()
    t1 = time.perf_counter()
    s = fem.solve(m, p, sc.material, sc.load_function())
    t2 = time.perf_counter()
    return {"order": p, "size": size, "dofs": s.ndofs, "total": t2 - t0,
            "solve_s": t2 - t1, "l2_rel": difference(ref, s).l2}


def _grid(point, sc, orders, sizes, ref):
    rows = []
    for p in orders:
        for s in sizes:
            r = point(sc, p, s, ref)
            if r is None:
                break
            rows.append(r)
            if r["l2_rel"] < min(TOLS) / 3 or r["total"] > MAX_S:
                break
    return rows


def _best(rows, tol):
    ok = [r for r in rows if r["l2_rel"] <= tol]
    return min(ok, key=lambda r: r["total"]) if ok else None


def run_scene(label, sc):
    """One scene: both grids, the package's pick, the best of each family per tol."""
    load = record.loadavg()
    ref = reference(sc)
    tri = _grid(_tri_point, sc, TRI_ORDERS, TRI_SCALES, ref)
    mob = _grid(_q_point, sc, Q_ORDERS, Q_SIZES, ref)
    row = {"label": label, "scene": {"r_in": sc.r_in, "r_out": sc.r_out, "offset": sc.offset,
                                     "kappa2": sc.kappa2, "load": sc.load},
           "triangles": tri, "mobius": mob, "tols": {}, "load_before": load}
    for tol in TOLS:
        t0 = time.perf_counter()
        res = solve(sc, tol=tol)
        auto = {"time_s": time.perf_counter() - t0, "element": res.info["element"],
                "l2_rel": difference(ref, res.field).l2, "estimate": res.error_estimate}
        bt, bq = _best(tri, tol), _best(mob, tol)
        row["tols"][str(tol)] = {"triangles": bt, "mobius": bq, "auto": auto,
                                 "ratio": bt["total"] / bq["total"] if bt and bq else None}
        print(label, tol, "tri", bt and (bt["order"], round(bt["total"], 3)), "mob",
              bq and (bq["order"], round(bq["total"], 3)), flush=True)
    row["load_after"] = record.loadavg()
    return row


def summarise(rows):
    out = {}
    for tol in map(str, TOLS):
        cells = [r["tols"][tol] for r in rows]
        ratios = [c["ratio"] for c in cells if c["ratio"] is not None]
        out[tol] = {"scenes": len(cells),
                    "triangles_reached": sum(c["triangles"] is not None for c in cells),
                    "mobius_reached": sum(c["mobius"] is not None for c in cells),
                    "ratio_median": float(np.median(ratios)) if ratios else None,
                    "ratio_best": float(np.min(ratios)) if ratios else None,
                    "triangles_win": sum(r < 1 for r in ratios)}
    return out


def _cell(b, key):
    return "not reached | | |" if b is None else \
        f"{b['total']:.3f} | {key}{b['order']} | {b['dofs']} | {b['l2_rel']:.1e}"


def lines(d):
    L = ["# Curved P_p triangles against the graded Möbius Q_p family (issue 29)", "",
         f"Machine: {record.machine_line(d['machine'])}; load average before "
         f"{d.get('loadavg_before')}, after {d.get('loadavg_after')} (per scene in the "
         "JSON; other jobs share the 2 cores). Oracle grids, one solve per point, no "
         f"estimate: triangles P{TRI_ORDERS} on the graded gmsh mesh at h = "
         f"{TRI_SCALES} x r_in (time includes the mesh: gmsh generation for the first "
         "order at each h, the cache's copy for the others, and the blending; "
         f"`solve_s` without it in the JSON), Möbius Q{Q_ORDERS} on "
         f"the graded image grid at relative sizes {Q_SIZES}. Time = the fastest point "
         "whose true error (relative L2 against the Q10 reference) is <= tol. "
         "`auto`: `solve(scene, tol)` with its estimate, once.", "",
         "| tol | scenes | triangles reached | Möbius reached | ratio tri/Möbius median | "
         "best | triangles faster |", "|" + "---|" * 7]
    for t, s in d.get("summary", {}).items():
        med = "-" if s["ratio_median"] is None else f"{s['ratio_median']:.2f}"
        best = "-" if s["ratio_best"] is None else f"{s['ratio_best']:.2f}"
        L.append(f"| {t} | {s['scenes']} | {s['triangles_reached']} | {s['mobius_reached']} "
                 f"| {med} | {best} | {s['triangles_win']} |")
    L += ["", "| scene | r_in | r_out | offset | κ² | load | tol | triangles [s] | P | dofs "
          "| error | Möbius [s] | Q | dofs | error | ratio | auto [s] | auto error |",
          "|" + "---|" * 18]
    for r in d["rows"]:
        s = r["scene"]
        for t, c in r["tols"].items():
            ratio = "-" if c["ratio"] is None else f"{c['ratio']:.2f}"
            a = c["auto"]
            L.append(f"| {r['label']} | {s['r_in']:.2f} | {s['r_out']:.1f} | "
                     f"{s['offset']:.1f} | {s['kappa2']:.2e} | {s['load']} | {t} | "
                     f"{_cell(c['triangles'], 'P')} | {_cell(c['mobius'], 'Q')} | {ratio} | "
                     f"{a['time_s']:.3f} | {a['l2_rel']:.1e} |")
    return L


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--out", default="fem_triangles")
    args = ap.parse_args(argv)
    os.environ["SCREENING_MESH_CACHE"] = tempfile.mkdtemp(prefix="tri-bench")
    before = record.loadavg()
    warm = scenes(0)[0][1]
    for p in (3, 6):
        fem.solve(triangle_mesh(warm, p, 2.0, 1.0)[0], p, warm.material, warm.load_function())
    solve(warm, tol=1e-4)
    data = {**record.header(), "tols": TOLS, "tri_orders": TRI_ORDERS,
            "tri_scales": TRI_SCALES, "q_orders": Q_ORDERS, "q_sizes": Q_SIZES, "rows": []}
    for label, sc in scenes(args.scenes):
        data["rows"].append(run_scene(label, sc))
        data["summary"] = summarise(data["rows"])
        data.update(record.load_span(before))
        record.write_result(args.out, data, lines(data))


if __name__ == "__main__":
    main()
