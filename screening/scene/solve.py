r"""The model-choosing ``solve`` of a :class:`~screening.scene.scene.Scene`.

A :class:`Scene` is the whole experiment: the domain (annulus, or disk with an
off-centre hole), the load on the inner circle, the material and the accuracy asked.
:func:`solve` picks the cheapest model that can reach that accuracy:

``"closed-form"``
    concentric circles with a radial or rotational load on a homogeneous isotropic
    material: Eq. 1 / Eq. 2 / the I1-K1 form (:mod:`screening.continuum.theory`, tens of
    microseconds).  Its error estimate is the rounding bound measured against
    50-digit references, :math:`10\epsilon(1 + A + r_{in}/(r_{out}-r_{in}))` with
    :math:`A = 1/\min_n|1-\kappa^2/\kappa_n^2|` the resonance amplification.
``"radial"``
    the same geometry on a *graded* material (λ, μ, Γ functions of r, which has no
    closed form), or when forced: the 1D radial model (:mod:`screening.continuum.radial`,
    Chebyshev collocation, a few ms to 1e-12).  Its error estimate is the spectral
    self-convergence.
``"fem2d"``
    everything else (off-centre hole, a callable load), or when forced
    (:mod:`screening.fem.solver`).  Concentric scenes with a radial or rotational load:
    Q_p (GLL nodes, p = 4-10) on the polar quadrilaterals with their exact map, the
    order and sizes of least predicted time from the error model
    :math:`e \approx A_\theta(p) (2\pi/n_\theta)^{p+1} + C_r(p)\,s^{q_p}` (radial
    cells of size :math:`s\min(r, 1/\kappa)`) fitted on a calibration family
    (``python -m benchmarks.calibration.calibrate_polar``, :mod:`screening.scene.calibration`), checked
    against the closed form or the radial model (the true error).  Off-centre scenes:
    Q_p on the Möbius image of the polar quadrilaterals (exact geometry; angles and
    layers graded from the map's metric and the field's length scale), checked by
    Richardson with the order observed on its own attempts
    (:mod:`screening.scene.eccentric`): measured faster than the curved P_p triangles
    on every off-centre scene.  Other scenes (or ``order``/``h`` given): P1-P6
    triangles, P3 by default, on a graded gmsh mesh whose boundary triangles are
    blended exactly onto the circles, first size from
    :math:`e \approx C (h/r_{in})^{p+1}`, checked by Richardson on meshes 1.5x and
    2.25x coarser with the order observed on them.  A miss refines the mesh
    and solves again; a loop that stops short of tol returns its best field with
    ``tol_met`` False and ``info["refusal"]`` (the tol to ask for).

Errors are relative L2 norms of the displacement over the domain (fem2d) or relative
max norms of the profile (radial).  The planning and the refinement loop are in
:mod:`screening.scene.planning`, the error checks in :mod:`screening.scene.estimate`.
"""

from __future__ import annotations

from dataclasses import replace

from screening.errors import ParameterError, require_positive
from screening.fem.elements import TRIANGLE_ORDERS
from screening.scene.axisymmetric import solve_closed_form, solve_radial_model
from screening.scene.fem2d import solve_fem2d
from screening.scene.scene import Result, Scene

__all__ = ["solve", "MODELS"]

MODELS = ("auto", "closed-form", "radial", "fem2d")


def solve(scene: Scene, tol=None, model="auto", order=None, h=None, solver="auto") -> Result:
    r"""Solve ``scene`` to ``tol`` with the cheapest adequate model.

    Parameters
    ----------
    scene : Scene
    tol : float, optional
        Overrides ``scene.tol``.
    model : {"auto", "closed-form", "radial", "fem2d"}
        ``"auto"``: when :attr:`Scene.axisymmetric` and neither ``order`` nor ``h``
        is given, the closed form (homogeneous material) or the radial model
        (graded material); else fem2d.
    order : {1, 2, 3, 4, 5, 6}, optional
        fem2d on curved P``order`` triangles (default: the Q_p families where they
        apply, else P3).
    h : float, optional
        fem2d element size at the inner circle [length]; fixes the mesh (no
        refinement loop; the estimate is still reported).
    solver : str
        Linear solver (:func:`screening.fem.solver.solve_linear`).

    Returns
    -------
    Result

    Raises
    ------
    ParameterError
        Bad input, a radial model for a non-axisymmetric scene, or a fem2d tol whose
        first mesh would already exceed 1e6 dofs.
    ResonanceError
        κ on a resonance of the concentric annulus.
    """
    if not isinstance(scene, Scene):
        raise ParameterError("scene", "must be a screening.scene.scene.Scene")
    if model not in MODELS:
        raise ParameterError("model", f"must be one of {MODELS}, got {model!r}")
    if tol is not None:
        scene = replace(scene, tol=tol)
    model, h = _choose_model(scene, model, order, h)
    if model == "closed-form":
        return solve_closed_form(scene, scene.tol)
    if model == "radial":
        return solve_radial_model(scene, scene.tol)
    if scene.axisymmetric and not scene.graded:
        scene.closed_form()  # raises ResonanceError exactly at a resonance
    return solve_fem2d(scene, scene.tol, order, h, solver)


def _choose_model(scene, model, order, h):
    """(the model ``solve`` runs, the checked ``h``): ``model`` checked against the
    scene and the fem2d options, or the pick of ``"auto"``."""
    if order is not None and (isinstance(order, bool) or order not in TRIANGLE_ORDERS):
        raise ParameterError("order", f"must be an integer 1-6, got {order!r}")
    if h is not None:
        h = require_positive("h", h)
    if model == "auto":
        if scene.axisymmetric and order is None and h is None:
            return ("radial" if scene.graded else "closed-form"), h
        return "fem2d", h
    if model in ("closed-form", "radial"):
        if not scene.axisymmetric:
            raise ParameterError("model", f"{model} needs concentric circles and a "
                                          "radial or rotational load; use fem2d")
        if order is not None or h is not None:
            raise ParameterError("model", "--order/--h apply to fem2d only")
        if model == "closed-form" and scene.graded:
            raise ParameterError("model", "closed-form needs a homogeneous "
                                          "material; use radial for a graded one")
    return model, h
