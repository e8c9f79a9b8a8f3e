r"""The finite-element displacement field: evaluation, fluxes and error norms.

:class:`Solution` is the record :func:`screening.fem.solver.solve` returns (and
:func:`screening.analysis.cg_field.onto_mesh` builds): the mesh, the scalar basis and
the dof values of both components.  Points are located by
:class:`screening.fem.locator.PointLocator`; export is in :mod:`screening.fem.export`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla
from skfem import Basis

from screening.continuum.material import Material
from screening.errors import ParameterError
from screening.fem.elements import element_order
from screening.fem.forms import mass

__all__ = ["Solution"]


@dataclass(frozen=True, eq=False, repr=False)
class Solution:
    r"""A finite-element displacement field.

    Attributes
    ----------
    mesh, basis
        The mesh and the scalar basis; ``u[a, i]`` is component ``a`` of scalar
        dof ``i``.
    material : Material
    solver : str
    timings : dict
        Seconds per stage (``assemble``, ``solve`` from
        :func:`screening.fem.solver.solve`).
    ndofs : int
        Number of free (unknown) vector dofs (default: all of them, ``2 N``).

    Point evaluation locates each point in O(1) amortised time (a trapezoid-map
    search on the straight corner triangulation, then a Newton inverse of the
    isoparametric map; points in the slivers between a chord and its arc are found
    among the boundary cells).  Points outside the domain give NaN.
    """

    mesh: object
    basis: object
    u: np.ndarray
    material: Material
    solver: str = ""
    timings: dict | None = None
    ndofs: int | None = None

    def __post_init__(self):
        # a copy: the record never shares the caller's dict
        object.__setattr__(self, "timings", dict(self.timings or {}))
        if self.ndofs is None:
            object.__setattr__(self, "ndofs", 2 * self.basis.N)

    @property
    def order(self):
        """Polynomial order of the field's scalar element."""
        return element_order(self.basis.elem)

    @functools.cached_property
    def locator(self):
        """The :class:`screening.fem.locator.PointLocator` of this mesh and basis."""
        from screening.fem.locator import PointLocator

        return PointLocator(self.mesh, self.basis)

    def locate(self, x):
        """Cell index (-1 outside) and reference coordinates of points ``x`` (2, n)
        (:meth:`screening.fem.locator.PointLocator.locate`)."""
        return self.locator.locate(x)

    def probe(self, x):
        """Sparse ``(P, Px, Py)``: values and x/y-derivatives of the scalar basis at
        points ``x`` (2, n); NaN rows outside the domain
        (:meth:`screening.fem.locator.PointLocator.probe`)."""
        return self.locator.probe(x)

    # ------------------------------------------------------------------ fields
    def __call__(self, x):
        """Displacement at points ``x`` (2, n) → (2, n); NaN outside the domain."""
        P, _, _ = self.probe(x)
        return np.vstack([P @ self.u[0], P @ self.u[1]])

    def gradient(self, x):
        r""":math:`\partial_j d_i` at points ``x`` → (2, 2, n)."""
        _, Px, Py = self.probe(x)
        return np.array([[Px @ self.u[0], Py @ self.u[0]],
                         [Px @ self.u[1], Py @ self.u[1]]])

    def divergence(self, x):
        r""":math:`\nabla\cdot d` of the FE field at points ``x`` → (n,)."""
        g = self.gradient(x)
        return g[0, 0] + g[1, 1]

    def _circle(self, r, n_theta, centre):
        r = np.atleast_1d(np.asarray(r, dtype=float))
        if n_theta is None:
            # several points per boundary-cell edge so the trapezoid rule sees the
            # piecewise-polynomial field finely enough (error << FE error)
            nb = len(self.mesh.boundaries.get("inner", ())) or 64
            n_theta = int(max(256, 8 * nb))
        theta = 2 * np.pi * (np.arange(n_theta) + 0.5) / n_theta
        c = np.asarray(centre, dtype=float)
        ct, st = np.cos(theta), np.sin(theta)
        x = np.vstack([(c[0] + r[:, None] * ct).ravel(), (c[1] + r[:, None] * st).ravel()])
        return r, n_theta, x, np.tile(ct, len(r)), np.tile(st, len(r))

    def angular_average(self, r, component="radial", n_theta=None, centre=(0.0, 0.0)):
        r"""Angular average :math:`(2\pi)^{-1}\oint d\cdot\hat r\,d\theta` (or
        :math:`d\cdot\hat\theta` for ``component="azimuthal"``) on circles of radii
        ``r`` about ``centre``; midpoint rule with ``n_theta`` points."""
        if component not in ("radial", "azimuthal"):
            raise ParameterError("component", "must be 'radial' or 'azimuthal', got "
                                              f"{component!r}")
        r, n, x, ct, st = self._circle(r, n_theta, centre)
        d = self(x)
        proj = d[0] * ct + d[1] * st if component == "radial" else -d[0] * st + d[1] * ct
        return proj.reshape(len(r), n).mean(axis=1)

    def divergence_average(self, r, n_theta=None, centre=(0.0, 0.0)):
        r"""Angular average of :math:`\nabla\cdot d` on circles of radii ``r``."""
        r, n, x, _, _ = self._circle(r, n_theta, centre)
        return self.divergence(x).reshape(len(r), n).mean(axis=1)

    def recovered_divergence(self):
        r"""Dof vector of the L2 projection of :math:`\nabla\cdot d` onto the scalar
        space (continuous, same order): the field whose gradient is the dipole density
        :math:`\mathcal P = \nabla(\nabla\cdot d)` used by :meth:`dipole_flux`."""
        return self._divergence_dofs

    @functools.cached_property
    def _divergence_dofs(self):
        b = self.basis
        du = b.interpolate(self.u[0]).grad
        dv = b.interpolate(self.u[1]).grad
        div = du[0] + dv[1]  # (nel, nq)
        vals = np.stack([np.broadcast_to(np.asarray(b.basis[i][0]), b.dx.shape)
                         for i in range(b.Nbfun)], axis=1)
        loc = np.einsum("eiq,eq->ei", vals, div * b.dx)
        rhs = np.zeros(b.N)
        np.add.at(rhs, b.element_dofs.T, loc)
        return spla.splu(mass(b).tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs)

    def dipole_flux(self, r, n_theta=None, centre=(0.0, 0.0)):
        r"""Dipole flux :math:`\oint_{|x-c|=r}\nabla(\nabla\cdot d)\cdot n\,dl` from the
        recovered divergence (:meth:`recovered_divergence`) [dimensionless].

        For P1 the recovered divergence is only piecewise linear and the flux is
        O(1)-inaccurate; use P2 or P3 for dipoles.
        """
        r, n, x, ct, st = self._circle(r, n_theta, centre)
        g = self.recovered_divergence()
        _, Px, Py = self.probe(x)
        flux = (Px @ g) * ct + (Py @ g) * st
        return 2 * np.pi * r * flux.reshape(len(r), n).mean(axis=1)

    def displacement_flux(self, r, n_theta=None, centre=(0.0, 0.0)):
        r""":math:`\oint d\cdot n\,dl = 2\pi r\,\langle d\cdot\hat r\rangle` [length²]."""
        return 2 * np.pi * np.atleast_1d(r) * self.angular_average(r, "radial", n_theta,
                                                                   centre)

    # ------------------------------------------------------------------ errors
    def errors(self, exact, exact_grad=None, intorder=None, per_cell=False):
        r"""Absolute and relative L2 (and H1-seminorm) errors against a field.

        Parameters
        ----------
        exact : callable
            ``x (2, ...) -> d (2, ...)``.
        exact_grad : callable, optional
            ``x -> ∂_j d_i`` of shape (2, 2, ...).
        intorder : int or "solve"
            Quadrature degree (default ``2 order + 4``); ``"solve"`` reuses the
            solve's basis (degree ``2 order``, no new basis: cheaper, and measured
            to underestimate the L2 error by up to 10 %).
        per_cell : bool
            Also return ``l2_cells``, the squared L2 error of each cell.

        Returns
        -------
        dict
            ``l2``, ``l2_rel`` and, with ``exact_grad``, ``h1``, ``h1_rel``.
        """
        if intorder == "solve":
            b = self.basis
        else:
            b = Basis(self.mesh, self.basis.elem, mapping=self.basis.mapping,
                      intorder=2 * self.order + 4 if intorder is None else intorder)
        x = b.mapping.F(b.X)  # (2, nel, nq)
        du = b.interpolate(self.u[0])
        dv = b.interpolate(self.u[1])
        ex = exact(x)
        e2 = (np.asarray(du) - ex[0]) ** 2 + (np.asarray(dv) - ex[1]) ** 2
        out = {"l2": float(np.sqrt(np.sum(e2 * b.dx)))}
        if per_cell:
            out["l2_cells"] = np.sum(e2 * b.dx, axis=1)
        out["l2_rel"] = out["l2"] / float(np.sqrt(np.sum((ex[0] ** 2 + ex[1] ** 2) * b.dx)))
        if exact_grad is not None:
            g = exact_grad(x)
            eg = ((du.grad[0] - g[0, 0]) ** 2 + (du.grad[1] - g[0, 1]) ** 2
                  + (dv.grad[0] - g[1, 0]) ** 2 + (dv.grad[1] - g[1, 1]) ** 2)
            out["h1"] = float(np.sqrt(np.sum(eg * b.dx)))
            out["h1_rel"] = out["h1"] / float(np.sqrt(np.sum(
                (g[0, 0] ** 2 + g[0, 1] ** 2 + g[1, 0] ** 2 + g[1, 1] ** 2) * b.dx)))
        return out

    def l2_error(self, exact, points=None):
        r"""Relative L2 error against ``exact`` from the field's *values* only:
        :math:`u_h(x_q) = \sum_i u_i \hat\phi_i(X_q)` (Lagrange values need no
        mapping), on a tensor/simplex Gauss rule with ``points`` per direction
        (default ``order + 3``, exact for polynomials of degree ``2 order + 5``) --
        no second basis is built, so it costs one small matrix product per
        component.  The error check of :func:`screening.scene.solve.solve` (fem2d on the
        polar quadrilaterals)."""
        from skfem.quadrature import get_quadrature

        b = self.basis
        deg = 2 * (self.order + 3 if points is None else int(points)) - 1
        X, W = get_quadrature(b.elem.refdom, deg)
        phi = np.array([np.asarray(b.elem.lbasis(X, i)[0]) for i in range(b.Nbfun)])
        dofs = b.element_dofs  # (nb, nel)
        uh = [self.u[a][dofs].T @ phi for a in range(2)]  # (nel, nq)
        x = b.mapping.F(X)
        dx = np.abs(b.mapping.detDF(X)) * W[None, :]
        ex = exact(x)
        e2 = np.sum(((uh[0] - ex[0]) ** 2 + (uh[1] - ex[1]) ** 2) * dx)
        n2 = np.sum((ex[0] ** 2 + ex[1] ** 2) * dx)
        return float(np.sqrt(e2 / n2))

    def l2_norm(self):
        """L2 norm of the field [length²]."""
        b = self.basis
        du, dv = b.interpolate(self.u[0]), b.interpolate(self.u[1])
        return float(np.sqrt(np.sum((np.asarray(du) ** 2 + np.asarray(dv) ** 2) * b.dx)))


    def export(self, path):
        """Write the field for ParaView: ``.vtu`` or ``.xdmf``
        (:func:`screening.fem.export.write_solution`); returns the path."""
        from screening.fem.export import write_solution

        return write_solution(self, path)
