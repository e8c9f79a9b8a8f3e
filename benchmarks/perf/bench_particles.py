"""Benchmarks of the LAMMPS packings (issue 4): relaxation methods, cost vs N and 1/P,
the research group's protocol side by side, OpenMP speed-up.

Run sections separately (each appends to ``benchmarks/results/particles.json``,
written atomically, and re-renders ``particles.md`` and ``particles.png``)::

    python -m benchmarks.perf.bench_particles methods      # fire vs md vs fire-lepton, full pack, N=2000
    python -m benchmarks.perf.bench_particles relax        # same state, every method + group (capped)
    python -m benchmarks.perf.bench_particles scaling      # fire packs, N x P grid
    python -m benchmarks.perf.bench_particles omp          # 1 vs 2 OpenMP threads
    python -m benchmarks.perf.bench_particles mpi          # serial vs mpiexec -n 2
    python -m benchmarks.perf.bench_particles relax:20000:fire,md   # same-state relaxation at N = 20000
    python -m benchmarks.perf.bench_particles cost         # ms per force evaluation of every engine (+ LJ)
    python -m benchmarks.perf.bench_particles targets      # issue 12's targets, measured (resumable)
    python -m benchmarks.perf.bench_particles targets:pack80k   # only these targets
    python -m benchmarks.perf.bench_particles report       # re-render markdown + plot only

Every record carries the load average before and after (``benchmarks.record``): another
engineer's FEM benchmarks share the 2 cores, so only ratios measured in the same section are
compared.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_report import load_db, render
from benchmarks.perf.particles_targets import section_targets
from benchmarks.perf.particles_work import WORK
from benchmarks.perf.particles_work import log as _log
from screening.particles.lammps import input as li
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps.runtime import is_root
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.relax import relax
from screening.provenance import versions

__all__ = ["section_methods", "section_relax", "section_scaling", "section_mpi", "section_omp",
           "section_relax_methods", "section_cost", "section_targets", "fixed_evals_ms", "render", "main"]


def _save(rec):
    import fcntl

    # several sections may run at once: read-modify-write under an exclusive lock
    with open(record.RESULTS / ".particles.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        db = load_db()
        db["versions"] = versions()
        db["records"].append(rec)
        record.write_result("particles", db)
        render(db)


def _pack_record(section, n, pressure, method, seed=1, **kw):
    out = WORK / f"{section}_n{n}_p{pressure}_{method}_s{seed}"
    t = time.perf_counter()
    load0 = record.loadavg()
    r = pack(PackParams(n=n, pressure=pressure, seed=seed, method=method, **kw), out, force=True,
             progress=lambda m: _log(m) if "stage" in m and "step" not in m else None)
    rec = {"section": section, "n": n, "target_pressure": pressure, "method": method, "seed": seed,
           "pressure": r["pressure"], "pressure_wall": r["pressure_wall"], "fmax": r["fmax"], "phi": r["phi"],
           "z": r["z"], "force_evaluations": r["force_evaluations"], "wall_time_s": r["wall_time_s"],
           "stages": r["stages"], **record.load_span(load0),
           "elapsed_s": time.perf_counter() - t, "dir": str(out), **kw}
    rec["atom_evals_per_s"] = n * r["force_evaluations"] / r["wall_time_s"]
    _log(f"{section} n={n} P={pressure} {method}: evals {rec['force_evaluations']} "
         f"wall {rec['wall_time_s']:.1f}s P {rec['pressure']:.5g}")
    _save(rec)
    return out


def section_methods(ns=(2000,), pressures=(30.0, 3.0, 0.4), methods=("fire", "md")):
    """Full pack runs with each method (same seed) at each pressure."""
    for n in ns:
        for p in pressures:
            for m in methods:
                _pack_record("methods", n, p, m)


def _relax_once(method_name, d, s_factor, tol, max_evals, dt=None, kn_wall=None):
    m = li.METHODS[method_name]
    if dt is not None:
        m = dataclasses.replace(m, dt=dt)
    kn_wall = 2e5 if kn_wall is None else kn_wall
    rx = Relaxer(m, Disks.of_packing(d), Container(float(d["r_out"]), float(d["r_c"]), 2e5, kn_wall),
                 workdir=WORK)
    trace = []
    try:
        s = float(d["radius_scale"]) * s_factor
        rx.set_radii(s * R_SMALL, s * R_LARGE)
        rx.set_dynamics(float(d["pressure"]) * 1.5)
        t = time.perf_counter()
        block = 20000 if m.integrator == "md" else max_evals
        while True:
            r = relax(rx, tol, block, progress=None, block=block)
            trace.append((rx.force_evaluations, r.state.fmax, r.state.pressure))
            if r.converged or rx.force_evaluations >= max_evals:
                break
        wall = time.perf_counter() - t
    finally:
        rx.close()
    return {**r.state.to_dict(), "converged": r.converged}, rx.force_evaluations, wall, trace


def section_relax(n=2000, pressures=(30.0, 3.0, 0.4), tol=1e-6, group_cap=300_000):
    """The same packing, squeezed by 0.02 % in radius, relaxed to ``tol`` by every
    method; the group's protocol (dt 1e-5, γn 500, viscous 0.4) is capped at
    ``group_cap`` steps and its remaining cost extrapolated from the exponential decay
    of max|F| over the capped run."""
    for p in pressures:
        src = WORK / f"methods_n{n}_p{p}_fire_s1"
        if not (src / "packing.npz").exists():
            src = _pack_record("methods", n, p, "fire")
        d = load_packing(src)
        for m in ("fire", "md", "fire-lepton", "group"):
            load0 = record.loadavg()
            cap = group_cap if m == "group" else 5_000_000
            r, evals, wall, trace = _relax_once(m, d, 1.0002, tol, cap)
            rec = {"section": "relax", "n": n, "target_pressure": p, "method": m, "tol": tol,
                   "converged": r["converged"], "force_evaluations": evals, "wall_time_s": wall,
                   "pressure": r["pressure"], "fmax": r["fmax"], **record.load_span(load0), "trace": trace}
            if not r["converged"] and len(trace) >= 2:
                # log-linear decay of max|F| over the second half of the capped run
                e = np.array([t[0] for t in trace], float)
                f = np.log(np.array([t[1] for t in trace], float))
                half = e >= e[-1] / 2
                rate = np.polyfit(e[half], f[half],
                                  1)[0] if half.sum() >= 2 else (f[-1] - f[0]) / (e[-1] - e[0])
                rec["decay_rate_per_eval"] = rate
                rec["extrapolated_evaluations"] = ((evals + (math.log(tol) - f[-1]) / rate) if rate < 0
                                                   else None)
                rec["extrapolated"] = True
            _log(f"relax n={n} P={p} {m}: evals {evals} conv {r['converged']} P {r['pressure']:.6g} "
                 f"extrap {rec.get('extrapolated_evaluations')}")
            _save(rec)


def section_relax_methods(n, methods, pressures=(30.0, 3.0, 0.4), tol=1e-6):
    """Same-state relaxation at larger N with the given methods (packings from scaling)."""
    for p in pressures:
        src = WORK / f"scaling_n{n}_p{p}_fire_s1"
        if not (src / "packing.npz").exists():
            src = _pack_record("scaling", n, p, "fire")
        d = load_packing(src)
        for m in methods:
            load0 = record.loadavg()
            r, evals, wall, trace = _relax_once(m, d, 1.0002, tol, 3_000_000)
            rec = {"section": "relax", "n": n, "target_pressure": p, "method": m, "tol": tol,
                   "converged": r["converged"], "force_evaluations": evals, "wall_time_s": wall,
                   "pressure": r["pressure"], "fmax": r["fmax"], **record.load_span(load0), "trace": trace}
            _log(f"relax n={n} P={p} {m}: evals {evals} conv {r['converged']} P {r['pressure']:.6g}")
            _save(rec)


def section_scaling(ns=(1000, 2000, 5000, 10000, 20000), pressures=(30.0, 3.0, 0.4), method="fire"):
    for p in pressures:
        for n in ns:
            _pack_record("scaling", n, p, method)


def fixed_evals_ms(src, evals=2000, threads=1, pressure=3.0):
    """ms per force evaluation of FIRE on the packing in ``src`` (squeezed 0.02 %),
    for exactly ``evals`` iterations; MPI-aware (prints only on rank 0)."""
    d = load_packing(src)
    rx = Relaxer(li.METHODS["fire"], Disks.of_packing(d), Container(float(d["r_out"]), float(d["r_c"]), 2e5, 2e5),
                 omp_threads=threads, workdir=WORK)
    try:
        s = float(d["radius_scale"]) * 1.0002
        rx.set_radii(s * R_SMALL, s * R_LARGE)
        rx.set_dynamics(pressure)
        t = time.perf_counter()
        rx._cmd([f"minimize 0.0 1e-30 {evals} {evals}"])
        wall = time.perf_counter() - t
        return 1e3 * wall / rx.force_evaluations, rx.force_evaluations, 0 if is_root() else 1
    finally:
        rx.close()


def section_mpi(n=20000, pressure=0.4, evals=2000):
    """Serial vs ``mpiexec -n 2`` (the mpich wheel's) on the same state."""
    import subprocess

    from screening.particles.lammps.runtime import mpiexec

    src = WORK / f"scaling_n{n}_p{pressure}_fire_s1"
    if not (src / "packing.npz").exists():
        src = _pack_record("scaling", n, pressure, "fire")
    code = ("from benchmarks.perf import bench_particles as b; "
            "ms, ev, rank = b.fixed_evals_ms(%r, %d); rank == 0 and print('RESULT', ms, ev)"
            % (str(src), evals))
    for ranks in (1, 2):
        load0 = record.loadavg()
        cmd = [sys.executable, "-c", code] if ranks == 1 else [mpiexec(), "-n", "2", sys.executable, "-c",
                                                               code]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=record.child_env()).stdout
        ms, ev = [float(v) for v in out.split("RESULT")[1].split()]
        rec = {"section": "mpi", "n": n, "target_pressure": pressure, "ranks": ranks, "force_evaluations": ev,
               "ms_per_eval": ms, **record.load_span(load0)}
        _log(f"mpi ranks={ranks}: {ms:.3f} ms/eval")
        _save(rec)


def section_omp(n=20000, pressure=0.4, evals=3000):
    """Fixed number of force evaluations with 1 and 2 OpenMP threads (same state)."""
    src = WORK / f"scaling_n{n}_p{pressure}_fire_s1"
    if not (src / "packing.npz").exists():
        src = _pack_record("scaling", n, pressure, "fire")
    d = load_packing(src)
    for threads in (1, 2):
        m = li.METHODS["fire"]
        rx = Relaxer(m, Disks.of_packing(d), Container(float(d["r_out"]), float(d["r_c"]), 2e5, 2e5),
                     omp_threads=threads, workdir=WORK)
        try:
            s = float(d["radius_scale"]) * 1.0002
            rx.set_radii(s * R_SMALL, s * R_LARGE)
            rx.set_dynamics(pressure)
            load0 = record.loadavg()
            t = time.perf_counter()
            rx._cmd([f"minimize 0.0 1e-30 {evals} {evals}"])
            wall = time.perf_counter() - t
            ev = rx.force_evaluations
        finally:
            rx.close()
        rec = {"section": "omp", "n": n, "target_pressure": pressure, "threads": threads,
               "force_evaluations": ev,
               "wall_time_s": wall, "ms_per_eval": 1e3 * wall / ev, **record.load_span(load0)}
        _log(f"omp threads={threads}: {rec['ms_per_eval']:.3f} ms/eval")
        _save(rec)


def _dense_random(n, seed=1):
    """``n`` disks at the paper's density: random sequential positions (φ 0.4) with
    the radii grown to φ ≈ 0.84 — as many contacts per disk as a packing, so a fair
    stage for the cost of one force evaluation (the disks do not move)."""
    from screening.particles.packing.initial import initial_configuration

    p = PackParams(n=n, pressure=1.0, seed=seed).resolved()
    ids, types, r0, x, s = initial_configuration(p)
    return ids, types, 1.45 * s * r0, x, p.r_out, p.r_c


# engines of the cost table: (label, method, pair override); None = the method's own
COST_ENGINES = [
    ("native pair + native boundary (fire)", "fire", None),
    ("gran/hertz/history + Python callback (fire-gran)", "fire-gran", None),
    ("native pair + Python callback", "fire", "callback"),
    ("gran/hertz/history + native boundary", "fire-gran", "native"),
    ("lepton/sphere + Python callback (fire-lepton)", "fire-lepton", None),
]


def section_cost(ns=(20000, 45000, 80000), steps=300):
    """ms per force evaluation of each engine on the same dense configuration (no
    motion: pair + boundary + fixes only), with ``lj/cut 2.5`` and ``harmonic/cut``
    on the same atoms as references, and the largest force error against numpy."""
    from screening.particles import contacts as C
    from screening.particles.lammps.runtime import new_lammps

    kn = 2e5
    for n in ns:
        ids, types, radius, x, r_out, r_c = _dense_random(n)
        ref = C.contacts(x, radius, Container(r_out, r_c, kn, kn))
        for label, name, boundary in COST_ENGINES:
            m = li.METHODS[name] if boundary is None else dataclasses.replace(li.METHODS[name],
                                                                              boundary=boundary)
            rx = Relaxer(m, Disks(ids, types, radius, x), Container(r_out, r_c, kn, kn), workdir=WORK)
            try:
                rx._cmd(["run 0"])
                load0 = record.loadavg()
                t = time.perf_counter()
                rx._cmd([f"run {steps} pre no post no"])
                ms = 1e3 * (time.perf_counter() - t) / steps
                ids_l = rx.lmp.numpy.extract_atom("id")[:n]
                f = np.asarray(rx.lmp.numpy.extract_atom("f")[:n, :2])[np.argsort(ids_l)]
                err = float(np.abs(f - ref.force).max() / np.abs(ref.force).max())
                engine = dict(rx.engine)
            finally:
                rx.close()
            rec = {"section": "cost", "n": n, "engine": label, "method": name, **engine, "ms_per_eval": ms,
                   "force_rel_error": err, **record.load_span(load0)}
            _log(f"cost n={n} {label}: {ms:.2f} ms/eval, force error {err:.1e}")
            _save(rec)
        data = WORK / f"cost_n{n}.data"
        data.write_text(li.render_data(ids, types, radius, x, box_half=r_out + 2.0))
        for label, pair in (("lj/cut 2.5 (reference)", ["pair_style lj/cut 2.5", "pair_coeff * * 1e-6 1.0"]),
                            ("harmonic/cut (reference)", ["pair_style harmonic/cut",
                                                          "pair_coeff * * 100 1.3"])):
            lmp = new_lammps()
            try:
                for c in ["units lj", "dimension 2", "atom_style sphere", "atom_modify map array",
                          "boundary f f p", "comm_modify vel yes", f"read_data {data}",
                          "set group all mass 1.0",
                          *pair, "neighbor 0.15 bin", "neigh_modify delay 0 every 1 check yes",
                          "fix contact all store/force", "fix e2d all enforce2d", "thermo 0", "run 0"]:
                    lmp.command(c)
                load0 = record.loadavg()
                t = time.perf_counter()
                lmp.command(f"run {steps} pre no post no")
                ms = 1e3 * (time.perf_counter() - t) / steps
            finally:
                lmp.close()
            rec = {"section": "cost", "n": n, "engine": label, "method": None, "ms_per_eval": ms,
                   "force_rel_error": None, **record.load_span(load0)}
            _log(f"cost n={n} {label}: {ms:.2f} ms/eval")
            _save(rec)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    WORK.mkdir(parents=True, exist_ok=True)
    record.RESULTS.mkdir(parents=True, exist_ok=True)
    for name in argv or ["report"]:
        if name == "report":
            render()
        elif name.startswith("relax:"):
            # relax:N:method1,method2[:P1,P2]  (same-state relaxation at N; default P = 30, 3, 0.4)
            parts = name.split(":")
            ps = tuple(float(v) for v in parts[3].split(",")) if len(parts) > 3 else (30.0, 3.0, 0.4)
            section_relax_methods(int(parts[1]), tuple(parts[2].split(",")), ps)
        elif name.startswith("targets:"):
            # targets:key1,key2  (only these of TARGETS, in TARGETS order)
            section_targets(tuple(name.split(":")[1].split(",")))
        elif name.startswith("scaling"):
            # scaling or scaling:N1,N2:P1,P2
            parts = name.split(":")
            ns = tuple(int(v) for v in parts[1].split(",")) if len(parts) > 1 else (1000, 2000, 5000, 10000,
                                                                                    20000)
            ps = tuple(float(v) for v in parts[2].split(",")) if len(parts) > 2 else (30.0, 3.0, 0.4)
            section_scaling(ns, ps)
        else:
            globals()[f"section_{name}"]()
    return 0


if __name__ == "__main__":
    sys.exit(main())
