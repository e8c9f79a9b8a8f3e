"""Graded materials in the radial model: closed forms and manufactured solutions.

Truth is independent of the solver: power-law moduli have exact power-law
solutions; manufactured solutions get their body force from the expanded
(non-conservative) strong form with hand-derived coefficient derivatives, while
the solver collocates the flux form without any coefficient derivative.
"""

import math
import time

import numpy as np
import pytest

from screening.errors import ParameterError, ResonanceError
from screening.continuum.material import Material, tabulated
from screening.continuum.radial import solve_radial
from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution

R_IN, R_OUT, D0 = 5.0, 172.0, 1.25
K1 = resonances(R_IN, R_OUT, 1)[0]


def _maxrel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _power_law(r_in, r_out, d0, alpha, nu, g0, load):
    r"""Exact profile for lam = nu M0 (r/r_in)^alpha, M = M0 (r/r_in)^alpha (radial),
    Gamma = g0 M0 (r/r_in)^alpha / r_in^2 (r/r_in)^-2; f = A r^p1 + B r^p2."""
    if load == "rotation":
        # mu (g'' + g'/r - g/r^2) + mu' (g' - g/r) + Gamma g = 0, mu = mu0 x^alpha:
        # p^2 + alpha p - (1 + alpha) + g0 = 0
        c = -(1 + alpha) + g0
    else:
        # M f'' + (M' + M/r) f' + (lam'/r - M/r^2 + Gamma) f = 0:
        # p^2 + alpha p + alpha nu - 1 + g0 = 0
        c = alpha * nu - 1 + g0
    disc = alpha**2 - 4 * c
    assert disc > 0
    p1, p2 = (-alpha + math.sqrt(disc)) / 2, (-alpha - math.sqrt(disc)) / 2
    # x = r / r_in: f = A x^p1 + B x^p2, f(1) = d0, f(X) = 0
    X = r_out / r_in
    B = d0 / (1 - X ** (p2 - p1))
    A = d0 - B

    def f(r):
        x = np.asarray(r) / r_in
        return A * x**p1 + B * x**p2

    return f


def _power_material(r_in, alpha, nu, g0, load):
    """Moduli ~ x^alpha, x = r / r_in, Gamma = g0 x^alpha / r^2 (rotation: mu = x^alpha,
    lam = 0.4 x^alpha; radial: M = x^alpha, lam = nu M, mu = (1 - nu) M / 2)."""
    x = lambda r: (np.asarray(r) / r_in) ** alpha  # noqa: E731
    gamma = lambda r: g0 * x(r) / np.asarray(r) ** 2  # noqa: E731
    if load == "rotation":
        return Material(lam=lambda r: 0.4 * x(r), mu=x, gamma=gamma)
    return Material(lam=lambda r: nu * x(r), mu=lambda r: 0.5 * (1 - nu) * x(r),
                    gamma=gamma)


POWER = {
    # alpha, nu = lam/M, g0 = Gamma r^2/M, load
    "moduli ~ r^-1/2 (stiff near hole)": (-0.5, 1 / 3, 0.0, "radial"),
    "moduli ~ r^1": (1.0, 0.2, 0.0, "radial"),
    "moduli ~ r^-1/3, Gamma < 0": (-1 / 3, 0.5, -0.3, "radial"),
    "rotation, mu ~ r^-1/2": (-0.5, 1 / 3, 0.0, "rotation"),
}


@pytest.mark.parametrize("name", POWER)
def test_power_law_closed_form(name):
    alpha, nu, g0, load = POWER[name]
    mat = _power_material(R_IN, alpha, nu, g0, load)
    exact = _power_law(R_IN, R_OUT, D0, alpha, nu, g0, load)
    f = solve_radial(R_IN, R_OUT, D0, material=mat, load=load, tol=1e-12, require=1e-11)
    r = np.geomspace(R_IN, R_OUT, 3001)
    err = _maxrel(f.displacement(r), exact(r))
    assert err < 1e-10
    assert err <= 10 * f.error_estimate + 1e-14
    # and it is not the homogeneous answer (the test can tell them apart)
    hom = RadialSolution(R_IN, R_OUT, D0, 0.0, load=load).displacement(r)
    assert _maxrel(hom, exact(r)) > 1e-2
    assert np.max(np.abs(f.residual(r[1:-1]))) < 1e-8 * np.max(np.abs(exact(r) / r**2))


# manufactured solution: smooth moduli, a screened Gamma(r) of both signs, and a
# profile with the right boundary values; b(r) from the expanded strong form
def _manufactured(r_in, r_out, d0, load, g_amp):
    L = r_out - r_in
    w = 2 * math.pi / L

    def f(r):
        t = (r - r_in) / L
        return d0 * (1 - t) * (np.cos(3 * t) + t**2)

    def fp(r):
        t = (r - r_in) / L
        c, s = np.cos(3 * t), np.sin(3 * t)
        return d0 / L * (-(c + t**2) + (1 - t) * (-3 * s + 2 * t))

    def fpp(r):
        t = (r - r_in) / L
        c, s = np.cos(3 * t), np.sin(3 * t)
        return d0 / L**2 * (-2 * (-3 * s + 2 * t) + (1 - t) * (-9 * c + 2))

    lam = lambda r: 1.0 + 0.5 * np.sin(w * r)
    lamp = lambda r: 0.5 * w * np.cos(w * r)
    mu = lambda r: 2.0 + np.exp(-r / L)
    mup = lambda r: -np.exp(-r / L) / L
    gam = lambda r: g_amp * np.cos(w * r) / L**2

    def body(r):
        F, F1, F2 = f(r), fp(r), fpp(r)
        if load == "rotation":
            return -(mu(r) * (F2 + F1 / r - F / r**2) + mup(r) * (F1 - F / r)
                     + gam(r) * F)
        M, Mp = lam(r) + 2 * mu(r), lamp(r) + 2 * mup(r)
        return -(M * F2 + (Mp + M / r) * F1 + (lamp(r) / r - M / r**2 + gam(r)) * F)

    return Material(lam=lam, mu=mu, gamma=gam), body, f, fp


@pytest.mark.parametrize("load", ["radial", "rotation"])
@pytest.mark.parametrize("r_in,g_amp", [(5.0, 3.0), (5.0, -20.0), (0.9 * R_OUT, 3.0),
                                        (1e-3, 3.0)])
def test_manufactured_solution(load, r_in, g_amp):
    mat, body, exact, dexact = _manufactured(r_in, R_OUT, D0, load, g_amp)
    f = solve_radial(r_in, R_OUT, D0, material=mat, load=load, body_force=body,
                     tol=1e-12, require=1e-11)
    r = np.geomspace(r_in, R_OUT, 4001)
    err = _maxrel(f.displacement(r), exact(r))
    assert err < 1e-10, (f.n, err)
    assert err <= 10 * f.error_estimate + 1e-14
    # f' = f_s / r in the log variable: near a tiny r_in the absolute error of f_s
    # is divided by r, which costs digits (measured 6e-8 at r_in = 1e-3)
    assert _maxrel(f.derivative(r), dexact(r)) < (1e-9 if r_in >= 1 else 1e-7)
    # the body force matters: without it the answer is far off
    g = solve_radial(r_in, R_OUT, D0, material=mat, load=load, tol=1e-10)
    assert _maxrel(g.displacement(r), exact(r)) > 1e-3


@pytest.mark.parametrize("delta", [0.01, -0.01])
def test_constant_callables_match_closed_form_near_resonance(delta):
    k2 = ((1 + delta) * K1) ** 2
    mat = Material(lam=lambda r: 0 * r + 1.0, mu=lambda r: 0 * r + 0.5,
                   gamma=lambda r: 0 * r + 2.0 * k2)
    f = solve_radial(R_IN, R_OUT, D0, material=mat, tol=1e-12, require=1e-10)
    th = RadialSolution(R_IN, R_OUT, D0, k2)
    r = np.geomspace(R_IN, R_OUT, 2001)
    err = _maxrel(f.displacement(r), th.displacement(r))
    assert err < 1e-10
    # the resonance floor keeps the estimate above the amplified rounding error
    assert err <= f.error_estimate
    assert f.material is mat and f.kappa2 is None


def test_graded_resonance_raises():
    mat = Material(lam=lambda r: 0 * r + 1 / 3, mu=lambda r: 0 * r + 1 / 3,
                   gamma=lambda r: 0 * r + K1**2)
    with pytest.raises(ResonanceError):
        solve_radial(R_IN, R_OUT, D0, material=mat)


def test_homogeneous_material_uses_the_ode():
    mat = Material(lam=1.0, mu=0.5, gamma=2 * 0.023**2)
    f = solve_radial(R_IN, R_OUT, D0, material=mat)
    assert f.kappa2 == pytest.approx(0.023**2) and not f.graded
    g = solve_radial(R_IN, R_OUT, D0, material=mat, load="rotation")
    assert g.kappa2 == pytest.approx(2 * 0.023**2 / 0.5)


def test_speed_smooth_profile():
    mat = Material(lam=lambda r: (r / R_IN) ** -0.5, mu=lambda r: (r / R_IN) ** -0.5,
                   gamma=lambda r: 0.023**2 * (r / R_IN) ** -0.5)
    solve_radial(R_IN, R_OUT, D0, material=mat)  # warm-up
    best = math.inf
    for _ in range(5):
        t = time.perf_counter()
        f = solve_radial(R_IN, R_OUT, D0, material=mat, tol=1e-12, require=1e-10)
        best = min(best, time.perf_counter() - t)
    assert f.error_estimate <= 1e-10
    # target 10 ms (measured ~4 ms idle); generous under the shared load
    assert best < 0.05


def test_tabulated_profile():
    rt = np.geomspace(R_IN, R_OUT, 400)
    mu = lambda r: (r / R_IN) ** -0.5
    exact = solve_radial(R_IN, R_OUT, D0, material=Material(lam=mu, mu=mu))
    tab = tabulated(rt, mu(rt), name="mu")
    # a spline is only C^2: convergence is algebraic, so ask a tol the table allows
    f = solve_radial(R_IN, R_OUT, D0, material=Material(lam=tab, mu=tab), tol=1e-9)
    r = np.geomspace(R_IN, R_OUT, 1001)
    # spline error O(dr^4) on 400 geometric radii: ~1e-8, far below the elastic
    # difference, and far above the solver's own error
    err = _maxrel(f.displacement(r), exact.displacement(r))
    assert 1e-14 < err < 1e-6
    with pytest.raises(ParameterError, match="mu"):
        tab(np.array([R_IN / 2]))
    with pytest.raises(ParameterError, match="mu"):
        solve_radial(R_IN / 2, R_OUT, D0, material=Material(lam=tab, mu=tab))
    with pytest.raises(ParameterError, match="increasing"):
        tabulated(rt[::-1], mu(rt))


def test_bad_graded_input():
    with pytest.raises(ParameterError, match="^mu"):
        solve_radial(R_IN, R_OUT, D0, material=Material(mu=lambda r: 1 - r / 100))
    with pytest.raises(ParameterError, match="^lam"):
        solve_radial(R_IN, R_OUT, D0, material=Material(lam=lambda r: -2 + 0 * r))
    with pytest.raises(ParameterError, match="vectorised"):
        solve_radial(R_IN, R_OUT, D0, material=Material(mu=lambda r: np.ones(3)))
    with pytest.raises(ParameterError, match="kappa2"):
        solve_radial(R_IN, R_OUT, D0, 0.01, material=Material(mu=lambda r: 1 + 0 * r))
    with pytest.raises(ParameterError, match="material"):
        solve_radial(R_IN, R_OUT, D0, body_force=lambda r: r)
    with pytest.raises(ParameterError, match="kappa2"):
        _ = Material(mu=lambda r: 1 + 0 * r).kappa2


# --------------------------------------------------------------------------- 2D FEM
def _radial_vector(f, load):
    def exact(x):
        r = np.hypot(x[0], x[1])
        v = f(np.clip(r, 1.0, 3.0))
        if load == "rotation":
            return np.array([-v * x[1] / r, v * x[0] / r])
        return np.array([v * x[0] / r, v * x[1] / r])

    return exact


@pytest.mark.parametrize("load", ["radial", "rotation"])
def test_fem2d_graded_against_power_law(load):
    from screening.fem import solver as fem
    from screening.fem.loads import radial_load, rotation_load
    from screening.fem import mesh

    alpha, nu, g0 = -0.5, 1 / 3, -0.3
    mat = _power_material(1.0, alpha, nu, g0, load)
    exact = _radial_vector(_power_law(1.0, 3.0, 0.2, alpha, nu, g0, load), load)
    drive = radial_load(0.2) if load == "radial" else rotation_load(0.2)
    errs, hs = [], [2 * math.pi / 16, 2 * math.pi / 32]
    for h in hs:
        s = fem.solve(mesh.annulus(1.0, 3.0, h, geometry=3), 3, mat, drive)
        errs.append(s.errors(exact)["l2_rel"])
    # P3 isoparametric: O(h^4) with graded coefficients too
    assert errs[-1] < 1e-5
    assert math.log(errs[0] / errs[1]) / math.log(2) > 3.6


def test_scene_graded_fem2d_agrees_with_radial():
    from screening.scene.scene import Scene
    from screening.scene.solve import solve

    mat = Material(lam=lambda r: (r / 5.0) ** -0.5, mu=lambda r: 0.5 * (r / 5.0) ** -0.5,
                   gamma=lambda r: 4e-4 * (r / 5.0) ** -0.5)
    sc = Scene(5.0, 60.0, 1.25, material=mat, tol=1e-5)
    rad = solve(sc)
    fe = solve(sc, model="fem2d")
    assert rad.model == "radial" and fe.model == "fem2d"
    assert fe.error_estimate <= 1e-5 and "radial model" in fe.error_kind
    r = np.array([6.0, 20.0, 50.0])
    assert np.allclose(fe.profile(r), rad.profile(r), rtol=0, atol=1e-5 * 1.25 * 10)
    # and the graded answer is not the homogeneous one at r_in's moduli
    hom = solve(Scene(5.0, 60.0, 1.25, material=Material(lam=1.0, mu=0.5, gamma=4e-4)))
    assert np.max(np.abs(hom.profile(r) - rad.profile(r))) > 1e-2
