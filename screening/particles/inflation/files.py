"""The result files of an inflation, and reading them back."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from screening.analysis.coarse import remove_rigid_rotation

__all__ = ["INFLATION_FILE", "INFLATION_STATE", "INFLATION_SUMMARY", "displacement", "load_inflation",
           "rigid_rotation"]

INFLATION_FILE, INFLATION_SUMMARY = "inflation.npz", "inflation.json"
# the last relaxed stage of an unfinished inflation
INFLATION_STATE = "inflation_state.npz"


def rigid_rotation(x_before, x_after) -> float:
    """Least-squares angle (radians) of the rigid rotation about the origin that best
    maps ``x_before`` onto ``x_after`` (exact 2D Procrustes, the same estimator as
    :func:`screening.analysis.coarse.remove_rigid_rotation`)."""
    return remove_rigid_rotation(x_before, x_after)[1]


def load_inflation(folder) -> dict:
    """Arrays and scalars of ``inflation.npz``."""
    with np.load(Path(folder) / INFLATION_FILE) as z:
        return {k: z[k] for k in z.files}


def displacement(folder, remove_rotation: bool = True):
    """Positions before inflation and displacements ``d_i = x_after − x_before``.

    Parameters
    ----------
    folder : path
        A folder holding ``inflation.npz``.
    remove_rotation : bool
        Subtract the best-fit rigid rotation about the origin (the zero mode of a
        frictionless packing in a circular wall), see :func:`rigid_rotation`.

    Returns
    -------
    x : (N, 2) array
        Disk centres before inflation (length units).
    d : (N, 2) array
        Displacements (length units).
    """
    z = load_inflation(folder)
    x = z["x_before"]
    if remove_rotation:
        return x, remove_rigid_rotation(x, z["x_after"])[0]
    return x, z["x_after"] - x
