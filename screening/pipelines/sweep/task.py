"""One task of a sweep: pack, inflate and estimate κ for one (pressure, sample), in its
own folder ``tasks/P<pressure>_s<sample>/``; and the chain of one sample's tasks of a
warm sweep."""

from __future__ import annotations

import json
import time
from pathlib import Path

from screening.pipelines.sweep.engines import task_engine
from screening.pipelines.sweep.lock import LOCK_LOG, TaskLock
from screening.pipelines.sweep.results import analyse, table_row
from screening.pipelines.sweep.spec import SweepSpec, TaskSpec
from screening.provenance import machine, versions, write_json

__all__ = ["task_name", "task_dir", "run_task", "run_chain"]


def task_name(pressure, sample) -> str:
    """The name of task (``pressure``, ``sample``): its folder's, ``P<pressure>_s<sample>``."""
    return f"P{pressure:.6g}_s{sample}"


def task_dir(root, pressure, sample) -> Path:
    """The folder of task (``pressure``, ``sample``) in sweep folder ``root``."""
    return Path(root) / "tasks" / task_name(pressure, sample)


def _file_log(path):
    """A progress callback appending time-stamped lines to ``path`` — a task runs for
    up to hours, and its worker has no terminal: ``tail -f`` this file to follow it."""
    def log(msg):
        with open(path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {msg}\n")
    return log


def _pack_params(task: TaskSpec, omp_threads: int, start):
    """The packing parameters of ``task`` (``start``: the folder of the packing to start
    from, or None); the method and wall stiffness default as the packing's own."""
    from screening.particles.packing.params import PackParams

    kw = dict(n=task.n, pressure=task.pressure, seed=task.seed, force_tol=task.force_tol,
              omp_threads=omp_threads)
    if task.method:
        kw["method"] = task.method
    if task.kn_wall is not None:
        kw["kn_wall"] = task.kn_wall
    if start is not None:
        kw["start"] = str(start)
    return PackParams(**kw)


def run_task(task: TaskSpec, root: str, omp_threads: int = 1, log=None, start=None) -> dict:
    """Pack, inflate and estimate κ for one (pressure, sample); returns the table row.

    Idempotent: a task whose ``result.json`` exists is returned as it is.  ``log`` is
    the progress callback of the packing and inflation; by default their lines go to
    ``tasks/P<pressure>_s<sample>/progress.log``.  ``start``: the folder of the
    packing to start from (a warm sweep, :func:`run_chain`).
    """
    folder = task_dir(root, task.pressure, task.sample)
    done = folder / "result.json"
    if done.exists():
        return json.loads(done.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    log = log or _file_log(folder / "progress.log")
    # one copy at a time: another process may hold this task (a sweep rerun while the
    # orphaned tasks of a killed client still run); wait for it, or take over its lock
    # when it is gone (screening.pipelines.sweep.lock); said in a dot-file, as the
    # owner's packing may not have started in the folder yet
    with TaskLock(folder, say=_file_log(folder / LOCK_LOG)):
        if done.exists():
            return json.loads(done.read_text())
        row = _compute(task, folder, omp_threads, log, start)
        write_json(done, row)
    return row


def _compute(task: TaskSpec, folder: Path, omp_threads: int, log, start) -> dict:
    """The packing, inflation and κ estimate of ``task`` in ``folder``; its row."""
    from screening.analysis.kappa import read_inflation
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams
    from screening.particles.packing.driver import pack

    t0 = time.perf_counter()
    ps = pack(_pack_params(task, omp_threads, start), folder, progress=log)
    infl = inflate(folder, InflateParams(by=task.by, protocol=task.protocol), progress=log)
    k = analyse(read_inflation(folder), folder, task.bootstrap, task.fe_check, task.seed,
                {"pressure_target": task.pressure, "sample": task.sample, "seed": task.seed})
    row = table_row(task.n, task.pressure, task.sample, task.seed, ps, k)
    row["wall_time_s"] = time.perf_counter() - t0
    row["protocol"] = task.protocol
    row["engine"] = task_engine(ps, infl)
    # Wall times are only comparable on the same machine; a sweep resumed across
    # sessions may finish its tasks on different ones.
    row["machine"] = machine()
    row["versions"] = versions()
    return row


def _task_packing(task: TaskSpec, root: str, omp_threads: int, start) -> Path:
    """The packing folder of a done task, made again if its bulky files are gone (a
    warm sweep resumed on another machine from its small result files alone)."""
    from screening.particles.packing.driver import pack
    from screening.particles.packing.files import PACKING_FILE

    folder = task_dir(root, task.pressure, task.sample)
    if not (folder / PACKING_FILE).exists():
        with TaskLock(folder, say=_file_log(folder / LOCK_LOG)):
            if not (folder / PACKING_FILE).exists():
                pack(_pack_params(task, omp_threads, start), folder, force=True,
                     progress=_file_log(folder / "progress.log"))
    return folder


def run_chain(spec: SweepSpec, sample: int, root: str, omp_threads: int = 1, todo=None) -> list:
    """The tasks of one sample of a warm sweep, highest pressure first, each packing
    starting from the previous one; returns ``(pressure, row)`` of the tasks in ``todo``
    (all by default)."""
    rows, start = [], None
    for p in spec.pressures:
        task = spec.task(p, sample)
        if todo is None or p in todo:
            rows.append((p, run_task(task, root, omp_threads, start=start)))
        start = _task_packing(task, root, omp_threads, start)
        if todo is not None and not any(q < p for q in todo):
            break
    return rows
