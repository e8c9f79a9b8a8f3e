"""``step-damped``: one radius step, the research group's damped dynamics, a FIRE finish.

The dynamics runs in blocks of :data:`DAMPED_BLOCK` steps; after each block the
positions, velocities and LAMMPS's atom order are checkpointed, so that a resumed run
continues bit for bit (serial runs).  Once the
avalanche is over (the hand-over threshold) or the disks are at rest, FIRE finishes.
"""

from __future__ import annotations

import dataclasses

from screening.particles.engine import Relaxer, Resumed
from screening.particles.inflation.fire import relax_fire
from screening.particles.inflation.run import InflationRun
from screening.particles.lammps import input as li
from screening.particles.lammps.runtime import is_root
from screening.particles.relax import DampedRelaxed, relax_damped
from screening.particles.stop import stop_point
from screening.particles.tally import RunTally

__all__ = ["DAMPED_BLOCK", "inflate_damped"]

# steps of damped dynamics between checkpoints
DAMPED_BLOCK = 20_000


def _dynamics(run: InflationRun, rx: Relaxer, p_ref: float, extra: dict, max_steps: int | None, progress):
    """Blocks of damped dynamics until at rest, handed over, or ``max_steps`` (then None)."""
    base = RunTally(run.tally.evaluations, run.tally.iterations)
    st0 = extra["damped_steps"]
    root = is_root()

    def count():
        run.tally.set_since(base, rx.force_evaluations, rx.iterations)
        extra["damped_steps"] = st0 + rx.iterations

    rx.set_dynamics(p_ref)
    while True:
        s = relax_damped(rx, run.force_tol, DAMPED_BLOCK, block=DAMPED_BLOCK, handover=run.params.handover,
                         p_ref=p_ref, label=f"inflate step-damped r_c={run.r_c_after:.5g}", progress=progress)
        count()
        if s.converged or s.handover:
            return s
        # gathered on every rank (collective under MPI), written by the root
        x, _ = rx.gather()
        dyn = rx.dynamics()
        root and run.checkpoint.save(x=x, **dyn.arrays(), phase="damped", damped_steps=extra["damped_steps"])
        stop_point("block of damped dynamics")  # Ctrl-C: stop here, the block saved
        if max_steps is not None and rx.iterations >= max_steps:
            return None


def _damped_phase(run: InflationRun, x_start, p_ref: float, resumed: Resumed | None, extra: dict,
                  max_steps: int | None):
    """The damped dynamics from ``x_start``: (x, engine, s), x None when stopped early."""
    method = dataclasses.replace(li.METHODS["damped"], dt=run.params.dt)
    progress = run.progress
    rx = Relaxer(method, run.disks(x_start), run.container.with_r_c(run.r_c_after),
                 run.source.params.omp_threads, workdir=run.source.folder, progress=progress, resumed=resumed)
    if not is_root():
        progress = None
        rx.quiet()
    if resumed is not None and progress:
        progress(f"[inflate] resuming the damped dynamics of {run.source.folder} at step {resumed.step}")
    try:
        s = _dynamics(run, rx, p_ref, extra, max_steps, progress)
        if s is None:
            return None, None, None
        x1, _ = rx.gather()
        engine = dict(rx.engine)
        extra["ke_after_damped"] = s.ke
    finally:
        rx.close()
    return x1, engine, s


def _handover_record(s: DampedRelaxed, steps: int) -> dict:
    return {"step": steps, "fmax": s.state.fmax, "ke": s.ke, "threshold": s.threshold,
            "pressure": s.state.pressure}


def inflate_damped(run: InflationRun, x0, p_ref: float, z, max_steps: int | None):
    """``step-damped``: one step, damped dynamics, optionally finished by FIRE.

    Parameters
    ----------
    run : InflationRun
    x0 : (N, 2) array
        The reference state (before the inflation).
    p_ref : float
        Its pressure: the time step and the hand-over threshold follow it.
    z : dict or None
        The checkpoint being resumed.
    max_steps : int or None
        Stop after about this many steps of dynamics in this call.

    Returns
    -------
    (x_after, engine, extra)
        ``x_after`` None when stopped early (``extra`` then says where).
    """
    phase = "damped" if z is None else str(z["phase"])
    x_start = x0 if z is None else z["x"]
    extra = {"damped_steps": int(z["damped_steps"]) if z is not None else 0, "handover_at": None}
    if phase == "damped":
        resumed = None if z is None else Resumed.from_arrays(z)
        x1, engine, s = _damped_phase(run, x_start, p_ref, resumed, extra, max_steps)
        if x1 is None:
            return None, None, {"damped_steps": extra["damped_steps"]}
        if s.converged:
            return x1, engine, extra
        extra["handover_at"] = _handover_record(s, extra["damped_steps"])
        is_root() and run.checkpoint.save(x=x1, phase="fire", damped_steps=extra["damped_steps"],
                                          handover_fmax=s.state.fmax, handover_ke=s.ke)
    else:
        x1 = x_start
        extra["handover_at"] = {"step": extra["damped_steps"], "fmax": float(z["handover_fmax"]),
                                "ke": float(z["handover_ke"])}
        engine = {"pair": li.METHODS["damped"].pair, "boundary": li.METHODS["damped"].boundary}
    x2 = relax_fire(run.source, x1, run.container.with_r_c(run.r_c_after), run.force_tol, run.tally,
                    "inflate step-damped: FIRE finish", run.progress if is_root() else None, run.radius_after)
    return x2, {**engine, "finish": run.source.params.method}, extra
