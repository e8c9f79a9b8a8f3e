"""The Newton finish: balance to 1e-6 from near-balanced packings, rattlers, rotation, same basin."""

from __future__ import annotations

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.hessian import contact_geometry, rotation_field
from screening.particles.inflation.fire import relax_cascade
from screening.particles.lammps import input as li
from screening.particles.newton import newton_finish, rattler_mask
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import PackParams
from screening.particles.relax import relax

TOL = 1e-6


def _packing(tmp_path_factory, n, pressure, seed=1):
    out = tmp_path_factory.mktemp("newton") / f"p{n}_{pressure}_{seed}"
    pack(PackParams(n=n, pressure=pressure, seed=seed), out, progress=None)
    z = load_packing(out)
    box = Container(float(z["r_out"]), float(z["r_c"]), float(z["kn"]), float(z["kn_wall"]))
    return z, box


@pytest.fixture(scope="module", params=[(500, 0.4), (500, 20.0), (2000, 0.4), (2000, 20.0)],
                ids=lambda p: f"N{p[0]}-P{p[1]}")
def packed(request, tmp_path_factory):
    return _packing(tmp_path_factory, *request.param)


def _perturbed(x, radius, box, fmax=1e-4, seed=0):
    """``x`` plus a random displacement scaled to max |F| ≈ ``fmax`` (linear near balance)."""
    u = np.random.default_rng(seed).normal(size=x.shape)
    f1 = C.summary(x + 1e-8 * u, radius, box).fmax
    return x + (1e-8 * fmax / f1) * u


def test_perturbed_packing_is_balanced_at_the_same_pressure(packed):
    z, box = packed
    xp = _perturbed(z["x"], z["radius"], box)
    start = C.summary(xp, z["radius"], box)
    assert 5e-5 < start.fmax < 2e-4
    res = newton_finish(xp, z["radius"], box, force_tol=TOL)
    end = C.summary(res.x, z["radius"], box)  # the independent numpy balance
    assert res.converged and end.fmax < TOL and res.fmax == end.fmax
    assert abs(end.pressure / float(z["pressure"]) - 1) < 0.01
    assert res.iterations <= 5
    assert res.evaluations_equivalent == pytest.approx(res.wall_s / res.eval_cost_s)
    assert res.fmax_history[0] == pytest.approx(start.fmax, rel=1e-9)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    return _packing(tmp_path_factory, 500, 0.4)


def test_rattler_without_contacts_stays_and_a_loaded_one_is_freed(small):
    z, box = small
    x, radius = z["x"].copy(), z["radius"]
    g = contact_geometry(x, radius, box)
    free = np.flatnonzero(g.degree == 0)
    assert len(free) >= 2, "the packing has rattlers touching nothing"
    lone, pushed = free[0], free[1]
    # push the second one into its nearest neighbour: a loaded rattler with one contact
    others = np.delete(np.arange(len(x)), pushed)
    d = np.hypot(*(x[others] - x[pushed]).T) - radius[others] - radius[pushed]
    j = others[np.argmin(d)]
    u = (x[j] - x[pushed]) / np.hypot(*(x[j] - x[pushed]))
    x[pushed] += (d.min() + 2e-5) * u
    g = contact_geometry(x, radius, box)
    assert g.degree[pushed] == 1 and rattler_mask(g)[pushed]
    xp = _perturbed(x, radius, box, fmax=1e-4, seed=1)
    assert C.summary(xp, radius, box).fmax > 1e-4  # the rattler's contact force leads
    res = newton_finish(xp, radius, box, force_tol=TOL)
    assert res.converged and C.summary(res.x, radius, box).fmax < TOL
    assert res.released >= 1
    assert np.array_equal(res.x[lone], xp[lone])  # no force, no contact: it does not move
    assert contact_geometry(res.x, radius, box).degree[pushed] == 0


def _rotate(x, theta):
    c, s = np.cos(theta), np.sin(theta)
    return x @ np.array([[c, s], [-s, c]])


def test_rotation_mode_is_pinned_and_the_finish_rotates_with_the_state(small):
    """A rigid rotation keeps the balance (circular boundaries): the finish of a rotated
    state is the rotated finish, and no step moves along the rotation."""
    z, box = small
    radius = z["radius"]
    xp = _perturbed(z["x"], radius, box)
    theta = 1e-3  # 1e-3 rad moves the outer disks by ~0.02, far beyond the overlaps
    xr = _rotate(xp, theta)
    a = newton_finish(xp, radius, box, force_tol=TOL)
    b = newton_finish(xr, radius, box, force_tol=TOL)
    assert a.converged and b.converged
    scale = float(np.abs(a.x - xp).max())
    assert np.abs(b.x - _rotate(a.x, theta)).max() < 1e-3 * scale
    for start, end in ((xp, a.x), (xr, b.x)):
        t = rotation_field(start)
        mean_turn = np.sum(t * (end - start)) / np.sum(t * t)  # mean angular displacement
        assert abs(mean_turn) < 1e-6 * scale / float(np.abs(t).max())


def test_bad_input_names_the_parameter(small):
    z, box = small
    for kw, name in (({"force_tol": 0.0}, "force_tol"), ({"max_iter": 0}, "max_iter"),
                     ({"eval_cost_s": -1.0}, "eval_cost_s")):
        with pytest.raises(ParameterError) as e:
            newton_finish(z["x"], z["radius"], box, **kw)
        assert e.value.name == name
    with pytest.raises(ParameterError) as e:
        newton_finish(z["x"], z["radius"][:-1], box)
    assert e.value.name == "radius"


def non_affine_rms(x_end, x_start, keep):
    """rms of the displacement less its mean radial profile (30 radial bins), over ``keep``."""
    d = x_end - x_start
    rho = np.hypot(*x_start.T)
    er = x_start / rho[:, None]
    k = np.digitize(rho, np.linspace(rho.min(), rho.max(), 30))
    radial = np.sum(d * er, axis=1)
    mean = np.bincount(k, radial) / np.maximum(np.bincount(k), 1)
    na = d - mean[k][:, None] * er
    return float(np.sqrt(np.mean(np.sum(na[keep] ** 2, axis=1))))


def same_basin(z, box, growth=0.25):
    """Inflate the central disk by ``growth`` of its radius, FIRE to 1e-3, then FIRE on to 1e-6
    and, from the same 1e-3 state, the Newton finish: (rms difference, non-affine rms,
    rms of FIRE's remaining motion, the two end states' numpy summaries)."""
    big = box.with_r_c(box.r_c * (1 + growth))
    rx = Relaxer(li.METHODS["fire"], Disks.of_packing(z), big)
    try:
        loose = relax_cascade(rx, 1e-3, float(z["pressure"]), "loose", None)
        x_loose, radius = rx.gather()
        tight = relax(rx, TOL, 10_000_000, "tight", progress=None)
        x_fire, _ = rx.gather()
    finally:
        rx.close()
    assert loose.converged and tight.converged
    res = newton_finish(x_loose, radius, big, force_tol=TOL)
    assert res.converged
    keep = ~C.rattlers(len(radius), C.contacts(x_fire, radius, big))
    diff = float(np.sqrt(np.mean(np.sum((res.x - x_fire)[keep] ** 2, axis=1))))
    moved = float(np.sqrt(np.mean(np.sum((x_fire - x_loose)[keep] ** 2, axis=1))))
    return diff, non_affine_rms(x_fire, z["x"], keep), moved, C.summary(res.x, radius, big), tight.state


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_newton_ends_where_fire_ends_after_an_inflation(tmp_path_factory, seed):
    z, box = _packing(tmp_path_factory, 2000, 0.4, seed)
    diff, non_affine, moved, newton, fire = same_basin(z, box)
    assert newton.fmax < TOL and fire.fmax < TOL
    assert diff < 1e-4 * non_affine, (diff, non_affine)
    assert diff < 0.05 * moved, (diff, moved)  # and well within what FIRE still moved
    assert newton.pressure == pytest.approx(fire.pressure, rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_newton_ends_where_fire_ends_at_n5000(tmp_path_factory, seed):
    z, box = _packing(tmp_path_factory, 5000, 0.4, seed)
    diff, non_affine, moved, newton, fire = same_basin(z, box)
    assert newton.fmax < TOL and fire.fmax < TOL
    assert diff < 1e-4 * non_affine and diff < 0.05 * moved, (diff, non_affine, moved)
    assert newton.pressure == pytest.approx(fire.pressure, rel=1e-4)
