"""Angular profiles (screening.analysis.coarse): statistics, the rigid rotation, bad input."""

import numpy as np
import pytest

from screening.analysis import coarse
from screening.errors import ParameterError


def random_annulus(n, r_in=5.0, r_out=40.0, seed=0):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    th = rng.uniform(-np.pi, np.pi, n)
    return np.column_stack([r * np.cos(th), r * np.sin(th)])


def affine(x):
    A = np.array([[0.01, -0.02], [0.03, 0.005]])
    return x @ A.T + np.array([0.3, -0.1])


def smooth(x):
    r = np.hypot(x[:, 0], x[:, 1])
    g = np.sin(r / 6.0)
    return np.column_stack([g * x[:, 0] / r, g * x[:, 1] / r])


def test_angular_profile_stats():
    rng = np.random.default_rng(0)
    x = random_annulus(50000, seed=2)
    r = np.hypot(x[:, 0], x[:, 1])
    d_r = 1.0 / r + 0.1 * rng.standard_normal(len(r))
    d_t = 0.02 + 0.1 * rng.standard_normal(len(r))
    th = np.arctan2(x[:, 1], x[:, 0])
    d = np.column_stack([d_r * np.cos(th) - d_t * np.sin(th), d_r * np.sin(th) + d_t * np.cos(th)])
    p = coarse.angular_profile(x, d, 5.0, 40.0, bins=20)
    assert p.count.sum() == len(r)
    inv_r_mean = np.array([np.mean(1 / r[(r >= a) & (r < b)]) for a, b in
                           zip(p.edges[:-1], p.edges[1:])])
    z = (p.d_r - inv_r_mean) / p.d_r_err
    assert np.sqrt(np.mean(z**2)) < 1.6  # the standard errors are honest
    assert np.all(np.abs(p.d_theta - 0.02) < 5 * p.d_theta_err)
    np.testing.assert_allclose(p.d_r_err, 0.1 / np.sqrt(p.count), rtol=0.15)


def test_remove_rigid_rotation_is_exact():
    x = random_annulus(1000)
    phi = 0.01
    c, s = np.cos(phi), np.sin(phi)
    xa = x + affine(x) * 0 + 0.05 * x / np.hypot(x[:, :1], x[:, 1:])
    rot = np.column_stack([c * xa[:, 0] - s * xa[:, 1], s * xa[:, 0] + c * xa[:, 1]])
    d, angle = coarse.remove_rigid_rotation(x, rot)
    assert angle == pytest.approx(phi, abs=1e-12)
    np.testing.assert_allclose(d, xa - x, atol=1e-12)


def test_bad_inputs():
    x = random_annulus(100)
    with pytest.raises(ParameterError, match="x"):
        coarse.polar(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="bins"):
        coarse.angular_profile(x, x, 5.0, 40.0, bins=1)
    with pytest.raises(ParameterError, match="r_in"):
        coarse.bin_edges(40.0, 5.0, bins=4)
    with pytest.raises(ParameterError, match="r_out"):
        coarse.bin_edges(5.0, np.inf, bins=4)  # infinite edges, not a silent nan profile


def test_points_checks_shape_rows_and_finiteness():
    x = np.zeros((4, 2), int)
    assert coarse.points("x", x, 4).dtype == float
    with pytest.raises(ParameterError, match="N = 5 rows"):
        coarse.points("d", x, 5)
    with pytest.raises(ParameterError, match="finite"):
        coarse.points("d", np.full((2, 2), np.nan))
