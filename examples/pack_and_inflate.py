"""Make a small packing at a target pressure, inflate its central disk by 25 %, and
print how far the disks that touched the central disk were pushed out.

Run it as ``python examples/pack_and_inflate.py [OUT_DIR]``; without OUT_DIR a
temporary folder is used.  The same thing from the shell::

    screening pack --n 400 --pressure 10 --seed 0 --out OUT_DIR
    screening inflate OUT_DIR --by 0.25

``main()`` returns the median radial displacement of the initially touching disks in
units of ``d0`` (close to, and slightly below, 1: they follow the central disk's
surface, minus the small extra Hertz overlap of the now more loaded contacts).
"""

from __future__ import annotations

import sys
import tempfile

import numpy as np

from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams


def main(out: str | None = None, n: int = 400, pressure: float = 10.0, seed: int = 0) -> float:
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="screening-example-")
        out = tmp.name + "/run"
    quiet = None  # progress callback: None = silent
    res = pack(PackParams(n=n, pressure=pressure, seed=seed), out, progress=quiet)
    print(f"packing: N={res['n']} P={res['pressure']:.4g} (wall {res['pressure_wall']:.4g}) "
          f"phi={res['phi']:.4f} Z={res['z']:.3f} max|F|={res['fmax']:.2g}")
    inf = inflate(out, InflateParams(by=0.25), progress=quiet)
    z = load_inflation(out)
    rho = np.hypot(*z["x_before"].T)
    touching = rho - z["radius"] < float(z["r_c"])
    u = z["x_before"][touching] / rho[touching, None]
    dr = np.sum((z["x_after"] - z["x_before"])[touching] * u, axis=1)
    ratio = float(np.median(dr) / float(z["d0"]))
    print(f"inflation: d0={inf['d0']:.4g} P {inf['pressure_before']:.4g} -> {inf['pressure_after']:.4g}; "
          f"{touching.sum()} touching disks moved by {ratio:.3f} d0 (median)")
    if tmp is not None:
        tmp.cleanup()
    return ratio


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
