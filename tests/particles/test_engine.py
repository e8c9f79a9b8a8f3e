"""The relaxation engine: LAMMPS's forces against the independent numpy calculator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.files import load_packing

KN = 2e5


def _forces(rx):
    """LAMMPS's force on every disk (ordered by id) and its potential energy."""
    rx._cmd(["run 0"])
    ids = rx.lmp.numpy.extract_atom("id")[: rx.n]
    f = np.asarray(rx.lmp.numpy.extract_atom("f")[: rx.n, :2])[np.argsort(ids)]
    return f, rx.lmp.get_thermo("pe") * rx.n


@pytest.mark.parametrize("method", ["fire-lepton", "fire-gran"])
def test_pair_force_at_a_known_overlap_is_hertz(tmp_path, method):
    """Two disks overlapping by δ = 0.05, far from the wall and the central disk: LAMMPS's
    pair force (lepton's derivative of the energy expression, gran/hertz/history's
    force) is ``kn √R_eff δ^{3/2}`` along the line of centres, the energy ``0.4 f δ``."""
    r = np.array([0.55, 0.5])
    x = np.array([[10.0, 3.0], [11.0, 3.0]])
    box = Container(100.0, 1.0, KN, KN)
    rx = Relaxer(li.METHODS[method], Disks(np.array([1, 2]), np.array([li.LARGE, li.SMALL]), r, x), box,
                 workdir=tmp_path)
    try:
        f, e = _forces(rx)
    finally:
        rx.close()
    delta, reff = 0.05, 0.55 * 0.5 / 1.05
    f_hertz = KN * math.sqrt(reff) * delta ** 1.5
    assert f[0] == pytest.approx([-f_hertz, 0.0], rel=1e-9, abs=1e-9 * f_hertz)
    assert f[1] == pytest.approx([f_hertz, 0.0], rel=1e-9, abs=1e-9 * f_hertz)
    if method == "fire-lepton":  # granular pair styles carry no energy
        assert e == pytest.approx(0.4 * f_hertz * delta, rel=1e-9)


def test_lammps_forces_equal_numpy_forces(packed):
    """LAMMPS's force on each disk (pair + boundary callback) is the numpy Hertz sum."""
    out, _ = packed
    d = load_packing(out)
    # squeeze a little so the forces are large and unbalanced
    radius = d["radius"] * 1.001
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    rx = Relaxer(li.METHODS["fire"], Disks(d["ids"], d["types"], radius, d["x"]), box, workdir=out)
    try:
        f, _ = _forces(rx)
        x, r = rx.gather()
    finally:
        rx.close()
    c = C.contacts(x, r, box)
    assert np.abs(f - c.force).max() < 1e-9 * np.abs(c.force).max()


def test_set_r_c_replaces_the_container(packed):
    out, _ = packed
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    rx = Relaxer(li.METHODS["fire-gran"], Disks.of_packing(d), box, workdir=out)
    try:
        rx.set_r_c(1.1 * box.r_c)
        assert rx.container == box.with_r_c(1.1 * box.r_c)
        assert rx.boundary.container is rx.container  # the Python boundary sees the new disk
        f, _ = _forces(rx)
    finally:
        rx.close()
    c = C.contacts(d["x"], d["radius"], box.with_r_c(1.1 * box.r_c))
    assert np.abs(f - c.force).max() < 1e-9 * np.abs(c.force).max()
