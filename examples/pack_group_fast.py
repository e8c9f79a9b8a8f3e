"""Make one packing by the research group's preparation (only ever compressed, each
step relaxed by their damped dynamics) two ways: all damped (``method="group"`` on
``gran/hertz/history``), and the faster path (``method="group-native"``, the same
dynamics on the native pair, with ``tight_method="fire"``: the tight stages handed
over to FIRE). Print what each cost and where it ended.

Run it as ``python examples/pack_group_fast.py [OUT_DIR]``.  The faster path from the
shell::

    screening pack --n 300 --pressure 1 --seed 2 --prepare compress --method group-native \\
        --tight-method fire --out OUT_DIR/fast

The damped path is chaotic: the two ways make different packings of the same disks,
alike only in their statistics (docs/particles.md).  ``main()`` returns the faster
path's (pressure / target, max |F| from the independent numpy balance).
"""

from __future__ import annotations

import sys
import tempfile

import numpy as np

from screening.particles import contacts
from screening.particles.packing.driver import pack
from screening.particles.packing.files import load_packing
from screening.particles.packing.params import PackParams

WAYS = {"group": dict(method="group", dt=2e-3), "fast": dict(method="group-native", tight_method="fire")}


def main(out: str | None = None, n: int = 300, pressure: float = 1.0, seed: int = 2) -> tuple[float, float]:
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="screening-example-")
        out = tmp.name
    res = {}
    for way, kw in WAYS.items():
        r = pack(PackParams(n=n, pressure=pressure, seed=seed, prepare="compress", **kw), f"{out}/{way}",
                 progress=None)
        d = load_packing(f"{out}/{way}")
        box = PackParams(n=n, pressure=pressure).resolved().container
        fmax = float(np.hypot(*contacts.contacts(d["x"], d["radius"], box).force.T).max())
        res[way] = (r["pressure"] / pressure, fmax)
        handed = f" ({r['handover_evaluations']} before the hand-over)" if "handover_evaluations" in r else ""
        print(f"{way:>5}: P={r['pressure']:.6g} phi={r['phi']:.4f} Z={r['z']:.3f} max|F|={fmax:.2g}; "
              f"{r['force_evaluations']} force evaluations{handed}, {r['stages']} stages")
    if tmp is not None:
        tmp.cleanup()
    return res["fast"]


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
