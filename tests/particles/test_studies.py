"""The research scripts built on the particle runs (:mod:`benchmarks.studies.protocols`,
:mod:`benchmarks.calibration.bench_damped_dt`) and the warm sweep."""

from __future__ import annotations

import json

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.lammps import input as li
import importlib

from screening.particles.inflation import damped
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams
from tests.particles.conftest import KN, copy_packing



def _protocols():
    """The protocol study, :mod:`benchmarks.studies.protocols` (not part of the package)."""
    return importlib.import_module("benchmarks.studies.protocols")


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


def test_warm_sweep_runs_each_sample_along_one_decompression_history(tmp_path):
    from screening.pipelines.sweep import SweepSpec, run_sweep, task_dir

    spec = SweepSpec(n=300, pressures=(20.0, 2.0), samples=1, seed=1, bootstrap=200, fe_check=False,
                     warm=True, protocol="step-fire")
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
    monkeypatch.setattr(damped, "DAMPED_BLOCK", 500)
    folder = copy_packing(packing, tmp_path / "work" / "n300_p2_s4_step-damped_kw1_by0.25")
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
        c = C.contacts(s["x_after"], s["radius"], Container(float(s["r_out"]), float(s["r_c_after"]), KN, KN))
    assert np.hypot(*c.force.T).max() < 1e-6
    assert "The fields of the unfinished damped runs" in mod.report().read_text()
    # the FIRE rest of a run still creeping is recompressed too, under its own key
    rec = json.loads(mod.recompress().read_text())[f"{folder.name}@rest{entry['step']}"]
    with np.load(folder / "snapshot_rest" / "inflation.npz") as r:
        x_before = r["x_before"]
    with np.load(folder / "snapshot_rest" / "recompressed" / "inflation.npz") as s:
        assert np.array_equal(s["x_before"], x_before)  # the displacement from the packing
        c = C.summary(s["x_after"], s["radius_after"], Container(float(s["r_out"]), float(s["r_c_after"]), KN, KN))
    assert c.fmax < 1e-6 and c.pressure == pytest.approx(2.0, rel=0.01)
    assert rec["pressure_at_rest"] == pytest.approx(rest["pressure"]) and rec["row_at_rest"] == rest["row"]


def test_protocols_run_refuses_a_selection_that_matches_nothing():
    mod = _protocols()
    with pytest.raises(SystemExit, match="no run"):
        mod.main(["protocols.py", "run", "paper-80k-P29.35", "--seed", "2"])


def test_recompress_brings_a_damped_state_at_rest_back_to_the_target(tmp_path, monkeypatch):
    """``protocols.py recompress``: a finished step-damped run's end state, brought back to
    the packing's target pressure with the wall and grown central disk fixed, balances by the
    numpy contacts at that pressure, and its field is analysed beside the state at rest."""
    mod = _protocols()
    monkeypatch.setattr(mod, "WORK", tmp_path / "work")
    monkeypatch.setattr(mod, "OUT", tmp_path / "out")
    run = mod.run_one(300, 2.0, 4, ("step-damped", 1, 0.25))
    assert mod.recompress().exists()
    rec = json.loads((tmp_path / "out" / "recompressed.json").read_text())[run["key"]]
    with np.load(tmp_path / "work" / run["key"] / "recompressed" / "inflation.npz") as s:
        box = Container(float(s["r_out"]), float(s["r_c_after"]), KN, KN)
        summary = C.summary(s["x_after"], s["radius_after"], box)
        assert float(s["r_c_after"]) == pytest.approx(1.25 * float(s["r_c"]))
    assert summary.fmax < 1e-6 and summary.pressure == pytest.approx(2.0, rel=0.01)
    assert rec["pressure"] == pytest.approx(summary.pressure, rel=1e-9)
    assert rec["row"]["model"] in ("elastic", "screened", "localised", "elastic_compliant", "no_fit")
    assert "The state at rest against the same state recompressed" in mod.report().read_text()
    mod.recompress()  # done: nothing is redone
    assert json.loads((tmp_path / "out" / "recompressed.json").read_text())[run["key"]] == rec
