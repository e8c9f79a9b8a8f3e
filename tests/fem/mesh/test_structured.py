"""The structured log-polar triangle annulus and its declared grid layout."""

import dataclasses

import numpy as np
import pytest
from skfem import MeshTri1

from screening.fem import mesh
from screening.fem.elements import basis


def test_structured_mesh_is_graded():
    m = mesh.annulus(1.0, 50.0, 0.3)
    r = np.hypot(*m.p)
    radii = np.unique(np.round(r, 9))
    ratio = radii[1:] / radii[:-1]
    assert np.allclose(ratio, ratio[0])  # geometric: size proportional to r
    capped = mesh.annulus(1.0, 50.0, 0.3, h_max=2.0)
    rc = np.unique(np.round(np.hypot(*capped.p), 9))
    assert np.max(np.diff(rc)) <= 2.0 + 1e-9


@pytest.mark.parametrize("geometry", [2, 3, 4])
def test_curved_structured_mesh_declares_its_layout(geometry):
    m = mesh.annulus(1.0, 3.0, 0.5, geometry=geometry, h_max=1.0)
    assert isinstance(m, mesh.PolarTriangles)
    lay = m.polar_layout
    assert isinstance(lay, mesh.PolarLayout) and (lay.r_in, lay.r_out) == (1.0, 3.0)
    assert lay.n_g > 0 and lay.n_u > 0  # geometric and uniform layers
    assert m.t.shape[1] == 2 * lay.n_r * lay.n_theta
    # param is (phi, theta) of every vertex: the radius map and the angle give it back
    phi, th = lay.param
    r = np.where(phi <= lay.n_g, lay.r_in * np.exp(np.minimum(phi, lay.n_g) * lay.step),
                 lay.r_c + (phi - lay.n_g) * lay.du)
    corners = m.doflocs[:, :m.nvertices]  # vertex dofs come first
    assert np.allclose(corners, [r * np.cos(th), r * np.sin(th)], rtol=0, atol=1e-12)
    # a field, not an attribute: dataclasses.replace keeps it
    again = dataclasses.replace(m, doflocs=m.doflocs.copy())
    assert type(again) is type(m) and again.polar_layout is lay


def test_straight_structured_mesh_is_plain():
    m = mesh.annulus(1.0, 3.0, 0.5, geometry=1)
    assert type(m) is MeshTri1 and not isinstance(m, mesh.PolarTriangles)


def test_structured_dofs_counts_without_building():
    for order, kw in ((1, {}), (2, dict(aspect=2.0)), (3, dict(h_max=0.2))):
        m = mesh.annulus(1.0, 3.0, 0.4, geometry=order, **kw)
        assert mesh.structured_dofs(1.0, 3.0, 0.4, order, **kw) == 2 * basis(m, order).N
