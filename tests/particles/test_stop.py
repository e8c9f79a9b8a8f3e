"""A Ctrl-C stop under ``mpiexec`` is decided by all ranks together: a rank that saw the
signal and one that did not both stop at the same stop point (a rank stopping alone
would leave the other waiting in its next collective call forever)."""

import subprocess
import sys
from pathlib import Path

import pytest

from screening.particles import stop
from screening.particles.lammps.runtime import mpiexec

ROOT = Path(__file__).parents[2]
SCRIPT = """
import os
from screening.particles.lammps.runtime import new_lammps
from screening.particles import stop
lmp = new_lammps()                      # initialises MPI on every rank
if os.environ["PMI_RANK"] == "1":
    stop._request().set()               # only rank 1 saw the Ctrl-C
for collective in (False, True):
    try:
        stop.stop_point("test", collective=collective)
        print(os.environ["PMI_RANK"], collective, "went on", flush=True)
    except stop.Stopped:
        print(os.environ["PMI_RANK"], collective, "stopped", flush=True)
lmp.close()
"""


def test_a_stop_seen_by_one_rank_stops_every_rank():
    res = subprocess.run([mpiexec(), "-n", "2", sys.executable, "-c", SCRIPT], capture_output=True,
                         text=True, timeout=120, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    lines = sorted(res.stdout.split("\n")[:-1])
    # the local decision differs between the ranks; the collective one does not
    assert lines == ["0 False went on", "0 True stopped", "1 False stopped", "1 True stopped"]


def test_serially_the_request_alone_decides():
    assert not stop.stop_requested()
    stop.stop_point("test")
    stop._request().set()
    try:
        with pytest.raises(stop.Stopped, match="stopped after the last test"):
            stop.stop_point("test")
    finally:
        stop._request().clear()
