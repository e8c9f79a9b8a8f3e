"""One engine per sweep: a worker that cannot build the native plugin (no C++ compiler)
runs gran/hertz/history, and the sweep refuses its task unless mixing is allowed."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from screening.errors import ParameterError
from screening.pipelines.sweep import SweepSpec, run_sweep, task_dir
from screening.pipelines.sweep.engines import check_engine

ROOT = str(Path(__file__).parents[3])
TINY = dict(n=300, samples=1, seed=1, bootstrap=200, fe_check=False)
ARGS = ["sweep", "--n", "300", "--seed", "1", "--no-fe", "--json"]


def _no_compiler_env(tmp_path):
    """A worker's environment without a C++ compiler nor a cached plugin."""
    bare = tmp_path / "bin"
    bare.mkdir(exist_ok=True)
    return {**os.environ, "PYTHONPATH": ROOT, "PATH": str(bare), "CXX": "",
            "SCREENING_CACHE": str(tmp_path / "cache")}


def test_a_task_on_the_fallback_engine_is_refused_then_allowed(tmp_path):
    out = tmp_path / "sweep"
    first = run_sweep(SweepSpec(pressures=(20.0,), **TINY), out)["rows"][0]
    assert first["engine"]["pair"] == "screening/hertz" and first["engine"]["method"]
    assert json.loads((out / "sweep.json").read_text())["engine"] == first["engine"]
    cmd = [sys.executable, "-m", "screening", *ARGS, "--pressures", "20", "2", "--out", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=240, env=_no_compiler_env(tmp_path))
    assert res.returncode == 2
    err = res.stderr.strip().splitlines()[-1]
    assert err.startswith("screening sweep: error: --allow-mixed-engines: task P2_s0 ran on engine ")
    assert "gran/hertz/history" in err
    assert not (task_dir(out, 2.0, 0) / "result.json").exists()  # not done: rerun redoes it
    res = subprocess.run([*cmd, "--allow-mixed-engines"], capture_output=True, text=True, timeout=240,
                         env=_no_compiler_env(tmp_path))
    assert res.returncode == 0, res.stderr
    rows = json.loads(res.stdout)["rows"]
    assert [r["engine"]["pair"] for r in rows] == ["screening/hertz", "gran/hertz/history"]
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["engine"] == first["engine"] and meta["mixed_engines"][1] == rows[1]["engine"]


def test_rows_without_an_engine_are_accepted(tmp_path):
    (tmp_path / "sweep.json").write_text(json.dumps({"system": {}}))
    check_engine(tmp_path, "P1_s0", {"model": "elastic"})
    a = {"method": "fire", "pair": "p", "boundary": "b", "inflation": None}
    check_engine(tmp_path, "P1_s0", {"engine": a})
    check_engine(tmp_path, "P2_s0", {"engine": a})
    with pytest.raises(ParameterError) as exc:
        check_engine(tmp_path, "P3_s0", {"engine": {**a, "pair": "q"}})
    assert exc.value.name == "allow_mixed_engines" and "P3_s0" in exc.value.message
