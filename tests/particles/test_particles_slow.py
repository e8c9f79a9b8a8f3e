"""Long particle runs (``pytest -m slow``): the paper's low pressure at N = 5000."""

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import PackParams


@pytest.mark.slow
def test_low_pressure_packing_and_inflation_n5000(tmp_path):
    out = tmp_path / "n5000"
    res = pack(PackParams(n=5000, pressure=0.4, seed=1), out, progress=None)
    d = load_packing(out)
    c = C.contacts(d["x"], d["radius"], Container(float(d["r_out"]), float(d["r_c"]), 2e5, 2e5))
    assert np.hypot(*c.force.T).max() < 1e-6
    assert abs(res["pressure"] / 0.4 - 1) <= 0.01
    assert abs(res["pressure_wall"] / res["pressure"] - 1) < 0.03
    assert 0.83 < res["phi"] < 0.85 and 3.9 < res["z"] < 4.3  # Z − 4 ~ P^{1/3}: small at P = 0.4
    inf = inflate(out, InflateParams(by=0.25), progress=None)
    z = load_inflation(out)
    rho = np.hypot(*z["x_before"].T)
    touching = rho - z["radius"] < float(z["r_c"])
    u = z["x_before"][touching] / rho[touching, None]
    dr = np.sum((z["x_after"] - z["x_before"])[touching] * u, axis=1)
    assert 0.8 < np.median(dr) / float(z["d0"]) < 1.01
    assert inf["fmax"] < 1e-6
