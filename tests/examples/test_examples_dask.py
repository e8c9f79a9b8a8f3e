import pytest

from screening.pipelines.sweep import SweepSpec, run_sweep
from tests.examples.test_examples_theory import load

pytest.importorskip("dask.distributed")


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_time_s", "machine", "versions")} for r in rows]


def test_sweep_on_dask_example_gives_the_local_rows(tmp_path):
    rows = load("sweep_on_dask").main(out=tmp_path / "dask", n=200, pressures=(20.0,), bootstrap=200)
    local = run_sweep(SweepSpec(n=200, pressures=(20.0,), samples=1, bootstrap=200, fe_check=False),
                      tmp_path / "local")["rows"]
    assert _strip(rows) == _strip(local)
