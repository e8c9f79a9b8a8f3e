"""The Jacobi preconditioner of the pressure-controlled minimisation
(``PackParams(precondition="jacobi")``): balanced at the target in numpy, a different
path from plain FIRE, the disks' masses put back, recorded, refused where it does not
apply (resumed bit-identical: tests/particles/packing/test_pressure.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.packing.pressure import pfire_command, relax_to_pressure
from tests.particles.conftest import KN

P_T = 1.0
JACOBI = PackParams(n=500, pressure=P_T, seed=1, prepare="pressure", precondition="jacobi")


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    root = tmp_path_factory.mktemp("jacobi")
    plain = PackParams(n=500, pressure=P_T, seed=1, prepare="pressure")
    return (root / "jacobi", pack(JACOBI, root / "jacobi", progress=None)), \
        (root / "plain", pack(plain, root / "plain", progress=None))


def test_jacobi_packing_is_balanced_at_the_target_and_recorded(both):
    (out, res), _ = both
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    c = C.contacts(d["x"], d["radius"], box)
    assert np.hypot(*c.force.T).max() < 1e-6
    assert abs(C.summary(d["x"], d["radius"], box).pressure / P_T - 1) < 0.01
    run = json.loads((out / "run.json").read_text())
    assert run["parameters"]["precondition"] == "jacobi" and res["precondition"] == "jacobi"


def test_jacobi_changes_the_path_and_plain_records_nothing(both):
    (_, jac), (plain_out, plain) = both
    assert jac["force_evaluations"] != plain["force_evaluations"]
    assert "precondition" not in plain
    assert "precondition" not in json.loads((plain_out / "run.json").read_text())["parameters"]
    # the two preparations end in nearby, not identical, states of the same ensemble
    assert jac["phi"] == pytest.approx(plain["phi"], abs=0.01) and jac["phi"] != plain["phi"]


def test_disk_masses_are_put_back_after_the_command(both):
    (out, res), _ = both
    d = load_packing(out)
    box = Container(float(d["r_out"]), float(d["r_c"]), KN, KN)
    # radii grown 0.1 %: the command has work to do
    rx = Relaxer(li.METHODS["fire"], Disks(d["ids"], d["types"], d["radius"] * 1.001, d["x"]), box)
    try:
        m0 = np.ctypeslib.as_array(rx.lmp.gather_atoms("rmass", 1, 1)).copy()
        s0 = res["radius_scale"] * 1.001
        rx.set_dynamics(P_T)
        r = relax_to_pressure(rx, s0, P_T, 1e-6, 0.01, (R_SMALL, R_LARGE), max_evals=200_000,
                              precondition="jacobi")
        m1 = np.ctypeslib.as_array(rx.lmp.gather_atoms("rmass", 1, 1)).copy()
    finally:
        rx.close()
    assert r.converged and r.state.fmax < 1e-6
    assert np.array_equal(m0, m1)


def test_refusals():
    with pytest.raises(ParameterError, match="precondition"):
        PackParams(n=100, pressure=1.0, prepare="pressure", precondition="amg").resolved()
    with pytest.raises(ParameterError, match="prepare='pressure'"):
        PackParams(n=100, pressure=1.0, precondition="jacobi").resolved()
    with pytest.raises(ParameterError, match="precondition"):
        pfire_command(1.0, 10.0, 1e-6, 1e-3, 10, 1.0, 1.0, (R_SMALL, R_LARGE), precondition="ilu")
    assert pfire_command(1.0, 10.0, 1e-6, 1e-3, 10, 1.0, 1.0, (R_SMALL, R_LARGE)).endswith(f"{R_LARGE:.17g}")
    assert " precond " in pfire_command(1.0, 10.0, 1e-6, 1e-3, 10, 1.0, 1.0, (R_SMALL, R_LARGE), "jacobi")


def test_identity_keeps_old_runs_and_separates_jacobi():
    plain = PackParams(n=100, pressure=1.0, prepare="pressure").resolved().identity()
    jac = PackParams(n=100, pressure=1.0, prepare="pressure", precondition="jacobi").resolved().identity()
    assert "precondition" not in plain and jac["precondition"] == "jacobi"
