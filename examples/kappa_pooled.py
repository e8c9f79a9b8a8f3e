"""Several samples of one scene, one verdict: `estimate_kappa(Samples(...))`.

Four synthetic inflations of the same scene (N = 20 000 random disks each, r_in = 5,
r_out = 86; κ r_out = 2, i.e. κ = 0.0233, the screened Eq. 2 field plus non-affine
noise of the size measured in real runs) are analysed one by one and together.  The
pooled κ² has about half a single sample's within-sample error; its reported error is
the samples' own spread (a t-interval with n − 1 = 3 degrees of freedom), and so is the
pooled verdict's test: with only three samples a t with 2 degrees of freedom needs
|t| > 9.9 at α = 0.01, so take four or more where the verdict matters.  Cochran's Q
says whether the samples agree; with a fifth sample whose κ² is shifted, they do not,
and the between-sample spread enters the pooled error.  With your own runs, build one `Sample`
per run (positions, displacements, optional mask and centre), or from the shell:
`screening kappa --pool run1.npz run2.npz run3.npz`.
"""

import numpy as np

from screening import KappaOptions, RadialSolution, estimate_kappa
from screening.analysis.kappa import Sample, Samples
from screening.analysis.kappa.synthetic import NOISE_THETA, noise_std

R_IN, R_OUT = 5.0, 86.0


def sample(kappa2, seed, n=20000, d0=1.25):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(R_IN**2, R_OUT**2, n))
    theta = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    d_r = RadialSolution(R_IN, R_OUT, d0, kappa2).displacement(r)
    d_r += noise_std(r, R_IN) * rng.standard_normal(n)
    d = d_r[:, None] * x / r[:, None] + NOISE_THETA * rng.standard_normal((n, 2))
    return Sample(x, d, label=f"seed {seed}")


def show(res):
    print(f"pooled: {res.model} (p = {res.p_value:.3g}), kappa^2 = {res.kappa2:.3g} ± "
          f"{res.kappa2_err:.2g} (within-sample {res.kappa2_err_within:.2g})")
    het = res.heterogeneity
    print(f"  samples {'DISAGREE' if res.heterogeneous else 'agree'}: Q = {het.q:.3g} on "
          f"{het.dof} dof, p = {het.p_heterogeneity:.2g}, tau = {np.sqrt(het.tau2):.2g}")
    for s in res.samples:
        print(f"  {s.label}: {s.model}, kappa^2 = {s.kappa2:.3g} ± {s.kappa2_err:.2g}")


def main():
    k2 = (2.0 / R_OUT) ** 2
    opts = KappaOptions(fe_check=False, resolution=False)
    agree = estimate_kappa(Samples([sample(k2, s) for s in (1, 2, 3, 4)]), r_in=R_IN,
                           r_out=R_OUT, options=opts)
    print(f"true kappa^2 = {k2:.3g}")
    show(agree)
    shifted = Samples([sample(k2, s) for s in (1, 2, 3, 4)] + [sample(k2 + 6e-4, 5)])
    disagree = estimate_kappa(shifted, r_in=R_IN, r_out=R_OUT, options=opts)
    show(disagree)
    return agree, disagree


if __name__ == "__main__":
    main()
