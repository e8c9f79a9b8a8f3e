"""The protocol study's runs in flight (:mod:`benchmarks.studies.protocols`): the damped
inflations that creep for longer than a session are recorded from their checkpoints
(:func:`inflight`) and relaxed from there to rest by FIRE (:func:`rest`), each field
analysed by the study's estimator, into ``inflight.json`` of the study's results folder.
Every function takes that folder (``out``) and the work folder (``work``) explicitly."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from benchmarks.studies.protocol_tables import paper_delta_chi2
from screening.analysis.kappa import read_inflation
from screening.errors import ParameterError
from screening.pipelines.sweep import analyse, table_row
from screening.provenance import versions, write_json, write_npz

__all__ = ["log", "inflight_record", "analyse_inflation", "inflight", "rest"]


def log(msg):
    """One progress line, stamped with the time."""
    print(f"[protocols {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def inflight_record(out: Path) -> dict:
    """``out/inflight.json``: run key → its in-flight entries ({} before the first)."""
    path = out / "inflight.json"
    return json.loads(path.read_text()) if path.exists() else {}


def analyse_inflation(folder, source, seed, log_key):
    """``analyse`` of an inflation ``source`` (folder or ``.npz``) into ``folder``, with
    the rattlers left out; where that leaves radial bins without a load-bearing disk (an
    inflation that unjammed a region) all disks are analysed instead.  Returns the κ
    estimate and whether rattlers were excluded."""
    try:
        return analyse(read_inflation(source), folder, bootstrap=200, fe_check=False, seed=seed), True
    except ParameterError as exc:
        log(f"{log_key}: {exc}; analysing all disks, rattlers included")
        return analyse(read_inflation(source, exclude_rattlers=False), folder, bootstrap=200, fe_check=False,
                       seed=seed), False


def _field_record(out, x_before, x_after, pk, kn_wall, by, key, step) -> dict:
    """The κ analysis of the displacement ``x_after − x_before`` of the packing ``pk``
    (``packing.npz``) with its central disk inflated by ``by``, ``step`` steps of damped
    dynamics after the inflation: the arrays ``analyse`` reads are written to
    ``out/inflation.npz``, its result to ``out/kappa.json``."""
    out.mkdir(exist_ok=True)
    r_c = float(pk["r_c"])
    write_npz(out / "inflation.npz", ids=pk["ids"], x_before=x_before, x_after=x_after, radius=pk["radius"],
              r_c=r_c, r_c_after=r_c * (1 + by), r_out=float(pk["r_out"]), d0=by * r_c, kn=float(pk["kn"]),
              kn_wall=kn_wall, step=step)
    k, excluded = analyse_inflation(out, out / "inflation.npz", int(pk["seed"]), key)
    row = table_row(len(pk["radius"]), float(pk["target_pressure"]), 0, int(pk["seed"]),
                    {"pressure": float(pk["pressure"]), "pressure_wall": None, "phi": None, "z": None}, k)
    keep = ("model", "kappa2_fit", "kappa2_fit_err", "kappa2_dipole", "kappa2_dipole_err", "chi2_dof_elastic",
            "r_p_two_zone", "r_p_two_zone_err", "p_two_zone")
    rec = {"row": {m: row[m] for m in keep}, "rattlers_excluded": excluded,
           "profile": {m: k["profile"][m] for m in ("r", "d_r", "d_r_err", "count")},
           "r_in": k["r_in"], "r_out": k["r_out"], "d0": k["d0"], "versions": versions()}
    rec["paper_delta_chi2"] = paper_delta_chi2(rec)
    return rec


def inflight(out: Path, work: Path) -> Path:
    """Append the state of every unfinished damped inflation under ``work`` (from its
    last checkpoint, judged in numpy) to ``out/inflight.json``, with the κ analysis of that
    snapshot, a field not at rest: a damped run near jamming can creep for longer than a
    session, and its course is a result too."""
    from screening.particles.contacts import summary
    from screening.particles.container import Container

    rec = inflight_record(out)
    for folder in sorted(work.glob("n*_step-damped_*")):
        state = folder / "inflation_state.npz"
        if (out / "runs" / f"{folder.name}.json").exists() or not state.exists():
            continue
        runs = rec.get(folder.name, [])
        with np.load(state) as z, np.load(folder / "packing.npz") as pk:
            ident = json.loads(str(z["identity"]))
            if str(z["phase"]) != "damped" or (runs and runs[-1]["step"] == int(z["step"])
                                               and "snapshot" in runs[-1]):
                continue
            s = summary(z["x"], pk["radius"], Container(float(pk["r_out"]), float(pk["r_c"]) * (1 + ident["by"]),
                                                        float(pk["kn"]), float(ident["kn_wall"]))).to_dict()
            entry = {"step": int(z["step"]), "pressure": s["pressure"], "fmax": s["fmax"],
                     "ke": 0.5 * float(np.mean(np.sum(z["v"] ** 2, axis=1))),
                     "rattlers": s["n_rattlers"] / len(pk["radius"]), "wall_time_s": float(z["wall_time_s"]),
                     "pressure_before": float(pk["pressure"]), "dt": ident["dt"],
                     "handover": ident["handover"],
                     "kn_wall_factor": float(ident["kn_wall"]) / float(pk["kn"])}
            log(f"{folder.name}: analysing the snapshot at step {entry['step']}")
            # the field not at rest (max|F| above), as a looser stop of the dynamics would leave it
            entry["snapshot"] = _field_record(folder / "snapshot", z["x_before"], z["x"], pk,
                                              float(ident["kn_wall"]), float(ident["by"]), folder.name,
                                              entry["step"])
        _store(out, folder.name, lambda runs: runs[:-1] + [entry]
               if runs and runs[-1]["step"] == entry["step"] else runs + [entry])
    return out / "inflight.json"


def _store(out, key, update) -> Path:
    """Replace ``inflight.json[key]`` by ``update(old list)``, read just before the write:
    ``inflight`` and ``rest`` may run at once."""
    rec = inflight_record(out)
    rec[key] = update(rec.get(key, []))
    return write_json(out / "inflight.json", rec)


def rest(out: Path, work: Path, keys=None) -> Path:
    """FIRE from the last in-flight snapshot of each unfinished damped run (or of the runs
    ``keys``) to rest, max|F| < the packing's force tolerance, and the κ analysis of that
    state, into the snapshot's ``inflight.json`` entry (``"rest"``): does what the
    snapshot shows survive when the creep is cut short by an energy minimisation?"""
    from screening.particles.contacts import summary
    from screening.particles.container import Container
    from screening.particles.inflation.driver import relax_state

    for key, entries in sorted(inflight_record(out).items()):
        e = entries[-1]
        if (keys and key not in keys) or "snapshot" not in e or "rest" in e or not (work / key).exists():
            continue
        folder = work / key
        with np.load(folder / "snapshot" / "inflation.npz") as z:
            snap = dict(z)
        if int(snap["step"]) != e["step"]:
            raise RuntimeError(f"{folder}/snapshot holds step {int(snap['step'])}, inflight.json {e['step']}")
        log(f"{key}: FIRE from the snapshot at step {e['step']} to rest")
        relaxed = relax_state(folder, snap["x_after"], float(snap["r_c_after"]), float(snap["kn_wall"]),
                              progress=log)
        x, wall = relaxed["x"], relaxed["wall_time_s"]
        with np.load(folder / "packing.npz") as pk:
            s = summary(x, pk["radius"], Container(float(pk["r_out"]), float(snap["r_c_after"]), float(pk["kn"]),
                                                   float(snap["kn_wall"]))).to_dict()
            r = _field_record(folder / "snapshot_rest", snap["x_before"], x, pk, float(snap["kn_wall"]),
                              float(snap["d0"]) / float(snap["r_c"]), key, e["step"])
            n = len(pk["radius"])
        done = {**r, "from_step": e["step"], "pressure": s["pressure"], "fmax": s["fmax"],
                "rattlers": s["n_rattlers"] / n, "wall_time_s": wall,
                "evaluations": relaxed["force_evaluations"], "force_tol": relaxed["force_tol"]}
        _store(out, key, lambda runs: [{**f, "rest": done} if f["step"] == e["step"] else f for f in runs])
        log(f"{key}: at rest P {s['pressure']:.3g}, kappa2 fit {r['row']['kappa2_fit']:.3g}, {wall:.0f} s")
    return out / "inflight.json"
