"""Make one pressure-controlled packing with FIRE's two metrics: the disks' own masses
(the default) and the Jacobi preconditioner (each disk's mass its diagonal contact
stiffness, ``precondition="jacobi"``), and print what each cost and where it ended.

Run it as ``python examples/pack_preconditioned.py [OUT_DIR]``.  The same from the shell::

    screening pack --n 400 --pressure 10 --seed 0 --prepare pressure --out OUT_DIR/none
    screening pack --n 400 --pressure 10 --seed 0 --prepare pressure --precondition jacobi --out OUT_DIR/jacobi

The preconditioner is an option, measured slower than plain FIRE on these packings
(docs/particles.md, ``benchmarks/results/particles_precondition.md``).  ``main()`` returns
the Jacobi packing's (pressure / target, max |F|), from the independent numpy balance:
1 within 1 % and below 1e-6.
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
    for metric in ("none", "jacobi"):
        r = pack(PackParams(n=n, pressure=pressure, seed=seed, prepare="pressure", precondition=metric),
                 f"{out}/{metric}", progress=None)
        res[metric] = r
        print(f"{metric:>7}: P={r['pressure']:.6g} phi={r['phi']:.4f} Z={r['z']:.3f} max|F|={r['fmax']:.2g}; "
              f"{r['force_evaluations']} force evaluations")
    if tmp is not None:
        tmp.cleanup()
    return res["jacobi"]["pressure"] / pressure, res["jacobi"]["fmax"]


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
