"""The Newton finish against FIRE's last three decades of force, from the same state.

For each N (P = 0.4, one seed): a packing made by ``pack`` at the loose force tolerance
1e-3 (the state the pressure search's last, tight stage starts from), then in the same
process (a) FIRE on to max|F| < 1e-6 (:func:`screening.particles.relax.relax`, the
packing's method), stopping at 1e-4 and 1e-5 on the way: its force evaluations and wall
time from each of the three states, and (b) from each state
:func:`screening.particles.newton.newton_finish`: its wall time and that time in FIRE's
measured cost per force evaluation (the evaluations-equivalent).  Both end states are
checked by the numpy balance and compared (rms position difference over non-rattlers).

``python -m benchmarks.perf.bench_newton [--n 2000 5000 20000] [--seed 1]`` writes
``benchmarks/results/particles_newton.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_work import WORK, log
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.newton import newton_finish
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import PackParams
from screening.particles.relax import relax

__all__ = ["main", "markdown", "measure"]

PRESSURE = 0.4
LOOSE, TIGHT = 1e-3, 1e-6


def _loose_state(n: int, seed: int):
    """The packing at the loose tolerance (made once, reused from the work folder)."""
    out = WORK / f"newton_n{n}_p{PRESSURE}_s{seed}_loose"
    res = pack(PackParams(n=n, pressure=PRESSURE, seed=seed, force_tol=LOOSE), out, progress=log)
    z = load_packing(out)
    box = Container(float(z["r_out"]), float(z["r_c"]), float(z["kn"]), float(z["kn_wall"]))
    return z, box, res


def _fire_stages(z, box, stops):
    """FIRE from the loose state through every force level of ``stops`` down to TIGHT (one
    FIRE call per level, as the pressure search's stages): per level (x, evaluations,
    wall s), and the engine."""
    rx = Relaxer(li.METHODS[li.DEFAULT_METHOD], Disks.of_packing(z), box)
    levels = []
    try:
        rx.set_dynamics(PRESSURE)
        for tol in (*stops, TIGHT):
            e0, t0 = rx.force_evaluations, time.perf_counter()
            r = relax(rx, tol, 50_000_000, label=f"fire to {tol:g}", progress=log)
            if not r.converged:
                raise RuntimeError(f"FIRE did not reach {tol:g}")
            x, _ = rx.gather()
            levels.append((x, rx.force_evaluations - e0, time.perf_counter() - t0))
        return levels, dict(rx.engine)
    finally:
        rx.close()


def _rms(a, keep) -> float:
    return float(np.sqrt(np.mean(np.sum(a[keep] ** 2, axis=1))))


def measure(n: int, seed: int, stops=(1e-4, 1e-5), max_iter: int = 40) -> list[dict]:
    """Rows of N = ``n``: from the loose state and from FIRE's states at ``stops``, FIRE's
    remaining evaluations to TIGHT against the Newton finish from the same state."""
    z, box, packed = _loose_state(n, seed)
    load = record.loadavg()
    levels, engine = _fire_stages(z, box, stops)
    cost = sum(lv[2] for lv in levels) / sum(lv[1] for lv in levels)
    x_fire = levels[-1][0]
    fire_end = C.summary(x_fire, z["radius"], box)
    keep = ~C.rattlers(n, C.contacts(x_fire, z["radius"], box))
    rows = []
    for k, x0 in enumerate([z["x"]] + [lv[0] for lv in levels[:-1]]):
        start = C.summary(x0, z["radius"], box)
        nw = newton_finish(x0, z["radius"], box, force_tol=TIGHT, max_iter=max_iter, eval_cost_s=cost)
        rows.append({
            "n": n, "seed": seed, "pressure_target": PRESSURE, "engine": engine,
            "start_tol": LOOSE if k == 0 else stops[k - 1], "start_fmax": start.fmax,
            "start_pressure": start.pressure, "pack_loose_evaluations": packed["force_evaluations"],
            "fire_evaluations": int(sum(lv[1] for lv in levels[k:])),
            "fire_wall_s": sum(lv[2] for lv in levels[k:]), "fire_cost_per_eval_s": cost,
            "fire_fmax": fire_end.fmax, "fire_pressure": fire_end.pressure,
            "newton_wall_s": nw.wall_s, "newton_solve_s": nw.solve_s,
            "newton_evaluations_equivalent": nw.evaluations_equivalent, "newton_iterations": nw.iterations,
            "newton_factorisations": nw.factorisations,
            "newton_geometry_evaluations": nw.geometry_evaluations,
            "newton_fmax": nw.fmax, "newton_pressure": nw.pressure, "newton_converged": nw.converged,
            "newton_fmax_history": list(nw.fmax_history),
            "rms_difference": _rms(nw.x - x_fire, keep), "rms_fire_moved": _rms(x_fire - x0, keep),
            "speedup_wall": sum(lv[2] for lv in levels[k:]) / nw.wall_s, **record.load_span(load),
        })
        log(f"N = {n} from {rows[-1]['start_tol']:g}: FIRE {rows[-1]['fire_evaluations']} evals, Newton "
            f"{nw.evaluations_equivalent:.0f} evals-eq, {nw.iterations} steps, converged {nw.converged}")
    return rows


def markdown(data: dict) -> list[str]:
    rows = [(r["n"], f"{r['start_tol']:g} ({r['start_fmax']:.2g})", r["fire_evaluations"],
             f"{r['fire_wall_s']:.2f}", f"{r['newton_evaluations_equivalent']:.0f}",
             f"{r['newton_wall_s']:.2f}",
             f"{r['newton_solve_s']:.2f}", f"{r['newton_iterations']} / {r['newton_factorisations']}",
             f"{r['speedup_wall']:.2f}",
             f"{r['newton_fmax']:.1e}" + ("" if r["newton_converged"] else " (not converged)"),
             f"{r['rms_difference']:.1e} / {r['rms_fire_moved']:.1e}", f"{r['loadavg_before'][0]:.1f}")
            for r in data["rows"]]
    return ([f"# Newton finish against FIRE to max F < {TIGHT:g} from the same state (P = {PRESSURE})", "",
             record.machine_line(data["machine"]), "",
             "Start states: a `pack` at force_tol 1e-3, and FIRE from it stopped at 1e-4 and 1e-5 (one FIRE "
             "call per level). FIRE evals: what FIRE still spent from that state to 1e-6. Newton evals-eq: "
             "the Newton wall time over FIRE's measured cost per force evaluation at that N (same process). "
             "Newton steps / LU factorisations; at most 40 steps.", ""]
            + record.table(["N", "start tol (max F)", "FIRE evals", "FIRE s", "Newton evals-eq", "Newton s",
                            "of it LU s", "steps / LUs", "FIRE s / Newton s", "Newton max F",
                            "rms diff / FIRE moved", "load"], rows))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 5000, 20000])
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rows = []
    for n in args.n:
        log(f"N = {n}")
        rows += measure(n, args.seed)
    data = {**record.header(), "rows": rows}
    record.write_result("particles_newton", data, markdown(data))


if __name__ == "__main__":
    main()
