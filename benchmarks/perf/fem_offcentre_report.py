"""The markdown report of :mod:`benchmarks.perf.bench_fem_offcentre` (from its JSON:
``python -m benchmarks.perf.fem_offcentre_report`` regenerates it;
``... fem_offcentre_report NAME ...`` merges runs into it, later ones replacing the
rows of scenes they rerun)."""

import json

from benchmarks import record

__all__ = ["lines", "main"]


def _f(v, fmt):
    return "-" if v is None else format(v, fmt)


def lines(d):
    """The report: summary per tol, the concentric rows, one row per scene and tol."""
    L = ["# Off-centre scenes against NGSolve (issue 29)", "",
         f"Machine: {record.machine_line(d['machine'])}; load averages per run below "
         "and per scene in the JSON (other jobs share the 2 cores: compare the ratios, "
         "measured interleaved scene by "
         f"scene). Scenes: the issue's four, then random ones (seed {d['seed']}). screening: "
         "`solve(scene, tol=tol)`, best of 2, every attempt and the estimate. NGSolve: "
         f"fastest point of the grid orders {d['ngsolve_grid']['orders']} x sizes "
         f"{d['ngsolve_grid']['scales']} (x r_in at the hole, x min(r_out/3, 2.5/kappa) "
         "elsewhere) whose *true* error meets tol, re-timed once (an oracle with no "
         "estimate). True errors: relative L2 against Q10 on the graded Möbius grid, "
         "itself checked against NGSolve P10 (`ref check`).", "",
         "Ratios are screening / NGSolve: wall time (what a user waits for) and, beside it, "
         "process CPU time (less sensitive to the load).", ""]
    runs = d.get("runs") or [{"scenes": [r["label"] for r in d["rows"]],
                              "loadavg_before": d.get("loadavg_before"),
                              "loadavg_after": d.get("loadavg_after")}]
    for k, run in enumerate(runs):
        span = " to ".join(run["scenes"][:1] + run["scenes"][-1:]) or "no off-centre scene"
        L.append(f"Run {k + 1}: {len(run['scenes'])} scenes ({span}), load "
                 f"before {run.get('loadavg_before')}, after {run.get('loadavg_after')}.")
    L += ["",
         "| tol | scenes | error <= tol | tol_met | estimate >= true | NGSolve reached | "
         "wall ratio median | best | worst | <= 1 | CPU ratio median | worst | <= 1 |",
         "|" + "---|" * 13]
    for t, s in d.get("summary", {}).items():
        L.append(f"| {t} | {s['scenes']} | {s['error_le_tol']} | {s['tol_met']} | "
                 f"{s['estimate_ge_true']} | {s['ngsolve_reached']} | "
                 f"{_f(s['ratio_median'], '.2f')} | {_f(s['ratio_best'], '.2f')} | "
                 f"{_f(s['ratio_worst'], '.2f')} | {s['ratio_le_1']} | "
                 f"{_f(s.get('cpu_ratio_median'), '.2f')} | {_f(s.get('cpu_ratio_worst'), '.2f')} "
                 f"| {s.get('cpu_ratio_le_1', '-')} |")
    L += ["", "## Concentric scenes (bench_fem_family, seed 15), same run", "",
          "| # | tol | screening [s] | element | error | NGSolve [s] | ratio |",
          "|---|---|---|---|---|---|---|"]
    for i, r in enumerate(d.get("concentric", [])):
        for t, c in r["tols"].items():
            L.append(f"| {i} | {t} | {_f(c['screening_s'], '.3f')} | {c['element']} | "
                     f"{_f(c['l2_rel'], '.1e')} | {_f(c['ngsolve_s'], '.3f')} | "
                     f"{_f(c['ratio'], '.2f')} |")
    L += ["", "## Per scene", "",
          "| scene | r_in | r_out | offset | κ² | load | tol | screening [s] | element | dofs | "
          "estimate | true L2 | NGSolve [s] | NGSolve order | NGSolve error | ratio | CPU ratio "
          "| ref check |",
          "|" + "---|" * 18]
    for r in d["rows"]:
        s = r["scene"]
        for t, c in r["tols"].items():
            o, b = c["screening"], c["ngsolve_best"]
            ngs = (f"{b['total']:.3f} | P{b['order']} | {b['l2_rel']:.1e}" if b
                   else "not reached | | ")
            L.append(f"| {r['label']} | {s['r_in']:.2f} | {s['r_out']:.1f} | {s['offset']:.1f} | "
                     f"{s['kappa2']:.2e} | {s['load']} | {t} | {o['time_s']:.3f} | "
                     f"{o['element']} | {o['dofs']} | {o['estimate']:.1e} | {o['l2_rel']:.1e} | "
                     f"{ngs} | {_f(c['ratio'], '.2f')} | {_f(c.get('cpu_ratio'), '.2f')} | "
                     f"{_f(r['reference_check'], '.1e')} |")
    return L


def _position(label):
    """Index of a scene label in :func:`benchmarks.perf.bench_fem_offcentre.scenes`
    (the issue's four first, then the random ones)."""
    kind, _, rest = label.partition(" ")
    return int(rest) if kind == "issue" else 4 + int(rest.rsplit("#", 1)[1])


def merge(records):
    """One record of several runs of the benchmark (``--start`` splits, ``--only``
    reruns): every scene row of each in turn, a later run's row replacing an earlier
    one of the same scene (a rerun), in scene order; the concentric rows of all; each
    run's loads and the scenes it still contributes (a record that is itself a merge
    contributes its own runs); the summary recomputed."""
    from benchmarks.perf.bench_fem_offcentre import summarise

    rows, runs = {}, []
    for d in records:
        labels = [r["label"] for r in d["rows"]]
        for run in runs:  # rows this record reruns no longer come from earlier runs
            run["scenes"] = [x for x in run["scenes"] if x not in labels]
        rows.update({r["label"]: r for r in d["rows"]})
        runs += [dict(run) for run in d.get("runs") or []] or [
            {k: d.get(k) for k in ("loadavg_before", "loadavg_after")} | {"scenes": labels}]
    ordered = sorted(rows.values(), key=lambda r: _position(r["label"]))
    return {**records[0], "rows": ordered, "summary": summarise(ordered),
            "concentric": [c for d in records for c in d.get("concentric", [])],
            "runs": runs}


def main(argv=None):
    """Regenerate the markdown from ``fem_offcentre.json``; with names, merge those
    records (:func:`merge`) into it first."""
    import sys

    names = (sys.argv[1:] if argv is None else argv) or []
    if names:
        data = merge([json.loads((record.RESULTS / f"{n}.json").read_text()) for n in names])
        record.write_result("fem_offcentre", data, lines(data))
        return
    path = record.RESULTS / "fem_offcentre.json"
    record.write_markdown(record.RESULTS / "fem_offcentre.md", lines(json.loads(path.read_text())))


if __name__ == "__main__":
    main()
