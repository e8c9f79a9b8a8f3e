"""Checks of the data against the scene before any fit (screening.analysis.kappa.inputs)."""

import numpy as np
import pytest

from screening.analysis.kappa import estimate_kappa
from screening.analysis.kappa.inputs import centre_warning, check_coverage, check_extent, fitted_wall
from screening.errors import ParameterError

from tests.synthetic import inflation

SCENE = dict(r_in=5.0, r_out=27.0)


@pytest.fixture(scope="module")
def run():
    x, xa = inflation(0.0, n=2000, seed=5, **SCENE)
    return x, xa - x


def _name_and_message(x, d, **kw):
    with pytest.raises(ParameterError) as info:
        estimate_kappa(x, d, **{**SCENE, **kw})
    return info.value.name, str(info.value)


def test_zero_and_constant_fields_are_refused(run):
    x, _ = run
    assert _name_and_message(x, np.zeros_like(x))[0] == "displacements"
    name, msg = _name_and_message(x, np.tile([0.2, 0.1], (len(x), 1)))
    assert name == "displacements" and "rigid translation" in msg


def test_r_out_beyond_the_particles_names_their_extent_and_the_wall(run):
    x, d = run
    name, msg = _name_and_message(x, d, r_out=35.0, centre=(0.0, 0.0))
    assert name == "r_out" and f"max r {np.hypot(*x.T).max():.4g}" in msg
    # the fitted wall of uniform disks in r <= 27 is the circle through the outermost ones
    c, wall = fitted_wall(x)
    assert np.hypot(*c) < 0.1 and wall == pytest.approx(27.0, abs=0.2)
    assert f"fitted wall ≈ {wall:.4g}" in msg
    check_extent(x, np.ones(len(x), bool), np.zeros(2), 27.4, 0.5)  # within a spacing: accepted


def test_a_centre_off_by_many_spacings_is_warned_about(run):
    x, _ = run
    keep = np.ones(len(x), bool)
    assert centre_warning(x, keep, np.array([0.3, 0.0]), "given", 0.5) is None
    assert "(6, 0)" in centre_warning(x, keep, np.array([6.0, 0.0]), "given", 0.5)
    assert centre_warning(x, keep, np.array([6.0, 0.0]), "fitted", 0.5) is None


def test_coverage_refuses_a_quadrant_but_not_poisson_gaps():
    rng = np.random.default_rng(1)
    theta = rng.uniform(0, np.pi / 2, 400)  # one quadrant
    r = rng.uniform(20, 25, 400)
    with pytest.raises(ParameterError, match="12 adjacent of 16"):
        check_coverage(r, theta, 20, 25, 16, (0.0, 0.0))
    # 2 particles per sector on average: scattered empty sectors pass
    theta = rng.uniform(-np.pi, np.pi, 32)
    check_coverage(rng.uniform(20, 25, 32), theta, 20, 25, 16, (0.0, 0.0))
