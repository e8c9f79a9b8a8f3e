"""Issue 12's wall-time targets of the particle runs, measured
(``python -m benchmarks.perf.bench_particles targets``, resumable), and the measured
sweep's N = 45 000 packing rebuilt from the shipped files (:func:`sweep_packing`, also
used by the protocol study).  Records go to ``benchmarks/results/particles_targets.json``."""

from __future__ import annotations

import json
import shutil
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_report import TARGETS_JSON, render
from benchmarks.perf.particles_work import WORK
from benchmarks.perf.particles_work import log as _log
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.driver import pack
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.relax import relax
from screening.provenance import versions, write_json

__all__ = ["TARGETS", "DAMPED_HANDOVER", "sweep_packing", "section_targets"]


# (key, what, n, pressure, target_s): issue 12's targets, wall time on this machine
TARGETS = [
    ("step45k-sweep", "one-step 25% inflation N=45000 P=0.1, FIRE to 1e-6, from the measured sweep's packing",
     45000, 0.1, 900.0),
    ("pack45k", "pack N=45000 P=0.1 (first half of a sweep's low-pressure task)", 45000, 0.1, None),
    ("step45k", "one-step 25% inflation N=45000 P=0.1, FIRE to 1e-6", 45000, 0.1, 900.0),
    ("damped45k-sweep", "one-step 25% inflation N=45000 P=0.1, the group's damped dynamics (step-damped) "
     "handing over to FIRE after the avalanche, to max|F| < 1e-6, from the measured sweep's packing",
     45000, 0.1, 1800.0),
    ("pack80k", "pack N=80000 P=0.4 to max|F|<1e-6, |P/P_t-1|<1%", 80000, 0.4, 900.0),
    ("pack80k-pressure", "pack N=80000 P=0.4 to max|F|<1e-6, |P/P_t-1|<1%, one pressure-controlled "
     "FIRE minimisation (prepare='pressure')", 80000, 0.4, 900.0),
    ("task45k", "sweep low-pressure task N=45000 P=0.1: pack + 5-stage inflation", 45000, 0.1, 900.0),
    ("step80k-newton", "one-step 25% inflation N=80000 P=0.4, FIRE to max|F| 1e-3 then the Newton finish to "
     "1e-6 (step-fire, finish='newton'), from the pack80k-pressure packing", 80000, 0.4, 300.0),
    ("step45k-newton", "one-step 25% inflation N=45000 P=0.1, FIRE to max|F| 1e-3 then the Newton finish to "
     "1e-6 (step-fire, finish='newton'), from the measured sweep's packing", 45000, 0.1, 300.0),
]


def _target_done():
    return json.loads(TARGETS_JSON.read_text()) if TARGETS_JSON.exists() else []


def _target_save(rec):
    recs = [r for r in _target_done() if r["key"] != rec["key"]] + [rec]
    record.write_result(TARGETS_JSON.stem, recs, folder=TARGETS_JSON.parent)


def sweep_packing(n, pressure, sample=0):
    """The measured sweep's packing of (N, P, sample), rebuilt from the shipped files.

    The sweep keeps the positions (``screening/data/large_N*_P*.npz``, float32) and the
    packing summary (seed, radius scale); the disk types follow from the seed exactly
    as :func:`screening.particles.packing.initial.initial_configuration` draws them.  float32 positions
    are ~1e-5 off, a tenth of a Hertz overlap at P = 0.1, so the state is relaxed
    again (FIRE to 1e-6) before use; returns ``(folder, relax_evaluations, wall_s)``.
    """
    from screening.particles import contacts as C
    from screening import runfolder

    root = record.ROOT
    task = record.RESULTS / f"sweep_N{n}" / "tasks" / f"P{pressure:g}_s{sample}"
    summ = json.loads((task / "packing.json").read_text())
    with np.load(root / "screening" / "data" / f"large_N{n}_P{pressure:g}.npz") as z:
        x = z["x_before"].astype(float)
        assert int(z["seed"]) == summ["seed"]
    rng = np.random.default_rng(summ["seed"])
    types = np.where(rng.permutation(n) < n // 2, li.SMALL, li.LARGE)
    s = summ["radius_scale"]
    radius = np.where(types == li.SMALL, R_SMALL, R_LARGE) * s
    ids = np.arange(1, n + 1)
    folder = WORK / f"sweep_packing_N{n}_P{pressure:g}_s{sample}"
    params = summ["parameters"]
    if not (folder / "packing.npz").exists():
        m = li.METHODS["fire"]
        rx = Relaxer(m, Disks(ids, types, radius, x),
                     Container(summ["r_out"], summ["r_c"], summ["kn"], summ["kn_wall"]), workdir=WORK)
        try:
            rx.set_dynamics(pressure)
            t = time.perf_counter()
            r = relax(rx, params["force_tol"], 5_000_000, label="re-relax sweep packing",
                      progress=lambda m: _log(m))
            wall = time.perf_counter() - t
            x, radius = rx.gather()
            evals = rx.force_evaluations
        finally:
            rx.close()
        if not r.converged:
            raise RuntimeError("the rebuilt sweep packing did not relax")
        c = C.summary(x, radius, Container(summ["r_out"], summ["r_c"], summ["kn"], summ["kn_wall"]))
        folder.mkdir(parents=True, exist_ok=True)
        write_json(folder / "relax.json", {"force_evaluations": evals, "wall_time_s": wall, **c.to_dict()})
        from screening.provenance import write_npz

        write_npz(folder / "packing.npz", ids=ids, types=types, x=x, radius=radius, r_out=summ["r_out"],
                  r_c=summ["r_c"], kn=summ["kn"], kn_wall=summ["kn_wall"], pressure=c.pressure)
        write_json(folder / "run.json", {"kind": "pack", "parameters": runfolder.jsonable(params),
                                         "status": "done", "versions": versions()})
    info = json.loads((folder / "relax.json").read_text())
    return folder, info["force_evaluations"], info["wall_time_s"]


def _step_from_sweep(n, pressure):
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams

    folder, ev0, wall0 = sweep_packing(n, pressure)
    r = inflate(folder, InflateParams(by=0.25, stages=1),
                progress=lambda m: _log(m) if "step" not in m else None)
    info = json.loads((folder / "relax.json").read_text())
    return r["wall_time_s"], r["force_evaluations"], {
        "pressure_before": r["pressure_before"], "pressure_after": r["pressure_after"], "fmax": r["fmax"],
        "stages": 1, "engine": r["engine"], "re_relax_evaluations": ev0, "re_relax_wall_s": wall0,
        "re_relax_pressure": info["pressure"]}


# the damped target hands over to FIRE after the avalanche (benchmarks.calibration.bench_damped_dt
# shows that this ends where the all-damped run ends)
DAMPED_HANDOVER = 1e-2


def _damped_from_sweep(n, pressure):
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams

    src, _, _ = sweep_packing(n, pressure)
    folder = WORK / f"damped_N{n}_P{pressure}"
    if not (folder / "packing.npz").exists():
        folder.mkdir(parents=True, exist_ok=True)
        for name in ("run.json", "packing.npz"):
            shutil.copy(src / name, folder / name)
    r = inflate(folder, InflateParams(by=0.25, protocol="step-damped", handover=DAMPED_HANDOVER),
                progress=_log)
    return r["wall_time_s"], r["force_evaluations"], {
        "pressure_before": r["pressure_before"], "pressure_after": r["pressure_after"], "fmax": r["fmax"],
        "stages": 1, "engine": r["engine"], "protocol": "step-damped", "damped_steps": r["damped_steps"],
        "handover": DAMPED_HANDOVER, "handover_at": r["handover_at"],
        "ke_after_damped": r.get("ke_after_damped")}


def _step_newton(n, pressure):
    """The one-step inflation finished by Newton, on a copy of the ``pack80k-pressure``
    packing at N = 80 000, else of the measured sweep's packing (a finished copy is
    reused: its recorded wall time and evaluations)."""
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams

    src = WORK / f"target_pack_n{n}_p{pressure}_pressure" if n == 80000 else sweep_packing(n, pressure)[0]
    folder = WORK / f"target_step_n{n}_p{pressure}_newton"
    if not (folder / "packing.npz").exists():
        shutil.copytree(src, folder, dirs_exist_ok=True)
    r = inflate(folder, InflateParams(by=0.25, protocol="step-fire", finish="newton"),
                progress=lambda m: _log(m) if "step" not in m else None)
    return r["wall_time_s"], r["force_evaluations"], {
        "pressure_before": r["pressure_before"], "pressure_after": r["pressure_after"], "fmax": r["fmax"],
        "stages": 1, "engine": r["engine"], "protocol": "step-fire", "finish": "newton",
        "evaluations_equivalent": r.get("evaluations_equivalent"), "newton": r.get("newton"),
        # a reused inflation: the load of this call is not the run's; its own (at its end) is
        "reused_inflation": r["reused"], "run_loadavg_end": r.get("loadavg")}


def section_targets(keys=None):
    """Run each of :data:`TARGETS` not yet in ``particles_targets.json`` (resumable: a
    killed pack or inflation resumes from its folder under WORK)."""
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams
    # an unfinished target (recorded as a lower bound) resumes from its folder
    done = {r["key"] for r in _target_done() if r.get("finished", True)}
    progress = lambda m: _log(m) if "step" not in m else None  # noqa: E731
    for key, what, n, pressure, target in TARGETS:
        if key in done or (keys and key not in keys):
            continue
        load0 = record.loadavg()
        t = time.perf_counter()
        pk = WORK / f"target_pack_n{n}_p{pressure}"
        if key == "step45k-sweep":
            measured, evals, extra = _step_from_sweep(n, pressure)
        elif key == "damped45k-sweep":
            measured, evals, extra = _damped_from_sweep(n, pressure)
        elif key in ("step80k-newton", "step45k-newton"):
            measured, evals, extra = _step_newton(n, pressure)
        elif key.startswith("pack"):
            prepare = "pressure" if key.endswith("-pressure") else "search"
            if prepare != "search":
                pk = WORK / f"target_pack_n{n}_p{pressure}_{prepare}"
            r = pack(PackParams(n=n, pressure=pressure, seed=1, prepare=prepare), pk, progress=progress)
            measured, evals = r["wall_time_s"], r["force_evaluations"]
            extra = {"pressure_reached": r["pressure"], "fmax": r["fmax"], "phi": r["phi"], "z": r["z"],
                     "stages": r["stages"], "reused_packing": r["reused"], "prepare": prepare}
        else:
            rp = pack(PackParams(n=n, pressure=pressure, seed=1), pk, progress=progress)
            folder = WORK / f"target_{key}"
            if not (folder / "packing.npz").exists():
                shutil.copytree(pk, folder, dirs_exist_ok=True)
            stages = 1 if key.startswith("step") else 5
            r = inflate(folder, InflateParams(by=0.25, stages=stages), progress=progress)
            measured, evals = r["wall_time_s"], r["force_evaluations"]
            extra = {"pressure_before": r["pressure_before"], "pressure_after": r["pressure_after"],
                     "fmax": r["fmax"], "stages": stages}
            if key.startswith("task"):
                measured += rp["wall_time_s"]
                evals += rp["force_evaluations"]
                extra["pack_wall_time_s"] = rp["wall_time_s"]
        rec = {"key": key, "what": what, "n": n, "pressure": pressure, "measured_s": measured,
               "target_s": target, "force_evaluations": int(evals),
               "method": "damped" if key.startswith("damped") else "fire",
               **record.load_span(load0),
               "elapsed_s": time.perf_counter() - t, **record.header(), **extra}
        _log(f"target {key}: {measured:.0f} s (target {target}), {evals} evaluations")
        _target_save(rec)
        render()
