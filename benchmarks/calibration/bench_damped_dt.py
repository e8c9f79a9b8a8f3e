"""The time step of the step-damped inflation, and its hand-over to FIRE (measured).

The research group relaxes with dt = 1e-5, ~10⁻⁴ of a contact period.  Underdamped
relaxation of a packing after a large, sudden inflation is path-dependent: two runs
whose starting positions differ by 1e-10, or whose time steps differ, can end in
different, equally valid mechanical equilibria.  A state-by-state comparison is
reported (``noise``: rms distance between end states from starts 1e-10 apart;
``state_change``: the same between dt and dt/2) but it is not the criterion — what an
analysis uses is the field's statistics.  The criterion (:func:`accepts`) is:

* the angle-averaged radial displacement profile ``d_r(r)/d0`` (:func:`profile`) of
  dt and dt/2, on the same packings, differs by no more (rms over bins and samples)
  than the profile differs between samples (packings of other seeds, rms over bins
  of the standard deviation across seeds), and
* the same for the pressure after the inflation (relative).

That is, the time step moves the answer less than the choice of sample does.  The
hand-over study runs the same inflations damped to the end and damped until the
avalanche is over (``handover``), then FIRE, and compares end states directly.

Usage: ``python -m benchmarks.calibration.bench_damped_dt [N] [P] [SEEDS]`` (default 2000 0.4 3).
Writes ``benchmarks/results/damped_dt_n<N>_p<P>.json`` and ``.md``.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import record
from screening.analysis.coarse import remove_rigid_rotation
from screening.particles.engine import LammpsError
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams

__all__ = ["distance", "profile", "accepts", "copy_packing", "run_one", "study", "verdicts", "main"]

WORK = Path(os.environ.get("SCREENING_BENCH_WORK", "/tmp/screening-bench-damped"))
DTS = (0.003, 0.002, 0.001, 0.0005)
HANDOVERS = (1e-2, 1e-3)
HANDOVER_DT = 0.002  # the time step of the hand-over runs (the default when the study ran)
PERTURBATION = 1e-10


def distance(xa, xb, x0) -> float:
    """rms over disks of |x_a − x_b|, each with its rigid rotation about x0 removed."""
    da = remove_rigid_rotation(x0, xa)[0]
    db = remove_rigid_rotation(x0, xb)[0]
    return float(np.sqrt(np.mean(np.sum((da - db) ** 2, axis=1))))


def profile(x_before, x_after, r_in, r_out, d0, bins=8) -> np.ndarray:
    """Mean radial displacement per radial bin, over d0 (equal-width bins r_in..r_out)."""
    rho = np.hypot(*x_before.T)
    dr = np.sum((x_after - x_before) * x_before / rho[:, None], axis=1)
    k = np.clip(((rho - r_in) / (r_out - r_in) * bins).astype(int), 0, bins - 1)
    return np.bincount(k, dr, bins) / np.maximum(np.bincount(k, None, bins), 1) / d0


def accepts(profiles_dt, profiles_half, p_dt, p_half) -> dict:
    """The dt criterion on K samples (K >= 2): ``profiles_*`` (K, bins) of d_r(r)/d0,
    ``p_*`` (K,) pressures after the inflation, for dt and dt/2 on the same packings.
    Accepted when both changes are within the sample-to-sample spread."""
    a, h = np.asarray(profiles_dt, float), np.asarray(profiles_half, float)
    pa, ph = np.asarray(p_dt, float), np.asarray(p_half, float)
    if len(a) < 2:
        raise ValueError("the criterion needs at least 2 samples")
    change = float(np.sqrt(np.mean((a - h) ** 2)))
    spread = float(np.sqrt(np.mean(np.var(h, axis=0, ddof=1))))
    p_change = float(np.sqrt(np.mean((pa / ph - 1) ** 2)))
    p_spread = float(np.std(ph, ddof=1) / np.mean(ph))
    return {"profile_change": change, "profile_spread": spread, "pressure_change": p_change,
            "pressure_spread": p_spread, "accepted": bool(change <= spread and p_change <= p_spread)}


def copy_packing(src: Path, dst: Path, perturb: float = 0.0, seed: int = 0) -> Path:
    """A copy of a packing folder, its positions optionally moved by ``perturb``
    (uniform random, each component)."""
    shutil.rmtree(dst, ignore_errors=True)
    dst.mkdir(parents=True)
    for name in ("run.json", "packing.json"):
        shutil.copy(src / name, dst / name)
    with np.load(src / "packing.npz") as z:
        arrays = {k: z[k] for k in z.files}
    if perturb:
        arrays["x"] = arrays["x"] + perturb * np.random.default_rng(seed).uniform(-1, 1, arrays["x"].shape)
    np.savez(dst / "packing.npz", **arrays)
    return dst


def run_one(src, name, params, perturb=0.0):
    folder = copy_packing(src, WORK / name, perturb)
    t = time.perf_counter()
    r = inflate(folder, params, progress=None)
    z = load_inflation(folder)
    prof = profile(z["x_before"], z["x_after"], float(z["r_c"]), float(z["r_out"]), float(z["d0"]))
    return {"x_after": z["x_after"], "x_before": z["x_before"], "wall_s": time.perf_counter() - t,
            "profile": prof,
            "steps": r.get("damped_steps"), "evals": r["force_evaluations"],
            "pressure_after": r["pressure_after"],
            "fmax": r["fmax"], "ke": r.get("ke_after_damped")}


def study(n: int, pressure: float, seed: int, log) -> dict:
    src = WORK / f"pack_n{n}_p{pressure}_s{seed}"
    pack(PackParams(n=n, pressure=pressure, seed=seed), src, progress=None)
    out = {"n": n, "pressure": pressure, "seed": seed, "dt": [], "handover": []}
    runs = {}
    for dt in DTS:
        try:
            runs[dt] = run_one(src, f"dt{dt}", InflateParams(protocol="step-damped", dt=dt, handover=0.0))
        except LammpsError as exc:
            out["dt"].append({"dt": dt, "unstable": str(exc)})
            log(f"N={n} P={pressure} seed={seed} dt={dt}: unstable ({exc})")
            continue
        pert = run_one(src, f"dt{dt}p", InflateParams(protocol="step-damped", dt=dt, handover=0.0),
                       PERTURBATION)
        x0 = runs[dt]["x_before"]
        rms_d = float(np.sqrt(np.mean(np.sum(remove_rigid_rotation(x0, runs[dt]["x_after"])[0] ** 2,
                                             axis=1))))
        row = {"dt": dt, "steps": runs[dt]["steps"], "wall_s": runs[dt]["wall_s"],
               "profile": runs[dt]["profile"].tolist(),
               "pressure_after": runs[dt]["pressure_after"], "fmax": runs[dt]["fmax"], "ke": runs[dt]["ke"],
               "rms_displacement": rms_d, "noise": distance(runs[dt]["x_after"], pert["x_after"], x0),
               "pressure_after_perturbed": pert["pressure_after"]}
        out["dt"].append(row)
        log(f"N={n} P={pressure} seed={seed} dt={dt}: {row['steps']} steps {row['wall_s']:.1f} s "
            f"P_after {row['pressure_after']:.4g} noise {row['noise']:.3g} rms d {rms_d:.3g}")
    for row in out["dt"]:
        dt, half = row["dt"], row["dt"] / 2
        if dt in runs and half in runs:
            row["state_change"] = distance(runs[dt]["x_after"], runs[half]["x_after"], runs[dt]["x_before"])
    ref = runs[HANDOVER_DT]
    for h in HANDOVERS:
        r = run_one(src, f"h{h}", InflateParams(protocol="step-damped", dt=HANDOVER_DT, handover=h))
        row = {"handover": h, "damped_steps": r["steps"], "evals": r["evals"], "wall_s": r["wall_s"],
               "pressure_after": r["pressure_after"], "fmax": r["fmax"],
               "distance_to_all_damped": distance(r["x_after"], ref["x_after"], ref["x_before"]),
               "all_damped_steps": ref["steps"], "all_damped_wall_s": ref["wall_s"], "dt": HANDOVER_DT}
        out["handover"].append(row)
        log(f"N={n} P={pressure} seed={seed} handover={h}: {r['steps']} damped steps + FIRE, "
            f"{r['wall_s']:.1f} s (all damped {ref['wall_s']:.1f} s), distance "
            f"{row['distance_to_all_damped']:.3g}")
    return out


def verdicts(res) -> list[dict]:
    """The criterion of :func:`accepts` for every dt whose dt/2 ran stably on all samples."""
    out = []
    for dt in DTS:
        rows = [{r["dt"]: r for r in s["dt"]} for s in res]
        if all(dt in r and dt / 2 in r and "unstable" not in r[dt] and "unstable" not in r[dt / 2]
               for r in rows):
            v = accepts([r[dt]["profile"] for r in rows], [r[dt / 2]["profile"] for r in rows],
                        [r[dt]["pressure_after"] for r in rows], [r[dt / 2]["pressure_after"] for r in rows])
            out.append({"dt": dt, **v})
        elif any(dt in r and "unstable" in r[dt] for r in rows):
            out.append({"dt": dt, "accepted": False, "unstable": True})
    return out


def main(argv):
    n = int(argv[1]) if len(argv) > 1 else 2000
    pressure = float(argv[2]) if len(argv) > 2 else 0.4
    seeds = int(argv[3]) if len(argv) > 3 else 3
    log = lambda m: print(m, flush=True)  # noqa: E731
    t0 = time.time()
    res = [study(n, pressure, s, log) for s in range(1, seeds + 1)]
    ver = verdicts(res)
    meta = {**record.header(), "perturbation": PERTURBATION, "dts": DTS, "handovers": HANDOVERS,
            "wall_s": time.time() - t0}
    tag = f"n{n}_p{pressure}"
    lines = [f"# step-damped: time step and hand-over to FIRE (N = {n}, P = {pressure}, {seeds} seeds)", "",
             f"Machine: {record.machine_line(meta['machine'])} (wall times carry that load). Generated by "
             "`python -m benchmarks.calibration.bench_damped_dt`; the criterion is in its docstring.", "",
             "## The criterion: does dt -> dt/2 move the profile d_r(r)/d0 and the pressure after more than "
             "changing the sample does?", "",
             "| dt | profile change (dt vs dt/2) | profile spread over samples | P-after change | "
             "P-after spread | accepted |", "|---|---|---|---|---|---|"]
    for v in ver:
        if v.get("unstable"):
            lines.append(f"| {v['dt']:g} | unstable (LAMMPS lost atoms) | | | | no |")
        else:
            lines.append(f"| {v['dt']:g} | {v['profile_change']:.3g} | {v['profile_spread']:.3g} | "
                         f"{v['pressure_change']:.3g} | {v['pressure_spread']:.3g} | {v['accepted']} |")
    lines += ["", "## Runs (state distances: rms over disks, rigid rotation removed)", "",
              "| seed | dt | steps | wall [s] | P after | P after (start moved 1e-10) | rms d | "
              "end-state distance, start moved 1e-10 | end-state distance, dt vs dt/2 |",
              "|---|---|---|---|---|---|---|---|---|"]
    for s in res:
        for r in s["dt"]:
            if "unstable" in r:
                lines.append(f"| {s['seed']} | {r['dt']:g} | unstable (LAMMPS lost atoms) | | | | | | |")
                continue
            lines.append(f"| {s['seed']} | {r['dt']:g} | {r['steps']} | {r['wall_s']:.1f} | "
                         f"{r['pressure_after']:.4g} | {r['pressure_after_perturbed']:.4g} | "
                         f"{r['rms_displacement']:.3g} | {r['noise']:.3g} | "
                         f"{r.get('state_change', float('nan')):.3g} |")
    lines += ["", f"## Hand-over to FIRE after the avalanche (dt {HANDOVER_DT:g})", "",
              "| seed | handover [P d̄] | damped steps | wall [s] | all-damped steps | all-damped wall [s] | "
              "distance to the all-damped end state | rms d |", "|---|---|---|---|---|---|---|---|"]
    for s in res:
        rms = next(r["rms_displacement"] for r in s["dt"] if r["dt"] == HANDOVER_DT)
        for r in s["handover"]:
            lines.append(f"| {s['seed']} | {r['handover']:g} | {r['damped_steps']} | {r['wall_s']:.1f} | "
                         f"{r['all_damped_steps']} | {r['all_damped_wall_s']:.1f} | "
                         f"{r['distance_to_all_damped']:.3g} | {rms:.3g} |")
    record.write_result(f"damped_dt_{tag}", {**meta, "verdicts": ver, "studies": res}, lines)


if __name__ == "__main__":
    main(sys.argv)
