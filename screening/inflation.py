"""Inflate the central disk of a packing and record the displacement field.

The central disk radius goes from ``r_c`` to ``r_c (1 + by)`` (the paper: ``by = 0.25``)
in ``stages`` equal steps, each relaxed to the packing's force tolerance with the
packing's method; the wall stays fixed.  The displacement of disk ``i`` is
``d_i = x_i(after) − x_i(before)`` and the boundary condition of docs/physics.md is
``d0 = by · r_c`` at ``r = r_c``.

A frictionless packing in a circular frictionless wall has a rigid-rotation zero mode
(docs/physics.md).  ``x_after`` is stored as relaxed, unmodified; the best-fit rigid
rotation angle is reported (``rigid_rotation``) so that analyses can remove it.

An inflation at low pressure takes up to hours: every relaxed stage is saved to
``inflation_state.npz`` (atomically), and calling :func:`inflate` again resumes after
the last saved stage.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import contacts as _contacts
from . import runfolder
from .coarse import remove_rigid_rotation
from .errors import ParameterError, require_positive
from .lammps_input import D_MEAN
from .engine import Relaxer, _progress, relax
from .packing import PACKING_FILE, RUN_FILE, PackParams, load_packing
from .provenance import to_json, versions, write_json, write_npz

INFLATION_FILE, INFLATION_SUMMARY = "inflation.npz", "inflation.json"
# the last relaxed stage of an unfinished inflation
INFLATION_STATE = "inflation_state.npz"


@dataclass(frozen=True)
class InflateParams:
    """Parameters of one inflation.

    Attributes
    ----------
    by : float
        Relative growth of the central-disk radius, ``r_c_after = r_c (1 + by)``;
        0 < by <= 1.
    stages : int
        Number of equal radius steps, each relaxed to ``force_tol``.
    force_tol : float or None
        Max |net contact force| per disk after each stage; ``None``: the packing's.
    """

    by: float = 0.25
    stages: int = 5
    force_tol: float | None = None

    def validated(self) -> "InflateParams":
        by = require_positive("by", self.by)
        if by > 1.0:
            raise ParameterError("by", f"must be in (0, 1], got {self.by!r}")
        if not isinstance(self.stages, (int, np.integer)) or not (1 <= self.stages <= 1000):
            raise ParameterError("stages", f"must be an integer in 1..1000, got {self.stages!r}")
        if self.force_tol is not None:
            require_positive("force_tol", self.force_tol)
        return self


def rigid_rotation(x_before, x_after) -> float:
    """Least-squares angle (radians) of the rigid rotation about the origin that best
    maps ``x_before`` onto ``x_after`` (exact 2D Procrustes, the same estimator as
    :func:`screening.coarse.remove_rigid_rotation`)."""
    return remove_rigid_rotation(x_before, x_after)[1]


def _relax_cascade(rx, force_tol, p_est, label, progress):
    """Relax after a boundary step, with a time step matched to the force scale.

    Growing the central disk pushes the disks touching it deep into it: their contact
    forces are orders of magnitude above the packing's ``P d̄``, and a time step tuned for
    P is unstable for them (FIRE then halves and regrows its step again and again).
    Relax in levels instead — each with the time step of its current largest force,
    down to a tenth of it — until the forces are back to the packing's scale.
    """
    x, r = rx.gather()
    f = _contacts.summary(x, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall)["fmax"]
    while f > 10 * p_est * D_MEAN:
        rx.set_dynamics(f / D_MEAN)
        s = relax(rx, max(force_tol, 0.1 * f), max_evals=20_000_000, label=label + f" (force level {f:.3g})",
                  progress=progress)
        if not s["converged"]:
            return s
        f = s["fmax"]
    # the disks around the grown disk now sit at a far higher local pressure than the
    # packing did: the central-disk pressure sets the stable step of the last level
    x, r = rx.gather()
    s = _contacts.summary(x, r, rx.r_out, rx.r_c, rx.kn, rx.kn_wall)
    rx.set_dynamics(max(p_est, s["pressure"], s["pressure_centre"]))
    return relax(rx, force_tol, max_evals=20_000_000, label=label, progress=progress)


def inflate(folder, params: InflateParams = InflateParams(), force: bool = False,
            progress=_progress, max_stages: int | None = None) -> dict:
    """Inflate the central disk of the packing in ``folder``; writes ``inflation.npz``.

    Each relaxed stage is saved (``inflation_state.npz``, atomically), so a killed
    inflation resumes after its last finished stage when called again.

    Parameters
    ----------
    folder : path
        A finished packing folder.
    params : InflateParams
    force : bool
        Replace a finished or unfinished inflation with other parameters.
    progress : callable or None
        ``progress(message)`` for periodic log lines.
    max_stages : int, optional
        Stop after this many stages in this call (the state is kept for a later call);
        then returns ``{"finished": False, "stages_done": k, "dir": ...}``.

    Returns
    -------
    dict
        The JSON summary (also ``folder/inflation.json``).
    """
    ip = params.validated()
    if max_stages is not None and (int(max_stages) != max_stages or max_stages < 1):
        raise ParameterError("max_stages", f"must be an integer >= 1 or None, got {max_stages!r}")
    folder = Path(folder)
    if not (folder / PACKING_FILE).exists() or not (folder / RUN_FILE).exists():
        raise ParameterError("DIR", f"{folder} holds no finished packing ({PACKING_FILE}); run "
                             "'screening pack --out DIR' first")
    run = json.loads((folder / RUN_FILE).read_text())
    if run.get("status") != "done":
        raise ParameterError("DIR", f"the packing in {folder} is not finished; rerun 'screening pack'")
    pp = PackParams(**run["parameters"]).resolved()
    force_tol = pp.force_tol if ip.force_tol is None else float(ip.force_tol)
    ident = {"by": float(ip.by), "stages": int(ip.stages), "force_tol": force_tol}
    if (folder / INFLATION_SUMMARY).exists() and not force:
        done = json.loads((folder / INFLATION_SUMMARY).read_text())
        if done.get("inflation_parameters") == ident:
            done["reused"] = True
            return done
        raise ParameterError("DIR", f"{folder} already holds an inflation with different parameters "
                             f"({done.get('inflation_parameters')}); pass --force to replace it")
    d = load_packing(folder)
    x0, radius = d["x"], d["radius"]
    r_c0, r_out = float(d["r_c"]), float(d["r_out"])
    s0 = _contacts.summary(x0, radius, r_out, r_c0, pp.kn, pp.kn_wall)
    p_est = max(s0["pressure"], s0["pressure_centre"])
    k0, x_start, evals0, iters0, wall0 = 0, x0, 0, 0, 0.0
    state = folder / INFLATION_STATE
    z = None if force else runfolder.load_state(state, ident, "inflation")
    if z is not None:
        k0, x_start = int(z["stage"]), z["x"]
        evals0, iters0, wall0 = int(z["force_evaluations"]), int(z["iterations"]), float(z["wall_time_s"])
        p_est = float(z["p_est"])
    r_c_start = r_c0 * (1.0 + ip.by * k0 / ip.stages)
    rx = Relaxer(pp.method_spec, d["ids"], d["types"], radius, x_start, r_out, r_c_start, pp.kn,
                 pp.kn_wall, pp.omp_threads, workdir=folder, progress=progress)
    root = rx.rank == 0
    if not root:
        progress = None
        rx.boundary.progress = None
    if k0 and progress:
        progress(f"[inflate] resuming {folder} after {k0} of {ip.stages} stages")
    t0 = time.perf_counter()
    try:
        for k in range(k0 + 1, ip.stages + 1):
            r_c = r_c0 * (1.0 + ip.by * k / ip.stages)
            rx.set_r_c(r_c)
            s = _relax_cascade(rx, force_tol, p_est, f"inflate stage {k}/{ip.stages} r_c={r_c:.5g}", progress)
            if not s["converged"]:
                raise ParameterError("force_tol", f"inflation stage {k} did not reach {force_tol:g}")
            p_est = max(s["pressure"], s["pressure_centre"])
            x1, _ = rx.gather()
            evals, iters = evals0 + rx.force_evaluations, iters0 + rx.iterations
            if root and k < ip.stages:
                runfolder.save_state(state, ident, x=x1, stage=k, p_est=p_est, force_evaluations=evals,
                                     iterations=iters, wall_time_s=wall0 + time.perf_counter() - t0)
            if max_stages is not None and k - k0 >= max_stages and k < ip.stages:
                return {"finished": False, "stages_done": k, "dir": str(folder)}
        engine = dict(rx.engine)
    finally:
        rx.close()
    wall = wall0 + time.perf_counter() - t0
    r_c1 = r_c0 * (1.0 + ip.by)
    s1 = _contacts.summary(x1, radius, r_out, r_c1, pp.kn, pp.kn_wall)
    theta = rigid_rotation(x0, x1)
    meta = {"kind": "inflate", "parameters": run["parameters"], "inflation_parameters": ident,
            "versions": versions()}
    result = {
        "d0": ip.by * r_c0, "r_c": r_c0, "r_c_after": r_c1, "r_out": r_out,
        "pressure_before": s0["pressure"], "pressure_after": s1["pressure"],
        "pressure_wall_after": s1["pressure_wall"], "pressure_centre_after": s1["pressure_centre"],
        "fmax": s1["fmax"], "z_after": s1["z"], "n_rattlers_after": s1["n_rattlers"],
        "rigid_rotation": theta, "engine": engine, "force_evaluations": int(evals), "iterations": int(iters),
        "wall_time_s": wall, "n": int(len(radius)), "dir": str(folder), "loadavg": list(os.getloadavg()),
    }
    if not root:
        return {**result, "reused": False}
    write_npz(folder / INFLATION_FILE, ids=d["ids"], x_before=x0, x_after=x1, radius=radius,
              r_c=r_c0, r_c_after=r_c1, d0=ip.by * r_c0, r_out=r_out, kn=pp.kn, kn_wall=pp.kn_wall,
              pressure_before=s0["pressure"], pressure_after=s1["pressure"], fmax=s1["fmax"],
              rigid_rotation=theta, seed=pp.seed, provenance=np.array(to_json(meta)))
    write_json(folder / INFLATION_SUMMARY, {**result, **meta})
    state.unlink(missing_ok=True)
    return {**result, "reused": False}


def load_inflation(folder) -> dict:
    """Arrays and scalars of ``inflation.npz``."""
    with np.load(Path(folder) / INFLATION_FILE) as z:
        return {k: z[k] for k in z.files}




def displacement(folder, remove_rotation: bool = True):
    """Positions before inflation and displacements ``d_i = x_after − x_before``.

    Parameters
    ----------
    folder : path
        A folder holding ``inflation.npz``.
    remove_rotation : bool
        Subtract the best-fit rigid rotation about the origin (the zero mode of a
        frictionless packing in a circular wall), see :func:`rigid_rotation`.

    Returns
    -------
    x : (N, 2) array
        Disk centres before inflation (length units).
    d : (N, 2) array
        Displacements (length units).
    """
    z = load_inflation(folder)
    x = z["x_before"]
    if remove_rotation:
        return x, remove_rigid_rotation(x, z["x_after"])[0]
    return x, z["x_after"] - x
