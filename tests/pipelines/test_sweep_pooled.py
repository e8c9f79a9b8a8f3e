"""screening.pipelines.sweep.pooled: the samples at one pressure pooled from their rows."""

import numpy as np
import pytest

from screening.pipelines.sweep import per_pressure, pool_rows


def _row(p, k, e, kd=0.0, ed=1.0):
    return {"pressure_target": p, "kappa2_fit": k, "kappa2_fit_err": e, "kappa2_dipole": kd,
            "kappa2_dipole_err": ed}


def test_per_pressure_pools_each_pressure_and_agrees_with_the_inverse_variance_mean():
    rows = [_row(1.0, 1.0, 1.0), _row(1.0, 1.5, 1.0), _row(0.5, 3.0, 0.5), _row(0.5, -3.0, 0.5),
            _row(20.0, 2.0, 1.0)]
    pools = per_pressure(rows)
    assert [p.pressure_target for p in pools] == [20.0, 1.0, 0.5]
    agree = pools[1].kappa2_fit  # 1 and 1.5 ± 1: Q = 0.125 < 1, tau2 = 0
    assert agree.tau2 == 0 and agree.value == pytest.approx(1.25) and agree.err_dl == pytest.approx(2**-0.5)
    split = pools[2].kappa2_fit  # ±3 ± 0.5: Q = 72, the spread enters the error
    assert split.p_heterogeneity < 1e-10
    # tau2 = (Q - 1) / (sum w - sum w^2 / sum w) = 71 / 4; err = sqrt((0.25 + tau2) / 2) = 3
    assert split.tau2 == pytest.approx(17.75) and split.err_dl == pytest.approx(3.0)
    assert split.err > 8 * split.err_within
    assert pools[0].samples == 1 and pools[0].kappa2_fit.dof == 0
    assert pools[1].to_dict()["kappa2_dipole"]["values"] == [0.0, 0.0]


def test_rows_without_an_error_are_left_out():
    rows = [_row(1.0, 1.0, None), _row(1.0, 2.0, 0.0), {"pressure_target": 1.0}]
    assert pool_rows(rows) is None
    assert pool_rows(rows + [_row(1.0, 3.0, 1.0)]).values == (3.0,)
