r"""Scenes and the model that solves them.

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
    (``benchmarks/calibrate_polar.py``), checked against the closed form or the
    radial model (the true error).  Other scenes (or ``order``/``h`` given): P1-P4
    triangles, P3 by default on a graded gmsh mesh from
    :math:`e \approx C (h/r_{in})^{4}`, checked by
    Richardson extrapolation against a mesh 1.5x coarser.  A miss refines the mesh
    and solves again (at most 4 solves in all).

Errors are relative L2 norms of the displacement over the domain (fem2d) or relative
max norms of the profile (radial).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Literal, Union

import numpy as np

from screening.errors import ParameterError, require_finite, require_positive
from screening.continuum.material import Material
from screening.continuum.radial import RadialField, solve_radial
from screening.continuum.theory import RadialSolution

__all__ = ["Scene", "Result", "solve", "MODELS"]

MODELS = ("auto", "closed-form", "radial", "fem2d")
# a priori constants of e = C (h / r_in)^4 for P3, measured on the reference scene
# (benchmarks/results/fem.md); the check-and-refine loop makes them non-critical
_C_ELASTIC = 3e-3
_C_SCREENED = 7e-3
_C_HOLE = 5e-3  # off-centre hole, offset 40 (benchmarks: 1e-4 at h = 2)
_MAX_DOFS = 1_000_000  # keeps the direct factorisation within a few GB
# concentric scenes (radial or rotational load): Q_p on the polar quadrilaterals
# (exact geometry), error e ~ A_theta (2 pi/n_theta)^(p+1) + C_r s^q, constants per
# order p = the maxima over a calibration family (seed 7, not the benchmark's seed
# 15; benchmarks/calibrate_polar.py, results/fem_calibration.json):
#   p: (A_theta, C_r, q)
_POLAR_MODEL = {4: (5.03e-04, 3.32e-04, 4.04), 5: (6.87e-06, 4.79e-05, 4.66),
                6: (1.27e-07, 6.77e-06, 5.36), 8: (2.38e-11, 1.54e-07, 6.55),
                10: (1.98e-14, 4.50e-09, 7.42)}
# predicted seconds a cells^alpha (p+1)^beta, fitted on the same runs
_POLAR_COST = (1.95e-05, 0.830, 3.055)
_POLAR_MIN_THETA = 4
_POLAR_MAX_STEP = 1.6  # the calibrated range of s
# the check's Gauss rule (p+3 points) was within 0.1 % of a degree-(2p+10) rule
# on every calibration run
_CHECK_MARGIN = 1.02
# triangles (order or h given): their degree-2p check underestimates by up to 10 %
_QUADRATURE_MARGIN = 1.15
_FIRST_MARGIN = 1.5


def _is_graded(material):
    return isinstance(material, Material) and material.graded


@dataclass(frozen=True)
class Scene:
    r"""One experiment.

    Parameters
    ----------
    r_in, r_out : float
        Hole and wall radius [length], ``0 < r_in < r_out``.
    d0 : float
        Displacement imposed on the inner circle [length].
    kappa2 : float
        Signed :math:`\kappa_L^2 = \Gamma/(\lambda+2\mu)` [1/length²]; 0 is elastic.
    kappa_t2 : float, optional
        Signed :math:`\kappa_T^2 = \Gamma/\mu`; default :math:`3\kappa_L^2`
        (:meth:`screening.continuum.material.Material.from_kappa`).
    load : {"radial", "rotation"} or callable
        :math:`d_0\hat r`, :math:`d_0\hat\theta` about the hole centre, or
        ``x (2, n) -> d (2, n)`` (then ``d0`` only sets the scale of the output).
    offset : float
        x coordinate of the hole centre [length]; 0 is the concentric annulus.
    material : screening.continuum.material.Material, optional
        Explicit :math:`(\lambda, \mu, \Gamma)`, constant or graded (callables of
        :math:`r = |x|`); replaces ``kappa2``/``kappa_t2``, which are then derived
        from it (None for a graded material).
    tol : float
        Accuracy asked (relative error), ``1e-13 <= tol < 1``.
    """

    r_in: float
    r_out: float
    d0: float
    kappa2: float = 0.0
    kappa_t2: float | None = None
    load: Union[Literal["radial", "rotation"], Callable] = "radial"
    offset: float = 0.0
    material: Material | None = None
    tol: float = 1e-6

    def __post_init__(self):
        r_in = require_positive("r_in", self.r_in)
        r_out = require_positive("r_out", self.r_out)
        if not r_in < r_out:
            raise ParameterError("r_in", f"must satisfy 0 < r_in < r_out, got "
                                         f"r_in={r_in!r}, r_out={r_out!r}")
        object.__setattr__(self, "r_in", r_in)
        object.__setattr__(self, "r_out", r_out)
        object.__setattr__(self, "d0", require_finite("d0", self.d0))
        offset = require_finite("offset", self.offset)
        if abs(offset) + r_in >= r_out:
            raise ParameterError("offset", "the hole must lie inside the wall: "
                                           f"|offset| + r_in < r_out, got {offset!r}")
        object.__setattr__(self, "offset", offset)
        if not (callable(self.load) or self.load in ("radial", "rotation")):
            raise ParameterError("load", "must be 'radial', 'rotation' or a callable, "
                                         f"got {self.load!r}")
        if self.material is None:
            m = Material.from_kappa(self.kappa2, self.kappa_t2)
        elif not isinstance(self.material, Material):
            raise ParameterError("material", "must be a screening.continuum.material.Material")
        elif _is_graded(self.material):
            for name in ("kappa2", "kappa_t2"):
                given = getattr(self, name)
                if given is not None and given != 0.0:
                    raise ParameterError(name, "contradicts a graded material (whose "
                                               "kappa depends on r); give one or the "
                                               "other")
            m = self.material
            object.__setattr__(self, "kappa2", None)
            object.__setattr__(self, "kappa_t2", None)
        else:
            m = self.material
            # kappa2/kappa_t2 are derived from an explicit material; a different value
            # given alongside it is a contradiction, not something to pick from
            for name, given, have in (("kappa2", self.kappa2, m.kappa2),
                                      ("kappa_t2", self.kappa_t2, m.kappa_t2)):
                if given is not None and (name == "kappa_t2" or given != 0.0) and \
                        not math.isclose(given, have, rel_tol=1e-12, abs_tol=0.0):
                    raise ParameterError(name, f"contradicts material (which gives "
                                               f"{have!r}); give one or the other")
        object.__setattr__(self, "material", m)
        if m.homogeneous:
            object.__setattr__(self, "kappa2", m.kappa2)
            object.__setattr__(self, "kappa_t2", m.kappa_t2)
        tol = require_finite("tol", self.tol)
        if not 1e-13 <= tol < 1:
            raise ParameterError("tol", f"must be in [1e-13, 1), got {tol!r}")
        object.__setattr__(self, "tol", tol)

    @property
    def concentric(self) -> bool:
        return self.offset == 0.0

    @property
    def axisymmetric(self) -> bool:
        """Concentric with a radial or rotational load: a 1D radial problem."""
        return self.concentric and self.load in ("radial", "rotation")

    @property
    def graded(self) -> bool:
        """The material varies with r (no closed form)."""
        return self.material.graded

    @property
    def profile_kappa2(self) -> float | None:
        r""":math:`\kappa^2` seen by the load: :math:`\kappa_L^2` (radial) or
        :math:`\kappa_T^2` (rotation); None for a graded material."""
        return self.kappa_t2 if self.load == "rotation" else self.kappa2

    @property
    def centre(self):
        return (self.offset, 0.0)

    def load_function(self):
        from screening.fem import loads as fem

        if self.load == "radial":
            return fem.radial_load(self.d0, self.centre)
        if self.load == "rotation":
            return fem.rotation_load(self.d0, self.centre)
        return self.load

    def closed_form(self) -> RadialSolution:
        """Closed form of an axisymmetric scene (:mod:`screening.continuum.theory`)."""
        if not self.axisymmetric:
            raise ParameterError("scene", "has no closed form: not axisymmetric")
        if self.graded:
            raise ParameterError("scene", "has no closed form: the material is graded "
                                          "(use the radial model)")
        return RadialSolution(self.r_in, self.r_out, self.d0, self.profile_kappa2,
                              load=self.load)


@dataclass
class Result:
    r"""What :func:`solve` returns.

    Attributes
    ----------
    model : {"closed-form", "radial", "fem2d"}
    dofs : int
        Unknowns of the final solve (0, collocation points, or free vector dofs).
    time_s : dict
        Seconds: ``mesh``, ``assemble``, ``solve``, ``estimate`` and ``total``
        (``total`` covers every attempt of the refinement loop; the first four are
        those of the final attempt).
    error_estimate : float
        Relative error estimate of the returned field.
    error_kind : str
        How it was obtained.
    tol : float
    field : RadialSolution, RadialField or screening.fem.solver.Solution
    scene : Scene
    info : dict
        Order, mesh size, attempts, solver.
    """

    model: str
    dofs: int
    time_s: dict
    error_estimate: float
    error_kind: str
    tol: float
    field: object
    scene: Scene
    info: dict = field(default_factory=dict)

    @property
    def tol_met(self) -> bool:
        return bool(self.error_estimate <= self.tol)

    def profile(self, r):
        r"""Angular average of :math:`d\cdot\hat r` (radial load or a callable) or
        :math:`d\cdot\hat\theta` (rotational load) on circles of radii ``r`` about the
        origin [length].  Circles must lie in the domain."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        sc = self.scene
        if not np.all(np.isfinite(r)):
            raise ParameterError("r", "radii must be finite")
        lo, hi = sc.r_in, sc.r_out
        if not sc.concentric:
            lo = abs(sc.offset) + sc.r_in
        if r.size and (r.min() < lo * (1 - 1e-12) or r.max() > hi * (1 + 1e-12)):
            raise ParameterError("r", f"circles about the origin must lie in the domain: "
                                      f"{lo!r} <= r <= {hi!r}")
        r = np.clip(r, lo, hi)
        if isinstance(self.field, (RadialField, RadialSolution)):
            return self.field.displacement(r)
        comp = "azimuthal" if sc.load == "rotation" else "radial"
        # nudge the end circles inside: points exactly on a boundary arc may fall a
        # rounding error outside every cell
        rr = np.clip(r, lo * (1 + 1e-12), hi * (1 - 1e-12))
        return self.field.angular_average(rr, component=comp)

    def to_dict(self, r=None):
        out = {"model": self.model, "dofs": int(self.dofs), "time_s": dict(self.time_s),
               "error_estimate": float(self.error_estimate),
               "error_kind": self.error_kind, "tol": self.tol,
               "tol_met": self.tol_met, **self.info}
        if r is not None:
            out["r"] = [float(v) for v in np.atleast_1d(r)]
            out["d"] = [float(v) for v in self.profile(r)]
        return out


def _check_model(model):
    if model not in MODELS:
        raise ParameterError("model", f"must be one of {MODELS}, got {model!r}")


def solve(scene: Scene, tol=None, model="auto", order=None, h=None, solver="auto"):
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
    order : {1, 2, 3, 4}, optional
        fem2d element order (default 3).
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
        Bad input, a radial model for a non-axisymmetric scene, or a tol that no
        affordable mesh reaches (> 1e6 dofs), with the error reached.
    ResonanceError
        κ on a resonance of the concentric annulus.
    """
    if not isinstance(scene, Scene):
        raise ParameterError("scene", "must be a screening.scene.core.Scene")
    _check_model(model)
    if tol is not None:
        scene = replace(scene, tol=tol)
    tol = scene.tol
    if order is not None and (isinstance(order, bool) or order not in (1, 2, 3, 4)):
        raise ParameterError("order", f"must be 1, 2, 3 or 4, got {order!r}")
    if h is not None:
        h = require_positive("h", h)
    if model == "auto":
        if scene.axisymmetric and order is None and h is None:
            model = "radial" if scene.graded else "closed-form"
        else:
            model = "fem2d"
    if model in ("closed-form", "radial"):
        if not scene.axisymmetric:
            raise ParameterError("model", f"{model} needs concentric circles and a "
                                          "radial or rotational load; use fem2d")
        if order is not None or h is not None:
            raise ParameterError("model", "--order/--h apply to fem2d only")
        if model == "closed-form":
            if scene.graded:
                raise ParameterError("model", "closed-form needs a homogeneous "
                                              "material; use radial for a graded one")
            return _solve_closed_form(scene, tol)
        return _solve_radial(scene, tol)
    if scene.axisymmetric and not scene.graded:
        scene.closed_form()  # raises ResonanceError exactly at a resonance
    return _solve_fem2d(scene, tol, order, h, solver)


def _solve_closed_form(scene, tol):
    """Eq. 1 / Eq. 2 / I1-K1 with its measured rounding bound (module docstring)."""
    from screening.continuum.radial import _resonance_amplification

    t0 = time.perf_counter()
    f = scene.closed_form()
    amp = _resonance_amplification(scene.r_in, scene.r_out, scene.profile_kappa2)
    est = 10 * np.finfo(float).eps * (1 + amp + scene.r_in / (scene.r_out - scene.r_in))
    if not est <= tol:
        raise ParameterError("tol", f"{tol:g} is below the closed form's rounding bound "
                                    f"{est:.2g} (resonance amplification {amp:.3g}); ask "
                                    f"for tol >= {est:.1g}")
    total = time.perf_counter() - t0
    times = {"mesh": 0.0, "assemble": 0.0, "solve": total, "estimate": 0.0,
             "total": total}
    return Result(model="closed-form", dofs=0, time_s=times, error_estimate=est,
                  error_kind="closed form: rounding bound 10 eps (1 + A + r_in/(r_out - "
                             "r_in)), A the resonance amplification (measured against "
                             "50-digit references)",
                  tol=tol, field=f, scene=scene, info={"amplification": amp})


def _solve_radial(scene, tol):
    t0 = time.perf_counter()
    # the radial model is so cheap that it always aims at 1e-12
    f = _radial_reference(scene, min(tol, 1e-12), tol)
    total = time.perf_counter() - t0
    times = {"mesh": 0.0, "assemble": f.timings["assemble"], "solve": f.timings["solve"],
             "estimate": 0.0, "total": total}
    return Result(model="radial", dofs=f.n + 1, time_s=times,
                  error_estimate=f.error_estimate,
                  error_kind="radial: max|f_N - f_N'|/max|f| (Chebyshev, N vs N/1.5)",
                  tol=tol, field=f, scene=scene,
                  info={"n": f.n, "variable": f.variable})


def _radial_reference(scene, tol, require):
    """The radial model of an axisymmetric scene (homogeneous or graded)."""
    if scene.graded:
        return solve_radial(scene.r_in, scene.r_out, scene.d0, load=scene.load, tol=tol,
                            require=require, material=scene.material)
    return solve_radial(scene.r_in, scene.r_out, scene.d0, scene.profile_kappa2,
                        load=scene.load, tol=tol, require=require)


def _kappa_scale(scene):
    """The screening length the mesh must resolve: 1/kappa_L for a radial load on
    concentric circles (a curl-free field), 1/kappa_T for the rotational one
    (divergence-free), the shorter of the two otherwise; None when it exceeds the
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


def _h_max(scene, h, scale):
    """Size cap 0.15 (tol/1e-6)^(1/4) scale / kappa (P3 error ~ (kappa h)^4), or None."""
    k = _kappa_scale(scene)
    if k is None:
        return None
    return 0.15 * min(4.0, (scene.tol / 1e-6) ** 0.25) * scale / k


def _mesh_for(scene, order, h, scale):
    """(mesh, seconds, parameters) at inner size h, with the radial cap scaled too."""
    k = _kappa_scale(scene)
    # screened solutions oscillate/decay on 1/kappa: cap the size there
    h_max = _h_max(scene, h, scale)
    from screening.fem import mesh as meshes

    t0 = time.perf_counter()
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
    return m, time.perf_counter() - t0, params


def _estimate_dofs(scene, order, h, scale):
    """Vector dofs of the mesh _mesh_for would build, to refuse unaffordable ones
    before building them."""
    from screening.fem import mesh as meshes

    k = _kappa_scale(scene)
    h_max = _h_max(scene, h, scale)
    if scene.concentric:
        return meshes.structured_dofs(scene.r_in, scene.r_out, h, order,
                                      aspect=2.0 if k is not None else 1.0, h_max=h_max)
    # isotropic graded gmsh mesh: elements ~ ∫ 2πρ dρ / (size²/2) with the size
    # min(h ρ/r_in, h_max) about the hole centre (within a factor ~2)
    rho = np.geomspace(scene.r_in, scene.r_out, 400)
    size = h * rho / scene.r_in
    if h_max is not None:
        size = np.minimum(size, h_max)
    nel = np.trapezoid(2 * np.pi * rho / (0.5 * size**2), rho)
    return 2 * nel * order**2 / 2


def _polar_scale(scene):
    """1/kappa for the radial sizes of the polar quadrilaterals, None when the
    field is elastic to the mesh (kappa r_out < 0.1)."""
    return _kappa_scale(scene)


def _polar_plan(scene, tol, order):
    """(n_theta, s, h_max, cells, predicted seconds) of Q``order`` on the polar
    quadrilaterals whose modelled error is ``tol``: half of it to the angular part
    ``A_theta (2 pi/n_theta)^(p+1)``, half to the radial ``C_r s^q`` (constants:
    :data:`_POLAR_MODEL`)."""

    a_theta, c_r, q_r = _POLAR_MODEL[order]
    share = tol / 2.0
    n_t = max(_POLAR_MIN_THETA, math.ceil(2 * math.pi / (share / a_theta)
                                          ** (1.0 / (order + 1)) - 1e-9))
    s = min(_POLAR_MAX_STEP, (share / c_r) ** (1.0 / q_r))
    return _polar_layout_for(scene, order, n_t, s)


def _polar_layout_for(scene, order, n_t, s):
    from screening.fem import mesh as meshes

    k = _polar_scale(scene)
    h_max = None if k is None else s / k
    _, n_g, _, _, n_u, _ = meshes.quad_layout(scene.r_in, scene.r_out, n_t, s, h_max)
    cells = n_t * (n_g + n_u)
    a, alpha, beta = _POLAR_COST
    return n_t, s, h_max, cells, a * cells**alpha * (order + 1) ** beta


def _solve_polar(scene, tol, solver):
    """fem2d Q_p on the polar quadrilaterals (exact geometry): the order and sizes
    of least predicted time whose modelled error is ``tol / _FIRST_MARGIN``
    (:func:`_polar_plan`), checked against the exact profile and refined on a miss
    (both sizes times ``clamp(0.9 (tol/e)^(1/q), 0.5, 0.9)``)."""
    from screening.fem import solver as fem
    from screening.fem import mesh as meshes

    t_start = time.perf_counter()
    aim = tol / _FIRST_MARGIN
    plans = {p: _polar_plan(scene, aim, p) for p in _POLAR_MODEL}
    order = min(plans, key=lambda p: plans[p][4])
    n_t, s, h_max, _, _ = plans[order]
    q = _POLAR_MODEL[order][2]
    attempts = []
    load = scene.load_function()
    for attempt in range(4):
        need = meshes.polar_quad_dofs(scene.r_in, scene.r_out, n_t, s, order, h_max)
        if need > _MAX_DOFS:
            _refuse(tol, order, 2 * math.pi * scene.r_in / n_t, need, attempts, "Q")
        t0 = time.perf_counter()
        m = meshes.polar_quads(scene.r_in, scene.r_out, n_t, s, h_max)
        t_mesh = time.perf_counter() - t0
        sol = fem.solve(m, order, scene.material, load, solver=solver)
        t0 = time.perf_counter()
        est, kind = _estimate_polar(scene, sol)
        t_est = time.perf_counter() - t0
        attempts.append({"n_theta": n_t, "step": s, "h_max": h_max, "dofs": sol.ndofs,
                         "error_estimate": est})
        if est <= tol:
            break
        if attempt == 3 or (len(attempts) > 1 and est >= attempts[-2]["error_estimate"]):
            # out of attempts, or refining no longer helps (the rounding floor of
            # the factorisation): refuse rather than return a miss
            raise ParameterError("tol", f"{tol:g} is out of reach for fem2d Q{order}: "
                                        f"{len(attempts)} meshes reached "
                                        f"{min(a['error_estimate'] for a in attempts):.3g}"
                                        f" at best (last {sol.ndofs} dofs); ask for a "
                                        "larger tol")
        f = min(max(0.9 * (tol / est) ** (1.0 / q), 0.5), 0.9)
        s *= f
        n_t = max(n_t + 1, math.ceil(n_t / f))
        n_t, s, h_max, _, _ = _polar_layout_for(scene, order, n_t, s)
    times = {"mesh": t_mesh, "assemble": sol.timings["assemble"],
             "solve": sol.timings["solve"], "estimate": t_est,
             "total": time.perf_counter() - t_start}
    info = {"order": order, "element": f"Q{order} (GLL nodes), polar map",
            "solver": sol.solver, "attempts": attempts,
            "generator": "polar-quads", "n_theta": n_t, "step": s, "h_max": h_max,
            "elements": int(m.t.shape[1]),
            "planned": {str(p): {"n_theta": v[0], "step": v[1], "cells": v[3],
                                 "predicted_s": v[4]} for p, v in plans.items()}}
    return Result(model="fem2d", dofs=sol.ndofs, time_s=times, error_estimate=est,
                  error_kind=kind, tol=tol, field=sol, scene=scene, info=info)


def _check_reference(scene):
    """The reference a concentric fem2d field is checked against, far more accurate
    than what it checks: the closed form (homogeneous) or the radial model (graded);
    and its name for the report."""
    if scene.graded:
        ref = _radial_reference(scene, 1e-12, min(1e-3 * scene.tol, 1e-8))
        return ref, f"the radial model (its own estimate {ref.error_estimate:.1e})"
    return scene.closed_form(), "the closed form"


def _estimate_polar(scene, sol):
    """The true relative L2 error against the closed form (homogeneous) or the
    radial model (graded), from the field's values on a Gauss rule of p+3 points per
    direction (``Solution.l2_error``), times the margin :data:`_CHECK_MARGIN`."""
    ref, what = _check_reference(scene)
    est = _CHECK_MARGIN * sol.l2_error(_radial_field_function(ref, scene.load))
    return est, (f"fem2d: relative L2 error against {what}, Gauss rule of p+3 points "
                 f"per direction x {_CHECK_MARGIN}")


def _refuse(tol, order, h, need, attempts, family="P"):
    reached = (f"the last mesh reached {attempts[-1]['error_estimate']:.3g} with "
               f"{attempts[-1]['dofs']} dofs" if attempts else "no mesh was tried")
    raise ParameterError("tol", f"{tol:g} is out of reach for fem2d {family}{order}: the "
                                f"next mesh (h = {h:.3g}) would need ~{need:.2g} "
                                f"dofs (limit {_MAX_DOFS:.0e}); {reached}; ask "
                                "for a larger tol or a higher order")


def _solve_fem2d(scene, tol, order, h, solver):
    if scene.axisymmetric and order is None and h is None:
        return _solve_polar(scene, tol, solver)
    order = order or 3
    t_start = time.perf_counter()
    k = _kappa_scale(scene)
    fixed_mesh = h is not None
    C = _C_HOLE if not scene.concentric else (_C_SCREENED if k else _C_ELASTIC)
    # a priori: e = C (h/r_in)^(p+1) (calibrated for p = 3; lower orders are refined
    # by the loop)
    h_auto = scene.r_in * (tol / C) ** (1.0 / (order + 1))
    h_auto = min(h_auto, 2 * math.pi * scene.r_in / 12, (scene.r_out - scene.r_in) / 2)
    # a given h scales the 1/kappa size cap with it, so that h alone sets the mesh
    scale = 1.0 if h is None else h / h_auto
    h = h_auto if h is None else h
    attempts = []
    load = scene.load_function()
    for attempt in range(1 if fixed_mesh else 4):
        need = _estimate_dofs(scene, order, h, scale)
        if need > _MAX_DOFS:
            _refuse(tol, order, h, need, attempts)
        m, t_mesh, params = _mesh_for(scene, order, h, scale)
        from screening.fem import solver as fem

        sol = fem.solve(m, order, scene.material, load, solver=solver)
        t0 = time.perf_counter()
        est, kind = _estimate(scene, sol, order, h, scale, solver)
        t_est = time.perf_counter() - t0
        attempts.append({"h": h, "dofs": sol.ndofs, "error_estimate": est})
        if est <= tol or fixed_mesh:
            break
        factor = 0.9 * (tol / est) ** (1.0 / (order + 1))
        factor = min(max(factor, 0.25), 0.9)
        h *= factor
        scale *= factor
    times = {"mesh": t_mesh, "assemble": sol.timings["assemble"],
             "solve": sol.timings["solve"], "estimate": t_est,
             "total": time.perf_counter() - t_start}
    info = {"order": order, "element": f"P{order} triangles", "solver": sol.solver, "attempts": attempts, **params}
    return Result(model="fem2d", dofs=sol.ndofs, time_s=times, error_estimate=est,
                  error_kind=kind, tol=tol, field=sol, scene=scene, info=info)


def _estimate(scene, sol, order, h, scale, solver):
    """Relative L2 error estimate of a fem2d solution."""
    if scene.axisymmetric:
        # the reference must be far more accurate than what it checks: the closed
        # form (homogeneous) or the radial model (graded); the L2 norm by the
        # solve's own quadrature (degree 2p, no new basis), which was measured to
        # underestimate the degree-(2p+4) value by up to 10 % on the scene family:
        # hence the factor
        ref, what = _check_reference(scene)
        exact = _radial_field_function(ref, scene.load)
        est = _QUADRATURE_MARGIN * sol.errors(exact, intorder="solve")["l2_rel"]
        return est, (f"fem2d: relative L2 error against {what}, degree-2p quadrature "
                     f"x {_QUADRATURE_MARGIN}")
    # Richardson: the same scene on a mesh 1.5x coarser (less if the inner circle
    # would get under 8 edges)
    c = min(1.5, 0.999 * 2 * math.pi * scene.r_in / 8 / h)
    if c < 1.1:
        raise ParameterError("h", "too coarse for a Richardson error estimate: need h <= "
                                  f"{2 * math.pi * scene.r_in / 8 / 1.1:.4g}")
    m, _, _ = _mesh_for(scene, order, c * h, c * scale)
    from screening.fem import solver as fem

    coarse = fem.solve(m, order, scene.material, scene.load_function(), solver=solver)
    diff = _l2_difference(sol, coarse)
    ratio = c ** (order + 1)
    return diff / (ratio - 1.0), ("fem2d: Richardson, |u_h - u_ch|_L2 / |u_h|_L2 / "
                                  f"(c^{order + 1} - 1), c = {c:.3g}")


def _radial_field_function(f, load):
    def exact(x):
        r = np.hypot(x[0], x[1])
        v = f.displacement(np.clip(r, f.r_in, f.r_out))
        if load == "rotation":
            return np.array([-v * x[1] / r, v * x[0] / r])
        return np.array([v * x[0] / r, v * x[1] / r])

    return exact


def _l2_difference(fine, coarse):
    """|u_fine - u_coarse|_L2 / |u_fine|_L2 by quadrature on the fine mesh."""
    from skfem import Basis

    b = Basis(fine.mesh, fine.basis.elem, intorder=2 * fine.order)
    x = b.mapping.F(b.X)  # (2, nel, nq)
    uf = np.array([np.asarray(b.interpolate(fine.u[0])),
                   np.asarray(b.interpolate(fine.u[1]))])
    pts = x.reshape(2, -1)
    uc = coarse(pts).reshape(uf.shape)
    # quadrature points in the slivers the coarse mesh does not cover: use the fine
    # field there (they carry O(h^3) area and a zero difference is the least wrong)
    uc = np.where(np.isfinite(uc), uc, uf)
    d2 = np.sum((uf - uc) ** 2, axis=0)
    n2 = np.sum(uf**2, axis=0)
    return float(np.sqrt(np.sum(d2 * b.dx) / np.sum(n2 * b.dx)))
