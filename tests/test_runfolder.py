"""Run folders: identity, status and resumable states (screening.runfolder)."""

import json

import numpy as np
import pytest

from screening import runfolder
from screening.errors import ParameterError


def _run(out, params, status="running"):
    out.mkdir(parents=True, exist_ok=True)
    (out / "run.json").write_text(json.dumps({"kind": "pack", "parameters": params, "status": status}))


def test_status_new_resume_done_and_refusals(tmp_path):
    ident = {"n": 10, "pressure": 0.5, "shape": (1, 2)}
    out = tmp_path / "run"
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz") == "new"
    _run(out, runfolder.jsonable(ident))
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz") == "new"
    runfolder.save_state(out / "state.npz", ident, x=np.arange(3.0))
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz") == "resume"
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz", force=True) == "new"
    _run(out, runfolder.jsonable(ident), status="done")
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz") == "resume"  # a.npz missing
    (out / "a.npz").write_bytes(b"")
    assert runfolder.status(out, "pack", ident, ("a.npz",), "state.npz") == "done"
    with pytest.raises(ParameterError, match="differs in pressure"):
        runfolder.status(out, "pack", {**ident, "pressure": 0.6}, ("a.npz",), "state.npz")
    with pytest.raises(ParameterError, match="not a sweep run"):
        runfolder.status(out, "sweep", ident, (), "state.npz")
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    with pytest.raises(ParameterError, match="holds no run.json"):
        runfolder.status(other, "pack", ident, (), "state.npz")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="^out: .* not a folder") as exc:
        runfolder.status(tmp_path / "file", "pack", ident, (), "state.npz")
    assert exc.value.name == "out"  # the CLI prints it as --out (tests/cli/test_flags.py)


def test_state_roundtrip_and_identity_check(tmp_path):
    ident = {"by": 0.25, "stages": 5}
    path = tmp_path / "state.npz"
    assert runfolder.load_state(path, ident) is None
    runfolder.save_state(path, ident, x=np.eye(2), stage=3)
    z = runfolder.load_state(path, ident)
    assert set(z) == {"x", "stage"} and int(z["stage"]) == 3 and np.array_equal(z["x"], np.eye(2))
    with pytest.raises(ParameterError, match="differs in stages"):
        runfolder.load_state(path, {"by": 0.25, "stages": 1}, "inflation")
