"""The native LAMMPS plugin (pair screening/hertz, fix screening/annulus) against the
independent numpy Hertz calculator, and the fallback when it cannot be built."""

import dataclasses
import shutil
import warnings

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.lammps import input as li
from screening.particles.lammps import plugin as native
from screening.particles.engine import Disks, Relaxer
from screening.particles.packing.initial import initial_configuration
from screening.particles.packing.params import PackParams

KN, KN_WALL = 2e5, 1e6
HAVE_CXX = any(shutil.which(c) for c in ("c++", "g++", "clang++"))


@pytest.fixture(scope="module")
def overlapping():
    """N = 300 disks with many overlaps, wall and central-disk contacts included."""
    p = PackParams(n=300, pressure=1.0, seed=5).resolved()
    ids, types, r0, x, s = initial_configuration(p)
    radius = 1.45 * s * r0  # φ 0.4 -> 0.84: deep overlaps everywhere
    return ids, types, radius, x, p.r_out, p.r_c


def _lammps_forces(rx):
    rx._cmd(["run 0"])
    ids = rx.lmp.numpy.extract_atom("id")[: rx.n]
    f = np.asarray(rx.lmp.numpy.extract_atom("f")[: rx.n, :2])[np.argsort(ids)]
    return f, rx.lmp.get_thermo("pe") * rx.n


@pytest.mark.skipif(not HAVE_CXX, reason="no C++ compiler: the plugin cannot be built here")
def test_plugin_builds_and_is_cached():
    built = native.plugin()
    assert built.path is not None, built.reason
    assert built.path.endswith(".so") and built.reason is None and native.plugin() is built


@pytest.mark.skipif(not HAVE_CXX, reason="no C++ compiler: the plugin cannot be built here")
@pytest.mark.parametrize("method", ["fire", "md", "group", "group-native"])
def test_native_forces_and_energy_equal_numpy(overlapping, method):
    """At rest (no damping force) every method with a native part gives the numpy
    forces; ``group`` keeps gran/hertz/history (its γ_n damping) with the native
    boundary."""
    ids, types, radius, x, r_out, r_c = overlapping
    rx = Relaxer(li.METHODS[method], Disks(ids, types, radius, x), Container(r_out, r_c, KN, KN_WALL))
    try:
        assert rx.engine == {"pair": li.METHODS[method].pair, "boundary": "native"}
        f, e = _lammps_forces(rx)
        c = C.contacts(x, radius, Container(r_out, r_c, KN, KN_WALL))
        assert len(c.wall) > 0 and len(c.centre) > 0 and len(c.pairs) > 300
        tol = 1e-12 if method != "group" else 1e-9
        assert np.abs(f - c.force).max() < tol * np.abs(c.force).max()
        if method != "group":  # granular pair styles carry no energy
            assert e == pytest.approx(c.energy, rel=1e-12)
        # inflating the central disk in place (fix_modify r_c)
        rx.set_r_c(1.25 * r_c)
        f2, _ = _lammps_forces(rx)
        c2 = C.contacts(x, radius, Container(r_out, 1.25 * r_c, KN, KN_WALL))
        assert len(c2.centre) > len(c.centre)
        assert np.abs(f2 - c2.force).max() < tol * np.abs(c2.force).max()
    finally:
        rx.close()


@pytest.mark.skipif(not HAVE_CXX, reason="no C++ compiler: the plugin cannot be built here")
def test_native_damping_equals_gran_hertz_history(overlapping):
    """With velocities, the native pair's γ_n damping gives the forces of
    gran/hertz/history with the same γ_n (the group's contact law), to round-off."""
    ids, types, radius, x, r_out, r_c = overlapping
    v = np.random.default_rng(3).normal(scale=0.3, size=(len(ids), 2))
    forces = []
    for pair in ("screening/hertz", "gran/hertz/history"):
        m = dataclasses.replace(li.METHODS["damped"], pair=pair)
        rx = Relaxer(m, Disks(ids, types, radius, x), Container(r_out, r_c, KN, KN_WALL))
        try:
            rx._cmd(["fix drag all viscous 0.0"])  # compare the contact forces alone
            v3 = np.zeros((len(ids), 3))
            v3[:, :2] = v
            rx.lmp.scatter_atoms("v", 1, 3, np.ctypeslib.as_ctypes(v3.reshape(-1)))
            forces.append(_lammps_forces(rx)[0])
        finally:
            rx.close()
    c = C.contacts(x, radius, Container(r_out, r_c, KN, KN_WALL))
    damping = forces[0] - c.force
    assert np.abs(damping).max() > 1e-3 * np.abs(c.force).max()  # the damping is really there
    assert np.abs(forces[0] - forces[1]).max() < 1e-9 * np.abs(c.force).max()


@pytest.mark.skipif(not HAVE_CXX, reason="no C++ compiler: the plugin cannot be built here")
def test_native_counts_force_evaluations(overlapping):
    ids, types, radius, x, r_out, r_c = overlapping
    rx = Relaxer(li.METHODS["fire"], Disks(ids, types, 0.6 * radius, x), Container(r_out, r_c, KN, KN_WALL))
    try:
        n0 = rx.force_evaluations
        rx._cmd(["run 25 pre yes post no"])
        assert rx.force_evaluations - n0 == 26  # setup + 25 steps
    finally:
        rx.close()


def test_cutoff_follows_radii_changed_between_runs(overlapping):
    """The pair cutoff is re-taken from the radii at each run: growing the disks by
    40 % (beyond any fixed reserve) still gives the numpy forces."""
    ids, types, radius, x, r_out, r_c = overlapping
    rx = Relaxer(li.METHODS["fire"], Disks(ids, types, radius / 1.4, x), Container(r_out, r_c, KN, KN_WALL))
    try:
        rx.set_radii(radius[types == li.SMALL][0], radius[types == li.LARGE][0])
        xs, r = rx.gather()
        f, _ = _lammps_forces(rx)
        c = C.contacts(xs, r, Container(r_out, r_c, KN, KN_WALL))
        assert np.abs(f - c.force).max() < 1e-9 * np.abs(c.force).max()
    finally:
        rx.close()


def test_fallback_without_plugin_same_forces(overlapping, monkeypatch):
    ids, types, radius, x, r_out, r_c = overlapping
    monkeypatch.setattr(native, "plugin", lambda: native.Plugin(None, "no compiler in this test"))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        rx = Relaxer(li.METHODS["fire"], Disks(ids, types, radius, x), Container(r_out, r_c, KN, KN_WALL))
    try:
        why = "native LAMMPS plugin is unavailable (no compiler in this test)"
        assert any(why in str(m.message) for m in w)
        assert rx.engine == {"pair": "gran/hertz/history", "boundary": "callback"}
        f, _ = _lammps_forces(rx)
        c = C.contacts(x, radius, Container(r_out, r_c, KN, KN_WALL))
        assert np.abs(f - c.force).max() < 1e-9 * np.abs(c.force).max()
    finally:
        rx.close()


def test_render_native_commands():
    m = li.METHODS["fire"]
    cmds = li.render_setup("a.data", m, Container(40.0, 5.0, KN, KN_WALL), 0.65, plugin="/p.so")
    assert cmds.count("plugin load /p.so") == 1
    i_b = next(i for i, c in enumerate(cmds) if c.startswith("fix boundary all screening/annulus 40 5 "))
    i_s = cmds.index("fix contact all store/force")
    assert i_b < i_s  # the stored contact force includes the boundary
    assert li.render_r_c(m, 6.25) == ["fix_modify boundary r_c 6.25"]
    assert li.render_r_c(li.METHODS["fire-gran"], 6.25) == []
    with pytest.raises(ValueError, match="plugin"):
        li.render_pair(m, KN, 0.65, plugin=None)


def test_engine_that_misses_contacts_is_an_error_not_a_hang(overlapping):
    """A LAMMPS force field that sees no contacts while numpy sees deep overlaps (the
    failure mode of a stale pair cutoff) must raise at the first check."""
    from screening.particles.engine import LammpsError
    from screening.particles.relax import relax

    ids, types, radius, x, r_out, r_c = overlapping
    rx = Relaxer(li.METHODS["fire"], Disks(ids, types, radius, x), Container(r_out, r_c, KN, KN_WALL))
    try:
        rx._cmd(["pair_style zero 1.0", "pair_coeff * *"])
        with pytest.raises(LammpsError, match="disagree with the numpy Hertz forces"):
            relax(rx, 1e-6, 10_000, progress=None)
    finally:
        rx.close()
