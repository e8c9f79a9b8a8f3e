"""Running a sweep: open (or resume) its folder, run the pending tasks on an executor,
collect the table; and recomputing κ of the done tasks (:func:`reanalyse`)."""

from __future__ import annotations

import json
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from screening import runfolder
from screening.errors import ParameterError
from screening.pipelines.sweep.engines import check_engine
from screening.pipelines.sweep.executor import Executor, check_executor
from screening.pipelines.sweep.remote import Place, deliver, run_chain_remote, run_remote
from screening.pipelines.sweep.results import analyse, collect, table_row
from screening.pipelines.sweep.spec import SYSTEM_DEFAULTS, SweepSpec
from screening.pipelines.sweep.task import task_dir
from screening.provenance import versions, write_json

__all__ = ["OpenSweep", "open_sweep", "run_sweep", "reanalyse"]


def _check_folder(root: Path, spec: SweepSpec):
    """Refuse a folder of another sweep (naming the first differing setting, or ``out``);
    write ``sweep.json`` with the union of the folder's and the asked pressures/samples;
    returns the sweep's ``id`` (made once: workers check they see this very sweep)."""
    meta = root / "sweep.json"
    system = spec.system()
    if meta.exists():
        old = json.loads(meta.read_text())
        if "system" in old:
            old["system"] = {**SYSTEM_DEFAULTS, **old["system"]}
        if old.get("system") != system:
            saved = old.get("system", {})
            diff = {k: (saved.get(k), system.get(k)) for k in runfolder.differing(saved, system)}
            raise ParameterError(next(iter(diff), "out"),
                                 f"{root} holds a sweep with different settings "
                                 f"(folder, asked): {diff}; use another --out")
        pressures = sorted(set(old.get("pressures", [])) | set(spec.pressures), reverse=True)
        samples = max(int(old.get("samples", 1)), spec.samples)
    else:
        pressures, samples = list(spec.pressures), spec.samples
    kept = {k: old[k] for k in ("id", "engine", "mixed_engines") if meta.exists() and k in old}
    kept.setdefault("id", uuid.uuid4().hex)
    write_json(meta, {"system": system, "pressures": pressures, "samples": samples,
                      "versions": versions(), **kept})
    return kept["id"]


class _Report:
    """``progress`` after each finished task: done/total, elapsed and an estimate of the
    time left — the tasks still to run, ``slots`` at a time, each taking the mean wall
    time of the tasks finished so far."""

    def __init__(self, say, done0: int, total: int, to_run: int, slots: int = 1):
        self.say, self.done0, self.total, self.to_run = say, done0, total, to_run
        self.slots = max(1, slots)
        self.finished, self.task_time, self.t0 = 0, 0.0, time.perf_counter()

    def estimate(self, wall_time_s) -> float:
        """Seconds left once a task of ``wall_time_s`` has finished (counted here)."""
        self.finished += 1
        el = time.perf_counter() - self.t0
        self.task_time += wall_time_s if wall_time_s is not None else el * self.slots / self.finished
        left = self.to_run - self.finished
        return self.task_time / self.finished * left / max(1, min(self.slots, left))

    def __call__(self, p, s, row):
        eta = self.estimate(row.get("wall_time_s"))
        el = time.perf_counter() - self.t0
        self.say(f"[sweep] {self.done0 + self.finished}/{self.total} tasks done (P={p:g}, sample {s}: "
                 f"{row['model']}, kappa={row['kappa']}) elapsed {el:.0f} s, estimate {eta:.0f} s left"
                 f" ({self.slots} at a time)")


@dataclass(frozen=True)
class OpenSweep:
    """A sweep whose folder is checked and whose executor is started: :meth:`run` it.

    Attributes
    ----------
    spec : SweepSpec
    root : Path
        The sweep folder.
    todo : list of (float, int)
        The (pressure, sample) tasks this run computes.
    omp_threads : int
        OpenMP threads of LAMMPS in each worker.
    executor : Executor
    report : callable
        ``report(pressure, sample, row)`` after each finished task.
    place : Place
        Where the workers compute (:mod:`screening.pipelines.sweep.remote`).
    allow_mixed_engines : bool
        Accept tasks that ran on another engine than the sweep's
        (:mod:`screening.pipelines.sweep.engines`).
    """

    spec: SweepSpec
    root: Path
    todo: list
    omp_threads: int
    executor: Executor
    report: _Report
    place: Place
    allow_mixed_engines: bool = False

    def _accept(self, p, s, result):
        """A task's result: its files into this folder, its engine checked, reported."""
        deliver(self.root, result)
        check_engine(self.root, result.name, result.row, self.allow_mixed_engines)
        self.report(p, s, result.row)

    def _jobs(self):
        place, omp = self.place, self.omp_threads
        if not self.spec.warm:
            return run_remote, [((p, s), (self.spec.task(p, s), place, omp)) for p, s in self.todo]
        # one job per sample: its pressures in order, each packing from the previous
        samples = sorted({s for _, s in self.todo})
        return run_chain_remote, [(s, (self.spec, s, place, omp,
                                       sorted({p for p, s2 in self.todo if s2 == s}, reverse=True)))
                                  for s in samples]

    def run(self) -> dict:
        """Run the pending tasks, shut the executor down; returns the collected table."""
        fn, jobs = self._jobs()
        with self.executor:
            for key, result in self.executor.results(fn, jobs):
                if self.spec.warm:
                    for r in result:
                        self._accept(r.row["pressure_target"], key, r)
                else:
                    self._accept(*key, result)
        return collect(self.root)


def _positive_int(name, value):
    if value is None:
        return None
    if int(value) != value or value < 1:
        raise ParameterError(name, f"must be an integer >= 1, got {value!r}")
    return int(value)


def open_sweep(spec: SweepSpec, out, workers=None, executor="local", scheduler=None,
               progress=None, max_tasks=None, omp_threads=1, allow_mixed_engines=False,
               worker_dir=None) -> OpenSweep:
    """Check the run's parameters and the folder ``out`` (created, ``sweep.json``
    written), say how many tasks are left and start the executor — every error about
    the caller's parameters is raised here, before any task runs.  Parameters as
    :func:`run_sweep`."""
    _positive_int("workers", workers)
    omp = _positive_int("omp_threads", omp_threads)
    check_executor(executor, scheduler)  # before anything is written
    root = Path(out).absolute()  # workers elsewhere: never relative to their own cwd
    root.mkdir(parents=True, exist_ok=True)
    place = Place(str(root), _check_folder(root, spec), None if worker_dir is None else str(worker_dir))
    tasks = spec.tasks()
    pending = [t for t in tasks if not (task_dir(root, *t) / "result.json").exists()]
    todo = pending if max_tasks is None else pending[:max_tasks]
    say = progress or (lambda msg: None)
    pool = Executor(executor, workers, scheduler)
    report = _Report(say, len(tasks) - len(pending), len(tasks), len(todo), pool.slots())
    say(f"[sweep] {report.done0}/{report.total} tasks already done, {len(todo)} to run "
        f"(each task logs its progress to {root / 'tasks'}/P*_s*/progress.log)"
        + (f", {report.slots} at a time" if report.slots > 1 else ""))
    return OpenSweep(spec, root, todo, omp, pool, report, place, bool(allow_mixed_engines))


def run_sweep(spec: SweepSpec, out, workers=None, executor="local", scheduler=None,
              progress=None, max_tasks=None, omp_threads=1, allow_mixed_engines=False,
              worker_dir=None) -> dict:
    """Run (or resume) a sweep into folder ``out``; returns the collected table.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Sweep folder.
    workers : int, optional
        Tasks in flight at once (:class:`screening.pipelines.sweep.executor.Executor`):
        local worker processes (default 1), the size of a new Dask cluster (default 1),
        the MPI pool's workers used (default all).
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
    allow_mixed_engines : bool
        Accept a task that ran on another engine (pair style, boundary, method) than
        the sweep's first (``sweep.json`` ``engine``); refused by default.
    worker_dir : path, optional
        The workers do not share the client's filesystem: each computes in
        ``worker_dir/<sweep id>/`` on its own disk (relative: to its working
        directory), and the small result files travel back to ``out``.  Default: the
        workers compute in ``out`` (absolute path), a worker that does not see it
        fails with an error naming ``worker_dir``.

    Raises
    ------
    ParameterError
        Naming ``workers``, ``omp_threads``, ``executor``, ``out``,
        ``allow_mixed_engines`` (a task on another engine) or the setting of
        ``spec`` on which the folder's sweep differs; or the error of a task's packing,
        inflation or estimate.
    """
    return open_sweep(spec, out, workers, executor, scheduler, progress, max_tasks,
                      omp_threads, allow_mixed_engines, worker_dir).run()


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
