"""Mechanically stable disk packings at a target pressure, made with LAMMPS.

The scene (docs/physics.md): N frictionless disks, half of radius 0.45 and half 0.65 (times
a common scale ``s``), mass 1, inside a fixed circular wall of radius ``r_out`` around a
fixed central disk of radius ``r_c``; Hertz contacts (:mod:`screening.particles.contacts`).

How the pressure is reached.  The wall and the central disk stay fixed; the disk radii
are scaled by ``s`` (the ratio 0.45 : 0.65 is kept; ``radius_scale`` is reported and
stays within ~1 % of 1 at the paper's density).  Start from a random, overlap-free
configuration (random sequential addition at φ = 0.4), compress in a few unjammed
steps to the φ that the Hertz scaling ``P ≈ 0.2 kn (φ − 0.84)^{3/2}`` predicts, then
search ``s``: near jamming ``P^{2/3}`` is linear in φ, so a secant step on
``P^{2/3}(φ)``, safeguarded by bisection between bracketing states, converges in a
few stages even at low P, where P jumps steeply with ``s``.  Each stage relaxes to a
loose force tolerance; the last ones to the requested tolerance.

Convergence is always judged by :func:`screening.particles.contacts.summary` on the gathered
positions (contact forces only), never by LAMMPS's own force array.  Rattlers (fewer
than three contacts) that still carry a force — typically a disk squeezed between two
others, whose vanishing Hertz stiffness makes it the last and slowest thing to relax —
are moved off along their net force until they touch nothing (they carry no load).

Resuming: the output folder holds ``run.json`` (parameters, status) and ``state.npz``
(positions after the last finished stage plus the search history); a new call with
the same parameters continues from there.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from screening.particles import contacts as _contacts
from screening.particles.lammps import input as li
from screening.errors import ParameterError, require_positive
from screening import runfolder
from screening.particles.engine import Relaxer, _progress, relax
from screening.particles.pressure_search import _phi_of_scale, first_phi, next_scale
from screening.provenance import versions, write_json, write_npz, write_text

R_SMALL, R_LARGE = 0.45, 0.65
PHI_START = 0.4   # random sequential addition is quick well below its limit φ ≈ 0.547
RAMP_PHI = (0.55, 0.7, 0.8)  # unjammed intermediate densities of the initial compression
# relative force tolerance (of P d̄) of a search stage: 10x looser far from the target
# or 10x tighter near it both cost more evaluations (docs/particles.md)
SEARCH_TOL = 1e-3
# the first jammed state is made at this multiple of the target, then decompressed
FIRST_FACTOR = 20.0
PREPARE = ("search", "compress")
# prepare="compress": the first jammed state at this fraction of the target
COMPRESS_FIRST = 0.5


def default_r_out(n: int) -> float:
    """The paper's density: ``172 √(N / 80 000)`` (length units)."""
    return 172.0 * math.sqrt(n / 80000.0)


def default_r_c(r_out: float) -> float:
    """Default central-disk radius: 5, or ``r_out / 4`` for small containers.

    5 ≈ 8 mean disk radii: large enough that the inflation is a smooth boundary
    displacement for the surrounding disks, small against ``r_out = 172`` so the
    response is measured over a decade and a half of radii (and ``r_in = 5`` is the
    value the resonance example of docs/physics.md uses).
    """
    return min(5.0, r_out / 4.0)


@dataclass(frozen=True)
class PackParams:
    """Parameters of one packing run (all lengths in disk-radius units of the paper).

    Attributes
    ----------
    n : int
        Number of disks (>= 10); half small, half large (a random half, from the seed).
    pressure : float
        Target virial pressure (force / length), see :mod:`screening.particles.contacts`.
    seed : int
        Seed of the initial random configuration and of the size assignment.
    r_out : float or None
        Wall radius; ``None``: :func:`default_r_out`.
    r_c : float or None
        Central-disk radius; ``None``: :func:`default_r_c`.
    kn : float
        Hertz stiffness of disk–disk and disk–central-disk contacts (force/length^1.5).
    kn_wall : float or None
        Hertz stiffness of disk–wall contacts; ``None``: equal to ``kn``.
    method : str
        Relaxation method, a key of :data:`screening.particles.lammps.input.METHODS`.
    force_tol : float
        Required max over disks of |net contact force| (force units).
    pressure_tol : float
        Required relative accuracy of the pressure.
    dt : float or None
        Time step override for the method (``None``: the method's tuned default), in
        units of the contact time at the current pressure for the adaptive methods
        (``fire``, ``fire-lepton``, ``md``), in LAMMPS time units for ``group``.
    omp_threads : int
        OpenMP threads for the pair force (``gran/hertz/history/omp``).
    prepare : {"search", "compress"}
        How the target is approached.  ``search``: the first jammed state is made at
        20× the target and decompressed to it (fastest).  ``compress``: the research
        group's way — the packing is only ever compressed: after a state above the
        target the search goes back to the last state below it (or to the unjammed
        start) and compresses by less, so the final state is reached from below.
    start : str or None
        Folder of a finished packing of the same disks (same ``n``, ``seed``,
        container and stiffnesses) at a higher pressure: the search starts from its
        state and decompresses, instead of from a fresh random configuration
        (a warm start along one decompression history; measured 3.3× fewer force
        evaluations at N = 2000, P = 3 → 0.4, docs/particles.md).  The identity
        records the start packing's parameters, not its path (read back from a
        result file, ``start`` is that dict: enough to describe the run, not to
        repeat it).
    """

    n: int
    pressure: float
    seed: int = 0
    r_out: float | None = None
    r_c: float | None = None
    kn: float = 2e5
    kn_wall: float | None = None
    method: str = li.DEFAULT_METHOD
    force_tol: float = 1e-6
    pressure_tol: float = 0.01
    dt: float | None = None
    omp_threads: int = 1
    prepare: str = "search"
    start: str | dict | None = None

    def resolved(self) -> "PackParams":
        """Validated copy with every default filled in (raises :class:`ParameterError`)."""
        if not isinstance(self.n, (int, np.integer)) or self.n < 10:
            raise ParameterError("n", f"must be an integer >= 10, got {self.n!r}")
        if self.n > 5_000_000:
            raise ParameterError("n", f"must be <= 5000000, got {self.n!r}")
        require_positive("pressure", self.pressure)
        require_positive("kn", self.kn)
        require_positive("force_tol", self.force_tol)
        require_positive("pressure_tol", self.pressure_tol)
        if self.pressure_tol >= 0.5:
            raise ParameterError("pressure_tol", f"must be in (0, 0.5), got {self.pressure_tol!r}")
        if self.method not in li.METHODS:
            raise ParameterError("method", f"must be one of {sorted(li.METHODS)}, got {self.method!r}")
        if self.prepare not in PREPARE:
            raise ParameterError("prepare", f"must be one of {list(PREPARE)}, got {self.prepare!r}")
        if not (1 <= int(self.omp_threads) <= 64):
            raise ParameterError("omp_threads", f"must be in 1..64, got {self.omp_threads!r}")
        r_out = default_r_out(self.n) if self.r_out is None else require_positive("r_out", self.r_out)
        r_c = default_r_c(r_out) if self.r_c is None else float(self.r_c)
        if not (0 < r_c <= r_out / 2):
            raise ParameterError("r_c", f"must satisfy 0 < r_c <= r_out/2 = {r_out / 2:.4g}, got {r_c!r}")
        kn_wall = self.kn if self.kn_wall is None else require_positive("kn_wall", self.kn_wall)
        dt = li.METHODS[self.method].dt if self.dt is None else require_positive("dt", self.dt)
        area = math.pi * (r_out ** 2 - r_c ** 2)
        disk_area = math.pi * (R_SMALL ** 2 * (self.n // 2) + R_LARGE ** 2 * (self.n - self.n // 2))
        if disk_area / area > 1.5:
            raise ParameterError("r_out", f"container far too small for {self.n} disks "
                                 f"(φ at unit radii {disk_area / area:.2f})")
        # Hertz is a small-overlap law: at P = 0.01 kn the typical overlap is ~10 % of a radius
        p_max = 0.01 * self.kn
        if self.pressure > p_max:
            raise ParameterError("pressure", f"must be <= 0.01 kn = {p_max:.4g} (beyond, overlaps exceed "
                                 f"~10 % of a radius and the Hertz law is meaningless), got {self.pressure!r}")
        # the pressure must be resolvable at the force tolerance: typical contact force P·d
        if self.pressure * 2 * R_SMALL < 100 * self.force_tol:
            raise ParameterError("pressure", f"must be >= 100 force_tol / 0.9 = {100 * self.force_tol / 0.9:.3g} "
                                 f"so that contact forces (~P·d) exceed the force tolerance, got {self.pressure!r}")
        if self.start is not None and not isinstance(self.start, dict):  # a dict: a recorded identity
            if self.prepare != "search":
                raise ParameterError("start", "a warm start decompresses: it needs prepare='search'")
            sp = _start_run(self.start)["parameters"]
            mine = {"n": int(self.n), "seed": int(self.seed), "r_out": float(r_out), "r_c": float(r_c),
                    "kn": float(self.kn), "kn_wall": float(kn_wall)}
            bad = [k for k, v in mine.items() if sp.get(k) != v]
            if bad:
                raise ParameterError("start", f"{self.start} holds other disks or another container: "
                                     + ", ".join(f"{k} {sp.get(k)!r} != {mine[k]!r}" for k in bad))
            if not sp["pressure"] > self.pressure * (1 + self.pressure_tol):
                raise ParameterError("start", f"the start packing's pressure {sp['pressure']} must exceed the "
                                     f"target {self.pressure} (a warm start decompresses)")
        return dataclasses.replace(self, n=int(self.n), pressure=float(self.pressure), seed=int(self.seed),
                                   r_out=float(r_out), r_c=float(r_c), kn=float(self.kn),
                                   kn_wall=float(kn_wall), dt=float(dt), omp_threads=int(self.omp_threads),
                                   force_tol=float(self.force_tol), pressure_tol=float(self.pressure_tol))

    def identity(self) -> dict:
        """The parameters that define the packing (not how fast it is computed)."""
        d = dataclasses.asdict(self)
        d.pop("omp_threads")
        if d["prepare"] == "search":  # the folders made before the option hold the same runs
            d.pop("prepare")
        if d["start"] is None:
            d.pop("start")
        elif not isinstance(d["start"], dict):
            d["start"] = _start_run(self.start)["parameters"]
        return d

    @property
    def method_spec(self) -> li.Method:
        return dataclasses.replace(li.METHODS[self.method], dt=self.dt)


def _start_run(folder) -> dict:
    """``run.json`` of the finished packing in ``folder`` (a warm start)."""
    import json

    f = Path(folder)
    if not (f / RUN_FILE).exists() or not (f / PACKING_FILE).exists():
        raise ParameterError("start", f"{folder} holds no finished packing ({PACKING_FILE})")
    run = json.loads((f / RUN_FILE).read_text())
    if run.get("status") != "done":
        raise ParameterError("start", f"the packing in {folder} is not finished")
    return run


# --------------------------------------------------------------------------- initial state

def initial_configuration(p: PackParams):
    """Random overlap-free disks at φ = :data:`PHI_START`, from ``p.seed``.

    Returns
    -------
    ids : (N,) int array (1..N); types : (N,) int array; r0 : (N,) unscaled radii;
    x : (N, 2) positions; s : the radius scale of this configuration.
    """
    rng = np.random.default_rng(p.seed)
    n = p.n
    types = np.where(rng.permutation(n) < n // 2, li.SMALL, li.LARGE)
    r0 = np.where(types == li.SMALL, R_SMALL, R_LARGE)
    area = math.pi * (p.r_out ** 2 - p.r_c ** 2)
    s = math.sqrt(PHI_START * area / np.sum(math.pi * r0 ** 2))
    radius = s * r0
    # random sequential addition on a cell grid (cell = largest diameter)
    cell = 2 * radius.max()
    grid: dict[tuple[int, int], list[int]] = {}
    x = np.zeros((n, 2))
    # larger disks first: they are the hard ones to fit late
    order = np.argsort(-radius, kind="stable")
    for i in order:
        ri = radius[i]
        lo, hi = (p.r_c + ri) ** 2, (p.r_out - ri) ** 2
        for u, v in rng.random((1000, 2)):
            rr = math.sqrt(lo + u * (hi - lo))
            th = 2 * math.pi * v
            px, py = rr * math.cos(th), rr * math.sin(th)
            cx, cy = int((px + p.r_out) // cell), int((py + p.r_out) // cell)
            ok = True
            for a in (cx - 1, cx, cx + 1):
                for b in (cy - 1, cy, cy + 1):
                    for j in grid.get((a, b), ()):
                        if (x[j, 0] - px) ** 2 + (x[j, 1] - py) ** 2 < (ri + radius[j]) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                x[i] = px, py
                grid.setdefault((cx, cy), []).append(i)
                break
        else:  # pragma: no cover - RSA at φ = 0.5 essentially never fails
            raise ParameterError("n", f"could not place disk {i} without overlap at φ = {PHI_START}")
    return np.arange(1, n + 1), types, r0, x, s


# --------------------------------------------------------------------------- the run

RUN_FILE, STATE_FILE, PACKING_FILE, SUMMARY_FILE, DATA_FILE = (
    "run.json", "state.npz", "packing.npz", "packing.json", "packing.data")


def load_packing(folder) -> dict:
    """Arrays and scalars of ``packing.npz`` as a dict of numpy values."""
    with np.load(Path(folder) / PACKING_FILE) as z:
        return {k: z[k] for k in z.files}


def pack(params: PackParams, out, force: bool = False, progress=_progress, max_stages: int = 60) -> dict:
    """Make (or resume, or reuse) the packing described by ``params`` in folder ``out``.

    Returns the JSON summary (also written to ``out/packing.json``).
    """
    p = params.resolved()
    out = Path(out)
    ident = runfolder.jsonable(p.identity())
    status = runfolder.status(out, "pack", ident, (PACKING_FILE, SUMMARY_FILE), STATE_FILE, force)
    if status == "done":
        import json

        res = json.loads((out / SUMMARY_FILE).read_text())
        res["reused"] = True
        return res
    out.mkdir(parents=True, exist_ok=True)
    meta = {"kind": "pack", "parameters": ident, "versions": versions()}
    ids, types, r0, x0, s0 = initial_configuration(p)
    area = _contacts.container_area(p.r_out, p.r_c)
    compress = p.prepare == "compress"
    phi_first = first_phi((COMPRESS_FIRST if compress else FIRST_FACTOR) * p.pressure, p.kn, p.r_out, p.r_c)
    below = None  # compress: (x, s) of the last state below the target
    history: list[tuple[float, float]] = []
    evals0, wall0, iters0 = 0, 0.0, 0
    tight = False
    if status == "resume":
        z = runfolder.load_state(out / STATE_FILE, ident, "packing")
        x0 = z["x"]
        s_cur = float(z["s"])
        history = [tuple(h) for h in z["history"].tolist()]
        evals0, wall0, iters0 = int(z["force_evaluations"]), float(z["wall_time_s"]), int(z["iterations"])
        tight = bool(z["tight"])
        if compress:
            below = (z["x_below"], float(z["s_below"]))
            ramp = (z["x_ramp"], float(z["s_ramp"]))
    elif p.start is not None:
        if isinstance(p.start, dict):
            raise ParameterError("start", "must be the folder of the start packing, not its parameters")
        st = load_packing(p.start)
        if not np.array_equal(st["types"], types):
            raise ParameterError("start", f"{p.start} holds other disk sizes than seed {p.seed} gives")
        x0, s_cur = st["x"], float(st["radius_scale"])
    else:
        s_cur = math.sqrt(phi_first * area / np.sum(math.pi * r0 ** 2))
    warm = status == "resume" or p.start is not None
    method = p.method_spec
    rx = Relaxer(method, ids, types, (s_cur if warm else s0) * r0, x0, p.r_out, p.r_c,
                 p.kn, p.kn_wall, p.omp_threads, workdir=out, progress=progress)
    # under mpiexec every rank runs this function on identical gathered data; only
    # rank 0 reports and writes
    root = rx.rank == 0
    if not root:
        progress = None
        rx.boundary.progress = None
    if root:
        if status == "resume":
            progress and progress(f"[pack] resuming {out} after {len(history)} stages")
        write_json(out / RUN_FILE, {**meta, "status": "running"})
    t0 = time.perf_counter()
    d_mean = float(2 * np.mean(r0))
    loose_tol = max(p.force_tol, 1e-3 * p.pressure * d_mean)
    fire = method.integrator == "fire"
    try:
        if not warm:
            # unjammed ramp: a direct jump from φ = 0.4 overlaps disks by half a radius,
            # which damped MD does not survive
            phi0 = _phi_of_scale(1.0, r0, area)
            for k, phi in enumerate(f for f in RAMP_PHI if f < phi_first):
                sk = math.sqrt(phi / phi0)
                rx.set_radii(sk * R_SMALL, sk * R_LARGE)
                rx.set_dynamics(1e-3 * p.kn)
                relax(rx, max(loose_tol, 1e-2 * p.pressure * d_mean), max_evals=10_000_000,
                      label=f"pack ramp phi={phi}", progress=progress)
            if compress:  # unjammed: the first state below the target
                x_r, r_r = rx.gather()
                ramp = below = (x_r, float(r_r[0] / r0[0]))
        rx.set_radii(s_cur * R_SMALL, s_cur * R_LARGE)
        s = None
        for stage in range(len(history), max_stages):
            tol = p.force_tol if tight else loose_tol
            # the pressure the stage relaxes at sets the time step: FIRE shrinks a step
            # that proves too long, MD does not, so MD takes the last (higher) pressure
            if history:
                p_last = history[-1][1]
                p_here = max(p.pressure, math.sqrt(p_last * p.pressure) if fire else p_last)
            else:
                p_last = (COMPRESS_FIRST if compress else FIRST_FACTOR) * p.pressure
                p_here = max(p.pressure, 1e-3 * p.kn)
            if not tight:  # search stages: a relative accuracy of the forces at hand
                tol = max(p.force_tol, SEARCH_TOL * d_mean * max(p.pressure, p_last))
            rel_tol = tol / (d_mean * max(p.pressure, p_last))
            rx.set_dynamics(p_here)
            s = relax(rx, tol, max_evals=10_000_000, label=f"pack stage {stage} s={s_cur:.6f}", progress=progress)
            if not s["converged"]:
                raise ParameterError("force_tol", f"relaxation did not reach {tol:g}")
            history.append((s_cur, s["pressure"], rel_tol))
            err = s["pressure"] / p.pressure - 1
            done = tight and abs(err) <= p.pressure_tol and s["fmax"] < p.force_tol
            x, _ = rx.gather()
            if compress and err < 0:
                below = (x, history[-1][0])
            if not done:
                if abs(err) <= 0.5 * p.pressure_tol and not tight:
                    tight = True  # close: tighten at the same scale
                else:
                    s_cur = next_scale(history, p, r0, area)
                    if compress and err >= 0:
                        # never decompress: compress again, by less, from a state below
                        x_from, s_from = below if s_cur > below[1] else ramp
                        rx.scatter_x(x_from)
                        rx.zero_velocity()
                        x = x_from
                    rx.set_radii(s_cur * R_SMALL, s_cur * R_LARGE)
            extra = {"x_below": below[0], "s_below": below[1], "x_ramp": ramp[0], "s_ramp": ramp[1]} if compress else {}
            root and runfolder.save_state(
                out / STATE_FILE, ident, x=x, s=s_cur, history=np.asarray(history, float).reshape(-1, 3),
                force_evaluations=evals0 + rx.force_evaluations, wall_time_s=wall0 + time.perf_counter() - t0,
                iterations=iters0 + rx.iterations, tight=tight, **extra)
            if done:
                break
        else:
            raise ParameterError("pressure", f"pressure {p.pressure} not reached within {p.pressure_tol:.1%} in "
                                 f"{max_stages} stages (last {history[-1][1]:.4g})")
        x, radius = rx.gather()
        evals = evals0 + rx.force_evaluations
        iters = iters0 + rx.iterations
        engine = dict(rx.engine)
    finally:
        rx.close()
    wall = wall0 + time.perf_counter() - t0
    c = _contacts.contacts(x, radius, p.r_out, p.r_c, p.kn, p.kn_wall)
    summ = _contacts.summary(x, radius, p.r_out, p.r_c, p.kn, p.kn_wall)
    result = {
        "n": p.n, "pressure": summ["pressure"], "pressure_wall": summ["pressure_wall"],
        "pressure_centre": summ["pressure_centre"], "fmax": summ["fmax"], "phi": summ["phi"],
        "z": summ["z"], "n_rattlers": summ["n_rattlers"], "n_contacts": summ["n_contacts"],
        "force_evaluations": int(evals), "iterations": int(iters), "wall_time_s": wall,
        "stages": len(history), "radius_scale": s_cur, "r_out": p.r_out, "r_c": p.r_c,
        "kn": p.kn, "kn_wall": p.kn_wall, "target_pressure": p.pressure, "method": p.method, "engine": engine,
        "seed": p.seed, "dir": str(out), "loadavg": list(os.getloadavg()),
        "start_pressure": None if p.start is None else ident["start"]["pressure"],
    }
    if not root:
        return {**result, "reused": False}
    write_text(out / DATA_FILE, li.render_data(ids, types, radius, x, box_half=p.r_out + 2.0,
                                               title=f"screening packing N={p.n} P={summ['pressure']:.6g} "
                                                     f"seed={p.seed} r_out={p.r_out} r_c={p.r_c} (wall and "
                                                     "central disk not included)"))
    write_npz(out / PACKING_FILE, ids=ids, types=types, x=x, radius=radius, force=c.force,
              r_out=p.r_out, r_c=p.r_c, kn=p.kn, kn_wall=p.kn_wall, pressure=summ["pressure"],
              pressure_wall=summ["pressure_wall"], pressure_centre=summ["pressure_centre"],
              phi=summ["phi"], z=summ["z"], n_rattlers=summ["n_rattlers"], fmax=summ["fmax"],
              seed=p.seed, radius_scale=s_cur, target_pressure=p.pressure,
              history=np.asarray(history, float).reshape(-1, 3),
              provenance=_provenance_text(meta))
    write_json(out / SUMMARY_FILE, {**result, **meta})
    write_json(out / RUN_FILE, {**meta, "status": "done"})
    (out / STATE_FILE).unlink(missing_ok=True)
    return {**result, "reused": False}


def _provenance_text(meta) -> np.ndarray:
    from screening.provenance import to_json

    return np.array(to_json(meta))
