"""The FE cross-check (screening.analysis.kappa.fecheck)."""

import pytest

from screening.analysis import kappa as K

from tests.analysis.kappa.test_kappa_estimator import run
from tests.synthetic import inflation


@pytest.mark.slow  # ~60 s: two FE solves and kernel coarse-graining of 40 000 particles
def test_fe_cross_check_prefers_the_true_model():
    """The screened FE solution with the estimated κ matches the coarse-grained field of
    screened data far better than the elastic one; for elastic data neither is better."""
    # h ≈ 4 and kernel width ≈ 3 (the spacing of these uniform points is 0.54)
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), fe_h_layers=7.4,
                          cg_width_layers=5.5)
    fe = run(*inflation(0.023**2, n=40000, seed=6), opts).fe_check
    assert fe.screened < 0.2 < 0.8 < fe.elastic
    fe = run(*inflation(0.0, n=40000, seed=6), opts).fe_check
    assert fe.elastic == pytest.approx(fe.screened, rel=0.2)
