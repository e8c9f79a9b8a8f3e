r"""Pressure sweeps: pack, inflate and estimate κ for every (pressure, sample).

A sweep folder holds ``sweep.json`` (the system: N, method, tolerances, inflation and
κ settings — fixed for the folder) and one folder per task,
``tasks/P<pressure>_s<sample>/``, with the packing and inflation files of
:mod:`screening.particles.packing` / :mod:`screening.particles.inflation` and, written last and atomically,
the task's small result files:

``kappa.json``
    the full :func:`screening.analysis.kappa.estimate_kappa` result (profile, fits, dipole curve);
``map.npz``
    a 160×160 grid of the coarse-grained |d| (for the paper's Fig. 1);
``result.json``
    the row of the results table — its presence marks the task done.

Rerunning the same command skips done tasks and resumes unfinished ones (the packing
resumes from its last saved stage); a killed sweep loses at most the tasks in flight.
More pressures or samples can be added to an existing folder.  Only the small result
files need to be kept (committed) for a later session to resume: the bulky
``*.npz``/``*.data`` files of finished tasks are not read again.

Seeds: sample ``s`` uses seed ``seed + s`` at every pressure, so adding pressures
never changes an existing task.

Parallelism uses existing executors, never a home-made scheduler: local worker
processes (:class:`concurrent.futures.ProcessPoolExecutor`), a Dask distributed cluster
(``executor="dask"``, ``scheduler`` = its address; needs ``dask[distributed]``) or MPI
(``executor="mpi"``, :class:`mpi4py.futures.MPIPoolExecutor`, launched as
``mpiexec -n K python -m mpi4py.futures -m screening sweep ...``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from screening import runfolder
from screening.errors import ParameterError, require_positive
from screening.provenance import machine, versions, write_json, write_npz, write_text

__all__ = ["SweepSpec", "task_dir", "analyse", "table_row", "run_task", "run_sweep",
           "reanalyse", "collect", "COLUMNS"]

COLUMNS = ["pressure_target", "sample", "seed", "n", "pressure", "pressure_wall", "phi", "z",
           "n_rattlers", "model", "kappa", "kappa2", "kappa_err", "kappa2_err",
           "kappa_fit", "kappa2_fit", "kappa2_fit_err", "kappa_dipole", "kappa2_dipole",
           "kappa2_dipole_err", "fit_score", "chi2_dof_elastic", "chi2_dof_elastic_compliant",
           "chi2_dof_screened", "chi2_dof_localised", "fe_residual_screened",
           "fe_residual_elastic", "alpha_graded", "alpha_graded_err",
           "chi2_dof_graded_power", "p_graded_power", "chi2_dof_graded_pressure",
           "p_graded_pressure", "r_p_two_zone", "r_p_two_zone_err", "ratio_two_zone",
           "chi2_dof_two_zone", "p_two_zone", "d0", "r_in", "r_out", "wall_time_s"]


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes.

    Attributes
    ----------
    n : int
        Disks per packing (>= 10).
    pressures : tuple of float
        Target pressures (> 0).
    samples : int
        Independent samples per pressure (>= 1).
    seed : int
        Seed of sample 0 (sample s uses seed + s).
    method : str or None
        Relaxation method of :mod:`screening.particles.packing` (None: its default).
    force_tol : float
        Max |net contact force| per disk, packing and inflation.
    by : float
        Relative inflation of the central disk.
    protocol : str
        Inflation protocol, one of :data:`screening.particles.inflation.PROTOCOLS`.
    kn_wall : float or None
        Hertz stiffness of the wall, packing and inflation (``None``: ``kn``).
    warm : bool
        Prepare the pressures of each sample along one decompression history: the
        packing at each pressure starts from the sample's packing at the next higher
        pressure (:class:`screening.particles.packing.PackParams` ``start``) instead of a fresh
        random configuration.  Samples stay independent (seed + s); the tasks of one
        sample then run in order, highest pressure first.
    bootstrap : int
        Bootstrap replicates of the κ estimate.
    fe_check : bool
        FE cross-check in the κ estimate.
    """

    n: int
    pressures: tuple
    samples: int = 1
    seed: int = 0
    method: str | None = None
    force_tol: float = 1e-6
    by: float = 0.25
    bootstrap: int = 200
    fe_check: bool = True
    protocol: str = "staged-fire"
    kn_wall: float | None = None
    warm: bool = False

    def __post_init__(self):
        if isinstance(self.n, bool) or int(self.n) != self.n or self.n < 10:
            raise ParameterError("--n", f"must be an integer >= 10, got {self.n!r}")
        if len(self.pressures) == 0:
            raise ParameterError("--pressures", "give at least one pressure")
        for p in self.pressures:
            if not (isinstance(p, (int, float)) and math.isfinite(p) and p > 0):
                raise ParameterError("--pressures", f"must all be finite and > 0, got {p!r}")
        if int(self.samples) != self.samples or self.samples < 1:
            raise ParameterError("--samples", f"must be an integer >= 1, got {self.samples!r}")
        require_positive("--force-tol", self.force_tol)
        if not 0 < self.by <= 1:
            raise ParameterError("--by", f"must be in (0, 1], got {self.by!r}")
        from screening.particles.inflation import PROTOCOLS

        if self.protocol not in PROTOCOLS:
            raise ParameterError("--protocol", f"must be one of {list(PROTOCOLS)}, got {self.protocol!r}")
        if self.kn_wall is not None:
            require_positive("--kn-wall", self.kn_wall)
        from screening.analysis.kappa import KappaOptions

        try:  # the estimator's own check, before any packing is made
            KappaOptions(bootstrap=self.bootstrap)
        except ParameterError as exc:
            raise ParameterError("--bootstrap", str(exc).split(": ", 1)[1]) from None
        object.__setattr__(self, "pressures", tuple(sorted({float(p) for p in self.pressures},
                                                           reverse=True)))
        object.__setattr__(self, "n", int(self.n))

    def system(self) -> dict:
        """The settings that must agree between a folder and a rerun."""
        d = asdict(self)
        for k in ("pressures", "samples"):
            d.pop(k)
        return d

    def tasks(self):
        return [(p, s) for p in self.pressures for s in range(self.samples)]


# settings added after the first sweeps: a folder that lacks one ran its default
SYSTEM_DEFAULTS = {"protocol": "staged-fire", "kn_wall": None, "warm": False}


def pressure_range(lo, hi, count):
    """``count`` pressures log-spaced from ``lo`` to ``hi`` (both > 0)."""
    lo, hi = require_positive("--pressure-range LO", lo), require_positive("--pressure-range HI", hi)
    if not lo < hi:
        raise ParameterError("--pressure-range", f"needs LO < HI, got {lo}, {hi}")
    if int(count) != count or count < 2:
        raise ParameterError("--count", f"must be an integer >= 2, got {count!r}")
    return tuple(float(f"{p:.4g}") for p in np.geomspace(lo, hi, int(count)))


def task_dir(root, pressure, sample) -> Path:
    return Path(root) / "tasks" / f"P{pressure:.6g}_s{sample}"


def table_row(n, pressure, sample, seed, pack_summary, k):
    """One row of the results table (see :data:`COLUMNS`).

    Beside the verdict's four models, the elastic null models with moduli varying in r
    (:mod:`screening.analysis.kappa.graded`): the power-law exponent α of ``graded_power`` with its
    error, the core radius r_p [length] and modulus ratio of ``two_zone``, and for each
    (``graded_pressure`` too, where the run has its contact forces) χ²/dof and the p of
    its test against Eq. 1; None where not fitted."""
    fe = k.get("fe_check") or {}
    chi = k["fit"]["chi2_dof"]
    g = k.get("graded") or {}
    gp, gq, tz = (g.get(m) or {} for m in ("graded_power", "graded_pressure", "two_zone"))
    return {
        "pressure_target": pressure, "sample": sample, "seed": seed, "n": n,
        "pressure": pack_summary["pressure"], "pressure_wall": pack_summary["pressure_wall"],
        "phi": pack_summary["phi"], "z": pack_summary["z"],
        "n_rattlers": pack_summary.get("n_rattlers"),
        "model": k["model"], "kappa": k["kappa"], "kappa2": k["kappa2"],
        "kappa_err": k["kappa_err"], "kappa2_err": k["kappa2_err"],
        "kappa_fit": k["fit"]["kappa"], "kappa2_fit": k["fit"]["kappa2"],
        "kappa2_fit_err": k["fit"]["kappa2_err"],
        "kappa_dipole": k["dipole"]["kappa"], "kappa2_dipole": k["dipole"]["kappa2"],
        "kappa2_dipole_err": k["dipole"]["kappa2_err"], "fit_score": k["fit"]["score"],
        **{f"chi2_dof_{m}": chi[m] for m in chi},
        "fe_residual_screened": fe.get("screened"), "fe_residual_elastic": fe.get("elastic"),
        "alpha_graded": gp.get("alpha"), "alpha_graded_err": gp.get("alpha_err"),
        "chi2_dof_graded_power": gp.get("chi2_dof"), "p_graded_power": gp.get("p_value"),
        "chi2_dof_graded_pressure": gq.get("chi2_dof"), "p_graded_pressure": gq.get("p_value"),
        "r_p_two_zone": tz.get("r_p"), "r_p_two_zone_err": tz.get("r_p_err"),
        "ratio_two_zone": tz.get("ratio"), "chi2_dof_two_zone": tz.get("chi2_dof"),
        "p_two_zone": tz.get("p_value"),
        "d0": k["d0"], "r_in": k["r_in"], "r_out": k["r_out"],
    }


def _map(x_before, d, r_in, r_out, n=160, width=3.0):
    """|d| of the kernel-coarse-grained field on an n×n grid (NaN outside the annulus)."""
    from screening.analysis.cg_field import kernel_average

    s = np.linspace(-r_out, r_out, n)
    X, Y = np.meshgrid(s, s)
    R = np.hypot(X, Y)
    inside = (R > r_in) & (R < r_out)
    mag = np.full(X.shape, np.nan, dtype=np.float32)
    w = max(width, 2.5 * r_out / n)
    v = kernel_average(x_before, d, np.column_stack([X[inside], Y[inside]]), w, conserve=False)
    mag[inside] = np.hypot(v[:, 0], v[:, 1])
    return mag


def analyse(data, folder, bootstrap=200, fe_check=True, seed=0, extra=None):
    """κ estimate of one inflation (``data`` as from :func:`screening.analysis.kappa.read_inflation`)
    written to ``folder/kappa.json`` with the |d| map ``folder/map.npz``; returns it."""
    from screening.analysis.coarse import remove_rigid_rotation
    from screening.analysis.kappa import KappaOptions, estimate_kappa, particle_data

    folder = Path(folder)
    p = particle_data(data)
    k = estimate_kappa(p.positions, p.displacements, r_in=p.r_in, r_out=p.r_out, centre=p.centre,
                       d0=p.d0, mask=p.mask, options=KappaOptions(bootstrap=bootstrap,
                                                                  fe_check=fe_check,
                                                                  seed=seed),
                       pressure=p.pressure).to_dict()
    d, _ = remove_rigid_rotation(p.positions, p.positions + p.displacements)
    write_json(folder / "kappa.json", {**k, "versions": versions(), **(extra or {})})
    write_npz(folder / "map.npz", magnitude=_map(p.positions, d, p.r_in, p.r_out),
              r_in=p.r_in, r_out=p.r_out)
    return {**k, **(extra or {})}


def _file_log(path):
    """A progress callback appending time-stamped lines to ``path`` — a task runs for
    up to hours, and its worker has no terminal: ``tail -f`` this file to follow it."""
    def log(msg):
        with open(path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {msg}\n")
    return log


def run_task(spec_sys: dict, pressure: float, sample: int, root: str, omp_threads: int = 1,
             log=None, start=None) -> dict:
    """Pack, inflate and estimate κ for one (pressure, sample); returns the table row.

    Idempotent: a task whose ``result.json`` exists is returned as it is.  ``log`` is
    the progress callback of the packing and inflation; by default their lines go to
    ``tasks/P<pressure>_s<sample>/progress.log``.  ``start``: the folder of the
    packing to start from (a warm sweep, :func:`run_chain`).
    """
    from screening.particles.inflation import InflateParams, inflate
    from screening.analysis.kappa import read_inflation
    from screening.particles.packing import PackParams, pack

    folder = task_dir(root, pressure, sample)
    done = folder / "result.json"
    if done.exists():
        return json.loads(done.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    seed = int(spec_sys["seed"]) + int(sample)
    kw = dict(n=spec_sys["n"], pressure=pressure, seed=seed, force_tol=spec_sys["force_tol"],
              omp_threads=omp_threads)
    if spec_sys.get("method"):
        kw["method"] = spec_sys["method"]
    if spec_sys.get("kn_wall") is not None:
        kw["kn_wall"] = spec_sys["kn_wall"]
    if start is not None:
        kw["start"] = str(start)
    log = log or _file_log(folder / "progress.log")
    ps = pack(PackParams(**kw), folder, progress=log)
    inflate(folder, InflateParams(by=spec_sys["by"], protocol=spec_sys.get("protocol", "staged-fire")),
            progress=log)
    k = analyse(read_inflation(folder), folder, spec_sys["bootstrap"], spec_sys["fe_check"],
                seed, {"pressure_target": pressure, "sample": sample, "seed": seed})
    row = table_row(spec_sys["n"], pressure, sample, seed, ps, k)
    row["wall_time_s"] = time.perf_counter() - t0
    row["protocol"] = spec_sys.get("protocol", "staged-fire")
    # Wall times are only comparable on the same machine; a sweep resumed across
    # sessions may finish its tasks on different ones.
    row["machine"] = machine()
    row["versions"] = versions()
    write_json(done, row)
    return row


def _task_packing(spec_sys: dict, pressure: float, sample: int, root: str, omp_threads: int, start):
    """The packing folder of a done task, made again if its bulky files are gone (a
    warm sweep resumed on another machine from its small result files alone)."""
    from screening.particles.packing import PACKING_FILE, PackParams, pack

    folder = task_dir(root, pressure, sample)
    if not (folder / PACKING_FILE).exists():
        kw = dict(n=spec_sys["n"], pressure=pressure, seed=int(spec_sys["seed"]) + int(sample),
                  force_tol=spec_sys["force_tol"], omp_threads=omp_threads, method=spec_sys.get("method") or
                  PackParams.method, kn_wall=spec_sys.get("kn_wall"), start=None if start is None else str(start))
        pack(PackParams(**kw), folder, force=True, progress=_file_log(folder / "progress.log"))
    return folder


def run_chain(spec_sys: dict, pressures, sample: int, root: str, omp_threads: int = 1, todo=None) -> list:
    """The tasks of one sample of a warm sweep, highest pressure first, each packing
    starting from the previous one; returns the rows of the tasks in ``todo`` (all
    by default)."""
    rows, start = [], None
    for p in sorted(pressures, reverse=True):
        if todo is None or p in todo:
            rows.append((p, run_task(spec_sys, p, sample, root, omp_threads, start=start)))
        start = _task_packing(spec_sys, p, sample, root, omp_threads, start)
        if todo is not None and not any(q < p for q in todo):
            break
    return rows


def _check_folder(root: Path, spec: SweepSpec):
    meta = root / "sweep.json"
    system = spec.system()
    if meta.exists():
        old = json.loads(meta.read_text())
        if "system" in old:
            old["system"] = {**SYSTEM_DEFAULTS, **old["system"]}
        if old.get("system") != system:
            saved = old.get("system", {})
            diff = {k: (saved.get(k), system.get(k)) for k in runfolder.differing(saved, system)}
            name = next(iter(diff), "DIR")
            raise ParameterError(f"--{name.replace('_', '-')}" if name != "DIR" else "--out",
                                 f"{root} holds a sweep with different settings "
                                 f"(folder, asked): {diff}; use another --out")
        pressures = sorted(set(old.get("pressures", [])) | set(spec.pressures), reverse=True)
        samples = max(int(old.get("samples", 1)), spec.samples)
    else:
        pressures, samples = list(spec.pressures), spec.samples
    write_json(meta, {"system": system, "pressures": pressures, "samples": samples,
                      "versions": versions()})


def _executor(kind, workers, scheduler):
    if kind == "local":
        if workers == 1:
            return None
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=workers)
    if kind == "dask":
        try:
            from dask.distributed import Client
        except ImportError:
            raise ParameterError("--executor", "dask needs 'pip install dask[distributed]'") from None
        return Client(scheduler) if scheduler else Client(n_workers=workers, threads_per_worker=1)
    if kind == "mpi":
        try:
            from mpi4py.futures import MPIPoolExecutor
        except ImportError:
            raise ParameterError("--executor", "mpi needs 'pip install mpi4py'") from None
        return MPIPoolExecutor()
    raise ParameterError("--executor", f"must be local, dask or mpi, got {kind!r}")


def run_sweep(spec: SweepSpec, out, workers=1, executor="local", scheduler=None,
              progress=None, max_tasks=None, omp_threads=1) -> dict:
    """Run (or resume) a sweep into folder ``out``; returns the collected table.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Sweep folder.
    workers : int
        Local worker processes (``executor="local"``).
    omp_threads : int
        OpenMP threads of LAMMPS in each worker.  Default 1: when the cores are shared
        (other workers, other jobs) OpenMP threads spin-wait at every barrier — measured
        6.4× slower with 2 threads than 1 at N = 20 000 on this 2-core machine under
        load (``benchmarks/results/particles.md``).  More cores are better used by more
        workers (independent tasks) or by MPI ranks.
    executor : {"local", "dask", "mpi"}
    scheduler : str, optional
        Dask scheduler address.
    progress : callable, optional
        ``progress(message)`` after each task: done/total, elapsed, estimate.
    max_tasks : int, optional
        Stop after this many newly computed tasks (used to test resuming).
    """
    if int(workers) != workers or workers < 1:
        raise ParameterError("--workers", f"must be an integer >= 1, got {workers!r}")
    if int(omp_threads) != omp_threads or omp_threads < 1:
        raise ParameterError("--omp-threads", f"must be an integer >= 1, got {omp_threads!r}")
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    _check_folder(root, spec)
    system = spec.system()
    tasks = spec.tasks()
    pending = [t for t in tasks if not (task_dir(root, *t) / "result.json").exists()]
    total, done0 = len(tasks), len(tasks) - len(pending)
    todo = pending if max_tasks is None else pending[:max_tasks]
    omp = int(omp_threads)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    finished = 0

    def report(p, s, row):
        nonlocal finished
        finished += 1
        el = time.perf_counter() - t0
        left = len(todo) - finished
        eta = el / finished * left
        say(f"[sweep] {done0 + finished}/{total} tasks done (P={p:g}, sample {s}: "
            f"{row['model']}, kappa={row['kappa']}) elapsed {el:.0f} s, estimate {eta:.0f} s left")

    say(f"[sweep] {done0}/{total} tasks already done, {len(todo)} to run "
        f"(each task logs its progress to {root / 'tasks'}/P*_s*/progress.log)")
    ex = _executor(executor, workers, scheduler)
    if spec.warm:
        # one unit per sample: its pressures in order, each packing from the previous
        pressures = sorted({p for p, _ in tasks}, reverse=True)
        units = {s: sorted({p for p, s2 in todo if s2 == s}, reverse=True) for s in sorted({s for _, s in todo})}
        if ex is None:
            for s, ps in units.items():
                for p, row in run_chain(system, pressures, s, str(root), omp, ps):
                    report(p, s, row)
            return collect(root)
        if executor == "dask":
            from dask.distributed import as_completed as done_order

            futs = {ex.submit(run_chain, system, pressures, s, str(root), omp, ps, pure=False): s
                    for s, ps in units.items()}
        else:
            from concurrent.futures import as_completed as done_order

            futs = {ex.submit(run_chain, system, pressures, s, str(root), omp, ps): s for s, ps in units.items()}
        for f in done_order(futs):
            for p, row in f.result():
                report(p, futs[f], row)
        ex.close() if executor == "dask" else ex.shutdown()
        return collect(root)
    if ex is None:
        for p, s in todo:
            report(p, s, run_task(system, p, s, str(root), omp))
    elif executor == "dask":
        from dask.distributed import as_completed

        futs = {ex.submit(run_task, system, p, s, str(root), omp, pure=False): (p, s)
                for p, s in todo}
        for f in as_completed(futs):
            report(*futs[f], f.result())
        ex.close()
    else:
        from concurrent.futures import as_completed

        with ex:
            futs = {ex.submit(run_task, system, p, s, str(root), omp): (p, s) for p, s in todo}
            for f in as_completed(futs):
                report(*futs[f], f.result())
    return collect(root)


def reanalyse(out, progress=None) -> dict:
    """Recompute κ (``kappa.json``, ``map.npz``, ``result.json``) of every done task
    whose ``inflation.npz`` is still present — after a change of the estimator — keeping
    its packing.  Tasks without their inflation file are left as they are (and listed)."""
    from screening.analysis.kappa import read_inflation

    root = Path(out)
    system = json.loads((root / "sweep.json").read_text())["system"]
    skipped = []
    for f in sorted((root / "tasks").glob("*/result.json")):
        row = json.loads(f.read_text())
        folder = f.parent
        if not (folder / "inflation.npz").exists():
            skipped.append(folder.name)
            continue
        if progress:
            progress(f"[sweep] reanalysing {folder.name}")
        k = analyse(read_inflation(folder), folder, system["bootstrap"], system["fe_check"],
                    row["seed"], {"pressure_target": row["pressure_target"],
                                  "sample": row["sample"], "seed": row["seed"]})
        new = table_row(row["n"], row["pressure_target"], row["sample"], row["seed"], row, k)
        new["wall_time_s"] = row.get("wall_time_s")
        new["machine"] = row.get("machine")
        new["versions"] = versions()
        write_json(f, new)
    table = collect(root)
    table["not_reanalysed"] = skipped
    return table


def collect(out) -> dict:
    """Gather the finished tasks' rows; write ``results.csv`` and ``results.json``."""
    root = Path(out)
    rows = []
    for f in sorted((root / "tasks").glob("*/result.json")):
        rows.append(json.loads(f.read_text()))
    rows.sort(key=lambda r: (-r["pressure_target"], r["sample"]))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    write_text(root / "results.csv", buf.getvalue())
    meta = json.loads((root / "sweep.json").read_text()) if (root / "sweep.json").exists() else {}
    table = {"sweep": meta, "rows": rows, "versions": versions()}
    write_json(root / "results.json", table)
    return table
