"""Ctrl-C (SIGINT to the process group, as a terminal sends it) stops ``pack`` and
``sweep`` at their next checkpoint with exit status 130 — serially, under ``mpiexec``
and with worker processes — and a rerun resumes to the result of an uninterrupted run.

"The same result" is the same relaxed state, not the same bits: a resumed packing
restarts its stage's relaxation from rest (:func:`screening.particles.packing.pack`),
so it ends on another point within the force tolerance (1e-6); measured, the rows then
agree to ~1e-9 relative (one elastic-null exponent near 0 to 1.4e-7).  Discrete
results (model, contacts, rattlers, stages) must agree exactly."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from screening.particles.lammps.runtime import mpiexec

ROOT = str(Path(__file__).parents[2])
ENV = {**os.environ, "PYTHONPATH": ROOT}
PACK = ["pack", "--n", "300", "--pressure", "5", "--seed", "3", "--json"]
SWEEP = ["sweep", "--n", "300", "--pressures", "20", "2", "--seed", "1", "--no-fe", "--json"]


def _screening(args, prefix=()):
    return [*prefix, sys.executable, "-m", "screening", *args]


def _interrupted(cmd, first_checkpoint, timeout=120):
    """Run ``cmd``, send SIGINT to its process group once ``first_checkpoint`` exists;
    its exit status and stderr."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            start_new_session=True)
    t0 = time.monotonic()
    while not first_checkpoint.exists():
        assert proc.poll() is None, proc.communicate()[1]
        assert time.monotonic() - t0 < timeout, "no checkpoint written"
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def _same_state(a: dict, b: dict, skip=("wall_time_s", "machine", "versions", "dir", "loadavg")):
    """Rows (or summaries) of the same relaxed state: equal but for float round-off
    within the force tolerance."""
    assert a.keys() == b.keys()
    for k in a.keys() - set(skip):
        if isinstance(a[k], float) and isinstance(b[k], float):
            assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-9), k
        elif not isinstance(a[k], (dict, list)):
            assert a[k] == b[k], k


def _done(args, prefix=()):
    res = subprocess.run(_screening(args, prefix), capture_output=True, text=True, env=ENV, timeout=240)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


@pytest.fixture(scope="module")
def whole_pack(tmp_path_factory):
    out = tmp_path_factory.mktemp("pack") / "whole"
    return _done([*PACK, "--out", str(out)]), np.load(out / "packing.npz")["x"]


@pytest.mark.parametrize("ranks", [1, 2])
def test_ctrl_c_stops_pack_at_a_checkpoint_and_the_rerun_resumes(tmp_path, whole_pack, ranks):
    out = tmp_path / "cut"
    prefix = () if ranks == 1 else (mpiexec(), "-n", str(ranks))
    rc, err = _interrupted(_screening([*PACK, "--out", str(out)], prefix), out / "state.npz")
    assert rc == 130, err
    assert "interrupted: stopped after the last packing stage on Ctrl-C" in err
    assert "Exception ignored" not in err and not (out / "packing.npz").exists()
    res = _done([*PACK, "--out", str(out)])  # resumed on one rank
    whole, x = whole_pack
    assert res["fmax"] < 1e-6
    other = ("force_evaluations", "iterations", "wall_time_s", "fmax")  # the path, not the state
    _same_state({k: v for k, v in whole.items() if k not in other},
                {k: v for k, v in res.items() if k not in other})
    # the same disks in the same places, up to the force tolerance's displacement
    assert np.abs(np.load(out / "packing.npz")["x"] - x).max() < 1e-5


@pytest.mark.slow  # two sweeps and a rerun: ~25 s each on 2 idle cores
@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_stops_a_sweep_and_the_rerun_fills_the_same_table(tmp_path, workers):
    whole = _done([*SWEEP, "--out", str(tmp_path / "whole")])
    out = tmp_path / "cut"
    first = out / "tasks" / "P20_s0" / "state.npz"
    rc, err = _interrupted(_screening([*SWEEP, "--out", str(out), "--workers", workers]), first)
    assert rc == 130, err
    assert "interrupted: stopped after the last" in err and "Exception ignored" not in err
    assert not (out / "tasks" / "P2_s0" / "result.json").exists()
    again = _done([*SWEEP, "--out", str(out)])
    assert len(again["rows"]) == len(whole["rows"]) == 2
    for a, b in zip(whole["rows"], again["rows"]):
        _same_state(a, b)
