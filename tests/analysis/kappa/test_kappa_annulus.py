"""The particles analysed (screening.analysis.kappa.annulus): the centre fitted, the
rotation fitted on the annulus only, the mask."""

import numpy as np
import pytest

from screening.analysis import kappa as K

from tests.analysis.kappa.test_kappa_estimator import FAST, RADII
from tests.synthetic import inflation


def test_centre_fit_recovers_a_shifted_container():
    x, _ = inflation(0.0, n=20000, seed=3)
    c = K.fit_centre(x + np.array([37.0, -12.5]))
    assert c == pytest.approx((37.0, -12.5), abs=0.05)


def test_rigid_rotation_is_fitted_on_the_annulus_only():
    """Particles outside [r_in, r_out] rotating differently must not bias the angle."""
    x, xa = inflation(0.0, n=40000, seed=9, rotation=3e-3)
    rng = np.random.default_rng(1)
    r = rng.uniform(173.0, 180.0, 3000)
    t = rng.uniform(-np.pi, np.pi, 3000)
    out = np.column_stack([r * np.cos(t), r * np.sin(t)])
    c, s = np.cos(0.05), np.sin(0.05)
    x2 = np.vstack([x, out])
    xa2 = np.vstack([xa, out @ np.array([[c, s], [-s, c]])])
    res = K.estimate_kappa(x2, xa2 - x2, **RADII, centre=(0, 0), options=FAST)
    rot = res.selection.rotation_removed
    assert rot.angle == pytest.approx(3e-3, abs=2e-5)
    assert abs(rot.mean_d_theta) < 0.01
    assert res.selection.in_annulus == len(x)


def test_mask_hides_the_masked_particles_exactly():
    x, xa = inflation(0.023**2, n=40000, seed=5)
    mask = np.arange(len(x)) % 3 != 0
    bad = xa.copy()
    bad[~mask] += 50.0  # garbage displacements on the masked particles
    a = K.estimate_kappa(x, xa - x, **RADII, mask=mask, options=FAST)
    b = K.estimate_kappa(x, bad - x, **RADII, mask=mask, options=FAST)
    assert a.kappa2 == b.kappa2 and a.model == b.model == "screened"
    assert a.selection.masked_out == np.count_nonzero(~mask)
