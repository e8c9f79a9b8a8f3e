"""The Newton finish of an inflation against FIRE, as the package runs both: the one-step
25 % inflation of one packing with ``finish="fire"`` (FIRE to max|F| < 1e-6, the
default) and with ``finish="newton"`` (FIRE to 1e-3, then Newton), one after the other
in the same process, in two copies of the packing folder.

Both FIRE runs follow the same trajectory down to 1e-3 (the cascade does not depend on
the final tolerance), so the Newton finish starts from a state on FIRE's path and the
rms difference of the two end states says whether it ends where FIRE ends; it is set
beside the non-affine rms displacement of the inflation (the displacement less its
binned axisymmetric part, non-rattlers, rotation removed).  The Newton configuration is
priced as FIRE's evaluations to 1e-3 plus the Newton wall time over FIRE's measured
cost per evaluation in that same run (``evaluations_equivalent``).

``python -m benchmarks.perf.bench_newton_inflation --n 5000 20000 --seeds 1 2 3``
(packings: ``--prepare``, default search; reused from the work folder, and for N = 5000
from ``bench_pressure response``'s where it has them) writes
``benchmarks/results/particles_newton_inflation.json`` and ``.md``; a row per sample is
appended to a JSON-lines file in the work folder (a rerun skips it).
"""

from __future__ import annotations

import argparse
import json
import shutil

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_work import WORK, log
from benchmarks.perf.pressure_response import _non_affine
from screening.analysis.coarse import bin_edges, remove_rigid_rotation
from screening.analysis.kappa import read
from screening.particles.inflation import finish as _finish
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams

__all__ = ["main", "markdown", "measure_one"]

PRESSURE = 0.4
ROWS = WORK / "newton_inflation_rows.jsonl"
FILES = ("run.json", "packing.npz", "packing.json")


def _rows() -> list[dict]:
    return [json.loads(line) for line in ROWS.read_text().splitlines() if line] if ROWS.exists() else []


def _packing(n: int, seed: int, prepare: str):
    """The packing folder: ``bench_pressure response``'s if it is there, else made here."""
    shared = WORK / f"response_{prepare}_n{n}_p{PRESSURE:g}_s{seed}"
    if (shared / "packing.json").exists():
        return shared, json.loads((shared / "packing.json").read_text())
    folder = WORK / f"newton_pack_{prepare}_n{n}_p{PRESSURE:g}_s{seed}"
    return folder, pack(PackParams(n=n, pressure=PRESSURE, seed=seed, prepare=prepare), folder, progress=log)


def _inflated(src, n: int, seed: int, finish: str):
    start = "" if finish == "fire" or _finish.NEWTON_START == 1e-3 else f"_from{_finish.NEWTON_START:g}"
    folder = WORK / f"newton_inflate_{finish}{start}_n{n}_s{seed}"
    if not (folder / "inflation.json").exists():
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        for f in FILES:
            shutil.copy(src / f, folder / f)
    res = inflate(folder, InflateParams(protocol="step-fire", finish=finish), progress=None)
    return folder, res


def measure_one(n: int, seed: int, prepare: str) -> dict:
    src, pk = _packing(n, seed, prepare)
    before = record.loadavg()
    # alternating which runs first: the first pays the process's warm-up
    order = ("fire", "newton") if seed % 2 else ("newton", "fire")
    runs = {fin: _inflated(src, n, seed, fin) for fin in order}
    (f_fire, fire), (f_newton, newton) = runs["fire"], runs["newton"]
    a, b = load_inflation(f_fire), load_inflation(f_newton)
    data = read(f_fire)  # the rattler mask of the FIRE end state
    keep = data.mask
    diff = float(np.sqrt(np.mean(np.sum((a["x_after"] - b["x_after"])[keep] ** 2, axis=1))))
    d, _ = remove_rigid_rotation(a["x_before"], a["x_after"])
    edges = bin_edges(data.r_in, data.r_out, bins=30)
    na, _ = _non_affine(a["x_before"], d, keep, edges)
    nw = newton["newton"]
    tail = fire["force_evaluations"] - nw["fire_evaluations"]  # FIRE's evaluations below 1e-3
    row = {"n": n, "seed": seed, "prepare": prepare, "newton_start": _finish.NEWTON_START,
           "pack_evaluations": pk["force_evaluations"],
           "pressure_before": fire["pressure_before"], "pressure_after": fire["pressure_after"],
           "fire_evaluations": fire["force_evaluations"], "fire_wall_s": fire["wall_time_s"],
           "fire_fmax": fire["fmax"], "fire_tail_evaluations": tail,
           "newton_fire_evaluations": nw["fire_evaluations"], "newton_iterations": nw["newton_iterations"],
           "newton_factorisations": nw.get("newton_factorisations", 0), "newton_s": nw.get("newton_s", 0.0),
           "newton_solve_s": nw.get("newton_solve_s", 0.0), "cost_per_eval_s": nw["fire_cost_per_eval_s"],
           "newton_evaluations_equivalent": nw.get("newton_evaluations_equivalent", 0.0),
           "evaluations_equivalent": newton.get("evaluations_equivalent", newton["force_evaluations"]),
           "newton_wall_s": newton["wall_time_s"], "newton_fmax": newton["fmax"], "fallback": nw.get("fallback"),
           "newton_pressure_after": newton["pressure_after"], "first": order[0], "rms_difference": diff,
           "non_affine_rms": na,
           "reused": bool(fire.get("reused") or newton.get("reused")), **record.load_span(before)}
    return row


def markdown(data: dict) -> list[str]:
    cells = [[r["n"], r["seed"], r["prepare"], f"{r.get('newton_start', 1e-3):g}", f"{r['pressure_after']:.4g}",
              r["fire_evaluations"],
              f"{r['fire_wall_s']:.1f}", r["newton_fire_evaluations"],
              f"{r['newton_iterations']} / {r['newton_factorisations']}", f"{r['newton_s']:.2f}",
              f"{r['newton_evaluations_equivalent']:.0f} (tail {r['fire_tail_evaluations']})",
              f"{r['evaluations_equivalent']:.0f}", f"{r['newton_wall_s']:.1f}",
              f"{r['fire_wall_s'] / r['newton_wall_s']:.2f}",
              f"{r['newton_fmax']:.1e}" + (" (FIRE fallback)" if r["fallback"] else ""),
              f"{r['rms_difference']:.1e} / {r['non_affine_rms']:.3f}",
              f"{r['loadavg_before'][0]:.1f}-{r['loadavg_after'][0]:.1f}"]
             for r in sorted(data["rows"], key=lambda r: (r["n"], r.get("newton_start", 1e-3), r["seed"]))]
    return ([f"# Newton finish of the one-step 25 % inflation against FIRE (P = {PRESSURE})", "",
             "`python -m benchmarks.perf.bench_newton_inflation`; per sample `inflate --protocol step-fire` "
             "with `--finish fire` and `--finish newton` on copies of one packing, in the same process, one "
             "after the other, FIRE first for odd seeds (machine shared; load over the sample in the last column).", "",
             record.machine_line(data["machine"]), "",
             "FIRE evals: the default inflation to max|F| < 1e-6. Newton: FIRE evals to the hand-over (\"Newton "
             "from\", 1e-3 in the package; other values set by `--newton-start` for this measurement), Newton steps / "
             "LU factorisations and seconds, its evaluations-equivalent (Newton s / FIRE's cost per "
             "evaluation in that run) beside the FIRE evaluations it replaces (tail: FIRE's below 1e-3), the "
             "whole configuration's evaluations-equivalent and wall time. rms diff: end states, non-rattlers, "
             "against the non-affine rms displacement.", ""]
            + record.table(["N", "seed", "packing", "Newton from", "P after", "FIRE evals", "FIRE s",
                            "Newton: FIRE evals",
                            "steps / LUs", "Newton s", "Newton evals-eq", "total evals-eq", "total s",
                            "FIRE s / Newton-config s", "Newton max F", "rms diff / non-affine", "load"], cells))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[5000, 20000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--prepare", default="search", choices=("search", "pressure"))
    ap.add_argument("--newton-start", type=float, default=_finish.NEWTON_START,
                    help="max|F| at which FIRE hands over to Newton (a measurement: the package's is fixed)")
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args(argv)
    _finish.NEWTON_START = a.newton_start
    done = {(r["n"], r["seed"], r["prepare"], r.get("newton_start", 1e-3)) for r in _rows()}
    ROWS.parent.mkdir(parents=True, exist_ok=True)
    for n in ([] if a.report_only else a.n):
        for seed in a.seeds:
            if (n, seed, a.prepare, a.newton_start) in done:
                continue
            row = measure_one(n, seed, a.prepare)
            log(f"newton-inflation N={n} seed={seed}: FIRE {row['fire_evaluations']} evals "
                f"{row['fire_wall_s']:.1f} s; Newton config {row['evaluations_equivalent']:.0f} evals-eq "
                f"{row['newton_wall_s']:.1f} s")
            with open(ROWS, "a") as fh:
                fh.write(json.dumps(row) + "\n")
            data = {**record.header(), "rows": _rows()}
            record.write_result("particles_newton_inflation", data, markdown(data))
    data = {**record.header(), "rows": _rows()}
    record.write_result("particles_newton_inflation", data, markdown(data))


if __name__ == "__main__":
    main()
