"""Figures of the paper (matplotlib, PNG and PDF).

Each function takes plain arrays or result dicts and a path, writes the figure
atomically (temporary file, then rename) and returns the path.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["displacement_map", "save"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path):
    """Save ``fig`` to ``path`` atomically (format from the suffix) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
        _pyplot().close(fig)
    return path


def displacement_map(field, r_in, r_out, path, n=400, title=None, vmax=None):
    r"""Map of :math:`|d|` of a coarse-grained field (the paper's Fig. 1).

    Parameters
    ----------
    field : callable
        ``x (2, n) -> d (2, n)``, e.g. a :class:`screening.fem.Solution`.
    r_in, r_out : float
        Annulus [length]; points outside are masked.
    path : str or Path
        Output file (.png or .pdf).
    n : int
        Pixels per side.
    """
    plt = _pyplot()
    s = np.linspace(-r_out, r_out, n)
    X, Y = np.meshgrid(s, s)
    R = np.hypot(X, Y)
    inside = (R > r_in * 1.0001) & (R < r_out * 0.9999)
    mag = np.full(X.shape, np.nan)
    pts = np.vstack([X[inside], Y[inside]])
    d = np.asarray(field(pts))
    mag[inside] = np.hypot(d[0], d[1])
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    im = ax.imshow(np.ma.masked_invalid(mag), origin="lower", extent=(-r_out, r_out, -r_out, r_out),
                   cmap="viridis", vmin=0, vmax=vmax or np.nanpercentile(mag, 99))
    fig.colorbar(im, ax=ax, label="|d|")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return save(fig, path)
