"""The MPI executor under a real ``mpiexec -n 3 python -m mpi4py.futures``: the module
entry point is guarded, LAMMPS runs on ``COMM_SELF`` in the pool's workers, the rows
equal those of ``--executor local`` bit for bit, and ``--workers`` caps the jobs in
flight."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mpi4py")

from screening.particles.lammps.runtime import mpiexec  # noqa: E402

TINY = ["sweep", "--n", "300", "--pressures", "20", "2", "--seed", "1", "--no-fe", "--json"]
HERE = Path(__file__).parent


def _env():
    root = str(Path(__file__).parents[3])
    return {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _mpi(args, timeout=240):
    cmd = [mpiexec(), "-n", "3", sys.executable, "-m", "mpi4py.futures", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=_env())


def _rows(stdout):
    drop = ("wall_time_s", "machine", "versions")
    return [{k: v for k, v in r.items() if k not in drop} for r in json.loads(stdout)["rows"]]


def test_mpi_pool_sweep_equals_local(tmp_path):
    local = subprocess.run([sys.executable, "-m", "screening", *TINY, "--out", str(tmp_path / "l")],
                           capture_output=True, text=True, timeout=240, env=_env())
    assert local.returncode == 0, local.stderr
    mpi = _mpi(["-m", "screening", *TINY, "--out", str(tmp_path / "m"), "--executor", "mpi"])
    assert mpi.returncode == 0, mpi.stderr
    rows = _rows(mpi.stdout)
    assert [r["pressure_target"] for r in rows] == [20.0, 2.0]
    assert rows == _rows(local.stdout)
    # every task wrote its files (a pool worker is the root of its own run)
    for p in ("P20_s0", "P2_s0"):
        assert (tmp_path / "m" / "tasks" / p / "result.json").exists()


def _most_in_flight(runs):
    """The largest number of the jobs' (start, end) intervals that overlap."""
    events = sorted([(t0, 1) for _, t0, _ in runs] + [(t1, -1) for _, _, t1 in runs])
    now = most = 0
    for _, step in events:
        now += step
        most = max(most, now)
    return most


@pytest.mark.parametrize("workers,in_flight", [("1", 1), ("all", 2)])
def test_workers_caps_the_jobs_in_flight(workers, in_flight):
    res = _mpi([str(HERE / "mpi_jobs.py"), workers], timeout=120)
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert len(got["runs"]) == 4 and got["client"] not in {r[0] for r in got["runs"]}
    assert _most_in_flight(got["runs"]) == in_flight
