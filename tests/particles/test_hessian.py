"""The sparse Hertz Hessian against finite differences of the independent numpy forces."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.hessian import contact_geometry, hessian, rotation_field

H_STEP = 1e-8  # FD step (length units): truncation ~ (h/δ)², roundoff ~ 1e-16 |F| / h


def _jammed_ish(n=200, phi=0.9, seed=5):
    """Disks at φ = 0.9 (overlapping, so deep in contact with each other, the wall and
    the central disk) after a few descent steps that remove the worst overlaps."""
    rng = np.random.default_rng(seed)
    radius = np.where(rng.random(n) < 0.5, 0.45, 0.65)
    r_c = 2.0
    r_out = float(np.sqrt(np.sum(radius ** 2) / phi + r_c ** 2))
    box = Container(r_out, r_c, 2e5, 1.5e5)
    rho = np.sqrt(rng.uniform((r_c + 0.3) ** 2, (r_out - 0.3) ** 2, n))
    th = rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([rho * np.cos(th), rho * np.sin(th)])
    for _ in range(200):  # gradient descent with a step below 1/stiffness
        c = C.contacts(x, radius, box)
        x = x + 2e-5 * c.force / max(1.0, np.abs(c.force).max() * 2e-5 / 0.05)
    return x, radius, box


@pytest.fixture(scope="module")
def config():
    return _jammed_ish()


def _fd_hessian(x, radius, box):
    n = len(x)
    cols = []
    for k in range(2 * n):
        xp, xm = x.copy(), x.copy()
        xp.reshape(-1)[k] += H_STEP
        xm.reshape(-1)[k] -= H_STEP
        h = xp.reshape(-1)[k] - xm.reshape(-1)[k]  # the step as represented
        fp, fm = C.contacts(xp, radius, box).force, C.contacts(xm, radius, box).force
        cols.append(-(fp - fm).reshape(-1) / h)
    return np.column_stack(cols)


def test_config_touches_wall_and_central_disk(config):
    x, radius, box = config
    c = C.contacts(x, radius, box)
    assert len(c.wall) > 10 and len(c.centre) >= 3 and len(c.pairs) > 300


def test_energy_and_gradient_match_the_numpy_calculator(config):
    x, radius, box = config
    c = C.contacts(x, radius, box)
    g = contact_geometry(x, radius, box)
    assert g.energy == pytest.approx(c.energy, rel=1e-12)
    np.testing.assert_allclose(g.gradient, -c.force, rtol=0, atol=1e-10 * np.abs(c.force).max())


def test_hessian_matches_finite_differences_of_the_forces(config):
    x, radius, box = config
    h = hessian(contact_geometry(x, radius, box)).toarray()
    fd = _fd_hessian(x, radius, box)
    col_err = np.linalg.norm(h - fd, axis=0) / np.linalg.norm(fd, axis=0)
    assert np.all(np.linalg.norm(fd, axis=0) > 0)
    assert col_err.max() < 1e-6, col_err.max()
    # the wall and central-disk blocks are in it: without them the check fails
    g = contact_geometry(x, radius, box)
    none = g.disk[:0]
    bare = dataclasses.replace(g, disk=none, n_disk=g.n_disk[:0], rho_disk=g.rho_disk[:0],
                               d1_disk=g.d1_disk[:0], d2_disk=g.d2_disk[:0])
    bare_err = np.linalg.norm(hessian(bare).toarray() - fd, axis=0) / np.linalg.norm(fd, axis=0)
    assert bare_err.max() > 0.1


def test_hessian_is_symmetric(config):
    h = hessian(contact_geometry(*config))
    assert abs(h - h.T).max() <= 1e-12 * abs(h).max()


def test_rotation_is_a_zero_mode_up_to_the_torque_identity(config):
    """U is rotation invariant, so H t = −Jᵀ∇U exactly; in balance H t = 0."""
    x, radius, box = config
    g = contact_geometry(x, radius, box)
    h = hessian(g)
    t = rotation_field(x).reshape(-1)
    jg = np.column_stack([-g.gradient[:, 1], g.gradient[:, 0]]).reshape(-1)  # J ∇U
    ht = h @ t
    scale = abs(h).max() * np.abs(t).max()
    assert np.abs(ht - jg).max() < 1e-9 * scale
    assert np.abs(ht).max() > 1e-6 * scale  # out of balance: not zero by itself
