"""The a priori plans of the two fem2d families and the one refinement loop."""

import math
from dataclasses import dataclass, field, replace

import pytest

from screening.errors import ParameterError
from screening.scene import planning
from screening.scene.calibration import polar_model
from screening.scene.planning import (MAX_DOFS, PolarMesh, TriangleMesh, plan_polar,
                                      plan_triangles, refine)
from screening.scene.scene import Scene

SC = Scene(5.0, 50.0, 1.0, kappa2=0.01, tol=1e-6)


@dataclass(frozen=True)
class FakePlan:
    """A plan whose k-th mesh has the k-th error of ``errors``."""

    scene: object
    errors: tuple
    k: int = 0
    need: float = 10.0
    strict: bool = False
    tries: int = 4
    family = "X"
    order = 2
    inner_size = 1.0
    refined_with: list = field(default_factory=list, compare=False)

    def dofs(self):
        return self.need

    def build(self):
        return ("mesh", self.k), {"k": self.k}

    def attempt(self, ndofs, est):
        return {"k": self.k, "dofs": ndofs, "error_estimate": est}

    def refined(self, tol, est):
        self.refined_with.append((tol, est))
        return replace(self, k=self.k + 1)


class FakeSolution:
    ndofs = 7


@pytest.fixture
def fake_fem(monkeypatch):
    from screening.fem import solver

    monkeypatch.setattr(solver, "solve", lambda m, order, material, load, solver: FakeSolution())


def _check(plan, sol, history):
    assert [h[0].k for h in history] == list(range(plan.k))  # the earlier attempts
    return plan.errors[plan.k], "fake"


def test_refine_stops_at_the_first_mesh_that_passes(fake_fem):
    done = refine(FakePlan(SC, (1e-3, 1e-5, 1e-7, 1e-9)), 1e-6, _check)
    assert done.plan.k == 2 and done.error_estimate == 1e-7 and done.params == {"k": 2}
    assert [a["k"] for a in done.attempts] == [0, 1, 2] and done.error_kind == "fake"


def test_a_lenient_family_returns_its_last_miss_with_a_refusal(fake_fem):
    plan = FakePlan(SC, (1e-3, 1e-4, 1e-5, 2e-6))
    done = refine(plan, 1e-6, _check)
    assert done.plan.k == 3 and done.error_estimate == 2e-6 and len(done.attempts) == 4
    assert "ask for tol >= 2e-06" in done.refusal
    assert len(plan.refined_with) == 3  # no refinement after the last mesh
    one = refine(FakePlan(SC, (1e-3,), tries=1), 1e-6, _check)
    assert one.error_estimate == 1e-3 and len(one.attempts) == 1 and one.refusal
    assert refine(FakePlan(SC, (1e-7,)), 1e-6, _check).refusal is None


def test_a_strict_family_returns_its_best_miss_and_stops_at_a_stall(fake_fem):
    done = refine(FakePlan(SC, (1e-3, 1e-4, 1e-5, 2e-6), strict=True), 1e-6, _check)
    assert done.plan.k == 3 and done.error_estimate == 2e-6
    assert "fem2d X2: 4 meshes reached 2e-06 at best" in done.refusal
    # a stall: the best attempt (the first), not the last, is returned
    done = refine(FakePlan(SC, (1e-5, 2e-5, 1e-9), strict=True), 1e-6, _check)
    assert done.plan.k == 0 and done.error_estimate == 1e-5 and len(done.attempts) == 2
    assert "2 meshes reached 1e-05 at best" in done.refusal
    assert "ask for tol >= 1e-05" in done.refusal


def test_no_estimate_yet_refines_and_goes_on(fake_fem):
    done = refine(FakePlan(SC, (None, None, 1e-7), strict=True), 1e-6, _check)
    assert done.plan.k == 2 and done.error_estimate == 1e-7 and done.refusal is None
    assert [a["error_estimate"] for a in done.attempts] == [None, None, 1e-7]


def test_an_unaffordable_mesh_is_refused_before_it_is_built(fake_fem):
    with pytest.raises(ParameterError, match="no mesh was tried; ask for a larger tol"):
        refine(FakePlan(SC, (1.0,), need=2 * MAX_DOFS), 1e-6, _check)


@dataclass(frozen=True)
class GrowingPlan(FakePlan):
    """A FakePlan whose dofs pass MAX_DOFS at the third mesh."""

    def dofs(self):
        return (10, 1000, 2 * MAX_DOFS)[self.k]

    def attempt(self, ndofs, est):
        return {"k": self.k, "dofs": (10, 1000)[self.k], "error_estimate": est}


def test_an_unaffordable_refinement_returns_the_best_field(fake_fem):
    done = refine(GrowingPlan(SC, (1e-3, 1e-4, 1e-5), strict=True), 1e-6, _check)
    assert done.plan.k == 1 and done.error_estimate == 1e-4
    assert "would need ~2e+06 dofs" in done.refusal and "is returned" in done.refusal
    assert "ask for tol >= 0.0001" in done.refusal and "higher order" not in done.refusal


def test_the_tol_advised_is_rounded_up():
    assert planning._g(1.2341e-6) == "1.24e-06" and planning._g(2e-6) == "2e-06"
    assert float(planning._g(9.9951e-5)) >= 9.9951e-5 and planning._g(None) == "no estimate"


def test_polar_plan_is_the_cheapest_order_and_refines_both_sizes():
    first, plans = plan_polar(SC, SC.tol)
    assert list(plans) == list(polar_model().orders)
    assert first.predicted_s == min(p.predicted_s for p in plans.values())
    assert isinstance(first, PolarMesh) and first.strict and first.family == "Q"
    assert first.inner_size == 2 * math.pi * SC.r_in / first.n_theta
    k = math.sqrt(SC.kappa2)
    assert first.h_max == first.step / k
    finer = first.refined(SC.tol, 100 * SC.tol)  # factor clamped to 0.5
    assert finer.step == first.step * 0.5
    assert finer.n_theta == max(first.n_theta + 1, math.ceil(first.n_theta / 0.5))
    assert finer.cells > first.cells and finer.predicted_s > first.predicted_s


def test_triangle_plan_sizes_and_refinement():
    p = plan_triangles(SC, 1e-4, None, None)
    assert isinstance(p, TriangleMesh) and p.order == 3 and p.tries == 4 and not p.fixed
    assert p.h == min(5.0 * (1e-4 / planning._C_SCREENED) ** 0.25, 2 * math.pi * 5.0 / 12,
                      45.0 / 2)
    given = plan_triangles(SC, 1e-4, 2, 1.5)
    assert given.fixed and given.tries == 1 and given.h == 1.5 and given.order == 2
    assert given.scale == 1.5 / min(5.0 * (1e-4 / planning._C_SCREENED) ** (1 / 3),
                                    2 * math.pi * 5.0 / 12, 45.0 / 2)
    coarse = p.refined(1e-4, 1e4)  # factor clamped to 0.25
    assert coarse.h == p.h * 0.25 and coarse.scale == p.scale * 0.25
    assert p.refined(1e-4, 1.6e-3).h == p.h * (0.9 * (1e-4 / 1.6e-3) ** 0.25)
    assert p.attempt(10, 1e-3) == {"h": p.h, "dofs": 10, "error_estimate": 1e-3}


def test_size_cap_and_kappa_scale():
    assert planning.kappa_scale(Scene(5.0, 50.0, 1.0)) is None
    assert planning.kappa_scale(SC) == 0.1
    assert planning.size_cap(SC, 1.0, 2.0) == 0.15 * 1.0 * 2.0 / 0.1
    rot = Scene(5.0, 50.0, 1.0, kappa2=0.01, kappa_t2=0.04, load="rotation")
    assert planning.kappa_scale(rot) == 0.2


def test_size_cap_grows_with_the_order():
    # P3: the measured cap; P6 at 1e-6 4.4x coarser (error ~ (κ h)^(p+1)), so a P6
    # plan on a decaying scene fits where the P3 cap would ask 1.3e6 dofs a priori
    sc = Scene(5.0, 50.0, 1.0, kappa2=0.01, tol=1e-6)
    assert planning.size_cap(sc, 1.0, 1.0, 3) == pytest.approx(0.15 / 0.1)
    assert planning.size_cap(sc, 1.0, 1.0, 1) == planning.size_cap(sc, 1.0, 1.0, 3)
    assert planning.size_cap(sc, 1.0, 1.0, 6) == pytest.approx(
        0.15 * 10**1.5 * 1e-6 ** (1 / 7) / 0.1)
    far = Scene(4.182, 100.86, 1.0, kappa2=-0.004183, offset=50.86, load="rotation")
    assert planning.plan_triangles(far, 1e-6, 6, None).dofs() < planning.MAX_DOFS
