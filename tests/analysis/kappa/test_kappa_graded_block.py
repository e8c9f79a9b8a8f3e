"""The graded and two-zone models tested against Eq. 1 (screening.analysis.kappa.graded_block):
recovery of manufactured truths in the measured noise, and the false-positive rate."""

import math

import numpy as np
import pytest
from scipy import stats

from screening.analysis import coarse
from screening.analysis.kappa.bootstrap import Replicates, profiles_many, sector_draws
from screening.analysis.kappa.fitting import floor_errors
from screening.analysis.kappa.graded import GradedFitter, power_law_shape, two_zone_shape
from screening.analysis.kappa.graded_block import graded_block
from screening.analysis.kappa.models import ProfileFitter
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for
from screening.continuum.material import Material
from screening.continuum.radial import solve_radial


class Synthetic:
    """Binned synthetic profiles with the measured noise (N = 45 000 scene), analysed by
    the graded block on the estimator's bootstrap draws."""

    def __init__(self, n=45000, pressure=None):
        self.n = n
        self.r_in, self.r_out = scene_for(n)
        self.fine, self.group = default_binning(self.r_in, self.r_out, 1.01)
        self.edges = self.fine[::self.group]
        self.eq1 = ProfileFitter(self.edges, self.r_in, self.r_out).eq1
        self.fitter = GradedFitter(self.edges, self.r_in, self.r_out, pressure=pressure)

    def run(self, profile, seed, alpha=0.01, bootstrap=200, sectors=16):
        e, s, _ = binned_sums(0.0, self.n, self.r_in, self.r_out, self.fine, self.group,
                              seed=seed, profile=profile, sectors=sectors)
        prof = coarse.profile_from_sums(e, *s)
        draws = sector_draws(sectors, bootstrap, seed)
        draws = draws[Replicates(draws, {"f": (e, s)}, {"f": 2}).valid]
        Y, E = profiles_many(draws, *s)
        return graded_block(self.fitter, prof.d_r, floor_errors(prof.d_r, prof.d_r_err), self.eq1,
                            Y, floor_errors(Y, E), None, sectors, alpha)


@pytest.mark.parametrize("alpha", [0.5, -1.0])
def test_power_law_exponent_is_recovered_within_its_error(syn, alpha):
    """Manufactured graded media in the measured noise: alpha within 3 of its bootstrap
    errors in every seed, the errors not too small on average, and graded_power preferred
    over Eq. 1."""
    z, pref = [], []
    for seed in range(5):
        g = syn.run(lambda r: 1.25 * power_law_shape(alpha, syn.r_in, syn.r_out, r), seed)
        row = g.fits["graded_power"]
        z.append((row.alpha - alpha) / row.alpha_err)
        pref.append(row.preferred)
    assert np.all(np.abs(z) < 3) and np.mean(np.square(z)) < 2.5, z
    assert all(pref)


@pytest.mark.parametrize("r_p, ratio", [(20.0, 0.3), (40.0, 0.5)])
def test_two_zone_core_is_recovered_within_its_error(syn, r_p, ratio):
    for seed in range(4):
        g = syn.run(lambda r: 1.25 * two_zone_shape(r_p, ratio, syn.r_in, syn.r_out, r), seed)
        row = g.fits["two_zone"]
        assert abs(row.r_p - r_p) < 3 * row.r_p_err, (seed, row)
        assert abs(math.log(row.ratio / ratio)) < 3 * math.log(row.ratio_err_factor)
        assert row.preferred and row.chi2_dof < 2.0


def test_pressure_graded_medium_is_recognised_and_fits():
    """Data from the radial solver for moduli ~ P^(1/3), P ~ r^-2 (the elastic stress
    decay): the graded_pressure model, with no shape parameter, fits (chi2/dof ~ 1) and is
    preferred over Eq. 1; it is the power law alpha = 2/3."""
    s = Synthetic()
    rt = np.linspace(s.r_in, s.r_out, 200)
    s.fitter = GradedFitter(s.edges, s.r_in, s.r_out, pressure=(rt, (rt / s.r_in) ** -2.0))
    g = lambda x: (x / s.r_in) ** (-2.0 / 3.0)  # noqa: E731
    f = solve_radial(s.r_in, s.r_out, 1.25, material=Material(lam=g, mu=g), tol=1e-10)
    out = s.run(f.displacement, 7)
    assert out.fits["graded_pressure"].preferred and out.fits["graded_pressure"].chi2_dof < 1.6
    power = out.fits["graded_power"]
    assert power.alpha == pytest.approx(2 / 3, abs=3 * power.alpha_err)


def test_false_positive_rate_on_eq1_data_is_alpha_within_its_binomial_band(syn):
    """Eq. 1 data, 50 seeds at alpha = 0.1: graded_power and two_zone are each preferred
    over Eq. 1 as often as the 99.9 % band of Binomial(50, 0.1) allows."""
    rows = [syn.run(None, 900 + s, alpha=0.1, bootstrap=40) for s in range(50)]
    lo, hi = stats.binom.interval(0.999, 50, 0.1)
    for m in ("graded_power", "two_zone"):
        k = sum(r.fits[m].preferred for r in rows)
        assert lo <= k <= hi, (m, k, (lo, hi))
