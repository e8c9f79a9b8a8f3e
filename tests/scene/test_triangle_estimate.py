"""The triangle path off centre (``solve(scene, order=p)``, curved P_p on the gmsh
mesh): its Richardson estimate, with the order observed on three meshes, never below
the true error (an independent Möbius Q10 reference), and the order it reports."""

import pytest

from screening.scene.observed import difference
from screening.scene.scene import Scene
from screening.scene.solve import solve
from tests.scene.eccentric_cases import random_scenes, reference


def _check_honest(scenes, orders, tols):
    for sc in scenes:
        ref = reference(sc)
        for p in orders:
            for tol in tols:
                res = solve(sc, tol=tol, order=p)
                true = difference(ref, res.field).l2
                # a miss (e.g. the 1e6-dof cap) comes back with its refusal
                assert res.tol_met or "refusal" in res.info, (sc, p, tol)
                assert res.error_estimate >= true, (sc, p, tol, res.error_estimate, true)
                assert "observed_order" in res.info, (sc, p, tol)


def test_triangle_estimate_is_never_below_the_true_error_2_scenes():
    _check_honest(random_scenes(2), (5,), (1e-4,))
    # and on those two the loop met tol with a measured order near the element's
    res = solve(random_scenes(1)[0], tol=1e-4, order=5)
    assert res.tol_met and res.info["observed_order"] > 4


@pytest.mark.slow
def test_triangle_estimate_is_never_below_the_true_error_30_scenes():
    # 30 seeded scenes (the Möbius family's test family, seed 29) x P4, P6 x 1e-4, 1e-6
    _check_honest(random_scenes(30), (4, 6), (1e-4, 1e-6))


def test_order_6_reports_its_observed_order_and_max_norm():
    res = solve(Scene(10.0, 100.0, 1.0, offset=40.0, tol=1e-6), order=6)
    assert res.info["generator"] == "gmsh" and res.info["order"] == 6 and res.tol_met
    assert "observed" in res.error_kind and res.info["max_error_estimate"] > 0
