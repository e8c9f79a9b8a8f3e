"""``staged-fire`` / ``step-fire``, and FIRE from any state of a packing.

Growing the central disk pushes the disks touching it deep into it, so every FIRE
relaxation after a boundary step runs as a cascade of force levels
(:func:`relax_cascade`).
"""

from __future__ import annotations

from screening.errors import ParameterError
from screening.particles import contacts as _contacts
from screening.particles.container import Container
from screening.particles.engine import Relaxer
from screening.particles.inflation.finish import relax_newton
from screening.particles.inflation.params import NEWTON_FINISH
from screening.particles.inflation.run import InflationRun, Source
from screening.particles.lammps.input import D_MEAN
from screening.particles.lammps.runtime import is_root
from screening.particles.relax import Relaxed, relax
from screening.particles.stop import stop_point
from screening.particles.tally import RunTally

__all__ = ["inflate_fire", "relax_cascade", "relax_fire"]


def relax_cascade(rx: Relaxer, force_tol: float, p_est: float, label: str, progress) -> Relaxed:
    """Relax after a boundary step, with a time step matched to the force scale.

    Growing the central disk pushes the disks touching it deep into it: their contact
    forces are orders of magnitude above the packing's ``P d̄``, and a time step tuned for
    P is unstable for them (FIRE then halves and regrows its step again and again).
    Relax in levels instead — each with the time step of its current largest force,
    down to a tenth of it — until the forces are back to the packing's scale.
    """
    x, r = rx.gather()
    f = _contacts.summary(x, r, rx.container).fmax
    while f > 10 * p_est * D_MEAN:
        rx.set_dynamics(f / D_MEAN)
        s = relax(rx, max(force_tol, 0.1 * f), max_evals=20_000_000, label=label + f" (force level {f:.3g})",
                  progress=progress)
        if not s.converged:
            return s
        f = s.state.fmax
    # the disks around the grown disk now sit at a far higher local pressure than the
    # packing did: the central-disk pressure sets the stable step of the last level
    x, r = rx.gather()
    s = _contacts.summary(x, r, rx.container)
    rx.set_dynamics(max(p_est, s.pressure, s.pressure_centre))
    return relax(rx, force_tol, max_evals=20_000_000, label=label, progress=progress)


def relax_fire(source: Source, x, container: Container, force_tol: float, tally: RunTally, label: str,
               progress, radius=None):
    """FIRE (the packing's method) from ``x`` in ``container``: the relaxed x.

    ``radius``: the disk radii (default the packing's).  Adds its force evaluations and
    iterations to ``tally``.
    """
    pp = source.params
    disks = source.disks(x, radius)
    rx = Relaxer(pp.method_spec, disks, container, pp.omp_threads, workdir=source.folder, progress=progress)
    try:
        p_est = _contacts.summary(x, disks.radius, container).p_scale
        s = relax_cascade(rx, force_tol, p_est, label, progress if is_root() else None)
        if not s.converged:
            raise ParameterError("force_tol", f"{label}: FIRE did not reach {force_tol:g}")
        x1, _ = rx.gather()
        tally.add(rx.force_evaluations, rx.iterations)
    finally:
        rx.close()
    return x1


def inflate_fire(run: InflationRun, x0, p_est: float, z, max_stages: int | None):
    """``staged-fire`` / ``step-fire``: equal radius steps, each relaxed by FIRE.

    Parameters
    ----------
    run : InflationRun
    x0 : (N, 2) array
        The reference state (before the inflation).
    p_est : float
        Its pressure scale (:attr:`ContactSummary.p_scale`).
    z : dict or None
        The checkpoint being resumed.
    max_stages : int or None
        Stop after this many stages in this call.

    Returns
    -------
    (x_after, engine, extra)
        ``x_after`` None when stopped early (``extra`` then says where).
    """
    ip, pp, progress = run.params, run.source.params, run.progress
    k0, x_start = (0, x0) if z is None else (int(z["stage"]), z["x"])
    if z is not None:
        p_est = float(z["p_est"])
    r_c0 = run.container.r_c
    r_c_start = r_c0 * (1.0 + run.by * k0 / ip.stages)
    rx = Relaxer(pp.method_spec, run.disks(x_start), run.container.with_r_c(r_c_start), pp.omp_threads,
                 workdir=run.source.folder, progress=progress)
    root = is_root()
    if not root:
        progress = None
        rx.quiet()
    if k0 and progress:
        progress(f"[inflate] resuming {run.source.folder} after {k0} of {ip.stages} stages")
    base = RunTally(run.tally.evaluations, run.tally.iterations)
    extra = {}
    try:
        for k in range(k0 + 1, ip.stages + 1):
            r_c = r_c0 * (1.0 + run.by * k / ip.stages)
            rx.set_r_c(r_c)
            label = f"inflate stage {k}/{ip.stages} r_c={r_c:.5g}"
            x1, s, extra = _relax_stage(rx, run.force_tol, p_est, label, progress, ip.finish)
            if not s.converged:
                raise ParameterError("force_tol", f"inflation stage {k} did not reach {run.force_tol:g}")
            p_est = s.state.p_scale
            run.tally.set_since(base, rx.force_evaluations, rx.iterations)
            if root and k < ip.stages:
                run.checkpoint.save(x=x1, stage=k, p_est=p_est)
            if k < ip.stages:
                stop_point("inflation stage")  # Ctrl-C: stop here, the stage saved
            if max_stages is not None and k - k0 >= max_stages and k < ip.stages:
                return None, None, {"stages_done": k}
        engine = dict(rx.engine)
    finally:
        rx.close()
    return x1, engine, extra


def _relax_stage(rx: Relaxer, force_tol: float, p_est: float, label: str, progress, finish: str):
    """One stage's relaxation by ``finish``: ``(x, Relaxed, extra)``, ``extra`` the
    Newton finish's record (``{}`` for FIRE's)."""
    if finish == NEWTON_FINISH:
        x, s, info = relax_newton(rx, force_tol, lambda r, tol: relax_cascade(r, tol, p_est, label, progress),
                                  label, progress)
        return x, s, {"finish": finish, "newton": info}
    s = relax_cascade(rx, force_tol, p_est, label, progress)
    return (rx.gather()[0] if s.converged else None), s, {}
