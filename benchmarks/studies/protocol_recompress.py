"""The protocol study's recompressed states (:mod:`benchmarks.studies.protocols`).

The group's damped dynamics after the inflation let a packing near jamming creep
towards unjamming: at rest its pressure can lie decades below the target.  Is the
response it shows that of the inflation, or of the lost pressure?  :func:`recompress`
takes each finished ``step-damped`` run's state at rest — or, for a run still creeping,
the FIRE rest of its last in-flight snapshot (:func:`protocol_inflight.rest`) — and
brings it back to the packing's target pressure by the pressure-controlled minimisation (positions and one
common radius scale, :func:`screening.particles.packing.pressure.relax_to_pressure`),
wall and grown central disk fixed, and analyses the displacement from the packing to
that state with the study's estimator, into ``recompressed.json`` of the study's
results folder, beside the state at rest.  :func:`recompressed_lines` is the report's
table of both.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np

from benchmarks import record
from benchmarks.studies.protocol_inflight import analyse_inflation, inflight_record, log
from benchmarks.studies.protocol_tables import paper_delta_chi2
from screening.particles.contacts import summary
from screening.particles.engine import Relaxer
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.run import Source, finished_packing
from screening.particles.lammps.input import SMALL
from screening.particles.packing.params import R_LARGE, R_SMALL
from screening.particles.packing.pressure import relax_to_pressure
from screening.pipelines.sweep import table_row
from screening.provenance import versions, write_json, write_npz

__all__ = ["recompress", "recompress_state", "recompressed_lines", "recompressed_record"]

KEEP = ("model", "kappa2_fit", "kappa2_fit_err", "kappa2_dipole", "kappa2_dipole_err", "chi2_dof_elastic")


def recompressed_record(out: Path) -> dict:
    """``out/recompressed.json``: run key → its recompressed state ({} before the first)."""
    path = out / "recompressed.json"
    return json.loads(path.read_text()) if path.exists() else {}


def recompress_state(folder: Path, pressure: float, state: Path | None = None,
                     max_evals: int = 5_000_000) -> dict:
    """The inflation of the packing in ``folder`` (its ``inflation.npz``, or that in the
    folder ``state``) brought from its end state to ``pressure`` (virial, force/length)
    by the pressure-controlled minimisation at the packing's force tolerance: ``x`` and
    ``radius`` of the new state, its numpy summary, the radius factor over the
    packing's radii and the cost."""
    pp = finished_packing(folder, "folder")[1]
    source = Source.load(folder, pp)
    z = load_inflation(state or folder)
    radius = source.arrays["radius"]
    container = source.container(float(z["r_c_after"]), float(z["kn_wall"]))
    s0 = float(radius[source.arrays["types"] == SMALL][0] / R_SMALL)
    rx = Relaxer(pp.method_spec, source.disks(z["x_after"], radius), container, pp.omp_threads,
                 workdir=folder, progress=log)
    t = time.perf_counter()
    try:
        rx.set_dynamics(pressure)
        r = relax_to_pressure(rx, s0, pressure, pp.force_tol, pp.pressure_tol, (R_SMALL, R_LARGE),
                              max_evals, label=f"recompress {folder.name}", progress=log)
        if not r.converged:
            raise RuntimeError(f"{folder}: the recompression did not converge in {max_evals} evaluations")
        x, radius_new = rx.gather()
        evals = rx.force_evaluations
    finally:
        rx.close()
    return {"x": x, "radius": radius_new, "summary": summary(x, radius_new, container),
            "scale": r.s / s0, "force_evaluations": int(evals), "wall_time_s": time.perf_counter() - t}


def _analysed(folder: Path, state: dict, seed: int, key: str) -> dict:
    """The κ analysis of the displacement from the packing to ``state``, recompressed
    from the inflation in ``folder``, into ``folder/recompressed``."""
    z = load_inflation(folder)
    out = folder / "recompressed"
    out.mkdir(exist_ok=True)
    write_npz(out / "inflation.npz", ids=z["ids"], x_before=z["x_before"], x_after=state["x"],
              radius=z["radius"], radius_after=state["radius"], r_c=float(z["r_c"]),
              r_c_after=float(z["r_c_after"]), r_out=float(z["r_out"]), d0=float(z["r_c_after"] - z["r_c"]),
              kn=float(z["kn"]), kn_wall=float(z["kn_wall"]))
    k, excluded = analyse_inflation(out, out / "inflation.npz", seed, key)
    s = state["summary"]
    row = table_row(len(z["radius"]), s.pressure, 0, seed, {"pressure": s.pressure, "pressure_wall": None,
                                                              "phi": None, "z": None}, k)
    rec = {"row": {m: row[m] for m in KEEP}, "rattlers_excluded": excluded,
           "profile": {m: k["profile"][m] for m in ("r", "d_r", "d_r_err", "count")},
           "r_in": k["r_in"], "r_out": k["r_out"], "d0": k["d0"]}
    rec["paper_delta_chi2"] = paper_delta_chi2(rec)
    return rec


def _candidates(out: Path, work: Path) -> list[tuple[str, Path, dict]]:
    """(key, folder of the state at rest, run-like record) of every central-disk
    ``step-damped`` run with its folder under ``work``: the finished runs, and the FIRE
    rests of the in-flight snapshots of those still creeping (key ``…@rest<step>``)."""
    found = []
    for path in sorted((out / "runs").glob("*_step-damped_*.json")):
        run = json.loads(path.read_text())
        if run.get("by") is not None and (work / run["key"] / "inflation.npz").exists():
            found.append((run["key"], work / run["key"], run))
    for key, entries in sorted(inflight_record(out).items()):
        e = entries[-1]
        folder = work / key / "snapshot_rest"
        if "rest" in e and (folder / "inflation.npz").exists():
            with np.load(folder / "inflation.npz") as z:
                if int(z["step"]) != e["step"]:  # an older rest than the record's
                    continue
            pk = json.loads((work / key / "packing.json").read_text())
            found.append((f"{key}@rest{e['step']}", folder,
                          {"key": key, "n": pk["n"], "pressure_target": pk["target_pressure"], "seed": pk["seed"],
                           "pressure_after": e["rest"]["pressure"], "row": e["rest"]["row"]}))
    return found


def recompress(out: Path, work: Path, keys=None) -> Path:
    """Recompress every state at rest of :func:`_candidates` (or those of the runs
    ``keys``) not yet in ``recompressed.json``, one at a time, each written as soon as it
    is done."""
    for key, state_folder, run in _candidates(out, work):
        folder = work / run["key"]
        if (keys and run["key"] not in keys) or key in recompressed_record(out):
            continue
        log(f"{key}: recompressing the state at rest (P {run['pressure_after']:.3g}) "
            f"to {run['pressure_target']:g}")
        state = recompress_state(folder, float(run["pressure_target"]), state_folder)
        s = state["summary"]
        rec = {**_analysed(state_folder, state, int(run["seed"]), key), "run": run["key"], "n": run["n"],
               "seed": run["seed"],
               "pressure_at_rest": run["pressure_after"], "row_at_rest": run["row"],
               "pressure": s.pressure, "fmax": s.fmax,
               "rattlers": s.n_rattlers / len(state["radius"]), "radius_factor": state["scale"],
               "force_evaluations": state["force_evaluations"], "wall_time_s": state["wall_time_s"],
               "machine": record.machine(), "versions": versions()}
        done = recompressed_record(out)
        done[key] = rec
        write_json(out / "recompressed.json", done)
        log(f"{key}: recompressed, P {s.pressure:.4g}, radii x {state['scale']:.6f}, kappa2 fit "
            f"{rec['row']['kappa2_fit']:.3g} (at rest {run['row']['kappa2_fit']:.3g}), "
            f"{state['force_evaluations']} evaluations, {state['wall_time_s']:.0f} s")
    return out / "recompressed.json"


def _kappa(row, m) -> str:
    return f"({row[f'kappa2_{m}'] * 1e4:.1f} ± {row[f'kappa2_{m}_err'] * 1e4:.1f})e-4"


def recompressed_lines(done: dict) -> list[str]:
    """The report's section: each recompressed state beside its state at rest."""
    cells, fits, amplitudes = [], [], []
    for key, c in sorted(done.items()):
        at_rest = c["row_at_rest"]
        cells.append([c["run"], "in flight, FIRE rest" if "@rest" in key else "finished",
                      f"{c['pressure_at_rest']:.2g} → {c['pressure']:.3g}",
                      f"{c['radius_factor'] - 1:+.2e}", _kappa(at_rest, "fit"), _kappa(c["row"], "fit"),
                      _kappa(at_rest, "dipole"), _kappa(c["row"], "dipole"), at_rest["model"], c["row"]["model"],
                      c["force_evaluations"]])
        fits.append(c["row"]["kappa2_fit"] - at_rest["kappa2_fit"])
        # the run key names the amplitude (a preparation may follow it: ``…_by0.25_group-fast``)
        amplitudes.append(re.search(r"_by([0-9.]+)", c["run"]).group(1))
    if not cells:
        return []
    lines = ["## The state at rest against the same state recompressed", "",
             "`python -m benchmarks.studies.protocols recompress`: each step-damped run's state at rest (its "
             "end, or the FIRE rest of the last snapshot of a run still creeping) brought back to the "
             "packing's target pressure by the pressure-controlled minimisation (positions and one common "
             "radius scale; wall and grown central disk fixed), the displacement from the packing analysed by "
             "the same estimator.", ""]
    lines += record.table(["run", "state at rest", "P at rest → recompressed", "radius factor − 1",
                           "κ² fit at rest", "κ² fit recompressed", "κ² dipole at rest", "κ² dipole recompressed",
                           "verdict at rest", "recompressed", "evaluations"], cells)
    fits, amplitudes = np.array(fits), np.array(amplitudes)
    means = [f"{np.mean(fits[amplitudes == a]):.2e} over {np.sum(amplitudes == a)} state(s) at by = {a}"
             for a in sorted(set(amplitudes))]
    lines += ["", "Mean change of κ² by the fit, recompressed − at rest: " + "; ".join(means) + ".", ""]
    return lines
