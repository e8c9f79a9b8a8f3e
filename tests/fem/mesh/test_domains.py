"""The scene domains: boundary tags through every generator, nodes on the circles, checks."""

import numpy as np
import pytest
from skfem import MeshTri1, MeshTri2

from screening.errors import ParameterError
from screening.fem import mesh
from tests.fem.mesh.cases import check_tags


@pytest.mark.parametrize("generator", ["structured", "gmsh"])
@pytest.mark.parametrize("geometry", [1, 2, 3, 4])
def test_annulus_tags_and_nodes_on_circles(generator, geometry, tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    m = mesh.annulus(2.0, 9.0, 0.8, geometry=geometry, generator=generator)
    expected = {1: MeshTri1, 2: MeshTri2, 3: mesh.MeshTri3, 4: mesh.MeshTri4}
    if generator == "structured":  # curved structured meshes carry their layout
        expected.update({2: mesh.PolarMeshTri2, 3: mesh.PolarMeshTri3,
                         4: mesh.PolarMeshTri4})
    assert type(m) is expected[geometry]
    check_tags(m, 2.0, 9.0)
    # no unused nodes: every vertex belongs to a triangle
    assert np.array_equal(np.unique(m.t), np.arange(m.nvertices))


@pytest.mark.parametrize("geometry", [1, 2, 3])
def test_hole_tags(geometry, tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    m = mesh.disk_with_hole(2.0, 9.0, 3.0, 0.8, geometry=geometry)
    check_tags(m, 2.0, 9.0, centre=(3.0, 0.0))


@pytest.mark.parametrize("kw, name", [
    (dict(h=0.0), "h"), (dict(h=-1.0), "h"), (dict(h=float("nan")), "h"),
    (dict(h=5.0), "h"), (dict(geometry=7), "geometry"), (dict(geometry=0), "geometry"),
    (dict(grading=1.5), "grading"), (dict(r_in=3.0), "r_in"), (dict(r_in=-1.0), "r_in"),
    (dict(generator="tetgen"), "generator"), (dict(grading=0.5), "grading"),
    (dict(h_max=0.0), "h_max"),
])
def test_bad_inputs(kw, name):
    args = dict(r_in=1.0, r_out=3.0, h=0.5)
    args.update(kw)
    with pytest.raises(ParameterError) as e:
        mesh.annulus(**args)
    assert e.value.name == name


def test_hole_must_fit():
    with pytest.raises(ParameterError, match="offset"):
        mesh.disk_with_hole(1.0, 3.0, 2.5, 0.3)
