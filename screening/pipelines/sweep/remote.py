"""Tasks on workers that may not share the client's filesystem: where a worker
computes, and the results that travel back with the task.

A task returns its row and the content of its small result files
(:data:`SMALL_FILES`); the client writes them into its own sweep folder
(:func:`deliver`).  So the client's table fills whether or not the workers see its
folder:

* shared filesystem (default): every worker computes in the client's folder, by its
  absolute path, and first checks that it sees that very sweep there (``sweep.json``
  with the sweep's ``id``) — a clear error otherwise, instead of a table left empty;
* no shared filesystem (``worker_dir``): each worker computes in
  ``worker_dir/<sweep id>/`` on its own disk (a relative ``worker_dir`` is relative to
  the worker's working directory) and keeps the bulky files there, so a task it
  resumes continues from its own last stage.
"""

from __future__ import annotations

import json
import socket
from dataclasses import dataclass
from pathlib import Path

from screening.errors import ParameterError
from screening.pipelines.sweep.spec import SweepSpec, TaskSpec
from screening.pipelines.sweep.task import run_chain, run_task, task_dir, task_name
from screening.provenance import write_bytes

__all__ = ["SMALL_FILES", "Place", "TaskResult", "TaskError", "run_remote", "run_chain_remote",
           "deliver"]

# what the table, a resume and the figures need (docs/sweep.md); result.json last
SMALL_FILES = ("packing.json", "inflation.json", "kappa.json", "map.npz", "result.json")


class TaskError(ParameterError):
    """A :class:`ParameterError` of a task, as it travels back from a worker (an
    exception pickles by its ``args``, which for ParameterError is one string)."""

    def __reduce__(self):
        return (TaskError, (self.name, self.message))


@dataclass(frozen=True)
class Place:
    """Where the workers compute.

    Attributes
    ----------
    root : str
        The client's sweep folder, absolute.
    sweep_id : str
        The sweep's ``id`` (``sweep.json``).
    worker_dir : str or None
        None: the workers share the client's filesystem and compute in ``root``;
        otherwise each computes in ``worker_dir/<sweep_id>`` on its own disk.
    """

    root: str
    sweep_id: str
    worker_dir: str | None = None

    def worker_root(self) -> Path:
        """The sweep folder as this worker uses it.

        Raises
        ------
        TaskError
            ``worker_dir``: a shared-filesystem sweep whose folder this worker does not
            see.
        """
        if self.worker_dir is not None:
            return Path(self.worker_dir).expanduser().absolute() / self.sweep_id
        meta = Path(self.root) / "sweep.json"
        try:
            seen = json.loads(meta.read_text()).get("id")
        except (OSError, ValueError):
            seen = None
        if seen != self.sweep_id:
            raise TaskError("worker_dir", f"worker {socket.gethostname()} does not see the sweep folder "
                                          f"{self.root} (no sweep.json of sweep {self.sweep_id} there): "
                                          "give every worker that path (a shared filesystem), or let "
                                          "the results travel back with a worker folder (--worker-dir "
                                          "DIR, a folder on each worker's own disk)")
        return Path(self.root)


@dataclass(frozen=True)
class TaskResult:
    """A finished task as it comes back to the client.

    Attributes
    ----------
    name : str
        ``P<pressure>_s<sample>``.
    row : dict
        Its row of the table (``result.json``).
    files : tuple of (str, bytes)
        The content of its small result files (:data:`SMALL_FILES`) by name.
    host : str
        The worker's host name.
    """

    name: str
    row: dict
    files: tuple
    host: str


def _result(root: Path, task: TaskSpec, row: dict) -> TaskResult:
    folder = task_dir(root, task.pressure, task.sample)
    files = tuple((f, (folder / f).read_bytes()) for f in SMALL_FILES if (folder / f).exists())
    return TaskResult(task_name(task.pressure, task.sample), row, files, socket.gethostname())


def run_remote(task: TaskSpec, place: Place, omp_threads: int = 1) -> TaskResult:
    """:func:`~screening.pipelines.sweep.task.run_task` on a worker; its result with
    its small files."""
    root = place.worker_root()
    try:
        row = run_task(task, str(root), omp_threads)
    except ParameterError as exc:
        raise TaskError(exc.name, exc.message) from None
    return _result(root, task, row)


def run_chain_remote(spec: SweepSpec, sample: int, place: Place, omp_threads: int = 1,
                     todo=None) -> list[TaskResult]:
    """:func:`~screening.pipelines.sweep.task.run_chain` on a worker; the results of
    the tasks in ``todo`` with their small files."""
    root = place.worker_root()
    try:
        rows = run_chain(spec, sample, str(root), omp_threads, todo)
    except ParameterError as exc:
        raise TaskError(exc.name, exc.message) from None
    return [_result(root, spec.task(p, sample), row) for p, row in rows]


def deliver(root, result: TaskResult) -> None:
    """Write the small files of ``result`` into the client's sweep folder ``root``
    (each atomically, ``result.json`` last; a file already there with the same
    content — a shared filesystem — is left as it is)."""
    folder = Path(root) / "tasks" / result.name
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in result.files:
        f = folder / name
        if not (f.exists() and f.read_bytes() == data):
            write_bytes(f, data)
