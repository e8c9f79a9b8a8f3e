"""Meshes: boundary tags through every path, nodes on the circles, cache, loading."""

from pathlib import Path

import numpy as np
import pytest

from screening.fem import solver as fem
from screening.fem import mesh
from screening.errors import ParameterError
from screening.continuum.theory import RadialSolution


def _boundary_nodes(m, name):
    f = m.boundaries[name]
    nodes = [m.facets[:, f].ravel()]
    if not isinstance(m, mesh.MeshTri1) or type(m) is not mesh.MeshTri1:
        nodes.append(m.dofs.facet_dofs[:, f].ravel())
    return np.unique(np.concatenate(nodes))


def _check_tags(m, r_in, r_out, centre=(0.0, 0.0), tol=1e-12):
    assert set(m.boundaries) >= {"inner", "outer"}
    bf = np.sort(m.boundary_facets())
    tagged = np.sort(np.concatenate([m.boundaries["inner"], m.boundaries["outer"]]))
    assert np.array_equal(bf, tagged)  # every boundary facet tagged, exactly once
    x = m.doflocs
    ri = np.hypot(x[0, _boundary_nodes(m, "inner")] - centre[0],
                  x[1, _boundary_nodes(m, "inner")] - centre[1])
    ro = np.hypot(*x[:, _boundary_nodes(m, "outer")])
    assert np.allclose(ri, r_in, rtol=tol, atol=0)
    assert np.allclose(ro, r_out, rtol=tol, atol=0)


@pytest.mark.parametrize("generator", ["structured", "gmsh"])
@pytest.mark.parametrize("geometry", [1, 2, 3, 4])
def test_annulus_tags_and_nodes_on_circles(generator, geometry, tmp_path, monkeypatch):
    monkeypatch.setattr(mesh, "CACHE_DIR", tmp_path)
    m = mesh.annulus(2.0, 9.0, 0.8, geometry=geometry, generator=generator)
    assert type(m) is {1: mesh.MeshTri1, 2: mesh.MeshTri2, 3: mesh.MeshTri3,
                       4: mesh.MeshTri4}[geometry]
    _check_tags(m, 2.0, 9.0)
    # no unused nodes: every vertex belongs to a triangle
    assert np.array_equal(np.unique(m.t), np.arange(m.nvertices))


@pytest.mark.parametrize("geometry", [1, 2, 3])
def test_hole_tags(geometry, tmp_path, monkeypatch):
    monkeypatch.setattr(mesh, "CACHE_DIR", tmp_path)
    m = mesh.disk_with_hole(2.0, 9.0, 3.0, 0.8, geometry=geometry)
    _check_tags(m, 2.0, 9.0, centre=(3.0, 0.0))


def test_structured_mesh_is_graded():
    m = mesh.annulus(1.0, 50.0, 0.3)
    r = np.hypot(*m.p)
    radii = np.unique(np.round(r, 9))
    ratio = radii[1:] / radii[:-1]
    assert np.allclose(ratio, ratio[0])  # geometric: size proportional to r
    capped = mesh.annulus(1.0, 50.0, 0.3, h_max=2.0)
    rc = np.unique(np.round(np.hypot(*capped.p), 9))
    assert np.max(np.diff(rc)) <= 2.0 + 1e-9


def test_gmsh_cache_reused(tmp_path, monkeypatch):
    monkeypatch.setattr(mesh, "CACHE_DIR", tmp_path)
    a = mesh.annulus(2.0, 9.0, 0.7, generator="gmsh")
    files = list(tmp_path.glob("annulus-*.msh"))
    assert len(files) == 1
    stamp = files[0].stat().st_mtime_ns
    b = mesh.annulus(2.0, 9.0, 0.7, generator="gmsh")
    assert files[0].stat().st_mtime_ns == stamp  # read, not rewritten
    assert np.array_equal(a.t, b.t) and np.allclose(a.doflocs, b.doflocs)
    mesh.annulus(2.0, 9.0, 0.6, generator="gmsh")  # other parameters, other file
    assert len(list(tmp_path.glob("annulus-*.msh"))) == 2


def _gmsh_file(path, order):
    import gmsh

    gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    try:
        occ = gmsh.model.occ
        outer = occ.addDisk(0, 0, 0, 4.0, 4.0)
        hole = occ.addDisk(0, 0, 0, 1.0, 1.0)
        occ.cut([(2, outer)], [(2, hole)])
        occ.synchronize()
        inner_c, outer_c = [], []
        for _, tag in gmsh.model.getEntities(1):
            box = gmsh.model.getBoundingBox(1, tag)
            (inner_c if box[3] - box[0] < 2.5 else outer_c).append(tag)
        gmsh.model.addPhysicalGroup(1, inner_c, 11, "inner")
        gmsh.model.addPhysicalGroup(1, outer_c, 12, "outer")
        gmsh.model.addPhysicalGroup(2, [t for _, t in gmsh.model.getEntities(2)], 13, "dom")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.5)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("order", [1, 2])
def test_load_gmsh_file_keeps_boundaries(order, tmp_path):
    # gmsh's own .msh (4.1, physical names); order 2 is the MeshTri2-renumbering trap
    path = tmp_path / f"user{order}.msh"
    _gmsh_file(path, order)
    m = mesh.load(path)
    assert type(m) is (mesh.MeshTri1 if order == 1 else mesh.MeshTri2)
    _check_tags(m, 1.0, 4.0, tol=1e-9)
    # and it solves: P2 on the file's quadratic geometry is as good as re-curving the
    # linear mesh ourselves, and far better than the polygonal geometry
    from screening.continuum.theory import RadialSolution
    ex = fem.axisymmetric_field(RadialSolution(1.0, 4.0, 0.1, 0.0))[0]
    err = fem.solve(m, 2, fem.Material(), fem.radial_load(0.1)).errors(ex)["l2_rel"]
    if order == 2:
        lin = tmp_path / "lin.msh"
        _gmsh_file(lin, 1)
        ours = fem.solve(mesh.load(lin, geometry=2), 2, fem.Material(),
                         fem.radial_load(0.1)).errors(ex)["l2_rel"]
        straight = fem.solve(mesh.load(lin), 2, fem.Material(),
                             fem.radial_load(0.1)).errors(ex)["l2_rel"]
        assert err < 1.3 * ours
        assert err < straight / 4


def test_load_recurves_with_fitted_circles(tmp_path):
    path = tmp_path / "user.msh"
    _gmsh_file(path, 1)
    m = mesh.load(path, geometry=3)
    assert type(m) is mesh.MeshTri3
    _check_tags(m, 1.0, 4.0, tol=1e-9)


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
    s = fem.solve(back, 1, fem.Material(), fem.radial_load(0.1))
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


@pytest.mark.parametrize("kw, name", [
    (dict(h=0.0), "h"), (dict(h=-1.0), "h"), (dict(h=float("nan")), "h"),
    (dict(h=5.0), "h"), (dict(geometry=5), "geometry"), (dict(geometry=0), "geometry"),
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


def test_gmsh_uniform_and_graded_sizes(tmp_path, monkeypatch):
    monkeypatch.setattr(mesh, "CACHE_DIR", tmp_path)

    def edge_lengths(m):
        e = m.p[:, m.facets[1]] - m.p[:, m.facets[0]]
        mid = 0.5 * (m.p[:, m.facets[1]] + m.p[:, m.facets[0]])
        return np.hypot(*e), np.hypot(*mid)

    for grading, lo, hi in ((0.0, 0.7, 1.4), (1.0, 3.0, 6.0)):
        m = mesh.annulus(1.0, 5.0, 0.25, geometry=1, generator="gmsh", grading=grading)
        length, r = edge_lengths(m)
        ratio = np.median(length[r > 4.0]) / np.median(length[r < 1.5])
        assert lo < ratio < hi  # uniform ~1; graded ~ 4.5 / 1.25 = 3.6


def test_gmsh_leaves_a_callers_session_open(tmp_path, monkeypatch):
    import gmsh

    monkeypatch.setattr(mesh, "CACHE_DIR", tmp_path)
    gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.model.add("mine")
        mesh.annulus(1.0, 3.0, 0.5, generator="gmsh", cache=False)
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "mine"
    finally:
        gmsh.finalize()


def test_p3_on_a_quadratic_file_is_conforming(tmp_path):
    # MeshTri2 is built unsorted by scikit-fem; P3 edge dofs then disagree between the
    # two cells of an edge (H1 error stuck near 0.1). Ours is rebuilt sorted.
    from screening.continuum.theory import RadialSolution

    path = tmp_path / "q.msh"
    _gmsh_file(path, 2)
    m = mesh.load(path)
    assert np.all(np.diff(m.t, axis=0) > 0)
    th = RadialSolution(1.0, 4.0, 0.1, 0.0)
    s = fem.solve(m, 3, fem.Material(), fem.radial_load(0.1))
    e = s.errors(*fem.axisymmetric_field(th))
    assert e["h1_rel"] < 1e-2 and e["l2_rel"] < 1e-3


REFERENCE = Path(__file__).resolve().parents[2] / "meshes" / "reference"


@pytest.mark.parametrize("name,r_in,r_out,d0,k2,bound", [
    # P3 on gmsh's graded h = 1 mesh of the paper scene: 3.3e-5 in
    # benchmarks/results/fem.md (same parameters, generated on the fly)
    ("annulus_paper_h1.msh", 5.0, 172.0, 1.25, 0.0, 5e-5),
    ("annulus_unit_h0.25.msh", 1.0, 3.0, 0.2, 2.0, 3e-5),
])
def test_shipped_reference_meshes(name, r_in, r_out, d0, k2, bound):
    m = mesh.load(REFERENCE / name, geometry=3)
    assert set(m.boundaries) >= {"inner", "outer"}
    s = fem.solve(m, 3, fem.Material.from_kappa(k2), fem.radial_load(d0))
    err = s.errors(fem.axisymmetric_field(RadialSolution(r_in, r_out, d0, k2))[0])
    assert 1e-9 < err["l2_rel"] < bound


def test_shipped_hole_mesh_loads():
    m = mesh.load(REFERENCE / "hole_paper_offset40_h2.msh", geometry=2)
    r = np.hypot(m.p[0, m.facets[:, m.boundaries["inner"]]] - 40.0,
                 m.p[1, m.facets[:, m.boundaries["inner"]]])
    assert np.allclose(r, 5.0, atol=1e-9)
