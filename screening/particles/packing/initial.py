"""The random overlap-free start of a packing: random sequential addition."""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError
from screening.particles.lammps import input as li
from screening.particles.packing.params import PHI_START, R_LARGE, R_SMALL, PackParams

__all__ = ["initial_configuration"]


def initial_configuration(p: PackParams):
    """Random overlap-free disks at φ = :data:`PHI_START`, from ``p.seed``.

    Returns
    -------
    ids : (N,) int array (1..N); types : (N,) int array; r0 : (N,) unscaled radii;
    x : (N, 2) positions; s : the radius scale of this configuration.
    """
    rng = np.random.default_rng(p.seed)
    n = p.n
    types = np.where(rng.permutation(n) < n // 2, li.SMALL, li.LARGE)
    r0 = np.where(types == li.SMALL, R_SMALL, R_LARGE)
    area = math.pi * (p.r_out ** 2 - p.r_c ** 2)
    s = math.sqrt(PHI_START * area / np.sum(math.pi * r0 ** 2))
    radius = s * r0
    # random sequential addition on a cell grid (cell = largest diameter)
    cell = 2 * radius.max()
    grid: dict[tuple[int, int], list[int]] = {}
    x = np.zeros((n, 2))
    # larger disks first: they are the hard ones to fit late
    order = np.argsort(-radius, kind="stable")
    for i in order:
        ri = radius[i]
        lo, hi = (p.r_c + ri) ** 2, (p.r_out - ri) ** 2
        for u, v in rng.random((1000, 2)):
            rr = math.sqrt(lo + u * (hi - lo))
            th = 2 * math.pi * v
            px, py = rr * math.cos(th), rr * math.sin(th)
            cx, cy = int((px + p.r_out) // cell), int((py + p.r_out) // cell)
            ok = True
            for a in (cx - 1, cx, cx + 1):
                for b in (cy - 1, cy, cy + 1):
                    for j in grid.get((a, b), ()):
                        if (x[j, 0] - px) ** 2 + (x[j, 1] - py) ** 2 < (ri + radius[j]) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                x[i] = px, py
                grid.setdefault((cx, cy), []).append(i)
                break
        else:  # pragma: no cover - RSA at φ = 0.5 essentially never fails
            raise ParameterError("n", f"could not place disk {i} without overlap at φ = {PHI_START}")
    return np.arange(1, n + 1), types, r0, x, s
