"""Inflations of a real packing: the touching disks move by d0; a killed run resumes."""

from __future__ import annotations

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from tests.particles.conftest import copy_packing

KN = 2e5


def test_inflation_moves_touching_disks_by_d0(packed, tmp_path):
    out = copy_packing(packed[0], tmp_path / "p")
    res = inflate(out, InflateParams(by=0.25, stages=3), progress=None)
    z = load_inflation(out)
    for k in ["ids", "x_before", "x_after", "radius", "r_c", "r_c_after", "d0", "r_out", "kn", "kn_wall",
              "pressure_before", "pressure_after", "fmax"]:
        assert k in z, k
    d0, r_c = float(z["d0"]), float(z["r_c"])
    assert d0 == pytest.approx(0.25 * r_c) and float(z["r_c_after"]) == pytest.approx(1.25 * r_c)
    rho = np.hypot(*z["x_before"].T)
    touching = rho - z["radius"] < r_c + 1e-9
    assert touching.sum() >= 5
    u = z["x_before"][touching] / rho[touching, None]
    dr = np.sum((z["x_after"][touching] - z["x_before"][touching]) * u, axis=1)
    # they are pushed out by d0, less the (small) extra overlap with the grown disk
    assert 0.8 * d0 < np.median(dr) < 1.01 * d0
    c = C.contacts(z["x_after"], z["radius"], Container(float(z["r_out"]), float(z["r_c_after"]), KN, KN))
    assert np.hypot(*c.force.T).max() < 1e-6 and res["fmax"] < 1e-6
    assert res["pressure_after"] > res["pressure_before"]
    assert inflate(out, InflateParams(by=0.25, stages=3), progress=None)["reused"] is True


def test_killed_inflation_resumes_after_its_last_stage(packed, tmp_path):
    a, b = (copy_packing(packed[0], tmp_path / name) for name in "ab")
    params = InflateParams(by=0.25, stages=3)
    whole = inflate(a, params, progress=None)
    part = inflate(b, params, progress=None, max_stages=1)
    assert part == {"finished": False, "stages_done": 1, "dir": str(b)}
    assert (b / "inflation_state.npz").exists() and not (b / "inflation.npz").exists()
    with pytest.raises(ParameterError, match="unfinished inflation with different"):
        inflate(b, InflateParams(by=0.25, stages=4), progress=None)
    msgs = []
    res = inflate(b, params, progress=msgs.append)
    assert any("resuming" in m and "after 1 of 3 stages" in m for m in msgs)
    assert not any("stage 1/3" in m for m in msgs) and any("stage 3/3" in m for m in msgs)
    assert not (b / "inflation_state.npz").exists() and res["fmax"] < 1e-6
    xa, xb = load_inflation(a)["x_after"], load_inflation(b)["x_after"]
    # the same relaxed state: the saved stage is exact (float64)
    assert np.abs(xa - xb).max() < 1e-7  # 1.1e-9 measured
    # the resumed run counts the evaluations of all its stages, not only this call's
    assert res["force_evaluations"] == pytest.approx(whole["force_evaluations"], rel=0.1)
