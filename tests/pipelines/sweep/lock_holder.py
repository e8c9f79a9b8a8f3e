"""A second process for the lock tests: ``python lock_holder.py FOLDER HOLD_S MARK``
takes the task lock of FOLDER, writes MARK ("<taken> <released>" times) and holds the
lock HOLD_S seconds (``inf``: until killed)."""

import sys
import time
from pathlib import Path

from screening.pipelines.sweep.lock import TaskLock

if __name__ == "__main__":
    folder, hold, mark = Path(sys.argv[1]), float(sys.argv[2]), Path(sys.argv[3])
    lock = TaskLock(folder, beat_s=0.2, poll_s=0.05)
    lock.acquire()
    taken = time.time()
    mark.write_text(f"{taken}")
    time.sleep(hold if hold != float("inf") else 1e6)
    released = time.time()
    mark.write_text(f"{taken} {released}")
    lock.release()
