"""The distributed source (``InflateParams(growth="distributed")``): the profile in
closed form, its parameters, and real inflations checked in numpy with the new radii."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import quad

from screening.analysis.kappa.readers import read_inflation
from screening.cli.main import main
from screening.errors import ParameterError
from screening.particles.inflation.distributed import net_area_change, radius_factor
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.params import InflateParams
from tests.particles.conftest import check_balanced, copy_packing


def test_profile_closed_form_values_and_net_area():
    r_out = 86.0
    g2 = radius_factor([0.0, r_out], r_out) ** 2
    # R_c = 1.5 R, D = 8 R^2: g(0)^2 = 3 sqrt(8) / 8, g(R)^2 = 3 sqrt(8) / 9
    assert np.allclose(g2, [3 * np.sqrt(8) / 8, 3 * np.sqrt(8) / 9], rtol=1e-14)
    assert radius_factor(np.sqrt(3 * np.sqrt(8) - 8) * r_out, r_out) == pytest.approx(1.0, abs=1e-14)
    # the closed form against quadrature, and scale invariance
    area = quad(lambda r: (radius_factor(r, r_out) ** 2 - 1) * 2 * r, 0, r_out)[0] / r_out ** 2
    assert net_area_change(r_out) == pytest.approx(area, rel=1e-10)
    assert abs(net_area_change(r_out)) < 1e-3
    assert np.allclose(radius_factor([3.0, 40.0], 50.0), radius_factor([6.0, 80.0], 100.0), rtol=1e-15)


def test_params_distributed_is_one_step_without_by():
    ip = InflateParams(growth="distributed").validated()
    assert (ip.protocol, ip.stages, ip.by) == ("step-fire", 1, None)
    assert ip.identity(1e-6, 2e5)["growth"] == "distributed"
    # the central growth's identity is what it was before the field existed
    assert InflateParams().validated().identity(1e-6, 2e5) == {
        "protocol": "staged-fire", "by": 0.25, "stages": 5, "force_tol": 1e-6, "kn_wall": 2e5}
    for bad, name in ((dict(by=0.1), "by"), (dict(stages=3), "stages"), (dict(growth="ring"), "growth")):
        with pytest.raises(ParameterError) as exc:
            InflateParams(**{"growth": "distributed", **bad}).validated()
        assert exc.value.name == name


@pytest.mark.parametrize("protocol", ["step-fire", "step-damped"])
def test_distributed_inflation_balances_with_the_new_radii(packing, tmp_path, protocol):
    folder = copy_packing(packing, tmp_path / protocol)
    res = inflate(folder, InflateParams(growth="distributed", protocol=protocol), progress=None)
    z = check_balanced(folder)  # numpy balance with radius_after, below the force tolerance
    r0 = np.hypot(*z["x_before"].T)
    assert np.array_equal(z["radius_after"], z["radius"] * radius_factor(r0, float(z["r_out"])))
    assert float(z["r_c_after"]) == float(z["r_c"]) and "d0" not in z
    assert res["growth"] == "distributed" and res["d0"] is None
    saved = json.loads((folder / "inflation.json").read_text())
    assert saved["inflation_parameters"]["growth"] == "distributed"
    # the disks near the centre grew and pushed outwards; the analysis reads the file
    inner = r0 < 0.5 * float(z["r_out"])
    d_r = np.sum((z["x_after"] - z["x_before"])[inner] * (z["x_before"][inner] / r0[inner, None]), axis=1)
    assert np.mean(d_r) > 0
    data = read_inflation(folder)
    assert data.d0 is None and data.mask is not None
    # the same parameters reuse it; the central growth is refused on this folder
    assert inflate(folder, InflateParams(growth="distributed", protocol=protocol), progress=None)["reused"]
    with pytest.raises(ParameterError, match="different parameters"):
        inflate(folder, InflateParams(protocol=protocol), progress=None)


def test_cli_growth_flag(packing, tmp_path, capsys):
    folder = copy_packing(packing, tmp_path / "cli")
    assert main(["inflate", str(folder), "--growth", "distributed", "--by", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--by" in err[0]
    assert main(["inflate", str(folder), "--growth", "distributed", "--protocol", "step-fire",
                 "--quiet"]) == 0
    assert "distributed profile" in capsys.readouterr().out
