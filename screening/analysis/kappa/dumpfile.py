r"""The LAMMPS text dump format (``dump custom``, ``ITEM:`` sections), for the readers of
:mod:`~screening.analysis.kappa.readers`: frames, headers (a file cut inside one is a
:class:`~screening.errors.ParameterError`), columns, positions, the displacement
vector, and the third dimension (:func:`plane_note`: a 3D dump is refused unless
projected).
"""

from __future__ import annotations

import gzip
import re
from pathlib import Path

import numpy as np

from screening.errors import ParameterError

__all__ = ["PLANE_TOL", "dump_frame", "column", "dump_positions", "displacement_prefix",
           "plane_note", "dump_radius"]


def _open(path):
    p = Path(path)
    if not p.is_file():
        raise ParameterError("FILE", f"{path}: no such file")
    return gzip.open(p, "rt") if p.suffix == ".gz" else open(p, "r")


def _frames(lines, path):
    """Start line of each ``ITEM: TIMESTEP`` frame."""
    starts = [i for i, line in enumerate(lines) if line.startswith("ITEM: TIMESTEP")]
    if not starts:
        raise ParameterError("FILE", f"{path}: not a LAMMPS text dump (no 'ITEM: TIMESTEP')")
    return starts


def _header(lines, i, k, item, path, parse):
    """``parse`` of the ``k`` lines after the header ``item`` at line ``i``; a file cut
    inside its header (or a malformed header value) is a ParameterError, not a traceback."""
    body = lines[i + 1:i + 1 + k]
    try:
        if len(body) < k:
            raise ValueError
        return parse(body)
    except (ValueError, IndexError):
        raise ParameterError("FILE", f"{path}: cut or malformed inside its header: "
                                     f"'ITEM: {item}' at line {i + 1} is not followed by "
                                     f"{k} line(s) of numbers") from None


def _parse_frame(lines, start, path):
    i, n, box, cols, timestep = start, None, None, None, None
    while i < len(lines):
        line = lines[i]
        if line.startswith("ITEM: TIMESTEP"):
            if timestep is not None:
                break
            timestep = _header(lines, i, 1, "TIMESTEP", path, lambda b: int(b[0].split()[0]))
            i += 2
        elif line.startswith("ITEM: NUMBER OF ATOMS"):
            n = _header(lines, i, 1, "NUMBER OF ATOMS", path, lambda b: int(b[0]))
            i += 2
        elif line.startswith("ITEM: BOX BOUNDS"):
            box = _header(lines, i, 3, "BOX BOUNDS", path, lambda b: np.array(
                [[float(v) for v in row.split()[:2]] for row in b]).reshape(3, 2))
            i += 4
        elif line.startswith("ITEM: ATOMS"):
            cols = line.split()[2:]
            if n is None:
                raise ParameterError("FILE", f"{path}: ATOMS before NUMBER OF ATOMS")
            body = lines[i + 1:i + 1 + n]
            if len(body) < n:
                raise ParameterError("FILE", f"{path}: frame at step {timestep} is truncated "
                                             f"({len(body)} of {n} atom lines)")
            try:
                data = np.array(" ".join(body).split(), dtype=float).reshape(n, len(cols))
            except ValueError:
                raise ParameterError("FILE", f"{path}: atom lines of step {timestep} do not "
                                             f"have the {len(cols)} columns {cols}") from None
            return timestep, box, cols, data
        else:
            i += 1
    raise ParameterError("FILE", f"{path}: frame without an 'ITEM: ATOMS' section")


def column(cols, data, name):
    """The column ``name`` of the atom table ``data`` with header ``cols``."""
    return data[:, cols.index(name)]


def dump_positions(cols, data, box, path):
    """(N, 2) positions [length] from x y, xu yu, or xs ys scaled by the box."""
    for a, b in (("x", "y"), ("xu", "yu")):
        if a in cols and b in cols:
            return np.column_stack([column(cols, data, a), column(cols, data, b)])
    if "xs" in cols and "ys" in cols:
        lo, hi = box[:2, 0], box[:2, 1]
        return lo + (hi - lo) * np.column_stack([column(cols, data, "xs"),
                                                 column(cols, data, "ys")])
    raise ParameterError("FILE", f"{path}: needs position columns x y (or xu yu, xs ys), "
                                 f"has {cols}")


_VEC = re.compile(r"^([cfv]_[A-Za-z0-9_]+)\[1\]$")


def displacement_prefix(cols, displacement, path):
    """The prefix ``c_ID`` of the displacement vector columns (given, or the one there)."""
    if displacement is not None:
        if f"{displacement}[1]" not in cols or f"{displacement}[2]" not in cols:
            raise ParameterError("displacement", f"{path}: no columns {displacement}[1] and "
                                                 f"{displacement}[2] in {cols}")
        return displacement
    cands = [m.group(1) for c in cols if (m := _VEC.match(c)) and f"{m.group(1)}[2]" in cols]
    if len(cands) == 1:
        return cands[0]
    if not cands:
        raise ParameterError("FILE", f"{path}: no displacement columns (compute displace/atom "
                                     f"as c_ID[1] c_ID[2]) in {cols}; give a second dump "
                                     f"to take the difference of two")
    raise ParameterError("displacement", f"{path}: several vector columns {cands}; name the "
                                         f"compute displace/atom one")


def dump_frame(path, frame):
    """(timestep, box, cols, data, where) of frame ``frame`` of the dump at ``path``;
    ``where`` names the frame, the number of frames and the timestep."""
    with _open(path) as f:
        lines = f.read().splitlines()
    starts = _frames(lines, path)
    if not -len(starts) <= frame < len(starts):
        raise ParameterError("frame", f"must be in [{-len(starts)}, {len(starts) - 1}] for "
                                      f"{path} ({len(starts)} frames), got {frame}")
    step, box, cols, data = _parse_frame(lines, starts[frame], path)
    return step, box, cols, data, {"frame": frame % len(starts), "frames": len(starts),
                                   "timestep": step}


PLANE_TOL = 1e-6  # relative: a 2D LAMMPS run writes z and the third component as 0


def plane_note(cols, data, box, d_xy, d_z, plane, path):
    """How the third dimension was handled (a note), after refusing a 3D dump unless
    ``plane="xy"`` projects it: z extent beyond PLANE_TOL of the x-y extent, or a third
    displacement component ``d_z`` beyond PLANE_TOL of the in-plane one."""
    if plane not in (None, "xy"):
        raise ParameterError("plane", f"must be xy (project onto x-y), got {plane!r}")
    zc = next((c for c in ("z", "zu") if c in cols), None)
    z = column(cols, data, zc) if zc else (
        box[2, 0] + (box[2, 1] - box[2, 0]) * column(cols, data, "zs") if "zs" in cols else None)
    xy = dump_positions(cols, data, box, path)
    ext = float(np.max(np.ptp(xy, axis=0))) if len(xy) else 0.0
    dz = 0.0 if z is None else float(np.ptp(z))
    mz = 0.0 if d_z is None else float(np.max(np.abs(d_z), initial=0.0))
    mxy = float(np.max(np.abs(d_xy), initial=0.0))
    if dz <= PLANE_TOL * ext and mz <= PLANE_TOL * max(mxy, 1e-300):
        return "2D (z extent and third displacement component zero)"
    what = f"z spans {dz:.3g} (x-y extent {ext:.3g}), third displacement component up to " \
           f"{mz:.3g} (in-plane up to {mxy:.3g})"
    if plane is None:
        raise ParameterError("plane", f"{path} is a 3D dump: {what}; the analysis is 2D: "
                                      f"give --plane xy to project it onto x-y")
    return f"3D dump projected onto x-y: {what}"


def dump_radius(cols, data):
    """Disk radii [length] from a radius or diameter column, else None."""
    if "radius" in cols:
        return column(cols, data, "radius")
    if "diameter" in cols:
        return 0.5 * column(cols, data, "diameter")
    return None
