"""fem2d against NGSolve on a family of random annulus scenes (issue 15 targets).

Scenes (seeded): r_out = 172, r_in/r_out log-uniform in [0.01, 0.5], kappa r_out
uniform in [0, 12] with a random sign of kappa^2 (kappa^2 < 0: the I1/K1 response),
radial or rotational load (lam = mu = 1/3, so kappa_T^2 = 3 kappa_L^2; the profile's
kappa is the one drawn), at least 1 % away from every resonance.  For every scene
and tol in {1e-4, 1e-6, 1e-8}:

* ``screening``: ``solve(scene, tol=tol, model="fem2d")`` in this (warm) process,
  best of ``REPEAT``; the time is ``time_s["total"]``: every attempt of the
  refinement loop and the error estimate, i.e. all the user waits for.  The
  achieved error is recomputed against the closed form afterwards (not timed).
* NGSolve (``benchmarks/perf/ngsolve_worker.py`` in a separate warm Python that has
  NGSolve, default ``/tmp/ngvenv/bin/python``, or ``$NGSOLVE_PYTHON``): a grid of
  orders 3-6 and mesh sizes; its time to ``tol`` is the *fastest grid point whose
  true error is <= tol*, i.e. an oracle that knows the error and pays for no
  estimate -- the most favourable reading for NGSolve.

Both run interleaved scene by scene, so a load change affects both; the load
average before and after is recorded.  Writes ``results/fem_family.json`` and
``fem_family.md``.  Run: ``python -m benchmarks.perf.bench_fem_family [--scenes 30]``.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

from benchmarks import record
from screening.fem import loads as fem
from screening.scene.scene import Scene
from screening.scene.solve import solve
from screening.continuum.resonances import resonances

R_OUT, D0 = 172.0, 1.0
TOLS = (1e-4, 1e-6, 1e-8)
REPEAT = 2
NG_ORDERS = (3, 4, 5, 6)
NG_SCALES = (1.2, 0.8, 0.5, 0.3, 0.18, 0.11, 0.07)

__all__ = ["family", "scene_of", "true_error", "run_screening", "NGSolve", "run_ngsolve", "ng_best",
           "summarise", "markdown", "main"]


def family(n, seed):
    """n random scenes (dicts) as the module docstring says."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        ratio = math.exp(rng.uniform(math.log(0.01), math.log(0.5)))
        r_in = ratio * R_OUT
        kr = rng.uniform(0.0, 12.0)
        sign = 1.0 if rng.random() < 0.5 else -1.0
        load = "radial" if rng.random() < 0.5 else "rotation"
        k2 = sign * (kr / R_OUT) ** 2
        if k2 > 0:
            k = math.sqrt(k2)
            res = resonances(r_in, R_OUT, 8)
            if np.min(np.abs(k / res - 1.0)) < 0.01:
                continue
        out.append({"r_in": r_in, "r_out": R_OUT, "d0": D0, "profile_kappa2": k2,
                    "kappa_r_out": math.copysign(kr, k2), "load": load})
    return out


def scene_of(s, tol):
    # lam = mu = 1/3: kappa_T^2 = 3 kappa_L^2; the drawn kappa is the profile's
    k2l = s["profile_kappa2"] / 3 if s["load"] == "rotation" else s["profile_kappa2"]
    return Scene(s["r_in"], s["r_out"], s["d0"], kappa2=k2l, load=s["load"], tol=tol)


def true_error(res):
    sc = res.scene
    return res.field.errors(fem.axisymmetric_field(sc.closed_form(), sc.load)[0])["l2_rel"]


def run_screening(s, tol):
    best = None
    for _ in range(REPEAT):
        try:
            res = solve(scene_of(s, tol), model="fem2d")
        except Exception as exc:  # a refusal (tol out of reach) is a result
            return {"error": f"{type(exc).__name__}: {exc}"}
        if best is None or res.time_s["total"] < best.time_s["total"]:
            best = res
    fam = "Q" if best.info.get("generator") == "polar-quads" else "P"
    return {"time_s": best.time_s, "dofs": best.dofs, "order": best.info["order"],
            "element": f"{fam}{best.info['order']}",
            "attempts": len(best.info["attempts"]), "estimate": best.error_estimate,
            "l2_rel": true_error(best)}


class NGSolve:
    def __init__(self, python):
        # the worker imports screening.continuum.theory from this checkout
        self.p = subprocess.Popen([python, "-m", "benchmarks.perf.ngsolve_worker"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                  env=record.child_env(OMP_NUM_THREADS="1"))

    def __call__(self, **q):
        self.p.stdin.write(json.dumps(q) + "\n")
        self.p.stdin.flush()
        return json.loads(self.p.stdout.readline())


def run_ngsolve(ng, s, finest):
    """Grid of (order, size) for one scene; stops refining an order once its error
    is below ``finest`` or a run takes more than 4 s."""
    rows = []
    for p in NG_ORDERS:
        for sc in NG_SCALES:
            out = ng(**_query(s, p, sc))
            if "error" in out:
                rows.append({"order": p, "scale": sc, "error": out["error"]})
                break
            out.update(order=p, scale=sc)
            rows.append(out)
            if out["l2_rel"] < finest or out["total"] > 4.0:
                break
    return rows


def ng_best(rows, tol):
    ok = [r for r in rows if "l2_rel" in r and r["l2_rel"] <= tol]
    return min(ok, key=lambda r: r["total"]) if ok else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--out", default="fem_family")
    ap.add_argument("--ngsolve-python",
                    default=os.environ.get("NGSOLVE_PYTHON", "/tmp/ngvenv/bin/python"))
    args = ap.parse_args()
    load0 = record.loadavg()
    ng = NGSolve(args.ngsolve_python)
    # warm both sides (imports, JIT, PARDISO/MKL discovery)
    warm = family(1, 999)[0]
    run_screening(warm, 1e-4)
    run_ngsolve(ng, warm, 1e-4)
    scenes = family(args.scenes, args.seed)
    rows = []
    for i, s in enumerate(scenes):
        t0 = time.perf_counter()
        ngrows = run_ngsolve(ng, s, min(TOLS) / 3)
        row = {"scene": s, "ngsolve_grid": ngrows, "tols": {}}
        for tol in TOLS:
            ours = run_screening(s, tol)
            best = ng_best(ngrows, tol)
            # the winning NGSolve configuration timed once more, right after ours
            if best is not None:
                again = ng(**_query(s, best["order"], best["scale"]))
                if "total" in again and again["total"] < best["total"]:
                    best = {**best, **{k: again[k] for k in ("mesh", "assemble",
                                                             "solve", "total")}}
            ratio = (ours["time_s"]["total"] / best["total"]
                     if best is not None and "time_s" in ours else None)
            row["tols"][str(tol)] = {"screening": ours, "ngsolve_best": best,
                                     "ratio": ratio}
            print(i, s["load"], f"r_in/r_out={s['r_in'] / R_OUT:.3f}",
                  f"kr={s['kappa_r_out']:+.2f}", tol,
                  "ours", f"{ours.get('time_s', {}).get('total', float('nan')):.3f}",
                  f"{ours.get('l2_rel', float('nan')):.1e}",
                  "ng", f"{best['total']:.3f}" if best else None,
                  f"ratio {ratio:.2f}" if ratio else ours.get("error", ""), flush=True)
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
    ng.p.stdin.close()
    summary = summarise(rows)
    data = {**record.header(), "load_before": load0,
            "load_after": record.loadavg(), "seed": args.seed, "repeat": REPEAT,
            "ngsolve_grid": {"orders": NG_ORDERS, "scales": NG_SCALES},
            "summary": summary, "rows": rows}
    record.write_result(args.out, data, markdown(data))


def _query(s, order, scale):
    """NGSolve request: the scene with lam = mu = 1/3, element order, and sizes
    scale * r_in at the hole and scale * min(r_out/3, 2.5/kappa) elsewhere."""
    k = math.sqrt(abs(s["profile_kappa2"]))
    lam = mu = 1.0 / 3.0
    gamma = s["profile_kappa2"] * (mu if s["load"] == "rotation" else lam + 2 * mu)
    far = R_OUT / 3 if k * R_OUT < 0.5 else min(R_OUT / 3, 2.5 / k)
    return dict(r_in=s["r_in"], r_out=s["r_out"], d0=s["d0"], lam=lam, mu=mu,
                gamma=gamma, load=s["load"], order=order, h_in=scale * s["r_in"],
                maxh=scale * far, repeat=1)


def summarise(rows):
    out = {}
    for tol in TOLS:
        t = str(tol)
        cells = [r["tols"][t] for r in rows]
        ratios = [c["ratio"] for c in cells if c["ratio"] is not None]
        met = [c["screening"].get("l2_rel", math.inf) <= tol for c in cells]
        att = [c["screening"].get("attempts") for c in cells if "attempts" in c["screening"]]
        out[t] = {"scenes": len(cells), "error_met": int(sum(met)),
                  "refused": sum("error" in c["screening"] for c in cells),
                  "ngsolve_reached": sum(c["ngsolve_best"] is not None for c in cells),
                  "ratio_median": float(np.median(ratios)) if ratios else None,
                  "ratio_worst": float(np.max(ratios)) if ratios else None,
                  "ratio_le_1": int(sum(r <= 1 for r in ratios)),
                  "attempts": {str(a): att.count(a) for a in sorted(set(att))}}
    return out


def markdown(d):
    L = ["# fem2d against NGSolve on random annulus scenes", "",
         f"Machine: {record.machine_line(d['machine'])}; load average before {d['load_before']}, after "
         f"{d['load_after']} (two other developers' jobs share the 2 cores: compare the "
         "ratios, measured interleaved scene by scene). Seed "
         f"{d['seed']}; screening best of {d['repeat']}; NGSolve: fastest point of the "
         f"grid orders {d['ngsolve_grid']['orders']} x sizes "
         f"{d['ngsolve_grid']['scales']} (x r_in at the hole, x min(r_out/3, 2.5/kappa) "
         "elsewhere) whose *true* error meets tol, its time re-measured once -- an "
         "oracle choice with no error estimate, the most favourable reading for "
         "NGSolve. screening's time is `time_s['total']`: every attempt and the "
         "estimate.", "",
         "| tol | scenes | screening error <= tol | refused | NGSolve reached | "
         "ratio median | ratio worst | ratio <= 1 | attempts (count) |",
         "|---|---|---|---|---|---|---|---|---|"]
    for t, s in d["summary"].items():
        fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        L.append(f"| {t} | {s['scenes']} | {s['error_met']} | {s['refused']} | "
                 f"{s['ngsolve_reached']} | {fmt(s['ratio_median'])} | "
                 f"{fmt(s['ratio_worst'])} | {s['ratio_le_1']} | {s['attempts']} |")
    L += ["", "## Per scene", "",
          "| # | load | r_in/r_out | kappa r_out | tol | screening [s] | order | dofs | "
          "attempts | error | NGSolve best [s] | NGSolve order | NGSolve error | ratio |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(d["rows"]):
        s = r["scene"]
        for t, c in r["tols"].items():
            o, b = c["screening"], c["ngsolve_best"]
            if "error" in o:
                ours = f"refused ({o['error'][:60]}) | | | | "
            else:
                ours = (f"{o['time_s']['total']:.3f} | {o.get('element', 'P%d' % o['order'])} | {o['dofs']} "
                        f"| {o['attempts']} | {o['l2_rel']:.1e}")
            ngs = (f"{b['total']:.3f} | P{b['order']} | {b['l2_rel']:.1e}" if b else
                   "not reached | | ")
            ratio = "-" if c["ratio"] is None else f"{c['ratio']:.2f}"
            L.append(f"| {i} | {s['load']} | {s['r_in'] / s['r_out']:.3f} | "
                     f"{s['kappa_r_out']:+.2f} | {t} | {ours} | {ngs} | {ratio} |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    sys.exit(main())
