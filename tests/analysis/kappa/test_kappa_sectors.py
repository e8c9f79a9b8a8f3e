"""The per-sector table (screening.analysis.kappa.sectors): a misfit located, signed κ²."""

import numpy as np
import pytest


from tests.analysis.kappa.test_kappa_estimator import bulged, run
from tests.synthetic import inflation


def test_a_misfit_in_a_few_directions_is_located():
    """The bulge in two sectors only: the mean profile is within the sector-to-sector
    scatter (no 'no_fit'), but the heterogeneity test and the sector table say where."""
    res = run(*bulged(21, [3, 11]), centre=(0, 0))
    het = res.sectors.heterogeneity
    assert het.chi2_dof > 1.5
    resid = [row.residual_relative for row in res.sectors.rows]
    assert set(np.argsort(resid)[-2:]) == {3, 11} and min(resid[3], resid[11]) > 3
    assert res.sectors.rows[3].theta_deg == pytest.approx([-112.5, -90.0])


@pytest.mark.parametrize("kappa2", [0.04**2, -(0.02**2)])
def test_sector_kappa2_is_signed_and_near_the_truth(kappa2):
    res = run(*inflation(kappa2, seed=17))
    k2 = np.array([row.kappa2 for row in res.sectors.rows])
    assert np.all(np.sign(k2) == np.sign(kappa2)), k2
    assert np.median(k2) == pytest.approx(kappa2, rel=0.15)
