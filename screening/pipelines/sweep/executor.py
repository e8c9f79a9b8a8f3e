"""One adapter over the executors a sweep can run on: in this process, local worker
processes (:class:`concurrent.futures.ProcessPoolExecutor`), a Dask distributed cluster
or MPI (:class:`mpi4py.futures.MPIPoolExecutor`).

The sweep hands it jobs and reads back results in the order they finish; which
executor runs them, how a job is submitted (Dask needs ``pure=False``: two tasks with
equal arguments are still two runs), how completion is awaited and how the executor is
shut down is spelled here only.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Iterator
from importlib import import_module

from screening.errors import ParameterError
from screening.particles.stop import install, stop_point

__all__ = ["KINDS", "EXTRAS", "check_executor", "Executor"]

KINDS = ("local", "dask", "mpi")
# the module each kind imports, and the optional extra of the package that installs it
EXTRAS = {"dask": ("dask.distributed", "screening[dask]"), "mpi": ("mpi4py.futures", "screening[mpi]")}


def check_executor(kind: str, scheduler: str | None = None) -> None:
    """Refuse an unknown ``kind``, a ``scheduler`` without Dask, or a kind whose module
    is not installed — before a sweep writes anything or starts a cluster.

    Raises
    ------
    ParameterError
        ``executor`` (naming the extra to install) or ``scheduler``.
    """
    if kind not in KINDS:
        raise ParameterError("executor", f"must be local, dask or mpi, got {kind!r}")
    if scheduler is not None and kind != "dask":
        raise ParameterError("scheduler", f"is a Dask scheduler address: only with executor dask, "
                                          f"got executor {kind!r}")
    if kind in EXTRAS:
        module, extra = EXTRAS[kind]
        try:
            import_module(module)
        except ImportError as exc:
            raise ParameterError("executor", f"{kind} needs {module} ('pip install \"{extra}\"'): "
                                             f"{exc}") from None


class Executor:
    """Runs jobs on the executor of ``kind``; a context manager that shuts it down.

    Parameters
    ----------
    kind : {"local", "dask", "mpi"}
        ``local`` with ``workers == 1`` runs the jobs one after the other in this
        process (no pool at all).
    workers : int, optional
        Jobs in flight at once: the local worker processes (``local``, default 1), the
        size of a new Dask cluster (default 1), the workers of an MPI pool that get
        jobs (default: all of them — under ``mpiexec -n K python -m mpi4py.futures``
        the pool has K − 1 workers, each given one job at a time); with a running Dask
        scheduler, at most ``workers`` jobs are submitted at once (default: all).
    scheduler : str, optional
        Address of a running Dask scheduler.

    Raises
    ------
    ParameterError
        ``executor``: an unknown kind, or dask / mpi4py not installed.
    """

    def __init__(self, kind: str, workers: int | None = None, scheduler: str | None = None):
        self.kind = kind
        self.workers = workers
        self._external = scheduler is not None
        self._pool = self._start(kind, workers, scheduler)

    @staticmethod
    def _start(kind, workers, scheduler):
        check_executor(kind, scheduler)
        if kind == "local":
            if workers in (None, 1):
                return None
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawned, not forked: a fork of a process that has already run LAMMPS
            # inherits its initialised MPI library, and the child can hang in its first
            # LAMMPS command (seen in the test run).  The workers share the terminal's
            # Ctrl-C: each stops at its next checkpoint.
            return ProcessPoolExecutor(max_workers=workers, initializer=install,
                                       mp_context=multiprocessing.get_context("spawn"))
        if kind == "dask":
            from dask.distributed import Client, LocalCluster

            if scheduler:
                return Client(scheduler)
            # worker processes (LAMMPS is not thread-safe), listening on loopback only
            cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0")
            return Client(cluster)
        if kind == "mpi":
            from mpi4py.futures import MPIPoolExecutor

            # spawned pools start ``workers`` processes; a shared pool (started by
            # ``python -m mpi4py.futures``) has its size already: ``results`` then
            # keeps at most ``workers`` jobs in flight
            return MPIPoolExecutor(max_workers=workers)
        raise AssertionError(kind)  # check_executor refused it

    def slots(self) -> int:
        """How many jobs run at once: ``workers`` capped by the workers the executor
        has (a running Dask cluster's, an MPI pool's); for the estimates of time left."""
        if self._pool is None:
            return 1
        if self.kind == "dask":
            have = len(self._pool.scheduler_info().get("workers", {})) or 1
        elif self.kind == "mpi":
            have = self._pool.num_workers or 1
        else:
            have = self.workers
        return have if self.workers is None else min(have, self.workers)

    def results(self, fn: Callable, jobs: Iterable[tuple[Hashable, tuple]]) -> Iterator[tuple]:
        """``(key, fn(*args))`` for each ``(key, args)`` of ``jobs``, in the order the
        jobs finish (in submission order without a pool); at most ``workers`` jobs
        are in flight when ``workers`` is given."""
        if self._pool is None:
            for key, args in jobs:
                yield key, fn(*args)
                stop_point("finished task")
            return
        if self.kind == "dask":
            from dask.distributed import wait

            submit = lambda args: self._pool.submit(fn, *args, pure=False)  # noqa: E731
        else:
            from concurrent.futures import wait

            submit = lambda args: self._pool.submit(fn, *args)  # noqa: E731
        queue, running = list(jobs)[::-1], {}
        while queue or running:
            while queue and (self.workers is None or len(running) < self.workers):
                key, args = queue.pop()
                running[submit(args)] = key
            # woken twice a second: a Ctrl-C only asks for a stop (screening.particles.stop)
            try:
                done = wait(list(running), timeout=0.5, return_when="FIRST_COMPLETED").done
            except TimeoutError:  # Dask's wait raises where concurrent.futures returns
                done = ()
            for f in done:
                yield running.pop(f), f.result()
            stop_point("finished task", collective=False)

    def close(self) -> None:
        """Shut the executor down (waiting for its workers); idempotent."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if self.kind != "dask":
            pool.shutdown(cancel_futures=True)  # jobs not started are dropped
            return
        cluster = pool.cluster if pool.cluster is not None and not self._external else None
        pool.close()
        if cluster is not None:
            cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
