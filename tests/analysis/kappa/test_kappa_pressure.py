"""The pressure profile of a packing from its contacts (screening.analysis.kappa.pressure)."""

import math

import numpy as np
import pytest

from screening.analysis.kappa.pressure import pressure_profile
from screening.particles.contacts import contacts, summary
from screening.particles.container import Container, container_area


def lattice(a=0.98, radius=0.5, n=25):
    """Triangular lattice of equal disks (spacing a < 2 radius) inside |x| < n a."""
    i, j = np.meshgrid(np.arange(-n - 2, n + 3), np.arange(-n - 2, n + 3))
    x = np.column_stack([(i + 0.5 * j).ravel() * a, (j * math.sqrt(3) / 2).ravel() * a])
    return x[np.hypot(x[:, 0], x[:, 1]) < n * a], radius


def test_pressure_profile_of_a_compressed_lattice_is_its_virial_per_area():
    """Each interior disk of the lattice has six contacts of force f = k sqrt(R/2) δ^1.5
    and branch a: its share of the virial is 3 f a, so a bin of k interior disks has
    P = 3 f a k / (2 A).  Over all bins the profile sums to the container virial."""
    a, rad = 0.98, 0.5
    x, _ = lattice(a, rad)
    radius = np.full(len(x), rad)
    kn, r_wall, r_c = 1.0e3, 40.0, 0.0  # no wall contact, no central disk
    p = pressure_profile(x, radius, r_wall, r_c, kn, kn, width=4.0)
    f = kn * math.sqrt(rad / 2) * (2 * rad - a) ** 1.5
    edges = p["edges"]
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    inner = (edges[1:] < 25 * a - 2)[: len(p["r"])]  # bins away from the lattice's edge
    expect = 3 * f * a * p["count"] / (2 * area[: len(p["r"])])
    np.testing.assert_allclose(p["pressure"][inner], expect[inner], rtol=1e-12)
    assert np.count_nonzero(inner) >= 4
    # the profile's total is the container pressure of the independent summary
    xs = x * 1.0
    s = summary(xs, radius, Container(r_wall, r_c, kn, kn))
    assert np.sum(p["pressure"] * 2 * area[: len(p["r"])]) == pytest.approx(
        s.pressure * 2 * container_area(r_wall, r_c), rel=1e-12)


def test_pressure_profile_counts_boundary_contacts():
    """Disks pressed on the central disk and on the wall: the binned virial still sums to
    the contacts' total virial (boundary branch vectors included)."""
    rng = np.random.default_rng(3)
    phi = rng.uniform(0, 2 * np.pi, 60)
    rho = np.r_[np.full(30, 2.0 + 0.45), np.full(30, 10.0 - 0.45)]
    x = np.column_stack([rho * np.cos(phi), rho * np.sin(phi)])
    radius = np.full(60, 0.5)
    p = pressure_profile(x, radius, 10.0, 2.0, 50.0, 250.0, width=1.0)
    area = np.pi * np.diff(p["edges"] ** 2)
    counts = np.bincount(np.clip(np.searchsorted(p["edges"], rho, "right") - 1, 0,
                                 len(area) - 1), minlength=len(area))
    total = np.sum(p["pressure"] * 2 * area[counts > 0])
    assert total == pytest.approx(contacts(x, radius, Container(10.0, 2.0, 50.0, 250.0)).virial, rel=1e-12)
    assert total > 0
