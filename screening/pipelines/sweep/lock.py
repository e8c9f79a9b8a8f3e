"""The lock of one task, so that no task runs twice at once.

A task runs only while its process holds ``tasks/P<P>_s<s>/.task.lock``: a file created
atomically (``O_CREAT | O_EXCL``, which also holds on NFS v3+) holding its owner —
host, pid, start time — and whose modification time a heartbeat thread renews every
``beat_s`` seconds.  Another process that finds the lock waits while the owner lives;
it takes the lock over when the owner is gone: on this host its pid no longer exists,
on any host its heartbeat is older than ``stale_s`` (a killed worker, a lost node).

Why: a client killed by Ctrl-C leaves its pool's tasks running; rerunning the sweep
at once must not start a second copy of a task in the same folder.
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["LOCK_FILE", "LOCK_LOG", "LockOwner", "TaskLock"]

# dot-files: a packing starts only in a folder empty of other (non-dot) files
LOCK_FILE = ".task.lock"
LOCK_LOG = ".lock.log"


@dataclass(frozen=True)
class LockOwner:
    """Who holds a task's lock.

    Attributes
    ----------
    host : str
        ``socket.gethostname()`` of the owner.
    pid : int
        Its process id.
    started : float
        When it took the lock [s since the epoch].
    """

    host: str
    pid: int
    started: float

    @classmethod
    def me(cls) -> LockOwner:
        return cls(socket.gethostname(), os.getpid(), time.time())

    def alive_here(self) -> bool | None:
        """Whether the owner's process exists: None when it runs on another host."""
        if self.host != socket.gethostname():
            return None
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:  # exists, owned by someone else
            return True
        return True


def _read(path: Path) -> tuple[LockOwner, float] | None:
    """The owner of lock ``path`` and its heartbeat's age [s], or None if it is gone
    (or still being written: an empty file counts as fresh, owner unknown)."""
    try:
        text, age = path.read_text(), time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return None
    try:
        return LockOwner(**json.loads(text)), age
    except (ValueError, TypeError):
        return LockOwner("?", -1, 0.0), age


class TaskLock:
    """The lock of the task in ``folder``; a context manager that waits for it.

    Parameters
    ----------
    folder : path
        The task's folder (created if missing).
    beat_s : float
        Heartbeat period [s].
    stale_s : float
        A lock whose heartbeat is older than this is taken over [s]; several heartbeat
        periods, so that a busy machine does not lose its locks.
    poll_s : float
        How often a waiting process looks again [s].
    say : callable, optional
        ``say(message)`` when this process waits for or takes over a lock.
    """

    def __init__(self, folder, beat_s: float = 15.0, stale_s: float = 180.0, poll_s: float = 2.0,
                 say=None):
        self.path = Path(folder) / LOCK_FILE
        self.beat_s, self.stale_s, self.poll_s = beat_s, stale_s, poll_s
        self.say = say or (lambda msg: None)
        self.owner: LockOwner | None = None
        self._stop = threading.Event()
        self._beat: threading.Thread | None = None

    def _create(self) -> bool:
        """Create the lock with this process as owner; False if it exists."""
        me = LockOwner.me()
        try:
            fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as fh:
            fh.write(json.dumps(asdict(me)))
        self.owner = me
        return True

    def stale(self, owner: LockOwner, age: float) -> bool:
        """The stale-lock rule: the owner is gone from this host, or silent too long."""
        return owner.alive_here() is False or age > self.stale_s

    def _take_over(self, owner: LockOwner) -> None:
        """Remove the stale lock of ``owner``.  Renamed aside first and checked, so that
        of two processes taking over at once the second cannot remove the lock the
        first has just created: it puts that one back."""
        aside = self.path.with_name(f"{LOCK_FILE}.stale.{socket.gethostname()}.{os.getpid()}")
        try:
            os.rename(self.path, aside)
        except FileNotFoundError:
            return
        got = _read(aside)
        if got is not None and got[0] != owner:
            try:
                os.link(aside, self.path)  # a live lock: restore it
            except FileExistsError:
                pass
        aside.unlink(missing_ok=True)

    def acquire(self, timeout: float | None = None) -> bool:
        """Wait for the lock (at most ``timeout`` s; None: while its owner lives) and
        start the heartbeat; returns whether it was acquired."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        t0, said = time.monotonic(), False
        while not self._create():
            got = _read(self.path)
            if got is not None and self.stale(*got):
                self.say(f"[lock] taking over {self.path} from {got[0]} (heartbeat {got[1]:.0f} s ago)")
                self._take_over(got[0])
                continue
            if timeout is not None and time.monotonic() - t0 >= timeout:
                return False
            if got is not None and not said:
                self.say(f"[lock] waiting for {self.path}, held by {got[0]}")
                said = True
            time.sleep(self.poll_s)
        self._stop.clear()
        self._beat = threading.Thread(target=self._heartbeat, daemon=True, name="task-lock-heartbeat")
        self._beat.start()
        return True

    def _heartbeat(self):
        while not self._stop.wait(self.beat_s):
            try:
                os.utime(self.path)
            except FileNotFoundError:  # taken from us (we were silent too long)
                return

    def release(self) -> None:
        """Stop the heartbeat and remove the lock if it is still ours."""
        if self._beat is not None:
            self._stop.set()
            self._beat.join()
            self._beat = None
        got = _read(self.path)
        if got is not None and got[0] == self.owner:
            self.path.unlink(missing_ok=True)
        self.owner = None

    def __enter__(self):
        self.acquire()
        return self

    def __exit__(self, *exc):
        self.release()
        return False
