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


@pytest.mark.parametrize("noise", [0.3, 1.0, 3.0])
def test_a_right_model_leaves_the_expected_coarse_grained_noise(noise):
    """On the exact Eq. 2 field plus noise, the screened FE residual is the one the
    coarse-grained noise alone predicts (measured 1.04 of it at all three noise levels,
    N = 20 000; 1.13 at N = 5000), and the wrong (elastic) model sits well above it
    where the noise is low enough to see the difference."""
    x, xa = inflation(0.023**2, n=20000, r_out=86.0, noise=noise, seed=1)
    opts = K.KappaOptions(graded=False, resolution=False, exclude_layers=(), node_offsets=())
    fe = K.estimate_kappa(x, xa - x, r_in=5.0, r_out=86.0, centre=(0, 0), options=opts).fe_check
    assert fe.screened / fe.expected == pytest.approx(1.0, abs=0.1)
    if noise == 0.3:
        assert fe.elastic / fe.expected > 1.5
    # the expected residual scales with the noise (the signal is the same)
    assert fe.expected == pytest.approx({0.3: 0.134, 1.0: 0.40, 3.0: 0.76}[noise], rel=0.1)
    assert "expected" in fe.meaning
