"""The Newton finish of a step-fire inflation (``InflateParams(finish="newton")``): it ends
balanced by the numpy calculator, where FIRE ends, records itself, and is refused where
it does not apply."""

from __future__ import annotations

import json

import numpy as np
import pytest

from screening.cli.main import main as cli_main
from screening.errors import ParameterError
from screening.particles.inflation import finish as F
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from tests.particles.conftest import check_balanced, copy_packing

STEP = InflateParams(protocol="step-fire")
NEWTON = InflateParams(protocol="step-fire", finish="newton")


@pytest.fixture(scope="module")
def both(packing, tmp_path_factory):
    """The N = 300, P = 2 packing inflated by 25 % in one step, FIRE and Newton finish."""
    out = {}
    for name, ip in (("fire", STEP), ("newton", NEWTON)):
        folder = copy_packing(packing, tmp_path_factory.mktemp("finish") / name)
        out[name] = (folder, inflate(folder, ip, progress=None))
    return out


def test_newton_finish_is_balanced_and_ends_where_fire_ends(both):
    (f_fire, r_fire), (f_newton, r_newton) = both["fire"], both["newton"]
    a, b = check_balanced(f_fire), check_balanced(f_newton)  # numpy balance < 1e-6
    assert r_newton["fmax"] < 1e-6
    nw = r_newton["newton"]
    assert not nw["fallback"] and 1 <= nw["newton_iterations"] <= 5
    assert nw["fire_evaluations"] < r_fire["force_evaluations"]  # FIRE stopped early, at 1e-3
    moved = np.sqrt(np.mean(np.sum((a["x_after"] - a["x_before"]) ** 2, axis=1)))
    diff = np.sqrt(np.mean(np.sum((a["x_after"] - b["x_after"]) ** 2, axis=1)))
    # FIRE's last three decades of force move the disks by ~1e-4 here; the two ends
    # balanced to 1e-6 agree far below that
    assert diff < 1e-5 * moved, (diff, moved)
    assert r_newton["pressure_after"] == pytest.approx(r_fire["pressure_after"], rel=1e-6)


def test_the_finish_is_recorded_and_part_of_the_identity(both):
    (f_fire, r_fire), (f_newton, r_newton) = both["fire"], both["newton"]
    assert "finish" not in r_fire and "newton" not in r_fire  # the default, unnamed (as prepare)
    saved = json.loads((f_newton / "inflation.json").read_text())
    assert saved["finish"] == "newton" and saved["inflation_parameters"]["finish"] == "newton"
    fire_saved = json.loads((f_fire / "inflation.json").read_text())
    assert "finish" not in fire_saved["inflation_parameters"]  # the FIRE identity as before the option
    nw = saved["newton"]
    assert saved["evaluations_equivalent"] == pytest.approx(
        saved["force_evaluations"] + nw["newton_evaluations_equivalent"])
    assert inflate(f_newton, NEWTON, progress=None)["reused"] is True
    with pytest.raises(ParameterError) as e:  # a FIRE-finished inflation is another state
        inflate(f_newton, STEP, progress=None)
    assert e.value.name == "DIR"


def test_the_newton_finish_is_deterministic(both, packing, tmp_path):
    # a killed run repeats its one stage: the rerun must end bit-identical
    folder = copy_packing(packing, tmp_path / "again")
    inflate(folder, NEWTON, progress=None)
    assert np.array_equal(load_inflation(folder)["x_after"], load_inflation(both["newton"][0])["x_after"])


def test_fire_takes_over_where_newton_does_not_converge(packing, tmp_path, monkeypatch):
    # one Newton step from a state far from balance cannot reach 1e-6
    monkeypatch.setattr(F, "NEWTON_START", 1e-1)
    monkeypatch.setattr(F, "NEWTON_MAX_ITER", 1)
    folder = copy_packing(packing, tmp_path / "fallback")
    res = inflate(folder, NEWTON, progress=None)
    assert res["newton"]["fallback"] is True and res["newton"]["newton_fmax"] > 1e-6
    check_balanced(folder)


@pytest.mark.parametrize("kw", [dict(finish="cholesky"), dict(finish="newton"),
                                dict(finish="newton", protocol="step-damped"),
                                dict(finish="newton", protocol="staged-fire", stages=3)])
def test_where_the_finish_does_not_apply_it_is_refused(kw):
    with pytest.raises(ParameterError) as e:
        InflateParams(**kw).validated()  # the default protocol is staged-fire (5 stages)
    assert e.value.name == "finish"


def test_under_mpi_it_is_refused_before_any_work(packing, tmp_path, monkeypatch):
    folder = copy_packing(packing, tmp_path / "mpi")
    monkeypatch.setenv("PMI_SIZE", "2")
    with pytest.raises(ParameterError) as e:
        inflate(folder, NEWTON, progress=None)
    assert e.value.name == "finish" and "2 MPI ranks" in str(e.value)
    assert not (folder / "inflation.json").exists() and not (folder / "inflation_state.npz").exists()
    monkeypatch.setenv("PMI_SIZE", "1")
    F.check_serial()


def test_cli_flag(packing, tmp_path, capsys):
    folder = copy_packing(packing, tmp_path / "cli")
    cli_main(["inflate", str(folder), "--protocol", "step-fire", "--finish", "newton", "--json", "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert out["finish"] == "newton" and out["fmax"] < 1e-6 and out["evaluations_equivalent"] > 0
