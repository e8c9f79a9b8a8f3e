"""The FEM example runs and its FE field meets the issue-3 accuracy."""

import importlib.util
from pathlib import Path


def _load(name):
    path = Path(__file__).resolve().parents[2] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fem_annulus_example(capsys):
    err = _load("fem_annulus").main()
    assert 0 < err <= 1e-6
    out = capsys.readouterr().out
    assert "dipole ratio" in out


def test_graded_radial_example(capsys):
    err, fe = _load("graded_radial").main()
    assert err < 1e-10  # radial model against the exact power-law solution
    assert fe.error_estimate <= 1e-6 and fe.info["generator"] == "polar-quads"
    out = capsys.readouterr().out
    assert "exact power-law" in out


def test_fem_offcentre_example(capsys):
    res, diff = _load("fem_offcentre").main()
    assert res.tol_met and res.info["generator"] == "eccentric-quads" and res.info["graded"]
    # the P3 field at tol 1e-5 differs from the (100x more accurate) Möbius one by
    # about its own error: an independent discretisation on an unstructured mesh
    assert diff < 2e-5, diff
    assert "uniform" in capsys.readouterr().out


def test_fem_triangles_example(capsys):
    errs = _load("fem_triangles").main()
    blended = [errs[p][0] for p in (2, 3, 4, 5, 6)]
    # ~10x per order with the exact blending (measured 3.7e-3 ... 5.0e-7)
    assert all(b < a / 5 for a, b in zip(blended, blended[1:])), blended
    assert blended[-1] < 2e-6 and errs[6][1] > 20 * blended[-1], errs
    assert "edge nodes only" in capsys.readouterr().out
