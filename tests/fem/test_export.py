"""Export for ParaView: .vtu and .xdmf of triangles and Q_p quadrilaterals."""

import math

import numpy as np
import pytest

from screening.errors import ParameterError
from tests.fem.cases import R_IN, solve_annulus, solve_quads


def test_export_vtu_and_xdmf(tmp_path):
    import meshio

    s, _, _ = solve_annulus(2 * math.pi / 12, 3)
    for name in ("f.vtu", "f.xdmf"):
        path = s.export(tmp_path / name)
        back = meshio.read(path)
        assert back.point_data["d"].shape[1] == 3
        assert np.isfinite(back.point_data["d"]).all()
        r = np.hypot(back.points[:, 0], back.points[:, 1])
        assert r.min() == pytest.approx(R_IN, rel=1e-9)
    with pytest.raises(ParameterError, match="path"):
        s.export(tmp_path / "f.txt")


def test_quad_export(tmp_path):
    import meshio

    s, _, _ = solve_quads(3, 4, 0.8)
    out = meshio.read(s.export(tmp_path / "f.vtu"))
    assert out.cells[0].type == "quad" and len(out.cells[0].data) == 9 * s.mesh.t.shape[1]
    assert np.isfinite(out.point_data["d"]).all()
