r"""Readers: particle positions and displacements from LAMMPS dumps and the package's
own ``.npz``, as one :class:`ParticleData`.

* :func:`read_lammps_dump` — a LAMMPS text dump (``dump custom``, optionally gzipped)
  with the columns of ``compute displace/atom``, e.g.
  ``id type x y z c_MyDisp[1] c_MyDisp[2] c_MyDisp[3] c_MyDisp[4]``.  The dump holds the
  *current* positions; ``displace/atom`` is current minus original (unwrapped), so the
  reference positions are ``x - dx``.
* :func:`read_dump_pair` — two dumps, before and after, matched by atom ``id``.
* :func:`read_inflation` — an inflation folder of ``screening inflate``
  (``inflation.npz``) or any ``.npz`` with ``x_before`` and ``x_after`` (or ``d``) and
  the scene radii; rattlers (fewer than 3 contacts, before or after) are masked out when
  the file holds the radii and the container needed to find the contacts.
* :func:`read` — any of these by what the file is.

Why not a library: ASE's ``read('…', format='lammps-dump-text')`` builds 3D ``Atoms``
with chemical species from ``type``, converts units (``units="metal"`` by default) and
keeps only the columns it knows as positions, velocities, forces or charges; a
``compute`` column needs version-dependent handling, and it is a large dependency for
the ~80 lines a text dump needs.  The LAMMPS dump format (``ITEM:`` sections) is small
and documented; the reader below follows it and is tested on files it writes itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from screening.analysis.kappa.dumpfile import (column, displacement_prefix, dump_frame,
                                              dump_positions, dump_radius, plane_note)
from screening.analysis.kappa.pressure import pressure_profile, pressure_table
from screening.errors import ParameterError

__all__ = ["ParticleData", "read", "read_lammps_dump", "read_dump_pair", "read_inflation",
           "particle_data"]


@dataclass(frozen=True)
class ParticleData:
    """Particles of one run, ready for :func:`screening.analysis.kappa.estimate_kappa`.

    Attributes
    ----------
    positions : (N, 2) array
        Reference positions (before the perturbation) [length].
    displacements : (N, 2) array
        Displacements [length].
    ids : (N,) int array or None
        LAMMPS atom ids, where known.
    radius : (N,) array or None
        Disk radii [length], where known.
    centre : (2,) tuple or None
        Centre of the scene [length] (None: unknown; the estimator fits it).
    r_in, r_out, d0 : float or None
        Scene radii and imposed displacement [length], where the file holds them.
    mask : (N,) bool array or None
        Particles to analyse (False: e.g. rattlers).
    source : str
        Where the data came from.
    notes : dict
        How the scene and the mask were obtained.
    pressure : dict or None
        Radial profile of the local pressure after the perturbation, from the contact
        forces (:func:`~screening.analysis.kappa.pressure.pressure_profile`: ``r`` [length],
        ``pressure`` [force/length]), where the file has the radii, the container and
        the contact stiffnesses; for the ``graded_pressure`` model.
    """

    positions: np.ndarray
    displacements: np.ndarray
    ids: np.ndarray | None = None
    radius: np.ndarray | None = None
    centre: tuple | None = None
    r_in: float | None = None
    r_out: float | None = None
    d0: float | None = None
    mask: np.ndarray | None = None
    source: str = ""
    notes: dict = field(default_factory=dict)
    pressure: dict | None = None


def read_lammps_dump(path, *, frame=-1, displacement=None, centre=None, r_in=None,
                     r_out=None, plane=None) -> ParticleData:
    """One frame of a LAMMPS text dump with ``compute displace/atom`` columns.

    Parameters
    ----------
    path : path
        The dump (``.gz``: gzipped).
    frame : int
        Which frame (default the last).
    displacement : str, optional
        Column prefix of the displacement vector, e.g. ``"c_MyDisp"``; default: the one
        vector ``c_…[1] c_…[2]`` of the dump.
    centre, r_in, r_out : optional
        Scene data to attach [length].
    plane : {None, "xy"}
        A 3D dump (z extent, or a third displacement component, beyond
        :data:`PLANE_TOL` of the in-plane ones) is refused unless ``"xy"`` projects it
        onto x-y.

    Returns
    -------
    ParticleData
        Reference positions ``x - dx`` and displacements ``dx`` (x, y components); the
        notes name the frame, the timestep and how the third dimension was handled.
    """
    _, box, cols, data, where = dump_frame(path, int(frame))
    pre = displacement_prefix(cols, displacement, path)
    x = dump_positions(cols, data, box, path)
    d = np.column_stack([column(cols, data, f"{pre}[1]"), column(cols, data, f"{pre}[2]")])
    d_z = column(cols, data, f"{pre}[3]") if f"{pre}[3]" in cols else None
    plane_text = plane_note(cols, data, box, d, d_z, plane, path)
    ids = column(cols, data, "id").astype(np.int64) if "id" in cols else None
    return ParticleData(x - d, d, ids, dump_radius(cols, data), centre, r_in, r_out, None, None,
                        str(path), {**where, "displacement_columns": pre,
                                    "positions": "current minus displacement",
                                    "plane": plane_text})


def read_dump_pair(before, after, *, frame_before=-1, frame_after=-1, centre=None, r_in=None,
                   r_out=None, plane=None) -> ParticleData:
    """Displacements as the difference of two LAMMPS dumps, atoms matched by ``id``.

    Parameters
    ----------
    before, after : path
        Dumps of the reference and the perturbed state; both need an ``id`` column and
        the same set of ids.  Use unwrapped coordinates (xu yu) in a periodic box.
    frame_before, frame_after : int
        Frames to use (default the last of each).
    centre, r_in, r_out : optional
        Scene data to attach [length].
    plane : {None, "xy"}
        As in :func:`read_lammps_dump` (the z extent of each dump).

    Returns
    -------
    ParticleData
        Sorted by id.
    """
    parts, wheres = [], []
    for path, frame in ((before, frame_before), (after, frame_after)):
        step, box, cols, data, where = dump_frame(path, int(frame))
        if "id" not in cols:
            raise ParameterError("FILE", f"{path}: needs an id column to match atoms")
        plane_text = plane_note(cols, data, box, np.zeros((0, 2)), None, plane, path)
        ids = column(cols, data, "id").astype(np.int64)
        order = np.argsort(ids)
        parts.append((ids[order], dump_positions(cols, data, box, path)[order],
                      dump_radius(cols, data), order, step))
        wheres.append(where)
    (ia, xa, ra, oa, sa), (ib, xb, _, _, sb) = parts
    if len(ia) != len(ib) or np.any(ia != ib):
        only_a, only_b = np.setdiff1d(ia, ib), np.setdiff1d(ib, ia)
        raise ParameterError("FILE2", f"the dumps hold different atoms: {len(only_a)} ids only "
                                      f"in {before} (e.g. {only_a[:3].tolist()}), "
                                      f"{len(only_b)} only in {after} (e.g. {only_b[:3].tolist()})")
    if len(np.unique(ia)) != len(ia):
        raise ParameterError("FILE", f"{before}: repeated atom ids")
    return ParticleData(xa, xb - xa, ia, None if ra is None else ra[oa], centre, r_in, r_out,
                        None, None, f"{before} -> {after}",
                        {"timesteps": [sa, sb], "frames": [w["frame"] for w in wheres],
                         "positions": "first dump", "plane": plane_text})


def _rattler_mask(x_before, x_after, radius, radius_after, r_c, r_c_after, r_wall):
    from screening.particles.contacts import contacts, rattlers
    from screening.particles.container import Container

    rat = np.zeros(len(x_before), bool)
    for x, r, rc in ((x_before, radius, r_c), (x_after, radius_after, r_c_after)):
        rat |= rattlers(len(x), contacts(x, r, Container(r_wall, rc, 1.0, 1.0)))
    return ~rat


def _scene_radii(z, keys, radius, p, notes):
    """(r_in, r_out, d0) [length] of an ``.npz`` ``z``: given, or from an inflation run's
    r_c, wall and mean disk radius; the rule goes into ``notes``."""
    if {"r_in", "r_out", "d0"} <= keys:
        notes["radii_rule"] = "given"
        return tuple(float(z[k]) for k in ("r_in", "r_out", "d0"))
    if {"r_c", "r_out", "radius"} <= keys:  # no d0: a distributed source (no imposed d(r_in))
        a = float(np.mean(radius))
        notes["radii_rule"] = "r_in = r_c + mean disk radius, r_out = r_wall - mean disk radius"
        return float(z["r_c"]) + a, float(z["r_out"]) - a, float(z["d0"]) if "d0" in keys else None
    raise ParameterError("PATH", f"{p}: needs scalars r_in, r_out, d0 (or r_c, "
                                 f"r_out, radius and d0 of an inflation run)")


def _inflation_pressure(z, keys, x_after, radius_after, notes):
    """P(r) of the inflated packing (positions ``x_after`` [length]) where the ``.npz``
    ``z`` has the radii, container and stiffnesses, else None; what it is goes into
    ``notes``."""
    if radius_after is None or not {"r_c_after", "r_out", "kn", "kn_wall"} <= keys:
        return None
    # after the inflation: the moduli the displacement field responded with
    pressure = pressure_profile(x_after, radius_after, float(z["r_out"]), float(z["r_c_after"]),
                                float(z["kn"]), float(z["kn_wall"]))
    notes["pressure"] = ("contact virial of the inflated packing per disk, binned "
                         "in r (two mean diameters, at most an eighth of the annulus)")
    try:
        pressure_table(pressure["r"], pressure["pressure"])
    except ParameterError as exc:  # e.g. a bin without contacts: no P^(1/3) model
        notes["pressure"] = f"not usable: {exc}"
        return None
    return pressure


def read_inflation(path, *, exclude_rattlers=True) -> ParticleData:
    r"""Positions, displacements, scene radii and rattler mask of a package ``.npz``.

    ``path`` is an inflation folder (holding ``inflation.npz`` of ``screening inflate``)
    or an ``.npz`` with ``x_before`` and ``x_after`` (or the displacement ``d``), N×2,
    and either scalars ``r_in``, ``r_out``, ``d0`` or those of an inflation run
    (``r_c``, ``r_out`` the wall, ``radius``, and ``d0`` where the central disk grew;
    ``radius_after`` where every disk did, the distributed source).  For an inflation run r_in is
    the first layer of disk centres, :math:`r_c + \bar a`, where the imposed
    :math:`d_0 = r_c^{after} - r_c` is the displacement of material points, and r_out
    is the layer of centres touching the wall, :math:`r_{wall} - \bar a`.  The centre
    is the origin.

    Parameters
    ----------
    path : path
    exclude_rattlers : bool
        Mask out disks with fewer than 3 contacts (boundaries included, iteratively)
        before or after, where the file has ``radius``, ``r_c``, ``r_c_after`` and the
        wall radius.

    Returns
    -------
    ParticleData
    """
    p = Path(path)
    if p.is_dir():
        p = p / "inflation.npz"
    if not p.exists():
        raise ParameterError("PATH", f"{path}: no such inflation folder or .npz file")
    with np.load(p) as z:
        keys = set(z.files)
        if "x_before" not in keys or not keys & {"x_after", "d"}:
            raise ParameterError("PATH", f"{p}: needs arrays x_before and x_after (or d), has "
                                         f"{sorted(keys)}")
        xb = np.asarray(z["x_before"], float)
        d = (np.asarray(z["x_after"], float) - xb) if "x_after" in keys else \
            np.asarray(z["d"], float)
        radius = np.asarray(z["radius"], float) if "radius" in keys else None
        # a distributed source changes every radius; the central disk's leaves them
        radius_after = np.asarray(z["radius_after"], float) if "radius_after" in keys else radius
        notes = {}
        r_in, r_out, d0 = _scene_radii(z, keys, radius, p, notes)
        mask = None
        if exclude_rattlers and radius is not None and {"r_c", "r_c_after", "r_out"} <= keys:
            mask = _rattler_mask(xb, xb + d, radius, radius_after, float(z["r_c"]), float(z["r_c_after"]),
                                 float(z["r_out"]))
            notes["rattlers"] = int(np.count_nonzero(~mask))
        else:
            notes["rattlers"] = None  # no contact data: not excluded
        ids = np.asarray(z["ids"]) if "ids" in keys else None
        pressure = _inflation_pressure(z, keys, xb + d, radius_after, notes)
    return ParticleData(xb, d, ids, radius, (0.0, 0.0), r_in, r_out, d0, mask, str(p), notes,
                        pressure)


def _is_npz(path):
    p = Path(path)
    if p.is_dir():
        return True
    if not p.is_file():
        return False
    with open(p, "rb") as f:
        return f.read(2) == b"PK"


def read(path, path2=None, *, exclude_rattlers=True, plane=None, **scene) -> ParticleData:
    """A run from an inflation folder or ``.npz``, a dump, or a before/after dump pair.

    ``scene`` (``centre``, ``r_in``, ``r_out``) overrides what the file says;
    ``exclude_rattlers`` as in :func:`read_inflation`, ``plane`` as in
    :func:`read_lammps_dump`.
    """
    if path2 is not None:
        data = read_dump_pair(path, path2, plane=plane)
    elif _is_npz(path):
        data = read_inflation(path, exclude_rattlers=exclude_rattlers)
    elif not Path(path).exists():
        raise ParameterError("PATH", f"{path}: no such file or folder")
    else:
        data = read_lammps_dump(path, plane=plane)
    given = {k: v for k, v in scene.items() if v is not None}
    if not given:
        return data
    from dataclasses import replace

    return replace(data, **given)


def particle_data(data) -> ParticleData:
    """``data`` as a :class:`ParticleData`: itself, or from a dict with ``x_before``,
    ``x_after`` (or ``d``), ``r_in``, ``r_out`` and optionally ``d0``, ``mask``,
    ``centre`` (the centre defaults to the origin there) and ``pressure`` (a radial
    pressure profile, see :class:`ParticleData`)."""
    if isinstance(data, ParticleData):
        return data
    xb = np.asarray(data["x_before"], float)
    d = np.asarray(data["x_after"], float) - xb if "x_after" in data else \
        np.asarray(data["d"], float)
    return ParticleData(xb, d, None, None, tuple(data.get("centre", (0.0, 0.0))),
                        float(data["r_in"]), float(data["r_out"]),
                        None if data.get("d0") is None else float(data["d0"]),
                        data.get("mask"), str(data.get("source", "")), {},
                        data.get("pressure"))
