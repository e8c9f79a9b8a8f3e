"""Estimate κ from your own arrays: a synthetic inflation with known κ.

Builds 80 000 random disk positions in the paper's annulus (r_in = 5, r_out = 172) in a
box with its corner at the origin (the centre is fitted), displaces them by the
screened solution (Eq. 2, κ = 0.023) plus non-affine noise of the size measured in real
runs, and asks `screening.estimate_kappa` for the verdict, κ by the profile fit and by
the dipole ratio, and their combination.  Replace `positions` and `displacements` by
your own (N, 2) arrays to analyse a simulation.
"""

import numpy as np

from screening import KappaOptions, RadialSolution, estimate_kappa
from screening.analysis.kappa.synthetic import NOISE_THETA, noise_std


def synthetic(kappa=0.023, n=80000, r_in=5.0, r_out=172.0, d0=1.25, seed=0):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    theta = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    d_r = RadialSolution(r_in, r_out, d0, kappa**2).displacement(r)
    d_r += noise_std(r, r_in) * rng.standard_normal(n)
    d = d_r[:, None] * x / r[:, None] + NOISE_THETA * rng.standard_normal((n, 2))
    return x + r_out, d  # box corner at the origin, centre at (r_out, r_out)


def main(kappa=0.023):
    positions, displacements = synthetic(kappa)
    res = estimate_kappa(positions, displacements, r_in=5.0, r_out=172.0,
                         options=KappaOptions(fe_check=False))
    fit, dip = res.fit, res.dipole
    print(f"verdict: {res.model} (p = {res.p_value:.3g}, chi2 p of the model "
          f"{res.goodness_p:.2g})")
    print(f"centre fitted at ({res.scene.centre[0]:.3f}, {res.scene.centre[1]:.3f})")
    print(f"fit:      kappa = {fit.kappa:.5f} ± {fit.kappa_err:.1e}")
    print(f"dipole:   kappa = {dip.kappa:.5f} ± {dip.kappa_err:.1e}")
    print(f"combined: kappa = {res.kappa:.5f} ± {res.kappa_err:.1e}")
    print("chi2/dof:", {m: round(v, 2) for m, v in fit.chi2_dof.items()})
    return res


if __name__ == "__main__":
    main()
