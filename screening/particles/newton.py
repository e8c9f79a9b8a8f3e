"""A Newton finish: from a near-balanced state to a tight force tolerance at fixed radii.

A gradient method (FIRE) needs ~½√κ_c·ln(2/ε) force evaluations for its last decades
of force (κ_c: the stiffest contact curvature over the softest system-size mode),
thousands at N ≥ 2000.  Once the contact network has stopped changing, Newton's
method on the Hertz energy (:mod:`screening.particles.hessian`) converges
quadratically instead, each step one sparse direct factorisation
(:func:`scipy.sparse.linalg.splu`).  When that is depends on the pressure: after an
inflation (P ~ 70 around the grown disk) from max|F| ~ 1e-3 in 2 steps; in a packing
at P = 0.4 only from ~1e-5 (docs/particles.md, "Newton finish", has the measurements).

What makes the Hessian singular, and how each is handled:

* **rotation** about the centre (both boundary circles are centred at the origin): a
  zero mode in balance.  Pinned exactly by one constraint row, ``tᵀΔx = 0`` with
  ``t_i = (−y_i, x_i)`` on the non-rattlers, bordering the system (``[[H, t], [tᵀ, 0]]``);
* **rattlers** (fewer than three contacts after iterative removal, boundary contacts
  counted): carry no load in balance, and Newton's method converges only linearly on
  a contact closing to zero overlap (``f ∝ δ^{3/2}``: the overlap shrinks by 3 per
  step).  Loaded ones are moved off their contacts along their net force, to the
  first spot where they touch nothing (:func:`free_rattlers`); their dofs
  carry a shift ``10⁻⁶ k_typ`` (``k_typ`` the median contact curvature) so that a
  rattler touching nothing leaves the system regular;
* a negative curvature (a state not yet near a minimum of its contact network: at low
  pressure, soft modes of curvature ~10⁻⁵ k_typ make the Newton step of a 10⁻³ state
  far longer than the overlaps), anything else singular, or a step the quadratic model
  predicts poorly: a Levenberg–Marquardt shift ``μ k_typ`` on every dof, adapted from
  the gain ratio (:func:`_newton_step`), back to 0 once the model holds.

Each step is accepted by a short backtracking line search on the energy, with the
contact list recomputed at every trial point, so contacts may open or close; where the
energy decrease is below its rounding (``~10⁻¹¹ U``) it judges by the force norm.
Convergence is judged by the independent numpy calculator
(:func:`screening.particles.contacts.summary`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree

from screening.errors import ParameterError, require_positive
from screening.particles import contacts as _contacts
from screening.particles.container import Container
from screening.particles.hessian import ContactGeometry, contact_geometry, hessian, rotation_field

__all__ = ["NewtonFinish", "free_rattlers", "newton_finish", "rattler_mask"]

RATTLER_SHIFT = 1e-6   # of k_typ, on rattler dofs
ARMIJO = 1e-4          # sufficient decrease of the energy, of the predicted slope
ROUNDING = 1e-11       # relative size of energy changes below which the force norm judges
MAX_BACKTRACK = 4       # halvings tried before the shift is raised instead
MU_MIN = 1e-10          # of k_typ: the smallest non-zero Levenberg–Marquardt shift


@dataclass(frozen=True, eq=False)
class NewtonFinish:
    """The end of :func:`newton_finish`.

    Attributes
    ----------
    x : (N, 2) float array
        Final positions (length units).
    converged : bool
        max |net contact force| < ``force_tol`` (independent numpy balance).
    iterations : int
        Newton steps taken (each one factorisation or more).
    factorisations : int
        Sparse LU factorisations (more than ``iterations`` where a shift was raised).
    geometry_evaluations : int
        Contact-list, energy and force evaluations (line-search trials included).
    fmax : float
        Final max |net contact force| (force units), from :func:`contacts.summary`.
    pressure : float
        Final virial pressure (force/length).
    energy : float
        Final Hertz energy (energy units).
    n_rattlers : int
        Rattlers of the final state.
    released : int
        Loaded rattlers moved off their contacts along the way.
    wall_s : float
        Wall time of the finish (s).
    solve_s : float
        Of it, in assembling, factorising and solving the linear systems (s); the rest
        is contact lists, energies and forces (numpy).
    eval_cost_s : float
        Cost of one force evaluation that ``evaluations_equivalent`` counts in (s).
    eval_cost_of : str
        What ``eval_cost_s`` is: ``"given"`` (the caller's, e.g. LAMMPS's measured cost)
        or ``"numpy"`` (one :func:`contact_geometry` call, timed here).
    evaluations_equivalent : float
        ``wall_s / eval_cost_s``: the finish priced in force evaluations.
    fmax_history : tuple of float
        max |F| before every step and at the end (force units).
    """

    x: np.ndarray
    converged: bool
    iterations: int
    factorisations: int
    geometry_evaluations: int
    fmax: float
    pressure: float
    energy: float
    n_rattlers: int
    released: int
    wall_s: float
    solve_s: float
    eval_cost_s: float
    eval_cost_of: str
    evaluations_equivalent: float
    fmax_history: tuple


def rattler_mask(geometry: ContactGeometry, min_contacts: int = 3) -> np.ndarray:
    """Disks left with fewer than ``min_contacts`` contacts after iteratively removing
    rattlers (boundary contacts count; the rule of :func:`contacts.rattlers`)."""
    n = len(geometry.degree)
    is_r = np.zeros(n, dtype=bool)
    bound = np.bincount(geometry.disk, minlength=n)
    while True:
        p = geometry.pairs
        keep = ~(is_r[p[:, 0]] | is_r[p[:, 1]])
        z = np.bincount(p[keep].ravel(), minlength=n) + bound
        new = (z < min_contacts) & ~is_r
        if not new.any():
            return is_r
        is_r |= new


def _overlap(p, i, nb, x, radius, container):
    """Largest overlap of disk ``i`` placed at ``p`` with neighbours ``nb`` and the boundary."""
    o = float(np.max(radius[nb] + radius[i] - np.hypot(*(x[nb] - p).T))) if len(nb) else -np.inf
    rho = float(np.hypot(*p))
    return max(o, rho + radius[i] - container.r_out, radius[i] + container.r_c - rho)


def _typical_overlap(g: ContactGeometry) -> float:
    """Median overlap of the disk pairs (length units), from ``φ'/φ'' = −(2/3) δ``."""
    return float(np.median(-1.5 * g.d1_pair / g.d2_pair)) if len(g.d1_pair) else 0.0


def free_rattlers(x, radius, container: Container, geometry: ContactGeometry, force_tol: float):
    """Move every loaded rattler off its contacts: ``(x, number moved)``.

    Along its net force, by the smallest step after which it overlaps nothing: steps
    doubling from its current largest overlap find a free one (up to one radius), a
    bisection then shortens it to within 10⁻³ of the smallest, and it goes one typical
    overlap further where that leaves it half an overlap clear of everything.  A
    rattler with no free spot along its force within a radius stays where it is
    (Newton's step moves it).
    """
    rat = rattler_mask(geometry)
    fn = np.hypot(*geometry.gradient.T)
    todo = np.flatnonzero(rat & (fn > 0.1 * force_tol))
    if not len(todo):
        return x, 0
    x = x.copy()
    tree = cKDTree(x)
    margin = _typical_overlap(geometry)
    moved = 0
    for i in todo:
        u = -geometry.gradient[i] / fn[i]
        nb = np.asarray([j for j in tree.query_ball_point(x[i], 2 * radius.max() + 3 * radius[i]) if j != i],
                        dtype=int)
        lo, hi = 0.0, max(_overlap(x[i], i, nb, x, radius, container), 1e-15)
        while _overlap(x[i] + hi * u, i, nb, x, radius, container) > 0 and hi < radius[i]:
            lo, hi = hi, 2 * hi
        if _overlap(x[i] + hi * u, i, nb, x, radius, container) > 0:
            continue
        while hi - lo > 1e-3 * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _overlap(x[i] + mid * u, i, nb, x, radius, container) > 0 else (lo, mid)
        # a margin of one typical overlap: the backbone still settles by about that
        # much, and a rattler left just touching would be hit again
        if _overlap(x[i] + (hi + margin) * u, i, nb, x, radius, container) <= -0.5 * margin:
            hi += margin
        x[i] = x[i] + hi * u
        moved += 1
    return x, moved


def _fmax(g: ContactGeometry) -> float:
    return float(np.sqrt(np.max(np.sum(g.gradient ** 2, axis=1)))) if len(g.gradient) else 0.0


def _step(h, force, shift, t):
    """Solve ``(H + diag(shift)) Δ + t λ = F``, ``tᵀΔ = 0`` (one LU); ``None`` if singular."""
    a = (h + sp.diags(shift)).tocsc()
    k = sp.bmat([[a, sp.csc_matrix(t[:, None])], [sp.csc_matrix(t[None, :]), None]], format="csc")
    try:
        # symmetric mode (diagonal pivots, minimum degree on Aᵀ + A): 2-5x faster than
        # partial pivoting here; the dense border row is ordered last, a zero pivot
        # raises and the caller raises the shift
        lu = splu(k, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:  # "Factor is exactly singular"
        return None
    sol = lu.solve(np.concatenate([force, [0.0]]))
    return sol[:-1] if np.all(np.isfinite(sol)) else None


def _trial(x, dx, g, h, radius, container):
    """The point ``x + α dx`` (α = 1, ½, ¼, ⅛) first to decrease the energy enough, its
    geometry, the model's gain ratio at α = 1 (actual over predicted energy decrease),
    and the trials made; ``(None, None, ratio, trials)`` when none does."""
    d = dx.reshape(-1)
    slope = float(-np.dot(g.gradient.reshape(-1), d))  # F · Δ > 0: a descent direction
    pred = slope - 0.5 * float(d @ (h @ d))  # the quadratic model's decrease at α = 1
    fnorm = float(np.linalg.norm(g.gradient))
    ratio = 0.0
    for trial in range(1, MAX_BACKTRACK + 1):
        alpha = 0.5 ** (trial - 1)
        xt = x + alpha * dx
        gt = contact_geometry(xt, radius, container)
        gain = g.energy - gt.energy
        if trial == 1:
            ratio = gain / pred if pred > 0 else 0.0
        # an energy change this small is rounding: the force norm decides
        if alpha * slope < ROUNDING * abs(g.energy):
            if np.linalg.norm(gt.gradient) < fnorm:
                return xt, gt, 1.0, trial
        elif gain >= ARMIJO * alpha * slope:
            return xt, gt, ratio, trial
    return None, None, ratio, MAX_BACKTRACK


def _check(x, radius, force_tol, max_iter, eval_cost_s):
    x = np.asarray(x, dtype=float)
    radius = np.asarray(radius, dtype=float)
    if x.ndim != 2 or x.shape[1] < 2 or len(x) < 1:
        raise ParameterError("x", f"must be an (N, 2) array of disk centres, got shape {x.shape}")
    if radius.shape != (len(x),) or not np.all(radius > 0):
        raise ParameterError("radius", f"must be {len(x)} positive radii, got shape {radius.shape}")
    require_positive("force_tol", force_tol)
    if not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ParameterError("max_iter", f"must be an integer >= 1, got {max_iter!r}")
    if eval_cost_s is not None:
        require_positive("eval_cost_s", eval_cost_s)
    return x[:, :2].copy(), radius


def _newton_step(x, g, radius, container, mu):
    """One Levenberg–Marquardt step: ``(x, g, μ, factorisations, trials, solve seconds)``.

    ``μ`` (of ``k_typ``) shifts every dof; it is raised ×10 (and the step solved again)
    while the step does not descend or no backtracked length decreases the energy, and
    after a step the quadratic model predicted poorly (gain ratio < ¼); lowered ×10
    after a good one (> ¾), to 0 below 10⁻¹⁰: pure Newton once the model holds.
    ``x`` is ``None`` when even ``μ = 1`` fails.
    """
    t0 = time.perf_counter()
    h = hessian(g)
    k_typ = float(np.median(g.d2_pair)) if len(g.d2_pair) else 1.0
    rat = np.repeat(rattler_mask(g), 2)
    # the rotation of the backbone: rattler dofs are held by their own shift, and a
    # multiplier's rounding must not move them
    t = np.where(rat, 0.0, rotation_field(x).reshape(-1))
    force = -g.gradient.reshape(-1)
    facts = trials = 0
    solve_s = time.perf_counter() - t0  # the assembly
    while mu <= 1.0:
        t1 = time.perf_counter()
        dx = _step(h, force, np.where(rat, RATTLER_SHIFT * k_typ, 0.0) + mu * k_typ, t)
        facts += 1
        solve_s += time.perf_counter() - t1
        if dx is not None and np.dot(force, dx) > 0:
            xn, gn, ratio, n_trials = _trial(x, dx.reshape(-1, 2), g, h, radius, container)
            trials += n_trials
            if xn is not None:
                mu = mu / 10 if ratio > 0.75 else (max(10 * mu, MU_MIN) if ratio < 0.25 else mu)
                return xn, gn, (0.0 if mu < MU_MIN else mu), facts, trials, solve_s
        mu = max(10 * mu, MU_MIN)
    return None, g, mu, facts, trials, solve_s


def newton_finish(x, radius, container: Container, force_tol: float = 1e-6, max_iter: int = 50,
                  eval_cost_s: float | None = None) -> NewtonFinish:
    """Balance disks ``x`` at fixed ``radius`` to max |net contact force| < ``force_tol``.

    Parameters
    ----------
    x : (N, 2) array
        A near-balanced state (length units), e.g. FIRE stopped at max|F| ~ 1e-3.
    radius : (N,) array
        Disk radii (length units); fixed.
    container : Container
    force_tol : float
        Force tolerance (force units), judged by :func:`contacts.summary`.
    max_iter : int
        Newton steps at most (``converged`` False beyond).
    eval_cost_s : float, optional
        Cost of one force evaluation (s) to price the finish in; default: one numpy
        :func:`contact_geometry` call of ``x``, timed here (``eval_cost_of`` says which).

    Returns
    -------
    NewtonFinish
    """
    x, radius = _check(x, radius, force_tol, max_iter, eval_cost_s)
    t0 = time.perf_counter()
    g = contact_geometry(x, radius, container)
    cost, cost_of = (eval_cost_s, "given") if eval_cost_s else (time.perf_counter() - t0, "numpy")
    evals, facts, released, history, steps, solve_s, mu = 1, 0, 0, [], 0, 0.0, 0.0
    while True:
        x, moved = free_rattlers(x, radius, container, g, force_tol)
        if moved:
            released += moved
            g, evals = contact_geometry(x, radius, container), evals + 1
        history.append(_fmax(g))
        if history[-1] < force_tol or steps == max_iter:
            break
        xn, g, mu, n_facts, n_trials, n_solve = _newton_step(x, g, radius, container, mu)
        facts, evals, steps, solve_s = facts + n_facts, evals + n_trials, steps + 1, solve_s + n_solve
        if xn is None:
            break
        x = xn
    s = _contacts.summary(x, radius, container)
    wall = time.perf_counter() - t0
    return NewtonFinish(x=x, converged=s.fmax < force_tol, iterations=steps, factorisations=facts,
                        geometry_evaluations=evals, fmax=s.fmax, pressure=s.pressure, energy=s.energy,
                        n_rattlers=s.n_rattlers, released=released, wall_s=wall, solve_s=solve_s,
                        eval_cost_s=cost, eval_cost_of=cost_of, evaluations_equivalent=wall / cost,
                        fmax_history=tuple(history))
