r"""The FE cross-check of a κ estimate: :func:`fe_cross_check`.

The particles' displacements, coarse-grained onto a curved P2 mesh of the annulus, are
compared with the FE solutions of the screened problem (the estimate's κ² and
amplitude) and of the classical one (Eq. 1's amplitude) on the same mesh.
"""

from __future__ import annotations

import math

from screening.analysis import coarse
from screening.analysis.cg_field import cg_mesh, onto_mesh
from screening.analysis.kappa.blocks import FECheck
from screening.errors import ParameterError

__all__ = ["fe_cross_check"]


def fe_cross_check(x, d, r_in, r_out, kappa2, amplitude_screened, amplitude_elastic,
                   width=3.0, h=4.0, order=2):
    r"""Relative L2 residual between FE solutions and the coarse-grained particle field.

    The displacements of the particles inside the annulus (``x`` relative to the
    centre) are coarse-grained onto a curved P2 mesh of it
    (:func:`screening.analysis.cg_field.onto_mesh`, kernel width ``width``); on the same mesh the
    screened problem with ``kappa2`` and amplitude ``amplitude_screened`` at r_in, and
    the classical one with ``amplitude_elastic``, are solved.  The residual of each is
    :math:`\|d_{FE} - d_{CG}\|_{L^2} / \|d_{CG}\|_{L^2}` over the annulus.

    Parameters
    ----------
    width, h : float
        Kernel width and mesh size [length].

    Returns
    -------
    FECheck
        ``screened``, ``elastic`` (residuals; None on a resonance), ``kappa2``,
        ``dofs``, ``width``, ``h``.
    """
    from skfem import BilinearForm, asm

    from screening.continuum.material import Material
    from screening.fem import solver as fem
    from screening.fem.loads import radial_load

    mesh = cg_mesh(r_in, r_out, h)
    keep = coarse.inside_annulus(x, r_in, r_out)
    cg, info = onto_mesh(x[keep], d[keep], mesh, order=order, method="kernel", width=width)
    M = asm(BilinearForm(lambda u, v, w: u * v), cg.basis)

    def norm2(u):
        return float(sum(u[a] @ (M @ u[a]) for a in range(2)))

    ref = norm2(cg.u)
    residual = {}
    for name, k2, amp in (("screened", kappa2, amplitude_screened),
                          ("elastic", 0.0, amplitude_elastic)):
        try:
            sol = fem.solve(mesh, order, Material.from_kappa(k2), radial_load(amp))
            residual[name] = math.sqrt(norm2(sol.u - cg.u) / ref)
        except ParameterError:  # e.g. exactly on a resonance
            residual[name] = None
    return FECheck(kappa2=float(kappa2), dofs=info.dofs, width=float(width), h=float(h),
                   **residual)
