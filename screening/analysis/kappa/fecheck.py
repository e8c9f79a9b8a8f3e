r"""The FE cross-check of a κ estimate: :func:`fe_cross_check`.

The particles' displacements, coarse-grained onto a curved P2 mesh of the annulus, are
compared with the FE solutions of the screened problem (the estimate's κ² and
amplitude) and of the classical one (Eq. 1's amplitude) on the same mesh.
"""

from __future__ import annotations

import math

import numpy as np

from screening.analysis import coarse
from screening.analysis.cg_field import cg_mesh, onto_mesh
from screening.analysis.kappa.blocks import FECheck
from screening.errors import ParameterError

__all__ = ["fe_cross_check", "noise_norm2", "FE_MEANING"]

FE_MEANING = (
    "relative L2 = ||d_FE - d_CG|| / ||d_CG|| over the annulus, d_CG the particles' field "
    "coarse-grained with a Gaussian kernel of width w; a right model leaves the coarse-"
    "grained noise, expected = sqrt(sum over radial shells of area (var d_r + var d_theta) / "
    "(4 pi w^2 rho)) / ||d_CG||; a residual well above expected means the model misses "
    "structure wider than the kernel, compare screened with elastic")


def noise_norm2(x, d, r_in, r_out, width):
    r"""Expected :math:`\|n_{CG}\|^2_{L^2}` [length⁴] of the coarse-grained noise.

    A Gaussian kernel of width w averages a local density ρ of particles over an
    effective area :math:`4\pi w^2` (:math:`(\int K)^2/\int K^2`), so each component of
    the per-particle scatter σ² about the local mean becomes :math:`\sigma^2/(4\pi w^2
    \rho)`; summed over shells of width w of the annulus, with σ² the scatter of d_r and
    d_θ about the shell means and ρ the shell's density (x about the centre [length])."""
    rad, _, d_r, d_t = coarse.polar(x, d)
    edges = np.linspace(r_in, r_out, max(2, int((r_out - r_in) // width)) + 1)
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        m = (rad >= a) & (rad < b)
        if np.count_nonzero(m) < 3:
            continue
        area = math.pi * (b * b - a * a)
        var = np.var(d_r[m], ddof=1) + np.var(d_t[m], ddof=1)
        total += area * var / (4 * math.pi * width**2 * (np.count_nonzero(m) / area))
    return float(total)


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

    **What is good.**  A right model leaves only the coarse-grained noise,
    :math:`\|n_{CG}\|/\|d_{CG}\|` (:func:`noise_norm2`), reported as ``expected``; a
    residual well above it means the model misses structure wider than the kernel.

    Returns
    -------
    FECheck
        ``screened``, ``elastic`` (residuals; None on a resonance), ``kappa2``,
        ``dofs``, ``width``, ``h``, ``expected``, ``meaning``.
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
                   **residual, expected=math.sqrt(noise_norm2(x[keep], d[keep], r_in, r_out,
                                                              width) / ref),
                   meaning=FE_MEANING)
