"""κ estimators on synthetic data with known κ and realistic non-affine noise."""

import math

import numpy as np
import pytest

from screening import kappa as K
from screening.errors import ParameterError
from screening.theory import RadialSolution

from .synthetic import SCENE, inflation

FAST = K.KappaOptions(bootstrap=60, exclude_layers=(), fe_check=False)


@pytest.mark.parametrize("d0_mode", ["free", "fixed"])
@pytest.mark.parametrize("kappa", [0.015, 0.023, 0.04])
def test_screened_kappa_recovered_by_fit_and_dipole(kappa, d0_mode):
    x, xa = inflation(kappa**2, seed=11)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=60, exclude_layers=(),
                                                             fe_check=False, d0_mode=d0_mode))
    assert res["model"] == "screened"
    assert abs(res["fit"]["kappa"] / kappa - 1) < 0.05
    assert abs(res["dipole"]["kappa"] / kappa - 1) < 0.10
    assert abs(res["kappa"] / kappa - 1) < 0.05
    assert res["fit"]["chi2_dof"]["screened"] < 1.5
    assert res["fit"]["chi2_dof"]["elastic"] > 3


def test_localised_data_is_not_forced_into_eq2():
    x, xa = inflation(-(0.02**2), seed=3)
    res = K.estimate(x, xa, **SCENE, options=FAST)
    assert res["model"] == "localised"
    assert res["kappa"] is None and res["kappa2"] < 0
    assert abs(math.sqrt(-res["fit"]["kappa2"]) / 0.02 - 1) < 0.05
    chi = res["fit"]["chi2_dof"]
    assert chi["localised"] < min(chi["elastic"], chi["elastic_compliant"], chi["screened"])


def test_compliant_wall_elastic_field_is_elastic_compliant():
    """A r + B/r with d(r_out) != 0 is elastic, not screened."""
    rng = np.random.default_rng(5)
    n, r_in, r_out = 80000, 5.0, 172.0
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    th = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(th), r * np.sin(th)])
    A, B = -0.002, 6.26  # d(r_in) ≈ 1.24, d(r_out) ≈ -0.31
    d_r = A * r + B / r + (0.1 + 0.5 * np.exp(-(r - r_in) / 39)) * rng.standard_normal(n)
    xa = x + d_r[:, None] * x / r[:, None]
    res = K.estimate(x, xa, r_in, r_out, A * r_in + B / r_in,
                     options=K.KappaOptions(bootstrap=20, d0_mode="free", exclude_layers=(),
                                                fe_check=False))
    assert res["model"] == "elastic_compliant"
    assert res["kappa"] == 0.0


@pytest.mark.parametrize("d0_mode", ["free", "fixed"])
def test_elastic_data_classified_elastic_for_95_percent_of_seeds(d0_mode):
    opts = K.KappaOptions(bootstrap=0, exclude_layers=(), fe_check=False, d0_mode=d0_mode)
    verdicts = []
    for seed in range(40):
        x, xa = inflation(0.0, n=40000, seed=100 + seed)
        verdicts.append(K.estimate(x, xa, **SCENE, options=opts)["model"])
    assert verdicts.count("elastic") >= 38, verdicts


def test_fit_error_bar_covers_truth_at_about_nominal_rate():
    """Bootstrap 1σ intervals should cover the true κ ~68 % of the time."""
    kappa = 0.015
    hits = 0
    trials = 16
    for seed in range(trials):
        x, xa = inflation(kappa**2, n=40000, seed=200 + seed)
        res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=40, seed=seed,
                                                                 exclude_layers=(), method="fit",
                                                                 fe_check=False))
        hits += abs(res["fit"]["kappa"] - kappa) <= res["fit"]["kappa_err"]
    # Binomial(16, 0.68): mean 10.9, std 1.9; accept [6, 16].
    assert 6 <= hits <= 16, hits


def test_exact_data_gives_exact_kappa_both_ways():
    x, xa = inflation(0.023**2, seed=1, noise=0.0, rotation=0.0)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, exclude_layers=(),
                                                             d0_mode="fixed", fe_check=False))
    assert res["fit"]["kappa"] == pytest.approx(0.023, rel=1e-6)
    # The dipole ratio uses bin means of a curved profile: second-order binning error.
    assert res["dipole"]["kappa"] == pytest.approx(0.023, rel=2e-3)


@pytest.mark.parametrize("kappa2", [0.023**2, 0.04**2, -(0.02**2)])
@pytest.mark.parametrize("d0", [None, 1.25])
def test_fitter_is_exact_on_exact_bin_averages(kappa2, d0):
    """Bin averages of the exact profile (no sampling noise) give κ² to 1e-7."""
    from screening import coarse
    edges = coarse.bin_edges(7.2, 171.0, bins=30)
    fitter = K.ProfileFitter(edges, 5.0, 172.0)
    y = fitter.bins.average(RadialSolution(5.0, 172.0, 1.25, kappa2).displacement(
        fitter.bins.nodes.ravel()))
    fits = fitter.fit(y, np.full(len(y), 1e-3), d0)
    name = "screened" if kappa2 > 0 else "localised"
    assert fits[name].kappa2 == pytest.approx(kappa2, rel=1e-7)
    assert fits[name].amplitude == pytest.approx(1.25, rel=1e-7)
    assert fits[name].chi2 < 1e-6  # rounding of the variable-projection χ² (yWy ~ 1e7)


def test_dipole_windows_are_exact_on_the_closed_form():
    """Weak form: -∫g Lφ r dr / ∫g φ r dr = κ² for g the exact profile (fine bins)."""
    from screening import coarse
    for k2 in (0.023**2, -0.03**2, 0.06**2):
        sol = RadialSolution(5.0, 172.0, 1.25, k2)
        edges = coarse.bin_edges(8.0, 170.0, width=0.05)
        nodes = 0.5 * (edges[1:] + edges[:-1])
        w = K.DipoleWindows.sliding(edges, 6)
        _, local = w.kappa2(sol.displacement(nodes))
        ok = np.abs(w.fluxes(sol.displacement(nodes))[1]) > 1e-3 * np.max(np.abs(w.fluxes(sol.displacement(nodes))[1]))
        np.testing.assert_allclose(local[ok], k2, rtol=2e-3)


def test_fitter_handles_resonance_poles_with_fixed_amplitude():
    """κ right at the first resonance's shoulder (paper: 0.023 vs κ₁ = 0.02233)."""
    x, xa = inflation(0.0226**2, seed=2)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, exclude_layers=(),
                                                             d0_mode="fixed",
                                                                 fe_check=False))
    assert res["fit"]["kappa"] == pytest.approx(0.0226, rel=0.01)


def test_range_scan_reports_verdict_with_inner_layers_excluded():
    x, xa = inflation(0.023**2, seed=4)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, fe_check=False))
    assert [s["r_min"] for s in res["range_scan"]] == pytest.approx([7.2, 12.2, 17.2])
    assert all(s["model"] == "screened" for s in res["range_scan"])


def test_rigid_rotation_is_removed():
    x, xa = inflation(0.0, seed=9, rotation=3e-3)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, exclude_layers=(),
                                                                 fe_check=False))
    assert res["rotation_removed"]["angle"] == pytest.approx(3e-3, abs=2e-5)
    assert abs(res["rotation_removed"]["mean_d_theta"]) < 0.01


@pytest.mark.parametrize("kwargs,name", [
    (dict(method="spline"), "method"), (dict(d0_mode="half"), "d0"), (dict(bins=2), "bins"),
    (dict(alpha=0.0), "alpha"), (dict(sectors=2), "sectors"),
    (dict(dipole_bin_width=0.0), "dipole_bin_width"),
])
def test_bad_options(kwargs, name):
    with pytest.raises(ParameterError) as info:
        K.KappaOptions(**kwargs)
    assert info.value.name == name


def test_bad_inputs():
    x, xa = inflation(0.0, n=2000, seed=0)
    with pytest.raises(ParameterError, match="r_in"):
        K.estimate(x, xa, 0.0, 172.0, 1.25)
    with pytest.raises(ParameterError, match="r_min/r_max"):
        K.estimate(x, xa, 5.0, 172.0, 1.25, K.KappaOptions(r_min=100.0, r_max=50.0))
    with pytest.raises(ParameterError, match="bins"):
        K.estimate(x[:50], xa[:50], 5.0, 172.0, 1.25, K.KappaOptions(bins=40))
    with pytest.raises(ParameterError, match="x_after"):
        K.estimate(x, xa[:-1], 5.0, 172.0, 1.25)


def test_fe_cross_check_prefers_the_true_model():
    """The screened FE solution with the estimated κ matches the coarse-grained field of
    screened data far better than the elastic one; for elastic data neither is better."""
    x, xa = inflation(0.023**2, n=40000, seed=6)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, exclude_layers=()))
    fe = res["fe_residual"]
    assert fe["screened"] < 0.2 < 0.8 < fe["elastic"]
    x, xa = inflation(0.0, n=40000, seed=6)
    fe = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=0, exclude_layers=()))[
        "fe_residual"]
    assert fe["elastic"] == pytest.approx(fe["screened"], rel=0.2)


def sector_noise_inflation(seed, amplitude, taper):
    """Elastic data plus sector-correlated noise: each of 16 angular sectors is offset by
    a smooth random radial field ``amplitude·N(0,1)·sin²(π(r−5)/167)``, times
    ``1 − (r−5)/167`` when ``taper``."""
    rng = np.random.default_rng(seed)
    x, xa = inflation(0.0, seed=seed)
    r = np.hypot(x[:, 0], x[:, 1])
    th = np.arctan2(x[:, 1], x[:, 0])
    sector = ((th + np.pi) / (2 * np.pi) * 16).astype(int) % 16
    amp = amplitude * rng.standard_normal(16)
    bump = amp[sector] * np.sin(np.pi * (r - 5) / 167) ** 2
    if taper:
        bump = bump * (1 - (r - 5) / 167)
    return x, xa + (bump / r)[:, None] * x


def test_correlated_noise_does_not_fake_screening():
    """Sector-correlated noise: each angular sector's profile is offset by a smooth
    random elastic-like field.  The F-test alone (independent bins) would call it
    significant; the bootstrap condition keeps the verdict elastic-like."""
    x, xa = sector_noise_inflation(12, 0.05, taper=False)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=100, fe_check=False,
                                                             exclude_layers=()))
    assert res["model"] in ("elastic", "elastic_compliant"), res["fit"]["p_values"]


def test_range_scan_applies_the_bootstrap_condition():
    """With sector-correlated noise the F-test alone calls screening; the verdict and
    every range of the robustness scan also require |κ²| >= 2.58 bootstrap errors.  With
    nothing more excluded, the scan's range is the full one: the same verdict."""
    x, xa = sector_noise_inflation(13, 0.1, taper=True)
    res = K.estimate(x, xa, **SCENE, options=K.KappaOptions(bootstrap=100, fe_check=False,
                                                             exclude_layers=(0.0, 5.0)))
    assert res["fit"]["p_values"]["screened"] < 1e-3  # the F-test alone says screened
    assert res["model"] == "elastic"
    assert [s["model"] for s in res["range_scan"]] == ["elastic", "elastic"]


@pytest.mark.parametrize("kappa2", [0.023**2, -(0.01**2)])
def test_inject_screened_turns_an_eq1_field_into_eq2_exactly(kappa2):
    rng = np.random.default_rng(3)
    r_in, r_out, amplitude = 5.5, 128.0, 1.2
    r = np.sqrt(rng.uniform(1.0, 135.0**2, 2000))  # some disks outside [r_in, r_out]
    t = rng.uniform(-np.pi, np.pi, r.size)
    x = np.column_stack([r * np.cos(t), r * np.sin(t)])
    inside = (r >= r_in) & (r <= r_out)
    u0 = np.where(inside, RadialSolution(r_in, r_out, amplitude, 0.0).displacement(
        np.clip(r, r_in, r_out)), 0.0)
    x_after = x + u0[:, None] * x / r[:, None]
    got = K.inject_screened(x, x_after, r_in, r_out, amplitude, kappa2)
    u = RadialSolution(r_in, r_out, amplitude, kappa2).displacement(r[inside])
    np.testing.assert_allclose(got[inside], x[inside] + u[:, None] * x[inside] / r[inside, None],
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got[~inside], x_after[~inside])


def test_inject_screened_rejects_a_bad_annulus():
    x = np.ones((3, 2))
    with pytest.raises(ParameterError, match="r_in"):
        K.inject_screened(x, x, 10.0, 5.0, 1.0, 1e-4)
