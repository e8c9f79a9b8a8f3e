"""Packings and inflation (issue 4): independent numpy checks of what LAMMPS produced."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.lammps import input as li
from screening.errors import ParameterError
from screening.particles.inflation import InflateParams, inflate, load_inflation, rigid_rotation
from screening.particles.engine import Relaxer, relax
from screening.particles.packing import PackParams, load_packing, pack, R_SMALL, R_LARGE
from screening.particles.pressure_search import next_scale

KN = 2e5


# ----------------------------------------------------------------- numpy calculator

def test_hertz_pair_force_and_energy_by_hand():
    x = np.array([[0.0, 0.0], [1.0, 0.0]])
    r = np.array([0.55, 0.5])
    c = C.contacts(x, r, r_out=100.0, r_c=0.0, kn=KN, kn_wall=KN)
    delta, reff = 0.05, 0.55 * 0.5 / 1.05
    f = KN * math.sqrt(reff) * delta ** 1.5
    assert c.f_pair[0] == pytest.approx(f, rel=1e-12)
    assert c.force[0] == pytest.approx([-f, 0.0], rel=1e-12)
    assert c.force[1] == pytest.approx([f, 0.0], rel=1e-12)
    assert c.energy == pytest.approx(0.4 * f * delta, rel=1e-12)


def test_boundary_contacts_use_curvature_and_stiffness():
    r_out, r_c = 10.0, 2.0
    x = np.array([[9.6, 0.0], [0.0, 2.4]])
    r = np.array([0.5, 0.5])
    c = C.contacts(x, r, r_out, r_c, kn=KN, kn_wall=3 * KN)
    fw = 3 * KN * math.sqrt(0.5 * r_out / (r_out - 0.5)) * 0.1 ** 1.5
    fc = KN * math.sqrt(0.5 * r_c / (r_c + 0.5)) * 0.1 ** 1.5
    assert c.force[0] == pytest.approx([-fw, 0.0], rel=1e-12)
    assert c.force[1] == pytest.approx([0.0, fc], rel=1e-12)


def test_energy_is_the_potential_of_the_force():
    rng = np.random.default_rng(0)
    x = rng.uniform(-4, 4, (60, 2))
    r = rng.choice([0.45, 0.65], 60)
    i, eps = 7, 1e-6
    for k in range(2):
        xp, xm = x.copy(), x.copy()
        xp[i, k] += eps
        xm[i, k] -= eps
        ep = C.contacts(xp, r, 6.0, 1.0, KN, 2 * KN).energy
        em = C.contacts(xm, r, 6.0, 1.0, KN, 2 * KN).energy
        f = C.contacts(x, r, 6.0, 1.0, KN, 2 * KN).force[i, k]
        assert -(ep - em) / (2 * eps) == pytest.approx(f, rel=1e-5, abs=1e-3)


def test_rigid_rotation_recovers_angle():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500, 2)) * 10
    t = 1e-4
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    assert rigid_rotation(x, x @ rot.T) == pytest.approx(t, rel=1e-9)


# ----------------------------------------------------------------- pure input rendering

def test_render_data_roundtrip():
    ids = np.arange(1, 4)
    text = li.render_data(ids, [1, 2, 1], [0.45, 0.65, 0.45], np.array([[0, 0], [1, 2], [3.25, -1]]), 10.0)
    rows = text.split("Atoms # sphere\n\n")[1].strip().splitlines()
    assert len(rows) == 3
    vals = [float(v) for v in rows[1].split()]
    assert vals[:3] == [2, 2, 1.3] and vals[4:6] == [1, 2]


def test_contact_time_scales_as_p_to_minus_one_sixth():
    assert li.contact_time(0.4, KN) / li.contact_time(30, KN) == pytest.approx((30 / 0.4) ** (1 / 6), rel=1e-12)


def test_lepton_expression_is_the_hertz_energy():
    cmds = li.render_pair(li.METHODS["fire-lepton"], KN, 0.65)
    assert "0.4*200000*sqrt(radi*radj/(radi+radj))*max(0,radi+radj-r)^2.5" in cmds[1]


def test_pressure_search_on_a_model_packing():
    """next_scale converges on P = A (φ − φJ)^{3/2} without landing below the target."""
    p = PackParams(n=1000, pressure=0.4).resolved()
    r0 = np.where(np.arange(1000) < 500, R_SMALL, R_LARGE)
    area = C.container_area(p.r_out, p.r_c)
    phi1 = float(np.sum(np.pi * r0 ** 2) / area)
    model = lambda s: 4e4 * max(s * s * phi1 - 0.83, 0) ** 1.5
    s = math.sqrt(0.8445 / phi1)
    hist = []
    for _ in range(15):
        hist.append((s, model(s), 1e-3))
        if abs(hist[-1][1] / 0.4 - 1) < 0.005:
            break
        s = next_scale(hist, p, r0, area)
    assert abs(hist[-1][1] / 0.4 - 1) < 0.005
    assert len(hist) <= 10
    assert all(h[1] >= 0.4 * 0.995 for h in hist)


# ----------------------------------------------------------------- bad inputs

@pytest.mark.parametrize("kw, name", [
    (dict(n=9, pressure=1.0), "n"),
    (dict(n=100, pressure=0.0), "pressure"),
    (dict(n=100, pressure=-1.0), "pressure"),
    (dict(n=100, pressure=1e4), "pressure"),        # beyond 0.01 kn: Hertz meaningless
    (dict(n=100, pressure=1e-5), "pressure"),       # not resolvable at force_tol 1e-6
    (dict(n=100, pressure=1.0, method="nope"), "method"),
    (dict(n=100, pressure=1.0, r_c=50.0), "r_c"),
    (dict(n=100, pressure=1.0, force_tol=0.0), "force_tol"),
])
def test_bad_inputs_raise_before_any_file(tmp_path, kw, name):
    out = tmp_path / "run"
    with pytest.raises(ParameterError) as e:
        pack(PackParams(**kw), out, progress=None)
    assert e.value.name == name
    assert not out.exists()


def test_lost_atoms_is_a_clear_error_and_writes_no_packing(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(ParameterError, match="lost atoms"):
        pack(PackParams(n=100, pressure=30.0, method="md", dt=40.0), out, progress=None)
    assert not (out / "packing.npz").exists()


def test_folder_with_other_content_is_refused(tmp_path):
    (tmp_path / "x.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not a screening pack folder"):
        pack(PackParams(n=50, pressure=10.0), tmp_path, progress=None)


# ----------------------------------------------------------------- a real packing

@pytest.fixture(scope="module")
def packed(tmp_path_factory):
    out = tmp_path_factory.mktemp("pack") / "p30"
    res = pack(PackParams(n=600, pressure=30.0, seed=3), out, progress=None)
    return out, res


def test_packing_meets_force_tolerance_independently(packed):
    out, res = packed
    d = load_packing(out)
    c = C.contacts(d["x"], d["radius"], float(d["r_out"]), float(d["r_c"]), float(d["kn"]), float(d["kn_wall"]))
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


def test_lammps_forces_equal_numpy_forces(packed):
    """LAMMPS's force on each disk (pair + boundary callback) is the numpy Hertz sum."""
    out, _ = packed
    d = load_packing(out)
    # squeeze a little so the forces are large and unbalanced
    radius = d["radius"] * 1.001
    rx = Relaxer(li.METHODS["fire"], d["ids"], d["types"], radius, d["x"], float(d["r_out"]),
                 float(d["r_c"]), KN, KN, workdir=out)
    try:
        rx._cmd(["run 0"])
        ids = rx.lmp.numpy.extract_atom("id")[: rx.n]
        f = np.asarray(rx.lmp.numpy.extract_atom("f")[: rx.n, :2])[np.argsort(ids)]
        x, r = rx.gather()
    finally:
        rx.close()
    c = C.contacts(x, r, float(d["r_out"]), float(d["r_c"]), KN, KN)
    assert np.abs(f - c.force).max() < 1e-9 * np.abs(c.force).max()


def test_fire_and_md_reach_the_same_state(packed):
    out, _ = packed
    d = load_packing(out)
    res = {}
    for m in ("fire", "md"):
        rx = Relaxer(li.METHODS[m], d["ids"], d["types"], d["radius"], d["x"], float(d["r_out"]),
                     float(d["r_c"]), KN, KN, workdir=out)
        try:
            s = float(d["radius_scale"]) * 1.0002
            rx.set_radii(s * R_SMALL, s * R_LARGE)
            rx.set_dynamics(30.0)
            res[m] = relax(rx, 1e-7, 2_000_000, progress=None)
        finally:
            rx.close()
    assert res["fire"]["converged"] and res["md"]["converged"]
    assert res["fire"]["pressure"] == pytest.approx(res["md"]["pressure"], rel=1e-6)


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
    again = pack(PackParams(n=600, pressure=30.0, seed=3), out, progress=None)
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


def test_inflation_moves_touching_disks_by_d0(packed):
    out, _ = packed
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
    c = C.contacts(z["x_after"], z["radius"], float(z["r_out"]), float(z["r_c_after"]), KN, KN)
    assert np.hypot(*c.force.T).max() < 1e-6 and res["fmax"] < 1e-6
    assert res["pressure_after"] > res["pressure_before"]
    assert inflate(out, InflateParams(by=0.25, stages=3), progress=None)["reused"] is True


def test_killed_inflation_resumes_after_its_last_stage(packed, tmp_path):
    import shutil

    src, _ = packed
    a, b = tmp_path / "a", tmp_path / "b"
    for dst in (a, b):
        dst.mkdir()
        for name in ("run.json", "packing.npz", "packing.json"):
            shutil.copy(src / name, dst / name)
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


def test_displacement_with_rotation_removed(tmp_path):
    from screening.particles.inflation import displacement
    from screening.provenance import write_npz

    rng = np.random.default_rng(4)
    x = rng.normal(size=(300, 2)) * 5
    t = 2e-3
    d_true = rng.normal(size=(300, 2)) * 1e-3
    # make d_true free of rotation (sum of x cross d = 0): then its Procrustes angle is 0
    # and rotating x + d_true by t exactly must give back d_true exactly
    gen = np.column_stack([-x[:, 1], x[:, 0]])
    d_true -= np.sum(x[:, 0] * d_true[:, 1] - x[:, 1] * d_true[:, 0]) / np.sum(x * x) * gen
    c, s = np.cos(t), np.sin(t)
    x_after = (x + d_true) @ np.array([[c, s], [-s, c]])
    write_npz(tmp_path / "inflation.npz", x_before=x, x_after=x_after)
    _, d = displacement(tmp_path)
    np.testing.assert_allclose(d, d_true, rtol=0, atol=1e-13)
    assert rigid_rotation(x, x_after) == pytest.approx(t, rel=1e-10)
    _, d_raw = displacement(tmp_path, remove_rotation=False)
    assert np.allclose(d_raw, x_after - x)
