"""OpenMP threads in the native pair: the same forces, energy and contact virial as
one thread, only when asked for, and the same FIRE end state."""

import shutil

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.engine import Disks, Relaxer
from screening.particles.lammps import input as li
from screening.particles.packing.initial import initial_configuration
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.packing.pressure import pfire_command

KN, KN_WALL = 2e5, 1e6
pytestmark = pytest.mark.skipif(not any(shutil.which(c) for c in ("c++", "g++", "clang++")),
                                reason="no C++ compiler: the plugin cannot be built here")


@pytest.fixture(scope="module")
def overlapping():
    """N = 2000 disks overlapping everywhere, wall and central-disk contacts included."""
    p = PackParams(n=2000, pressure=1.0, seed=7).resolved()
    ids, types, r0, x, s = initial_configuration(p)
    return Disks(ids, types, 1.45 * s * r0, x), Container(p.r_out, p.r_c, KN, KN_WALL)


def _evaluate(disks, box, threads):
    """Forces (by id), energy and LAMMPS's virial pressure (the f.r virial) of one
    evaluation."""
    rx = Relaxer(li.METHODS["fire"], disks, box, omp_threads=threads)
    try:
        rx._cmd(["run 0"])
        assert rx.lmp.extract_variable("screening_pair_threads") == threads
        ids = rx.lmp.numpy.extract_atom("id")[: rx.n]
        f = np.asarray(rx.lmp.numpy.extract_atom("f")[: rx.n, :2])[np.argsort(ids)].copy()
        return f, rx.lmp.get_thermo("pe") * rx.n, rx.lmp.get_thermo("press")
    finally:
        rx.close()


@pytest.mark.parametrize("threads", [2, 3])
def test_threaded_forces_equal_one_thread(overlapping, threads):
    disks, box = overlapping
    f1, e1, p1 = _evaluate(disks, box, 1)
    ft, et, pt = _evaluate(disks, box, threads)
    c = C.contacts(np.asarray(disks.x), np.asarray(disks.radius), box)
    assert len(c.pairs) > 2000
    scale = np.abs(f1).max()
    assert np.abs(ft - f1).max() <= 1e-14 * scale
    assert et == pytest.approx(e1, rel=1e-14) and pt == pytest.approx(p1, rel=1e-14)
    # and both are the numpy forces
    assert np.abs(ft - c.force).max() < 1e-12 * np.abs(c.force).max()


def test_threaded_forces_on_a_packing(tmp_path):
    """On a balanced packing the net forces are residuals (< 1e-6) of contact forces
    ~P d: the threaded sums agree to 1e-14 of the largest contact force."""
    from screening.particles.packing.driver import pack
    from screening.particles.packing.files import load_packing

    pack(PackParams(n=500, pressure=1.0, seed=3, prepare="pressure"), tmp_path / "p", progress=None)
    d = load_packing(tmp_path / "p")
    disks = Disks(d["ids"], d["types"], d["radius"], d["x"])
    box = Container(float(d["r_out"]), float(d["r_c"]), float(d["kn"]), float(d["kn_wall"]))
    f1, e1, p1 = _evaluate(disks, box, 1)
    f2, e2, p2 = _evaluate(disks, box, 2)
    c = C.contacts(d["x"], d["radius"], box)
    assert np.abs(f1).max() < 1e-6
    assert np.abs(f2 - f1).max() <= 1e-14 * c.f_pair.max()
    assert e2 == pytest.approx(e1, rel=1e-14) and p2 == pytest.approx(p1, rel=1e-14)


def test_threaded_contact_virial_drives_pfire_alike(overlapping):
    """The pair's contact virial (what screening/pfire balances) is the same on two
    threads: a few pressure-controlled FIRE iterations end at the same scale and
    positions, to rounding amplified by the iterations."""
    disks, box = overlapping
    ends = []
    for threads in (1, 2):
        rx = Relaxer(li.METHODS["fire"], disks, box, omp_threads=threads)
        try:
            rx.set_dynamics(1e-3 * KN)
            rx._cmd([pfire_command(400.0, box.area, 1e-12, 1e-12, 20, 1.0, 1.0, (R_SMALL, R_LARGE))])
            assert rx.lmp.extract_variable("screening_pair_threads") == threads
            x, _ = rx.gather()
            ends.append((float(rx.lmp.extract_variable("pfire_s")), x))
        finally:
            rx.close()
    (s1, x1), (s2, x2) = ends
    assert s1 != 1.0 and s2 == pytest.approx(s1, rel=1e-12)
    assert np.abs(x2 - x1).max() < 1e-9


def test_threads_only_when_asked(overlapping, monkeypatch):
    """OMP_NUM_THREADS alone does not thread the pair (one thread is the default): the
    forces are bit-identical to those of an explicit single thread."""
    disks, box = overlapping
    f1, e1, _ = _evaluate(disks, box, 1)
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    f_env, e_env, _ = _evaluate(disks, box, 1)  # asserts one thread in use
    assert np.array_equal(f1, f_env) and e1 == e_env
