"""Point location and probe matrices on straight, curved and polar meshes."""

import math

import numpy as np
import pytest

from screening.fem import mesh
from screening.fem.elements import basis
from screening.fem.locator import PointLocator

R_IN, R_OUT = 1.0, 3.0


# the straight mesh is a polygon: its outer chords (13 around) cut the circle
# down to R_OUT cos(pi / 13) = 2.91
R_POLYGON = 2.9


def _meshes():
    """(name, mesh, order, outer radius of its domain) over every location path: the
    general search on straight and curved gmsh meshes, the arithmetic ones on the
    structured polar grids."""
    return [
        ("straight", mesh.annulus(R_IN, R_OUT, 0.5, geometry=1), 2, R_POLYGON),
        ("gmsh-p3", mesh.annulus(R_IN, R_OUT, 0.5, geometry=3, generator="gmsh",
                                 cache=False), 3, R_OUT),
        ("polar-p2", mesh.annulus(R_IN, R_OUT, 0.5, geometry=2, h_max=1.0), 2, R_OUT),
        ("polar-p3", mesh.annulus(R_IN, R_OUT, 0.5, geometry=3), 3, R_OUT),
        ("quads", mesh.polar_quads(R_IN, R_OUT, 7, 0.5, h_max=1.0), 4, R_OUT),
    ]


@pytest.fixture(scope="module")
def meshes():
    return _meshes()


def _ring(n, r_lo, r_hi, seed):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_lo**2, r_hi**2, n))
    t = rng.uniform(0, 2 * np.pi, n)
    return np.vstack([r * np.cos(t), r * np.sin(t)])


def _mapped(b, cells, X):
    """Physical points of reference coordinates ``X`` (2, n, 1) in ``cells``."""
    return b.mapping.F(X, tind=cells)[:, :, 0]


def test_reference_coordinates_map_back(meshes):
    for name, m, order, r_out in meshes:
        x = _ring(3000, R_IN, r_out, seed=0)
        b = basis(m, order)
        cells, X = PointLocator(m, b).locate(x)
        assert np.all(cells >= 0), name
        assert np.abs(_mapped(b, cells, X) - x).max() < 1e-10, name
        # a reference point inside the reference cell, up to the boundary slack
        assert X.min() > -1e-3 and X.max() < 1 + 1e-3, name


def test_probe_reproduces_fields_of_the_space_exactly(meshes):
    for name, m, order, r_out in meshes:
        x = _ring(2000, R_IN, r_out, seed=1)
        b = basis(m, order)
        xd = b.doflocs
        if name == "quads":
            # Q_p on the exact polar map: polynomials of degree <= p in ln r are in
            # the space on the geometric layers (r = A e^{s xi}); all layers below r_c
            rc = m.polar_layout.r_c
            x = x[:, np.hypot(*x) < rc]

            def f(y):
                return np.log(np.hypot(y[0], y[1])) ** order

            def grad(y):
                r2 = y[0] ** 2 + y[1] ** 2
                g = order * np.log(np.sqrt(r2)) ** (order - 1) / r2
                return g * y[0], g * y[1]
        elif name == "straight":
            # straight cells: every polynomial of degree <= order is in the space
            def f(y):
                return 1.0 + y[0] ** 2 - 0.5 * y[0] * y[1] + 0.25 * y[1] ** 2

            def grad(y):
                return 2 * y[0] - 0.5 * y[1], -0.5 * y[0] + 0.5 * y[1]
        else:
            # isoparametric cells: the affine fields
            def f(y):
                return 0.3 - 0.7 * y[0] + 1.1 * y[1]

            def grad(y):
                return -0.7 + 0 * y[0], 1.1 + 0 * y[1]
        P, Px, Py = PointLocator(m, b).probe(x)
        u = f(xd)
        gx, gy = grad(x)
        assert np.abs(P @ u - f(x)).max() < 1e-10, name
        assert np.abs(Px @ u - gx).max() < 1e-8, name
        assert np.abs(Py @ u - gy).max() < 1e-8, name
        # and the rows are the partition of unity, in the mesh's own dofs
        assert np.allclose(P @ np.ones(b.N), 1.0, atol=1e-12), name


def test_probe_is_not_a_copy_of_the_interpolant():
    # a field outside the space is only approximated: the exactness above is not
    # a tautology of the evaluation
    m = mesh.annulus(R_IN, R_OUT, 0.5, geometry=1)
    b = basis(m, 2)
    x = _ring(500, R_IN, R_POLYGON, seed=2)
    P, _, _ = PointLocator(m, b).probe(x)
    err = np.abs(P @ (b.doflocs[0] ** 4) - x[0] ** 4).max()
    assert 1e-3 < err < 0.1 * np.abs(x[0] ** 4).max()


def test_points_outside_are_reported(meshes):
    t = np.linspace(0, 2 * np.pi, 17)
    far = np.hstack([np.vstack([r * np.cos(t), r * np.sin(t)])
                     for r in (0.0, 0.5 * R_IN, 0.97 * R_IN, 1.05 * R_OUT, 10 * R_OUT)])
    for name, m, order, r_out in meshes:
        x = np.hstack([far, _ring(50, R_IN, r_out, seed=3)])
        loc = PointLocator(m, basis(m, order))
        cells, _ = loc.locate(x)
        assert np.all(cells[:far.shape[1]] == -1), name
        assert np.all(cells[far.shape[1]:] >= 0), name
        P, Px, _ = loc.probe(x)
        v = P @ np.ones(basis(m, order).N)
        assert np.all(np.isnan(v[:far.shape[1]])) and np.all(np.isfinite(v[far.shape[1]:]))
        assert np.all(np.isnan((Px @ np.ones(basis(m, order).N))[:far.shape[1]]))


def test_points_in_the_hole_of_a_disk_are_outside():
    m = mesh.disk_with_hole(R_IN, R_OUT, 0.8, 0.4, geometry=2, cache=False)
    b = basis(m, 2)
    hole = np.vstack([0.8 + 0.9 * R_IN * np.cos(np.arange(12)), 0.9 * R_IN * np.sin(np.arange(12))])
    near = np.vstack([0.8 + 1.1 * R_IN * np.cos(np.arange(12)), 1.1 * R_IN * np.sin(np.arange(12))])
    cells, X = PointLocator(m, b).locate(np.hstack([hole, near]))
    assert np.all(cells[:12] == -1) and np.all(cells[12:] >= 0)
    assert np.abs(_mapped(b, cells[12:], X[:, 12:]) - near).max() < 1e-10


def _boundary_mid_angles(m, name, centre=(0.0, 0.0)):
    """Angles of the midpoints of the straight boundary edges ``name`` and the
    chord's half-angle."""
    f = m.boundaries[name]
    a, c = m.p[:, m.facets[0, f]], m.p[:, m.facets[1, f]]
    ta = np.arctan2(a[1] - centre[1], a[0] - centre[0])
    dt = np.angle(np.exp(1j * (np.arctan2(c[1] - centre[1], c[0] - centre[0]) - ta)))
    return ta + dt / 2, np.abs(dt) / 2


@pytest.mark.parametrize("generator", ["gmsh", "structured"])
def test_points_between_chord_and_circle_are_found(generator):
    # the straight corner triangulation misses the sliver between a boundary chord
    # and its arc; the curved cells cover it, and so must the search
    m = mesh.annulus(R_IN, R_OUT, 0.5, geometry=3, generator=generator, cache=False)
    b = basis(m, 3)
    mid, half = _boundary_mid_angles(m, "outer")
    chord = R_OUT * np.cos(half)
    r = chord + np.array([0.25, 0.5, 0.9, 1.0 - 1e-9])[:, None] * (R_OUT - chord)
    x = np.vstack([(r * np.cos(mid)).ravel(), (r * np.sin(mid)).ravel()])
    import matplotlib.tri as mtri

    tri = mtri.Triangulation(m.p[0], m.p[1], m.t.T)
    assert np.all(tri.get_trifinder()(x[0], x[1]) == -1)  # really outside the chords
    cells, X = PointLocator(m, b).locate(x)
    assert np.all(cells >= 0)
    assert np.abs(_mapped(b, cells, X) - x).max() < 1e-10
    # the inner circle: its chords cut into the hole; points there are not in the
    # domain although a straight triangle holds them
    mid, half = _boundary_mid_angles(m, "inner")
    rin = 0.5 * (R_IN * np.cos(half) + R_IN)
    y = np.vstack([rin * np.cos(mid), rin * np.sin(mid)])
    assert np.all(tri.get_trifinder()(y[0], y[1]) >= 0)
    assert np.all(PointLocator(m, b).locate(y)[0] == -1)


def test_bad_point_shapes():
    m = mesh.annulus(R_IN, R_OUT, 0.5, geometry=1)
    from screening.errors import ParameterError

    with pytest.raises(ParameterError, match="x"):
        PointLocator(m, basis(m, 1)).probe(np.zeros((3, 4)))
    assert math.isnan((PointLocator(m, basis(m, 1)).probe([[0.0], [0.0]])[0]
                       @ np.ones(basis(m, 1).N))[0])
