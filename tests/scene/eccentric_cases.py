"""Random off-centre scenes and the independent high-order reference of the Möbius
family's error checks (tests/scene/test_eccentric.py)."""

import math

import numpy as np

from screening.fem import solver as fem
from screening.scene.eccentric import (EccentricCheck, EccentricMesh, image_grading,
                                       plan_eccentric)
from screening.scene.observed import difference
from screening.scene.planning import refine
from screening.scene.scene import Scene

__all__ = ["random_scenes", "solve_eccentric", "true_errors", "reference"]


def random_scenes(n, seed=29):
    """``n`` off-centre scenes: r_in in [2, 10], r_out in [40, 120], the hole 10-80 %
    of the way to the wall on either side, elastic, oscillating (κ_L r_out <= 2) or
    decaying (q r_out <= 10), radial or rotational load."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        r_in, r_out = rng.uniform(2, 10), rng.uniform(40, 120)
        offset = rng.choice([-1, 1]) * rng.uniform(0.1, 0.8) * (r_out - r_in)
        kind = rng.integers(3)
        k2 = 0.0 if kind == 0 else ((rng.uniform(0.3, 2.0) / r_out) ** 2 if kind == 1
                                    else -(rng.uniform(1.0, 10.0) / r_out) ** 2)
        load = "rotation" if rng.random() < 0.3 else "radial"
        out.append(Scene(r_in, r_out, 1.0, kappa2=k2, offset=float(offset), load=load))
    return out


def solve_eccentric(scene, tol):
    """The Möbius family's refinement loop on ``scene`` at ``tol`` (a Refined)."""
    return refine(plan_eccentric(scene, tol), tol, EccentricCheck())


def true_errors(scene, done):
    """(relative L2, relative max) error of ``done``'s field against Q_(p+2) on a mesh
    1.5x finer in both counts (the same exact map, an independent discretisation
    about (1.5^(p+3)) / h^2 more accurate)."""
    plan = done.plan
    ref_plan = EccentricMesh(scene, plan.order + 2, math.ceil(1.5 * plan.n_theta),
                             math.ceil(1.5 * plan.n_r))
    m, _ = ref_plan.build()
    ref = fem.solve(m, ref_plan.order, scene.material, scene.load_function())
    d = difference(ref, done.solution)
    return d.l2, d.max


def reference(scene, order=10, size=0.7):
    """Q``order`` on the graded Möbius grid at relative size ``size`` (a Solution): an
    independent reference for the triangle path (exact geometry, another element;
    ~3e-9 or better on the random scenes, checked against NGSolve P10 in
    benchmarks/results/fem_offcentre.md)."""
    tt, tr = image_grading(scene, order).totals()
    plan = EccentricMesh(scene, order, max(6, math.ceil(tt / size)),
                         max(3, math.ceil(tr / size)))
    m, _ = plan.build()
    return fem.solve(m, order, scene.material, scene.load_function())
