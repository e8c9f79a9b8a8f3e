"""A stop asked for by Ctrl-C, honoured at the next safe point of a particle run.

During a LAMMPS run Python code runs only inside ctypes callbacks (``fix external``,
progress reports), where a ``KeyboardInterrupt`` is printed ("Exception ignored on
calling ctypes callback function") and dropped: the run goes on.  So while
:func:`stop_on_sigint` is active, SIGINT only records the request; the run loops call
:func:`stop_point` right after each checkpoint is written, which raises
:class:`Stopped` there — a rerun resumes from that checkpoint.  A second Ctrl-C
restores the default action (the process ends at once, the last checkpoint kept).

Under ``mpiexec`` every rank gets the signal; rank 0, which writes the checkpoints,
stops after writing one, and the launcher ends the other ranks.
"""

from __future__ import annotations

import functools
import signal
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


def stop_point(where: str = "checkpoint") -> None:
    """A safe point: raise :class:`Stopped` if a stop was asked for."""
    if _request().is_set():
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
