"""Off-centre scenes (issue 29): the Möbius Q_p family, graded and uniform, against the
P3 triangles.

The issue's four scenes (d0 = 1) x tol in {1e-4, 1e-6}, in this one warm process:

* ``graded``: the Möbius family's refinement loop on the graded image grid
  (:func:`screening.scene.eccentric.plan_eccentric` with its observed-order check);
* ``uniform``: the same loop on the uniform image grid (``graded=False``, the grid
  before the grading);
* ``p3``: ``solve(scene, order=3)``, the P3 triangles on the gmsh mesh that were the
  off-centre default before issue 29;
* ``auto``: ``solve(scene)``, what the package picks now.

Time is the wall time of the whole loop (every attempt and the estimate), best of
``--repeat``.  The true error is the relative L2 difference from a reference: the
graded Möbius family at tol 1e-9 (its estimate, checked >= the true error in
tests/scene/test_eccentric.py, is recorded beside it).  NGSolve is run on these scenes
by :mod:`benchmarks.perf.bench_fem_offcentre`.  The load average before and after is
recorded.  Writes ``results/fem_offcentre_scenes.json`` and ``.md``.  Run:
``python -m benchmarks.perf.bench_fem_offcentre_scenes [--repeat 1]``.
"""

import argparse
import time

from benchmarks import record
from screening.scene.eccentric import EccentricCheck, plan_eccentric
from screening.scene.observed import difference
from screening.scene.planning import refine
from screening.scene.scene import Scene
from screening.scene.solve import solve

__all__ = ["SCENES", "TOLS", "run", "markdown", "rewrite", "main"]

SCENES = {
    "r_in 5, r_out 100, offset 30, κ 0.03": dict(r_in=5.0, r_out=100.0, offset=30.0,
                                                  kappa2=0.03**2),
    "r_in 5, r_out 60, offset 50, κ 0.05": dict(r_in=5.0, r_out=60.0, offset=50.0,
                                                 kappa2=0.05**2),
    "r_in 3, r_out 80, offset 20, κ² −0.01": dict(r_in=3.0, r_out=80.0, offset=20.0,
                                                   kappa2=-0.01),
    "r_in 10, r_out 100, offset 40, elastic": dict(r_in=10.0, r_out=100.0, offset=40.0),
}
TOLS = (1e-4, 1e-6)
REF_TOL = 1e-9


def _timed(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _mobius(sc, tol, graded=True):
    return refine(plan_eccentric(sc, tol, graded), tol, EccentricCheck())


def run(repeat=1):
    """Every scene x tol x method: seconds, dofs, estimate, true error."""
    rows = []
    for name, kw in SCENES.items():
        sc = Scene(d0=1.0, **kw)
        t_ref, ref = _timed(lambda: _mobius(sc, REF_TOL), 1)
        for tol in TOLS:
            for method, fn in (("graded", lambda: _mobius(sc, tol)),
                               ("uniform", lambda: _mobius(sc, tol, False)),
                               ("p3", lambda: solve(sc, tol=tol, order=3)),
                               ("auto", lambda: solve(sc, tol=tol))):
                s, res = _timed(fn, repeat)
                field = res.solution if method in ("graded", "uniform") else res.field
                est = res.error_estimate
                rows.append({"scene": name, "tol": tol, "method": method, "seconds": s,
                             "dofs": int(field.ndofs), "estimate": est,
                             "true_l2": difference(ref.solution, field).l2,
                             "refusal": getattr(res, "refusal", None)
                             or getattr(res, "info", {}).get("refusal")})
        rows.append({"scene": name, "tol": REF_TOL, "method": "reference", "seconds": t_ref,
                     "dofs": int(ref.solution.ndofs), "estimate": ref.error_estimate,
                     "true_l2": None, "refusal": ref.refusal})
    return rows


def markdown(data):
    """The report: per scene and tol, each method's time, dofs, estimate, true error."""
    lines = ["# Off-centre scenes: Möbius Q_p (graded, uniform) against P3 triangles (issue 29)",
             "",
             f"Machine: {record.machine_line(data['machine'])}; load before "
             f"{data['loadavg_before']}, after {data['loadavg_after']}. Best of "
             f"{data['repeat']}, one warm process. True error: relative L2 against the "
             f"graded Möbius family at tol {REF_TOL:g}. NGSolve on these scenes: "
             "`fem_offcentre.md`.", ""]
    body = [(r["scene"], f"{r['tol']:g}", r["method"], f"{r['seconds']:.3f}", r["dofs"],
             f"{r['estimate']:.2e}",
             "—" if r["true_l2"] is None else f"{r['true_l2']:.2e}",
             "no" if r["refusal"] else "yes") for r in data["rows"]]
    lines += record.table(["scene", "tol", "method", "s", "dofs", "estimate", "true L2",
                           "tol met"], body)
    lines += ["", "Notes: with one repeat, the first `p3` solve of a scene and tol pays the gmsh "
              "meshing (the mesh cache is cold), and `auto` reuses that cache when it picks P3. "
              "A reference that misses its own tol (`tol met` no) is only as good as its "
              "estimate: the true errors beside it carry that much uncertainty. The issue's "
              "NGSolve times (its table, another run) are 0.033/0.105, 0.043/0.067, "
              "0.11/0.68 and 0.023/0.061 s at 1e-4/1e-6 on these four scenes; "
              "`fem_offcentre.md` re-measures them."]
    return lines


def rewrite(path=None):
    """Regenerate the markdown from the recorded JSON (no new measurement)."""
    import json

    path = record.RESULTS / "fem_offcentre_scenes.json" if path is None else path
    data = json.loads(open(path).read())
    record.write_markdown(record.RESULTS / "fem_offcentre_scenes.md", markdown(data))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    before = record.loadavg()
    rows = run(args.repeat)
    data = {**record.header(), "repeat": args.repeat, "rows": rows, **record.load_span(before)}
    record.write_result("fem_offcentre_scenes", data, markdown(data))
    print("\n".join(markdown(data)))


if __name__ == "__main__":
    main()
