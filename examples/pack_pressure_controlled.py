"""Make one packing two ways: the staged pressure search (the default) and the
pressure-controlled minimisation over the positions and the radius scale
(``prepare="pressure"``), and print what each cost and where it ended.

Run it as ``python examples/pack_pressure_controlled.py [OUT_DIR]``.  The same from the
shell::

    screening pack --n 400 --pressure 10 --seed 0 --out OUT_DIR/search
    screening pack --n 400 --pressure 10 --seed 0 --prepare pressure --out OUT_DIR/pressure

``main()`` returns the pressure-controlled packing's (pressure / target, max |F|), from the
independent numpy balance: 1 within 1 % (the minimiser balances the virial pressure
itself, so it ends at the target to its inner tolerance, 0.2 %) and below 1e-6.
"""

from __future__ import annotations

import sys
import tempfile

from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams


def main(out: str | None = None, n: int = 400, pressure: float = 10.0, seed: int = 0) -> tuple[float, float]:
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="screening-example-")
        out = tmp.name
    res = {}
    for prepare in ("search", "pressure"):
        r = pack(PackParams(n=n, pressure=pressure, seed=seed, prepare=prepare), f"{out}/{prepare}", progress=None)
        res[prepare] = r
        print(f"{prepare:>8}: P={r['pressure']:.6g} phi={r['phi']:.4f} Z={r['z']:.3f} max|F|={r['fmax']:.2g} "
              f"s={r['radius_scale']:.6f}; {r['force_evaluations']} force evaluations, {r['stages']} stage(s)")
    if tmp is not None:
        tmp.cleanup()
    return res["pressure"]["pressure"] / pressure, res["pressure"]["fmax"]


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
