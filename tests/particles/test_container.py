"""The Container record: one object for the wall, the central disk and the stiffnesses."""

import dataclasses
import math

import pytest

from screening.particles.container import Container, container_area


def test_area_is_the_annulus():
    c = Container(r_out=10.0, r_c=2.0, kn=1.0, kn_wall=3.0)
    assert c.area == pytest.approx(math.pi * 96.0, rel=1e-15)
    assert c.area == container_area(10.0, 2.0)
    assert Container(3.0, 0.0, 1.0, 1.0).area == pytest.approx(9 * math.pi)


def test_with_r_c_and_kn_wall_replace_one_field():
    c = Container(10.0, 2.0, 5.0, 7.0)
    assert c.with_r_c(2.5) == Container(10.0, 2.5, 5.0, 7.0)
    assert c.with_kn_wall(9.0) == Container(10.0, 2.0, 5.0, 9.0)
    assert c == Container(10.0, 2.0, 5.0, 7.0)  # the original is untouched


def test_is_frozen_and_positional_in_the_documented_order():
    c = Container(1.0, 2.0, 3.0, 4.0)
    assert (c.r_out, c.r_c, c.kn, c.kn_wall) == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.r_c = 5.0
