"""The one executor adapter: in process, local processes; errors name ``executor``."""

import os

import pytest

from screening.errors import ParameterError
from screening.pipelines.sweep.executor import Executor


def _square_and_pid(x):
    return x * x, os.getpid()


def test_in_process_runs_in_order_here():
    with Executor("local", 1) as ex:
        got = list(ex.results(_square_and_pid, [("a", (2,)), ("b", (3,))]))
    assert got == [("a", (4, os.getpid())), ("b", (9, os.getpid()))]


def test_local_pool_runs_elsewhere_and_keeps_the_keys():
    with Executor("local", 2) as ex:
        got = dict(ex.results(_square_and_pid, [(k, (k,)) for k in range(5)]))
    assert {k: v[0] for k, v in got.items()} == {k: k * k for k in range(5)}
    assert os.getpid() not in {v[1] for v in got.values()}
    ex.close()  # idempotent


@pytest.mark.parametrize("kind,module", [("dask", "dask.distributed"), ("mpi", "mpi4py.futures"),
                                         ("slurm", None)])
def test_unavailable_or_unknown_kind_names_executor(kind, module, monkeypatch):
    import sys

    if module:  # as on a machine without the extra, installed or not here
        monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ParameterError) as exc:
        Executor(kind, 1)
    assert exc.value.name == "executor"


def test_executor_is_checked_before_the_folder_is_written(tmp_path, monkeypatch):
    """An executor whose module is missing (or a scheduler without Dask) is refused
    before ``--out`` exists, naming the extra to install."""
    import sys

    from screening.pipelines.sweep import SweepSpec
    from screening.pipelines.sweep.run import open_sweep

    monkeypatch.setitem(sys.modules, "mpi4py.futures", None)  # import raises ImportError
    spec = SweepSpec(n=300, pressures=(2.0,), fe_check=False)
    with pytest.raises(ParameterError, match=r"screening\[mpi\]") as exc:
        open_sweep(spec, tmp_path / "out", executor="mpi")
    assert exc.value.name == "executor" and not (tmp_path / "out").exists()
    with pytest.raises(ParameterError) as exc:
        open_sweep(spec, tmp_path / "out", executor="local", scheduler="tcp://127.0.0.1:1")
    assert exc.value.name == "scheduler" and not (tmp_path / "out").exists()


def test_estimate_counts_the_tasks_running_at_once():
    """Four tasks of 10 s each on 2 slots: after the first, 3 left take 2 rounds of the
    mean task time (not 3 × the time between completions)."""
    from screening.pipelines.sweep.run import _Report

    r = _Report(lambda m: None, 0, 4, 4, slots=2)
    assert r.estimate(10.0) == pytest.approx(10.0 * 3 / 2)
    assert r.estimate(20.0) == pytest.approx(15.0 * 2 / 2)
    assert r.estimate(30.0) == pytest.approx(20.0 * 1 / 1)
    assert r.estimate(40.0) == 0
    serial = _Report(lambda m: None, 0, 3, 3, slots=1)
    assert serial.estimate(6.0) == pytest.approx(12.0)


def test_slots_are_the_pool_size_capped_by_workers():
    with Executor("local", 1) as ex:
        assert ex.slots() == 1
    with Executor("local", 3) as ex:
        assert ex.slots() == 3
