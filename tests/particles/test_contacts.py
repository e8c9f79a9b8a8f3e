"""The independent numpy Hertz calculator and the contact summary record."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container

KN = 2e5
# the keys of packing.json / relax.json, in their order: the files must not change
SUMMARY_KEYS = ["pressure", "pressure_wall", "pressure_centre", "phi", "z", "n_rattlers", "n_contacts",
                "fmax", "energy"]


def test_hertz_pair_force_and_energy_by_hand():
    x = np.array([[0.0, 0.0], [1.0, 0.0]])
    r = np.array([0.55, 0.5])
    c = C.contacts(x, r, Container(r_out=100.0, r_c=0.0, kn=KN, kn_wall=KN))
    delta, reff = 0.05, 0.55 * 0.5 / 1.05
    f = KN * math.sqrt(reff) * delta ** 1.5
    assert c.f_pair[0] == pytest.approx(f, rel=1e-12)
    assert c.force[0] == pytest.approx([-f, 0.0], rel=1e-12)
    assert c.force[1] == pytest.approx([f, 0.0], rel=1e-12)
    assert c.energy == pytest.approx(0.4 * f * delta, rel=1e-12)


def test_boundary_contacts_use_curvature_and_stiffness():
    r_out, r_c = 10.0, 2.0
    x = np.array([[9.6, 0.0], [0.0, 2.4]])
    r = np.array([0.5, 0.5])
    c = C.contacts(x, r, Container(r_out, r_c, kn=KN, kn_wall=3 * KN))
    fw = 3 * KN * math.sqrt(0.5 * r_out / (r_out - 0.5)) * 0.1 ** 1.5
    fc = KN * math.sqrt(0.5 * r_c / (r_c + 0.5)) * 0.1 ** 1.5
    assert c.force[0] == pytest.approx([-fw, 0.0], rel=1e-12)
    assert c.force[1] == pytest.approx([0.0, fc], rel=1e-12)


def test_energy_is_the_potential_of_the_force():
    rng = np.random.default_rng(0)
    x = rng.uniform(-4, 4, (60, 2))
    r = rng.choice([0.45, 0.65], 60)
    box = Container(6.0, 1.0, KN, 2 * KN)
    i, eps = 7, 1e-6
    for k in range(2):
        xp, xm = x.copy(), x.copy()
        xp[i, k] += eps
        xm[i, k] -= eps
        ep = C.contacts(xp, r, box).energy
        em = C.contacts(xm, r, box).energy
        f = C.contacts(x, r, box).force[i, k]
        assert -(ep - em) / (2 * eps) == pytest.approx(f, rel=1e-5, abs=1e-3)


def _triangle_in_a_wall():
    """Three touching disks pressed against each other and the wall."""
    x = np.array([[0.0, 2.0], [0.9, 2.0], [0.45, 2.75]])
    return x, np.array([0.5, 0.5, 0.5]), Container(3.0, 0.0, KN, KN)


def test_summary_counts_contacts_and_pressure():
    x, r, box = _triangle_in_a_wall()
    s = C.summary(x, r, box)
    c = C.contacts(x, r, box)
    assert s.n_contacts == len(c.pairs) + len(c.wall) + len(c.centre) == 3 + 1
    assert s.pressure == pytest.approx(c.virial / (2 * box.area), rel=1e-15)
    assert s.pressure_wall == pytest.approx(np.sum(c.f_wall) / (2 * math.pi * 3.0), rel=1e-15)
    assert math.isnan(s.pressure_centre)  # no central disk
    assert s.phi == pytest.approx(3 * math.pi * 0.25 / box.area, rel=1e-15)
    assert s.fmax == pytest.approx(np.hypot(*c.force.T).max(), rel=1e-15) and s.energy == c.energy
    assert s.n_rattlers == 3 and s.z == 0.0  # two or three contacts each: all rattlers


def test_summary_to_dict_keeps_the_keys_and_their_order():
    x, r, box = _triangle_in_a_wall()
    s = C.summary(x, r, box)
    d = s.to_dict()
    assert list(d) == SUMMARY_KEYS
    assert d == dataclasses.asdict(s)
    assert [f.name for f in dataclasses.fields(C.ContactSummary)] == SUMMARY_KEYS
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.pressure = 1.0


def test_p_scale_is_the_larger_pressure():
    s = C.ContactSummary(2.0, 0.0, 5.0, 0.8, 4.0, 0, 10, 1e-7, 0.0)
    assert s.p_scale == 5.0
    assert dataclasses.replace(s, pressure_centre=1.0).p_scale == 2.0
