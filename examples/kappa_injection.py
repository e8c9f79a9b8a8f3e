"""How small a κ could your run have shown?  Inject a screened signal into real noise.

Takes the lowest-pressure shipped N = 45 000 inflation (made by this package's measured
sweep), fits it as measured, then adds A·(Eq. 2 − Eq. 1) r̂ with the run's own Eq. 1
amplitude A (`screening.kappa.inject_screened`) for a few κ, and prints what `estimate`
recovers.
The particle noise stays the run's own, so this is the detection threshold of the
estimator in this system.  Replace the shipped arrays by your own `x_before`, `x_after`
(and `r_in`, `r_out`, `d0`) to test your simulation.
"""

from screening.demo import load_shipped_run, shipped_large_runs
from screening.kappa import KappaOptions, estimate, inject_screened


def main(kappas=(0.015, 0.023)):
    data, sc = load_shipped_run(shipped_large_runs()[-1])
    scene = {k: data[k] for k in ("r_in", "r_out", "d0")}
    options = KappaOptions(bootstrap=100, fe_check=False)
    base = estimate(data["x_before"], data["x_after"], **scene, options=options)
    amplitude = base["fit"]["amplitude"]["elastic"]
    print(f"N = {int(sc['n'])}, P = {sc['pressure_target']:g}: as measured "
          f"{base['model']}, kappa2 fit {base['fit']['kappa2']:.2e} ± "
          f"{base['fit']['kappa2_err']:.1e}")
    recovered = {}
    for kappa in kappas:
        x_after = inject_screened(data["x_before"], data["x_after"], data["r_in"],
                                  data["r_out"], amplitude, kappa**2)
        res = estimate(data["x_before"], x_after, **scene, options=options)
        recovered[kappa] = res
        print(f"injected kappa = {kappa:g} (kappa2 {kappa**2:.2e}): {res['model']}, "
              f"kappa2 fit {res['fit']['kappa2']:.2e} ± {res['fit']['kappa2_err']:.1e}, "
              f"dipole {res['dipole']['kappa2']:.2e} ± {res['dipole']['kappa2_err']:.1e}")
    return recovered


if __name__ == "__main__":
    main()
