"""CLI contract of `screening kappa` and `screening cg`."""

import json

import meshio
import numpy as np
import pytest

from screening.cli.main import main

from tests.synthetic import inflation


@pytest.fixture(scope="module")
def npz(tmp_path_factory):
    path = tmp_path_factory.mktemp("k") / "run.npz"
    x, xa = inflation(0.023**2, n=40000, seed=8)
    np.savez(path, x_before=x, x_after=xa, r_in=5.0, r_out=172.0, d0=1.25)
    return path


def test_kappa_json_contract(npz, capsys):
    code = main(["kappa", str(npz), "--bootstrap", "200", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    data = json.loads(out)
    for key in ("model", "kappa", "kappa2", "kappa_err", "kappa2_err", "p_value", "fit",
                "dipole", "combined", "sectors", "range_scan", "node_scan", "fe_check"):
        assert key in data
    for key in ("kappa", "kappa2", "kappa_err", "p_value", "chi2_dof", "goodness_p"):
        assert key in data["fit"]
    assert set(data["fit"]["chi2_dof"]) == {"elastic", "elastic_compliant", "screened", "localised"}
    for key in ("kappa", "kappa2", "kappa_err", "p_value"):
        assert key in data["dipole"]
    assert data["model"] == "screened"
    assert data["kappa"] == pytest.approx(0.023, rel=0.05)
    assert data["kappa2"] == pytest.approx(data["kappa"] ** 2)
    assert data["fe_check"]["screened"] < data["fe_check"]["elastic"]
    assert len(data["sectors"]["rows"]) == 16


def test_kappa_inflation_folder_uses_first_layer_radii(tmp_path, capsys):
    x, xa = inflation(0.0, n=20000, r_in=5.55, r_out=171.45, seed=2)
    radius = np.where(np.arange(len(x)) % 2, 0.45, 0.65)
    np.savez(tmp_path / "inflation.npz", x_before=x, x_after=xa, radius=radius, r_c=5.0,
             r_c_after=6.25, d0=1.25, r_out=172.0)
    # random positions, not a packing: nearly every disk would count as a rattler
    code = main(["kappa", str(tmp_path), "--no-fe", "--method", "fit", "--keep-rattlers",
                 "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["r_in"] == pytest.approx(5.55) and data["r_out"] == pytest.approx(171.45)
    assert data["model"] == "elastic" and data["kappa"] == 0.0


def write_dump(path, x, d, step=0):
    rows = [f"{i + 1} 1 {a:.17g} {b:.17g} 0 {u:.17g} {v:.17g} 0 {np.hypot(u, v):.17g}"
            for i, ((a, b), (u, v)) in enumerate(zip(x, d))]
    path.write_text("\n".join(["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(x)),
                               "ITEM: BOX BOUNDS ff ff pp", "0 400", "0 400", "-0.5 0.5",
                               "ITEM: ATOMS id type x y z c_MyDisp[1] c_MyDisp[2] "
                               "c_MyDisp[3] c_MyDisp[4]"] + rows) + "\n")
    return path


def test_kappa_of_a_lammps_dump_with_the_box_corner_at_the_origin(tmp_path, capsys):
    x, xa = inflation(0.023**2, n=40000, seed=8)
    shift = np.array([180.0, 175.0])
    dump = write_dump(tmp_path / "run.dump", xa + shift, xa - x)
    code = main(["kappa", str(dump), "--r-in", "5", "--r-out", "172", "--no-fe", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["model"] == "screened"
    assert data["scene"]["centre"] == pytest.approx(list(shift), abs=0.05)
    assert data["kappa"] == pytest.approx(0.023, rel=0.05)
    code = main(["kappa", str(dump), "--r-in", "5", "--r-out", "172", "--centre", "180", "175",
                 "--no-fe", "--json"])
    given = json.loads(capsys.readouterr().out)
    assert given["scene"]["centre_rule"] == "given"
    assert given["kappa"] == pytest.approx(data["kappa"], rel=1e-3)


def test_kappa_of_a_dump_needs_the_radii(tmp_path, capsys):
    x, xa = inflation(0.0, n=500, seed=1)
    dump = write_dump(tmp_path / "run.dump", xa, xa - x)
    assert main(["kappa", str(dump), "--r-out", "172", "--json"]) == 2
    assert "--r-in" in capsys.readouterr().err


@pytest.mark.parametrize("argv,needle", [
    (["kappa", "/nonexistent/run"], "PATH"),
    (["kappa", "{npz}", "--bins", "2"], "bins"),
    (["kappa", "{npz}", "--method", "spline"], "--method"),
    (["kappa", "{npz}", "--d0", "half"], "--d0"),
    (["kappa", "{npz}", "--r-min", "100", "--r-max", "50"], "r_min/r_max"),
    (["kappa", "{npz}", "--bootstrap", "20"], "bootstrap"),
    (["cg", "{npz}", "--out", "x.png"], "--out"),
    (["cg", "{npz}", "--out", "x.vtu", "--width", "-1"], "--width"),
])
def test_bad_input(npz, capsys, argv, needle):
    argv = [a.replace("{npz}", str(npz)) for a in argv] + ["--json"]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert code != 0 and out == "" and err.count("\n") == 1 and needle in err


def test_bad_npz(tmp_path, capsys):
    np.savez(tmp_path / "bad.npz", x_before=np.zeros((3, 2)))
    assert main(["kappa", str(tmp_path / "bad.npz"), "--json"]) == 2
    assert "x_before and x_after" in capsys.readouterr().err


def test_text_output_names_the_verdict_and_the_sectors(npz, capsys):
    assert main(["kappa", str(npz), "--no-fe"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("verdict: screened") and out.count("\n  [") >= 16


def test_cg_writes_vtu_and_map(npz, tmp_path, capsys):
    out = tmp_path / "cg.vtu"
    code = main(["cg", str(npz), "--out", str(out), "--h", "8", "--map",
                 str(tmp_path / "map.png"), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["method"] == "kernel"
    m = meshio.read(out)
    d = next(v for k, v in m.point_data.items() if v.ndim == 2)
    r = np.hypot(m.points[:, 0], m.points[:, 1])
    inner = (r > 20) & (r < 40)
    # Eq. 2 with κ = 0.023 is negative there (see examples/theory_profile.py).
    d_r = (d[inner, 0] * m.points[inner, 0] + d[inner, 1] * m.points[inner, 1]) / r[inner]
    assert np.median(d_r) < -0.05
    assert (tmp_path / "map.png").stat().st_size > 10000


def test_sector_map_is_drawn_from_the_sector_table(npz, tmp_path, capsys):
    from screening.pipelines.figures import sector_map

    png = tmp_path / "sectors.png"
    code = main(["kappa", str(npz), "--bootstrap", "200", "--no-fe", "--sector-map", str(png), "--json"])
    out, _ = capsys.readouterr()
    assert code == 0
    data = json.loads(out)
    assert data["sector_map"] == str(png) and png.stat().st_size > 10_000
    # the wedges cover the circle once
    rows = data["sectors"]["rows"]
    assert sum(r["theta_deg"][1] - r["theta_deg"][0] for r in rows) == pytest.approx(360.0)
    with pytest.raises(ValueError, match="sectors"):
        sector_map({"rows": []}, tmp_path / "x.png")
