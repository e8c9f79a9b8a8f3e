"""A stop asked for by Ctrl-C, honoured at the next safe point of a particle run.

During a LAMMPS run Python code runs only inside ctypes callbacks (``fix external``,
progress reports), where a ``KeyboardInterrupt`` is printed ("Exception ignored on
calling ctypes callback function") and dropped: the run goes on.  So while
:func:`stop_on_sigint` is active, SIGINT only records the request; the run loops call
:func:`stop_point` right after each checkpoint is written, which raises
:class:`Stopped` there — a rerun resumes from that checkpoint.  A second Ctrl-C
restores the default action (the process ends at once, the last checkpoint kept).

Under ``mpiexec`` every rank gets the signal, but not at the same moment: one rank may
see it just before a stop point and another just after.  Every rank of such a run
passes the same stop points in the same order, so :func:`stop_point` decides
collectively there (an ``MPI_Allreduce`` of the request): all ranks stop at the same
point, or none does (a rank that stopped alone would leave the others waiting in the
next collective LAMMPS call forever).
"""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import sys
import threading
from contextlib import contextmanager

__all__ = ["Stopped", "stop_requested", "stop_point", "install", "stop_on_sigint"]


class Stopped(KeyboardInterrupt):
    """The run stopped at a safe point because Ctrl-C asked it to."""


@functools.cache
def _request() -> threading.Event:
    """This process's stop request (one per process)."""
    return threading.Event()


def stop_requested() -> bool:
    """Whether a stop was asked for (and not yet honoured by the end of a command)."""
    return _request().is_set()


# MPICH's handles (its fixed ABI: the libmpi.so.12 the lammps wheel links against)
_MPI_COMM_WORLD, _MPI_INT, _MPI_MAX = 0x44000000, 0x4C000405, 0x58000001


def _any_rank(flag: bool) -> bool:
    """``flag`` of this process, or'ed over the ranks of an ``mpiexec`` run in which
    every rank runs the same code (not an :mod:`mpi4py.futures` pool, whose ranks run
    different tasks and never meet at the same stop point)."""
    if int(os.environ.get("PMI_SIZE", "1")) <= 1 or "mpi4py.futures" in sys.modules:
        return flag
    from screening.particles.lammps.runtime import _load_libmpi

    path = _load_libmpi()
    if path is None:
        return flag
    lib = ctypes.CDLL(path)
    started, ended = ctypes.c_int(0), ctypes.c_int(0)
    lib.MPI_Initialized(ctypes.byref(started))
    lib.MPI_Finalized(ctypes.byref(ended))
    if not started.value or ended.value:
        return flag
    mine, any_ = ctypes.c_int(int(flag)), ctypes.c_int(0)
    lib.MPI_Allreduce(ctypes.byref(mine), ctypes.byref(any_), 1, ctypes.c_int(_MPI_INT),
                      ctypes.c_int(_MPI_MAX), ctypes.c_int(_MPI_COMM_WORLD))
    return bool(any_.value)


def stop_point(where: str = "checkpoint", collective: bool = True) -> None:
    """A safe point: raise :class:`Stopped` if a stop was asked for (on any rank, under
    ``mpiexec``; ``collective=False`` where the ranks do not pass the same points, e.g. a
    loop over a pool's results, which finish in each rank's own order)."""
    if (_any_rank if collective else bool)(_request().is_set()):
        raise Stopped(f"stopped after the last {where} on Ctrl-C; rerun the same command to resume")


def _on_sigint(say):
    def handler(signum, frame):
        _request().set()
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # a second Ctrl-C ends the process now
        if say is not None:
            say("[stop] Ctrl-C: stopping at the next checkpoint (Ctrl-C again to abort at once)")
    return handler


def install(say=None) -> None:
    """Make SIGINT ask for a stop in this process (for its lifetime: a pool worker)."""
    signal.signal(signal.SIGINT, _on_sigint(say))


@contextmanager
def stop_on_sigint(say=None):
    """While active, SIGINT asks for a stop (``say(message)`` tells so) instead of
    raising where it lands; the previous handler and a clear request afterwards.
    Only the main thread can set signal handlers: elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, _on_sigint(say))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _request().clear()
