"""Closed-form theory against 50-digit mpmath references on every hard case."""

import math

import numpy as np
import pytest

from screening.errors import ParameterError, ResonanceError
from screening.continuum.resonances import resonance_determinant, resonances
from screening.continuum.theory import RadialSolution, radial_displacement

from tests import reference

R_OUT = 172.0
D0 = 1.25


def max_rel_error(value, ref):
    return np.max(np.abs(value - ref)) / np.max(np.abs(ref))


def radii(r_in, r_out, n=17):
    # Both ends, Chebyshev-clustered interior (the solution varies fastest near r_in).
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n)))
    r = r_in + (r_out - r_in) * x
    r[0], r[-1] = r_in, r_out
    return r


def off_resonance(r_in, r_out, kappa, rel=2e-3):
    """Move κ > 0 away from every resonance by at least ``rel`` (relative)."""
    if kappa <= 0:
        return kappa
    res = resonances(r_in, r_out, 1)
    if kappa < 0.5 * res[0]:
        return kappa
    n = int(kappa * (r_out - r_in) / math.pi) + 3
    res = resonances(r_in, r_out, n)
    nearest = res[np.argmin(np.abs(res / kappa - 1))]
    if abs(kappa / nearest - 1) < rel:
        kappa = nearest * (1 + 2 * rel)
    return kappa


GRID = [(ratio, kr, sign)
        for ratio in (1e-4, 0.03, 0.5, 0.95, 0.999)
        for kr in (1e-300, 1e-12, 1e-3, 0.5, 3.9, 20.0, 200.0, 1000.0)
        for sign in (1, -1)]


@pytest.mark.parametrize("ratio,kr,sign", GRID)
def test_profile_and_divergence_match_50_digit_reference(ratio, kr, sign):
    r_in = ratio * R_OUT
    kappa = off_resonance(r_in, R_OUT, kr / R_OUT) if sign > 0 else kr / R_OUT
    kappa2 = sign * kappa**2
    r = radii(r_in, R_OUT)
    sol = RadialSolution(r_in, R_OUT, D0, kappa2)
    d_ref, div_ref = reference.profile(r, r_in, R_OUT, D0, kappa2)
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        d, div = sol.displacement(r), sol.divergence(r)
    assert max_rel_error(d, d_ref) <= 1e-12
    assert max_rel_error(div, div_ref) <= 1e-12


@pytest.mark.parametrize("kr", [0.0, 1e-3, 1.0, 50.0, 1000.0])
@pytest.mark.parametrize("sign", [1, -1])
def test_thin_annulus(kr, sign):
    r_in = (1 - 1e-6) * R_OUT
    kappa2 = sign * (kr / R_OUT) ** 2
    r = radii(r_in, R_OUT)
    d_ref, div_ref = reference.profile(r, r_in, R_OUT, D0, kappa2)
    sol = RadialSolution(r_in, R_OUT, D0, kappa2)
    assert max_rel_error(sol.displacement(r), d_ref) <= 1e-9
    assert max_rel_error(sol.divergence(r), div_ref) <= 1e-9


@pytest.mark.parametrize("qr", [50.0, 300.0, 1000.0])
def test_imaginary_kappa_large_q_does_not_overflow(qr):
    r = radii(5.0, R_OUT, 33)
    sol = RadialSolution(5.0, R_OUT, D0, -(qr / R_OUT) ** 2)
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        d = sol.displacement(r)
        div = sol.divergence(r)
    assert np.all(np.isfinite(d)) and np.all(np.isfinite(div))
    d_ref, _ = reference.profile(r, 5.0, R_OUT, D0, -(qr / R_OUT) ** 2)
    assert max_rel_error(d, d_ref) <= 1e-12
    # monotone, exponentially localised, positive
    assert np.all(np.diff(d) <= 0) and np.all(d >= 0)


def test_kappa_zero_is_eq1_and_limit_is_continuous():
    r_in = 5.0
    r = radii(r_in, R_OUT)
    eq1 = D0 * r_in * (r**2 - R_OUT**2) / (r * (r_in**2 - R_OUT**2))
    np.testing.assert_allclose(radial_displacement(r, r_in, R_OUT, D0, 0.0), eq1,
                               rtol=1e-14, atol=1e-15)
    for kr in (1e-300, 1e-200, 1e-100, 1e-20, 1e-9):
        for sign in (1, -1):
            k2 = sign * (kr / R_OUT) ** 2
            d = radial_displacement(r, r_in, R_OUT, D0, k2)
            # The O(κ² r²) departure from Eq. 1 is below rounding for these κ.
            assert max_rel_error(d, eq1) <= 1e-13, (kr, sign)
    # Across κ² = 0 the change is smooth and O(κ²): symmetric in the sign of κ².
    h = (1e-4 / R_OUT) ** 2
    dp = radial_displacement(r, r_in, R_OUT, D0, h)
    dm = radial_displacement(r, r_in, R_OUT, D0, -h)
    np.testing.assert_allclose(dp - eq1, -(dm - eq1), rtol=1e-3, atol=1e-20)


def test_boundary_values_are_exact():
    for r_in, k2 in [(5.0, 0.023**2), (5.0, -0.05**2), (5.0, 0.0), (171.9, 1e-4), (0.0172, 1.0)]:
        d = RadialSolution(r_in, R_OUT, D0, k2).displacement([r_in, R_OUT])
        assert d[0] == D0 and d[1] == 0.0


@pytest.mark.parametrize("kappa2", [0.023**2, 0.0, -0.03**2, 0.5**2])
def test_ode_residual_and_derivative(kappa2):
    sol = RadialSolution(5.0, R_OUT, D0, kappa2)
    r = np.linspace(6.0, 170.0, 41)
    h = 1e-3
    f = sol.displacement(r)
    fp = sol.derivative(r)
    # derivative() against central differences of displacement()
    fd = (sol.displacement(r + h) - sol.displacement(r - h)) / (2 * h)
    np.testing.assert_allclose(fp, fd, atol=1e-7 * np.max(np.abs(fp)))
    fpp = (sol.derivative(r + h) - sol.derivative(r - h)) / (2 * h)
    residual = fpp + fp / r - f / r**2 + kappa2 * f
    scale = np.max(np.abs(fpp)) + np.max(np.abs(f / r**2)) + abs(kappa2) * np.max(np.abs(f))
    assert np.max(np.abs(residual)) <= 1e-6 * scale


@pytest.mark.parametrize("kappa2", [0.023**2, -0.03**2, 0.12**2])
def test_dipole_identity(kappa2):
    """∂r(∇·d) from differencing divergence() equals -κ² d, and the flux ratio is -κ²."""
    sol = RadialSolution(5.0, R_OUT, D0, kappa2)
    r = np.linspace(6.0, 170.0, 33)
    h = 1e-3
    grad = (sol.divergence(r + h) - sol.divergence(r - h)) / (2 * h)
    np.testing.assert_allclose(sol.divergence_gradient(r), grad,
                               atol=1e-7 * np.max(np.abs(grad)))
    np.testing.assert_allclose(sol.dipole_flux(r), 2 * np.pi * r * grad,
                               atol=1e-6 * np.max(np.abs(2 * np.pi * r * grad)))
    np.testing.assert_allclose(sol.displacement_flux(r), 2 * np.pi * r * sol.displacement(r),
                               rtol=1e-15)
    ratio = sol.dipole_ratio(r)
    ok = np.isfinite(ratio)
    assert ok.sum() >= len(r) - 2
    np.testing.assert_allclose(ratio[ok], -kappa2, rtol=1e-12)


def test_dipole_flux_of_eq1_is_zero_at_every_radius():
    for r_in in (5.0, 0.0172, 150.0):
        sol = RadialSolution(r_in, R_OUT, D0, 0.0)
        r = np.linspace(r_in, R_OUT, 1001)
        assert np.all(sol.dipole_flux(r) == 0.0)
        div = sol.divergence(r)
        assert np.all(div == div[0])  # ∇·d is constant for Eq. 1
        # Independent of the closed form: ∇·d = (r d)'/r by central differences
        # (exact up to rounding, r d_r being quadratic in r for Eq. 1).
        h = 1e-4 * (R_OUT - r_in)
        inside = (r - r_in > h) & (R_OUT - r > h)
        rr = r[inside]
        g = ((rr + h) * sol.displacement(rr + h) - (rr - h) * sol.displacement(rr - h)) / (2 * h * rr)
        np.testing.assert_allclose(g, div[inside], rtol=1e-8)


@pytest.mark.parametrize("r_in,r_out,n", [(5.0, 172.0, 1), (5.0, 172.0, 2), (0.0172, 172.0, 1),
                                          (5.0, 5000.0, 40), (100.0, 172.0, 3)])
@pytest.mark.parametrize("delta", [1e-3, 1e-6, 1e-9, 1e-12])
def test_near_resonance_accuracy(r_in, r_out, n, delta):
    kn = float(reference.resonance(resonances(r_in, r_out, n)[-1], r_in, r_out))
    for sign in (1, -1):
        kappa = kn * (1 + sign * delta)
        r = radii(r_in, r_out, 13)
        d_ref, _ = reference.profile(r, r_in, r_out, D0, kappa**2)
        d = RadialSolution(r_in, r_out, D0, kappa**2).displacement(r)
        assert max_rel_error(d, d_ref) <= 1e-14 / delta


@pytest.mark.parametrize("r_in,r_out", [(5.0, 172.0), (0.0172, 172.0), (5.0, 5000.0)])
def test_exactly_on_resonance_raises_naming_it(r_in, r_out):
    ks = resonances(r_in, r_out, 3)
    for n, k in enumerate(ks, start=1):
        for kk in (k, np.nextafter(k, 0), np.nextafter(k, 1)):
            with pytest.raises(ResonanceError) as info:
                RadialSolution(r_in, r_out, D0, kk**2)
            assert info.value.index == n
            assert f"resonance n={n}" in str(info.value)
            sol = RadialSolution(r_in, r_out, D0, kk**2, on_resonance="nan")
            assert sol.at_resonance
            assert np.all(np.isnan(sol.displacement([r_in, 0.5 * (r_in + r_out)])))
    # The rotational load resonates at the same κ_T and names κ_T.
    with pytest.raises(ResonanceError, match="kappa_T"):
        RadialSolution(r_in, r_out, D0, ks[0] ** 2, load="rotation")


def test_no_false_resonance_alarm_on_a_dense_scan():
    r_in, r_out = 5.0, 172.0
    ks = resonances(r_in, r_out, 60)
    scan = np.linspace(1e-6, ks[-1], 20000)
    far = np.min(np.abs(scan[:, None] / ks[None, :] - 1), axis=1) > 1e-10
    for k in scan[far][::7]:
        assert not RadialSolution(r_in, r_out, D0, k * k, on_resonance="nan").at_resonance


@pytest.mark.parametrize("kappa_t2", [0.0, 0.031**2, -0.02**2])
def test_rotational_load(kappa_t2):
    r_in = 5.0
    r = radii(r_in, R_OUT)
    sol = RadialSolution(r_in, R_OUT, D0, kappa_t2, load="rotation")
    d_ref, curl_ref = reference.profile(r, r_in, R_OUT, D0, kappa_t2)
    assert max_rel_error(sol.displacement(r), d_ref) <= 1e-12
    assert max_rel_error(sol.curl(r), curl_ref) <= 1e-12
    for zero in (sol.divergence(r), sol.dipole_flux(r), sol.displacement_flux(r)):
        assert np.all(zero == 0.0)
    assert np.all(RadialSolution(r_in, R_OUT, D0, kappa_t2).curl(r) == 0.0)


def test_vectorised_shapes():
    sol = RadialSolution(5.0, R_OUT, D0, 0.023**2)
    r = np.linspace(5, 172, 12).reshape(3, 4)
    for method in (sol.displacement, sol.derivative, sol.divergence, sol.dipole_flux,
                   sol.displacement_flux, sol.dipole_ratio):
        assert method(r).shape == (3, 4)
    assert np.ndim(sol.displacement(50.0)) == 0


@pytest.mark.parametrize("kwargs,name", [
    (dict(r_in=0.0), "r_in"), (dict(r_in=-1.0), "r_in"), (dict(r_in=172.0), "r_in"),
    (dict(r_in=200.0), "r_in"), (dict(r_in=float("nan")), "r_in"),
    (dict(r_out=float("inf")), "r_out"), (dict(d0=float("nan")), "d0"),
    (dict(kappa2=float("inf")), "kappa2"), (dict(load="shear"), "load"),
    (dict(on_resonance="ignore"), "on_resonance"),
])
def test_bad_parameters(kwargs, name):
    args = dict(r_in=5.0, r_out=R_OUT, d0=D0, kappa2=0.0) | kwargs
    with pytest.raises(ParameterError) as info:
        RadialSolution(**args)
    assert info.value.name == name


def test_bad_radii_and_counts():
    sol = RadialSolution(5.0, R_OUT, D0, 0.0)
    for bad in ([4.99], [172.01], [np.nan], [10.0, np.inf]):
        with pytest.raises(ParameterError, match=r"r: must lie in \[r_in, r_out\]"):
            sol.displacement(bad)
    for count in (0, -1, 1.5, True):
        with pytest.raises(ParameterError, match="count"):
            resonances(5.0, R_OUT, count)
    with pytest.raises(ParameterError, match="r_in"):
        resonance_determinant(0.1, 10.0, 5.0)
