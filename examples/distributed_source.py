"""Grow every disk by the research group's distributed profile instead of the central
disk, and compare the radial displacement with what elasticity predicts for that
eigenstrain.

Run it as ``python examples/distributed_source.py [OUT_DIR]``; without OUT_DIR a
temporary folder is used.  The same inflation from the shell::

    screening pack --n 1000 --pressure 20 --seed 1 --out OUT_DIR
    screening inflate OUT_DIR --growth distributed --protocol step-fire

``main()`` returns the fitted amplitude β of the elastic answer
(:func:`screening.continuum.eigenstrain.distributed_source_profile`, whose shape does
not depend on the moduli).  Linear elasticity has β = 2K/(K + μ), between 1 and 2; a
packing that rearranges can go a little above 2.
"""

from __future__ import annotations

import sys
import tempfile

import numpy as np

from screening.continuum.eigenstrain import distributed_source_profile
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams


def main(out: str | None = None, n: int = 1000, pressure: float = 20.0, seed: int = 1) -> float:
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="screening-example-")
        out = tmp.name + "/run"
    pack(PackParams(n=n, pressure=pressure, seed=seed), out, progress=None)
    inf = inflate(out, InflateParams(growth="distributed", protocol="step-fire"), progress=None)
    z = load_inflation(out)
    x, d = z["x_before"], z["x_after"] - z["x_before"]
    r = np.hypot(*x.T)
    d_r = np.sum(d * x / r[:, None], axis=1)
    a = float(np.mean(z["radius"]))
    r_in, r_out, wall = float(z["r_c"]) + a, float(z["r_out"]) - a, float(z["r_out"])
    # radial bins two mean diameters wide between the first and last layers of disks
    edges = np.linspace(r_in, r_out, int((r_out - r_in) / (4 * a)) + 1)
    k = np.digitize(r, edges) - 1
    ok = (k >= 0) & (k < len(edges) - 1)
    mean = np.array([d_r[ok][k[ok] == i].mean() for i in range(len(edges) - 1)])
    err = np.array([d_r[ok][k[ok] == i].std(ddof=1) / np.sqrt(np.sum(k[ok] == i))
                    for i in range(len(edges) - 1)])
    centres = 0.5 * (edges[1:] + edges[:-1])
    shape = distributed_source_profile(centres, r_in, r_out, wall, beta=1.0)
    w = 1.0 / err ** 2
    beta = float(np.sum(w * mean * shape) / np.sum(w * shape ** 2))
    chi2 = float(np.sum(w * (mean - beta * shape) ** 2) / (len(mean) - 1))
    print(f"distributed source: P {inf['pressure_before']:.4g} -> {inf['pressure_after']:.4g}; "
          f"peak d_r {mean.max():.3g} at r = {centres[np.argmax(mean)]:.3g}")
    print(f"elastic eigenstrain answer: beta = {beta:.3f}, chi2/dof = {chi2:.2f} over {len(mean)} bins")
    if tmp is not None:
        tmp.cleanup()
    return beta


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
