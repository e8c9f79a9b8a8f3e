r"""The fem2d family of off-centre scenes: :math:`Q_p` on the Möbius image of the polar
quadrilaterals (:func:`screening.fem.mesh.eccentric_quads`, exact geometry), checked
by Richardson with the convergence order observed on the attempts themselves
(:mod:`screening.scene.observed`).

A plan is the order :math:`p`, :math:`n_\theta` angles and :math:`n_r` layers of the
image annulus :math:`\rho < |w| < 1`.  Graded (the default): the nodes equidistribute
the densities of :class:`screening.fem.mesh.grading.ImageGrading` for the scene's
length scale (:func:`image_grading`: the distance to the hole, capped by the
screening length), and the counts are their totals over the relative size
:math:`s` of :math:`e \approx A s^{p+1}`.  Uniform (``graded=False``, the grid before
the grading): equal angles, cells about square in the image,
:math:`n_r \approx n_\theta \ln(1/\rho)/2\pi`.  The first three meshes grow by
:data:`RATIO` in both counts (the order needs three solutions); a miss after them
jumps to the size the observed order predicts for ``tol``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from screening.scene.observed import difference, richardson

__all__ = ["RATIO", "ORDERS", "EccentricMesh", "final_angles", "image_grading",
           "plan_eccentric", "EccentricCheck"]

RATIO = 1.5  # size ratio of successive meshes before the order is known
_TRIES = 6
# order and error constant A of e ~ A (2 pi / n_theta)^(p+1) per tol (the first
# choice only: the loop measures and corrects)
ORDERS = ((1e-5, 4), (1e-7, 6), (0.0, 8))
_A = 0.01  # the uniform grid
# the graded grid, e ~ A_p s^(p+1): 1.5x the largest e / s^(p+1) of Q4/Q6/Q8 on the
# calibration family (tests/scene/eccentric_cases.random_scenes(14, seed=7), s = 0.6
# and 0.9 (0.9 only for Q8), true error against Q_(p+2) 1.5x finer: 6.0e-5, 1.3e-6,
# 2.2e-8; medians ~2.5e-5, 1.6e-7, 1.1e-9)
_A_GRADED = {4: 9e-5, 6: 1.9e-6, 8: 3.2e-8}


@dataclass(frozen=True)
class EccentricMesh:
    """One mesh of the Möbius family: order, angles ``n_theta``, layers ``n_r``, and
    whether they are graded (:func:`image_grading`) or uniform in the image."""

    scene: object
    order: int
    n_theta: int
    n_r: int
    graded: bool = True

    family = "Q"
    strict = True
    tries = _TRIES

    @property
    def element(self):
        grid = "graded" if self.graded else "uniform"
        return f"Q{self.order} (GLL nodes), Möbius-polar map, {grid} image grid"

    @property
    def size(self):
        """The relative cell size (n_theta n_r)^(-1/2) the Richardson ratios use."""
        return 1.0 / math.sqrt(self.n_theta * self.n_r)

    @property
    def inner_size(self):
        """Mean arc length of a cell on the hole [length]."""
        return 2 * math.pi * self.scene.r_in / self.n_theta

    def dofs(self):
        p = self.order
        return 2 * (p * self.n_r + 1) * p * self.n_theta

    def build(self):
        """(mesh, the parameters reported in ``Result.info``)."""
        from screening.fem.mesh import eccentric_quads

        from screening.fem.mesh import eccentric_grid

        sc, mob = self.scene, _mobius(self.scene)
        if self.graded:
            radii, angles = image_grading(sc, self.order).nodes(self.n_theta, self.n_r)
            m = eccentric_grid(sc.r_in, sc.r_out, sc.offset, radii, angles)
        else:
            m = eccentric_quads(sc.r_in, sc.r_out, sc.offset, self.n_theta,
                                math.log(1 / mob.rho) / self.n_r)
        return m, {"generator": "eccentric-quads", "n_theta": self.n_theta, "n_r": self.n_r,
                   "graded": self.graded, "mobius_beta": mob.beta, "mobius_rho": mob.rho,
                   "elements": int(m.t.shape[1])}

    def attempt(self, ndofs, est):
        return {"n_theta": self.n_theta, "n_r": self.n_r, "dofs": ndofs,
                "error_estimate": est}

    def scaled(self, f):
        """The plan with both counts divided by ``f`` (< 1 refines)."""
        n_t = max(self.n_theta + 1, math.ceil(self.n_theta / f - 1e-9))
        n_r = max(self.n_r + 1, math.ceil(self.n_r / f - 1e-9))
        return EccentricMesh(self.scene, self.order, n_t, n_r, self.graded)

    def refined(self, tol, est):
        """The next mesh: :data:`RATIO` finer while no estimate exists, else the size
        of e = est (h'/h)^(p+1) = tol / 1.5, refining by 1.25 to 4 in size."""
        if est is None:
            return self.scaled(1 / RATIO)
        f = (tol / (1.5 * est)) ** (1.0 / (self.order + 1))
        return self.scaled(min(max(f, 0.25), 0.8))


def _mobius(scene):
    from screening.fem.mesh import MobiusMap

    return MobiusMap.from_circles(scene.r_in, scene.r_out, scene.offset)


def final_angles(scene, tol, order):
    r"""Angles of the mesh of modelled error ``tol / 1.5``: from
    :math:`e \approx A (2\pi/n_\theta)^{p+1}`, and for an oscillating field
    (:math:`\kappa^2 > 0`) at least :math:`2\pi\kappa|dz/dw|_{max}/(p/2)`, i.e. at most
    :math:`p/2` radians of the wave's phase across a cell where the image is most
    stretched."""
    from screening.scene.planning import kappa_scale

    n = 2 * math.pi / (tol / (1.5 * _A)) ** (1.0 / (order + 1))
    k = kappa_scale(scene)
    oscillating = scene.graded or max(scene.kappa2, scene.kappa_t2) > 0
    if k is not None and oscillating:
        n = max(n, 2 * math.pi * k * _mobius(scene).stretch()[1] / (0.5 * order))
    return n


def _layers(scene, n_theta):
    rho = _mobius(scene).rho
    return max(3, math.ceil(n_theta * math.log(1 / rho) / (2 * math.pi) - 1e-9))


def image_grading(scene, order):
    """The :class:`~screening.fem.mesh.grading.ImageGrading` of ``scene`` for Q``order``:
    length scale the distance to the hole centre, capped by the screening length
    1/κ (:func:`screening.scene.planning.kappa_scale`; growing with the decay of the
    amplitude where κ² < 0 everywhere)."""
    from screening.fem.mesh import ImageGrading, LengthScale
    from screening.scene.planning import kappa_scale

    k = kappa_scale(scene)
    decaying = not scene.graded and max(scene.kappa2, scene.kappa_t2) < 0
    return ImageGrading(_mobius(scene), float(scene.offset),
                        LengthScale(float(scene.r_in), k, decaying, int(order)))


def _relative_size(tol, order):
    """s of e = A_p s^(p+1) = tol / 1.5 on the graded grid, at most 2 pi / 6 (six
    angles on a circle)."""
    return min(2 * math.pi / 6, (tol / (1.5 * _A_GRADED[order])) ** (1.0 / (order + 1)))


def plan_eccentric(scene, tol, graded=True):
    """The first :class:`EccentricMesh`: the order of :data:`ORDERS` for ``tol``, and
    the mesh ``RATIO^2`` coarser than the one of modelled error ``tol / 1.5`` (so that
    the third mesh, the first with an estimate, is that one): graded, the totals of
    :func:`image_grading` over the relative size; uniform, :func:`final_angles`."""
    order = next(p for t, p in ORDERS if tol >= t)
    if not graded:
        n_t = max(6, math.ceil(final_angles(scene, tol, order) / RATIO**2))
        return EccentricMesh(scene, order, n_t, _layers(scene, n_t), False)
    s = _relative_size(tol, order) * RATIO**2
    t_theta, t_r = image_grading(scene, order).totals()
    return EccentricMesh(scene, order, max(6, math.ceil(t_theta / s - 1e-9)),
                         max(3, math.ceil(t_r / s - 1e-9)))


class EccentricCheck:
    """The error check of the family (``check`` of
    :func:`screening.scene.planning.refine`): None until three attempts exist, then
    the Richardson estimate of :func:`screening.scene.observed.richardson` on the last
    three, with the observed order and the max-norm estimate as extras.  Keeps the
    last difference so each solution is compared once."""

    def __init__(self):
        self._diffs = {}  # id(solution) -> its Difference from its predecessor

    def __call__(self, plan, sol, history):
        if not history:
            return None, _KIND
        (plan1, sol1), (plan2, sol2) = ([(None, None)] + history)[-2:]
        d2 = self._diffs[id(sol)] = difference(sol, sol2)
        if sol1 is None:
            return None, _KIND, {"difference_l2": d2.l2}
        d1 = self._diffs.get(id(sol2)) or difference(sol2, sol1)
        l2, mx, q = richardson(d1, d2, plan1.size / plan2.size, plan2.size / plan.size,
                               plan.order)
        return l2, _KIND, {"difference_l2": d2.l2, "observed_order": q,
                           "max_error_estimate": mx}


_KIND = ("fem2d: Richardson on the last three meshes with the order observed on them "
         "(capped at p+1), x safety factor (screening.scene.observed)")
