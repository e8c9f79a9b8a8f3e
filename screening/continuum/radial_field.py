r"""The spectral solution of the radial ODE (:func:`screening.continuum.radial.solve_radial`):
nodal values on Chebyshev points, evaluated anywhere in [r_in, r_out] by barycentric
interpolation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from screening.errors import ParameterError
from screening.continuum.chebyshev import bary_weights, barycentric
from screening.continuum.graded_operator import body_force_values

__all__ = ["RadialField"]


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
        v = barycentric(xn, bary_weights(self.n), self.values, x.ravel())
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
            b = body_force_values(self.body_force, rc)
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
