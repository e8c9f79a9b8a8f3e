"""The one executor adapter: in process, local processes; errors name ``executor``."""

import importlib.util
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


@pytest.mark.parametrize("kind,module", [("dask", "dask"), ("mpi", "mpi4py"), ("slurm", None)])
def test_unavailable_or_unknown_kind_names_executor(kind, module):
    if module and importlib.util.find_spec(module) is not None:
        pytest.skip(f"{module} is installed")
    with pytest.raises(ParameterError) as exc:
        Executor(kind, 1)
    assert exc.value.name == "executor"
