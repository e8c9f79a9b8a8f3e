"""Sweeps on real Dask clusters whose workers do not share the client's working
directory: a ``LocalCluster`` of 2 worker processes, an external ``dask scheduler`` with
two ``dask worker`` processes started in another folder, one of them killed mid-task.
The rows must equal those of the local executor bit for bit."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")

from screening.pipelines.sweep import SweepSpec, run_sweep, task_dir  # noqa: E402
from screening.pipelines.sweep.lock import LOCK_LOG  # noqa: E402
from screening.pipelines.sweep.remote import Place, TaskError  # noqa: E402

ROOT = str(Path(__file__).parents[3])
TINY = dict(n=300, pressures=(20.0, 2.0), samples=1, seed=1, bootstrap=200, fe_check=False)
DROP = ("wall_time_s", "machine", "versions")


def strip(rows):
    return [{k: v for k, v in r.items() if k not in DROP} for r in rows]


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    return run_sweep(SweepSpec(**TINY), tmp_path_factory.mktemp("local") / "out")["rows"]


def test_local_cluster_in_another_directory_fills_the_clients_table(tmp_path, monkeypatch, local_rows):
    from dask.distributed import LocalCluster

    (tmp_path / "workers").mkdir()
    (tmp_path / "client").mkdir()
    monkeypatch.chdir(tmp_path / "workers")  # the workers' working directory
    monkeypatch.setenv("PYTHONPATH", ROOT)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:
        monkeypatch.chdir(tmp_path / "client")
        table = run_sweep(SweepSpec(**TINY), "out", executor="dask",
                          scheduler=cluster.scheduler_address, worker_dir="scratch")
    assert strip(table["rows"]) == strip(local_rows)
    sweep_id = json.loads((tmp_path / "client" / "out" / "sweep.json").read_text())["id"]
    for p in (20.0, 2.0):
        mine = task_dir(tmp_path / "client" / "out", p, 0)
        theirs = task_dir(tmp_path / "workers" / "scratch" / sweep_id, p, 0)
        # the small files came back; the bulky ones stayed with the worker
        assert sorted(f.name for f in mine.iterdir()) == [
            "inflation.json", "kappa.json", "map.npz", "packing.json", "result.json"]
        assert (theirs / "inflation.npz").exists()
        assert (mine / "map.npz").read_bytes() == (theirs / "map.npz").read_bytes()
    csv = (tmp_path / "client" / "out" / "results.csv").read_text().splitlines()
    assert len(csv) == 3


def test_a_worker_that_does_not_see_a_shared_folder_says_so(tmp_path):
    place = Place(str(tmp_path / "elsewhere"), "abc")
    with pytest.raises(TaskError, match="does not see the sweep folder") as exc:
        place.worker_root()
    assert exc.value.name == "worker_dir"
    import pickle

    again = pickle.loads(pickle.dumps(exc.value))  # it travels back from a worker
    assert (again.name, again.message) == (exc.value.name, exc.value.message)


def _dask(args, cwd, env):
    return subprocess.Popen([sys.executable, "-m", "distributed.cli." + args[0], *args[1:]], cwd=cwd,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def _wait_for(path, what, timeout=120):
    t0 = time.monotonic()
    while not path.exists():
        assert time.monotonic() - t0 < timeout, f"{what} did not appear"
        time.sleep(0.05)


@pytest.mark.slow
def test_external_scheduler_workers_elsewhere_and_a_killed_worker(tmp_path, local_rows):
    import psutil

    for d in ("sched", "workers", "client"):
        (tmp_path / d).mkdir()
    env = {**os.environ, "PYTHONPATH": ROOT}
    sfile = tmp_path / "sched" / "scheduler.json"
    procs = [_dask(["dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address",
                    "127.0.0.1:0", "--scheduler-file", str(sfile)], tmp_path / "sched", env)]
    try:
        _wait_for(sfile, "the scheduler file")
        time.sleep(0.5)
        address = json.loads(sfile.read_text())["address"]
        for _ in range(2):
            procs.append(_dask(["dask_worker", address, "--host", "127.0.0.1", "--dashboard-address",
                                "127.0.0.1:0", "--nthreads", "1", "--nworkers", "1"],
                               tmp_path / "workers", env))
        client = subprocess.Popen(
            [sys.executable, "-m", "screening", "sweep", "--n", "300", "--pressures", "20", "2",
             "--seed", "1", "--no-fe", "--json", "--out", "out", "--executor", "dask", "--scheduler",
             address, "--worker-dir", "scratch"], cwd=tmp_path / "client", env=env,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(tmp_path / "client" / "out" / "sweep.json", "sweep.json")
        sweep_id = json.loads((tmp_path / "client" / "out" / "sweep.json").read_text())["id"]
        scratch = tmp_path / "workers" / "scratch" / sweep_id
        # both workers busy, then kill the worker process (its nanny starts a new one)
        for p in (20.0, 2.0):
            _wait_for(task_dir(scratch, p, 0) / "progress.log", "a task's progress.log")
        victim = psutil.Process(procs[1].pid).children(recursive=True)
        assert victim, "no worker process under the first nanny"
        for child in victim:
            child.send_signal(signal.SIGKILL)
        out, err = client.communicate(timeout=300)
        assert client.returncode == 0, err
        assert strip(json.loads(out)["rows"]) == strip(local_rows)
        # the killed task was run again: its lock taken over from the dead worker
        logs = [task_dir(scratch, p, 0) / LOCK_LOG for p in (20.0, 2.0)]
        assert any(f.exists() and "taking over" in f.read_text() for f in logs)
        assert len((tmp_path / "client" / "out" / "results.csv").read_text().splitlines()) == 3
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(30)
