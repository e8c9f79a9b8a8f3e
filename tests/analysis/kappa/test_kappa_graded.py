"""The graded-elastic and two-zone null models (screening.analysis.kappa.graded): closed forms
against the radial solver, the homogeneous limits, the block in estimate_kappa, the CLI and
the sweep rows, degradation without a usable pressure profile."""

import json

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.analysis.kappa import KappaOptions, estimate_kappa
from screening.analysis.kappa.graded import GradedFitter, power_law_shape, pressure_shape, two_zone_shape
from screening.analysis.kappa.pressure import pressure_profile
from screening.analysis.kappa.models import ProfileFitter, unit_shape
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for
from screening.continuum.material import Material
from screening.provenance import to_json
from screening.continuum.radial import solve_radial
from tests.analysis.kappa.test_kappa_pressure import lattice

R_IN, R_OUT = 5.55, 128.0
R = np.geomspace(R_IN, R_OUT, 300)


def graded_radial(g, q=1.0, tol=1e-10):
    """Radial-solver profile (unit amplitude) of lam = q g(r), mu = g(r)."""
    return solve_radial(R_IN, R_OUT, 1.0, material=Material(lam=lambda x: q * g(x), mu=g),
                        tol=tol).displacement(R)


@pytest.mark.parametrize("alpha, q", [(0.7, 1.0), (-1.5, 3.0), (2.0, 0.2)])
def test_power_law_closed_form_is_the_radial_solution(alpha, q):
    f = graded_radial(lambda x: (x / R_IN) ** -alpha, q)
    np.testing.assert_allclose(power_law_shape(alpha, R_IN, R_OUT, R, q), f, atol=1e-9)


def test_the_graded_profile_depends_on_lam_over_mu_but_not_on_the_scale():
    g = lambda x: (x / R_IN) ** -1.0  # noqa: E731
    a = graded_radial(lambda x: 7.0 * g(x))
    np.testing.assert_allclose(a, graded_radial(g), atol=1e-9)
    assert np.max(np.abs(graded_radial(g, q=5.0) - a)) > 1e-2


def test_two_zone_is_the_sharp_limit_of_a_smooth_step_in_the_radial_solver():
    """A tanh step of width w in the moduli (radial solver) converges to the closed-form
    two-zone profile at O(w)."""
    rp, c = 20.0, 0.2
    err = []
    for w in (2.0, 1.0):
        g = lambda x, w=w: 1 + (c - 1) * 0.5 * (1 - np.tanh((x - rp) / w))  # noqa: E731
        err.append(np.max(np.abs(graded_radial(g, tol=1e-9) - two_zone_shape(rp, c, R_IN,
                                                                              R_OUT, R))))
    assert err[1] < 0.012 and 1.7 < err[0] / err[1] < 2.3, err


def test_homogeneous_limits_reproduce_eq1_exactly():
    edges = np.linspace(R_IN + 2, R_OUT - 1, 31)
    eq1 = ProfileFitter(edges, R_IN, R_OUT).eq1
    g = GradedFitter(edges, R_IN, R_OUT)
    np.testing.assert_allclose(g.M_pow[np.flatnonzero(g.alpha == 0)[0]], eq1, rtol=0, atol=1e-14)
    ones = g.M_tz.reshape(len(g.r_p), len(g.log_ratio), -1)[:, np.flatnonzero(g.log_ratio == 0)[0]]
    np.testing.assert_allclose(ones, np.broadcast_to(eq1, ones.shape), rtol=0, atol=1e-13)
    rt = np.linspace(R_IN, R_OUT, 8)
    flat = pressure_shape(rt, np.full(len(rt), 0.37), R_IN, R_OUT, R, tol=1e-12)
    np.testing.assert_allclose(flat, unit_shape(0.0, R_IN, R_OUT, R), atol=1e-12)
    # on exact Eq. 1 data every model fits it: alpha = 0, chi2 = 0
    f = GradedFitter(edges, R_IN, R_OUT, pressure=(rt, np.full(len(rt), 2.0))).fit(
        1.3 * eq1, np.full(len(eq1), 1e-3))
    assert abs(f["graded_power"].params["alpha"]) < 1e-6
    assert max(m.chi2 for m in f.values()) < 1e-6
    assert f["graded_pressure"].amplitude == pytest.approx(1.3, rel=1e-9)


def test_pressure_model_with_a_power_law_pressure_is_the_power_law_model():
    """Moduli ~ P^(1/3) with P ~ r^(-3 alpha): the tabulated radial solve equals the
    closed form with exponent alpha (to the spline's accuracy)."""
    rt = np.linspace(R_IN, R_OUT, 400)
    np.testing.assert_allclose(pressure_shape(rt, (rt / R_IN) ** -2.1, R_IN, R_OUT, R),
                               power_law_shape(0.7, R_IN, R_OUT, R), atol=1e-6)




def test_estimate_kappa_reports_the_graded_models_from_particles():
    """Particles carrying a two-zone field; with a pressure profile all three models are
    fitted, without it only two; the block is JSON-able (graded=False: no block, tested
    with the verdict below)."""
    rng = np.random.default_rng(5)
    r_in, r_out, n = 5.55, 40.0, 5000
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    th = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(th), r * np.sin(th)])
    d_r = 1.25 * two_zone_shape(12.0, 0.3, r_in, r_out, r) + 0.05 * rng.standard_normal(n)
    d = d_r[:, None] * x / r[:, None]
    o = KappaOptions(fe_check=False, alpha=0.05, bootstrap=40, exclude_layers=(0.0,),
                     node_offsets=())
    rt = np.linspace(r_in, r_out, 30)
    res = estimate_kappa(x, d, r_in=r_in, r_out=r_out, centre=(0, 0), options=o,
                         pressure={"r": rt, "pressure": np.full(30, 0.5)})
    tz = res.graded.fits["two_zone"]
    assert tz.r_p == pytest.approx(12.0, abs=3 * tz.r_p_err) and tz.preferred
    assert set(res.graded.fits) >= {"graded_power", "graded_pressure", "two_zone"}
    assert res.graded.fits["graded_pressure"].chi2 == pytest.approx(res.fit.chi2["elastic"],
                                                                  rel=1e-6)  # flat P: Eq. 1
    json.loads(to_json(res.to_dict()))
    bare = estimate_kappa(x, d, r_in=r_in, r_out=r_out, centre=(0, 0), options=o)
    assert "graded_pressure" not in bare.graded.fits and "graded_power" in bare.graded.fits


def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="lam_over_mu"):
        KappaOptions(lam_over_mu=-1.5)
    with pytest.raises(ParameterError, match="lam_over_mu"):
        power_law_shape(0.5, R_IN, R_OUT, R, lam_over_mu=float("nan"))
    with pytest.raises(ParameterError, match="pressure"):
        pressure_shape(R, -np.ones(len(R)), R_IN, R_OUT, R)
    with pytest.raises(ParameterError, match="pressure"):
        GradedFitter(np.linspace(8, 100, 11), R_IN, R_OUT, pressure=(R[:3], np.ones(3)))
    with pytest.raises(ParameterError, match="pressure"):
        GradedFitter(np.linspace(8, 100, 11), R_IN, R_OUT, pressure=(R[::-1], np.ones(len(R))))
    x = np.random.default_rng(0).uniform(-50, 50, (3000, 2))
    with pytest.raises(ParameterError, match="pressure"):
        estimate_kappa(x, 0.1 * x, r_in=5.0, r_out=45.0, centre=(0, 0), pressure={"r": R},
                       options=KappaOptions(fe_check=False))
    with pytest.raises(ParameterError, match="radius"):
        pressure_profile(x, np.ones(5), 60.0, 1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="kappa2"):
        binned_sums(1e-4, 100, 5.0, 50.0, np.linspace(7, 49, 13), 3, profile=lambda r: r)


def test_sweep_rows_and_table_carry_the_graded_columns(syn, tmp_path):
    """The sweep's row of a task has the graded and two-zone numbers of its kappa.json,
    and the CSV table their columns; an old kappa.json without them gives empty cells."""
    from screening.analysis.kappa import analyse_binned
    from screening.pipelines.sweep import COLUMNS, collect, table_row

    e, s, fs = binned_sums(0.0, syn.n, syn.r_in, syn.r_out, syn.fine, syn.group, seed=4,
                           profile=lambda r: 1.25 * two_zone_shape(20.0, 0.3, syn.r_in,
                                                                  syn.r_out, r))
    k = analyse_binned(e, s, syn.fine, fs, r_in=syn.r_in, r_out=syn.r_out,
                       options=KappaOptions(fe_check=False)).to_dict()
    pack = {"pressure": 1.0, "pressure_wall": 1.0, "phi": 0.85, "z": 4.2}
    row = table_row(syn.n, 1.0, 0, 1, pack, k)
    assert row["r_p_two_zone"] == k["graded"]["two_zone"]["r_p"]
    assert abs(row["r_p_two_zone"] - 20.0) < 3 * row["r_p_two_zone_err"]
    assert row["alpha_graded"] == k["graded"]["graded_power"]["alpha"]
    assert row["chi2_dof_two_zone"] < row["chi2_dof_elastic"] and row["p_two_zone"] < 0.01
    assert row["chi2_dof_graded_pressure"] is None  # no contact forces here
    old = {**k, "graded": {}}
    assert table_row(syn.n, 2.0, 0, 1, pack, old)["r_p_two_zone"] is None
    for p, kk in ((1.0, k), (2.0, old)):
        d = tmp_path / "tasks" / f"P{p:g}_s0"
        d.mkdir(parents=True)
        (d / "result.json").write_text(to_json(table_row(syn.n, p, 0, 1, pack, kk)))
    collect(tmp_path)
    lines = (tmp_path / "results.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert {"alpha_graded", "chi2_dof_graded_power", "r_p_two_zone", "chi2_dof_two_zone",
            "p_two_zone"} <= set(head) == set(COLUMNS)
    cells = dict(zip(head, lines[2].split(",")))  # P = 1 after P = 2 (descending)
    assert float(cells["r_p_two_zone"]) == pytest.approx(row["r_p_two_zone"])
    assert dict(zip(head, lines[1].split(",")))["r_p_two_zone"] == ""


def test_cli_kappa_prints_the_graded_models_of_an_inflation_file(tmp_path, capsys):
    """An inflation .npz with radii, container and stiffnesses: P(r) from its contacts
    feeds graded_pressure; the text output names all three models, --no-graded none."""
    from screening.cli.main import main
    from screening.cli.commands.kappa import format_text

    from tests.synthetic import inflation

    x, xa = inflation(0.0, n=1500, r_in=5.55, r_out=25.0, seed=3)
    radius = np.where(np.arange(len(x)) % 2, 0.45, 0.65)
    np.savez(tmp_path / "inflation.npz", x_before=x, x_after=xa, radius=radius, r_c=5.0,
             r_c_after=6.25, d0=1.25, r_out=25.55, kn=2e5, kn_wall=2e5)
    argv = ["kappa", str(tmp_path), "--no-fe", "--method", "fit", "--keep-rattlers"]
    assert main(argv + ["--lam-over-mu", "3", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    g = res["graded"]
    assert {"graded_power", "graded_pressure", "two_zone"} <= set(g) and g["lam_over_mu"] == 3
    assert len(g["pressure_profile"]["r"]) >= 8 and min(g["pressure_profile"]["pressure"]) > 0
    out = format_text(res)
    assert "lambda/mu = 3)" in out and "graded P(r)^(1/3): chi2/dof" in out
    assert "two-zone core: r_p = " in out and "alpha = " in out
    assert "two-zone" not in format_text({**res, "graded": {}})
    # NaN errors (too few valid replicates) come through the JSON as None
    nan = {**g, "two_zone": {**g["two_zone"], "r_p_err": None, "p_value": None}}
    assert "r_p = " in format_text({**res, "graded": nan})
    assert main(argv + ["--lam-over-mu", "-2"]) == 2
    assert "lam_over_mu" in capsys.readouterr().err


def test_the_graded_models_do_not_change_the_verdict(syn):
    from screening.analysis.kappa import analyse_binned

    e, s, fs = binned_sums((2.0 / syn.r_out) ** 2, syn.n, syn.r_in, syn.r_out, syn.fine,
                           syn.group, seed=2)
    pf = ProfileFitter(e, syn.r_in, syn.r_out)
    a, b = (analyse_binned(e, s, syn.fine, fs, r_in=syn.r_in, r_out=syn.r_out, fitter=pf,
                           options=KappaOptions(fe_check=False, graded=g)) for g in (True, False))
    assert (a.model, a.p_value, a.kappa2, a.kappa2_err) == (b.model, b.p_value, b.kappa2,
                                                            b.kappa2_err)
    assert a.fit.chi2 == b.fit.chi2 and a.graded is not None and b.graded is None


def test_small_or_sparse_packings_degrade_to_the_models_without_pressure(tmp_path,
                                                                         monkeypatch):
    """A small annulus still gets >= 8 pressure bins; an inflation file with a bin
    without contacts gives no P(r) (a note says why) instead of failing the analysis;
    a radial solve that fails on a measured table leaves a note and the other models."""
    from screening.analysis.kappa import analyse_binned, read_inflation
    from screening.analysis.kappa import binned

    x, rad = lattice(0.98, 0.5, n=6)
    p = pressure_profile(x, np.full(len(x), rad), 6.0, 0.0, 1.0, 1.0)
    assert len(p["r"]) >= 8
    rng = np.random.default_rng(1)
    r = np.sqrt(rng.uniform(6.0**2, 30.0**2, 2000))
    th = rng.uniform(-np.pi, np.pi, len(r))
    keep = (r < 12) | (r > 16)
    # a ring of 8 disks far apart: disks there, but no contact
    r, th = np.r_[r[keep], np.full(8, 14.0)], np.r_[th[keep], np.linspace(0, 2 * np.pi, 9)[:8]]
    xb = np.column_stack([r * np.cos(th), r * np.sin(th)])
    np.savez(tmp_path / "inflation.npz", x_before=xb, x_after=xb, radius=np.full(len(r), 0.5),
             r_c=5.0, r_c_after=6.25, d0=1.25, r_out=35.0, kn=1.0, kn_wall=1.0)
    d = read_inflation(tmp_path, exclude_rattlers=False)
    assert d.pressure is None and d.notes["pressure"].startswith("not usable: pressure")

    def failing(*a, **k):
        if len(a) > 4 and a[4] is not None:  # only with a pressure table
            raise ParameterError("tol", "not reached")
        return GradedFitter(*a, **k)

    monkeypatch.setattr(binned, "GradedFitter", failing)
    e, s, fs = binned_sums(0.0, 45000, *scene_for(45000), *default_binning(*scene_for(45000)),
                           seed=3)
    res = analyse_binned(e, s, default_binning(*scene_for(45000))[0], fs,
                         r_in=scene_for(45000)[0], r_out=scene_for(45000)[1],
                         options=KappaOptions(fe_check=False),
                         pressure=(R, np.ones(len(R))))
    assert "graded_pressure" not in res.graded.fits and "tol" in res.graded.note
    assert "two_zone" in res.graded.fits
