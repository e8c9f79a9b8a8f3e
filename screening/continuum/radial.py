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
from dataclasses import dataclass, field

import numpy as np

from screening.errors import ParameterError, ResonanceError, require_finite
from screening.blas import one_blas_thread
from screening.continuum.theory import RadialSolution, _resonances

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
    material : screening.continuum.material.Material or None
        The graded material (``kappa2`` is then None), or None for the homogeneous
        ODE.
    body_force : callable or None
        :math:`b(r)` [force/area] of a graded solve.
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
    values: np.ndarray = field(repr=False)  # f, f_s, f_ss (, q, q_s) at the nodes
    material: object = None
    body_force: object = field(default=None, repr=False)

    @property
    def graded(self) -> bool:
        return self.material is not None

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
        return v.T.reshape((len(self.values),) + np.shape(r)), r

    def displacement(self, r):
        r"""Profile :math:`f(r)` (:math:`d_r` or :math:`d_\theta`) [length]."""
        return self._eval(r)[0][0]

    __call__ = displacement

    def derivative(self, r):
        r""":math:`f'(r)` [dimensionless]."""
        (f, fs, *_), r = self._eval(r)
        return fs / r if self.variable == "log" else fs

    def second_derivative(self, r):
        r""":math:`f''(r)` [1/length]."""
        (f, fs, fss, *_), r = self._eval(r)
        return (fss - fs) / r**2 if self.variable == "log" else fss

    def stress(self, r):
        r"""Traction on circles: :math:`\sigma_{rr} = (\lambda+2\mu) f' + \lambda f/r`
        (radial load) or :math:`\sigma_{r\theta} = \mu (f' - f/r)` (rotation)
        [force/length in 2D].  Graded solves only (a homogeneous profile leaves the
        moduli unspecified)."""
        if not self.graded:
            raise ParameterError("stress", "needs the material: solve with "
                                           "material=Material(...)")
        r_ = np.asarray(r, dtype=float)
        lam, mu, _ = self.material.values(np.clip(r_, self.r_in, self.r_out))
        f, fp = self.displacement(r), self.derivative(r)
        if self.load == "rotation":
            return mu * (fp - f / r_)
        return (lam + 2 * mu) * fp + lam * f / r_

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
        if self.graded:
            # no constant kappa: the spectral derivatives (ODE only holds with the
            # moduli's gradients)
            r_ = np.asarray(r, dtype=float)
            return self.second_derivative(r) + self.derivative(r) / r_ - f / r_**2
        return -self.kappa2 * f

    def residual(self, r):
        r"""ODE residual from the spectral derivatives [1/length] (a check of the
        solution between the nodes): :math:`f'' + f'/r - f/r^2 + \kappa^2 f`, or for a
        graded material the flux form of the module docstring divided by
        :math:`\lambda + 2\mu` (radial) or :math:`\mu` (rotation)."""
        r_ = np.asarray(r, dtype=float)
        f = self.displacement(r)
        if self.graded:
            (f, fs, _, q, qs), rc = self._eval(r)
            lam, mu, gam = self.material.values(rc)
            dq = qs / rc if self.variable == "log" else qs
            b = _body(self.body_force, rc)
            if self.load == "rotation":
                return (dq + 2 * q / rc + gam * f + b) / mu
            fp = fs / rc if self.variable == "log" else fs
            return (dq + 2 * mu * (fp - f / rc) / rc + gam * f + b) / (lam + 2 * mu)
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
        λ, μ, Γ (numbers or callables of r).  Replaces ``kappa2`` (which must then be
        left at 0).  A homogeneous material without body force is solved as the ODE
        with :math:`\kappa^2 = \kappa_L^2` (radial) or :math:`\kappa_T^2`
        (rotation); a graded one in the flux form of the module docstring.
    body_force : callable, optional
        :math:`b(r)` [force/area], vectorised, along :math:`\hat r` (radial load)
        or :math:`\hat\theta` (rotation); needs ``material``.  For manufactured
        solutions and loaded media.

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
    # validates r_in, r_out, d0, kappa2, load and raises exactly on a resonance
    RadialSolution(r_in, r_out, d0, kappa2, load=load)
    r_in, r_out = float(r_in), float(r_out)
    d0, kappa2 = float(d0), float(kappa2)
    tol, variable, a, b, degrees = _setup(r_in, r_out, tol, variable, n, abs(kappa2))
    require = tol if require is None else require_finite("require", require)
    clock = {"assemble": 0.0, "solve": 0.0}
    amp = _resonance_amplification(r_in, r_out, kappa2)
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


def _body(body_force, r):
    if body_force is None:
        return 0.0
    b = np.asarray(body_force(r), dtype=float)
    if b.shape != np.shape(r):
        b = np.broadcast_to(b, np.shape(r))
    if not np.all(np.isfinite(b)):
        raise ParameterError("body_force", "must be finite on [r_in, r_out]")
    return b


def _graded_operator(n, a, b, variable, material, load, body_force):
    """Collocation matrix and right-hand side of the graded flux form (module
    docstring) at n+1 Chebyshev points of [a, b], rows scaled by r^2/M (log) or 1/M
    (linear), M = lam + 2 mu (mu for rotation); Dirichlet rows not yet set.

    Returns (s, r, D, L0, W, rhs, T): the nodes, radii and differentiation matrix,
    the elastic operator L0 and the diagonal W of the Gamma part (the operator is
    L0 + diag(W)), and T, the matrix giving the nodal sigma_rr (or sigma_rtheta)
    from f, times r in the log variable."""
    x, D = chebyshev(n)
    s = 0.5 * (a + b) + 0.5 * (b - a) * x
    D = D * (2.0 / (b - a))
    r = np.exp(s) if variable == "log" else s
    lam, mu, gam = material.values(r)
    bf = _body(body_force, r)
    I = np.eye(n + 1)
    if variable == "log":
        # s = ln r: r q' = q_s, r f' = f_s; multiplied by r^2
        if load == "rotation":
            T = mu[:, None] * (D - I)  # r tau
            L0 = D @ T + T
        else:
            Q = (lam + 2 * mu)[:, None] * D + np.diag(lam)  # r sigma_rr
            L0 = D @ Q - lam[:, None] * D - np.diag(lam + 2 * mu)
            T = Q
        W = gam * r**2
        rhs = -bf * r**2
    else:
        Ri = np.diag(1.0 / r)
        if load == "rotation":
            T = mu[:, None] * (D - Ri)  # tau
            L0 = D @ T + 2 * Ri @ T
        else:
            T = (lam + 2 * mu)[:, None] * D + np.diag(lam / r)  # sigma_rr
            L0 = D @ T + (2 * mu / r)[:, None] * (D - Ri)
        W = gam.copy()
        rhs = -bf * np.ones(n + 1)
    scale = 1.0 / (mu if load == "rotation" else lam + 2 * mu)
    L0 *= scale[:, None]
    W *= scale
    rhs = rhs * scale
    return s, r, D, L0, W, rhs, T


def _dirichlet(L, rhs, d0):
    """Rows 0 (r_out: f = 0) and -1 (r_in: f = d0) of L, rhs become the data."""
    L[0, :] = 0.0
    L[0, 0] = 1.0
    L[-1, :] = 0.0
    L[-1, -1] = 1.0
    rhs = np.array(rhs, dtype=float)
    rhs[0], rhs[-1] = 0.0, d0
    return L, rhs


def _graded_amplification(L0, W):
    r"""A = max(1, 1/min_n |1 - 1/t_n|) over the generalised eigenvalues t_n of
    L0 v = -t diag(W) v on the interior nodes (module docstring); inf on a
    resonance."""
    if not np.any(W > 0):
        return 1.0  # Gamma <= 0 only adds a positive term: no resonance
    from scipy.linalg import eigvals

    A0 = L0[1:-1, 1:-1]
    B = -np.diag(W[1:-1])
    with np.errstate(all="ignore"):
        t = eigvals(A0, B)
    t = t[np.isfinite(t) & (np.abs(t) > 0)]
    if not len(t):
        return 1.0
    dist = float(np.min(np.abs(1.0 - 1.0 / t)))
    return math.inf if dist == 0 else max(1.0, 1.0 / dist)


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
        s, r, D, L0, W, rhs, T = _graded_operator(deg, a, b, variable, material, load,
                                                  body_force)
        # per degree: a coarse resolution places a resonance only to its own
        # accuracy, which would hide one that the finer solve then hits
        amp.append(_graded_amplification(L0, W))
        L, rhs = _dirichlet(L0 + np.diag(W), rhs, d0)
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
            coarse = _barycentric(xn, _bary_weights(pdeg), pv[0], x)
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
