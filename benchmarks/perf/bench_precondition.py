"""The Jacobi preconditioner of the pressure-controlled minimisation, and OpenMP threads
in the native pair, measured.

``python -m benchmarks.perf.bench_precondition jacobi --n 2000 5000 --pressure 0.4 20 --seeds 1 2``
packs every (N, P, seed) with ``prepare="pressure"`` twice in the same process, FIRE's
metric the disks' masses (``precondition="none"``) and the Jacobi masses
(``"jacobi"``), the order alternating from seed to seed: force evaluations and wall
time to max|F| < 1e-6 at the pressure within 1 %, the load average beside each.

``python -m benchmarks.perf.bench_precondition threads --n 5000 20000 --threads 1 2 --reps 5``
times FIRE iterations of the native engine on one dense configuration per N (random
disks grown to φ ≈ 0.84, every disk overlapping its neighbours: the contact count of a
packing), alternating the thread counts, and reports the wall time per force
evaluation.

``python -m benchmarks.perf.bench_precondition spectrum --n 2000 5000 --pressure 0.4 20 --seeds 1``
estimates what the Jacobi masses can do at all: on the finished packing (rattlers
removed) the extreme eigenvalues of ``M⁻¹H`` (``H`` the contact Hessian of
:mod:`screening.particles.hessian`, the rigid rotation left out) for the disks' masses
and for the Jacobi masses; a gradient method's iterations scale as ``√κ``,
``κ = λ_max / λ_min``.

Rows are appended to JSON-lines files in the work folder as they are made (a killed
run keeps them, a rerun skips them); the report, from all rows, is
``benchmarks/results/particles_precondition.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_work import WORK, log
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.driver import pack
from screening.particles.packing.initial import initial_configuration
from screening.particles.packing.params import PackParams

__all__ = ["main", "measure_jacobi", "measure_spectrum", "measure_threads", "report"]

METRICS = ("none", "jacobi")
# FIRE iterations per timed block of the thread benchmark
BLOCK = 400


def _path(mode: str):
    return WORK / f"precondition_{mode}_rows.jsonl"


def _rows(mode: str) -> list[dict]:
    p = _path(mode)
    return [json.loads(line) for line in p.read_text().splitlines() if line] if p.exists() else []


def _append(mode: str, row: dict) -> None:
    WORK.mkdir(parents=True, exist_ok=True)
    log(f"{mode} {row}")
    with open(_path(mode), "a") as fh:
        fh.write(json.dumps(row) + "\n")


def measure_jacobi(ns, pressures, seeds) -> None:
    """Both metrics for every (N, P, seed) not yet measured, alternating the order."""
    done = {(r["n"], r["target_pressure"], r["seed"], r["precondition"]) for r in _rows("jacobi")}
    for n in ns:
        for seed in seeds:
            for p in pressures:
                order = METRICS if seed % 2 else METRICS[::-1]
                for pc in (m for m in order if (n, p, seed, m) not in done):
                    out = WORK / f"precondition_{pc}_n{n}_p{p}_s{seed}"
                    shutil.rmtree(out, ignore_errors=True)
                    before = record.loadavg()
                    t0 = time.perf_counter()
                    r = pack(PackParams(n=n, pressure=p, seed=seed, prepare="pressure", precondition=pc), out,
                             progress=None)
                    _append("jacobi", {
                        "n": n, "target_pressure": p, "seed": seed, "precondition": pc, "method": r["method"],
                        "force_evaluations": r["force_evaluations"], "wall_time_s": time.perf_counter() - t0,
                        "pressure": r["pressure"], "fmax": r["fmax"], "phi": r["phi"], "z": r["z"],
                        "rattler_fraction": r["n_rattlers"] / n, **record.load_span(before)})
                    shutil.rmtree(out, ignore_errors=True)


def _dense(n: int):
    """Random disks grown to φ ≈ 0.84: every disk overlaps its neighbours."""
    p = PackParams(n=n, pressure=1.0, seed=1).resolved()
    ids, types, r0, x, s = initial_configuration(p)
    return Disks(ids, types, 1.45 * s * r0, x), Container(p.r_out, p.r_c, p.kn, p.kn_wall)


def _time_block(disks: Disks, box: Container, threads: int) -> tuple[float, int]:
    """Wall time and force evaluations of BLOCK FIRE iterations from ``disks``."""
    rx = Relaxer(li.METHODS["fire"], disks, box, omp_threads=threads)
    try:
        rx.set_dynamics(1e-3 * box.kn)
        e0, t0 = rx.force_evaluations, time.perf_counter()
        rx.relax_block(1e-300, BLOCK, first=True)
        return time.perf_counter() - t0, rx.force_evaluations - e0
    finally:
        rx.close()


# whether OMP_WAIT_POLICY came from the caller's environment or, unset there, from
# the package (screening.particles.lammps.runtime sets "passive" when LAMMPS loads)
_POLICY_SOURCE = "environment" if "OMP_WAIT_POLICY" in os.environ else "package"


def _policy() -> str:
    """How idle OpenMP threads wait (``OMP_WAIT_POLICY``, read when the runtime loads);
    libgomp's own default spins a while first."""
    return os.environ.get("OMP_WAIT_POLICY", "default").lower()


def measure_threads(ns, threads, reps, note: str = "") -> None:
    """``reps`` timed blocks per (N, thread count), the thread counts alternating;
    ``note`` (e.g. that the machine's other jobs were paused) is kept with each row and
    its rows are reported apart."""
    for n in ns:
        disks, box = _dense(n)
        for rep in range(reps):
            for t in threads:
                before = record.loadavg()
                wall, evals = _time_block(disks, box, t)
                _append("threads", {"n": n, "threads": t, "rep": rep, "wall_s": wall, "force_evaluations": evals,
                                    "ms_per_evaluation": 1e3 * wall / evals, "omp_wait_policy": _policy(),
                                    "omp_wait_policy_source": _POLICY_SOURCE,
                                    **({"note": note} if note else {}), **record.load_span(before)})


def _jacobi_masses(g, n: int, floor: float) -> np.ndarray:
    """The command's Jacobi masses (up to a common factor): the diagonal contact
    stiffness ``Σ φ''`` of each disk, floored at ``floor`` times the median."""
    k = np.bincount(g.pairs[:, 0], g.d2_pair, n) + np.bincount(g.pairs[:, 1], g.d2_pair, n)
    k += np.bincount(g.disk, g.d2_disk, n)
    return np.maximum(k, floor * np.median(k[k > 0]))


def _extremes(h, m2) -> tuple[float, float, float]:
    """Largest and smallest non-rotation eigenvalue of ``D^{-1/2} H D^{-1/2}`` (``D`` the
    mass of every dof), and the rotation's (the one next to zero, dropped)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh

    d = sp.diags(1.0 / np.sqrt(m2))
    a = (d @ h @ d).tocsc()
    lmax = float(eigsh(a, k=1, which="LA", return_eigenvectors=False)[0])
    low = np.sort(eigsh(a, k=3, sigma=-1e-6 * lmax, which="LM", return_eigenvectors=False))
    return lmax, float(low[1]), float(low[0])


def measure_spectrum(ns, pressures, seeds, floor: float = 0.1) -> None:
    """κ of the plain and the Jacobi metric on the packings of ``prepare="pressure"``."""
    from screening.particles import contacts as C
    from screening.particles import hessian as H
    from screening.particles.packing.files import load_packing

    for n in ns:
        for p in pressures:
            for seed in seeds:
                out = WORK / f"precondition_spectrum_n{n}_p{p}_s{seed}"
                pack(PackParams(n=n, pressure=p, seed=seed, prepare="pressure"), out, progress=None)
                d = load_packing(out)
                box = Container(float(d["r_out"]), float(d["r_c"]), float(d["kn"]), float(d["kn_wall"]))
                keep = ~C.rattlers(n, C.contacts(d["x"], d["radius"], box))
                g = H.contact_geometry(d["x"][keep], d["radius"][keep], box)
                h = H.hessian(g)
                row = {"n": n, "target_pressure": p, "seed": seed, "non_rattlers": int(keep.sum())}
                for name, m in (("none", np.ones(int(keep.sum()))), ("jacobi", _jacobi_masses(g, int(keep.sum()),
                                                                                               floor))):
                    lmax, lmin, lrot = _extremes(h, np.repeat(m, 2))
                    row[name] = {"lambda_max": lmax, "lambda_min": lmin, "lambda_rotation": lrot,
                                 "kappa": lmax / lmin}
                row["sqrt_kappa_ratio"] = float(np.sqrt(row["jacobi"]["kappa"] / row["none"]["kappa"]))
                _append("spectrum", row)


def _spectrum_lines(rows) -> list[str]:
    cells = [[r["n"], f"{r['target_pressure']:g}", r["seed"], r["non_rattlers"], f"{r['none']['kappa']:.3g}",
              f"{np.sqrt(r['none']['kappa']):.0f}", f"{r['jacobi']['kappa']:.3g}",
              f"{np.sqrt(r['jacobi']['kappa']):.0f}", f"{r['sqrt_kappa_ratio']:.2f}"] for r in rows]
    return record.table(["N", "P", "seed", "non-rattlers", "kappa (masses)", "sqrt", "kappa (Jacobi)", "sqrt",
                         "sqrt ratio Jacobi / masses"], cells)


def _load(r) -> str:
    return f"{r['loadavg_before'][0]:.1f}-{r['loadavg_after'][0]:.1f}"


def _jacobi_lines(rows) -> tuple[list[str], dict]:
    cells, ratios = [], {}
    for (n, p) in sorted({(r["n"], r["target_pressure"]) for r in rows}):
        pairs = []
        for seed in sorted({r["seed"] for r in rows if (r["n"], r["target_pressure"]) == (n, p)}):
            by = {r["precondition"]: r for r in rows if (r["n"], r["target_pressure"], r["seed"]) == (n, p, seed)}
            for pc in METRICS:
                if pc in by:
                    r = by[pc]
                    cells.append([n, f"{p:g}", seed, pc, r["force_evaluations"], f"{r['wall_time_s']:.1f}",
                                  f"{r['pressure']:.6g}", f"{r['fmax']:.2g}", f"{r['phi']:.5f}", _load(r)])
            if len(by) == 2:
                pairs.append((by["jacobi"]["force_evaluations"] / by["none"]["force_evaluations"],
                              by["jacobi"]["wall_time_s"] / by["none"]["wall_time_s"]))
        if pairs:
            ev, wt = np.array(pairs).T
            ratios[f"{n}/{p:g}"] = {"evaluations_ratio": ev.tolist(), "wall_ratio": wt.tolist(),
                                    "geometric_mean_evaluations_ratio": float(np.exp(np.mean(np.log(ev)))),
                                    "geometric_mean_wall_ratio": float(np.exp(np.mean(np.log(wt))))}
    lines = record.table(["N", "P", "seed", "metric", "evaluations", "wall s", "P reached", "max|F|", "phi",
                          "load"], cells)
    allr = np.array([v for d in ratios.values() for v in d["evaluations_ratio"]])
    if len(allr) >= 3:
        from scipy import stats

        lr = np.log(allr)
        half = stats.t.ppf(0.975, len(lr) - 1) * np.std(lr, ddof=1) / np.sqrt(len(lr))
        ratios["all"] = {"pairs": len(lr), "jacobi_fewer": int(np.sum(allr < 1)),
                         "geometric_mean_evaluations_ratio": float(np.exp(lr.mean())),
                         "ci95": [float(np.exp(lr.mean() - half)), float(np.exp(lr.mean() + half))],
                         "wilcoxon_p": float(stats.wilcoxon(lr).pvalue)}
        a = ratios.pop("all")
        lines += ["", (f"All {a['pairs']} pairs: Jacobi took fewer evaluations in {a['jacobi_fewer']}; geometric mean "
                       f"ratio {a['geometric_mean_evaluations_ratio']:.2f} (95 % t-interval {a['ci95'][0]:.2f}-"
                       f"{a['ci95'][1]:.2f}), Wilcoxon signed-rank p = {a['wilcoxon_p']:.3g}.")]
        ratios["all"] = a
    lines += ["", "Jacobi over plain FIRE, per seed and geometric mean:", ""]
    lines += record.table(["N / P", "evaluations ratio", "wall ratio", "geo. mean (evals)", "geo. mean (wall)"],
                          [[k, " ".join(f"{v:.2f}" for v in d["evaluations_ratio"]),
                            " ".join(f"{v:.2f}" for v in d["wall_ratio"]),
                            f"{d['geometric_mean_evaluations_ratio']:.2f}", f"{d['geometric_mean_wall_ratio']:.2f}"]
                           for k, d in ratios.items() if k != "all"])
    return lines, ratios


def _threads_lines(rows) -> tuple[list[str], dict]:
    cells, stats = [], {}
    def key(r):
        note = f", {r['note']}" if r.get("note") else ""
        return f"{r.get('omp_wait_policy', 'default')} ({r.get('omp_wait_policy_source', 'environment')}{note})"

    keys = sorted({(key(r), r["n"], r["threads"]) for r in rows})
    for pol, n, t in keys:
        sel = [r for r in rows if (key(r), r["n"], r["threads"]) == (pol, n, t)]
        ms = [r["ms_per_evaluation"] for r in sel]
        loads = [x for r in sel for x in (r["loadavg_before"][0], r["loadavg_after"][0])]
        stats[f"{pol}/{n}/{t}"] = {"ms_per_evaluation": ms, "median": float(np.median(ms)), "min": float(min(ms))}
        cells.append(["unset (libgomp spins)" if pol.startswith("default") else pol, n, t, len(ms), f"{np.median(ms):.3f}", f"{min(ms):.3f}", f"{max(ms):.3f}",
                      f"{min(loads):.1f}-{max(loads):.1f}"])
    lines = record.table(["OMP_WAIT_POLICY", "N", "threads", "blocks", "median ms/eval", "min", "max", "load"],
                         cells)
    return lines, stats


def report() -> None:
    jac, thr, spec = _rows("jacobi"), _rows("threads"), _rows("spectrum")
    jl, js = _jacobi_lines(jac)
    tl, ts = _threads_lines(thr)
    head = ["# The Jacobi preconditioner (prepare=\"pressure\") and OpenMP threads in the native pair", "",
            "`python -m benchmarks.perf.bench_precondition jacobi|threads ...`; machine shared (2 cores, other "
            "jobs running: the load average of each row is beside it).", "", record.machine_line(record.machine()),
            "", "## Jacobi preconditioner: packings to max|F| < 1e-6, P within 1 %", ""]
    lines = head + jl + ["", "## What a diagonal can do: the condition number of the final basin", "",
                         "Extreme eigenvalues of M^-1 H on the finished packing (rattlers removed, the rigid "
                         "rotation left out); FIRE's iterations scale as sqrt(kappa).", ""] + _spectrum_lines(spec)
    lines += ["", f"## Threads in the pair: wall time per force evaluation ({BLOCK} FIRE iterations "
                              "per block, dense random disks at phi ~ 0.84)", ""] + tl
    record.write_result("particles_precondition", {**record.header(), "jacobi_rows": jac, "jacobi_ratios": js,
                                                   "thread_rows": thr, "thread_statistics": ts,
                                                   "spectrum_rows": spec}, lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=["jacobi", "threads", "spectrum", "report"])
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 5000])
    ap.add_argument("--pressure", type=float, nargs="+", default=[0.4, 20.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--note", default="", help="threads: a remark kept with the rows, e.g. 'other jobs paused'")
    a = ap.parse_args(argv)
    if a.mode == "jacobi":
        measure_jacobi(a.n, a.pressure, a.seeds)
    elif a.mode == "threads":
        measure_threads(a.n, a.threads, a.reps, a.note)
    elif a.mode == "spectrum":
        measure_spectrum(a.n, a.pressure, a.seeds)
    report()


if __name__ == "__main__":
    main()
