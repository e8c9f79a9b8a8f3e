"""estimate_kappa on particle data with known κ and the measured non-affine noise:
verdicts, units and translation, selection of particles, scans, diagnostics."""

import math

import numpy as np
import pytest

from screening.analysis import kappa as K
from screening.errors import ParameterError

from tests.synthetic import SCENE, inflation

FAST = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), fe_check=False)
RADII = dict(r_in=SCENE["r_in"], r_out=SCENE["r_out"])


def run(x, xa, options=FAST, **kw):
    return K.estimate_kappa(x, xa - x, **{**RADII, **kw}, options=options)


@pytest.mark.parametrize("d0_mode", ["free", "fixed"])
@pytest.mark.parametrize("kappa", [0.015, 0.023, 0.04])
def test_screened_kappa_recovered_by_fit_and_dipole(kappa, d0_mode):
    x, xa = inflation(kappa**2, seed=11)
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), fe_check=False,
                          d0_mode=d0_mode)
    res = run(x, xa, opts, d0=SCENE["d0"])
    assert res.model == "screened" and res.p_value < 0.01
    assert abs(res.fit.kappa / kappa - 1) < 0.05
    assert abs(res.dipole.kappa / kappa - 1) < 0.10
    assert abs(res.kappa / kappa - 1) < 0.05
    assert res.fit.chi2_dof["screened"] < 1.5
    assert res.fit.chi2_dof["elastic"] > 3


def test_localised_data_is_not_forced_into_eq2():
    x, xa = inflation(-(0.02**2), seed=3)
    res = run(x, xa)
    assert res.model == "localised"
    assert res.kappa is None and res.kappa2 < 0
    assert abs(math.sqrt(-res.fit.kappa2) / 0.02 - 1) < 0.05
    chi = res.fit.chi2_dof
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
    res = K.estimate_kappa(x, d_r[:, None] * x / r[:, None], r_in=r_in, r_out=r_out,
                           centre=(0, 0), options=FAST)
    assert res.model == "elastic_compliant"
    assert res.kappa == 0.0


def test_elastic_data_is_elastic_in_most_seeds():
    verdicts = [run(*inflation(0.0, n=40000, seed=100 + s)).model for s in range(12)]
    assert verdicts.count("elastic") >= 11, verdicts


def test_exact_data_gives_exact_kappa_both_ways():
    x, xa = inflation(0.023**2, seed=1, noise=0.0, rotation=0.0)
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), d0_mode="fixed",
                          fe_check=False)
    res = run(x, xa, opts, d0=SCENE["d0"], centre=(0, 0))
    assert res.fit.kappa == pytest.approx(0.023, rel=1e-6)
    # The dipole ratio uses bin means of a curved profile: second-order binning error.
    assert res.dipole.kappa == pytest.approx(0.023, rel=2e-3)


def test_fitter_handles_resonance_poles_with_fixed_amplitude():
    """κ right at the first resonance's shoulder (paper: 0.023 vs κ₁ = 0.02233)."""
    x, xa = inflation(0.0226**2, seed=2)
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), d0_mode="fixed",
                          fe_check=False)
    assert run(x, xa, opts, d0=SCENE["d0"]).fit.kappa == pytest.approx(0.0226, rel=0.01)


# --- units and translation -------------------------------------------------------------

@pytest.fixture(scope="module")
def screened_run():
    x, xa = inflation(0.023**2, n=40000, seed=4)
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(0.0, 5.0), node_offsets=(-1.0, 1.0),
                          fe_check=False)
    return x, xa - x, opts, K.estimate_kappa(x, xa - x, **RADII, options=opts)


@pytest.mark.parametrize("scale,shift", [(1.0, (172.0, 172.0)), (1 / 172.0, (0.0, 0.0)),
                                         (10.0, (0.0, 0.0)), (0.37, (-5.0, 1e3))])
def test_result_is_invariant_under_unit_change_and_translation(screened_run, scale, shift):
    """Data in other units (r_out = 1, ×10) or with the box corner at the origin give the
    same verdict, κ·length, p-values and scans, with the centre fitted each time."""
    x, d, opts, ref = screened_run
    got = K.estimate_kappa(x * scale + np.array(shift), d * scale, r_in=5.0 * scale,
                           r_out=172.0 * scale, options=opts)
    assert got.model == ref.model == "screened"
    assert got.kappa * scale == pytest.approx(ref.kappa, rel=1e-6)
    assert got.kappa2_err / scale**-2 == pytest.approx(ref.kappa2_err, rel=1e-5)
    assert got.dipole.kappa2 / scale**-2 == pytest.approx(ref.dipole.kappa2, rel=1e-6)
    assert got.p_value == ref.p_value and got.fit.bins == ref.fit.bins
    assert np.allclose(got.scene.centre, np.array(ref.scene.centre) * scale + shift,
                       rtol=0, atol=1e-9 * max(1.0, scale * 172))
    assert got.scene.spacing / scale == pytest.approx(ref.scene.spacing, rel=1e-12)
    assert [s.model for s in got.range_scan] == [s.model for s in ref.range_scan]
    assert [s.r_out / scale for s in got.node_scan] == pytest.approx(
        [s.r_out for s in ref.node_scan], rel=1e-12)


def test_default_lengths_follow_the_mean_spacing(screened_run):
    x, d, opts, ref = screened_run
    s = ref.scene.spacing
    assert s == pytest.approx(K.mean_spacing(x), rel=1e-12)
    assert ref.fit.range == pytest.approx([5.0 + 2 * s, 172.0 - s])
    assert [e.r_min for e in ref.range_scan] == pytest.approx([5.0 + 2 * s, 5.0 + 7 * s])
    assert [e.r_out for e in ref.node_scan] == pytest.approx([172.0 - s, 172.0 + s])
    assert ref.dipole.bin_width == pytest.approx(0.9 * s, rel=0.02)


def test_node_scan_moves_kappa_with_the_node(screened_run):
    """Eq. 2 shapes depend on κ r_out: a node further out needs a smaller κ."""
    _, _, _, ref = screened_run
    inner, outer = ref.node_scan
    assert inner.model == outer.model == "screened"
    assert inner.kappa2 > ref.fit.kappa2 > outer.kappa2


# --- selection of particles ---------------------------------------------------------------


# --- goodness of fit -----------------------------------------------------------------------

def bulged(seed, sectors, amplitude=0.8):
    """Elastic data plus a radial bulge mid-system in the given angular sectors (of 16)."""
    x, xa = inflation(0.0, n=80000, seed=seed)
    r = np.hypot(x[:, 0], x[:, 1])
    th = np.arctan2(x[:, 1], x[:, 0])
    sector = np.floor((th + np.pi) / (2 * np.pi) * 16).astype(int) % 16
    bump = np.where(np.isin(sector, sectors), amplitude * np.sin(np.pi * (r - 5) / 167) ** 8,
                    0.0)
    return x, xa + (bump / r)[:, None] * x


def test_no_model_fits_is_said():
    """A bulge in every direction that none of the four models has: 'no_fit', not
    'elastic', with κ and κ² null and the chosen model named."""
    res = run(*bulged(21, list(range(16)), 0.1), centre=(0, 0))
    assert res.model == "no_fit" and res.kappa is None and res.kappa2 is None
    assert res.goodness_p < K.NO_FIT_P and res.best_model in K.MODELS


def test_elastic_verdict_passes_the_goodness_of_fit():
    res = run(*inflation(0.0, n=40000, seed=31))
    assert res.model == "elastic" and res.goodness_p > K.NO_FIT_P
    assert all(np.isfinite(r.kappa2) for r in res.sectors.rows)
    assert res.sectors.heterogeneity.chi2_dof < 1.2  # white noise: homogeneous


# --- sector-correlated noise ---------------------------------------------------------------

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
    """The bin-independent χ² would call this significant; the null-world sector
    bootstrap carries the correlated scatter and does not."""
    x, xa = sector_noise_inflation(13, 0.1, taper=True)
    opts = K.KappaOptions(bootstrap=200, fe_check=False, exclude_layers=(0.0, 5.0),
                          node_offsets=())
    res = run(x, xa, opts, centre=(0, 0))
    fits = K.ProfileFitter(res.profile.edges, 5.0, 172.0).fit(
        np.array(res.profile.d_r), np.array(res.profile.d_r_err))
    from scipy import stats
    naive = stats.chi2.sf(fits["elastic"].chi2 - fits["screened"].chi2, 1)
    assert naive < 1e-3  # an independent-bins likelihood ratio says screened
    assert res.best_model in ("elastic", "elastic_compliant"), res.fit.p_values
    assert [s.model for s in res.range_scan] == [res.best_model] * 2
    # goodness of fit: the plain chi2 (independent bins) rejects the right model, the
    # null-world one does not
    assert res.fit.goodness_p[res.best_model] < 1e-6
    assert res.model == res.best_model and res.goodness_p > 0.01


# --- FE cross-check, injection, bad input ---------------------------------------------------


@pytest.mark.parametrize("args,kw,name", [
    ((), dict(r_in=0.0), "r_in"),
    ((), dict(options=K.KappaOptions(r_min=100.0, r_max=50.0)), "r_min/r_max"),
    ((), dict(options=K.KappaOptions(bins=40)), "bins"),
    ((), dict(mask=np.ones(5, bool)), "mask"),
    ((), dict(centre=(1.0,)), "centre"),
    ((), dict(options=K.KappaOptions(d0_mode="fixed")), "d0"),
    ((), dict(mask=np.zeros(200, bool)), "r_in/r_out"),
])
def test_bad_inputs(args, kw, name):
    x, xa = inflation(0.0, n=200, seed=0)
    with pytest.raises(ParameterError) as info:
        K.estimate_kappa(x, xa - x, **{**RADII, **kw})
    assert info.value.name == name


def test_bad_arrays():
    x, xa = inflation(0.0, n=200, seed=0)
    with pytest.raises(ParameterError, match="displacements"):
        K.estimate_kappa(x, (xa - x)[:-1], **RADII)
    with pytest.raises(ParameterError, match="positions"):
        K.estimate_kappa(x[:, :1], xa - x, **RADII)


# --- neighbouring sectors correlated: circular blocks ---------------------------------------

def _neighbour_correlated(seed, amplitude=0.3):
    """Elastic data plus a radial offset per sector that is a circular moving average
    over 4 adjacent sectors (lag-1 correlation 0.75 between neighbours)."""
    rng = np.random.default_rng(seed)
    x, xa = inflation(0.0, seed=seed)
    r = np.hypot(x[:, 0], x[:, 1])
    sector = ((np.arctan2(x[:, 1], x[:, 0]) + np.pi) / (2 * np.pi) * 16).astype(int) % 16
    e = rng.standard_normal(16)
    amp = amplitude * sum(np.roll(e, k) for k in range(4)) / 2
    bump = amp[sector] * np.sin(np.pi * (r - 5) / 167) ** 2 * (1 - (r - 5) / 167)
    return x, xa + (bump / r)[:, None] * x


def test_white_sectors_keep_the_iid_bootstrap_and_correlated_ones_get_blocks():
    """White noise: the block chosen is 1 and the result is the i.i.d. rule's, bit for
    bit.  Neighbour-correlated sector noise (8 seeds; the lag-1 correlation of 16 values
    is itself noisy, so not every seed): blocks of 2 in at least 6, and there a κ² error
    larger than the i.i.d. rule's (which treats the 16 sectors as independent)."""
    opts = K.KappaOptions(bootstrap=200, exclude_layers=(), node_offsets=(), fe_check=False,
                          resolution=False, graded=False)
    x, xa = inflation(0.0, seed=3)
    auto, iid = run(x, xa, opts), run(x, xa, K.KappaOptions(**{**opts.__dict__, "sector_block": 1}))
    assert auto.fit.sector_block.block == 1 and auto.fit.sector_block.rule == "auto"
    assert auto.fit.p_value == iid.fit.p_value and auto.kappa2_err == iid.kappa2_err
    fields = [_neighbour_correlated(seed) for seed in range(8)]
    blocks = [run(x, xa, opts).fit.sector_block for x, xa in fields]
    assert sum(b.block == 2 for b in blocks) >= 6, blocks
    assert np.mean([b.lag1_correlation for b in blocks]) > 0.3
    for (x, xa), b in list(zip(fields, blocks))[:3]:
        if b.block == 2:
            auto, iid = run(x, xa, opts), run(x, xa, K.KappaOptions(**{**opts.__dict__,
                                                                     "sector_block": 1}))
            assert auto.fit.kappa2_err > 1.1 * iid.fit.kappa2_err
