"""gmsh generation: the size field, and a caller's gmsh session left open."""

import numpy as np

from screening.fem import mesh


def test_gmsh_uniform_and_graded_sizes(tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))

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

    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    gmsh.initialize(["", "-v", "0"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.model.add("mine")
        mesh.annulus(1.0, 3.0, 0.5, generator="gmsh", cache=False)
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "mine"
    finally:
        gmsh.finalize()
