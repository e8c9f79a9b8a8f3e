"""Cross-check the dipole-screened closed form with the 2D finite-element solver.

The paper's anomalous scene: a disk of radius 5 inflated by d0 = 1.25 inside a wall
of radius 172, with kappa = 0.023 (just above the first resonance 0.02233).  The
scene is solved twice: by the closed form (which ``solve`` picks by itself) and by
forced 2D finite elements (P4 on the polar map); the script prints both angular-average profiles and
the FE error against Eq. 2, and returns that relative L2 error.

Run: ``python examples/fem_annulus.py``.
"""

import numpy as np

from screening.fem import loads as fem
from screening.scene.scene import Scene
from screening.scene.solve import solve


def main():
    scene = Scene(r_in=5.0, r_out=172.0, d0=1.25, kappa2=0.023**2, tol=1e-6)
    radial = solve(scene)  # axisymmetric and homogeneous: the closed form
    fe = solve(scene, model="fem2d")  # forced 2D cross-check
    r = np.array([5.0, 10.0, 20.0, 50.0, 100.0, 150.0])
    # first calls: the times include one-off start-up (LAPACK/MKL loading)
    print(f"{radial.model}: {radial.time_s['total'] * 1e3:.2f} ms, "
          f"estimate {radial.error_estimate:.1e}")
    print(f"fem2d {fe.info['element']}: {fe.dofs} dofs, mesh+assembly+solve "
          f"{fe.time_s['mesh'] + fe.time_s['assemble'] + fe.time_s['solve']:.3f} s")
    print(f"{'r':>8} {'d_r closed':>16} {'d_r fem2d':>16}")
    for ri, a, b in zip(r, radial.profile(r), fe.profile(r)):
        print(f"{ri:8.1f} {a:16.10f} {b:16.10f}")
    exact = fem.axisymmetric_field(scene.closed_form())[0]
    err = fe.field.errors(exact)["l2_rel"]
    print(f"relative L2 error of the FE field against Eq. 2: {err:.2e}")
    # the paper's second estimator; away from the sign change of d_r (r ~ 19), where
    # both fluxes vanish and their ratio is ill-conditioned
    rr = [50.0, 100.0]
    ratio = fe.field.dipole_flux(rr) / fe.field.displacement_flux(rr)
    print(f"dipole ratio on r = 50, 100 (should be -kappa^2 = {-scene.kappa2:.4e}): "
          f"{ratio[0]:.4e}, {ratio[1]:.4e}")
    return err


if __name__ == "__main__":
    main()
