"""The pressure search (pure functions of numbers)."""

import math

import numpy as np
import pytest

from screening.particles.container import container_area
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams
from screening.particles.packing.search import compress_scale, first_phi, next_scale, phi_j_estimate, phi_of_scale


def test_pressure_search_on_a_model_packing():
    """next_scale converges on P = A (φ − φJ)^{3/2} without landing below the target."""
    p = PackParams(n=1000, pressure=0.4).resolved()
    r0 = np.where(np.arange(1000) < 500, R_SMALL, R_LARGE)
    area = container_area(p.r_out, p.r_c)
    phi1 = float(np.sum(np.pi * r0 ** 2) / area)
    model = lambda s: 4e4 * max(s * s * phi1 - 0.83, 0) ** 1.5
    s = math.sqrt(0.8445 / phi1)
    hist = []
    for _ in range(15):
        hist.append((s, model(s), 1e-3))
        if abs(hist[-1][1] / 0.4 - 1) < 0.005:
            break
        s = next_scale(hist, p, r0, area)
    assert abs(hist[-1][1] / 0.4 - 1) < 0.005
    assert len(hist) <= 10
    assert all(h[1] >= 0.4 * 0.995 for h in hist)


def test_first_phi_follows_the_hertz_scaling():
    """P = 0.2 kn (φ − φ_J)^{3/2}: 8× the pressure is 4× the distance to jamming."""
    d1 = first_phi(1.0, 2e5, 50.0, 5.0) - phi_j_estimate(50.0, 5.0)
    d8 = first_phi(8.0, 2e5, 50.0, 5.0) - phi_j_estimate(50.0, 5.0)
    assert d8 / d1 == pytest.approx(4.0, rel=1e-12)
    assert phi_j_estimate(50.0, 5.0) < phi_j_estimate(500.0, 5.0) < 0.8422  # walls loosen the packing
    assert phi_of_scale(2.0, np.array([1.0]), math.pi) == pytest.approx(4.0)


def test_compress_bisects_the_bracket_instead_of_going_back_to_the_ramp():
    # N = 20 000, seed 5: below at 0.996685 (P 0.389), over at 0.996701 (P 0.423); the
    # search proposed 0.996675, which would have re-quenched from the ramp
    assert compress_scale(0.996675, 0.996685, 0.996701) == (pytest.approx(0.996693), True)
    # a proposal that compresses the state below is kept
    assert compress_scale(0.996690, 0.996685, 0.996701) == (0.996690, True)
    # over at or below the state below (another packing): only the ramp is below both
    assert compress_scale(0.996500, 0.996685, 0.996675) == (0.996500, False)
    assert compress_scale(0.996500, 0.996685, 0.996685) == (0.996500, False)
