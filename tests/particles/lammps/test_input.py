"""Pure rendering of LAMMPS input."""

import numpy as np
import pytest

from screening.particles.container import Container
from screening.particles.lammps import input as li

KN = 2e5


def test_render_data_roundtrip():
    ids = np.arange(1, 4)
    text = li.render_data(ids, [1, 2, 1], [0.45, 0.65, 0.45], np.array([[0, 0], [1, 2], [3.25, -1]]), 10.0)
    rows = text.split("Atoms # sphere\n\n")[1].strip().splitlines()
    assert len(rows) == 3
    vals = [float(v) for v in rows[1].split()]
    assert vals[:3] == [2, 2, 1.3] and vals[4:6] == [1, 2]


def test_contact_time_scales_as_p_to_minus_one_sixth():
    ratio = li.contact_time(0.4, KN) / li.contact_time(30, KN)
    assert ratio == pytest.approx((30 / 0.4) ** (1 / 6), rel=1e-12)


def test_boundary_takes_all_four_numbers_from_the_container():
    c = Container(40.0, 5.0, 3.0, 7.0)
    cmds = li.render_boundary(li.METHODS["fire"], c, plugin="/p.so")
    assert "fix boundary all screening/annulus 40 5 3 7" in cmds
    setup = li.render_setup("a.data", li.METHODS["fire-gran"], c, 0.65)
    assert "pair_style gran/hertz/history 3 0.0 0 0.0 0.0 0" in setup
    assert "fix boundary all external pf/callback 1 1" in setup
