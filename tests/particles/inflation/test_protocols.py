"""The inflation protocols (staged-fire, step-fire, step-damped), the wall stiffness of
the inflation, the damped run's checkpoints and ``relax_state`` — each checked
independently in numpy."""

from __future__ import annotations

import json

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.lammps import input as li
from screening.particles.inflation import damped
from screening.particles.inflation.driver import inflate, relax_state
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.files import load_packing
from tests.particles.conftest import KN, check_balanced, copy_packing


@pytest.mark.parametrize("protocol", ["staged-fire", "step-fire", "step-damped"])
def test_each_protocol_balances_and_records_itself(packing, tmp_path, protocol):
    folder = copy_packing(packing, tmp_path / protocol)
    ip = InflateParams(protocol=protocol, stages=2 if protocol == "staged-fire" else None)
    res = inflate(folder, ip, progress=None)
    z = check_balanced(folder)
    rho = np.hypot(*z["x_before"].T)
    touching = rho - z["radius"] < float(z["r_c"]) + 1e-9
    u = z["x_before"][touching] / rho[touching, None]
    dr = np.sum((z["x_after"][touching] - z["x_before"][touching]) * u, axis=1)
    assert 0.7 * res["d0"] < np.median(dr) < 1.01 * res["d0"]
    saved = json.loads((folder / "inflation.json").read_text())
    assert saved["protocol"] == protocol and saved["inflation_parameters"]["protocol"] == protocol
    if protocol == "step-damped":
        ident = saved["inflation_parameters"]
        assert (ident["dt"], ident["viscous"], ident["gamma_n"]) == (li.DAMPED_DT, 0.9, 500.0)
        assert res["damped_steps"] > 100 and res["handover_at"]["fmax"] < 1e-2 * 2.0 * 1.1  # the default
        assert res["engine"]["finish"] == "fire"
        assert res["engine"]["pair"] in ("screening/hertz", "gran/hertz/history")
    # the same parameters reuse it; others are refused
    assert inflate(folder, ip, progress=None)["reused"] is True
    other = "step-fire" if protocol != "step-fire" else "step-damped"
    with pytest.raises(ParameterError, match="different parameters"):
        inflate(folder, InflateParams(protocol=other), progress=None)


def test_all_damped_run_ends_at_rest_and_is_reproducible_bit_for_bit(packing, tmp_path):
    xs = []
    for k in range(2):
        folder = copy_packing(packing, tmp_path / f"r{k}")
        res = inflate(folder, InflateParams(protocol="step-damped", handover=0.0), progress=None)
        assert res["handover_at"] is None and res["ke_after_damped"] < 1e-12  # at rest
        xs.append(check_balanced(folder)["x_after"])
    assert np.array_equal(xs[0], xs[1])


def test_killed_damped_run_resumes_to_the_same_state(packing, tmp_path, monkeypatch):
    """Checkpoints hold positions, velocities and LAMMPS's atom order: a run stopped
    after two blocks and resumed ends bit for bit where an uninterrupted run ends."""
    monkeypatch.setattr(damped, "DAMPED_BLOCK", 500)
    ip = InflateParams(protocol="step-damped", handover=0.0)
    a, b = copy_packing(packing, tmp_path / "a"), copy_packing(packing, tmp_path / "b")
    whole = inflate(a, ip, progress=None)
    part = inflate(b, ip, progress=None, max_steps=1000)
    assert part["finished"] is False and (b / "inflation_state.npz").exists()
    with pytest.raises(ParameterError, match="different"):
        inflate(b, InflateParams(protocol="step-damped", dt=1e-3), progress=None)
    msgs = []
    res = inflate(b, ip, progress=msgs.append)
    assert any("resuming the damped dynamics" in m for m in msgs)
    assert whole["damped_steps"] > 1000  # the interruption was mid-run
    assert res["damped_steps"] == whole["damped_steps"]
    assert np.array_equal(load_inflation(a)["x_after"], load_inflation(b)["x_after"])


def test_handover_to_fire_ends_where_the_damped_run_ends(packing, tmp_path):
    """After the avalanche (max|F| < 1e-2 P d̄), FIRE finishes in the same basin: the
    end states differ by far less than the displacement."""
    runs = {}
    for h in (0.0, 1e-2):
        folder = copy_packing(packing, tmp_path / f"h{h}")
        runs[h] = inflate(folder, InflateParams(protocol="step-damped", handover=h), progress=None)
        runs[h]["x"] = check_balanced(folder)["x_after"]
    assert runs[1e-2]["handover_at"] is not None and runs[0.0]["handover_at"] is None
    assert runs[1e-2]["damped_steps"] < runs[0.0]["damped_steps"]
    z = load_inflation(tmp_path / "h0.0")
    rms_d = np.sqrt(np.mean(np.sum((z["x_after"] - z["x_before"]) ** 2, axis=1)))
    diff = np.sqrt(np.mean(np.sum((runs[1e-2]["x"] - runs[0.0]["x"]) ** 2, axis=1)))
    assert diff < 1e-3 * rms_d


def test_stiffer_wall_rerelaxes_the_reference_state(packing, tmp_path):
    folder = copy_packing(packing, tmp_path / "kw")
    res = inflate(folder, InflateParams(protocol="step-fire", kn_wall=5 * KN), progress=None)
    z = check_balanced(folder, kn_wall=5 * KN)
    c0 = C.contacts(z["x_before"], z["radius"], Container(float(z["r_out"]), float(z["r_c"]), KN, 5 * KN))
    assert np.hypot(*c0.force.T).max() < 1e-6  # x_before is balanced in the new wall
    assert not np.array_equal(z["x_before"], load_packing(folder)["x"])
    assert res["kn_wall"] == 5 * KN and float(z["kn_wall"]) == 5 * KN


def test_inflation_written_before_protocols_is_still_reused(packing, tmp_path):
    folder = copy_packing(packing, tmp_path / "legacy")
    inflate(folder, InflateParams(stages=2), progress=None)
    p = folder / "inflation.json"
    saved = json.loads(p.read_text())
    old = saved["inflation_parameters"]
    saved["inflation_parameters"] = {k: old[k] for k in ("by", "stages", "force_tol")}
    p.write_text(json.dumps(saved))
    assert inflate(folder, InflateParams(stages=2), progress=None)["reused"] is True
    with pytest.raises(ParameterError, match="different parameters"):
        inflate(folder, InflateParams(stages=3), progress=None)


def test_relax_state_balances_a_state_left_unfinished_and_refuses_bad_input(packing):
    """``relax_state`` takes the disks from an arbitrary state (here the packing with its
    central disk grown 10 % and not relaxed) to a balance the numpy contacts confirm."""
    d = load_packing(packing)
    r_c = 1.1 * float(d["r_c"])
    box = Container(float(d["r_out"]), r_c, KN, KN)
    assert np.hypot(*C.contacts(d["x"], d["radius"], box).force.T).max() > 1e-3
    out = relax_state(packing, d["x"], r_c, progress=None)
    c = C.contacts(out["x"], d["radius"], Container(float(d["r_out"]), r_c, KN, KN))
    assert np.hypot(*c.force.T).max() < out["force_tol"] == 1e-6 and out["force_evaluations"] > 0
    with pytest.raises(ParameterError, match="shape") as bad:
        relax_state(packing, d["x"][:-1], r_c, progress=None)
    assert bad.value.name == "x"
    with pytest.raises(ParameterError, match="r_c < r_out") as bad:
        relax_state(packing, d["x"], float(d["r_out"]), progress=None)
    assert bad.value.name == "r_c"
