"""How small a κ could your run have shown?  Inject a screened signal into real noise.

Takes the lowest-pressure shipped N = 45 000 inflation (made by this package's measured
sweep), fits it as measured, then adds A·(Eq. 2 − Eq. 1) r̂ with the run's own Eq. 1
amplitude A (`screening.inject_screened`) for a few κ, and prints what
`screening.estimate_kappa` recovers.  The particle noise stays the run's own, so this
is the detection threshold of the estimator in this system.  Replace the shipped file
by your own run (`screening.read` takes an .npz, an inflation folder or a LAMMPS dump).
"""

from screening import KappaOptions, estimate_kappa, inject_screened, read
from screening.pipelines.demo import shipped_large_runs


def main(kappas=(0.015, 0.023)):
    data = read(shipped_large_runs()[-1])
    scene = dict(r_in=data.r_in, r_out=data.r_out, centre=data.centre, mask=data.mask,
                 options=KappaOptions(fe_check=False))
    base = estimate_kappa(data.positions, data.displacements, **scene)
    amplitude = base.fit.amplitude["elastic"]
    print(f"{data.source}: as measured {base.model}, kappa2 fit {base.fit.kappa2:.2e} ± "
          f"{base.fit.kappa2_err:.1e}")
    recovered = {}
    x_before = data.positions
    for kappa in kappas:
        x_after = inject_screened(x_before, x_before + data.displacements, data.r_in,
                                  data.r_out, amplitude, kappa**2, centre=data.centre)
        res = estimate_kappa(x_before, x_after - x_before, **scene)
        recovered[kappa] = res
        print(f"injected kappa = {kappa:g} (kappa2 {kappa**2:.2e}): {res.model}, "
              f"kappa2 fit {res.fit.kappa2:.2e} ± {res.fit.kappa2_err:.1e}, "
              f"dipole {res.dipole.kappa2:.2e} ± {res.dipole.kappa2_err:.1e}")
    return recovered


if __name__ == "__main__":
    main()
