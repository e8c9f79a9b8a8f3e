"""Make, resume or reuse a packing: the pressure search run on LAMMPS.

Search ``s``: near jamming ``P^{2/3}`` is linear in φ, so a secant step on
``P^{2/3}(φ)`` (:func:`screening.particles.packing.search.next_scale`), safeguarded by
bisection between bracketing states, converges in a few stages even at low P, where P
jumps steeply with ``s``.

Convergence is always judged by :func:`screening.particles.contacts.summary` on the
gathered positions (contact forces only), never by LAMMPS's own force array.  Rattlers
(fewer than three contacts) that still carry a force — typically a disk squeezed
between two others, whose vanishing Hertz stiffness makes it the last and slowest thing
to relax — are moved off along their net force until they touch nothing (they carry no
load).

Hand-over (``tight_method``): the search stages are relaxed by ``method``, the tight
ones by a fresh FIRE relaxer made at the gathered positions and radii of the last
state (as ``prepare="pressure"`` goes on after the ramp); a resumed run whose saved
state is tight starts that relaxer at once.  A tight stage whose pressure leaves the
band hands back: the search goes on by ``method`` at the search tolerance until it is
close again.

Resuming: the output folder holds ``run.json`` (parameters, status) and ``state.npz``
(positions after the last finished stage plus the search history); a new call with
the same parameters continues from there.  A stage of damped dynamics also saves its
positions, velocities and atom order after every block of steps (``stage_state.npz``):
at N = 80 000 one wall step of the group's compression outlasts a session, and a
resumed call goes on inside it, bit for bit (serial runs).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from screening import runfolder
from screening.errors import ParameterError
from screening.particles import contacts as _contacts
from screening.particles.engine import Disks, Relaxer, Resumed
from screening.particles.lammps import input as li
from screening.particles.lammps.runtime import is_root
from screening.particles.packing import pressure as _pressure
from screening.particles.packing.files import (DATA_FILE, PACKING_FILE, RUN_FILE, STAGE_FILE, STATE_FILE,
                                               SUMMARY_FILE, load_in_stage, load_packing)
from screening.particles.packing.initial import initial_configuration
from screening.particles.packing.params import (COMPRESS_FIRST, FIRST_FACTOR, R_LARGE, R_SMALL, RAMP_PHI,
                                                SEARCH_TOL, PackParams)
from screening.particles.packing.pressure import relax_to_pressure
from screening.particles.packing.search import compress_scale, first_phi, next_scale, phi_of_scale
from screening.particles.relax import relax, stderr_progress
from screening.particles.stop import stop_point
from screening.particles.tally import RunTally
from screening.provenance import to_json, versions, write_json, write_npz, write_text

__all__ = ["pack"]


@dataclass(eq=False)
class _Search:
    """Where the pressure search stands (saved in ``state.npz`` after every stage).

    ``x`` and ``s``: positions and radius scale of the state to relax next;
    ``history``: ``(s, P, relative force tolerance)`` of every relaxed stage;
    ``below`` / ``ramp`` (``prepare="compress"``): ``(x, s)`` of the last state below
    the target and of the unjammed start; ``tally``: the cost of the earlier calls;
    ``handover_evaluations``: the force evaluations before the hand-over to
    ``tight_method`` (-1: none yet).
    """

    x: np.ndarray
    s: float
    history: list = field(default_factory=list)
    tight: bool = False
    below: tuple | None = None
    ramp: tuple | None = None
    tally: RunTally = field(default_factory=RunTally)
    handover_evaluations: int = -1


def _start(p: PackParams, status: str, out: Path, ident: dict, types, r0, x0, phi_first: float) -> _Search:
    """The search resumed from ``state.npz``, from the warm-start packing, or fresh."""
    if status == "resume":
        z = runfolder.load_state(out / STATE_FILE, ident, "packing")
        tally = RunTally(int(z["force_evaluations"]), int(z["iterations"]), float(z["wall_time_s"]))
        st = _Search(z["x"], float(z["s"]), [tuple(h) for h in z["history"].tolist()], bool(z["tight"]),
                     tally=tally)
        if p.prepare == "compress":
            st.below = (z["x_below"], float(z["s_below"]))
            st.ramp = (z["x_ramp"], float(z["s_ramp"]))
        if p.tight_method is not None:
            st.handover_evaluations = int(z["handover_evaluations"])
        return st
    if p.start is not None:
        if isinstance(p.start, dict):
            raise ParameterError("start", "must be the folder of the start packing, not its parameters")
        start = load_packing(p.start)
        if not np.array_equal(start["types"], types):
            raise ParameterError("start", f"{p.start} holds other disk sizes than seed {p.seed} gives")
        return _Search(start["x"], float(start["radius_scale"]))
    return _Search(x0, math.sqrt(phi_first * p.container.area / np.sum(math.pi * r0 ** 2)))


def _first_factor(prepare: str) -> float:
    """The first jammed state's pressure over the target (the pressure-controlled
    minimisation starts from the unjammed ramp below the target itself)."""
    return {"compress": COMPRESS_FIRST, "search": FIRST_FACTOR}.get(prepare, 1.0)


def _relaxer(p: PackParams, ids, types, radius, x, out: Path, progress, root: bool, method=None,
             resumed: Resumed | None = None) -> Relaxer:
    """A fresh LAMMPS instance holding the disks at ``x`` with radii ``radius``
    (``method``: a :class:`~screening.particles.lammps.input.Method`, default ``p``'s;
    ``resumed``: the dynamics of a stage being resumed)."""
    rx = Relaxer(method or p.method_spec, Disks(ids, types, radius, x), p.container, p.omp_threads,
                 workdir=out, progress=progress, resumed=resumed)
    if not root:
        rx.quiet()
    return rx


def _controlled(rx: Relaxer, p: PackParams, st: _Search, d_mean: float, progress) -> None:
    """``prepare="pressure"``: one minimisation over positions and ``ln s`` to the target."""
    rx.set_radii(st.s * R_SMALL, st.s * R_LARGE)
    for factor, rel, step_p in _pressure.LEGS:
        target = factor * p.pressure
        tol = p.force_tol if rel is None else max(p.force_tol, rel * target * d_mean)
        rx.set_dynamics(target if step_p is None else max(target, step_p * p.kn))
        r = relax_to_pressure(rx, st.s, target, tol, p.pressure_tol, (R_SMALL, R_LARGE),
                              max_evals=50_000_000, label=f"pack pressure-controlled P={target:.4g}",
                              progress=progress, precondition=p.precondition)
        if not r.converged:
            raise ParameterError("force_tol", f"the pressure-controlled minimisation did not reach {tol:g} "
                                 f"at P = {target:g}")
        st.s = r.s
        st.history.append((r.s, r.state.pressure, tol / (d_mean * target)))
    st.x, _ = rx.gather()


def _pressure_path(live: list, p: PackParams, st: _Search, r0, warm: bool, make, save, progress) -> None:
    """``prepare="pressure"``: the ramped state saved (``save(rx)``) and handed to a fresh
    relaxer (a resumed run starts where this one goes on), then :func:`_controlled`."""
    if not warm:
        rx = live[0]
        st.x, rad = rx.gather()
        st.s = float(rad[0] / r0[0])
        save(rx)
        st.tally.add(rx.force_evaluations, rx.iterations)
        live[0] = make(None, st.x, st.s * r0)
        rx.close()
        stop_point("packing ramp")  # Ctrl-C: stop here, the ramped state saved
    _controlled(live[0], p, st, float(2 * np.mean(r0)), progress)


def _ramp(rx: Relaxer, p: PackParams, st: _Search, r0, phi_first: float, loose_tol: float, d_mean: float,
          progress) -> None:
    """Compress the fresh start in unjammed steps to below ``phi_first``."""
    # a direct jump from φ = 0.4 overlaps disks by half a radius, which damped MD does
    # not survive
    phi0 = phi_of_scale(1.0, r0, p.container.area)
    for phi in (f for f in RAMP_PHI if f < phi_first):
        sk = math.sqrt(phi / phi0)
        rx.set_radii(sk * R_SMALL, sk * R_LARGE)
        rx.set_dynamics(1e-3 * p.kn)
        relax(rx, max(loose_tol, 1e-2 * p.pressure * d_mean), max_evals=10_000_000,
              label=f"pack ramp phi={phi}", progress=progress)
    if p.prepare == "compress":  # unjammed: the first state below the target
        x_r, r_r = rx.gather()
        st.ramp = st.below = (x_r, float(r_r[0] / r0[0]))


def _stage_tolerance(p: PackParams, st: _Search, d_mean: float, fire: bool) -> tuple[float, float, float]:
    """(force tolerance, the same relative to the force scale, pressure of the time step)
    of the next stage."""
    if st.history:
        p_last = st.history[-1][1]
        # the pressure the stage relaxes at sets the time step: FIRE shrinks a step
        # that proves too long, MD does not, so MD takes the last (higher) pressure
        p_here = max(p.pressure, math.sqrt(p_last * p.pressure) if fire else p_last)
    else:
        p_last = (COMPRESS_FIRST if p.prepare == "compress" else FIRST_FACTOR) * p.pressure
        p_here = max(p.pressure, 1e-3 * p.kn)
    # search stages: a relative accuracy of the forces at hand
    tol = p.force_tol if st.tight else max(p.force_tol, SEARCH_TOL * d_mean * max(p.pressure, p_last))
    return tol, tol / (d_mean * max(p.pressure, p_last)), p_here


def _stage(rx: Relaxer, p: PackParams, st: _Search, stage: int, d_mean: float, r0, progress,
           checkpoint=None, resumed: bool = False) -> bool:
    """Relax one stage, record it and set up the next; whether the target is reached
    (``checkpoint``: of :func:`relax`; ``resumed``: the relaxer holds this stage's
    dynamics, saved inside it)."""
    tol, rel_tol, p_here = _stage_tolerance(p, st, d_mean, rx.method.integrator == "fire")
    rx.set_dynamics(p_here)
    r = relax(rx, tol, max_evals=10_000_000, label=f"pack stage {stage} s={st.s:.6f}", progress=progress,
              checkpoint=checkpoint, keep_velocity=resumed)
    if not r.converged:
        raise ParameterError("force_tol", f"relaxation did not reach {tol:g}")
    st.history.append((st.s, r.state.pressure, rel_tol))
    err = r.state.pressure / p.pressure - 1
    done = st.tight and abs(err) <= p.pressure_tol and r.state.fmax < p.force_tol
    compress = p.prepare == "compress"
    st.x, _ = rx.gather()
    if compress and err < 0:
        st.below = (st.x, st.history[-1][0])
    if not done:
        if abs(err) <= 0.5 * p.pressure_tol and not st.tight:
            st.tight = True  # close: tighten at the same scale
        else:
            if st.tight and p.tight_method is not None:
                # a tight stage left the band: search again by ``method`` at the search
                # tolerance, so that ``tight_method`` only ever takes the last decades of force
                st.tight = False
            st.s = next_scale(st.history, p, r0, p.container.area)
            if compress and err >= 0:
                # never decompress: compress again, by less, from a state below
                st.s, from_below = compress_scale(st.s, st.below[1], st.history[-1][0])
                x_from, _ = st.below if from_below else st.ramp
                rx.scatter_x(x_from)
                rx.zero_velocity()
                st.x = x_from
            rx.set_radii(st.s * R_SMALL, st.s * R_LARGE)
    return done


def _save(out: Path, ident: dict, p: PackParams, st: _Search, rx: Relaxer, wall_s: float) -> None:
    """``state.npz`` after a stage (``wall_s``: this call's wall time so far)."""
    extra = ({"x_below": st.below[0], "s_below": st.below[1], "x_ramp": st.ramp[0], "s_ramp": st.ramp[1]}
             if p.prepare == "compress" else {})
    if p.tight_method is not None:
        extra["handover_evaluations"] = st.handover_evaluations
    runfolder.save_state(
        out / STATE_FILE, ident, x=st.x, s=st.s, history=np.asarray(st.history, float).reshape(-1, 3),
        force_evaluations=st.tally.evaluations + rx.force_evaluations, wall_time_s=st.tally.wall_s + wall_s,
        iterations=st.tally.iterations + rx.iterations, tight=st.tight, **extra)


def _save_in_stage(out: Path, ident: dict, st: _Search, rx: Relaxer, stage: int, wall_s: float) -> None:
    """``stage_state.npz`` between two blocks of stage ``stage`` (MD): the dynamics
    (:class:`~screening.particles.engine.Resumed`) and the cost so far."""
    x, _ = rx.gather()
    dyn = rx.dynamics()  # collective under MPI: on every rank
    if is_root():
        runfolder.save_state(out / STAGE_FILE, ident, stage=stage, method=rx.method.name, x=x, **dyn.arrays(),
                             force_evaluations=st.tally.evaluations + rx.force_evaluations,
                             iterations=st.tally.iterations + rx.iterations, wall_time_s=st.tally.wall_s + wall_s)


def _first_relaxer(p: PackParams, st: _Search, out: Path, ident: dict, resume: bool, radius, make,
                   progress) -> tuple[Relaxer, bool]:
    """The relaxer a call starts with (``tight_method``'s past the hand-over), and whether
    it holds the dynamics of the stage the resumed search was stopped inside (its cost
    so far then goes to ``st.tally``)."""
    tight = st.tight and p.tight_method is not None
    method = li.METHODS[p.tight_method] if tight else None
    inside = load_in_stage(out, ident, len(st.history), (method or p.method_spec).name) \
        if resume and p.prepare != "pressure" else None
    if inside is None:
        return make(method, st.x, radius), False
    x, resumed, st.tally = inside
    progress and progress(f"[pack] resuming stage {len(st.history)} at step {resumed.step}")
    return make(method, x, radius, resumed), True


def _handover(live: list, method: li.Method, st: _Search, make, progress) -> None:
    """Replace the relaxer ``live[0]`` by a fresh one of ``method`` at its positions and
    radii (``make(method, x, radius)`` builds it); its work goes to the tally."""
    rx = live[0]
    x, radius = rx.gather()
    st.tally.add(rx.force_evaluations, rx.iterations)
    new = make(method, x, radius)
    rx.close()  # after the new one exists: the caller closes live[0] whatever happens
    live[0] = new
    progress and progress(f"[pack] hand-over to {method.name} after {st.tally.evaluations} evaluations")


def _search(live: list, p: PackParams, st: _Search, out: Path, ident: dict, r0, max_stages: int,
            progress, t0: float, make, resumed: bool = False) -> None:
    """Relax stages until the target pressure is met at the force tolerance (``live``:
    a one-element list holding the relaxer, which the hand-over replaces; ``t0``: the
    call's start on :func:`time.perf_counter`, for the saved wall time; ``resumed``: the
    relaxer holds the dynamics of the first stage, saved inside it)."""
    d_mean = float(2 * np.mean(r0))
    root = is_root()
    for stage in range(len(st.history), max_stages):
        if p.tight_method is not None:
            # tight stages by ``tight_method``; a tight stage that left the band hands back
            want = li.METHODS[p.tight_method] if st.tight else p.method_spec
            if live[0].method.name != want.name:
                _handover(live, want, st, make, progress)
        rx = live[0]

        def save(rx=rx, stage=stage):
            _save_in_stage(out, ident, st, rx, stage, time.perf_counter() - t0)
            stop_point("block of a packing stage")  # Ctrl-C: stop here, the block saved

        done = _stage(rx, p, st, stage, d_mean, r0, progress, None if rx.method.integrator == "fire" else save,
                      resumed)
        resumed = False
        if st.tight and st.handover_evaluations < 0 and p.tight_method is not None:
            # the search stages' cost, saved with the state that the hand-over starts from
            st.handover_evaluations = st.tally.evaluations + rx.force_evaluations
        if root:
            _save(out, ident, p, st, rx, time.perf_counter() - t0)
            (out / STAGE_FILE).unlink(missing_ok=True)  # the stage it saved inside is over
        if done:
            return
        stop_point("packing stage")  # Ctrl-C: stop here, the stage saved
    raise ParameterError("pressure", f"pressure {p.pressure} not reached within {p.pressure_tol:.1%} in "
                         f"{max_stages} stages (last {st.history[-1][1]:.4g})")


def pack(params: PackParams, out, force: bool = False, progress=stderr_progress,
         max_stages: int = 60) -> dict:
    """Make (or resume, or reuse) the packing described by ``params`` in folder ``out``.

    Returns the JSON summary (also written to ``out/packing.json``).
    """
    p = params.resolved()
    out = Path(out)
    ident = runfolder.jsonable(p.identity())
    status = runfolder.status(out, "pack", ident, (PACKING_FILE, SUMMARY_FILE), STATE_FILE, force)
    if status == "done":
        res = json.loads((out / SUMMARY_FILE).read_text())
        res["reused"] = True
        return res
    out.mkdir(parents=True, exist_ok=True)
    meta = {"kind": "pack", "parameters": ident, "versions": versions()}
    ids, types, r0, x0, s0 = initial_configuration(p)
    phi_first = first_phi(_first_factor(p.prepare) * p.pressure, p.kn, p.r_out, p.r_c)
    st = _start(p, status, out, ident, types, r0, x0, phi_first)
    warm = status == "resume" or p.start is not None
    # under mpiexec every rank runs this function on identical gathered data; only
    # rank 0 reports and writes
    root = is_root()
    if not root:
        progress = None
    elif status == "resume":
        progress and progress(f"[pack] resuming {out} after {len(st.history)} stages")

    def make(method, x_, rad_, resumed=None):
        return _relaxer(p, ids, types, rad_, x_, out, progress, root, method, resumed)

    first, inside = _first_relaxer(p, st, out, ident, status == "resume", (st.s if warm else s0) * r0, make,
                                   progress)
    live = [first]
    root and write_json(out / RUN_FILE, {**meta, "status": "running"})
    t0 = time.perf_counter()
    d_mean = float(2 * np.mean(r0))
    try:
        if not warm:
            _ramp(live[0], p, st, r0, phi_first, max(p.force_tol, 1e-3 * p.pressure * d_mean), d_mean, progress)
        if p.prepare == "pressure":
            _pressure_path(live, p, st, r0, warm, make, lambda rx: root and _save(
                out, ident, p, st, rx, time.perf_counter() - t0), progress)
        else:
            live[0].set_radii(st.s * R_SMALL, st.s * R_LARGE)
            _search(live, p, st, out, ident, r0, max_stages, progress, t0, make, inside)
        x, radius = live[0].gather()
        st.tally.add(live[0].force_evaluations, live[0].iterations)
        engine = dict(live[0].engine)
    finally:
        live[0].close()
    st.tally.wall_s += time.perf_counter() - t0
    result = _result(p, out, ident, x, radius, st, engine)
    if root:
        _write(out, meta, p, ids, types, x, radius, st, result)
    return {**result, "reused": False}


def _result(p: PackParams, out: Path, ident: dict, x, radius, st: _Search, engine: dict) -> dict:
    """The JSON summary of the finished packing (less provenance)."""
    summ = _contacts.summary(x, radius, p.container)
    return {
        "n": p.n, "pressure": summ.pressure, "pressure_wall": summ.pressure_wall,
        "pressure_centre": summ.pressure_centre, "fmax": summ.fmax, "phi": summ.phi,
        "z": summ.z, "n_rattlers": summ.n_rattlers, "n_contacts": summ.n_contacts,
        "force_evaluations": int(st.tally.evaluations), "iterations": int(st.tally.iterations),
        "wall_time_s": st.tally.wall_s, "stages": len(st.history), "radius_scale": st.s, "r_out": p.r_out,
        "r_c": p.r_c, "kn": p.kn, "kn_wall": p.kn_wall, "target_pressure": p.pressure, "method": p.method,
        "engine": engine, "seed": p.seed, "dir": str(out), "loadavg": list(os.getloadavg()),
        "start_pressure": None if p.start is None else ident["start"]["pressure"],
        # the default preparation adds no key: result files made before the option stay as they were
        **({} if p.prepare == "search" else {"prepare": p.prepare}),
        **({} if p.tight_method is None else {"tight_method": p.tight_method,
                                              "handover_evaluations": st.handover_evaluations}),
        **({} if p.precondition == "none" else {"precondition": p.precondition}),
    }


def _write(out: Path, meta: dict, p: PackParams, ids, types, x, radius, st: _Search, result: dict) -> None:
    """The result files of a finished packing; the search state goes."""
    c = _contacts.contacts(x, radius, p.container)
    write_text(out / DATA_FILE, li.render_data(ids, types, radius, x, box_half=p.r_out + 2.0,
                                               title=f"screening packing N={p.n} P={result['pressure']:.6g} "
                                                     f"seed={p.seed} r_out={p.r_out} r_c={p.r_c} (wall and "
                                                     "central disk not included)"))
    write_npz(out / PACKING_FILE, ids=ids, types=types, x=x, radius=radius, force=c.force,
              r_out=p.r_out, r_c=p.r_c, kn=p.kn, kn_wall=p.kn_wall, pressure=result["pressure"],
              pressure_wall=result["pressure_wall"], pressure_centre=result["pressure_centre"],
              phi=result["phi"], z=result["z"], n_rattlers=result["n_rattlers"], fmax=result["fmax"],
              seed=p.seed, radius_scale=st.s, target_pressure=p.pressure,
              history=np.asarray(st.history, float).reshape(-1, 3),
              provenance=np.array(to_json(meta)))
    write_json(out / SUMMARY_FILE, {**result, **meta})
    write_json(out / RUN_FILE, {**meta, "status": "done"})
    (out / STATE_FILE).unlink(missing_ok=True)
    (out / STAGE_FILE).unlink(missing_ok=True)
