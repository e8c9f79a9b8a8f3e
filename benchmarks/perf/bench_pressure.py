"""The pressure-controlled minimisation (``prepare="pressure"``) against the staged
pressure search (``prepare="search"``, the default), packings of the same seeds made in
the same process, alternating.

``python -m benchmarks.perf.bench_pressure scaling --n 2000 5000 --pressure 0.4 20 --seeds 1 2``
records force evaluations and wall time per packing (and the load average beside each)
and fits the exponent of evaluations against N per pressure and preparation;
``ensemble --n 5000 --pressure 20 --seeds 1 ... 10`` compares φ, Z and the rattler
fraction of the two preparations with Welch's two-sample t-test;
``response --n 5000 --pressure 0.4 20 --seeds 1 ... 10`` packs, inflates (one step, 25 %)
and analyses every seed with both preparations and compares the inflation response
(:mod:`benchmarks.perf.pressure_response`), written beside the ensemble's packing
statistics.  Every packing's row is
appended to a JSON-lines file in the work folder as soon as it is made (a killed run
keeps what it measured, a rerun skips it); the report is written from all rows:
``benchmarks/results/particles_pressure_<mode>.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time

import numpy as np

from benchmarks import record
from benchmarks.perf import pressure_response as response
from benchmarks.perf.particles_work import WORK, log
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams

__all__ = ["main", "measure", "report"]

PREPARES = response.PREPARES


def _rows_path(mode: str):
    return WORK / f"pressure_{mode}_rows.jsonl"


def _rows(mode: str) -> list[dict]:
    path = _rows_path(mode)
    return [json.loads(line) for line in path.read_text().splitlines() if line] if path.exists() else []


def measure(mode: str, ns, pressures, seeds) -> None:
    """Pack every (N, P, seed) with both preparations, appending a row per packing."""
    WORK.mkdir(parents=True, exist_ok=True)
    for n, p, seed, prep in response.pending(ns, pressures, seeds, _rows(mode)):
        out = WORK / f"pressure_{mode}_{prep}_n{n}_p{p}_s{seed}"
        shutil.rmtree(out, ignore_errors=True)
        before = record.loadavg()
        t0 = time.perf_counter()
        r = pack(PackParams(n=n, pressure=p, seed=seed, prepare=prep), out, progress=None)
        row = {"n": n, "target_pressure": p, "seed": seed, "prepare": prep, "method": r["method"],
               "force_evaluations": r["force_evaluations"], "wall_time_s": time.perf_counter() - t0,
               "pressure": r["pressure"], "fmax": r["fmax"], "phi": r["phi"], "z": r["z"],
               "rattler_fraction": r["n_rattlers"] / n, "stages": r["stages"],
               **record.load_span(before)}
        log(f"{mode} {row}")
        with open(_rows_path(mode), "a") as fh:
            fh.write(json.dumps(row) + "\n")
        shutil.rmtree(out, ignore_errors=True)


def _fit_exponent(ns, evals) -> float | None:
    if len(set(ns)) < 2:
        return None
    return float(np.polyfit(np.log(ns), np.log(evals), 1)[0])


def _scaling_lines(rows) -> tuple[list[str], dict]:
    cells, fits = [], {}
    for p in sorted({r["target_pressure"] for r in rows}):
        for prep in PREPARES:
            sel = [r for r in rows if r["target_pressure"] == p and r["prepare"] == prep]
            for r in sorted(sel, key=lambda r: (r["n"], r["seed"])):
                cells.append([f"{p:g}", prep, r["n"], r["seed"], r["force_evaluations"], f"{r['wall_time_s']:.1f}",
                              f"{r['pressure']:.5g}", f"{r['loadavg_before'][0]:.1f}-{r['loadavg_after'][0]:.1f}"])
            fits[f"{p:g}/{prep}"] = _fit_exponent([r["n"] for r in sel], [r["force_evaluations"] for r in sel])
    lines = record.table(["P", "prepare", "N", "seed", "evaluations", "wall s", "P reached", "load"], cells)
    lines += ["", ("Fitted exponent of evaluations against N (least squares in log-log, all seeds), "
                   "beside the sqrt(N) floor (0.5):"), ""]
    lines += record.table(["P / prepare", "exponent"],
                          [[k, "n/a" if v is None else f"{v:.2f}"] for k, v in fits.items()])
    return lines, fits


def _all_sizes(rows) -> list[dict]:
    """Every (N, P, preparation) measured once: this run's rows, then the committed
    large-N packings of other runs that this run did not repeat (the protocol study's
    FIRE searches, ``packings.json``; the N = 80 000 targets, ``particles_targets.json``),
    each with where it came from."""
    out = [{**r, "source": "this run"} for r in rows]
    seen = {(r["n"], r["target_pressure"], r["prepare"], r["seed"]) for r in rows}
    path = record.RESULTS / "protocols" / "packings.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    for name, r in old.items():
        # the FIRE searches only: the group's preparations are keyed "..._group", "..._group-fast"
        if isinstance(r, dict) and r.get("n") and not name.endswith(("_group", "_group-fast")):
            key = (r["n"], r["target_pressure"], "search", r["seed"])
            if key not in seen and r["target_pressure"] in (0.4, 20.0):
                seen.add(key)
                out.append({**r, "prepare": "search", "source": "protocols/packings.json"})
    path = record.RESULTS / "particles_targets.json"
    for r in json.loads(path.read_text()) if path.exists() else []:
        if r["key"] in ("pack80k", "pack80k-pressure"):
            prep = r.get("prepare", "search")
            key = (r["n"], r["pressure"], prep, 1)
            if key not in seen:
                seen.add(key)
                out.append({"n": r["n"], "target_pressure": r["pressure"], "seed": 1, "prepare": prep,
                            "force_evaluations": r["force_evaluations"], "wall_time_s": r["measured_s"],
                            "loadavg": r.get("loadavg_before"), "source": "particles_targets.json"})
    return out


def _all_sizes_lines(rows) -> tuple[list[str], dict]:
    """The table of evaluations and wall time against N for both paths at P = 0.4 and 20,
    with the exponent of evaluations against N fitted over all sizes."""
    every = [r for r in _all_sizes(rows) if r["target_pressure"] in (0.4, 20.0)]
    cells, fits = [], {}
    for p in (0.4, 20.0):
        for prep in PREPARES:
            sel = sorted((r for r in every if r["target_pressure"] == p and r["prepare"] == prep),
                         key=lambda r: (r["n"], r["seed"]))
            for n in sorted({r["n"] for r in sel}):
                at = [r for r in sel if r["n"] == n]
                ev = [r["force_evaluations"] for r in at]
                cells.append([f"{p:g}", prep, n, len(at), f"{np.mean(ev):.0f}", f"{min(ev)}-{max(ev)}",
                              f"{np.mean([r['wall_time_s'] for r in at]):.0f}",
                              ", ".join(sorted({r["source"] for r in at}))])
            fits[f"{p:g}/{prep}"] = _fit_exponent([r["n"] for r in sel], [r["force_evaluations"] for r in sel])
    lines = ["", "All sizes, both paths (seed means; rows of other runs where this run did not repeat "
             "them; wall times from different loads are not comparable across sources):", ""]
    lines += record.table(["P", "prepare", "N", "seeds", "evaluations (mean)", "range", "wall s (mean)",
                           "source"], cells)
    lines += ["", "Exponent of evaluations against N over 2000-80 000 (all seeds; the sqrt(N) floor is 0.5):", ""]
    lines += record.table(["P / prepare", "exponent"],
                          [[k, "n/a" if v is None else f"{v:.2f}"] for k, v in fits.items()])
    return lines, fits


def _welch(a, b) -> tuple[float, float]:
    from scipy import stats

    t = stats.ttest_ind(a, b, equal_var=False)
    return float(t.statistic), float(t.pvalue)


def _ensemble_lines(rows) -> tuple[list[str], dict]:
    cells, tests = [], {}
    for (n, p) in sorted({(r["n"], r["target_pressure"]) for r in rows}):
        for q in ("phi", "z", "rattler_fraction", "force_evaluations"):
            a = [r[q] for r in rows if (r["n"], r["target_pressure"], r["prepare"]) == (n, p, "search")]
            b = [r[q] for r in rows if (r["n"], r["target_pressure"], r["prepare"]) == (n, p, "pressure")]
            if len(a) < 2 or len(b) < 2:
                continue
            t, pv = _welch(a, b)
            tests[f"{n}/{p:g}/{q}"] = {"search": [float(np.mean(a)), float(np.std(a, ddof=1)), len(a)],
                                       "pressure": [float(np.mean(b)), float(np.std(b, ddof=1)), len(b)],
                                       "welch_t": t, "p_value": pv}
            cells.append([n, f"{p:g}", q, f"{np.mean(a):.5g} ± {np.std(a, ddof=1):.2g} ({len(a)})",
                          f"{np.mean(b):.5g} ± {np.std(b, ddof=1):.2g} ({len(b)})", f"{t:.2f}", f"{pv:.3f}"])
    lines = record.table(["N", "P", "quantity", "search: mean ± sd (seeds)", "pressure: mean ± sd (seeds)",
                          "Welch t", "p"], cells)
    return lines, tests


def _ensemble_rows() -> list[dict]:
    """The ensemble's packing rows: the work folder's, else those of the committed
    result (the packings of that run are not kept)."""
    rows = _rows("ensemble")
    path = record.RESULTS / "particles_pressure_ensemble.json"
    if not rows and path.exists():
        rows = json.loads(path.read_text())["rows"]
    return rows


def report(mode: str) -> None:
    rows = _ensemble_rows() if mode in ("ensemble", "response") else _rows(mode)
    lines, stats = (_scaling_lines if mode == "scaling" else _ensemble_lines)(rows)
    loads = [r["loadavg_before"][0] for r in rows] + [r["loadavg_after"][0] for r in rows]
    if mode == "scaling":
        every, all_fits = _all_sizes_lines(rows)
        lines += every
        stats = {"exponents": stats, "exponents_all_sizes": all_fits}
    data = {"rows": rows, "statistics": stats}
    if mode in ("ensemble", "response"):
        resp = response.rows()
        data.update(response_rows=resp, response_statistics=response.compare(resp))
        lines += ["", *response.markdown(data["response_statistics"]), *response.sample_lines(resp)]
        mode = "ensemble"
        loads += [r["loadavg_before"][0] for r in resp] + [r["loadavg_after"][0] for r in resp]
    head = [f"# Pressure-controlled minimisation against the pressure search: {mode}", "",
            "`python -m benchmarks.perf.bench_pressure " + mode + " ...` (and `response ...`); both "
            "preparations of each seed in the same process, one after the other; method `fire` (native "
            "plugin) for both; machine shared "
            f"(2 cores, other jobs running; load average {min(loads):.1f}-{max(loads):.1f} over the rows).", "",
            record.machine_line(record.machine()), ""]
    record.write_result(f"particles_pressure_{mode}", {**record.header(), **data}, head + lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=["scaling", "ensemble", "response"])
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 5000])
    ap.add_argument("--pressure", type=float, nargs="+", default=[0.4, 20.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args(argv)
    if a.mode == "response":
        for _ in ([] if a.report_only else response.measure(a.n, a.pressure, a.seeds)):
            report(a.mode)  # the record after every sample
    elif not a.report_only:
        measure(a.mode, a.n, a.pressure, a.seeds)
    report(a.mode)
    log(f"load {os.getloadavg()} done; {len(_rows(a.mode))} rows")


if __name__ == "__main__":
    main()
