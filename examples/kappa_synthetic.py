"""Estimate κ from particle displacements: a synthetic inflation with known κ.

Builds 80 000 random disk positions in the paper's annulus (r_in = 5, r_out = 172),
displaces them by the screened solution (Eq. 2, κ = 0.023) plus non-affine noise of the
size measured in real runs, and asks `screening.kappa.estimate` for the verdict, κ by
the profile fit and by the dipole ratio, and the FE cross-check.  Replace the synthetic
arrays by your own `x_before`, `x_after` to analyse a simulation.
"""

import numpy as np

from screening.kappa import KappaOptions, estimate
from screening.theory import RadialSolution


def synthetic(kappa=0.023, n=80000, r_in=5.0, r_out=172.0, d0=1.25, seed=0):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    theta = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    d_r = RadialSolution(r_in, r_out, d0, kappa**2).displacement(r)
    d_r += (0.1 + 0.5 * np.exp(-(r - r_in) / 39)) * rng.standard_normal(n)
    d = d_r[:, None] * x / r[:, None] + 0.26 * rng.standard_normal((n, 2))
    return x, x + d


def main(kappa=0.023):
    x_before, x_after = synthetic(kappa)
    res = estimate(x_before, x_after, r_in=5.0, r_out=172.0, d0=1.25,
                   options=KappaOptions(bootstrap=50))
    print(f"verdict: {res['model']}")
    print(f"fit:      kappa = {res['fit']['kappa']:.5f} ± {res['fit']['kappa_err']:.1e}")
    print(f"dipole:   kappa = {res['dipole']['kappa']:.5f} ± {res['dipole']['kappa_err']:.1e}")
    print(f"combined: kappa = {res['kappa']:.5f} ± {res['kappa_err']:.1e}")
    print("chi2/dof:", {m: round(v, 2) for m, v in res["fit"]["chi2_dof"].items()})
    print("FE residual:", res["fe_residual"])
    return res["kappa"]


if __name__ == "__main__":
    main()
