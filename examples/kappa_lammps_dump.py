"""κ straight from a LAMMPS dump with `compute displace/atom` columns.

Your LAMMPS input would hold, after the perturbation and relaxation::

    compute MyDisp all displace/atom
    dump 1 all custom 1 run.dump id type x y z c_MyDisp[1] c_MyDisp[2] c_MyDisp[3] c_MyDisp[4]

This example writes such a dump from a synthetic screened inflation (κ = 0.023, the
measured noise, a box with its corner at the origin), reads it with
`screening.read_lammps_dump` and estimates κ; the command line does the same:
``screening kappa run.dump --r-in 5 --r-out 172 --json``.
"""

import tempfile
from pathlib import Path

import numpy as np

from screening import KappaOptions, estimate_kappa, read_lammps_dump

# the sibling example: Python puts a script's own folder first on sys.path
from kappa_synthetic import synthetic


def write_dump(path, x_reference, d):
    """A `dump custom` text file: current positions and displace/atom columns."""
    x = x_reference + d
    n = len(x)
    head = ["ITEM: TIMESTEP", "1000", "ITEM: NUMBER OF ATOMS", str(n),
            "ITEM: BOX BOUNDS ff ff pp", "0 344", "0 344", "-0.5 0.5",
            "ITEM: ATOMS id type x y z c_MyDisp[1] c_MyDisp[2] c_MyDisp[3] c_MyDisp[4]"]
    rows = np.column_stack([np.arange(1, n + 1), np.ones(n), x, np.zeros(n), d, np.zeros(n),
                            np.hypot(d[:, 0], d[:, 1])])
    with open(path, "w") as f:
        f.write("\n".join(head) + "\n")
        np.savetxt(f, rows, fmt=["%d", "%d"] + ["%.10g"] * 7)
    return path


def main(kappa=0.023):
    positions, displacements = synthetic(kappa, n=40000)
    with tempfile.TemporaryDirectory() as tmp:
        data = read_lammps_dump(write_dump(Path(tmp) / "run.dump", positions, displacements))
    res = estimate_kappa(data.positions, data.displacements, r_in=5.0, r_out=172.0,
                         options=KappaOptions(fe_check=False))
    print(f"read {len(data.positions)} atoms (columns {data.notes['displacement_columns']}, "
          f"frame {data.notes['frame']} of {data.notes['frames']}, timestep "
          f"{data.notes['timestep']}); verdict {res.model}, kappa = {res.kappa:.5f} ± "
          f"{res.kappa_err:.1e}")
    r = res.resolution  # what this run could have seen at all
    print(f"kappa^2 95 % upper bound {r.kappa2_upper_95:.3g}; smallest kappa detected with 80 % "
          f"power {r.kappa_detectable:.3g} (kappa r_out = {r.kappa_r_out_detectable:.3g})")
    return res


if __name__ == "__main__":
    main()
