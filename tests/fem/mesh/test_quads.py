"""Polar quadrilaterals: the exact polar map, and the PolarQuadMesh that declares it."""

import dataclasses
import math

import numpy as np
import pytest

from screening.errors import ParameterError
from screening.fem import mesh
from screening.fem.elements import ElementQuadGLL, basis
from tests.fem.cases import R_IN, R_OUT


def test_polar_map_is_exact():
    m = mesh.polar_quads(R_IN, R_OUT, 6, 0.4, h_max=0.6)
    lay = m.polar_layout
    assert lay.n_g > 0 and lay.n_u > 0  # both kinds of layer
    X = np.random.default_rng(3).random((2, 7))
    x = m.polar_map.F(X)  # (2, nel, 7)
    r = np.hypot(x[0], x[1])
    assert r.min() >= R_IN * (1 - 1e-14) and r.max() <= R_OUT * (1 + 1e-14)
    # inverse and Jacobian (against finite differences)
    Xb = m.polar_map.invF(x)
    assert np.allclose(Xb, np.broadcast_to(X[:, None, :], Xb.shape), atol=1e-12)
    e = 1e-6
    dF = (m.polar_map.F(X + [[e], [0]]) - m.polar_map.F(X - [[e], [0]])) / (2 * e)
    assert np.allclose(m.polar_map.DF(X)[:, 0], dF, rtol=1e-6, atol=1e-8)
    # the cells tile the annulus: sum of |det DF| w is its area
    b = basis(m, 3)
    assert abs(b.dx.sum() - math.pi * (R_OUT**2 - R_IN**2)) < 1e-11 * R_OUT**2


def test_polar_quad_mesh_declares_its_map_and_layout():
    m = mesh.polar_quads(R_IN, R_OUT, 6, 0.4, h_max=0.6)
    assert isinstance(m, mesh.PolarQuadMesh)
    assert isinstance(m.polar_map, mesh.MappingPolar)
    assert isinstance(m.polar_layout, mesh.PolarLayout)
    lay = m.polar_layout
    assert m.t.shape[1] == lay.n_r * lay.n_theta == len(m.polar_map.A)
    # the basis of a field on it takes the exact map, not scikit-fem's bilinear one
    b = basis(m, 3)
    assert b.mapping is m.polar_map and isinstance(b.elem, ElementQuadGLL)
    # fields, not attributes: dataclasses.replace keeps them (and the basis still
    # finds the map)
    again = dataclasses.replace(m, doflocs=m.doflocs.copy())
    assert type(again) is mesh.PolarQuadMesh
    assert again.polar_map is m.polar_map and again.polar_layout is m.polar_layout
    assert basis(again, 3).mapping is m.polar_map
    assert set(again.boundaries) == {"inner", "outer"}


def test_polar_quad_dofs_counts_without_building():
    for order, h_max in ((2, None), (4, 0.6)):
        m = mesh.polar_quads(R_IN, R_OUT, 6, 0.4, h_max=h_max)
        assert mesh.polar_quad_dofs(R_IN, R_OUT, 6, 0.4, order, h_max) == 2 * basis(m, order).N


def test_polar_quads_bad_inputs():
    with pytest.raises(ParameterError, match="n_theta"):
        mesh.polar_quads(R_IN, R_OUT, 2, 0.4)
    with pytest.raises(ParameterError, match="step"):
        mesh.polar_quads(R_IN, R_OUT, 6, 0.0)
