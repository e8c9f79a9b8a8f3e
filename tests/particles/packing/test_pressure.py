"""The pressure-controlled minimisation (prepare="pressure"): the scale derivative
against finite differences, packings checked in numpy, the rotation zero mode, resume."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles import stop
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.packing.pressure import relax_to_pressure, scale_derivative
from tests.particles.conftest import KN

P_T = 1.0
PRESSURE = PackParams(n=500, pressure=P_T, seed=1, prepare="pressure")


@pytest.fixture(scope="module")
def controlled(tmp_path_factory):
    out = tmp_path_factory.mktemp("pfire") / "p1"
    return out, pack(PRESSURE, out, progress=None)


def _overlapping(rng, n=80):
    """Disks overlapping each other, the wall and the central disk."""
    box = Container(6.0, 1.5, KN, 3 * KN)
    rho = np.sqrt(rng.uniform(1.6 ** 2, 5.9 ** 2, n))
    th = rng.uniform(0, 2 * math.pi, n)
    x = np.c_[rho * np.cos(th), rho * np.sin(th)]
    r0 = np.where(rng.random(n) < 0.5, R_SMALL, R_LARGE)
    return x, r0, box


def test_scale_derivative_is_the_energy_gradient_and_exceeds_the_virial():
    x, r0, box = _overlapping(np.random.default_rng(4))
    s = 1.0
    c = C.contacts(x, s * r0, box)
    assert len(c.wall) and len(c.centre) and len(c.pairs) > 50
    d_u, w = scale_derivative(x, s * r0, box)
    h = 1e-6
    fd = (C.contacts(x, math.exp(h) * r0, box).energy - C.contacts(x, math.exp(-h) * r0, box).energy) / (2 * h)
    assert d_u == pytest.approx(fd, rel=1e-6)
    # W is the package's virial: 2 A P
    assert w == pytest.approx(2 * box.area * C.summary(x, s * r0, box).pressure, rel=1e-12)
    assert d_u > w  # the overlap term is positive


def test_gradient_stationarity_differs_from_the_virial_target_by_the_overlap(controlled):
    """dG/dln s = 0 would put the virial pressure below P_t by Σ|F|δ(1+g/5)/W ≈ 1.2 δ/d̄:
    ~5e-4 at P = 1 (why the command balances the virial instead)."""
    out, _ = controlled
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    d_u, w = scale_derivative(d["x"], d["radius"], box)
    delta = (P_T * li.D_MEAN / (KN * math.sqrt(li.R_EFF_TYPICAL))) ** (2 / 3)
    assert 0.3 < (d_u / w - 1) / (1.2 * delta / li.D_MEAN) < 3


def test_pressure_controlled_packing_is_balanced_at_the_target(controlled):
    out, res = controlled
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    c = C.contacts(d["x"], d["radius"], box)
    assert np.hypot(*c.force.T).max() < 1e-6
    s = C.summary(d["x"], d["radius"], box)
    assert abs(s.pressure / P_T - 1) < 0.01
    # the radii are exactly s R0 by type
    assert np.array_equal(d["radius"], np.where(d["types"] == li.SMALL, R_SMALL, R_LARGE) * res["radius_scale"])
    # rattlers present, and they carry nothing
    rat = C.rattlers(len(d["radius"]), c)
    assert res["n_rattlers"] > 0 and rat.sum() == res["n_rattlers"]
    assert np.hypot(*c.force[rat].T).max() < 1e-6
    run = json.loads((out / "run.json").read_text())
    assert run["parameters"]["prepare"] == "pressure" and res["method"] == "fire" and res["prepare"] == "pressure"
    # one leg at 20x the target (loose), one at the target
    assert res["stages"] == 2


def test_rotated_and_perturbed_packing_relaxes_back(controlled):
    """The rigid rotation is a zero mode: a rotated, perturbed packing relaxes to the
    rotated packing (same pressure, same scale), the minimiser undisturbed by it."""
    out, res = controlled
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    a = 0.3
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    x_rot = d["x"] @ rot.T
    x0 = x_rot + 2e-4 * np.random.default_rng(1).standard_normal(x_rot.shape)
    s0 = res["radius_scale"] * 1.0005
    rx = Relaxer(li.METHODS["fire"], Disks(d["ids"], d["types"], d["radius"] * 1.0005, x0), box)
    try:
        rx.set_radii(s0 * R_SMALL, s0 * R_LARGE)
        rx.set_dynamics(P_T)
        r = relax_to_pressure(rx, s0, P_T, 1e-6, 0.01, (R_SMALL, R_LARGE), max_evals=200_000)
        x, _ = rx.gather()
    finally:
        rx.close()
    assert r.converged and r.state.fmax < 1e-6 and abs(r.state.pressure / P_T - 1) < 0.01
    assert r.s == pytest.approx(res["radius_scale"], rel=1e-3)
    keep = ~C.rattlers(len(x), C.contacts(x, d["radius"], box))
    # back in the rotated packing's basin: far closer than the perturbation
    assert np.sqrt(np.mean(np.sum((x - x_rot)[keep] ** 2, axis=1))) < 2e-4


@pytest.mark.parametrize("precondition", ["none", "jacobi"])
def test_stopped_after_the_ramp_resumes_bit_identical(tmp_path, precondition):
    p = PackParams(n=150, pressure=5.0, seed=2, prepare="pressure", precondition=precondition)
    whole = pack(p, tmp_path / "whole", progress=None)
    stop._request().set()
    try:
        with pytest.raises(stop.Stopped):
            pack(p, tmp_path / "cut", progress=None)
    finally:
        stop._request().clear()
    assert (tmp_path / "cut" / "state.npz").exists() and not (tmp_path / "cut" / "packing.npz").exists()
    again = pack(p, tmp_path / "cut", progress=None)
    a, b = load_packing(tmp_path / "whole"), load_packing(tmp_path / "cut")
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["radius"], b["radius"])
    assert again["pressure"] == whole["pressure"] and again["force_evaluations"] == whole["force_evaluations"]


def test_pressure_preparation_needs_the_native_engine(tmp_path):
    x, r0, box = _overlapping(np.random.default_rng(2), n=20)
    rx = Relaxer(li.METHODS["fire-gran"], Disks(np.arange(1, 21), np.where(r0 == R_SMALL, 1, 2), r0, x), box)
    try:
        with pytest.raises(Exception, match="prepare"):
            relax_to_pressure(rx, 1.0, 1.0, 1e-6, 0.01, (R_SMALL, R_LARGE), max_evals=10)
    finally:
        rx.close()


def test_scale_grows_past_the_cutoff_margin_and_the_contacts_stay_exact(controlled):
    """Radii shrunk by 3 %: s must grow past the command's cutoff margin (2 %), LAMMPS
    is initialised again inside the command, and the end is balanced in numpy."""
    out, res = controlled
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    s0 = res["radius_scale"] / 1.03
    rx = Relaxer(li.METHODS["fire"], Disks(d["ids"], d["types"], d["radius"] / 1.03, d["x"]), box)
    try:
        rx.set_radii(s0 * R_SMALL, s0 * R_LARGE)
        rx.set_dynamics(P_T)
        r = relax_to_pressure(rx, s0, P_T, 1e-6, 0.01, (R_SMALL, R_LARGE), max_evals=500_000)
        regrown = rx.lmp.extract_variable("pfire_regrown")
        x, rad = rx.gather()
    finally:
        rx.close()
    assert regrown >= 1 and r.converged
    c = C.contacts(x, rad, box)
    assert np.hypot(*c.force.T).max() < 1e-6
    assert abs(C.summary(x, rad, box).pressure / P_T - 1) < 0.01
    assert r.s > s0 * 1.02
