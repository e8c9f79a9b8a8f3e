"""The 1D radial model against the closed forms, hard cases included."""

import time

import numpy as np
import pytest

from screening.errors import ParameterError, ResonanceError
from screening.continuum.radial import solve_radial
from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution

R_IN, R_OUT, D0 = 5.0, 172.0, 1.25
K1 = resonances(R_IN, R_OUT, 1)[0]


def _err(f, th, r):
    ref = th.displacement(r)
    return np.max(np.abs(f.displacement(r) - ref)) / np.max(np.abs(ref))


CASES = {
    "elastic": (R_IN, R_OUT, 0.0, "radial"),
    "paper kappa": (R_IN, R_OUT, 0.023**2, "radial"),
    "1% above resonance": (R_IN, R_OUT, (1.01 * K1) ** 2, "radial"),
    "1% below resonance": (R_IN, R_OUT, (0.99 * K1) ** 2, "radial"),
    "kappa r_out = 200": (R_IN, R_OUT, (200 / R_OUT) ** 2, "radial"),
    "q r_out = 50": (R_IN, R_OUT, -(50 / R_OUT) ** 2, "radial"),
    "thin annulus": (0.95 * R_OUT, R_OUT, 0.023**2, "radial"),
    "rotation": (R_IN, R_OUT, 3 * 0.023**2, "rotation"),
    "r_in -> 0": (1e-4, R_OUT, 0.023**2, "radial"),
}


@pytest.mark.parametrize("name", CASES)
def test_against_closed_form(name):
    r_in, r_out, k2, load = CASES[name]
    f = solve_radial(r_in, r_out, D0, k2, load=load, tol=1e-10)
    th = RadialSolution(r_in, r_out, D0, k2, load=load)
    r = np.geomspace(r_in, r_out, 3001)
    err = _err(f, th, r)
    assert err < 1e-10
    # the estimate bounds the error (truncation and resonance-amplified rounding)
    assert err <= f.error_estimate + 1e-14
    assert f.error_estimate <= 1e-10
    dref = th.derivative(r)
    assert np.max(np.abs(f.derivative(r) - dref)) < 1e-9 * np.max(np.abs(dref))
    assert np.allclose(f.dipole_flux(r), th.dipole_flux(r),
                       atol=1e-9 * np.max(np.abs(th.dipole_flux(r))) + 1e-300)
    # the spectral derivatives satisfy the ODE between the nodes
    scale = np.max(np.abs(th.displacement(r) / r**2))
    assert np.max(np.abs(f.residual(r[1:-1]))) < 1e-6 * scale


def test_reference_scene_speed():
    solve_radial(R_IN, R_OUT, D0, 0.023**2)  # warm-up
    best = min(_timed(lambda: solve_radial(R_IN, R_OUT, D0, 0.023**2, tol=1e-10))
               for _ in range(5))
    # target 10 ms; measured ~1 ms (benchmarks/results/fem.md); generous under load
    assert best < 0.05


def _timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def test_elastic_dipole_flux_is_zero():
    f = solve_radial(R_IN, R_OUT, D0, 0.0)
    assert np.all(f.dipole_flux(np.linspace(R_IN, R_OUT, 7)) == 0.0)
    # but the profile itself is Eq. 1, not zero
    assert f.divergence(10.0) == pytest.approx(
        RadialSolution(R_IN, R_OUT, D0).divergence(10.0), rel=1e-10)


def test_resonance_raises():
    with pytest.raises(ResonanceError):
        solve_radial(R_IN, R_OUT, D0, K1**2)


def test_unreachable_tol():
    with pytest.raises(ParameterError, match="tol"):
        solve_radial(R_IN, R_OUT, D0, 0.0, tol=1e-16)
    with pytest.raises(ParameterError, match="tol"):
        # 1e-4 from a resonance the rounding floor is ~1e-10: the estimate says so
        solve_radial(R_IN, R_OUT, D0, (1.0001 * K1) ** 2, tol=1e-12)


def test_bad_inputs():
    with pytest.raises(ParameterError, match="r_in"):
        solve_radial(0.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="load"):
        solve_radial(1.0, 2.0, 1.0, load="shear")
    with pytest.raises(ParameterError, match="variable"):
        solve_radial(1.0, 2.0, 1.0, variable="cubic")
    f = solve_radial(1.0, 2.0, 1.0)
    with pytest.raises(ParameterError, match="r"):
        f.displacement([0.5])


def test_fixed_degree_and_variables_agree():
    th = RadialSolution(R_IN, R_OUT, D0, 0.023**2)
    r = np.geomspace(R_IN, R_OUT, 500)
    for var in ("log", "linear"):
        f = solve_radial(R_IN, R_OUT, D0, 0.023**2, variable=var, tol=1e-11)
        assert _err(f, th, r) < 1e-10
    coarse = solve_radial(R_IN, R_OUT, D0, 0.023**2, n=8)
    assert coarse.error_estimate > 1e-4  # a poor fixed degree says so
