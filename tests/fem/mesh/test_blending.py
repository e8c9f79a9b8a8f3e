"""Exact blending of the circles into boundary triangles: nodes where the map puts
them, and P_p on geometry p converging at h^(p+1) where the edge-only curving does
not (concentric annulus against the closed form; off centre against the Möbius
reference)."""

import numpy as np
import pytest

from screening.continuum.material import Material
from screening.continuum.theory import RadialSolution
from screening.errors import ParameterError
from screening.fem import mesh
from screening.fem.loads import axisymmetric_field, radial_load
from screening.fem.mesh.triangles import curve
from screening.fem.solver import solve

R_IN, R_OUT, D0, K2 = 1.0, 3.0, 0.2, 2.0
CIRCLES = {"inner": ((0.0, 0.0), R_IN), "outer": ((0.0, 0.0), R_OUT)}
HS = (0.4, 0.28, 0.2, 0.14)


def _slope(hs, errs):
    return np.polyfit(np.log(hs), np.log(errs), 1)[0]


def test_nodes_on_circles_straight_inside(tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    c = (3.0, 0.0)
    m1 = mesh.disk_with_hole(2.0, 9.0, c[0], 0.8, geometry=1)
    m = curve(m1, {"inner": (c, 2.0), "outer": ((0.0, 0.0), 9.0)}, 6)
    x = m.doflocs
    for name, (cc, r) in (("inner", (c, 2.0)), ("outer", ((0.0, 0.0), 9.0))):
        f = m.boundaries[name]
        nodes = np.unique(np.concatenate([m.facets[:, f].ravel(), m.dofs.facet_dofs[:, f].ravel()]))
        np.testing.assert_allclose(np.hypot(x[0, nodes] - cc[0], x[1, nodes] - cc[1]), r,
                                   rtol=1e-13)
    # nodes of interior edges are on the chord between the edge's vertices
    inner_f = np.nonzero(m.f2t[1] >= 0)[0]
    a, b = m.p[:, m.facets[0, inner_f]], m.p[:, m.facets[1, inner_f]]
    for row in m.dofs.facet_dofs[:, inner_f]:
        cross = (b - a)[0] * (x[1, row] - a[1]) - (b - a)[1] * (x[0, row] - a[0])
        assert np.abs(cross).max() < 1e-12 * 81
    # a cell without a boundary edge keeps its straight (affine) nodes
    bnd = np.zeros(m.facets.shape[1], bool)
    bnd[np.concatenate(list(m.boundaries.values()))] = True
    free = np.nonzero(~bnd[m.t2f].any(axis=0))[0]
    X = m.elem.doflocs.T
    lam = np.vstack([1 - X[0] - X[1], X[0], X[1]])
    aff = np.einsum("dkc,kn->dnc", m.p[:, m.t[:, free]], lam)
    np.testing.assert_allclose(x[:, m.dofs.element_dofs[:, free]], aff, atol=1e-12)


def test_bad_curving():
    m1 = mesh.annulus(R_IN, R_OUT, 0.5, geometry=1)
    with pytest.raises(ParameterError, match="curving"):
        curve(m1, CIRCLES, 3, curving="nodes")
    with pytest.raises(ParameterError, match="geometry"):
        curve(m1, CIRCLES, 7)


def _annulus_errors(p, curving, hs=HS):
    mat = Material.from_kappa(K2)
    ex, _ = axisymmetric_field(RadialSolution(R_IN, R_OUT, D0, K2), "radial")
    out = []
    for h in hs:
        m = curve(mesh.annulus(R_IN, R_OUT, h, geometry=1, generator="gmsh"), CIRCLES, p,
                  curving)
        out.append(solve(m, p, mat, radial_load(D0)).errors(ex)["l2_rel"])
    return out


@pytest.mark.parametrize("p", [2, 3, 4, 5, 6])
def test_rate_p_plus_1_on_gmsh_annulus(p):
    # graded gmsh meshes (not nested: the fit over four sizes); measured slopes
    # 2.9, 3.9, 4.6, 5.8, 6.6 for p = 2..6, the finest pairs closer to p + 1
    assert _slope(HS, _annulus_errors(p, "blend")) > p + 0.4


def test_edge_only_curving_loses_the_rate():
    # the curving before issue 29 (interior nodes of boundary triangles left straight):
    # measured slope 3.1 for P5, against 5.8 blended, and 30x the error at h = 0.14
    edges, blend = _annulus_errors(5, "edges"), _annulus_errors(5, "blend")
    assert _slope(HS, edges) < 4.0
    assert edges[-1] > 10 * blend[-1]


@pytest.mark.slow
def test_rate_off_centre_against_the_mobius_reference(tmp_path, monkeypatch):
    # off centre, no closed form: the Möbius Q10 reference (exact geometry); uniform
    # gmsh meshes; measured slopes 2.7, 3.6, 4.5, 5.4, 6.1 (p = 2..6), the edge-only
    # curving 3.2 at p = 4 and ~3.2 on the last pairs at p = 5, 6
    from benchmarks.perf.bench_fem_offcentre import reference
    from screening.scene.observed import difference
    from screening.scene.scene import Scene

    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    sc = Scene(d0=1.0, r_in=2.0, r_out=10.0, offset=3.0, kappa2=0.04)
    ref = reference(sc)
    circles = {"inner": ((sc.offset, 0.0), sc.r_in), "outer": ((0.0, 0.0), sc.r_out)}
    hs = (1.2, 0.85, 0.6, 0.42)

    def errors(p, curving):
        out = []
        for h in hs:
            m1 = mesh.disk_with_hole(sc.r_in, sc.r_out, sc.offset, h, geometry=1,
                                     grading=0.0)
            s = solve(curve(m1, circles, p, curving), p, sc.material, sc.load_function())
            out.append(difference(ref, s).l2)
        return out

    # pre-asymptotic on these four sizes (uniform meshes): at least p, p + 1 - 0.9
    blend = {p: errors(p, "blend") for p in (2, 3, 4, 5, 6)}
    for p, e in blend.items():
        assert _slope(hs, e) > p, p
    # edge-only P5: a pre-asymptotic first step (6.5), then 3.3 and 3.2 (slope over the
    # last three sizes), and 200x the blended error at the finest
    edges = errors(5, "edges")
    assert _slope(hs[1:], edges[1:]) < 4.0
    assert edges[-1] > 30 * blend[5][-1]
