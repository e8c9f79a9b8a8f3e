"""The task lock, with real second processes: waiting for a live owner, taking over
from a killed one or a silent one, and two copies of one task running it once."""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

from screening.pipelines.sweep.lock import LOCK_FILE, LOCK_LOG, LockOwner, TaskLock

HERE = Path(__file__).parent
ROOT = str(Path(__file__).parents[3])
ENV = {**os.environ, "PYTHONPATH": ROOT}


def _holder(folder, hold, mark):
    proc = subprocess.Popen([sys.executable, str(HERE / "lock_holder.py"), str(folder), str(hold),
                             str(mark)], env=ENV)
    t0 = time.monotonic()
    while not mark.exists():
        assert proc.poll() is None and time.monotonic() - t0 < 60, "the holder did not start"
        time.sleep(0.05)
    return proc


def test_waits_for_a_live_owner(tmp_path):
    mark = tmp_path / "mark"
    proc = _holder(tmp_path, 1.5, mark)
    said = []
    lock = TaskLock(tmp_path, beat_s=0.2, stale_s=30, poll_s=0.05, say=said.append)
    assert lock.acquire()
    got = time.time()
    proc.wait(30)
    taken, released = map(float, mark.read_text().split())
    assert got >= released  # not before the owner let go
    assert any("waiting for" in m and str(proc.pid) in m for m in said)
    assert json.loads((tmp_path / LOCK_FILE).read_text())["pid"] == os.getpid()
    lock.release()
    assert not (tmp_path / LOCK_FILE).exists()


def test_takes_over_from_a_killed_owner_at_once(tmp_path):
    proc = _holder(tmp_path, "inf", tmp_path / "mark")
    lock = TaskLock(tmp_path, beat_s=0.2, stale_s=3600, poll_s=0.05)
    assert not lock.acquire(timeout=0.5)  # alive: not taken
    proc.kill()
    proc.wait(30)
    said = []
    lock.say = said.append
    t0 = time.monotonic()
    assert lock.acquire(timeout=10)
    assert time.monotonic() - t0 < 5  # the pid is gone: no need to wait for stale_s
    assert any("taking over" in m for m in said)
    lock.release()


def test_silent_owner_on_another_host_is_taken_over_after_stale_s(tmp_path):
    other = {"host": socket.gethostname() + "-elsewhere", "pid": 1, "started": 0.0}
    (tmp_path / LOCK_FILE).write_text(json.dumps(other))
    lock = TaskLock(tmp_path, beat_s=0.2, stale_s=60, poll_s=0.05)
    assert not lock.acquire(timeout=0.3)  # fresh heartbeat, owner's pid unknowable here
    old = time.time() - 61
    os.utime(tmp_path / LOCK_FILE, (old, old))
    assert lock.acquire(timeout=1)
    assert lock.owner == LockOwner(**json.loads((tmp_path / LOCK_FILE).read_text()))
    lock.release()


def test_heartbeat_keeps_a_held_lock_fresh(tmp_path):
    lock = TaskLock(tmp_path, beat_s=0.1, stale_s=1.0)
    lock.acquire()
    old = time.time() - 100
    os.utime(tmp_path / LOCK_FILE, (old, old))
    time.sleep(0.4)
    assert time.time() - (tmp_path / LOCK_FILE).stat().st_mtime < 1.0
    other = TaskLock(tmp_path, stale_s=1.0, poll_s=0.05)
    assert not other.acquire(timeout=0.3)
    lock.release()


RUN_ONE = """
import json, sys
from screening.pipelines.sweep import SweepSpec, run_task
spec = SweepSpec(n=300, pressures=(20.0,), seed=1, fe_check=False)
row = run_task(spec.task(20.0, 0), sys.argv[1])
print(json.dumps({k: row[k] for k in ("kappa2", "phi", "z", "pressure")}))
"""


def test_two_copies_of_one_task_run_it_once(tmp_path):
    """Two processes started on the same task at the same time: one computes, the
    other waits and returns the same row; every stage is logged once."""
    procs = [subprocess.Popen([sys.executable, "-c", RUN_ONE, str(tmp_path)], env=ENV, text=True,
                              stdout=subprocess.PIPE) for _ in range(2)]
    outs = [p.communicate(timeout=240)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert json.loads(outs[0]) == json.loads(outs[1])
    folder = tmp_path / "tasks" / "P20_s0"
    waits = (folder / LOCK_LOG).read_text().splitlines()
    assert len(waits) == 1 and "waiting for" in waits[0]
    assert not (folder / LOCK_FILE).exists()
    log = [line.split(" ", 2)[2] for line in (folder / "progress.log").read_text().splitlines()]
    packs, inflates = [m for m in log if m.startswith("[pack")], [m for m in log if "[inflate" in m]
    assert packs and inflates  # it ran, and once: no stage logged twice
    assert len(packs) == len(set(packs)) and len(inflates) == len(set(inflates))
