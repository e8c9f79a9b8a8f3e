"""A small pressure sweep end to end: pack, inflate, κ, transition and figures.

Packs N disks at each pressure, inflates the central disk by 25 %, estimates κ by fit
and by dipoles, then asks for P_c and writes the paper's five figures.  A small system
only demonstrates the pipeline: resolving a screened response needs κ r_out >~ 3, i.e.
N >~ 45 000 (see README).  Rerunning resumes: finished tasks are not recomputed.
"""

import sys

from screening.pipelines.figures import sweep_figures
from screening.pipelines.sweep import SweepSpec, run_sweep
from screening.pipelines.transition import transition


def main(out="sweep-example", n=1000, pressures=(20.0, 2.0), bootstrap=200, fe_check=True):
    spec = SweepSpec(n=n, pressures=pressures, samples=1, bootstrap=bootstrap,
                     fe_check=fe_check)
    table = run_sweep(spec, out, progress=lambda m: print(m, file=sys.stderr))
    for r in table["rows"]:
        print(f"P = {r['pressure_target']:g}: phi = {r['phi']:.4f}, Z = {r['z']:.3f}, "
              f"{r['model']}, kappa^2 fit {r['kappa2_fit']:.3g}, dipole {r['kappa2_dipole']:.3g}")
    t = transition(table["rows"])
    print("P_c:", t["p_c"], "(None: no step within the pressures sampled)")
    print("figures:", *[str(p) for p in sweep_figures(out) if p.suffix == ".png"], sep="\n  ")
    return table["rows"][0]["phi"]


if __name__ == "__main__":
    main()
