"""The paper's scene in closed form: elastic (Eq. 1) against dipole-screened (Eq. 2).

r_in = 5, r_out = 172, d0 = 1.25 (a 25 % inflation of a radius-5 disk), κ = 0.023 as
measured in the paper at P = 0.394.  Prints the two radial profiles, where the screened
one turns negative, and checks the dipole estimator −∮∇(∇·d)·n dl / ∮d·n dl = κ².
Copy it to start a comparison with your own data.
"""

import numpy as np

from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution


def main(kappa=0.023, r_in=5.0, r_out=172.0, d0=1.25):
    elastic = RadialSolution(r_in, r_out, d0, 0.0)
    screened = RadialSolution(r_in, r_out, d0, kappa**2)
    r = np.linspace(r_in, r_out, 12)
    print(f"first resonance kappa_1 = {resonances(r_in, r_out, 1)[0]:.6f}")
    print(f"{'r':>8} {'Eq. 1':>12} {'Eq. 2':>12}")
    for ri, de, ds in zip(r, elastic.displacement(r), screened.displacement(r)):
        print(f"{ri:8.2f} {de:12.5f} {ds:12.5f}")
    fine = np.linspace(r_in, r_out, 2001)
    negative = fine[screened.displacement(fine) < 0]
    print(f"screened d_r < 0 for r in [{negative.min():.1f}, {negative.max():.1f}]")
    kappa2_dipole = -np.nanmedian(screened.dipole_ratio(fine[1:-1]))
    print(f"dipole estimator: kappa = {np.sqrt(kappa2_dipole):.6f}")
    return float(np.sqrt(kappa2_dipole))


if __name__ == "__main__":
    main()
