"""Inflate the central disk of a packing (:func:`inflate`), or relax any state of it
(:func:`relax_state`).

:func:`inflate` checks and resumes the run folder, hands the run to its protocol
(:mod:`screening.particles.inflation.fire`, :mod:`screening.particles.inflation.damped`)
and writes the result files (:mod:`screening.particles.inflation.files`).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from screening import runfolder
from screening.errors import ParameterError, require_positive
from screening.particles import contacts as _contacts
from screening.particles.inflation.damped import inflate_damped
from screening.particles.inflation.distributed import radius_factor
from screening.particles.inflation.files import (INFLATION_FILE, INFLATION_STATE, INFLATION_SUMMARY,
                                                 rigid_rotation)
from screening.particles.inflation.fire import inflate_fire, relax_fire
from screening.particles.inflation.finish import check_serial
from screening.particles.inflation.params import DISTRIBUTED, FIRE_FINISH, NEWTON_FINISH, InflateParams, legacy_identity
from screening.particles.inflation.protocols import STEP_DAMPED
from screening.particles.inflation.run import Checkpoint, InflationRun, Source, finished_packing
from screening.particles.lammps.runtime import is_root
from screening.particles.relax import stderr_progress
from screening.particles.tally import RunTally
from screening.provenance import to_json, versions, write_json, write_npz

__all__ = ["inflate", "relax_state"]


def _check_limits(max_stages, max_steps, ip: InflateParams) -> None:
    if ip.finish == NEWTON_FINISH:
        check_serial()
    for name, val in (("max_stages", max_stages), ("max_steps", max_steps)):
        if val is not None and (int(val) != val or val < 1):
            raise ParameterError(name, f"must be an integer >= 1 or None, got {val!r}")


def _reused(folder: Path, ident: dict, packing_kn_wall: float) -> dict:
    """The finished inflation in ``folder`` if it has this identity, else an error."""
    done = json.loads((folder / INFLATION_SUMMARY).read_text())
    if legacy_identity(done.get("inflation_parameters", {}), packing_kn_wall) == ident:
        done["reused"] = True
        return done
    raise ParameterError("DIR", f"{folder} already holds an inflation with different parameters "
                         f"({done.get('inflation_parameters')}); pass --force to replace it")


def _reference(source: Source, container, z, force_tol: float, tally: RunTally, progress):
    """The state before the inflation: the checkpoint's, the packing, or the packing
    re-relaxed in the inflation's wall."""
    if z is not None:
        return z["x_before"]
    x0 = source.arrays["x"]
    if container.kn_wall != source.params.kn_wall:  # the reference state is the packing in the new wall
        x0 = relax_fire(source, x0, container, force_tol, tally,
                        f"re-relax with kn_wall={container.kn_wall:g}", progress)
    return x0


def _radius_after(source: Source, ip: InflateParams, x0):
    """The disk radii after the inflation: the packing's, or (distributed source) each
    rescaled by g(r) at its reference position."""
    radius, r_out = source.arrays["radius"], float(source.arrays["r_out"])
    if ip.growth != DISTRIBUTED:
        return radius
    return radius * radius_factor(np.hypot(x0[:, 0], x0[:, 1]), r_out)


def inflate(folder, params: InflateParams = InflateParams(), force: bool = False,
            progress=stderr_progress, max_stages: int | None = None, max_steps: int | None = None) -> dict:
    """Inflate the packing in ``folder`` (its central disk, or every disk: ``params.growth``).

    Each relaxed stage (each block of damped dynamics) is saved
    (``inflation_state.npz``, atomically), so a killed inflation resumes from there
    when called again with the same parameters; other parameters are refused.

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
    max_steps : int, optional
        ``step-damped``: stop after about this many steps of dynamics in this call
        (rounded up to a checkpoint block); then returns ``{"finished": False, ...}``.

    Returns
    -------
    dict
        The JSON summary (also ``folder/inflation.json``).
    """
    ip = params.validated()
    _check_limits(max_stages, max_steps, ip)
    folder = Path(folder)
    run, pp = finished_packing(folder, "DIR")
    force_tol = pp.force_tol if ip.force_tol is None else float(ip.force_tol)
    kn_wall = pp.kn_wall if ip.kn_wall is None else float(ip.kn_wall)
    ident = runfolder.jsonable(ip.identity(force_tol, kn_wall))
    if (folder / INFLATION_SUMMARY).exists() and not force:
        return _reused(folder, ident, pp.kn_wall)
    source = Source.load(folder, pp)
    container = source.container(float(source.arrays["r_c"]), kn_wall)
    z = None if force else runfolder.load_state(folder / INFLATION_STATE, ident, "inflation")
    t0 = time.perf_counter()
    tally = RunTally() if z is None else RunTally(int(z["force_evaluations"]), int(z["iterations"]),
                                                  float(z["wall_time_s"]))
    x0 = _reference(source, container, z, force_tol, tally, progress)
    s0 = _contacts.summary(x0, source.arrays["radius"], container)
    checkpoint = Checkpoint(folder / INFLATION_STATE, ident, x0, tally, t0)
    radius_after = _radius_after(source, ip, x0)
    ctx = InflationRun(source, ip, container, force_tol, tally, checkpoint, progress, radius_after)
    if ip.protocol == STEP_DAMPED:
        x1, engine, extra = inflate_damped(ctx, x0, s0.pressure, z, max_steps)
    else:
        x1, engine, extra = inflate_fire(ctx, x0, s0.p_scale, z, max_stages)
    if x1 is None:
        return {"finished": False, **extra, "dir": str(folder)}
    tally.wall_s += time.perf_counter() - t0
    result = _result(ctx, x0, x1, s0, engine, extra)
    if is_root():
        _write(ctx, x0, x1, result, {"kind": "inflate", "parameters": run["parameters"],
                                     "inflation_parameters": ident, "versions": versions()})
    return {**result, "reused": False}


def _result(ctx: InflationRun, x0, x1, s0, engine: dict, extra: dict) -> dict:
    """The JSON summary of a finished inflation (less provenance)."""
    ip, radius = ctx.params, ctx.source.arrays["radius"]
    r_c0, r_c1 = ctx.container.r_c, ctx.r_c_after
    s1 = _contacts.summary(x1, ctx.radius_after, ctx.container.with_r_c(r_c1))
    distributed = ip.growth == DISTRIBUTED
    return {
        # the finish, as the packing's prepare, is named where it is not the default
        "protocol": ip.protocol, **({"finish": ip.finish} if ip.finish != FIRE_FINISH else {}),
        **({"growth": ip.growth} if distributed else {}),
        "d0": None if distributed else ip.by * r_c0, "r_c": r_c0, "r_c_after": r_c1,
        "r_out": ctx.container.r_out, "kn_wall": ctx.container.kn_wall, "pressure_before": s0.pressure,
        "pressure_after": s1.pressure, "pressure_wall_after": s1.pressure_wall,
        "pressure_centre_after": s1.pressure_centre, "fmax": s1.fmax, "z_after": s1.z,
        "n_rattlers_after": s1.n_rattlers, "rigid_rotation": rigid_rotation(x0, x1), "engine": engine,
        **extra,
        "force_evaluations": int(ctx.tally.evaluations), "iterations": int(ctx.tally.iterations),
        **_equivalent(ctx.tally.evaluations, extra),
        "wall_time_s": ctx.tally.wall_s, "n": int(len(radius)), "dir": str(ctx.source.folder),
        "loadavg": list(os.getloadavg()),
    }


def _equivalent(evaluations: int, extra: dict) -> dict:
    """With the Newton finish: FIRE's evaluations plus Newton's wall time in FIRE's
    cost per evaluation (``evaluations_equivalent``)."""
    newton = extra.get("newton")
    if not newton:
        return {}
    return {"evaluations_equivalent": evaluations + newton.get("newton_evaluations_equivalent", 0.0)}


def _write(ctx: InflationRun, x0, x1, result: dict, meta: dict) -> None:
    """The result files of a finished inflation; the checkpoint goes."""
    d, pp = ctx.source.arrays, ctx.source.params
    # the central disk imposes d0 and keeps the radii; the distributed source the reverse
    growth = {"d0": result["d0"]} if result["d0"] is not None else {"radius_after": ctx.radius_after}
    write_npz(ctx.source.folder / INFLATION_FILE, ids=d["ids"], x_before=x0, x_after=x1, radius=d["radius"],
              r_c=result["r_c"], r_c_after=result["r_c_after"], **growth, r_out=result["r_out"],
              kn=pp.kn, kn_wall=result["kn_wall"], pressure_before=result["pressure_before"],
              pressure_after=result["pressure_after"], fmax=result["fmax"],
              rigid_rotation=result["rigid_rotation"], seed=pp.seed, provenance=np.array(to_json(meta)))
    write_json(ctx.source.folder / INFLATION_SUMMARY, {**result, **meta})
    ctx.checkpoint.path.unlink(missing_ok=True)


def relax_state(folder, x, r_c: float, kn_wall: float | None = None, force_tol: float | None = None,
                progress=stderr_progress) -> dict:
    """FIRE (the packing's method) from positions ``x`` of the packing in ``folder``.

    For a state that some other dynamics left unfinished, e.g. the checkpoint of a
    step-damped inflation still creeping: the energy minimum it relaxes into, with the
    disks, wall and contact law of the packing.

    Parameters
    ----------
    folder : path
        A finished packing folder (its ``run.json`` gives kn, the FIRE method and the
        default tolerance).
    x : (N, 2) array
        Disk centres (length units), in the packing's order.
    r_c : float
        Radius of the central disk in this state (length units, 0 < r_c < r_out).
    kn_wall : float, optional
        Wall stiffness (default: the packing's).
    force_tol : float, optional
        Stop when max |contact force| < force_tol (default: the packing's).
    progress : callable or None

    Returns
    -------
    dict
        ``x`` (N, 2) relaxed centres, ``force_tol`` (the tolerance used),
        ``force_evaluations``, ``iterations``, ``wall_time_s`` [s].
    """
    folder = Path(folder)
    pp = finished_packing(folder, "folder")[1]
    source = Source.load(folder, pp)
    d = source.arrays
    x = np.asarray(x, dtype=float)
    if x.shape != d["x"].shape or not np.isfinite(x).all():
        raise ParameterError("x", f"must be finite, of shape {d['x'].shape} (the packing's), got {x.shape}")
    if not 0 < require_positive("r_c", r_c) < float(d["r_out"]):
        raise ParameterError("r_c", f"must satisfy 0 < r_c < r_out = {float(d['r_out']):g}, got {r_c!r}")
    kn_wall = pp.kn_wall if kn_wall is None else require_positive("kn_wall", kn_wall)
    force_tol = pp.force_tol if force_tol is None else require_positive("force_tol", force_tol)
    tally = RunTally()
    t = time.perf_counter()
    x1 = relax_fire(source, x, source.container(float(r_c), float(kn_wall)), float(force_tol), tally,
                    f"relax {folder.name}", progress)
    return {"x": x1, "force_tol": float(force_tol), "force_evaluations": int(tally.evaluations),
            "iterations": int(tally.iterations), "wall_time_s": time.perf_counter() - t}
