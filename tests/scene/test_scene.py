"""The Scene and Result records."""

import dataclasses

import pytest

from screening.errors import ParameterError
from screening.scene.scene import Result, Scene
from screening.scene.solve import MODELS, solve


def test_result_is_frozen_and_flattens_info():
    res = solve(Scene(5.0, 172.0, 1.25, kappa2=0.023**2))
    assert isinstance(res, Result)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.error_estimate = 0.0
    d = res.to_dict(r=[5.0])
    assert list(d)[:7] == ["model", "dofs", "time_s", "error_estimate", "error_kind", "tol",
                           "tol_met"]
    assert d["amplification"] == res.info["amplification"] and d["d"] == [1.25]


def test_scene_is_frozen_and_normalised():
    sc = Scene(5, 172, 1)
    assert isinstance(sc.r_in, float) and sc.kappa_t2 == 0.0 and sc.material is not None
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.tol = 1e-3
    assert dataclasses.replace(sc, tol=1e-3).tol == 1e-3


def test_solve_checks_model_and_scene():
    assert MODELS == ("auto", "closed-form", "radial", "fem2d")
    with pytest.raises(ParameterError, match="model"):
        solve(Scene(5.0, 172.0, 1.0), model="spectral")
    with pytest.raises(ParameterError, match="scene"):
        solve((5.0, 172.0, 1.0))
    with pytest.raises(ParameterError, match="order"):
        solve(Scene(5.0, 172.0, 1.0), order=7)
    with pytest.raises(ParameterError, match="model"):
        solve(Scene(5.0, 172.0, 1.0), model="radial", order=2)
