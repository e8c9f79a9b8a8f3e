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
    first, second, third = out.splitlines()[:3]
    # the measurement and its bound lead, then the verdict, then what the run resolves
    assert first.startswith("kappa^2 = ") and "95 % upper bound" in first
    assert second.startswith("verdict: screened (p = ") and "kappa = 0.02" in second
    assert third.startswith("resolution: smallest kappa detected with 80% power at alpha = 0.01")
    assert out.count("\n  [") >= 16
    # one run's errors are conservative on real packings: the output says so and what to do
    assert "errors: from this run's own sectors" in out and "--pool" in out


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


# --- bad input: one line on stderr, exit 2, before any fit (issue 26, point 4) ---------------

SMALL = dict(n=2000, r_in=5.0, r_out=27.0)


def _small_dump(tmp_path, d=None, z=None, dz=None, shift=(100.0, 100.0), seed=3, step=0):
    x, xa = inflation(0.0, seed=seed, **SMALL)
    d = xa - x if d is None else np.broadcast_to(d, x.shape)
    path = write_dump(tmp_path / "run.dump", x + d + np.asarray(shift), d, step=step)
    if z is not None or dz is not None:  # rewrite the z and third-component columns
        lines = path.read_text().splitlines()
        head, body = lines[:9], lines[9:]
        zs = np.zeros(len(body)) if z is None else z
        dzs = np.zeros(len(body)) if dz is None else dz
        body = [" ".join(row.split()[:4] + [f"{a:.17g}"] + row.split()[5:7] + [f"{b:.17g}"]
                         + row.split()[8:]) for row, a, b in zip(body, zs, dzs)]
        path.write_text("\n".join(head + body) + "\n")
    return path


def _fails(argv, capsys, *needles):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1, (code, out, err)
    for needle in needles:
        assert needle in err, err
    return err


def _args(dump, *extra):
    return ["kappa", str(dump), "--r-in", "5", "--r-out", "27", "--no-fe", "--no-graded",
            "--json", *extra]


@pytest.mark.parametrize("d,needle", [((0.0, 0.0), "all zero"),
                                      ((0.3, -0.1), "rigid translation")])
def test_a_field_without_displacements_is_refused(tmp_path, capsys, d, needle):
    # the group's step-0 dump: compute displace/atom is zero everywhere (was: LinAlgError)
    _fails(_args(_small_dump(tmp_path, d=np.array(d))), capsys, "displacements", needle)


def test_a_3d_dump_is_refused_unless_projected(tmp_path, capsys):
    rng = np.random.default_rng(0)
    thick = _small_dump(tmp_path, z=rng.uniform(0, 4, SMALL["n"]))
    _fails(_args(thick), capsys, "--plane", "3D dump", "z spans")
    wobbly = _small_dump(tmp_path, dz=0.05 * rng.standard_normal(SMALL["n"]))
    _fails(_args(wobbly), capsys, "--plane", "third displacement component")
    assert main(_args(wobbly, "--plane", "xy")) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["reader_notes"]["plane"].startswith("3D dump projected onto x-y")


def test_r_out_past_the_particles_is_named(tmp_path, capsys):
    dump = _small_dump(tmp_path)
    argv = _args(dump)
    argv[argv.index("--r-out") + 1] = "35"
    err = _fails(argv, capsys, "--r-out", "r_out = 35 exceeds the particles' extent", "max r 2",
                 "fitted wall ≈ 2")
    assert "bins" not in err


def test_a_centre_at_the_box_corner_names_the_empty_sectors(tmp_path, capsys):
    dump = _small_dump(tmp_path, shift=(30.0, 30.0))
    # about (0, 0) the particles fill one quadrant only
    err = _fails(_args(dump, "--centre", "0", "0"), capsys, "--centre/--r-out",
                 "angular sectors are empty", "about the centre (0, 0)", "theta 90 to 360 deg")
    assert "bins" not in err


def test_a_given_centre_far_from_the_fitted_one_is_warned_about(tmp_path, capsys):
    dump = _small_dump(tmp_path)
    assert main(_args(dump, "--centre", "103", "100")) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert len(data["warnings"]) == 1 and err.count("warning:") == 1
    assert "given centre (103, 100)" in err
    fitted = err.split("fitted to the particles (")[1].split(")")[0]
    assert [float(v) for v in fitted.split(",")] == pytest.approx([100.0, 100.0], abs=0.2)
    # within a few spacings of the fitted centre: no warning
    assert main(_args(dump, "--centre", "100.5", "100")) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("keep", [1, 3, 5, 7])
def test_a_file_cut_inside_its_header_is_named(tmp_path, capsys, keep):
    full = _small_dump(tmp_path).read_text().splitlines()
    cut = tmp_path / "cut.dump"
    cut.write_text("\n".join(full[:keep]) + "\n")
    _fails(_args(cut), capsys, "FILE", "cut or malformed inside its header")


def test_the_frame_and_timestep_are_printed_and_recorded(tmp_path, capsys):
    dump = _small_dump(tmp_path, step=1234)
    assert main(_args(dump)) == 0
    notes = json.loads(capsys.readouterr().out)["reader_notes"]
    assert (notes["frame"], notes["frames"], notes["timestep"]) == (0, 1, 1234)
    assert notes["plane"].startswith("2D")
    assert main(_args(dump)[:-1]) == 0
    assert "frame 0 of 1 (0-based), timestep 1234; 2D" in capsys.readouterr().out


def test_an_elastic_verdict_shows_no_forced_kappa_and_says_when_it_is_inconclusive(tmp_path, capsys):
    dump = _small_dump(tmp_path)  # N = 2000, r_out = 27: the paper's kappa r_out is 0.6
    assert main(_args(dump)[:-1]) == 0
    first, second, third = capsys.readouterr().out.splitlines()[:3]
    assert first.startswith("kappa^2 = ") and "kappa = 0 " not in first + second
    assert second.startswith("verdict: elastic (p = ")
    assert second.endswith("INCONCLUSIVE for kappa = 0.023, the run cannot tell it from 0")
    assert main(_args(dump, "--kappa-of-interest", "1")) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["resolution"]["kappa_of_interest"] == 1.0
    assert data["resolution"]["inconclusive"] is False
    _fails(_args(dump, "--kappa-of-interest", "-1"), capsys, "--kappa-of-interest")


def test_the_fe_check_says_what_a_right_model_leaves(tmp_path, capsys):
    dump = _small_dump(tmp_path)
    assert main(["kappa", str(dump), "--r-in", "5", "--r-out", "27", "--no-graded"]) == 0
    lines = capsys.readouterr().out.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith("FE vs coarse-grained field"))
    assert "||d_FE - d_CG|| / ||d_CG||" in lines[i]
    assert lines[i + 1].startswith("  the coarse-grained noise alone leaves 0.")
    assert "a right model sits near it" in lines[i + 1]


@pytest.fixture(scope="module")
def pool(tmp_path_factory):
    """Three samples of one scene (N = 8000, r_out = 55, kappa r_out = 3)."""
    folder = tmp_path_factory.mktemp("pool")
    paths = []
    for s in range(3):
        x, xa = inflation((3 / 55.0) ** 2, n=8000, r_out=55.0, seed=60 + s)
        paths.append(folder / f"s{s}.npz")
        np.savez(paths[-1], x_before=x, x_after=xa, r_in=5.0, r_out=55.0, d0=1.25)
    return [str(p) for p in paths]


def test_kappa_pool_gives_one_verdict_the_samples_and_their_agreement(pool, capsys):
    code = main(["kappa", "--pool", *pool, "--no-fe", "--no-graded", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    data = json.loads(out)
    assert data["model"] == "screened" and len(data["samples"]) == 3
    assert abs(data["kappa2"] - (3 / 55.0) ** 2) < 3 * data["kappa2_err"]
    assert [s["label"] for s in data["samples"]] == pool and data["sources"] == pool
    assert data["heterogeneity"]["dof"] == 2 and data["pooled"]["fit"]["bins"] >= 4
    main(["kappa", "--pool", *pool, "--no-fe", "--no-graded"])
    text = capsys.readouterr().out
    assert text.startswith("pooled over 3 samples: kappa^2 = ") and "samples agree" in text
    assert "verdict: screened" in text


@pytest.mark.parametrize("extra,needle", [
    (["FILE2"], "--pool: takes the runs themselves"),
    ([], "--pool: needs at least 2 runs, got 1")])
def test_kappa_pool_refuses_a_dump_pair_and_a_single_run(pool, capsys, extra, needle):
    argv = ["kappa", pool[0], *(pool[1:2] if extra else []), "--pool"] + (pool[2:] if extra else [])
    if not extra:
        argv = ["kappa", "--pool", pool[0]]
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_kappa_pool_refuses_runs_of_different_scenes(pool, tmp_path, capsys):
    x, xa = inflation(0.0, n=8000, r_out=70.0, seed=3)
    other = tmp_path / "other.npz"
    np.savez(other, x_before=x, x_after=xa, r_in=5.0, r_out=70.0, d0=1.25)
    assert main(["kappa", "--pool", pool[0], str(other), "--no-fe"]) == 2
    assert "--pool: the runs are not one scene: r_out ranges over 55 to 70" in capsys.readouterr().err
