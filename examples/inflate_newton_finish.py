"""Inflate the central disk of one packing by 25 % in one step, finished two ways: FIRE
to max |F| < 1e-6 (the default) and FIRE to 1e-3 followed by Newton's method
(``finish="newton"``), and print what each cost and how far apart they end.

Run it as ``python examples/inflate_newton_finish.py [OUT_DIR]``.  The same from the
shell::

    screening pack --n 2000 --pressure 0.4 --seed 1 --out OUT_DIR/fire
    cp -r OUT_DIR/fire OUT_DIR/newton
    screening inflate OUT_DIR/fire --protocol step-fire
    screening inflate OUT_DIR/newton --protocol step-fire --finish newton

``main()`` returns the rms difference of the two end states (over all disks) divided by
the rms displacement of the inflation: far below 1e-4 (both are balanced to 1e-6 in the
same energy basin; 7e-9 at the default N = 2000, seed 1).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from screening.particles.inflation.driver import inflate
from screening.particles.inflation.files import load_inflation
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams


def main(out: str | None = None, n: int = 2000, pressure: float = 0.4, seed: int = 1) -> float:
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="screening-example-")
        out = tmp.name
    root = Path(out)
    pack(PackParams(n=n, pressure=pressure, seed=seed), root / "fire", progress=None)
    shutil.rmtree(root / "newton", ignore_errors=True)
    shutil.copytree(root / "fire", root / "newton")
    ends = {}
    for finish in ("fire", "newton"):
        r = inflate(root / finish, InflateParams(protocol="step-fire", finish=finish), progress=None)
        cost = f"{r['force_evaluations']} force evaluations"
        if finish == "newton":
            nw = r["newton"]
            cost = (f"{nw['fire_evaluations']} FIRE evaluations + {nw['newton_iterations']} Newton steps "
                    f"({nw['newton_s']:.2f} s = {nw['newton_evaluations_equivalent']:.0f} evaluations-equivalent)")
        print(f"{finish:>6}: P after {r['pressure_after']:.6g}, max|F| {r['fmax']:.2g}; {cost}, "
              f"{r['wall_time_s']:.1f} s")
        ends[finish] = load_inflation(root / finish)
    a, b = ends["fire"], ends["newton"]
    moved = float(np.sqrt(np.mean(np.sum((a["x_after"] - a["x_before"]) ** 2, axis=1))))
    diff = float(np.sqrt(np.mean(np.sum((a["x_after"] - b["x_after"]) ** 2, axis=1))))
    print(f"rms difference of the end states {diff:.2g}, rms displacement {moved:.3g}")
    if tmp is not None:
        tmp.cleanup()
    return diff / moved


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
