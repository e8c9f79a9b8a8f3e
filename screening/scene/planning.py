r"""Which fem2d mesh to try first, and the one loop that refines it until the error
check passes.

Two mesh families, each a frozen plan that knows its size, how to build itself and
how to refine after a miss:

:class:`PolarMesh`
    :math:`Q_p` on the polar quadrilaterals (concentric, radial or rotational load):
    the order and sizes of least predicted time whose modelled error
    :math:`A_\theta(p) (2\pi/n_\theta)^{p+1} + C_r(p) s^q` is ``tol / 1.5``
    (:func:`plan_polar`; constants :func:`screening.scene.calibration.polar_model`).
    A miss shrinks both sizes by :math:`\mathrm{clamp}(0.9 (tol/e)^{1/q}, 0.5, 0.9)`;
    a miss after four meshes, or a refinement that does not help, stops the loop.
:class:`TriangleMesh`
    :math:`P_1`-:math:`P_6` triangles (other scenes, or ``order``/``h`` given), inner
    size from :math:`e \approx C (h/r_{in})^{p+1}` (:func:`plan_triangles`); a miss
    shrinks h by :math:`\mathrm{clamp}(0.9 (tol/e)^{1/(p+1)}, 0.25, 0.9)`, and the
    fourth mesh is returned whatever its estimate (a given ``h``: the only one).

:class:`screening.scene.eccentric.EccentricMesh`
    :math:`Q_p` on the Möbius image of the polar quadrilaterals (off-centre scenes),
    checked by Richardson with the order observed on its own attempts.

:func:`refine` runs any of them: a mesh over :data:`MAX_DOFS` is not built; a loop
that stops short of tol returns its best attempt with a ``refusal`` (the reachable
tol in words), so ``Result.tol_met`` is False.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from screening.errors import ParameterError
from screening.scene.calibration import polar_model

__all__ = ["MAX_DOFS", "FIRST_MARGIN", "PolarMesh", "TriangleMesh", "Refined", "kappa_scale",
           "size_cap", "triangle_mesh", "polar_layout", "plan_polar", "plan_triangles",
           "refine"]

# a priori constants of e = C (h / r_in)^4 for P3, measured by hand on the reference
# scene (benchmarks/results/fem.md), not fitted by a script: the check-and-refine loop
# makes them non-critical
_C_ELASTIC = 3e-3
_C_SCREENED = 7e-3
_C_HOLE = 5e-3  # off-centre hole, offset 40 (benchmarks: 1e-4 at h = 2)
MAX_DOFS = 1_000_000  # keeps the direct factorisation within a few GB
# the polar plan aims this much below tol, so that the first mesh usually passes
FIRST_MARGIN = 1.5
_TRIES = 4  # meshes of one refinement loop at most


def kappa_scale(scene):
    """The screening wavenumber κ [1/length] the mesh must resolve: κ_L for a radial
    load on concentric circles (a curl-free field), κ_T for the rotational one
    (divergence-free), the larger of the two otherwise; None when 1/κ exceeds the
    domain 10 times (the field is then elastic to the mesh)."""
    if scene.graded:
        k2 = scene.material.max_abs_kappa2(
            scene.r_in if scene.concentric else 1e-3 * scene.r_in, scene.r_out,
            scene.load if scene.axisymmetric else None)
    elif scene.axisymmetric:
        k2 = abs(scene.profile_kappa2)
    else:
        k2 = max(abs(scene.kappa2), abs(scene.kappa_t2))
    if k2 == 0 or math.sqrt(k2) * scene.r_out < 0.1:
        return None
    return math.sqrt(k2)


def size_cap(scene, h, scale, order=3):
    r"""Triangle size cap [length] for P``order``: ``scale / κ`` times
    :math:`\min(0.2 p,\ 4.74\,tol^{1/(p+1)})` (the P_p error ~ (κ h)^(p+1); for
    P3 this is 0.15 min(4, (tol/1e-6)^(1/4)), the cap measured on the reference
    scene, and the constant is carried to P4-P6; P1 and P2 keep the P3 cap, which
    their refinement loop corrects), or None (no screening length to resolve)."""
    k = kappa_scale(scene)
    if k is None:
        return None
    p = max(3, int(order))
    kh = min(0.2 * p, 0.15 * 10**1.5 * scene.tol ** (1.0 / (p + 1)))
    return kh * scale / k


def triangle_mesh(scene, order, h, scale):
    """(mesh, parameters) of order ``order`` at inner size ``h`` [length], with the
    1/κ size cap scaled by ``scale`` too."""
    k = kappa_scale(scene)
    # screened solutions oscillate/decay on 1/kappa: cap the size there
    h_max = size_cap(scene, h, scale, order)
    from screening.fem import mesh as meshes

    if scene.concentric:
        # screened fields vary along r on 1/kappa and along theta only as a low
        # harmonic: radially longer cells pay (measured, benchmarks/results/fem.md)
        aspect = 2.0 if k is not None else 1.0
        m = meshes.annulus(scene.r_in, scene.r_out, h, geometry=order, aspect=aspect,
                           h_max=h_max, generator="structured")
        params = {"generator": "structured-polar", "aspect": aspect}
    else:
        m = meshes.disk_with_hole(scene.r_in, scene.r_out, scene.offset, h,
                                  geometry=order, h_max=h_max)
        params = {"generator": "gmsh", "grading": 1.0}
    params.update(h=h, h_max=h_max, elements=int(m.t.shape[1]))
    return m, params


@dataclass(frozen=True)
class TriangleMesh:
    """One mesh of the triangle family: order, inner size ``h`` [length], the factor
    ``scale`` of the 1/κ size cap, and whether ``h`` was given (no refinement)."""

    scene: object
    order: int
    h: float
    scale: float
    fixed: bool = False

    family = "P"
    strict = False  # an estimate that does not improve is not a stop: go on refining

    @property
    def tries(self):
        return 1 if self.fixed else _TRIES

    @property
    def element(self):
        return f"P{self.order} triangles"

    @property
    def inner_size(self):
        """Element size on the inner circle [length]."""
        return self.h

    def dofs(self):
        """Vector dofs of the mesh :meth:`build` would make, to refuse unaffordable
        ones before building them."""
        from screening.fem import mesh as meshes

        sc = self.scene
        h, h_max = self.h, size_cap(sc, self.h, self.scale, self.order)
        if sc.concentric:
            return meshes.structured_dofs(sc.r_in, sc.r_out, h, self.order,
                                          aspect=2.0 if kappa_scale(sc) is not None else 1.0,
                                          h_max=h_max)
        # isotropic graded gmsh mesh: elements ~ ∫ 2πρ dρ / (size²/2) with the size
        # min(h ρ/r_in, h_max) about the hole centre (within a factor ~2)
        rho = np.geomspace(sc.r_in, sc.r_out, 400)
        size = h * rho / sc.r_in
        if h_max is not None:
            size = np.minimum(size, h_max)
        nel = np.trapezoid(2 * np.pi * rho / (0.5 * size**2), rho)
        return 2 * nel * self.order**2 / 2

    def build(self):
        """(mesh, the parameters reported in ``Result.info``)."""
        return triangle_mesh(self.scene, self.order, self.h, self.scale)

    def attempt(self, ndofs, est):
        return {"h": self.h, "dofs": ndofs, "error_estimate": est}

    def refined(self, tol, est):
        factor = 0.9 * (tol / est) ** (1.0 / (self.order + 1))
        factor = min(max(factor, 0.25), 0.9)
        return replace(self, h=self.h * factor, scale=self.scale * factor)


@dataclass(frozen=True)
class PolarMesh:
    """One mesh of the polar-quadrilateral family: ``n_theta`` angles, radial step
    ``step`` (in units of min(r, 1/κ)), the radial size cap ``h_max`` = step/κ
    [length] (None when elastic to the mesh), its ``cells`` and predicted seconds."""

    scene: object
    order: int
    n_theta: int
    step: float
    h_max: float | None
    cells: int
    predicted_s: float

    family = "Q"
    strict = True  # a miss for good returns the best attempt with a refusal
    tries = _TRIES

    @property
    def element(self):
        return f"Q{self.order} (GLL nodes), polar map"

    @property
    def inner_size(self):
        """Arc length of one cell on the inner circle [length]."""
        return 2 * math.pi * self.scene.r_in / self.n_theta

    def dofs(self):
        from screening.fem import mesh as meshes

        sc = self.scene
        return meshes.polar_quad_dofs(sc.r_in, sc.r_out, self.n_theta, self.step, self.order,
                                      self.h_max)

    def build(self):
        """(mesh, the parameters reported in ``Result.info``)."""
        from screening.fem import mesh as meshes

        sc = self.scene
        m = meshes.polar_quads(sc.r_in, sc.r_out, self.n_theta, self.step, self.h_max)
        return m, {"generator": "polar-quads", "n_theta": self.n_theta, "step": self.step,
                   "h_max": self.h_max, "elements": int(m.t.shape[1])}

    def attempt(self, ndofs, est):
        return {"n_theta": self.n_theta, "step": self.step, "h_max": self.h_max,
                "dofs": ndofs, "error_estimate": est}

    def refined(self, tol, est):
        q = polar_model().orders[self.order].q
        f = min(max(0.9 * (tol / est) ** (1.0 / q), 0.5), 0.9)
        s = self.step * f
        n_t = max(self.n_theta + 1, math.ceil(self.n_theta / f))
        return polar_layout(self.scene, self.order, n_t, s)


def polar_layout(scene, order, n_t, s):
    """The :class:`PolarMesh` of Q``order`` with ``n_t`` angles and radial step ``s``."""
    from screening.fem import mesh as meshes

    k = kappa_scale(scene)
    h_max = None if k is None else s / k
    _, n_g, _, _, n_u, _ = meshes.quad_layout(scene.r_in, scene.r_out, n_t, s, h_max)
    cells = n_t * (n_g + n_u)
    return PolarMesh(scene, order, n_t, s, h_max, cells,
                     polar_model().cost.seconds(cells, order))


def _polar_plan(scene, tol, order):
    """The :class:`PolarMesh` of Q``order`` whose modelled error is ``tol``: half of it
    to the angular part, half to the radial one."""
    model = polar_model()
    c = model.orders[order]
    share = tol / 2.0
    n_t = max(model.n_theta_min, math.ceil(2 * math.pi / (share / c.a_theta)
                                           ** (1.0 / (order + 1)) - 1e-9))
    s = min(model.step_max, (share / c.c_r) ** (1.0 / c.q))
    return polar_layout(scene, order, n_t, s)


def plan_polar(scene, tol):
    """(the first :class:`PolarMesh`, the plans of every calibrated order): the order
    of least predicted time at modelled error ``tol / FIRST_MARGIN``."""
    aim = tol / FIRST_MARGIN
    plans = {p: _polar_plan(scene, aim, p) for p in polar_model().orders}
    order = min(plans, key=lambda p: plans[p].predicted_s)
    return plans[order], plans


def plan_triangles(scene, tol, order, h):
    """The first :class:`TriangleMesh`: order ``order`` (default 3), inner size
    ``h`` [length] if given, else from e = C (h/r_in)^(p+1) (calibrated for p = 3;
    lower orders are refined by the loop)."""
    order = order or 3
    k = kappa_scale(scene)
    C = _C_HOLE if not scene.concentric else (_C_SCREENED if k else _C_ELASTIC)
    h_auto = scene.r_in * (tol / C) ** (1.0 / (order + 1))
    h_auto = min(h_auto, 2 * math.pi * scene.r_in / 12, (scene.r_out - scene.r_in) / 2)
    # a given h scales the 1/kappa size cap with it, so that h alone sets the mesh
    scale = 1.0 if h is None else h / h_auto
    return TriangleMesh(scene, order, h_auto if h is None else h, scale, fixed=h is not None)


@dataclass(frozen=True)
class Refined:
    """What :func:`refine` ends with: the plan, mesh, parameters and solution of the
    attempt returned (the last one, or the best one after a refusal), its error
    estimate and how it was made, every attempt, the seconds of that mesh build and
    error check, the check's ``extra`` record of it, and ``refusal``: None when tol
    was met, else why the loop stopped short of tol (the best field is returned with
    it)."""

    plan: object
    mesh: object
    params: dict
    solution: object
    error_estimate: float
    error_kind: str
    attempts: list
    mesh_s: float
    estimate_s: float
    refusal: str | None = None
    extra: dict = field(default_factory=dict)


def refine(plan, tol, check: Callable, solver="auto") -> Refined:
    """Solve on ``plan``'s mesh, check, refine on a miss (module docstring).

    ``check(plan, solution, history) -> (estimate, kind)`` or ``(estimate, kind,
    extra)`` is the error check; ``history`` holds the (plan, solution) of the
    earlier attempts, ``estimate`` may be None (not measurable yet: refine and go
    on), ``extra`` (a dict) is added to the attempt's record.  A loop out of
    attempts, a strict family whose refinement no longer helps, and any family
    whose next mesh would exceed :data:`MAX_DOFS` return their best attempt with a
    ``refusal``; :class:`~screening.errors.ParameterError` naming
    ``tol`` only when not even the first mesh is affordable.
    """
    from screening.fem import solver as fem

    sc = plan.scene
    load = sc.load_function()
    attempts, done = [], []
    for attempt in range(plan.tries):
        need = plan.dofs()
        if need > MAX_DOFS:
            return _best(done, attempts, _refusal_size(tol, plan, need, attempts))
        t0 = time.perf_counter()
        m, params = plan.build()
        t_mesh = time.perf_counter() - t0
        sol = fem.solve(m, plan.order, sc.material, load, solver=solver)
        t0 = time.perf_counter()
        est, kind, *extra = check(plan, sol, [(d.plan, d.solution) for d in done])
        t_est = time.perf_counter() - t0
        extra = extra[0] if extra else {}
        attempts.append({**plan.attempt(sol.ndofs, est), **extra})
        done.append(Refined(plan, m, params, sol, est, kind, attempts, t_mesh, t_est,
                            extra=extra))
        if est is not None and est <= tol:
            return done[-1]
        scores = [a["error_estimate"] for a in attempts if a["error_estimate"] is not None]
        stalled = est is not None and len(scores) > 1 and est >= scores[-2]
        if attempt == plan.tries - 1 or (plan.strict and stalled):
            # out of attempts, or refining no longer helps (the rounding floor of
            # the factorisation): the best field, with what it reached
            best = _g(min(scores) if scores else None)
            return _best(done, attempts, f"{tol:g} is out of reach for fem2d "
                                         f"{plan.family}{plan.order}: {len(attempts)} meshes "
                                         f"reached {best} at best (last {sol.ndofs} dofs); "
                                         f"the best field is returned: ask for tol >= {best}")
        plan = plan.refined(tol, est)
    return done[-1]  # pragma: no cover - every path above returns


def _g(x):
    """``x`` rounded *up* to 3 significant digits (a tol the loop reached), or "no
    estimate"."""
    if x is None:
        return "no estimate"
    unit = 10.0 ** (math.floor(math.log10(x)) - 2)
    return f"{math.ceil(x / unit * (1 - 1e-12)) * unit:.3g}"


def _best(done, attempts, why):
    """The attempt of least error estimate, with ``why`` as its refusal (raised as
    a :class:`ParameterError` naming ``tol`` when no attempt has an estimate)."""
    scored = [d for d in done if d.error_estimate is not None]
    if not scored:
        raise ParameterError("tol", why)
    best = min(scored, key=lambda d: d.error_estimate)
    return replace(best, attempts=attempts, refusal=why)


def _refusal_size(tol, plan, need, attempts):
    """Why the next mesh is not built, and the tol already reached (the one to ask
    for: a larger mesh is not affordable)."""
    scored = [a for a in attempts if a["error_estimate"] is not None]
    if scored:
        a = min(scored, key=lambda a: a["error_estimate"])
        reached = (f"the best mesh reached {_g(a['error_estimate'])} with {a['dofs']} dofs "
                   f"and is returned: ask for tol >= {_g(a['error_estimate'])}")
    else:
        reached = "no mesh was tried; ask for a larger tol"
    return (f"{tol:g} is out of reach for fem2d {plan.family}{plan.order}: the next mesh "
            f"(h = {plan.inner_size:.3g}) would need ~{need:.2g} dofs (limit "
            f"{MAX_DOFS:.0e}); {reached}")
