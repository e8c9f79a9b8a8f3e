r"""Pressure sweeps: pack, inflate and estimate κ for every (pressure, sample).

A sweep folder holds ``sweep.json`` (the system: N, method, tolerances, inflation and
κ settings — fixed for the folder) and one folder per task,
``tasks/P<pressure>_s<sample>/``, with the packing and inflation files of
:mod:`screening.particles.packing` / :mod:`screening.particles.inflation` and, written
last and atomically, the task's small result files:

``kappa.json``
    the full :func:`screening.analysis.kappa.estimate_kappa` result (profile, fits,
    dipole curve);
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
``mpiexec -n K python -m mpi4py.futures -m screening sweep ...``), behind one adapter.

Modules:

``spec``
    :class:`SweepSpec` (what a sweep computes) and :class:`TaskSpec` (one task).
``executor``
    :class:`Executor`: the one adapter over in-process / local processes / Dask / MPI.
``task``
    :func:`run_task` (one (pressure, sample)), :func:`run_chain` (a warm sample),
    :func:`task_dir`.
``engines``
    :func:`task_engine` (the engine a task ran on) and :func:`check_engine` (one
    engine per sweep unless mixing is allowed).
``remote``
    :class:`Place` (where workers compute: the client's folder or their own) and
    :class:`TaskResult` (a task's row and small files, as they travel back;
    :func:`deliver` writes them into the client's folder).
``lock``
    :class:`TaskLock`: one copy of a task at a time, with a stale-lock rule.
``results``
    :func:`analyse` (κ and the |d| map of a task), :func:`table_row`, :data:`COLUMNS`,
    :func:`collect` (the folder's table).
``pooled``
    :func:`per_pressure`: the samples at each pressure pooled (random effects over the
    rows' κ², with their heterogeneity test), :func:`pool_rows`.
``run``
    :func:`open_sweep` / :func:`run_sweep` (check the folder, run the pending tasks,
    collect) and :func:`reanalyse`.

The names below resolve on first use (``from screening.pipelines.sweep import
run_sweep``), so importing the package imports none of its modules.
"""

from importlib import import_module

_EXPORTS = {
    "SweepSpec": "spec", "TaskSpec": "spec", "pressure_range": "spec", "SYSTEM_DEFAULTS": "spec",
    "Executor": "executor",
    "task_name": "task", "task_dir": "task", "run_task": "task", "run_chain": "task",
    "task_engine": "engines", "check_engine": "engines", "TaskLock": "lock",
    "Place": "remote", "TaskResult": "remote", "deliver": "remote",
    "COLUMNS": "results", "table_row": "results", "analyse": "results", "collect": "results",
    "OpenSweep": "run", "open_sweep": "run", "run_sweep": "run", "reanalyse": "run",
    "PressurePool": "pooled", "pool_rows": "pooled", "per_pressure": "pooled",
}

__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
