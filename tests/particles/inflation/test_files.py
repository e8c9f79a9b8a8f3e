"""The result files of an inflation and their readers."""

import math

import numpy as np
import pytest

from screening.particles.inflation.files import rigid_rotation


def test_rigid_rotation_recovers_angle():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500, 2)) * 10
    t = 1e-4
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    assert rigid_rotation(x, x @ rot.T) == pytest.approx(t, rel=1e-9)


def test_displacement_with_rotation_removed(tmp_path):
    from screening.particles.inflation.files import displacement
    from screening.provenance import write_npz

    rng = np.random.default_rng(4)
    x = rng.normal(size=(300, 2)) * 5
    t = 2e-3
    d_true = rng.normal(size=(300, 2)) * 1e-3
    # make d_true free of rotation (sum of x cross d = 0): then its Procrustes angle is 0
    # and rotating x + d_true by t exactly must give back d_true exactly
    gen = np.column_stack([-x[:, 1], x[:, 0]])
    d_true -= np.sum(x[:, 0] * d_true[:, 1] - x[:, 1] * d_true[:, 0]) / np.sum(x * x) * gen
    c, s = np.cos(t), np.sin(t)
    x_after = (x + d_true) @ np.array([[c, s], [-s, c]])
    write_npz(tmp_path / "inflation.npz", x_before=x, x_after=x_after)
    _, d = displacement(tmp_path)
    np.testing.assert_allclose(d, d_true, rtol=0, atol=1e-13)
    assert rigid_rotation(x, x_after) == pytest.approx(t, rel=1e-10)
    _, d_raw = displacement(tmp_path, remove_rotation=False)
    assert np.allclose(d_raw, x_after - x)
