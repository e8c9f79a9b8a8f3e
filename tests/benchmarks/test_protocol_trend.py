"""The size trend of κ² (benchmarks.studies.protocol_trend): laws recovered exactly from
data that follow them, a calibrated χ² p, κ r_out by the delta method."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.studies.protocol_trend import KAPPA2_PAPER, bound_lines, size_trend, size_trends, trend_lines

R = np.array([42.5, 85.5, 128.5, 171.5])


def test_data_on_one_over_r_squared_give_beta_two_and_reject_a_constant():
    y = 6e-4 * (R[0] / R) ** 2
    t = size_trend("step-damped", "kappa2_fit", R, y, 0.02 * y)
    inv = t.law("1/r_out^2")
    assert inv.params[0] == pytest.approx(6e-4, rel=1e-12) and inv.chi2 < 1e-20
    (a, beta), _ = t.law("power").params, t.law("power").errors
    assert beta == pytest.approx(2.0, abs=1e-6) and a == pytest.approx(6e-4, rel=1e-6)
    assert t.law("constant").p < 1e-6


def test_constant_data_give_beta_zero_and_kappa_r_out_growing_with_r():
    y = np.full(4, 2e-4)
    t = size_trend("x", "kappa2_dipole", R[::-1], y, np.full(4, 1e-5))
    assert t.r_out == tuple(R)  # sorted
    assert t.law("constant").chi2 < 1e-20 and t.law("power").params[1] == pytest.approx(0.0, abs=1e-6)
    kr = [k for k, _, _ in t.kappa_r_out()]
    assert kr == pytest.approx(list(math.sqrt(2e-4) * R))


def test_kappa_r_out_delta_error_and_bound():
    t = size_trend("x", "kappa2_fit", [100.0, 200.0], [4e-4, -1e-4], [1e-4, 1e-4])
    (k, ek, hi), (k2, ek2, hi2) = t.kappa_r_out()
    assert k == pytest.approx(2.0) and ek == pytest.approx(0.25) and hi == pytest.approx(math.sqrt(5.96e-4) * 100)
    assert k2 is None and ek2 is None and hi2 == pytest.approx(math.sqrt(0.96e-4) * 200)
    assert len(t.laws) == 2  # no power law on two sizes


def test_the_constant_law_p_is_uniform_under_a_constant_truth():
    rng = np.random.default_rng(7)
    e = np.array([2e-4, 1e-4, 5e-5, 4e-5])
    ps = [size_trend("x", "kappa2_fit", R, 3e-5 + e * rng.standard_normal(4), e).law("constant").p
          for _ in range(2000)]
    # binomial 99 % band of 2000 draws at 0.05: 78-123
    assert 78 <= sum(p < 0.05 for p in ps) <= 123


def _group(n, r_out, protocol, value, err, by=0.25, kw=1, p=0.4):
    d = {"value": value, "err": err}
    return {"n": n, "r_out": r_out, "protocol": protocol, "pressure_target": p, "by": by, "kn_wall_factor": kw,
            "seeds": [1, 2, 3], "kappa2_fit": d, "kappa2_dipole": None, "fields": ["at rest"]}


def test_size_trends_take_the_groups_of_one_scene_only():
    groups = [_group(5000, 42.5, "step-damped", 2e-3, 1e-3), _group(20000, 85.5, "step-damped", 6e-4, 2e-4),
              _group(20000, 85.5, "step-damped", 9e-4, 2e-4, by=0.05),
              _group(20000, 85.5, "step-damped", 9e-4, 2e-4, kw=5),
              _group(45000, 128.5, "step-damped", 1e-4, 8e-5, p=20), _group(5000, 42.5, "step-fire", 1e-3, 1e-3)]
    (t,) = size_trends(groups)  # the dipole is None, step-fire has one size
    assert t.kappa2 == (2e-3, 6e-4) and t.n == (5000, 20000) and t.seeds == (3, 3)
    lines = trend_lines(groups)
    assert lines[0].startswith("## Size trend") and sum(ln.startswith("| step-damped | fit") for ln in lines) == 1


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="distinct sizes"):
        size_trend("x", "kappa2_fit", [85.5], [1e-4], [1e-4])
    with pytest.raises(ValueError, match="positive errors"):
        size_trend("x", "kappa2_fit", [85.5, 128.5], [1e-4, 1e-4], [1e-4, 0.0])


def test_bound_lines_give_the_95_percent_bound_and_the_paper_distance():
    groups = [_group(20000, 85.5, "step-damped", 6e-4, 2e-4), _group(80000, 171.5, "step-fire", -1e-4, 3e-5),
              _group(80000, 171.5, "step-fire", 1.0, 1.0, by=0.05)]
    rows = [ln for ln in bound_lines(groups) if ln.startswith("| 20000") or ln.startswith("| 80000")]
    assert len(rows) == 2
    c = [x.strip() for x in rows[0].strip("|").split("|")]
    assert c[6] == f"{math.sqrt(6e-4 + 1.96 * 2e-4):.3g}" and c[8] == f"{(KAPPA2_PAPER - 6e-4) / 2e-4:+.1f}"
    c = [x.strip() for x in rows[1].strip("|").split("|")]
    assert c[6] == "0" and c[7] == "—" and c[8] == f"{(KAPPA2_PAPER + 1e-4) / 3e-5:+.1f}"
