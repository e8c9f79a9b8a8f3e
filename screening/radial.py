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
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, require_finite
from .theory import RadialSolution, _resonances

__all__ = ["RadialField", "solve_radial", "chebyshev"]

_N_START = 24
_N_MAX = 4096
_EPS = np.finfo(float).eps


def chebyshev(n):
    """Chebyshev–Lobatto points on [-1, 1] (descending) and the differentiation
    matrix (Trefethen, *Spectral Methods in MATLAB*, with the negative-sum trick)."""
    k = np.arange(n + 1)
    x = np.cos(np.pi * k / n)
    c = np.where((k == 0) | (k == n), 2.0, 1.0) * (-1.0) ** k
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def _bary_weights(n):
    w = (-1.0) ** np.arange(n + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    return w


def _barycentric(xn, w, values, x):
    """Interpolate nodal ``values`` (…, n+1) at points ``x`` (barycentric form 2)."""
    x = np.asarray(x, dtype=float)
    diff = x[..., None] - xn
    exact = diff == 0
    diff[exact] = 1.0
    q = w / diff
    out = (q @ values.T) / q.sum(axis=-1)[..., None] if values.ndim > 1 else \
        (q @ values) / q.sum(axis=-1)
    hit = exact.any(axis=-1)
    if hit.any():
        idx = np.argmax(exact, axis=-1)
        if values.ndim > 1:
            out[hit] = values[:, idx[hit]].T
        else:
            out[hit] = values[idx[hit]]
    return out


@dataclass(frozen=True)
class RadialField:
    r"""Spectral solution of the radial ODE.

    Attributes
    ----------
    r_in, r_out, d0, kappa2, load
        The scene (``kappa2`` is :math:`\kappa_T^2` for ``load="rotation"``).
    n : int
        Polynomial degree used.
    variable : {"log", "linear"}
        Collocation variable :math:`s = \ln r` or :math:`s = r`.
    error_estimate : float
        :math:`\max|f_N - f_{N'}| / \max|f|` between the last two resolutions.
    time_s : float
        Wall time of :func:`solve_radial` [s].
    timings : dict
        Seconds spent building the collocation matrices and solving, summed over
        the resolutions tried.
    """

    r_in: float
    r_out: float
    d0: float
    kappa2: float
    load: str
    n: int
    variable: str
    error_estimate: float
    time_s: float
    timings: dict = field(repr=False)  # seconds: "assemble" (matrices), "solve"
    nodes: np.ndarray = field(repr=False)  # s at the Chebyshev points (descending)
    values: np.ndarray = field(repr=False)  # f, f_s, f_ss at the nodes (3, n+1)

    def _s(self, r):
        r = np.asarray(r, dtype=float)
        if r.size and not (np.all(np.isfinite(r)) and r.min() >= self.r_in * (1 - 1e-14)
                           and r.max() <= self.r_out * (1 + 1e-14)):
            raise ParameterError("r", f"must lie in [r_in, r_out] = [{self.r_in!r}, "
                                      f"{self.r_out!r}]")
        r = np.clip(r, self.r_in, self.r_out)
        return (np.log(r) if self.variable == "log" else r), r

    def _eval(self, r):
        s, r = self._s(r)
        a, b = self.nodes[-1], self.nodes[0]
        x = (2 * s - (a + b)) / (b - a)
        xn = np.cos(np.pi * np.arange(self.n + 1) / self.n)
        v = _barycentric(xn, _bary_weights(self.n), self.values, x.ravel())
        return v.T.reshape((3,) + np.shape(r)), r

    def displacement(self, r):
        r"""Profile :math:`f(r)` (:math:`d_r` or :math:`d_\theta`) [length]."""
        return self._eval(r)[0][0]

    __call__ = displacement

    def derivative(self, r):
        r""":math:`f'(r)` [dimensionless]."""
        (f, fs, _), r = self._eval(r)
        return fs / r if self.variable == "log" else fs

    def second_derivative(self, r):
        r""":math:`f''(r)` [1/length]."""
        (f, fs, fss), r = self._eval(r)
        return (fss - fs) / r**2 if self.variable == "log" else fss

    def divergence(self, r):
        r""":math:`\nabla\cdot d = f' + f/r` (radial load; 0 for rotation)."""
        f = self.displacement(r)
        if self.load == "rotation":
            return np.zeros(np.shape(f))
        return self.derivative(r) + f / np.asarray(r, dtype=float)

    def divergence_gradient(self, r):
        r""":math:`\partial_r(\nabla\cdot d) = -\kappa^2 f` (radial load; 0 for
        rotation).

        This is the ODE, which the collocation solution satisfies at its nodes; the
        spectral derivatives :math:`f'' + f'/r - f/r^2` give the same up to the
        truncation error but lose digits to cancellation where :math:`\kappa r \ll 1`
        (see :meth:`residual`).
        """
        f = self.displacement(r)
        if self.load == "rotation":
            return np.zeros(np.shape(f))
        return -self.kappa2 * f

    def residual(self, r):
        r"""ODE residual :math:`f'' + f'/r - f/r^2 + \kappa^2 f` from the spectral
        derivatives [1/length] (a check of the solution between the nodes)."""
        r_ = np.asarray(r, dtype=float)
        f = self.displacement(r)
        return self.second_derivative(r) + self.derivative(r) / r_ - f / r_**2 \
            + self.kappa2 * f

    def dipole_flux(self, r):
        r""":math:`\oint\nabla(\nabla\cdot d)\cdot n\,dl = 2\pi r\,\partial_r(\nabla
        \cdot d)` on the circle of radius r [dimensionless]."""
        return 2 * np.pi * np.asarray(r, dtype=float) * self.divergence_gradient(r)

    def displacement_flux(self, r):
        r""":math:`\oint d\cdot n\,dl = 2\pi r f` (radial load) [length²]."""
        r_ = np.asarray(r, dtype=float)
        if self.load == "rotation":
            return np.zeros(r_.shape)
        return 2 * np.pi * r_ * self.displacement(r)


_BLAS = []


def _single_thread_blas():
    """Context limiting BLAS to one thread: the matrices here (N <= a few hundred) are
    too small to share, and with another job on the cores a multithreaded OpenBLAS
    was measured 25x slower (spinning threads), 1 thread 1-2x faster either way."""
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - optional speed-up
        return contextlib.nullcontext()
    if not _BLAS:
        np.linalg.solve(np.eye(2), np.ones(2))  # make sure LAPACK is loaded and seen
        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1, user_api="blas")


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
                 variable="auto", n=None, require=None):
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

    Returns
    -------
    RadialField

    Raises
    ------
    ResonanceError
        κ on a resonance of the annulus (no solution).
    ParameterError
        Bad input, or ``tol`` not reached at N = 4096.
    """
    t0 = time.perf_counter()
    # validates r_in, r_out, d0, kappa2, load and raises exactly on a resonance
    RadialSolution(r_in, r_out, d0, kappa2, load=load)
    r_in, r_out = float(r_in), float(r_out)
    d0, kappa2 = float(d0), float(kappa2)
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
        degrees = [max(4, math.ceil(int(n) / 1.5)), int(n)]
    else:
        # start where the oscillation is resolved: ~ (phase across the domain) points
        k = math.sqrt(abs(kappa2))
        start = max(_N_START, int(1.2 * k * (r_out - r_in)) + 16)
        degrees = []
        d = start
        while d <= _N_MAX:
            degrees.append(d)
            d = int(math.ceil(d * 1.5))
    require = tol if require is None else require_finite("require", require)
    clock = {"assemble": 0.0, "solve": 0.0}
    amp = _resonance_amplification(r_in, r_out, kappa2)
    with _single_thread_blas():
        result = _adapt(degrees, a, b, variable, kappa2, d0, clock, n, tol, require, amp)
    est, s, vals, deg = result
    return RadialField(r_in=r_in, r_out=r_out, d0=d0, kappa2=kappa2, load=load, n=deg,
                       variable=variable, error_estimate=est,
                       time_s=time.perf_counter() - t0, timings=clock, nodes=s,
                       values=vals)


def _resonance_amplification(r_in, r_out, kappa2):
    r""":math:`A = \max(1, 1/\min_n |1 - \kappa^2/\kappa_n^2|)`: how much a resonance
    amplifies rounding errors of the solve."""
    if kappa2 <= 0:
        return 1.0
    k = math.sqrt(kappa2)
    roots = _resonances(r_in, r_out, below=1.5 * k)
    if len(roots) == 0:
        return 1.0
    return max(1.0, 1.0 / float(np.min(np.abs(1.0 - kappa2 / roots**2))))


def _adapt(degrees, a, b, variable, kappa2, d0, clock, n, tol, require, amp):
    """Solve at growing degrees until the estimate meets tol (module docstring).

    The estimate is max(|f_N - f_N'|, 4 eps N A): two resolutions share the rounding
    error of a solve amplified by a nearby resonance (A), so their difference alone
    was measured to underestimate it 30x at 1 % from the first resonance; the floor
    term bounds it there (measured 0.5-2x the true error)."""
    prev, est = None, math.inf
    best = None  # (est, s, vals, deg)
    stalled = 0
    for deg in degrees:
        s, vals = _collocate(deg, a, b, variable, kappa2, d0, clock)
        if prev is not None:
            ps, pv, pdeg = prev
            x = (2 * s - (a + b)) / (b - a)
            xn = np.cos(np.pi * np.arange(pdeg + 1) / pdeg)
            coarse = _barycentric(xn, _bary_weights(pdeg), pv[0], x)
            scale = max(np.max(np.abs(vals[0])), np.finfo(float).tiny)
            est = float(np.max(np.abs(coarse - vals[0])) / scale)
            est = max(est, 4.0 * _EPS * deg * amp)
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
