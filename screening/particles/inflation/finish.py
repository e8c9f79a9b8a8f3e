"""The Newton finish of a ``step-fire`` inflation (``InflateParams(finish="newton")``).

FIRE's last decades of force cost ~½√κ_c·ln(2/ε) evaluations (thousands at N ≥ 5000);
after the inflation the contact network around the grown disk is set by the time
max |F| is ~1e-3, and Newton's method on the Hertz energy
(:func:`screening.particles.newton.newton_finish`) converges from there in a few steps,
each one sparse LU factorisation.  So: FIRE (the packing's method, the usual cascade of
force levels) to max |F| < :data:`NEWTON_START`, then Newton to the inflation's
``force_tol``.  Where Newton does not converge (a network still changing), FIRE goes on
from its own 1e-3 state, which the engine still holds, as the FIRE finish would: the
result is never worse balanced than FIRE's, and the record says so (``fallback``).

Newton runs in numpy on the gathered state, so the finish is serial only: under
``mpiexec`` it is refused (:func:`check_serial`) before any work.  A killed inflation
repeats its one stage from the reference state; FIRE and the factorisations are
deterministic, so the rerun ends where an uninterrupted one does.
"""

from __future__ import annotations

import os
import time

from screening.errors import ParameterError
from screening.particles.engine import Relaxer
from screening.particles.newton import newton_finish
from screening.particles.relax import Relaxed, relax

__all__ = ["NEWTON_MAX_ITER", "NEWTON_START", "check_serial", "relax_newton"]

#: FIRE hands over to Newton below this max |contact force| (force units): the state
#: from which the measurements found it converging in 2-3 steps after a 25 % inflation
NEWTON_START = 1e-3
#: Newton steps before FIRE takes over
NEWTON_MAX_ITER = 30


def check_serial() -> None:
    """Refuse the Newton finish under ``mpiexec`` (more than one rank)."""
    size = int(os.environ.get("PMI_SIZE", os.environ.get("OMPI_COMM_WORLD_SIZE", "1")))
    if size > 1:
        raise ParameterError("finish", f"'newton' runs serially only (numpy on the gathered state); this run "
                             f"has {size} MPI ranks: run it without mpiexec or with finish 'fire'")


def relax_newton(rx: Relaxer, force_tol: float, cascade, label: str, progress):
    """FIRE to :data:`NEWTON_START` by ``cascade(rx, tol)``, then the Newton finish to
    ``force_tol``; FIRE on from the loose state if Newton does not converge.

    Parameters
    ----------
    rx : Relaxer
        Holds the inflated state (radii and central disk already set).
    force_tol : float
        Final max |net contact force| (force units), judged by the numpy balance.
    cascade : callable
        ``cascade(rx, tol) -> Relaxed``: the FIRE relaxation (the inflation's cascade).
    label : str
    progress : callable or None

    Returns
    -------
    (x, Relaxed, dict)
        Final positions (in ``rx.gather()`` order), FIRE's last :class:`Relaxed` (its
        ``converged`` False where FIRE failed), and the record of the finish: FIRE's
        evaluations and seconds to the hand-over, its cost per evaluation, Newton's
        steps, factorisations, seconds and evaluations-equivalent, ``fallback``.
    """
    e0, t0 = rx.force_evaluations, time.perf_counter()
    loose = cascade(rx, max(force_tol, NEWTON_START))
    fire_s = time.perf_counter() - t0
    fire_evals = rx.force_evaluations - e0
    info = {"start_tol": NEWTON_START, "fire_evaluations": int(fire_evals), "fire_s": fire_s,
            "fire_cost_per_eval_s": fire_s / max(fire_evals, 1)}
    if not loose.converged:
        return None, loose, info
    x, radius = rx.gather()
    if loose.state.fmax < force_tol:  # FIRE got there on its own
        return x, loose, {**info, "newton_iterations": 0, "fallback": False}
    nw = newton_finish(x, radius, rx.container, force_tol=force_tol, max_iter=NEWTON_MAX_ITER,
                       eval_cost_s=info["fire_cost_per_eval_s"])
    info.update(newton_iterations=nw.iterations, newton_factorisations=nw.factorisations,
                newton_s=nw.wall_s, newton_solve_s=nw.solve_s,
                newton_evaluations_equivalent=nw.evaluations_equivalent, newton_fmax=nw.fmax,
                newton_fmax_history=[float(f) for f in nw.fmax_history], newton_released=nw.released,
                fallback=not nw.converged)
    if progress:
        progress(f"{label}: Newton from max|F| {loose.state.fmax:.3g}: {nw.iterations} steps, max|F| "
                 f"{nw.fmax:.3g}, {nw.wall_s:.2f} s ({nw.evaluations_equivalent:.0f} evaluations-equivalent)")
    if nw.converged:
        return nw.x, loose, info
    tight = relax(rx, force_tol, max_evals=20_000_000, label=label + " (FIRE after Newton)", progress=progress)
    x, _ = rx.gather()
    return x, tight, info
