r"""The fem2d model of a scene: plan the first mesh (:mod:`screening.scene.planning`),
run the refinement loop with the family's error check (:mod:`screening.scene.estimate`)
and wrap the last solution as a :class:`Result`."""

from __future__ import annotations

import time

from screening.scene import estimate
from screening.scene.eccentric import EccentricCheck, plan_eccentric
from screening.scene.planning import plan_polar, plan_triangles, refine
from screening.scene.scene import Result

__all__ = ["solve_fem2d"]


def solve_fem2d(scene, tol, order, h, solver):
    """Q_p on the polar quadrilaterals for axisymmetric scenes and on their Möbius
    image for off-centre ones, with neither ``order`` nor ``h`` given; P``order``
    triangles otherwise."""
    t_start = time.perf_counter()
    if scene.axisymmetric and order is None and h is None:
        plan, plans = plan_polar(scene, tol)
        done = refine(plan, tol, lambda p, sol, _: estimate.estimate_polar(scene, sol), solver)
        planned = {"planned": {str(p): {"n_theta": v.n_theta, "step": v.step,
                                        "cells": v.cells, "predicted_s": v.predicted_s}
                               for p, v in plans.items()}}
    # off centre the Möbius family beat the curved P3-P6 triangles on every scene
    # measured (benchmarks/results/fem_triangles.md; the rule before, Möbius where its
    # predicted dofs were at most twice the P3 plan's, picked P3 on 3 of 32 scenes at
    # 1e-4, at 6-14x NGSolve's time)
    elif not scene.concentric and order is None and h is None:
        done = refine(plan_eccentric(scene, tol), tol, EccentricCheck(), solver)
        planned = {}
    else:
        plan = plan_triangles(scene, tol, order, h)
        done = refine(plan, tol, lambda p, sol, _: estimate.estimate_triangles(
            scene, sol, p.order, p.h, p.scale, solver), solver)
        planned = {}
    sol = done.solution
    times = {"mesh": done.mesh_s, "assemble": sol.timings["assemble"],
             "solve": sol.timings["solve"], "estimate": done.estimate_s,
             "total": time.perf_counter() - t_start}
    info = {"order": done.plan.order, "element": done.plan.element, "solver": sol.solver,
            "attempts": done.attempts, **done.params, **planned}
    for key in ("observed_order", "max_error_estimate"):
        if key in done.extra:
            info[key] = done.extra[key]
    if done.refusal is not None:
        info["refusal"] = done.refusal
    return Result(model="fem2d", dofs=sol.ndofs, time_s=times,
                  error_estimate=done.error_estimate, error_kind=done.error_kind, tol=tol,
                  field=sol, scene=scene, info=info)
