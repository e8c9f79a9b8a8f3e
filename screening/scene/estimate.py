r"""Error checks of a fem2d field: the relative L2 error against an exact reference
(concentric scenes) or a Richardson estimate on meshes 1.5x and 2.25x coarser with the
order observed on the three (others).

The reference of a concentric scene is far more accurate than what it checks: the
closed form (homogeneous material) or the radial model at 1e-12 (graded).
"""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError
from screening.scene.planning import triangle_mesh

__all__ = ["CHECK_MARGIN", "QUADRATURE_MARGIN", "check_reference", "estimate_polar",
           "estimate_triangles", "radial_field_function", "radial_reference", "l2_difference"]

# the polar check's Gauss rule (p+3 points) was within 0.1 % of a degree-(2p+10) rule
# on every calibration run
CHECK_MARGIN = 1.02
# triangles: the check by the solve's own quadrature (degree 2p) underestimates the
# degree-(2p+4) value by up to 10 % on the scene family
QUADRATURE_MARGIN = 1.15


def radial_reference(scene, tol, require):
    """The radial model of an axisymmetric scene (homogeneous or graded) to ``tol``,
    accepting ``require`` (:func:`screening.continuum.radial.solve_radial`)."""
    from screening.continuum.radial import solve_radial

    if scene.graded:
        return solve_radial(scene.r_in, scene.r_out, scene.d0, load=scene.load, tol=tol,
                            require=require, material=scene.material)
    return solve_radial(scene.r_in, scene.r_out, scene.d0, scene.profile_kappa2,
                        load=scene.load, tol=tol, require=require)


def check_reference(scene):
    """The reference a concentric fem2d field is checked against (module docstring)
    and its name for the report."""
    if scene.graded:
        ref = radial_reference(scene, 1e-12, min(1e-3 * scene.tol, 1e-8))
        return ref, f"the radial model (its own estimate {ref.error_estimate:.1e})"
    return scene.closed_form(), "the closed form"


def estimate_polar(scene, sol):
    """(estimate, kind): the true relative L2 error against :func:`check_reference`,
    from the field's values on a Gauss rule of p+3 points per direction
    (``Solution.l2_error``), times :data:`CHECK_MARGIN`."""
    ref, what = check_reference(scene)
    est = CHECK_MARGIN * sol.l2_error(radial_field_function(ref, scene.load))
    return est, (f"fem2d: relative L2 error against {what}, Gauss rule of p+3 points "
                 f"per direction x {CHECK_MARGIN}")


def estimate_triangles(scene, sol, order, h, scale, solver):
    """(estimate, kind) of a triangle solution of order ``order`` at inner size ``h``
    [length] against the reference (axisymmetric scenes), by the solve's own
    quadrature times :data:`QUADRATURE_MARGIN`; else (estimate, kind, extra):
    Richardson on this mesh and two coarser ones with the order observed on them
    (:func:`screening.scene.observed.richardson`), ``extra`` holding the observed
    order and the max-norm estimate."""
    if scene.axisymmetric:
        ref, what = check_reference(scene)
        exact = radial_field_function(ref, scene.load)
        est = QUADRATURE_MARGIN * sol.errors(exact, intorder="solve")["l2_rel"]
        return est, (f"fem2d: relative L2 error against {what}, degree-2p quadrature "
                     f"x {QUADRATURE_MARGIN}")
    # Richardson with the order observed on three meshes: h, c h and c^2 h (c <= 1.5,
    # less if the inner circle of the coarsest would get under 8 edges)
    c = min(1.5, math.sqrt(0.999 * 2 * math.pi * scene.r_in / 8 / h))
    if c < 1.1:
        raise ParameterError("h", "too coarse for a Richardson error estimate: need h <= "
                                  f"{2 * math.pi * scene.r_in / 8 / 1.1**2:.4g}")
    from screening.fem import solver as fem
    from screening.scene.observed import difference, richardson

    coarse = []
    for f in (c, c * c):
        m, _ = triangle_mesh(scene, order, f * h, f * scale)
        coarse.append(fem.solve(m, order, scene.material, scene.load_function(),
                                solver=solver))
    d2, d1 = difference(sol, coarse[0]), difference(coarse[0], coarse[1])
    l2, mx, q = richardson(d1, d2, c, c, order)
    return l2, (f"fem2d: Richardson on meshes h, {c:.3g} h, {c * c:.3g} h with the order "
                "observed on them (capped at p+1), x safety factor (screening.scene."
                "observed)"), {"difference_l2": d2.l2, "observed_order": q,
                               "max_error_estimate": mx}


def radial_field_function(f, load):
    """``x (2, n) -> d (2, n)``: the profile ``f`` (closed form or radial field) along
    r̂ (radial load) or θ̂ (rotation) about the origin [length]."""
    def exact(x):
        r = np.hypot(x[0], x[1])
        v = f.displacement(np.clip(r, f.r_in, f.r_out))
        if load == "rotation":
            return np.array([-v * x[1] / r, v * x[0] / r])
        return np.array([v * x[0] / r, v * x[1] / r])

    return exact


def l2_difference(fine, coarse):
    """|u_fine - u_coarse|_L2 / |u_fine|_L2 by the fine basis's quadrature (degree 2p;
    :func:`screening.scene.observed.difference`): quadrature points in the slivers the
    coarse mesh does not cover take the fine field there (they carry O(h^3) area and
    a zero difference is the least wrong)."""
    from screening.scene.observed import difference

    return difference(fine, coarse).l2
