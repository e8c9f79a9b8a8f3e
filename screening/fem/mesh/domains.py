r"""The scene domains: the annulus and the disk with an off-centre hole.

:func:`annulus` and :func:`disk_with_hole` check their parameters once and hand the
work to a generator: the structured log-polar grid
(:mod:`screening.fem.mesh.structured`) or gmsh (:mod:`screening.fem.mesh.gmsh_mesh`,
through the cache), whose straight mesh is then curved onto the circles
(:func:`screening.fem.mesh.curve`).  :func:`mesh_size` evaluates the size field
that gmsh is given.
"""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError, require_annulus, require_finite, require_positive
from screening.fem.mesh.cache import gmsh_cached
from screening.fem.mesh.structured import structured_annulus
from screening.fem.mesh.triangles import curve

__all__ = ["mesh_size", "annulus", "disk_with_hole"]


def _check_geometry(r_in, r_out, h, geometry, grading, offset=0.0):
    r_in, r_out = require_annulus(r_in, r_out)
    h = require_positive("h", h)
    if h > r_out - r_in:
        raise ParameterError("h", f"must be <= r_out - r_in = {r_out - r_in!r}, got {h!r}")
    if isinstance(geometry, bool) or geometry not in (1, 2, 3, 4, 5, 6):
        raise ParameterError("geometry", f"must be an integer 1-6, got {geometry!r}")
    grading = require_finite("grading", grading)
    if not 0 <= grading <= 1:
        raise ParameterError("grading", f"must be in [0, 1], got {grading!r}")
    offset = require_finite("offset", offset)
    if abs(offset) + r_in >= r_out:
        raise ParameterError("offset", f"the hole must lie inside the outer circle: "
                                       f"|offset| + r_in < r_out, got offset={offset!r}")
    if math.ceil(2 * math.pi * r_in / h) < 8:
        raise ParameterError("h", f"must resolve the inner circle with >= 8 edges: "
                                  f"h <= {2 * math.pi * r_in / 8:.6g}, got {h!r}")
    return r_in, r_out, h, int(geometry), grading, offset


def _check_h_max(h_max, h):
    if h_max is None:
        return None
    return require_positive("h_max", h_max)


def mesh_size(x, r_in, h, grading, centre=(0.0, 0.0), h_max=None):
    r"""Target element size :math:`\min(h (\rho/r_{in})^g, h_{max})` at points ``x``
    (shape (2, n))."""
    rho = np.hypot(x[0] - centre[0], x[1] - centre[1])
    size = h * np.maximum(rho / r_in, 1.0) ** grading
    return size if h_max is None else np.minimum(size, h_max)


def annulus(r_in, r_out, h, geometry=2, grading=1.0, generator="structured",
            cache=True, aspect=1.0, h_max=None):
    r"""Triangle mesh of the annulus :math:`r_{in} < r < r_{out}` centred at 0.

    Parameters
    ----------
    r_in, r_out : float
        Radii [length], ``0 < r_in < r_out``.
    h : float
        Element size at the inner circle [length], ``0 < h <= r_out - r_in`` and at
        least 8 edges on the inner circle.
    geometry : {1, 2, 3, 4, 5, 6}
        Order of the geometry (1 straight, 2-6 isoparametric, boundary triangles
        blended exactly onto the circles: :func:`screening.fem.mesh.curve`).
    grading : float
        Exponent :math:`g \in [0, 1]` of the size field (module docstring).
    generator : {"structured", "gmsh"}
        ``"structured"`` requires ``grading == 1``.
    cache : bool
        Reuse/store the gmsh mesh in the cache
        (:func:`screening.fem.mesh.cache.cache_dir`).
    aspect : float
        Structured only: radial over azimuthal cell size (1 = square cells in
        :math:`(\ln r, \theta)`).
    h_max : float, optional
        Cap on the (radial, for ``"structured"``) element size [length].  A screened
        solution oscillates on the scale :math:`1/\kappa`, so the 1/r grading alone
        under-resolves it far from the hole; ``h_max ~ 0.3/\kappa`` fixes that.
        Structured cells beyond the cap are longer in θ than in r, which suits
        fields whose angular dependence is a low harmonic.

    Returns
    -------
    skfem.MeshTri1 or MeshTri2 or MeshTri3 or MeshTri4
        With boundaries ``inner`` and ``outer``; curved structured meshes are
        :class:`~screening.fem.mesh.structured.PolarTriangles` (with their grid
        layout).
    """
    r_in, r_out, h, geometry, grading, _ = _check_geometry(r_in, r_out, h, geometry,
                                                           grading)
    h_max = _check_h_max(h_max, h)
    if generator == "structured":
        if grading != 1.0:
            raise ParameterError("grading", "the structured generator is log-polar: "
                                            f"grading must be 1, got {grading!r}")
        aspect = require_positive("aspect", aspect)
        return structured_annulus(r_in, r_out, h, geometry, aspect, h_max)
    elif generator == "gmsh":
        m = gmsh_cached(dict(kind="annulus", r_in=r_in, r_out=r_out, h=h,
                              grading=grading, offset=0.0, h_max=h_max), cache)
    else:
        raise ParameterError("generator", f"must be 'structured' or 'gmsh', got "
                                          f"{generator!r}")
    return curve(m, {"inner": ((0.0, 0.0), r_in), "outer": ((0.0, 0.0), r_out)},
                 geometry)


def disk_with_hole(r_in, r_out, offset, h, geometry=2, grading=1.0, cache=True,
                   h_max=None):
    r"""Disk of radius :math:`r_{out}` (centre 0) minus the hole of radius
    :math:`r_{in}` centred at ``(offset, 0)``; gmsh only.

    Parameters are those of :func:`annulus`, plus ``offset`` [length] with
    ``|offset| + r_in < r_out``.  The size field is graded from the hole centre and
    capped at ``h_max`` [length] when given.
    """
    h_max = _check_h_max(h_max, h)
    r_in, r_out, h, geometry, grading, offset = _check_geometry(
        r_in, r_out, h, geometry, grading, offset)
    m = gmsh_cached(dict(kind="hole", r_in=r_in, r_out=r_out, h=h, grading=grading,
                          offset=offset, h_max=h_max), cache)
    return curve(m, {"inner": ((offset, 0.0), r_in), "outer": ((0.0, 0.0), r_out)},
                 geometry)
