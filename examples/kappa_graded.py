"""Graded elasticity or a soft core instead of screening?  The elastic null models.

A profile that decays faster than Eq. 1 (κ² < 0 preferred) need not be dipole
screening: an *elastic* medium whose moduli vary with r does that too.  The estimator
fits, beside Eq. 1 and Eq. 2, a graded medium with moduli ∝ (r/r_in)^-α, one with moduli
∝ P(r)^(1/3) where the run has its contact forces, and a two-zone medium (a core
r_in < r < r_p with its own modulus), each tested against Eq. 1 on the same sector
bootstrap (docs/kappa.md, "Elastic null models").

This example (1) prints those fits for the shipped low-pressure N = 45 000 run, then
(2) injects a known soft core (r_p = 40, core moduli 0.3 × the outer ones) into the
shipped high-pressure run, keeping its own non-affine noise, and prints what is
recovered.  With the soft core κ² < 0 fits far better than Eq. 1 (χ²/dof 21 against
55; the verdict's p is 0.017 in this correlated noise, so at α = 0.01 the verdict stays
"elastic", the dipole rule says "localised", p = 0.009), yet the two-zone model fits
better still (χ²/dof 1.5) and finds r_p = 41.7 ± 3.4: a κ² < 0 preference alone does
not tell screening from a soft elastic core.  (A core
r_p = 20 of the same ratio is not detected in this noise: p = 0.39 against Eq. 1.)
It returns the recovered two-zone block.

Run: ``python examples/kappa_graded.py``.
"""

import numpy as np

from screening import KappaOptions, estimate_kappa, read
from screening.pipelines.demo import shipped_large_runs
from screening.analysis.kappa.graded import two_zone_shape
from screening.continuum.theory import RadialSolution

R_P, RATIO = 40.0, 0.3
# the scans of the verdict are not needed here
OPTIONS = KappaOptions(fe_check=False, exclude_layers=(0.0,), node_offsets=())


def show(name, res):
    g = res.graded.fits
    pw, tz = g["graded_power"], g["two_zone"]
    chi = res.fit.chi2_dof
    print(f"{name}: verdict {res.model}; chi2/dof Eq. 1 {chi['elastic']:.3g}, "
          f"kappa^2 < 0 {chi['localised']:.3g}, graded power {pw.chi2_dof:.3g} "
          f"(alpha = {pw.alpha:.3g} ± {pw.alpha_err:.2g}, p vs Eq. 1 {pw.p_value:.2g}), "
          f"two-zone {tz.chi2_dof:.3g} (r_p = {tz.r_p:.3g} ± {tz.r_p_err:.2g}, "
          f"ratio {tz.ratio:.2g}, p vs Eq. 1 {tz.p_value:.2g})")


def with_core(data, amplitude, r_p=R_P, ratio=RATIO):
    """Displacements with Eq. 1 (amplitude at r_in) replaced by the two-zone field."""
    x = data.positions - np.asarray(data.centre)
    r = np.hypot(x[:, 0], x[:, 1])
    inside = (r >= data.r_in) & (r <= data.r_out)
    du = np.zeros(len(r))
    du[inside] = amplitude * (two_zone_shape(r_p, ratio, data.r_in, data.r_out, r[inside])
                              - RadialSolution(data.r_in, data.r_out, 1.0).displacement(
                                  r[inside]))
    return data.displacements + du[:, None] * x / np.where(r > 0, r, 1.0)[:, None]


def main(measured=True):
    """``measured``: also print the fits of the shipped low-pressure run as measured."""
    high, low = (read(p) for p in shipped_large_runs()[:2])
    if measured:
        show(f"P = 0.1 as measured ({low.source.split('/')[-1]})",
             estimate_kappa(low.positions, low.displacements, r_in=low.r_in,
                            r_out=low.r_out, centre=low.centre, mask=low.mask,
                            options=OPTIONS, pressure=low.pressure))
    # the shipped runs hold no radii, so no P(r): graded_pressure is not fitted
    kw = dict(r_in=high.r_in, r_out=high.r_out, centre=high.centre, mask=high.mask,
              options=OPTIONS, pressure=high.pressure)
    base = estimate_kappa(high.positions, high.displacements, **kw)
    show("P = 50 as measured", base)
    res = estimate_kappa(high.positions, with_core(high, base.fit.amplitude["elastic"]),
                         **kw)
    show(f"P = 50 with a core r_p = {R_P:g}, ratio {RATIO:g} injected", res)
    return res.graded.fits["two_zone"]


if __name__ == "__main__":
    main()
