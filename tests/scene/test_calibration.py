"""The polar error/cost model read from screening/data/polar_model.json."""

import json
from importlib import resources
from pathlib import Path

import pytest

from screening.scene.calibration import DATA_FILE, PolarCost, polar_model

# the constants the library used when they were a literal in scene/core.py: the data
# file must reproduce them exactly (behaviour unchanged)
LITERAL = {4: (5.03e-04, 3.32e-04, 4.04), 5: (6.87e-06, 4.79e-05, 4.66),
           6: (1.27e-07, 6.77e-06, 5.36), 8: (2.38e-11, 1.54e-07, 6.55),
           10: (1.98e-14, 4.50e-09, 7.42)}


def _data():
    return json.loads((resources.files("screening") / "data" / DATA_FILE).read_text())


def test_model_is_the_former_literal_exactly():
    m = polar_model()
    assert list(m.orders) == [4, 5, 6, 8, 10]
    assert {p: (o.a_theta, o.c_r, o.q) for p, o in m.orders.items()} == LITERAL
    assert (m.cost.a, m.cost.alpha, m.cost.beta) == (1.95e-05, 0.830, 3.055)
    assert (m.n_theta_min, m.step_max) == (4, 1.6)


def test_loaded_once_and_read_only():
    assert polar_model() is polar_model()
    with pytest.raises(TypeError):
        polar_model().orders[4] = None
    with pytest.raises(AttributeError):
        polar_model().cost.a = 1.0


def test_cost_formula():
    c = PolarCost(2.0, 0.5, 2.0)
    assert c.seconds(16, 2) == 2.0 * 4.0 * 9.0


def test_file_records_how_to_regenerate_it():
    d = _data()
    assert "calibrate_polar" in d["regenerate"] and "fem_calibration.json" in d["source"]
    assert set(d["digits"]) == {"A_theta", "C_r", "q", "a", "alpha", "beta"}


def test_file_is_the_rounded_fit_of_the_stored_calibration():
    stored = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "fem_calibration.json"
    if not stored.exists():
        pytest.skip("benchmarks/results not in this checkout")
    fit = json.loads(stored.read_text())
    d = _data()

    def rounded(v, key):
        return float(f"{v:.{d['digits'][key]}g}")

    for p, consts in d["orders"].items():
        for key, value in consts.items():
            assert value == rounded(fit["model"][p][key], key), (p, key)
    for key, value in d["cost"].items():
        assert value == rounded(fit["cost"][key], key), key
