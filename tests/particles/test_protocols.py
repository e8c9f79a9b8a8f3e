"""Inflation protocols (staged-fire, step-fire, step-damped), the wall stiffness of the
inflation, the damped run's checkpoints, the dt criterion, and the compress-from-below
preparation — each checked independently in numpy."""

from __future__ import annotations

import importlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles import inflation as I
from screening.particles.lammps import input as li
from screening.errors import ParameterError
from screening.particles.inflation import InflateParams, inflate, load_inflation
from screening.particles.packing import PackParams, load_packing, pack

KN = 2e5


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    """N = 300 at P = 2: one-step inflations of it relax in a few seconds."""
    out = tmp_path_factory.mktemp("proto") / "p2"
    pack(PackParams(n=300, pressure=2.0, seed=4), out, progress=None)
    return out


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir(parents=True)
    for name in ("run.json", "packing.npz", "packing.json"):
        shutil.copy(src / name, dst / name)
    return dst


def _protocols():
    """The protocol study, :mod:`benchmarks.studies.protocols` (not part of the package)."""
    return importlib.import_module("benchmarks.studies.protocols")


def _check_balanced(folder, kn_wall=KN):
    z = load_inflation(folder)
    c = C.contacts(z["x_after"], z["radius"], float(z["r_out"]), float(z["r_c_after"]), KN, kn_wall)
    assert np.hypot(*c.force.T).max() < 1e-6
    return z


def test_params_are_validated_before_any_work():
    with pytest.raises(ParameterError, match="protocol"):
        InflateParams(protocol="one-step").validated()
    with pytest.raises(ParameterError, match="stages"):
        InflateParams(protocol="step-damped", stages=3).validated()
    with pytest.raises(ParameterError, match="dt"):
        InflateParams(protocol="step-fire", dt=1e-3).validated()
    with pytest.raises(ParameterError, match="handover"):
        InflateParams(protocol="step-damped", handover=2.0).validated()
    with pytest.raises(ParameterError, match="kn_wall"):
        InflateParams(kn_wall=-1.0).validated()
    # one FIRE stage is step-fire whatever it is called: one identity per state
    assert InflateParams(stages=1).validated().protocol == "step-fire"
    v = InflateParams(protocol="step-damped").validated()
    assert (v.stages, v.dt, v.handover) == (1, li.DAMPED_DT, I.DEFAULT_HANDOVER)


def test_cli_lists_the_same_protocols():
    from screening.cli.commands import inflate as cmd

    assert cmd.PROTOCOLS == I.PROTOCOLS


@pytest.mark.parametrize("protocol", ["staged-fire", "step-fire", "step-damped"])
def test_each_protocol_balances_and_records_itself(packing, tmp_path, protocol):
    folder = _copy(packing, tmp_path / protocol)
    ip = InflateParams(protocol=protocol, stages=2 if protocol == "staged-fire" else None)
    res = inflate(folder, ip, progress=None)
    z = _check_balanced(folder)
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
        folder = _copy(packing, tmp_path / f"r{k}")
        res = inflate(folder, InflateParams(protocol="step-damped", handover=0.0), progress=None)
        assert res["handover_at"] is None and res["ke_after_damped"] < 1e-12  # at rest
        xs.append(_check_balanced(folder)["x_after"])
    assert np.array_equal(xs[0], xs[1])


def test_killed_damped_run_resumes_to_the_same_state(packing, tmp_path, monkeypatch):
    """Checkpoints hold positions, velocities and LAMMPS's atom order: a run stopped
    after two blocks and resumed ends bit for bit where an uninterrupted run ends."""
    monkeypatch.setattr(I, "DAMPED_BLOCK", 500)
    ip = InflateParams(protocol="step-damped", handover=0.0)
    a, b = _copy(packing, tmp_path / "a"), _copy(packing, tmp_path / "b")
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
        folder = _copy(packing, tmp_path / f"h{h}")
        runs[h] = inflate(folder, InflateParams(protocol="step-damped", handover=h), progress=None)
        runs[h]["x"] = _check_balanced(folder)["x_after"]
    assert runs[1e-2]["handover_at"] is not None and runs[0.0]["handover_at"] is None
    assert runs[1e-2]["damped_steps"] < runs[0.0]["damped_steps"]
    z = load_inflation(tmp_path / "h0.0")
    rms_d = np.sqrt(np.mean(np.sum((z["x_after"] - z["x_before"]) ** 2, axis=1)))
    diff = np.sqrt(np.mean(np.sum((runs[1e-2]["x"] - runs[0.0]["x"]) ** 2, axis=1)))
    assert diff < 1e-3 * rms_d


def test_stiffer_wall_rerelaxes_the_reference_state(packing, tmp_path):
    folder = _copy(packing, tmp_path / "kw")
    res = inflate(folder, InflateParams(protocol="step-fire", kn_wall=5 * KN), progress=None)
    z = _check_balanced(folder, kn_wall=5 * KN)
    c0 = C.contacts(z["x_before"], z["radius"], float(z["r_out"]), float(z["r_c"]), KN, 5 * KN)
    assert np.hypot(*c0.force.T).max() < 1e-6  # x_before is balanced in the new wall
    assert not np.array_equal(z["x_before"], load_packing(folder)["x"])
    assert res["kn_wall"] == 5 * KN and float(z["kn_wall"]) == 5 * KN


def test_inflation_written_before_protocols_is_still_reused(packing, tmp_path):
    folder = _copy(packing, tmp_path / "legacy")
    inflate(folder, InflateParams(stages=2), progress=None)
    p = folder / "inflation.json"
    saved = json.loads(p.read_text())
    saved["inflation_parameters"] = {k: saved["inflation_parameters"][k] for k in ("by", "stages", "force_tol")}
    p.write_text(json.dumps(saved))
    assert inflate(folder, InflateParams(stages=2), progress=None)["reused"] is True
    with pytest.raises(ParameterError, match="different parameters"):
        inflate(folder, InflateParams(stages=3), progress=None)


def _bench_damped_dt():
    return importlib.import_module("benchmarks.calibration.bench_damped_dt")


def test_dt_criterion_can_fail():
    b = _bench_damped_dt()
    rng = np.random.default_rng(0)
    samples = rng.normal(1.0, 0.2, (3, 8))  # profiles of 3 samples
    p = np.array([10.0, 12.0, 9.0])
    assert b.accepts(samples, samples + 0.01, p, p * 1.01)["accepted"]
    assert not b.accepts(samples, samples + 0.5, p, p)["accepted"]  # the profile moved
    assert not b.accepts(samples, samples, p * 1.5, p)["accepted"]  # the pressure moved
    x0 = np.array([[1.0, 0.0], [0.0, 2.0], [-3.0, 0.0]])
    assert b.profile(x0, 1.1 * x0, 0.5, 3.5, 0.1, bins=3) == pytest.approx([1.0, 2.0, 3.0])


@pytest.mark.slow  # ~50 s on an idle core: six damped runs
def test_default_damped_time_step_passes_the_dt_study_at_n500(tmp_path, monkeypatch):
    """The study's criterion (benchmarks.calibration.bench_damped_dt) at N = 500 on 3 samples:
    dt -> dt/2 moves the profile d_r(r)/d0 and the pressure after the inflation less
    than changing the sample does."""
    b = _bench_damped_dt()
    monkeypatch.setattr(b, "WORK", tmp_path)
    dt = li.DAMPED_DT
    prof, half, p_dt, p_half = [], [], [], []
    for seed in (1, 2, 3):
        src = tmp_path / f"pack{seed}"
        pack(PackParams(n=500, pressure=0.4, seed=seed), src, progress=None)
        r = b.run_one(src, f"dt{seed}", InflateParams(protocol="step-damped", dt=dt, handover=0.0))
        h = b.run_one(src, f"half{seed}", InflateParams(protocol="step-damped", dt=dt / 2, handover=0.0))
        prof.append(r["profile"]), half.append(h["profile"])
        p_dt.append(r["pressure_after"]), p_half.append(h["pressure_after"])
    v = b.accepts(prof, half, p_dt, p_half)
    assert v["accepted"], v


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
    c = C.contacts(z["x"], z["radius"], float(z["r_out"]), float(z["r_c"]), KN, KN)
    assert np.hypot(*c.force.T).max() < 1e-6
    run = json.loads((tmp_path / "lo" / "run.json").read_text())
    assert run["parameters"]["start"]["pressure"] == 5.0  # the start's identity, not its path
    with pytest.raises(ParameterError, match="start.*other disks"):
        PackParams(n=200, pressure=0.5, seed=4, start=str(hi)).resolved()
    with pytest.raises(ParameterError, match="must exceed the target"):
        PackParams(n=200, pressure=8.0, seed=3, start=str(hi)).resolved()
    with pytest.raises(ParameterError, match="no finished packing"):
        PackParams(n=200, pressure=0.5, seed=3, start=str(tmp_path)).resolved()


def test_warm_sweep_runs_each_sample_along_one_decompression_history(tmp_path):
    from screening.pipelines.sweep import SweepSpec, run_sweep, task_dir

    spec = SweepSpec(n=300, pressures=(20.0, 2.0), samples=1, seed=1, bootstrap=200, fe_check=False, warm=True,
                     protocol="step-fire")
    table = run_sweep(spec, tmp_path / "w")
    assert len(table["rows"]) == 2
    lo = json.loads((task_dir(tmp_path / "w", 2.0, 0) / "packing.json").read_text())
    hi = json.loads((task_dir(tmp_path / "w", 20.0, 0) / "packing.json").read_text())
    assert lo["start_pressure"] == hi["target_pressure"] == 20.0 and hi["start_pressure"] is None
    assert abs(lo["pressure"] / 2.0 - 1) <= 0.01
    inf = json.loads((task_dir(tmp_path / "w", 2.0, 0) / "inflation.json").read_text())
    assert inf["protocol"] == "step-fire"
    # a folder of the same sweep run cold is another sweep
    with pytest.raises(ParameterError, match="warm"):
        run_sweep(SweepSpec(n=300, pressures=(20.0, 2.0), samples=1, seed=1, bootstrap=200, fe_check=False,
                            protocol="step-fire"), tmp_path / "w")


def test_paper_delta_chi2_tells_eq1_from_the_papers_kappa():
    """The report's direct comparison: > 0 on an Eq. 1 profile, < 0 on an Eq. 2 profile at
    the paper's κ (past the first resonance of the paper's annulus, too), and in units of
    the Eq. 1 misfit, so scaling every bin error leaves it unchanged."""
    from screening.continuum.theory import radial_displacement

    mod = _protocols()
    rng = np.random.default_rng(3)
    for r_out in (85.45, 171.45):  # below and above κ₁ = 0.0224 at r_out = 171.45
        r = np.linspace(8.0, r_out - 3.0, 30)
        err = np.full_like(r, 0.01)
        for kappa2, sign in ((0.0, 1), (mod.KAPPA_PAPER ** 2, -1)):
            y = radial_displacement(r, 5.55, r_out, 1.25, kappa2) + rng.normal(0, 0.01, r.size)
            rec = {"profile": {"r": r, "d_r": y, "d_r_err": err}, "r_in": 5.55, "r_out": r_out}
            d = mod.paper_delta_chi2(rec)
            assert np.sign(d) == sign, (r_out, kappa2, d)
            rec["profile"]["d_r_err"] = 3 * err
            assert mod.paper_delta_chi2(rec) == pytest.approx(d, rel=1e-12)


def test_inflight_snapshot_and_its_fire_rest_are_analysed(packing, tmp_path, monkeypatch):
    """``protocols.py inflight`` analyses an unfinished damped run's checkpoint as it is,
    and ``rest`` relaxes that very state by FIRE to a balance the numpy contacts confirm."""
    mod = _protocols()
    monkeypatch.setattr(mod, "WORK", tmp_path / "work")
    monkeypatch.setattr(mod, "OUT", tmp_path / "out")
    monkeypatch.setattr(I, "DAMPED_BLOCK", 500)
    folder = _copy(packing, tmp_path / "work" / "n300_p2_s4_step-damped_kw1_by0.25")
    assert inflate(folder, InflateParams(protocol="step-damped", handover=0.0), progress=None,
                   max_steps=500)["finished"] is False
    entry = json.loads(mod.inflight().read_text())[folder.name][-1]
    with np.load(folder / "inflation_state.npz") as z:
        assert entry["step"] == int(z["step"]) and entry["fmax"] > 1e-6  # not at rest yet
        with np.load(folder / "snapshot" / "inflation.npz") as s:
            assert np.array_equal(s["x_after"], z["x"]) and np.array_equal(s["x_before"], z["x_before"])
    assert entry["snapshot"]["row"]["model"] in ("elastic", "screened", "localised", "elastic_compliant")
    rest = json.loads(mod.rest().read_text())[folder.name][-1]["rest"]
    assert rest["from_step"] == entry["step"] and rest["fmax"] < 1e-6
    with np.load(folder / "snapshot_rest" / "inflation.npz") as s:
        c = C.contacts(s["x_after"], s["radius"], float(s["r_out"]), float(s["r_c_after"]), KN, KN)
    assert np.hypot(*c.force.T).max() < 1e-6
    assert "The fields of the unfinished damped runs" in mod.report().read_text()


def test_relax_state_balances_a_state_left_unfinished_and_refuses_bad_input(packing):
    """``relax_state`` takes the disks from an arbitrary state (here the packing with its
    central disk grown 10 % and not relaxed) to a balance the numpy contacts confirm."""
    d = load_packing(packing)
    r_c = 1.1 * float(d["r_c"])
    assert np.hypot(*C.contacts(d["x"], d["radius"], float(d["r_out"]), r_c, KN, KN).force.T).max() > 1e-3
    out = I.relax_state(packing, d["x"], r_c, progress=None)
    c = C.contacts(out["x"], d["radius"], float(d["r_out"]), r_c, KN, KN)
    assert np.hypot(*c.force.T).max() < out["force_tol"] == 1e-6 and out["force_evaluations"] > 0
    with pytest.raises(ParameterError, match="shape") as bad:
        I.relax_state(packing, d["x"][:-1], r_c, progress=None)
    assert bad.value.name == "x"
    with pytest.raises(ParameterError, match="r_c < r_out") as bad:
        I.relax_state(packing, d["x"], float(d["r_out"]), progress=None)
    assert bad.value.name == "r_c"


def test_protocols_run_refuses_a_selection_that_matches_nothing():
    mod = _protocols()
    with pytest.raises(SystemExit, match="no run"):
        mod.main(["protocols.py", "run", "paper-80k-P29.35", "--seed", "2"])
