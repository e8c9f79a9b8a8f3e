"""Coarse-graining: affine exactness, mean conservation, convergence, profiles."""

import numpy as np
import pytest

from screening.analysis import coarse
from screening.errors import ParameterError
from screening.fem.mesh import annulus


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


@pytest.fixture(scope="module")
def mesh():
    return annulus(5.0, 40.0, h=1.5, geometry=2, h_max=3.0)


@pytest.mark.parametrize("method", ["kernel", "projection"])
def test_affine_displacement_reproduced_exactly(mesh, method):
    x = random_annulus(12000)
    field, _ = coarse.onto_mesh(x, affine(x), mesh, order=2, method=method, width=2.0)
    probe = random_annulus(500, 8.0, 36.0, seed=1)  # the interior
    np.testing.assert_allclose(field(probe.T).T, affine(probe), atol=1e-9)


@pytest.mark.parametrize("method", ["kernel", "projection"])
def test_mean_displacement_conserved(mesh, method):
    rng = np.random.default_rng(3)
    x = random_annulus(12000, seed=3)
    d = smooth(x) + 0.3 * rng.standard_normal(x.shape)
    field, _ = coarse.onto_mesh(x, d, mesh, order=2, method=method, width=2.0)
    np.testing.assert_allclose(field(x.T).T.mean(axis=0), d.mean(axis=0), atol=1e-10)


@pytest.mark.parametrize("method", ["kernel", "projection"])
def test_converges_to_smooth_field_as_density_grows(mesh, method):
    errors = []
    probe = random_annulus(2000, 7.0, 38.0, seed=7)
    for n in (3000, 12000, 48000):
        x = random_annulus(n, seed=n)
        rng = np.random.default_rng(n)
        d = smooth(x) + 0.2 * rng.standard_normal(x.shape)
        # Kernel width shrinking with density (bias ~ w², variance ~ 1/(n w²)).
        w = 3.0 * (3000 / n) ** (1 / 6)
        field, _ = coarse.onto_mesh(x, d, mesh, order=2, method=method, width=w)
        errors.append(np.sqrt(np.mean(np.sum((field(probe.T).T - smooth(probe)) ** 2, 1))))
    assert errors[2] < errors[1] < errors[0]
    assert errors[2] < 0.6 * errors[0]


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


def test_bad_inputs(mesh):
    x = random_annulus(100)
    with pytest.raises(ParameterError, match="method"):
        coarse.onto_mesh(x, x, mesh, method="voronoi")
    with pytest.raises(ParameterError, match="width"):
        coarse.kernel_average(x, x, x, 0.0)
    with pytest.raises(ParameterError, match="width"):
        coarse.kernel_average(x, x, x, 1e-3)  # too few neighbours for an affine fit
    with pytest.raises(ParameterError, match="x"):
        coarse.polar(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="bins"):
        coarse.angular_profile(x, x, 5.0, 40.0, bins=1)
    with pytest.raises(ParameterError, match="r_in"):
        coarse.bin_edges(40.0, 5.0, bins=4)
    with pytest.raises(ParameterError, match="r_out"):
        coarse.bin_edges(5.0, np.inf, bins=4)  # infinite edges, not a silent nan profile
