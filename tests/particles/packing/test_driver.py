"""Real packings: checked independently in numpy, resumed, reused."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import PackParams
from tests.particles.conftest import KN, PACKED


def test_lost_atoms_is_a_clear_error_and_writes_no_packing(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(ParameterError, match="lost atoms"):
        pack(PackParams(n=100, pressure=30.0, method="md", dt=40.0), out, progress=None)
    assert not (out / "packing.npz").exists()


def test_folder_with_other_content_is_refused(tmp_path):
    (tmp_path / "x.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not a screening pack folder"):
        pack(PackParams(n=50, pressure=10.0), tmp_path, progress=None)


def test_packing_meets_force_tolerance_independently(packed):
    out, res = packed
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), float(d["kn"]), float(d["kn_wall"]))
    c = C.contacts(d["x"], d["radius"], box)
    fmax = np.hypot(*c.force.T).max()
    assert fmax < 1e-6
    assert res["fmax"] == pytest.approx(fmax, rel=1e-9)
    # every disk inside the wall and outside the central disk (up to a Hertz overlap)
    rho = np.hypot(*d["x"].T)
    assert np.all(rho + d["radius"] < float(d["r_out"]) + 0.05)
    assert np.all(rho - d["radius"] > float(d["r_c"]) - 0.05)


def test_pressure_hits_target_and_virial_matches_wall(packed):
    out, res = packed
    assert abs(res["pressure"] / 30.0 - 1) <= 0.01
    assert abs(res["pressure_wall"] / res["pressure"] - 1) < 0.03
    assert 0.80 < res["phi"] < 0.90 and 4.0 < res["z"] < 5.0


def test_result_files_and_provenance(packed):
    out, res = packed
    d = load_packing(out)
    for k in ["ids", "x", "radius", "force", "r_out", "r_c", "kn", "kn_wall", "pressure", "pressure_wall",
              "phi", "z", "n_rattlers", "fmax"]:
        assert k in d, k
    assert d["x"].shape == (600, 2) and np.all(d["ids"] == np.arange(1, 601))
    summ = json.loads((out / "packing.json").read_text())
    assert summ["parameters"]["seed"] == 3 and summ["versions"]["lammps"]
    assert summ["r_c"] == pytest.approx(float(d["r_c"]))
    data = (out / "packing.data").read_text()
    assert "600 atoms" in data and "Atoms # sphere" in data
    assert not (out / "state.npz").exists()


def test_finished_folder_is_reused_and_other_run_refused(packed):
    out, _ = packed
    again = pack(PACKED, out, progress=None)
    assert again["reused"] is True
    with pytest.raises(ParameterError, match="different run"):
        pack(PackParams(n=600, pressure=30.0, seed=4), out, progress=None)


def test_same_seed_identical_packing(tmp_path):
    a = pack(PackParams(n=120, pressure=10.0, seed=11), tmp_path / "a", progress=None)
    b = pack(PackParams(n=120, pressure=10.0, seed=11), tmp_path / "b", progress=None)
    da, db = load_packing(tmp_path / "a"), load_packing(tmp_path / "b")
    assert np.array_equal(da["x"], db["x"]) and np.array_equal(da["radius"], db["radius"])
    assert a["pressure"] == b["pressure"]


def test_unfinished_run_resumes(tmp_path):
    out = tmp_path / "r"
    p = PackParams(n=150, pressure=5.0, seed=2)
    with pytest.raises(ParameterError, match="not reached"):
        pack(p, out, progress=None, max_stages=2)
    assert (out / "state.npz").exists() and not (out / "packing.npz").exists()
    msgs = []
    res = pack(p, out, progress=msgs.append)
    assert any("resuming" in m for m in msgs)
    assert res["stages"] > 2 and abs(res["pressure"] / 5.0 - 1) <= 0.01 and res["fmax"] < 1e-6


def test_compress_preparation_reaches_the_target_from_below(tmp_path):
    p = PackParams(n=200, pressure=1.0, seed=2, prepare="compress")
    res = pack(p, tmp_path / "c", progress=None)
    assert abs(res["pressure"] - 1.0) <= 0.01 and res["fmax"] < 1e-6
    run = json.loads((tmp_path / "c" / "run.json").read_text())
    assert run["parameters"]["prepare"] == "compress"
    # the default adds nothing to the identity: folders made before the option resume
    assert "prepare" not in PackParams(n=200, pressure=1.0).resolved().identity()
    with pytest.raises(ParameterError, match="prepare"):
        PackParams(n=200, pressure=1.0, prepare="shrink").resolved()


def test_warm_start_decompresses_from_a_packing_of_the_same_disks(tmp_path):
    hi = tmp_path / "hi"
    pack(PackParams(n=200, pressure=5.0, seed=3), hi, progress=None)
    res = pack(PackParams(n=200, pressure=0.5, seed=3, start=str(hi)), tmp_path / "lo", progress=None)
    assert abs(res["pressure"] / 0.5 - 1) <= 0.01 and res["start_pressure"] == 5.0
    z = load_packing(tmp_path / "lo")
    c = C.contacts(z["x"], z["radius"], Container(float(z["r_out"]), float(z["r_c"]), KN, KN))
    assert np.hypot(*c.force.T).max() < 1e-6
    run = json.loads((tmp_path / "lo" / "run.json").read_text())
    assert run["parameters"]["start"]["pressure"] == 5.0  # the start's identity, not its path
    with pytest.raises(ParameterError, match="start.*other disks"):
        PackParams(n=200, pressure=0.5, seed=4, start=str(hi)).resolved()
    with pytest.raises(ParameterError, match="must exceed the target"):
        PackParams(n=200, pressure=8.0, seed=3, start=str(hi)).resolved()
    with pytest.raises(ParameterError, match="no finished packing"):
        PackParams(n=200, pressure=0.5, seed=3, start=str(tmp_path)).resolved()


HANDOVER = PackParams(n=200, pressure=1.0, seed=2, prepare="compress", method="group-native", tight_method="fire")


def _numpy_fmax(out):
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), float(d["kn"]), float(d["kn_wall"]))
    return np.hypot(*C.contacts(d["x"], d["radius"], box).force.T).max()


def test_handover_to_fire_meets_the_tolerance_and_the_pressure(tmp_path):
    msgs = []
    res = pack(HANDOVER, tmp_path / "h", progress=msgs.append)
    assert _numpy_fmax(tmp_path / "h") < 1e-6
    assert abs(res["pressure"] / 1.0 - 1) <= 0.01
    # the search stages ran the damped dynamics, the tight ones FIRE
    assert any("hand-over to fire" in m for m in msgs)
    assert 0 < res["handover_evaluations"] < res["force_evaluations"]
    assert res["tight_method"] == "fire" and res["engine"]["pair"] in ("screening/hertz", "gran/hertz/history")
    run = json.loads((tmp_path / "h" / "run.json").read_text())
    assert run["parameters"]["tight_method"] == "fire" and run["parameters"]["method"] == "group-native"
    # None adds nothing to the identity: folders made before the option resume
    assert "tight_method" not in PackParams(n=200, pressure=1.0).resolved().identity()


def test_a_tight_stage_that_leaves_the_band_hands_back_to_the_search_method(tmp_path):
    # a band so narrow that FIRE's tight relaxation moves the pressure out of it
    p = dataclasses.replace(HANDOVER, seed=4, pressure_tol=3e-5)
    msgs = []
    res = pack(p, tmp_path / "b", progress=msgs.append)
    hand = [m.split(" after ")[0].split()[-1] for m in msgs if "hand-over to" in m]
    assert hand[:3] == ["fire", "group-native", "fire"]
    hist = load_packing(tmp_path / "b")["history"]
    tight = hist[:, 2] < 1e-5
    left = np.flatnonzero(tight[:-1] & (np.abs(hist[:-1, 1] - 1.0) > 3e-5))
    assert left.size >= 1
    # the stage after it is a search stage again (the search tolerance, not the tight one)
    assert not tight[left[0] + 1]
    assert _numpy_fmax(tmp_path / "b") < 1e-6 and abs(res["pressure"] - 1.0) <= 3e-5
    first = int(msgs[[i for i, m in enumerate(msgs) if "hand-over to fire" in m][0]].split()[-2])
    assert res["handover_evaluations"] == first


def test_handover_resumes_after_a_stop_past_it(tmp_path):
    whole = pack(HANDOVER, tmp_path / "whole", progress=None)
    out = tmp_path / "r"
    with pytest.raises(ParameterError, match="not reached"):
        pack(HANDOVER, out, progress=None, max_stages=whole["stages"] - 1)
    with np.load(out / "state.npz") as z:
        saved = {k: z[k] for k in ("tight", "handover_evaluations", "force_evaluations")}
    # the stop came after the search stages: the resumed run starts with FIRE at once
    assert saved["tight"] and saved["handover_evaluations"] == whole["handover_evaluations"]
    msgs = []
    res = pack(HANDOVER, out, progress=msgs.append)
    assert any("resuming" in m for m in msgs) and not any("hand-over" in m for m in msgs)
    assert res["handover_evaluations"] == whole["handover_evaluations"]
    assert res["force_evaluations"] > saved["force_evaluations"]
    assert _numpy_fmax(out) < 1e-6 and abs(res["pressure"] / 1.0 - 1) <= 0.01


def test_a_stage_of_damped_dynamics_resumes_inside_itself_bit_for_bit(tmp_path, monkeypatch):
    """A stop between two blocks of a damped-dynamics stage keeps that stage's positions,
    velocities and atom order (``stage_state.npz``): the resumed run goes on inside the
    stage and ends bit for bit where an uninterrupted one ends, at the same cost."""
    from screening.particles import relax as relax_module
    from screening.particles.packing import driver
    from screening.particles.stop import Stopped

    monkeypatch.setattr(relax_module, "MD_BLOCK", 300)
    whole = pack(HANDOVER, tmp_path / "whole", progress=None)
    saved, real = [], driver._save_in_stage

    def stop_in_a_later_stage(out, ident, st, rx, stage, wall_s):
        real(out, ident, st, rx, stage, wall_s)
        saved.append(stage)
        if stage >= 1 and saved.count(stage) == 2:
            raise Stopped("test: a kill inside a stage")

    monkeypatch.setattr(driver, "_save_in_stage", stop_in_a_later_stage)
    out = tmp_path / "r"
    with pytest.raises(Stopped):
        pack(HANDOVER, out, progress=None)
    assert (out / "state.npz").exists() and (out / "stage_state.npz").exists()
    stage = saved[-1]
    monkeypatch.setattr(driver, "_save_in_stage", real)
    msgs = []
    res = pack(HANDOVER, out, progress=msgs.append)
    assert any(f"resuming stage {stage}" in m for m in msgs)
    assert np.array_equal(load_packing(tmp_path / "whole")["x"], load_packing(out)["x"])
    assert res["force_evaluations"] == whole["force_evaluations"] and res["stages"] == whole["stages"]
    assert not (out / "stage_state.npz").exists() and not (out / "state.npz").exists()
