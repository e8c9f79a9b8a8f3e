r"""The 1D radial model of an axisymmetric scene (Chebyshev collocation).

For concentric circles, a radial load :math:`d_0\hat r` or a rotational load
:math:`d_0\hat\theta`, and a homogeneous isotropic material, the displacement is
:math:`f(r)\hat r` or :math:`f(r)\hat\theta` with

.. math::  f'' + f'/r - f/r^2 + \kappa^2 f = 0, \qquad f(r_{in}) = d_0,\;
           f(r_{out}) = 0,

:math:`\kappa^2 = \kappa_L^2` (radial) or :math:`\kappa_T^2` (rotation), either sign.
No 2D mesh is needed.

Discretisation.  Collocation at the :math:`N+1` Chebyshev–Lobatto points of a
variable :math:`s`: :math:`s = \ln r` when :math:`r_{out}/r_{in} > 4` (the elastic
:math:`A r + B/r` is entire in :math:`\ln r`, so points cluster where :math:`1/r`
varies fastest, and :math:`r_{in} \to 0` costs only :math:`\ln(r_{out}/r_{in})`),
otherwise :math:`s = r`.  In :math:`s = \ln r` the equation is
:math:`f_{ss} - f + \kappa^2 e^{2s} f = 0`.  Values between the points use the
barycentric formula (stable for any N).

Accuracy control.  ``N`` grows geometrically (×1.5 from 24) until two successive
solutions agree to ``tol`` in max norm relative to :math:`\max|f|`; the finer one is
returned with that difference as its error estimate (an upper bound in practice: the
coarser solution's error dominates it), floored by :math:`4\epsilon N A`, the
rounding error of the solve amplified by a resonance :math:`\kappa_n` nearby,
:math:`A = 1/\min_n|1-\kappa^2/\kappa_n^2|` (both resolutions share that error, so
their difference misses it).  ``N`` stops at 4096; a tol not met by then raises
:class:`~screening.errors.ParameterError` naming ``tol``.

Graded materials.  With :math:`\lambda(r), \mu(r), \Gamma(r)`
(:class:`screening.continuum.material.Material` with callables) there is no closed form.  The
radial load :math:`f\hat r` obeys, with :math:`M = \lambda + 2\mu`,

.. math::  \bigl(M f' + \lambda f/r\bigr)' + \frac{2\mu}{r}\Bigl(f' - \frac fr\Bigr)
           + \Gamma f + b = 0,

(the bracket is :math:`\sigma_{rr}`, the second term :math:`(\sigma_{rr} -
\sigma_{\theta\theta})/r`), and the rotational load :math:`g\hat\theta`

.. math::  \tau' + 2\tau/r + \Gamma g + b = 0, \qquad \tau = \sigma_{r\theta} =
           \mu\,(g' - g/r),

with an optional body force density :math:`b(r)` [force/area] along
:math:`\hat r` or :math:`\hat\theta`.  Both are collocated in this *flux form*
(a differentiation matrix applied to the nodal fluxes), so no derivative of the
coefficients is needed; constant coefficients reduce to the ODE above.  The
resonance floor uses :math:`A = 1/\min_n|1 - 1/t_n|` with :math:`t_n` the
generalised eigenvalues of (elastic operator, :math:`-\Gamma` part) on the first
resolution: the scalings of Γ at which the graded problem is singular (for a
homogeneous material :math:`t_n = \kappa_n^2/\kappa^2`, the formula above).
"""

from __future__ import annotations

import math
import time

import numpy as np

from screening.errors import ParameterError, ResonanceError, require_finite
from screening.blas import one_blas_thread
from screening.continuum.chebyshev import bary_weights, barycentric, chebyshev
from screening.continuum.graded_operator import dirichlet, graded_amplification, graded_operator
from screening.continuum.radial_field import RadialField
from screening.continuum.resonances import resonance_amplification
from screening.continuum.theory import RadialSolution

__all__ = ["solve_radial"]

_N_START = 24
_N_MAX = 4096
_EPS = np.finfo(float).eps


def _collocate(n, a, b, variable, kappa2, d0, clock):
    """Nodal f, f_s, f_ss on n+1 Chebyshev points of [a, b] in the variable s;
    ``clock`` accumulates the seconds spent building and solving."""
    t0 = time.perf_counter()
    x, D = chebyshev(n)
    s = 0.5 * (a + b) + 0.5 * (b - a) * x  # descending: s[0] = b (outer)
    D = D * (2.0 / (b - a))
    D2 = D @ D
    if variable == "log":
        L = D2 + np.diag(kappa2 * np.exp(2 * s) - 1.0)
    else:
        L = D2 + np.diag(1.0 / s) @ D + np.diag(kappa2 - 1.0 / s**2)
    # Dirichlet rows: s[-1] is r_in, s[0] is r_out
    L[0, :] = 0.0
    L[0, 0] = 1.0
    L[-1, :] = 0.0
    L[-1, -1] = 1.0
    rhs = np.zeros(n + 1)
    rhs[-1] = d0
    t1 = time.perf_counter()
    f = np.linalg.solve(L, rhs)
    fs = D @ f
    clock["assemble"] += t1 - t0
    clock["solve"] += time.perf_counter() - t1
    return s, np.vstack([f, fs, D @ fs])


def solve_radial(r_in, r_out, d0, kappa2=0.0, load="radial", tol=1e-12,
                 variable="auto", n=None, require=None, material=None, body_force=None):
    r"""Solve the radial ODE to ``tol`` (module docstring).

    Parameters
    ----------
    r_in, r_out : float
        Radii [length], ``0 < r_in < r_out``.
    d0 : float
        Inner displacement [length].
    kappa2 : float
        Signed :math:`\kappa^2` [1/length²] (:math:`\kappa_T^2` for rotation).
    load : {"radial", "rotation"}
    tol : float
        Target relative max-norm error, ``tol >= 1e-14``.
    variable : {"auto", "log", "linear"}
    n : int, optional
        Fixed degree (no adaptivity; the error estimate then compares with
        ``ceil(n / 1.5)``).
    require : float, optional
        Accept the best solution found if its estimate is below ``require`` (default
        ``tol``) when ``tol`` itself is out of reach: N stops growing once the
        estimate stalls (rounding plateau, e.g. next to a resonance).
    material : screening.continuum.material.Material, optional
        λ, μ, Γ (numbers or callables of r), replacing ``kappa2`` (leave it at 0):
        homogeneous without body force, the ODE with :math:`\kappa_L^2` (radial) or
        :math:`\kappa_T^2` (rotation); graded, the flux form of the module docstring.
    body_force : callable, optional
        :math:`b(r)` [force/area], vectorised, along :math:`\hat r` (radial load) or
        :math:`\hat\theta` (rotation); needs ``material`` (manufactured solutions).

    Returns
    -------
    RadialField

    Raises
    ------
    ResonanceError
        κ (or the graded Γ) on a resonance of the annulus (no solution).
    ParameterError
        Bad input, or ``tol`` not reached at N = 4096.

    Examples
    --------
    A graded elastic medium, moduli growing towards the hole like :math:`r^{-1/2}`:

    >>> from screening.continuum.material import Material
    >>> m = Material(lam=lambda r: r**-0.5, mu=lambda r: r**-0.5)
    >>> f = solve_radial(5.0, 172.0, 1.25, material=m)
    >>> round(float(f.displacement(5.0)), 12)
    1.25
    """
    t0 = time.perf_counter()
    if material is not None or body_force is not None:
        kappa2, graded = _material_kappa2(material, kappa2, load, body_force)
        if graded:
            return _solve_graded(t0, r_in, r_out, d0, material, load, tol, variable, n,
                                 require, body_force)
    return _solve_homogeneous(t0, r_in, r_out, d0, kappa2, load, tol, variable, n, require)


def _solve_homogeneous(t0, r_in, r_out, d0, kappa2, load, tol, variable, n, require):
    """Homogeneous branch of :func:`solve_radial`: the ODE with constant κ²."""
    # validates r_in, r_out, d0, kappa2, load and raises exactly on a resonance
    RadialSolution(r_in, r_out, d0, kappa2, load=load)
    r_in, r_out = float(r_in), float(r_out)
    d0, kappa2 = float(d0), float(kappa2)
    tol, variable, a, b, degrees = _setup(r_in, r_out, tol, variable, n, abs(kappa2))
    require = tol if require is None else require_finite("require", require)
    clock = {"assemble": 0.0, "solve": 0.0}
    amp = resonance_amplification(r_in, r_out, kappa2)
    with one_blas_thread():
        est, s, vals, deg = _adapt(
            degrees, a, b,
            lambda deg: _collocate(deg, a, b, variable, kappa2, d0, clock),
            n, tol, require, lambda: amp)
    return RadialField(r_in=r_in, r_out=r_out, d0=d0, kappa2=kappa2, load=load, n=deg,
                       variable=variable, error_estimate=est,
                       time_s=time.perf_counter() - t0, timings=clock, nodes=s,
                       values=vals)


def _setup(r_in, r_out, tol, variable, n, k2):
    """Checked (tol, variable, a, b, degrees) of a solve; ``k2`` the largest
    |kappa^2| (sets the starting degree)."""
    tol = require_finite("tol", tol)
    if not tol >= 1e-14:
        raise ParameterError("tol", f"must be >= 1e-14 (double precision), got {tol!r}")
    if variable == "auto":
        variable = "log" if r_out / r_in > 4.0 else "linear"
    if variable not in ("log", "linear"):
        raise ParameterError("variable", f"must be 'auto', 'log' or 'linear', got "
                                         f"{variable!r}")
    a, b = (math.log(r_in), math.log(r_out)) if variable == "log" else (r_in, r_out)
    if n is not None:
        if isinstance(n, bool) or int(n) != n or not 4 <= n <= _N_MAX:
            raise ParameterError("n", f"must be an integer in [4, {_N_MAX}], got {n!r}")
        return tol, variable, a, b, [max(4, math.ceil(int(n) / 1.5)), int(n)]
    # start where the oscillation is resolved: ~ (phase across the domain) points
    start = max(_N_START, int(1.2 * math.sqrt(k2) * (r_out - r_in)) + 16)
    degrees = []
    d = start
    while d <= _N_MAX:
        degrees.append(d)
        d = int(math.ceil(d * 1.5))
    return tol, variable, a, b, degrees


def _material_kappa2(material, kappa2, load, body_force):
    """(kappa2 of the homogeneous ODE, graded?) for a solve with a material."""
    from screening.continuum.material import Material

    if not isinstance(material, Material):
        raise ParameterError("material", "must be a screening.continuum.material.Material"
                                         + (" (body_force needs one)"
                                            if body_force is not None else ""))
    if kappa2 != 0.0:
        raise ParameterError("kappa2", "give either kappa2 or material, not both")
    if body_force is not None and not callable(body_force):
        raise ParameterError("body_force", "must be a vectorised callable of r")
    if material.graded or body_force is not None:
        return None, True
    return (material.kappa_t2 if load == "rotation" else material.kappa2), False


def _solve_graded(t0, r_in, r_out, d0, material, load, tol, variable, n, require,
                  body_force):
    """Graded-material branch of :func:`solve_radial` (same adaptivity)."""
    from screening.errors import require_annulus

    r_in, r_out = require_annulus(r_in, r_out)
    d0 = require_finite("d0", d0)
    if load not in ("radial", "rotation"):
        raise ParameterError("load", f"must be 'radial' or 'rotation', got {load!r}")
    tol, variable, a, b, degrees = _setup(r_in, r_out, tol, variable, n,
                                         material.max_abs_kappa2(r_in, r_out, load))
    require = tol if require is None else require_finite("require", require)
    clock = {"assemble": 0.0, "solve": 0.0}
    amp = []

    def collocate(deg):
        t1 = time.perf_counter()
        s, r, D, L0, W, rhs, T = graded_operator(deg, a, b, variable, material, load,
                                                  body_force)
        # per degree: a coarse resolution places a resonance only to its own
        # accuracy, which would hide one that the finer solve then hits
        amp.append(graded_amplification(L0, W))
        L, rhs = dirichlet(L0 + np.diag(W), rhs, d0)
        t2 = time.perf_counter()
        f = np.linalg.solve(L, rhs)
        fs = D @ f
        q = T @ f
        clock["assemble"] += t2 - t1
        clock["solve"] += time.perf_counter() - t2
        if variable == "log":
            q = q / r  # r sigma -> sigma
        return s, np.vstack([f, fs, D @ fs, q, D @ q])

    with one_blas_thread():
        try:
            est, s, vals, deg = _adapt(degrees, a, b, collocate, n, tol, require,
                                       lambda: amp[-1])
        except ParameterError:
            # the rounding floor alone misses what is required: Gamma sits on (or
            # within rounding of) a resonance
            worst = max(amp)
            if 4 * _EPS * degrees[len(amp) - 1] * worst > require or \
                    not math.isfinite(worst):
                raise ResonanceError("material", "Gamma(r) is within "
                                                 f"{1 / worst:.1g} (relative) of a "
                                                 "resonance of the annulus: the "
                                                 "Dirichlet problem has no (stable) "
                                                 "solution; move Gamma off it") from None
            raise
    return RadialField(r_in=r_in, r_out=r_out, d0=d0, kappa2=None, load=load, n=deg,
                       variable=variable, error_estimate=est,
                       time_s=time.perf_counter() - t0, timings=clock, nodes=s,
                       values=vals, material=material, body_force=body_force)


def _adapt(degrees, a, b, collocate, n, tol, require, amplification):
    """Solve at growing degrees until the estimate meets tol (module docstring).

    ``collocate(deg) -> (s, values)`` solves at one degree; ``amplification()``
    gives A.  The estimate is max(|f_N - f_N'|, 4 eps N A): two resolutions share
    the rounding error of a solve amplified by a nearby resonance (A), so their
    difference alone was measured to underestimate it 30x at 1 % from the first resonance; the floor
    term bounds it there (measured 0.5-2x the true error)."""
    prev, est = None, math.inf
    best = None  # (est, s, vals, deg)
    stalled = 0
    for deg in degrees:
        s, vals = collocate(deg)
        if prev is not None:
            ps, pv, pdeg = prev
            x = (2 * s - (a + b)) / (b - a)
            xn = np.cos(np.pi * np.arange(pdeg + 1) / pdeg)
            coarse = barycentric(xn, bary_weights(pdeg), pv[0], x)
            scale = max(np.max(np.abs(vals[0])), np.finfo(float).tiny)
            est = float(np.max(np.abs(coarse - vals[0])) / scale)
            est = max(est, 4.0 * _EPS * deg * amplification())
            if best is None or est < best[0]:
                best, stalled = (est, s, vals, deg), 0
            else:
                stalled += 1
            if n is None and (est <= tol or (stalled >= 1 and best[0] <= require)):
                break
            if n is None and stalled >= 3:
                break
        prev = (s, vals, deg)
    if n is None:
        est, s, vals, deg = best if best is not None else (est, s, vals, deg)
        if not est <= require:
            raise ParameterError("tol", f"not reached: the radial model got {est:.3g} "
                                        f"(N = {deg}, limit {_N_MAX}); ask for "
                                        f"tol >= {max(est, 1e-14) * 10:.1g}")
    return est, s, vals, deg
