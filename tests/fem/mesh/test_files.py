"""Loading mesh files: boundaries, re-curving, unused points, shipped reference meshes."""

from pathlib import Path

import numpy as np
import pytest
from skfem import MeshTri1, MeshTri2

from screening.continuum.material import Material
from screening.continuum.theory import RadialSolution
from screening.errors import ParameterError
from screening.fem import mesh
from screening.fem.loads import axisymmetric_field, radial_load
from screening.fem.solver import solve
from tests.fem.mesh.cases import check_tags, gmsh_file

REFERENCE = Path(__file__).resolve().parents[3] / "meshes" / "reference"


@pytest.mark.parametrize("order", [1, 2])
def test_load_gmsh_file_keeps_boundaries(order, tmp_path):
    # gmsh's own .msh (4.1, physical names); order 2 is the MeshTri2-renumbering trap
    path = tmp_path / f"user{order}.msh"
    gmsh_file(path, order)
    m = mesh.load(path)
    assert type(m) is (MeshTri1 if order == 1 else MeshTri2)
    check_tags(m, 1.0, 4.0, tol=1e-9)
    # and it solves: P2 on the file's quadratic geometry is as good as re-curving the
    # linear mesh ourselves, and far better than the polygonal geometry
    from screening.continuum.theory import RadialSolution
    ex = axisymmetric_field(RadialSolution(1.0, 4.0, 0.1, 0.0))[0]
    err = solve(m, 2, Material(), radial_load(0.1)).errors(ex)["l2_rel"]
    if order == 2:
        lin = tmp_path / "lin.msh"
        gmsh_file(lin, 1)
        ours = solve(mesh.load(lin, geometry=2), 2, Material(),
                     radial_load(0.1)).errors(ex)["l2_rel"]
        straight = solve(mesh.load(lin), 2, Material(),
                         radial_load(0.1)).errors(ex)["l2_rel"]
        assert err < 1.3 * ours
        assert err < straight / 4


def test_load_recurves_with_fitted_circles(tmp_path):
    path = tmp_path / "user.msh"
    gmsh_file(path, 1)
    m = mesh.load(path, geometry=3)
    assert type(m) is mesh.MeshTri3
    check_tags(m, 1.0, 4.0, tol=1e-9)


def test_unused_points_are_dropped(tmp_path):
    import meshio

    m = mesh.annulus(1.0, 3.0, 0.6, geometry=1)
    pts = np.vstack([m.p.T, [[0.0, 0.0], [10.0, 10.0]]])  # two unused nodes
    lines = {k: m.facets[:, v].T for k, v in m.boundaries.items()}
    tags = [np.full(m.t.shape[1], 3), np.full(len(lines["inner"]), 1),
            np.full(len(lines["outer"]), 2)]
    mio = meshio.Mesh(pts, [("triangle", m.t.T), ("line", lines["inner"]),
                            ("line", lines["outer"])],
                      cell_data={"gmsh:physical": tags, "gmsh:geometrical": tags},
                      field_data={"inner": np.array([1, 1]), "outer": np.array([2, 1]),
                                  "domain": np.array([3, 2])})
    path = tmp_path / "u.msh"
    mio.write(path, file_format="gmsh22", binary=False)
    back = mesh.load(path)
    assert back.nvertices == m.nvertices
    s = solve(back, 1, Material(), radial_load(0.1))
    assert np.all(np.isfinite(s.u))


def test_missing_boundary_names(tmp_path):
    import meshio

    m = mesh.annulus(1.0, 3.0, 0.6, geometry=1)
    path = tmp_path / "nobnd.vtu"
    meshio.Mesh(np.vstack([m.p, 0 * m.p[0]]).T, [("triangle", m.t.T)]).write(path)
    with pytest.raises(ParameterError, match="inner"):
        mesh.load(path)
    with pytest.raises(ParameterError, match="not found"):
        mesh.load(tmp_path / "nope.msh")


def test_p3_on_a_quadratic_file_is_conforming(tmp_path):
    # MeshTri2 is built unsorted by scikit-fem; P3 edge dofs then disagree between the
    # two cells of an edge (H1 error stuck near 0.1). Ours is rebuilt sorted.
    from screening.continuum.theory import RadialSolution

    path = tmp_path / "q.msh"
    gmsh_file(path, 2)
    m = mesh.load(path)
    assert np.all(np.diff(m.t, axis=0) > 0)
    th = RadialSolution(1.0, 4.0, 0.1, 0.0)
    s = solve(m, 3, Material(), radial_load(0.1))
    e = s.errors(*axisymmetric_field(th))
    assert e["h1_rel"] < 1e-2 and e["l2_rel"] < 1e-3


@pytest.mark.parametrize("name,r_in,r_out,d0,k2,bound", [
    # P3 on gmsh's graded h = 1 mesh of the paper scene: 3.3e-5 in
    # benchmarks/results/fem.md (same parameters, generated on the fly)
    ("annulus_paper_h1.msh", 5.0, 172.0, 1.25, 0.0, 5e-5),
    ("annulus_unit_h0.25.msh", 1.0, 3.0, 0.2, 2.0, 3e-5),
])
def test_shipped_reference_meshes(name, r_in, r_out, d0, k2, bound):
    m = mesh.load(REFERENCE / name, geometry=3)
    assert set(m.boundaries) >= {"inner", "outer"}
    s = solve(m, 3, Material.from_kappa(k2), radial_load(d0))
    err = s.errors(axisymmetric_field(RadialSolution(r_in, r_out, d0, k2))[0])
    assert 1e-9 < err["l2_rel"] < bound


def test_shipped_hole_mesh_loads():
    m = mesh.load(REFERENCE / "hole_paper_offset40_h2.msh", geometry=2)
    r = np.hypot(m.p[0, m.facets[:, m.boundaries["inner"]]] - 40.0,
                 m.p[1, m.facets[:, m.boundaries["inner"]]])
    assert np.allclose(r, 5.0, atol=1e-9)


def test_shipped_mesh_at_p6_blends_with_fitted_circles():
    # a user's linear file at geometry 6 (fitted circles, exact blending): P6 far
    # better than P3 on it, and than P6 with only the edge nodes on the circles
    from screening.fem.mesh.files import _fit_circle
    from screening.fem.mesh.triangles import curve

    m = mesh.load(REFERENCE / "annulus_unit_h0.25.msh", geometry=6)
    assert type(m) is mesh.MeshTri6
    ex = axisymmetric_field(RadialSolution(1.0, 3.0, 0.2, 2.0))[0]
    mat, f = Material.from_kappa(2.0), radial_load(0.2)
    e6 = solve(m, 6, mat, f).errors(ex)["l2_rel"]
    e3 = solve(mesh.load(REFERENCE / "annulus_unit_h0.25.msh", geometry=3), 3, mat,
               f).errors(ex)["l2_rel"]
    flat = mesh.load(REFERENCE / "annulus_unit_h0.25.msh", geometry=1)
    circles = {n: _fit_circle(flat.p[:, np.unique(flat.facets[:, b])], n)
               for n, b in flat.boundaries.items()}
    edges = solve(curve(flat, circles, 6, "edges"), 6, mat, f).errors(ex)["l2_rel"]
    assert e6 < e3 / 100 and e6 < edges / 30, (e6, e3, edges)
