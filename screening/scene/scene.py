r"""The scene record (what to solve) and the result record (what :func:`solve` returns).

:class:`Scene` validates and normalises the experiment (the material is always
explicit after construction); :class:`Result` carries the field, its error estimate
and the cost of getting it.  Both are frozen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Literal, Union

import numpy as np

from screening.errors import ParameterError, require_finite, require_positive
from screening.continuum.material import Material
from screening.continuum.radial_field import RadialField
from screening.continuum.theory import RadialSolution

__all__ = ["Scene", "Result"]


def _is_graded(material):
    return isinstance(material, Material) and material.graded


@dataclass(frozen=True)
class Scene:
    r"""One experiment.

    Parameters
    ----------
    r_in, r_out : float
        Hole and wall radius [length], ``0 < r_in < r_out``.
    d0 : float
        Displacement imposed on the inner circle [length].
    kappa2 : float
        Signed :math:`\kappa_L^2 = \Gamma/(\lambda+2\mu)` [1/length²]; 0 is elastic.
    kappa_t2 : float, optional
        Signed :math:`\kappa_T^2 = \Gamma/\mu`; default :math:`3\kappa_L^2`
        (:meth:`screening.continuum.material.Material.from_kappa`).
    load : {"radial", "rotation"} or callable
        :math:`d_0\hat r`, :math:`d_0\hat\theta` about the hole centre, or
        ``x (2, n) -> d (2, n)`` (then ``d0`` only sets the scale of the output).
    offset : float
        x coordinate of the hole centre [length]; 0 is the concentric annulus.
    material : screening.continuum.material.Material, optional
        Explicit :math:`(\lambda, \mu, \Gamma)`, constant or graded (callables of
        :math:`r = |x|`); replaces ``kappa2``/``kappa_t2``, which are then derived
        from it (None for a graded material).
    tol : float
        Accuracy asked (relative error), ``1e-13 <= tol < 1``.
    """

    r_in: float
    r_out: float
    d0: float
    kappa2: float = 0.0
    kappa_t2: float | None = None
    load: Union[Literal["radial", "rotation"], Callable] = "radial"
    offset: float = 0.0
    material: Material | None = None
    tol: float = 1e-6

    def __post_init__(self):
        r_in = require_positive("r_in", self.r_in)
        r_out = require_positive("r_out", self.r_out)
        if not r_in < r_out:
            raise ParameterError("r_in", f"must satisfy 0 < r_in < r_out, got "
                                         f"r_in={r_in!r}, r_out={r_out!r}")
        object.__setattr__(self, "r_in", r_in)
        object.__setattr__(self, "r_out", r_out)
        object.__setattr__(self, "d0", require_finite("d0", self.d0))
        offset = require_finite("offset", self.offset)
        if abs(offset) + r_in >= r_out:
            raise ParameterError("offset", "the hole must lie inside the wall: "
                                           f"|offset| + r_in < r_out, got {offset!r}")
        object.__setattr__(self, "offset", offset)
        if not (callable(self.load) or self.load in ("radial", "rotation")):
            raise ParameterError("load", "must be 'radial', 'rotation' or a callable, "
                                         f"got {self.load!r}")
        if self.material is None:
            m = Material.from_kappa(self.kappa2, self.kappa_t2)
        elif not isinstance(self.material, Material):
            raise ParameterError("material", "must be a screening.continuum.material.Material")
        elif _is_graded(self.material):
            for name in ("kappa2", "kappa_t2"):
                given = getattr(self, name)
                if given is not None and given != 0.0:
                    raise ParameterError(name, "contradicts a graded material (whose "
                                               "kappa depends on r); give one or the "
                                               "other")
            m = self.material
            object.__setattr__(self, "kappa2", None)
            object.__setattr__(self, "kappa_t2", None)
        else:
            m = self.material
            # kappa2/kappa_t2 are derived from an explicit material; a different value
            # given alongside it is a contradiction, not something to pick from
            for name, given, have in (("kappa2", self.kappa2, m.kappa2),
                                      ("kappa_t2", self.kappa_t2, m.kappa_t2)):
                if given is not None and (name == "kappa_t2" or given != 0.0) and \
                        not math.isclose(given, have, rel_tol=1e-12, abs_tol=0.0):
                    raise ParameterError(name, f"contradicts material (which gives "
                                               f"{have!r}); give one or the other")
        object.__setattr__(self, "material", m)
        if m.homogeneous:
            object.__setattr__(self, "kappa2", m.kappa2)
            object.__setattr__(self, "kappa_t2", m.kappa_t2)
        tol = require_finite("tol", self.tol)
        if not 1e-13 <= tol < 1:
            raise ParameterError("tol", f"must be in [1e-13, 1), got {tol!r}")
        object.__setattr__(self, "tol", tol)

    @property
    def concentric(self) -> bool:
        """The hole is centred (``offset == 0``)."""
        return self.offset == 0.0

    @property
    def axisymmetric(self) -> bool:
        """Concentric with a radial or rotational load: a 1D radial problem."""
        return self.concentric and self.load in ("radial", "rotation")

    @property
    def graded(self) -> bool:
        """The material varies with r (no closed form)."""
        return self.material.graded

    @property
    def profile_kappa2(self) -> float | None:
        r""":math:`\kappa^2` seen by the load: :math:`\kappa_L^2` (radial) or
        :math:`\kappa_T^2` (rotation); None for a graded material."""
        return self.kappa_t2 if self.load == "rotation" else self.kappa2

    @property
    def centre(self):
        """Hole centre (x, y) [length]."""
        return (self.offset, 0.0)

    def load_function(self):
        """The load as ``x (2, n) -> d (2, n)`` [length] for the fem2d solver."""
        from screening.fem import loads as fem

        if self.load == "radial":
            return fem.radial_load(self.d0, self.centre)
        if self.load == "rotation":
            return fem.rotation_load(self.d0, self.centre)
        return self.load

    def closed_form(self) -> RadialSolution:
        """Closed form of an axisymmetric scene (:mod:`screening.continuum.theory`)."""
        if not self.axisymmetric:
            raise ParameterError("scene", "has no closed form: not axisymmetric")
        if self.graded:
            raise ParameterError("scene", "has no closed form: the material is graded "
                                          "(use the radial model)")
        return RadialSolution(self.r_in, self.r_out, self.d0, self.profile_kappa2,
                              load=self.load)


@dataclass(frozen=True)
class Result:
    r"""What :func:`solve` returns.

    Attributes
    ----------
    model : {"closed-form", "radial", "fem2d"}
    dofs : int
        Unknowns of the final solve (0, collocation points, or free vector dofs).
    time_s : dict
        Seconds: ``mesh``, ``assemble``, ``solve``, ``estimate`` and ``total``
        (``total`` covers every attempt of the refinement loop; the first four are
        those of the final attempt).
    error_estimate : float
        Relative error estimate of the returned field.
    error_kind : str
        How it was obtained.
    tol : float
    field : RadialSolution, RadialField or screening.fem.solver.Solution
    scene : Scene
    info : dict
        Order, mesh size, attempts, solver.
    """

    model: str
    dofs: int
    time_s: dict
    error_estimate: float
    error_kind: str
    tol: float
    field: object
    scene: Scene
    info: dict = field(default_factory=dict)

    @property
    def tol_met(self) -> bool:
        """The error estimate is within the tol asked."""
        return bool(self.error_estimate <= self.tol)

    def profile(self, r):
        r"""Angular average of :math:`d\cdot\hat r` (radial load or a callable) or
        :math:`d\cdot\hat\theta` (rotational load) on circles of radii ``r`` about the
        origin [length].  Circles must lie in the domain."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        sc = self.scene
        if not np.all(np.isfinite(r)):
            raise ParameterError("r", "radii must be finite")
        lo, hi = sc.r_in, sc.r_out
        if not sc.concentric:
            lo = abs(sc.offset) + sc.r_in
        if r.size and (r.min() < lo * (1 - 1e-12) or r.max() > hi * (1 + 1e-12)):
            raise ParameterError("r", f"circles about the origin must lie in the domain: "
                                      f"{lo!r} <= r <= {hi!r}")
        r = np.clip(r, lo, hi)
        if isinstance(self.field, (RadialField, RadialSolution)):
            return self.field.displacement(r)
        comp = "azimuthal" if sc.load == "rotation" else "radial"
        # nudge the end circles inside: points exactly on a boundary arc may fall a
        # rounding error outside every cell
        rr = np.clip(r, lo * (1 + 1e-12), hi * (1 - 1e-12))
        return self.field.angular_average(rr, component=comp)

    def to_dict(self, r=None):
        """The JSON of ``screening solve --json``: the record, ``info`` flattened in,
        and the profile at radii ``r`` [length] when given."""
        out = {"model": self.model, "dofs": int(self.dofs), "time_s": dict(self.time_s),
               "error_estimate": float(self.error_estimate),
               "error_kind": self.error_kind, "tol": self.tol,
               "tol_met": self.tol_met, **self.info}
        if r is not None:
            out["r"] = [float(v) for v in np.atleast_1d(r)]
            out["d"] = [float(v) for v in self.profile(r)]
        return out

