r"""Weak forms of classical and dipole-screened elasticity, as small factories.

In the style of :mod:`skfem.models.elasticity`: each function returns a scikit-fem
form (or, for :func:`mass`, its assembled matrix).  With the material law
:math:`\sigma(d) = \lambda\,\mathrm{tr}\,\varepsilon(d)\,I + 2\mu\,\varepsilon(d)`
the screened bilinear form is

.. math::  a(d, v) = \int \sigma(d) : \varepsilon(v)\,dx - \Gamma \int d\cdot v\,dx,

symmetric and indefinite once :math:`\Gamma` passes the first Dirichlet eigenvalue.
These are the reference implementations; :mod:`screening.fem.assembly` computes the
same matrices several times faster.
"""

from __future__ import annotations

import numpy as np
from skfem import BilinearForm
from skfem.helpers import ddot, dot, sym_grad, trace

__all__ = ["linear_elasticity", "screened_elasticity", "mass"]


def linear_elasticity(lam=1.0, mu=1.0):
    r"""Bilinear form :math:`\int \sigma(u):\varepsilon(v)` for vector elements
    (scikit-fem's own :func:`skfem.models.elasticity.linear_elasticity`)."""
    from skfem.models.elasticity import linear_elasticity as skfem_elasticity

    return skfem_elasticity(lam, mu)


def screened_elasticity(material):
    r"""Bilinear form :math:`\int \sigma(u):\varepsilon(v) - \int \Gamma\,u\cdot v`
    of ``material`` (constant or graded: coefficients evaluated at the quadrature
    points' radius :math:`|x|`).

    For :class:`skfem.ElementVector` bases; the reference implementation that
    :func:`screening.fem.assembly.assemble` is tested against (per-(i, j) form
    evaluation, slow for P3).
    """
    if material.homogeneous:
        from skfem.models.elasticity import linear_elasticity as skfem_elasticity

        el = skfem_elasticity(material.lam, material.mu)
        gamma = material.gamma

        @BilinearForm
        def weakform(u, v, w):
            return el.form(u, v, w) - gamma * dot(u, v)

        return weakform

    @BilinearForm
    def graded(u, v, w):
        lam, mu, gam = material.values(np.hypot(w.x[0], w.x[1]))
        eu, ev = sym_grad(u), sym_grad(v)
        return lam * trace(eu) * trace(ev) + 2 * mu * ddot(eu, ev) - gam * dot(u, v)

    return graded


def mass(b):
    r"""Scalar mass matrix of ``b`` (scikit-fem's :func:`skfem.models.poisson.mass`),
    for recovering :math:`\nabla\cdot d`."""
    from skfem import asm
    from skfem.models.poisson import mass as mass_form

    return asm(mass_form, b).tocsr()
