"""inject_screened (screening.analysis.kappa.injection): Eq. 2 exactly from Eq. 1 data."""

import numpy as np
import pytest

from screening.analysis import kappa as K
from screening.continuum.theory import RadialSolution
from screening.errors import ParameterError


@pytest.mark.parametrize("kappa2", [0.023**2, -(0.01**2)])
def test_inject_screened_turns_an_eq1_field_into_eq2_exactly(kappa2):
    rng = np.random.default_rng(3)
    r_in, r_out, amplitude = 5.5, 128.0, 1.2
    r = np.sqrt(rng.uniform(1.0, 135.0**2, 2000))  # some disks outside [r_in, r_out]
    t = rng.uniform(-np.pi, np.pi, r.size)
    x = np.column_stack([r * np.cos(t), r * np.sin(t)])
    inside = (r >= r_in) & (r <= r_out)
    u0 = np.where(inside, RadialSolution(r_in, r_out, amplitude, 0.0).displacement(
        np.clip(r, r_in, r_out)), 0.0)
    x_after = x + u0[:, None] * x / r[:, None]
    c = np.array([3.0, -4.0])
    got = K.inject_screened(x + c, x_after + c, r_in, r_out, amplitude, kappa2, centre=c) - c
    u = RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r[inside])
    np.testing.assert_allclose(got[inside], x[inside] + u[:, None] * x[inside] / r[inside, None],
                               rtol=0, atol=1e-11)
    np.testing.assert_allclose(got[~inside], x_after[~inside], rtol=0, atol=1e-12)


def test_inject_screened_rejects_a_bad_annulus():
    x = np.ones((3, 2))
    with pytest.raises(ParameterError, match="r_in"):
        K.inject_screened(x, x, 10.0, 5.0, 1.0, 1e-4)
