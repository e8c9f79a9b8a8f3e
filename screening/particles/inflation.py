"""Inflate the central disk of a packing and record the displacement field.

The central disk radius goes from ``r_c`` to ``r_c (1 + by)`` (the paper: ``by = 0.25``);
the wall stays fixed.  The displacement of disk ``i`` is ``d_i = x_i(after) − x_i(before)``
and the boundary condition of docs/physics.md is ``d0 = by · r_c`` at ``r = r_c``.

How the inflated state is reached — the *protocol* (:data:`PROTOCOLS`) — is a choice
that a frictionless packing near jamming need not be indifferent to, so every result
file records it with all its parameters:

``staged-fire`` (default)
    ``stages`` equal radius steps (default 5), each relaxed by FIRE (the packing's
    method) to the force tolerance.
``step-fire``
    One step, relaxed by FIRE.
``step-damped``
    One step (the research group's ``set atom … diameter``), then their underdamped
    dynamics: Newtonian motion with ``fix viscous 0.9`` and normal contact damping
    ``γ_n = 500`` (method ``damped`` of :mod:`screening.particles.lammps.input`, time step
    ``dt``).  It ends at rest with max |contact force| < ``force_tol``; with
    ``handover > 0`` the dynamics hands over to FIRE once the avalanche is over
    (max |contact force| and √(kinetic energy per disk) below ``handover · P d̄``, P the
    smaller of the packing's and the current pressure), a
    finish shown to end where the all-damped run ends (docs/particles.md).  The damped
    run checkpoints positions, velocities and LAMMPS's atom order every block, and a
    resumed run continues it bit for bit (serial runs).

``kn_wall`` other than the packing's: the packing is first re-relaxed (FIRE) with the
new wall, and that state is the reference ``x_before``.

A frictionless packing in a circular frictionless wall has a rigid-rotation zero mode
(docs/physics.md).  ``x_after`` is stored as relaxed, unmodified; the best-fit rigid
rotation angle is reported (``rigid_rotation``) so that analyses can remove it.

An inflation at low pressure takes up to hours: every relaxed stage (and every block
of damped dynamics) is saved to ``inflation_state.npz`` (atomically), and calling
:func:`inflate` again resumes from the last saved state.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from screening.particles import contacts as _contacts
from screening import runfolder
from screening.analysis.coarse import remove_rigid_rotation
from screening.errors import ParameterError, require_positive
from screening.particles.lammps import input as li
from screening.particles.lammps.input import D_MEAN
from screening.particles.engine import Relaxer, _progress, relax, relax_damped
from screening.particles.packing import PACKING_FILE, RUN_FILE, PackParams, load_packing
from screening.provenance import to_json, versions, write_json, write_npz

INFLATION_FILE, INFLATION_SUMMARY = "inflation.npz", "inflation.json"
# the last relaxed stage of an unfinished inflation
INFLATION_STATE = "inflation_state.npz"


PROTOCOLS = ("staged-fire", "step-fire", "step-damped")
DEFAULT_PROTOCOL = "staged-fire"
STAGED_STAGES = 5
# default hand-over of step-damped to FIRE, in units of P d̄ (0: all damped): at N =
# 2000 it ends 1e-6..8e-6 (rms) from the all-damped end state, where moving the start
# by 1e-10 moves the end by 0.1-0.2 (benchmarks/results/damped_dt_n2000_p0.4.md)
DEFAULT_HANDOVER = 1e-2
# steps of damped dynamics between checkpoints
DAMPED_BLOCK = 20_000


@dataclass(frozen=True)
class InflateParams:
    """Parameters of one inflation.

    Attributes
    ----------
    by : float
        Relative growth of the central-disk radius, ``r_c_after = r_c (1 + by)``;
        0 < by <= 1.
    protocol : str
        One of :data:`PROTOCOLS` (module docstring).
    stages : int or None
        Equal radius steps; ``None``: 5 for ``staged-fire``, 1 for the step protocols
        (which take no other value).
    force_tol : float or None
        Max |net contact force| per disk at the end of each stage (force units);
        ``None``: the packing's.
    kn_wall : float or None
        Hertz stiffness of the wall during the inflation (force/length^1.5); ``None``:
        the packing's.  Another value re-relaxes the packing with it first.
    dt : float or None
        Time step of ``step-damped`` (LAMMPS time units); ``None``:
        :data:`screening.particles.lammps.input.DAMPED_DT`.  Not used by the FIRE protocols.
    handover : float or None
        ``step-damped`` only: hand over to FIRE once max |contact force| and
        √(kinetic energy per disk) are below ``handover · P d̄`` (P the smaller of the
        packing's and the current pressure, d̄ the mean diameter); 0: damped to the
        end; ``None``:
        :data:`DEFAULT_HANDOVER` (0.01).
    """

    by: float = 0.25
    protocol: str = DEFAULT_PROTOCOL
    stages: int | None = None
    force_tol: float | None = None
    kn_wall: float | None = None
    dt: float | None = None
    handover: float | None = None

    def validated(self) -> "InflateParams":
        by = require_positive("by", self.by)
        if by > 1.0:
            raise ParameterError("by", f"must be in (0, 1], got {self.by!r}")
        if self.protocol not in PROTOCOLS:
            raise ParameterError("protocol", f"must be one of {list(PROTOCOLS)}, got {self.protocol!r}")
        staged = self.protocol == "staged-fire"
        stages = (STAGED_STAGES if staged else 1) if self.stages is None else self.stages
        if not isinstance(stages, (int, np.integer)) or not (1 <= stages <= 1000):
            raise ParameterError("stages", f"must be an integer in 1..1000, got {self.stages!r}")
        if not staged and stages != 1:
            raise ParameterError("stages", f"protocol {self.protocol} is one step: stages must be 1 or None, "
                                 f"got {self.stages!r}")
        if self.force_tol is not None:
            require_positive("force_tol", self.force_tol)
        if self.kn_wall is not None:
            require_positive("kn_wall", self.kn_wall)
        damped = self.protocol == "step-damped"
        if not damped and (self.dt is not None or self.handover is not None):
            raise ParameterError("dt" if self.dt is not None else "handover",
                                 f"applies to protocol step-damped only, not {self.protocol}")
        dt = li.DAMPED_DT if self.dt is None else require_positive("dt", self.dt)
        handover = DEFAULT_HANDOVER if self.handover is None else float(self.handover)
        if damped and not (0.0 <= handover < 1.0):
            raise ParameterError("handover", f"must be in [0, 1) (units of P d̄), got {self.handover!r}")
        # one FIRE stage is step-fire, whichever name asked for it: one identity per state
        protocol = "step-fire" if staged and stages == 1 else self.protocol
        return dataclasses.replace(self, by=float(by), protocol=protocol, stages=int(stages),
                                   dt=float(dt) if damped else None, handover=handover if damped else None)

    def identity(self, force_tol: float, kn_wall: float) -> dict:
        """Everything that defines the inflated state (``validated()`` first)."""
        ident = {"protocol": self.protocol, "by": self.by, "stages": self.stages, "force_tol": force_tol,
                 "kn_wall": kn_wall}
        if self.protocol == "step-damped":
            m = li.METHODS["damped"]
            ident.update(dt=self.dt, viscous=m.viscous, gamma_n=m.gamma_n, handover=self.handover,
                         handover_pressure="min(before, current)")
        return ident


def _legacy_identity(ident: dict, kn_wall: float) -> dict:
    """The identity of an inflation written before protocols were recorded (by,
    stages, force_tol only: always FIRE, the packing's wall)."""
    if "protocol" in ident:
        return ident
    return {"protocol": "staged-fire" if ident.get("stages") != 1 else "step-fire", **ident, "kn_wall": kn_wall}


def rigid_rotation(x_before, x_after) -> float:
    """Least-squares angle (radians) of the rigid rotation about the origin that best
    maps ``x_before`` onto ``x_after`` (exact 2D Procrustes, the same estimator as
    :func:`screening.analysis.coarse.remove_rigid_rotation`)."""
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


def _finished_packing(folder: Path, name: str) -> tuple[dict, PackParams]:
    """``run.json`` of the finished packing in ``folder`` and its resolved parameters,
    or a :class:`ParameterError` on ``name`` if there is none."""
    if not (folder / PACKING_FILE).exists() or not (folder / RUN_FILE).exists():
        raise ParameterError(name, f"{folder} holds no finished packing ({PACKING_FILE}); run "
                             "'screening pack --out DIR' first")
    run = json.loads((folder / RUN_FILE).read_text())
    if run.get("status") != "done":
        raise ParameterError(name, f"the packing in {folder} is not finished; rerun 'screening pack'")
    return run, PackParams(**run["parameters"]).resolved()


def inflate(folder, params: InflateParams = InflateParams(), force: bool = False,
            progress=_progress, max_stages: int | None = None, max_steps: int | None = None) -> dict:
    """Inflate the central disk of the packing in ``folder``; writes ``inflation.npz``.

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
    for name, val in (("max_stages", max_stages), ("max_steps", max_steps)):
        if val is not None and (int(val) != val or val < 1):
            raise ParameterError(name, f"must be an integer >= 1 or None, got {val!r}")
    folder = Path(folder)
    run, pp = _finished_packing(folder, "DIR")
    force_tol = pp.force_tol if ip.force_tol is None else float(ip.force_tol)
    kn_wall = pp.kn_wall if ip.kn_wall is None else float(ip.kn_wall)
    ident = runfolder.jsonable(ip.identity(force_tol, kn_wall))
    if (folder / INFLATION_SUMMARY).exists() and not force:
        done = json.loads((folder / INFLATION_SUMMARY).read_text())
        if _legacy_identity(done.get("inflation_parameters", {}), pp.kn_wall) == ident:
            done["reused"] = True
            return done
        raise ParameterError("DIR", f"{folder} already holds an inflation with different parameters "
                             f"({done.get('inflation_parameters')}); pass --force to replace it")
    d = load_packing(folder)
    radius, r_c0, r_out = d["radius"], float(d["r_c"]), float(d["r_out"])
    r_c1 = r_c0 * (1.0 + ip.by)
    state = folder / INFLATION_STATE
    z = None if force else runfolder.load_state(state, ident, "inflation")
    t0 = time.perf_counter()
    counts = {"evals": 0, "iters": 0, "wall": 0.0}
    if z is not None:
        counts = {"evals": int(z["force_evaluations"]), "iters": int(z["iterations"]),
                  "wall": float(z["wall_time_s"])}
        x0 = z["x_before"]
    else:
        x0 = d["x"]
        if kn_wall != pp.kn_wall:  # the reference state is the packing in the new wall
            x0 = _relax_fire(pp, d, x0, r_c0, kn_wall, force_tol, None, counts,
                             f"re-relax with kn_wall={kn_wall:g}", progress, folder)
    s0 = _contacts.summary(x0, radius, r_out, r_c0, pp.kn, kn_wall)
    p_est = max(s0["pressure"], s0["pressure_centre"])

    def save(**arrays):
        runfolder.save_state(state, ident, x_before=x0, force_evaluations=counts["evals"],
                             iterations=counts["iters"], wall_time_s=counts["wall"] + time.perf_counter() - t0,
                             **arrays)

    if ip.protocol == "step-damped":
        x1, engine, extra = _inflate_damped(ip, pp, d, x0, r_c1, kn_wall, force_tol, s0, z, save, counts,
                                            progress, folder, max_steps)
    else:
        x1, engine, extra = _inflate_fire(ip, pp, d, x0, r_c0, kn_wall, force_tol, p_est, z, save, counts,
                                          progress, folder, max_stages)
    if x1 is None:
        return {"finished": False, **extra, "dir": str(folder)}
    wall = counts["wall"] + time.perf_counter() - t0
    s1 = _contacts.summary(x1, radius, r_out, r_c1, pp.kn, kn_wall)
    theta = rigid_rotation(x0, x1)
    meta = {"kind": "inflate", "parameters": run["parameters"], "inflation_parameters": ident,
            "versions": versions()}
    result = {
        "protocol": ip.protocol, "d0": ip.by * r_c0, "r_c": r_c0, "r_c_after": r_c1, "r_out": r_out,
        "kn_wall": kn_wall, "pressure_before": s0["pressure"], "pressure_after": s1["pressure"],
        "pressure_wall_after": s1["pressure_wall"], "pressure_centre_after": s1["pressure_centre"],
        "fmax": s1["fmax"], "z_after": s1["z"], "n_rattlers_after": s1["n_rattlers"],
        "rigid_rotation": theta, "engine": engine, **extra, "force_evaluations": int(counts["evals"]),
        "iterations": int(counts["iters"]), "wall_time_s": wall, "n": int(len(radius)), "dir": str(folder),
        "loadavg": list(os.getloadavg()),
    }
    if not counts.get("root", True):
        return {**result, "reused": False}
    write_npz(folder / INFLATION_FILE, ids=d["ids"], x_before=x0, x_after=x1, radius=radius,
              r_c=r_c0, r_c_after=r_c1, d0=ip.by * r_c0, r_out=r_out, kn=pp.kn, kn_wall=kn_wall,
              pressure_before=s0["pressure"], pressure_after=s1["pressure"], fmax=s1["fmax"],
              rigid_rotation=theta, seed=pp.seed, provenance=np.array(to_json(meta)))
    write_json(folder / INFLATION_SUMMARY, {**result, **meta})
    state.unlink(missing_ok=True)
    return {**result, "reused": False}


def relax_state(folder, x, r_c: float, kn_wall: float | None = None, force_tol: float | None = None,
                progress=_progress) -> dict:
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
    pp = _finished_packing(folder, "folder")[1]
    d = load_packing(folder)
    x = np.asarray(x, dtype=float)
    if x.shape != d["x"].shape or not np.isfinite(x).all():
        raise ParameterError("x", f"must be finite, of shape {d['x'].shape} (the packing's), got {x.shape}")
    if not 0 < require_positive("r_c", r_c) < float(d["r_out"]):
        raise ParameterError("r_c", f"must satisfy 0 < r_c < r_out = {float(d['r_out']):g}, got {r_c!r}")
    kn_wall = pp.kn_wall if kn_wall is None else require_positive("kn_wall", kn_wall)
    force_tol = pp.force_tol if force_tol is None else require_positive("force_tol", force_tol)
    counts = {"evals": 0, "iters": 0}
    t = time.perf_counter()
    x1 = _relax_fire(pp, d, x, float(r_c), float(kn_wall), float(force_tol), None, counts,
                     f"relax {folder.name}", progress, folder)
    return {"x": x1, "force_tol": float(force_tol), "force_evaluations": int(counts["evals"]),
            "iterations": int(counts["iters"]), "wall_time_s": time.perf_counter() - t}


def _relax_fire(pp, d, x, r_c, kn_wall, force_tol, p_est, counts, label, progress, folder):
    """FIRE (the packing's method) from ``x`` at central radius ``r_c``: the relaxed x."""
    rx = Relaxer(pp.method_spec, d["ids"], d["types"], d["radius"], x, float(d["r_out"]), r_c, pp.kn,
                 kn_wall, pp.omp_threads, workdir=folder, progress=progress)
    # the last Relaxer of an inflation says whether this process writes (MPI rank 0);
    # a run resumed in its FIRE finish has no other
    counts["root"] = rx.rank == 0
    try:
        if p_est is None:
            s = _contacts.summary(x, d["radius"], float(d["r_out"]), r_c, pp.kn, kn_wall)
            p_est = max(s["pressure"], s["pressure_centre"])
        s = _relax_cascade(rx, force_tol, p_est, label, progress if rx.rank == 0 else None)
        if not s["converged"]:
            raise ParameterError("force_tol", f"{label}: FIRE did not reach {force_tol:g}")
        x1, _ = rx.gather()
        counts["evals"] += rx.force_evaluations
        counts["iters"] += rx.iterations
    finally:
        rx.close()
    return x1


def _inflate_fire(ip, pp, d, x0, r_c0, kn_wall, force_tol, p_est, z, save, counts, progress, folder,
                  max_stages):
    """``staged-fire`` / ``step-fire``: equal radius steps, each relaxed by FIRE."""
    k0, x_start = (0, x0) if z is None else (int(z["stage"]), z["x"])
    if z is not None:
        p_est = float(z["p_est"])
    r_c_start = r_c0 * (1.0 + ip.by * k0 / ip.stages)
    rx = Relaxer(pp.method_spec, d["ids"], d["types"], d["radius"], x_start, float(d["r_out"]), r_c_start,
                 pp.kn, kn_wall, pp.omp_threads, workdir=folder, progress=progress)
    root = counts["root"] = rx.rank == 0
    if not root:
        progress = None
        rx.boundary.progress = None
    if k0 and progress:
        progress(f"[inflate] resuming {folder} after {k0} of {ip.stages} stages")
    ev0, it0 = counts["evals"], counts["iters"]
    try:
        for k in range(k0 + 1, ip.stages + 1):
            r_c = r_c0 * (1.0 + ip.by * k / ip.stages)
            rx.set_r_c(r_c)
            s = _relax_cascade(rx, force_tol, p_est, f"inflate stage {k}/{ip.stages} r_c={r_c:.5g}", progress)
            if not s["converged"]:
                raise ParameterError("force_tol", f"inflation stage {k} did not reach {force_tol:g}")
            p_est = max(s["pressure"], s["pressure_centre"])
            x1, _ = rx.gather()
            counts["evals"], counts["iters"] = ev0 + rx.force_evaluations, it0 + rx.iterations
            if root and k < ip.stages:
                save(x=x1, stage=k, p_est=p_est)
            if max_stages is not None and k - k0 >= max_stages and k < ip.stages:
                return None, None, {"stages_done": k}
        engine = dict(rx.engine)
    finally:
        rx.close()
    return x1, engine, {}


def _inflate_damped(ip, pp, d, x0, r_c1, kn_wall, force_tol, s0, z, save, counts, progress, folder,
                    max_steps):
    """``step-damped``: one step, damped dynamics, optionally finished by FIRE."""
    method = dataclasses.replace(li.METHODS["damped"], dt=ip.dt)
    p_ref = s0["pressure"]
    phase, kw = "damped", {}
    if z is not None:
        phase = str(z["phase"])
        if phase == "damped":
            kw = {"v": z["v"], "order": z["order"], "step": int(z["step"])}
    x_start = x0 if z is None else z["x"]
    extra = {"damped_steps": int(z["damped_steps"]) if z is not None else 0, "handover_at": None}
    if phase == "damped":
        rx = Relaxer(method, d["ids"], d["types"], d["radius"], x_start, float(d["r_out"]), r_c1, pp.kn,
                     kn_wall, pp.omp_threads, workdir=folder, progress=progress, **kw)
        root = counts["root"] = rx.rank == 0
        if not root:
            progress = None
            rx.boundary.progress = None
        if z is not None and progress:
            progress(f"[inflate] resuming the damped dynamics of {folder} at step {kw['step']}")
        ev0, it0, st0 = counts["evals"], counts["iters"], extra["damped_steps"]
        stopped = {"now": False}

        def checkpoint(r):
            counts["evals"], counts["iters"] = ev0 + r.force_evaluations, it0 + r.iterations
            extra["damped_steps"] = st0 + r.iterations
            x, _ = r.gather()
            root and save(x=x, v=r.gather_v(), order=r.local_order(), step=r.step, phase="damped",
                          damped_steps=extra["damped_steps"])
            if max_steps is not None and r.iterations >= max_steps:
                stopped["now"] = True

        try:
            rx.set_dynamics(p_ref)
            while True:
                s = relax_damped(rx, force_tol, DAMPED_BLOCK, block=DAMPED_BLOCK,
                                 handover=ip.handover, p_ref=p_ref, label=f"inflate step-damped r_c={r_c1:.5g}",
                                 progress=progress)
                if s["converged"] or s["handover"]:
                    break
                checkpoint(rx)
                if stopped["now"]:
                    return None, None, {"damped_steps": extra["damped_steps"]}
            counts["evals"], counts["iters"] = ev0 + rx.force_evaluations, it0 + rx.iterations
            extra["damped_steps"] = st0 + rx.iterations
            x1, _ = rx.gather()
            engine = dict(rx.engine)
            extra["ke_after_damped"] = s["ke"]
        finally:
            rx.close()
        if s["converged"]:
            return x1, engine, extra
        extra["handover_at"] = {"step": extra["damped_steps"], "fmax": s["fmax"], "ke": s["ke"],
                                "threshold": s["threshold"], "pressure": s["pressure"]}
        root and save(x=x1, phase="fire", damped_steps=extra["damped_steps"],
                      handover_fmax=s["fmax"], handover_ke=s["ke"])
    else:
        x1 = x_start
        extra["handover_at"] = {"step": extra["damped_steps"], "fmax": float(z["handover_fmax"]),
                                "ke": float(z["handover_ke"])}
        engine = {"pair": li.METHODS["damped"].pair, "boundary": li.METHODS["damped"].boundary}
    x2 = _relax_fire(pp, d, x1, r_c1, kn_wall, force_tol, None, counts, "inflate step-damped: FIRE finish",
                     progress, folder)
    return x2, {**engine, "finish": pp.method}, extra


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
