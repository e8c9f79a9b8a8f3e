"""Driving the engine to a force tolerance (judged in numpy)."""

from __future__ import annotations

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import R_LARGE, R_SMALL
from screening.particles.relax import Relaxed, relax, relax_damped, release_rattlers

KN = 2e5


def _relaxer(d, out, method):
    return Relaxer(li.METHODS[method], Disks.of_packing(d),
                   Container(float(d["r_out"]), float(d["r_c"]), KN, KN), workdir=out)


def test_fire_and_md_reach_the_same_state(packed):
    out, _ = packed
    d = load_packing(out)
    res = {}
    for m in ("fire", "md"):
        rx = _relaxer(d, out, m)
        try:
            s = float(d["radius_scale"]) * 1.0002
            rx.set_radii(s * R_SMALL, s * R_LARGE)
            rx.set_dynamics(30.0)
            res[m] = relax(rx, 1e-7, 2_000_000, progress=None)
            x, r = rx.gather()
        finally:
            rx.close()
        assert isinstance(res[m], Relaxed)
        # the returned summary is that of the final positions
        assert res[m].state == C.summary(x, r, Container(float(d["r_out"]), float(d["r_c"]), KN, KN))
    assert res["fire"].converged and res["md"].converged
    assert res["fire"].state.pressure == pytest.approx(res["md"].state.pressure, rel=1e-6)


def test_relax_gives_up_at_the_evaluation_budget(packed):
    out, _ = packed
    d = load_packing(out)
    rx = _relaxer(d, out, "fire")
    try:
        s = float(d["radius_scale"]) * 1.01
        rx.set_radii(s * R_SMALL, s * R_LARGE)
        rx.set_dynamics(30.0)
        r = relax(rx, 1e-9, 20, progress=None)
    finally:
        rx.close()
    assert r.converged is False and r.state.fmax > 1e-9


def test_relax_damped_needs_a_dynamics_method(packed):
    out, _ = packed
    d = load_packing(out)
    rx = _relaxer(d, out, "fire")
    try:
        with pytest.raises(ParameterError, match="damped-dynamics method"):
            relax_damped(rx, 1e-6, 100, progress=None)
    finally:
        rx.close()


def test_loaded_rattler_is_moved_off_its_contacts():
    """A disk pressed into one neighbour only (a rattler carrying a force) moves along its
    force until it touches nothing; the others stay."""
    box = Container(20.0, 1.0, KN, KN)
    x = np.array([[5.0, 0.0], [5.95, 0.0], [12.0, 0.0]])
    r = np.array([0.5, 0.5, 0.5])
    x2, moved = release_rattlers(x, r, box, force_tol=1e-6)
    assert moved == 2  # both disks of the pair are rattlers with a load
    assert np.hypot(*C.contacts(x2, r, box).force.T).max() == 0.0
    assert np.array_equal(x2[2], x[2])
    assert release_rattlers(x2, r, box, force_tol=1e-6)[1] == 0
