"""Scenes, the model choice, the error estimates, and the ``screening solve`` CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest

from screening.continuum.material import Material
from screening.fem import loads as fem
from screening.cli.main import main
from screening.errors import ParameterError, ResonanceError
from screening.scene.scene import Scene
from screening.scene.solve import solve
from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution

REF = dict(r_in=5.0, r_out=172.0, d0=1.25)


def test_auto_picks_closed_form_for_homogeneous_axisymmetric():
    res = solve(Scene(**REF, kappa2=0.023**2))
    assert res.model == "closed-form"
    assert res.error_estimate < 1e-12 and res.tol_met
    r = np.array([5.0, 20.0, 100.0])
    # against the independent spectral solve of the ODE
    rad = solve(Scene(**REF, kappa2=0.023**2), model="radial")
    assert rad.model == "radial" and rad.error_estimate < 1e-10
    assert np.allclose(res.profile(r), rad.profile(r), rtol=0, atol=1e-11)
    # next to a resonance the bound grows with the amplification
    k1 = resonances(5.0, 172.0, 1)[0]
    near = solve(Scene(**REF, kappa2=(1.01 * k1) ** 2))
    assert near.error_estimate > 10 * solve(Scene(**REF)).error_estimate
    # a tol below the rounding bound is refused, not reported as met
    with pytest.raises(ParameterError, match="tol"):
        solve(Scene(**REF, kappa2=(1.0001 * k1) ** 2, tol=1e-13))


def test_auto_picks_radial_for_graded_axisymmetric():
    mat = Material(lam=lambda r: (r / 5.0) ** -0.5, mu=lambda r: (r / 5.0) ** -0.5)
    sc = Scene(**REF, material=mat)
    assert sc.graded and sc.kappa2 is None
    res = solve(sc)
    assert res.model == "radial" and res.error_estimate < 1e-10
    with pytest.raises(ParameterError, match="model"):
        solve(sc, model="closed-form")
    with pytest.raises(ParameterError, match="closed form"):
        sc.closed_form()


def test_auto_picks_fem2d_for_hole_and_callable_load():
    sc = Scene(2.0, 8.0, 0.1, offset=1.5, tol=1e-3)
    assert not sc.axisymmetric
    res = solve(sc)
    assert res.model == "fem2d" and "Richardson" in res.error_kind
    with pytest.raises(ParameterError, match="model"):
        solve(sc, model="radial")
    shear = Scene(2.0, 8.0, 0.1, load=lambda x: np.vstack([0 * x[0] + 0.1, 0 * x[1]]),
                  tol=1e-3)
    assert solve(shear).model == "fem2d"


@pytest.mark.parametrize("kappa2", [0.0, 0.023**2])
def test_fem2d_meets_tol_on_reference_scene(kappa2):
    # issue 3 target: 1e-6 (its time is measured in benchmarks/)
    res = solve(Scene(**REF, kappa2=kappa2), model="fem2d", tol=1e-6)
    assert res.model == "fem2d" and res.dofs > 1000
    assert res.error_estimate <= 1e-6
    # the estimate is the true error: recompute it independently from theory
    th = RadialSolution(5.0, 172.0, 1.25, kappa2)
    true = res.field.errors(fem.axisymmetric_field(th)[0])["l2_rel"]
    # the check is the true error (values on a p+3-point Gauss rule), times 1.02
    assert true <= res.error_estimate <= 1.05 * true
    assert set(res.time_s) >= {"mesh", "assemble", "solve", "total"}
    assert res.info["generator"] == "polar-quads" and 4 <= res.info["order"] <= 10


def test_fem2d_order_given_uses_triangles():
    # order/h select the Lagrange triangles (P1-P4) and their own check
    res = solve(Scene(**REF, kappa2=0.023**2), model="fem2d", tol=1e-5, order=4)
    assert res.info["order"] == 4 and res.info["generator"] == "structured-polar"
    th = RadialSolution(5.0, 172.0, 1.25, 0.023**2)
    true = res.field.errors(fem.axisymmetric_field(th)[0])["l2_rel"]
    assert true <= res.error_estimate <= 1e-5


def test_radial_and_fem2d_agree_rotation():
    sc = Scene(**REF, kappa2=0.023**2, load="rotation", tol=1e-5)
    a, b = solve(sc), solve(sc, model="fem2d")
    r = np.array([6.0, 30.0, 120.0])
    assert np.allclose(a.profile(r), b.profile(r), atol=1e-4)
    th = RadialSolution(5.0, 172.0, 1.25, sc.kappa_t2, load="rotation")
    assert np.allclose(a.profile(r), th.displacement(r), atol=1e-11)


def test_hole_converges_to_fine_reference():
    sc = Scene(2.0, 8.0, 0.1, kappa2=0.05, offset=1.5)
    fine = solve(sc, h=0.2)
    errs, hs = [], [0.8, 0.5]
    x = np.vstack([np.linspace(-7.5, 7.5, 41), np.full(41, 0.7)])
    x = x[:, np.hypot(x[0] - 1.5, x[1]) > 2.05]
    for h in hs:
        c = solve(sc, h=h)
        assert np.max(np.abs(c.field(x) - fine.field(x))) < 1e-3 * 0.1
        # the Richardson estimate is of the right size
        true = _l2_rel(c, fine)
        errs.append(true)
        assert 0.2 * true < c.error_estimate < 5 * true
    # P3 on boundary-curved unstructured (non-nested) meshes: L2 rate near 4
    assert np.log(errs[0] / errs[1]) / np.log(hs[0] / hs[1]) > 3.0


def _l2_rel(c, fine):
    from screening.scene.estimate import l2_difference as _l2_difference

    return _l2_difference(fine.field, c.field)


def test_unreachable_tol_returns_the_best_field_and_advice_that_holds():
    res = solve(Scene(**REF, kappa2=0.023**2), model="fem2d", tol=1e-12)
    assert not res.tol_met and res.model == "fem2d"
    why = res.info["refusal"]
    assert "1e-12 is out of reach" in why and "higher order" not in why
    advised = float(why.rsplit("ask for tol >= ", 1)[1].split()[0])
    assert advised >= res.error_estimate
    again = solve(Scene(**REF, kappa2=0.023**2), model="fem2d", tol=advised)
    assert again.tol_met and "refusal" not in again.info


def test_bad_inputs():
    with pytest.raises(ParameterError, match="tol"):
        Scene(**REF, tol=0.0)
    with pytest.raises(ParameterError, match="order"):
        solve(Scene(**REF), order=7)
    with pytest.raises(ParameterError, match="h"):
        solve(Scene(**REF), h=-1.0)
    with pytest.raises(ParameterError, match="offset"):
        Scene(**REF, offset=170.0)
    with pytest.raises(ParameterError, match="model"):
        solve(Scene(**REF), model="bem")
    with pytest.raises(ParameterError, match="load"):
        Scene(**REF, load="shear")
    with pytest.raises(ParameterError, match="r_in"):
        Scene(r_in=5.0, r_out=5.0, d0=1.0)


def test_resonance_is_refused_by_both_models():
    k1 = resonances(5.0, 172.0, 1)[0]
    for model in ("closed-form", "radial", "fem2d"):
        with pytest.raises(ResonanceError):
            solve(Scene(**REF, kappa2=k1**2), model=model)


def _cli(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_contract_json(capsys, tmp_path):
    rc, out, err = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                        "--kappa", "0.023", "--r", "5", "50", "172", "--json")
    assert rc == 0 and err == ""
    res = json.loads(out)
    assert res["model"] == "closed-form"
    assert set(res["time_s"]) >= {"mesh", "assemble", "solve", "total"}
    assert res["r"] == [5.0, 50.0, 172.0]
    th = RadialSolution(5.0, 172.0, 1.25, 0.023**2)
    assert np.allclose(res["d"], th.displacement(np.array(res["r"])), atol=1e-11)
    assert isinstance(res["dofs"], int) and res["error_estimate"] < 1e-10
    rc, out, _ = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                      "--elastic", "--model", "fem2d", "--tol", "1e-4", "--r", "10",
                      "--out", str(tmp_path / "o"), "--json")
    res = json.loads(out)
    assert rc == 0 and res["model"] == "fem2d"
    assert res["d"][0] == pytest.approx(RadialSolution(5.0, 172.0, 1.25).displacement(10.0),
                                        rel=1e-4)
    assert (tmp_path / "o" / "field.vtu").stat().st_size > 0
    assert json.loads((tmp_path / "o" / "result.json").read_text())["model"] == "fem2d"


def test_cli_rotation_and_kappa_t(capsys):
    rc, out, _ = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                      "--kappa", "0.023", "--kappa-t", "0.05", "--load", "rotation",
                      "--r", "10", "--json")
    res = json.loads(out)
    th = RadialSolution(5.0, 172.0, 1.25, 0.05**2, load="rotation")
    assert res["d"][0] == pytest.approx(th.displacement(10.0), rel=1e-10)


@pytest.mark.parametrize("argv, needle", [
    (["--kappa", "0.023", "--order", "7"], "--order"),
    (["--kappa", "0.023", "--h", "0"], "--h"),
    (["--kappa", "-1"], "--kappa"),
    (["--elastic", "--kappa-t", "0.1"], "--kappa-t"),
    (["--kappa", "0.023", "--tol", "1e-20"], "tol"),
    (["--kappa", "0.023", "--r", "1.0"], "--r"),
    (["--kappa", "0.023", "--offset", "100", "--model", "radial"], "model"),
])
def test_cli_errors_are_one_line(capsys, argv, needle):
    rc, out, err = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                        *argv)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_cli_resonance_error(capsys):
    k1 = resonances(5.0, 172.0, 1)[0]
    rc, out, err = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                        "--kappa", repr(float(k1)))
    assert rc == 2 and "resonance" in err


def test_cli_stdout_is_pure_json_from_a_subprocess(tmp_path):
    # gmsh and meshio print to the C-level stdout: it must stay clean
    env_cmd = [sys.executable, "-m", "screening", "solve", "--r-in", "2", "--r-out", "8",
               "--d0", "0.1", "--kappa2", "0.3", "--offset", "1.5", "--tol", "1e-3",
               "--r", "4", "6", "--json"]
    env = {"SCREENING_MESH_CACHE": str(tmp_path)}
    import os

    p = subprocess.run(env_cmd, capture_output=True, text=True,
                       env={**os.environ, **env}, timeout=120)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert res["model"] == "fem2d" and len(res["d"]) == 2


def test_explicit_material():
    mat = Material(lam=1.0, mu=1.0, gamma=0.009)
    sc = Scene(**REF, material=mat)
    assert sc.kappa2 == pytest.approx(0.003) and sc.kappa_t2 == pytest.approx(0.009)
    th = RadialSolution(5.0, 172.0, 1.25, 0.003)
    assert solve(sc).profile([20.0])[0] == pytest.approx(th.displacement(20.0), rel=1e-11)
    with pytest.raises(ParameterError, match="kappa2"):
        Scene(**REF, kappa2=0.5, material=mat)


def test_cli_out_for_the_closed_form(capsys, tmp_path):
    import meshio

    rc, out, _ = _cli(capsys, "solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25",
                      "--kappa", "0.023", "--out", str(tmp_path), "--json")
    assert rc == 0 and json.loads(out)["model"] == "closed-form"
    m = meshio.read(tmp_path / "field.vtu")
    r = np.hypot(m.points[:, 0], m.points[:, 1])
    dr = (m.point_data["d"][:, 0] * m.points[:, 0] + m.point_data["d"][:, 1] * m.points[:, 1]) / r
    th = RadialSolution(5.0, 172.0, 1.25, 0.023**2)
    assert np.allclose(dr, th.displacement(np.clip(r, 5.0, 172.0)), atol=1e-10)


# hard cases on a small annulus (the paper-scale ones are in benchmarks/results/fem.md)
SMALL = dict(r_in=1.0, r_out=3.0, d0=0.1)
K1_SMALL = resonances(1.0, 3.0, 1)[0]


def _true_error(res):
    sc = res.scene
    return res.field.errors(fem.axisymmetric_field(sc.closed_form(), sc.load)[0])["l2_rel"]


@pytest.mark.parametrize("name, kw, tol", [
    ("1% above resonance", dict(kappa2=(1.01 * K1_SMALL) ** 2), 1e-5),
    ("1% below resonance", dict(kappa2=(0.99 * K1_SMALL) ** 2), 1e-5),
    ("kappa^2 < 0, q r_out = 50", dict(kappa2=-(50 / 3.0) ** 2), 1e-4),
    ("kappa r_out = 60", dict(kappa2=(60 / 3.0) ** 2), 1e-3),
    ("rotation", dict(kappa2=2.0, load="rotation"), 1e-6),
])
def test_hard_cases_fem2d(name, kw, tol):
    res = solve(Scene(**SMALL, **kw), model="fem2d", tol=tol)
    true = _true_error(res)
    assert true <= tol
    assert true <= res.error_estimate <= 1.3 * true  # quadrature margin 1.15


def test_thin_annulus_fem2d():
    sc = Scene(r_in=0.95 * 4.0, r_out=4.0, d0=0.1, kappa2=0.3)
    res = solve(sc, model="fem2d", tol=1e-6)
    assert _true_error(res) <= 1e-6
    assert np.allclose(res.profile([3.85, 3.9, 3.95]),
                       sc.closed_form().displacement(np.array([3.85, 3.9, 3.95])),
                       atol=1e-7)


def test_pollution_kappa_r_out_200_fem2d():
    # ~5 s: many wavelengths need a fine radial mesh (pollution)
    res = solve(Scene(**SMALL, kappa2=(200 / 3.0) ** 2), model="fem2d", tol=1e-2)
    assert _true_error(res) <= 1e-2


def test_hole_path_tends_to_the_concentric_closed_form():
    # the off-centre (gmsh) code path with a negligible offset must reproduce Eq. 2
    sc = Scene(**SMALL, kappa2=2.0, offset=1e-7, tol=1e-5)
    res = solve(sc)
    assert res.model == "fem2d" and "Richardson" in res.error_kind
    th = RadialSolution(1.0, 3.0, 0.1, 2.0)
    true = res.field.errors(fem.axisymmetric_field(th, centre=(1e-7, 0.0))[0])["l2_rel"]
    assert true < 3e-5
    assert 0.2 * true < res.error_estimate < 5 * true


def test_cli_tol_not_met_prints_the_field_and_exits_3_with_one_line(capsys):
    # a fixed coarse P1 mesh cannot reach 1e-8: the field is printed, the miss said
    rc, out, err = _cli(capsys, "solve", "--r-in", "1", "--r-out", "3", "--d0", "0.1",
                        "--elastic", "--offset", "0.5", "--order", "1", "--h", "0.5",
                        "--tol", "1e-8", "--json")
    res = json.loads(out)
    assert rc == 3 and res["tol_met"] is False and res["error_estimate"] > 1e-8
    assert err.count("\n") == 1 and err.startswith("screening solve: tol not met: ")
    assert "ask for tol >= " in err and "higher order" not in err
