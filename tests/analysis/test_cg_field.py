"""Coarse-grained fields on a mesh (screening.analysis.cg_field): affine exactness, mean
conservation, convergence, bad input."""

import numpy as np
import pytest

from screening.analysis import cg_field
from screening.errors import ParameterError
from screening.fem.mesh import annulus
from tests.analysis.test_coarse import affine, random_annulus, smooth


@pytest.fixture(scope="module")
def mesh():
    return annulus(5.0, 40.0, h=1.5, geometry=2, h_max=3.0)


@pytest.mark.parametrize("method", ["kernel", "projection"])
def test_affine_displacement_reproduced_exactly(mesh, method):
    x = random_annulus(12000)
    field, _ = cg_field.onto_mesh(x, affine(x), mesh, order=2, method=method, width=2.0)
    probe = random_annulus(500, 8.0, 36.0, seed=1)  # the interior
    np.testing.assert_allclose(field(probe.T).T, affine(probe), atol=1e-9)


@pytest.mark.parametrize("method", ["kernel", "projection"])
def test_mean_displacement_conserved(mesh, method):
    rng = np.random.default_rng(3)
    x = random_annulus(12000, seed=3)
    d = smooth(x) + 0.3 * rng.standard_normal(x.shape)
    field, _ = cg_field.onto_mesh(x, d, mesh, order=2, method=method, width=2.0)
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
        field, _ = cg_field.onto_mesh(x, d, mesh, order=2, method=method, width=w)
        errors.append(np.sqrt(np.mean(np.sum((field(probe.T).T - smooth(probe)) ** 2, 1))))
    assert errors[2] < errors[1] < errors[0]
    assert errors[2] < 0.6 * errors[0]


def test_bad_inputs(mesh):
    x = random_annulus(100)
    with pytest.raises(ParameterError, match="method"):
        cg_field.onto_mesh(x, x, mesh, method="voronoi")
    with pytest.raises(ParameterError, match="width"):
        cg_field.kernel_average(x, x, x, 0.0)
    with pytest.raises(ParameterError, match="width"):
        cg_field.kernel_average(x, x, x, 1e-3)  # too few neighbours for an affine fit


def test_projection_with_a_given_weight_and_a_bad_one(mesh):
    """A fixed smoothing weight reproduces an affine field too; a negative one is refused."""
    x = random_annulus(12000)
    field, info = cg_field.onto_mesh(x, affine(x), mesh, order=2, method="projection",
                                     smoothing=1e-3)
    assert info.method == "projection" and info.alpha > 0 and info.width is None
    assert list(info.to_dict()) == ["method", "alpha", "dofs"] and info.dofs == 2 * field.basis.N
    probe = random_annulus(500, 8.0, 36.0, seed=1)  # the interior
    np.testing.assert_allclose(field(probe.T).T, affine(probe), atol=1e-9)
    with pytest.raises(ParameterError, match="smoothing"):
        cg_field.onto_mesh(x, affine(x), mesh, method="projection", smoothing=-1.0)
