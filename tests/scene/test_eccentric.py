"""The Möbius family of off-centre scenes: its estimate never below the true error,
the family choice, the info it reports, and agreement with the P3 triangles."""

import numpy as np
import pytest

from screening.scene.eccentric import EccentricMesh, plan_eccentric
from screening.scene.observed import difference, observed_order
from screening.scene.scene import Scene
from screening.scene.solve import solve
from tests.scene.eccentric_cases import random_scenes, solve_eccentric, true_errors


def _check_honest(scenes, tols):
    for sc in scenes:
        for tol in tols:
            done = solve_eccentric(sc, tol)
            l2, mx = true_errors(sc, done)
            assert done.refusal is None and done.error_estimate <= tol, (sc, tol)
            assert done.error_estimate >= l2, (sc, tol, done.error_estimate, l2)
            # the max-norm estimate is reported, not a bound (docs/fem.md): of the
            # right size (0.96-15x the true max error over seeds 7 and 29, docs/fem.md)
            assert 0.5 * mx <= done.extra["max_error_estimate"] <= 30 * mx, (sc, tol)


def test_estimate_is_never_below_the_true_error_5_scenes():
    _check_honest(random_scenes(5), (1e-4, 1e-6))


@pytest.mark.slow
def test_estimate_is_never_below_the_true_error_30_scenes():
    # 30 seeded scenes x 3 tols, reference Q_(p+2) on a 1.5x finer mesh
    _check_honest(random_scenes(30), (1e-4, 1e-6, 1e-8))


def test_observed_order_inverts_its_model():
    for q, c1, c2 in ((5.0, 1.5, 1.5), (6.3, 1.5, 3.0), (2.0, 1.2, 2.5)):
        d2 = 1.0
        d1 = d2 * c2**q * (c1**q - 1) / (c2**q - 1)
        assert observed_order(d1, d2, c1, c2, 20) == pytest.approx(q, rel=1e-10)
    assert observed_order(1.0, 2.0, 1.5, 1.5, 20) is None  # differences grow
    assert observed_order(1e9, 1.0, 1.5, 1.5, 8) == 8  # capped


def test_every_off_centre_scene_picks_the_mobius_family():
    # seed 31 #21 at 1e-4: P3 triangles under the earlier dofs rule (4.3 s, 12x
    # NGSolve's time in benchmarks/results/fem_offcentre.md before), Möbius Q4 now
    sc = random_scenes(22, 31)[21]
    res = solve(sc, tol=1e-4)
    assert res.info["generator"] == "eccentric-quads" and res.tol_met


def test_off_centre_scene_reports_order_and_max_norm_and_agrees_with_p3():
    sc = Scene(10.0, 100.0, 1.0, offset=40.0, tol=1e-6)
    res = solve(sc)
    assert res.info["generator"] == "eccentric-quads" and res.tol_met
    assert "Richardson" in res.error_kind and res.info["observed_order"] > 3
    assert res.info["max_error_estimate"] > 0
    # the P3 triangles at their own estimate: the Möbius field is ~100x more accurate,
    # so the difference is the triangles' true error, which their estimate (observed
    # order x safety factor 3) bounds without being wildly pessimistic (4.2x measured)
    tri = solve(sc, order=3, tol=1e-5)
    d = difference(res.field, tri.field).l2
    assert res.error_estimate < 0.1 * tri.error_estimate
    assert d <= tri.error_estimate < 10 * d, (d, tri.error_estimate)
    assert tri.info["observed_order"] > 3 and tri.info["max_error_estimate"] > 0


def test_plan_sizes_and_refinement():
    sc = Scene(5.0, 60.0, 1.0, offset=20.0, tol=1e-6)
    p = plan_eccentric(sc, 1e-6)
    assert isinstance(p, EccentricMesh) and p.order == 6 and p.n_theta >= 6
    nxt = p.refined(1e-6, None)
    assert nxt.n_theta == int(np.ceil(1.5 * p.n_theta)) and nxt.n_r > p.n_r
    far = p.refined(1e-6, 1e3)  # clamped at 4x finer
    assert far.n_theta == int(np.ceil(p.n_theta / 0.25))
    assert p.dofs() == 2 * (p.order * p.n_r + 1) * p.order * p.n_theta
