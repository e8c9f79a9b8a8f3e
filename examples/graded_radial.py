"""A graded elastic medium: moduli that follow the local pressure, P(r)^(1/3).

After the inflation of the central disk the pressure falls off from it, and the
Hertzian moduli of a packing grow like P^(1/3).  With the elastic stress of the
annulus, P(r) ~ r^-2, that gives moduli ~ r^(-2/3): an *elastic* medium, stiff near
the hole and soft far from it, which therefore carries the displacement *further*
than Eq. 1 (1.55x Eq. 1 at r = 50 here).  A graded-elastic null model of this kind
cannot mimic the faster-than-elastic decay that kappa^2 < 0 fits describe; moduli
that grow outward would.

The radial model solves it (``solve`` picks it for a graded material) and is
compared with the exact power-law solution f = A r^p1 + B r^p2, where p solves
p^2 + alpha p + alpha nu - 1 = 0 (alpha = -2/3, nu = lam/(lam + 2 mu) = 1/3); the 2D
finite elements (P4 on the polar map) take the same material as a cross-check.
Prints both profiles, Eq. 1 beside them, the errors, and returns the radial
model's max relative error against the exact solution.

Run: ``python examples/graded_radial.py``.
"""

import math

import numpy as np

from screening.continuum.material import Material
from screening.scene.scene import Scene
from screening.scene.solve import solve
from screening.continuum.theory import RadialSolution

R_IN, R_OUT, D0 = 5.0, 172.0, 1.25
ALPHA, NU = -2.0 / 3.0, 1.0 / 3.0


def exact(r):
    """f = A x^p1 + B x^p2, x = r / r_in, with f(r_in) = d0 and f(r_out) = 0."""
    disc = math.sqrt(ALPHA**2 - 4 * (ALPHA * NU - 1))
    p1, p2 = (-ALPHA + disc) / 2, (-ALPHA - disc) / 2
    b = D0 / (1 - (R_OUT / R_IN) ** (p2 - p1))
    x = np.asarray(r) / R_IN
    return (D0 - b) * x**p1 + b * x**p2


def main():
    # lam = mu = (r / r_in)^alpha: lam / (lam + 2 mu) = 1/3
    grade = lambda r: (np.asarray(r) / R_IN) ** ALPHA  # noqa: E731
    scene = Scene(R_IN, R_OUT, D0, material=Material(lam=grade, mu=grade), tol=1e-6)
    radial = solve(scene)
    fe = solve(scene, model="fem2d")
    r = np.array([5.0, 10.0, 20.0, 50.0, 100.0, 150.0])
    eq1 = RadialSolution(R_IN, R_OUT, D0).displacement(r)
    print(f"radial model: N = {radial.dofs}, {radial.time_s['total'] * 1e3:.1f} ms, "
          f"estimate {radial.error_estimate:.1e}")
    print(f"fem2d {fe.info['element']}: {fe.dofs} dofs, {fe.time_s['total']:.2f} s, "
          f"L2 error against the radial model {fe.error_estimate:.1e}")
    print(f"{'r':>8} {'graded radial':>16} {'graded fem2d':>16} {'Eq. 1':>12}")
    for ri, a, b, c in zip(r, radial.profile(r), fe.profile(r), eq1):
        print(f"{ri:8.1f} {a:16.10f} {b:16.10f} {c:12.6f}")
    rr = np.geomspace(R_IN, R_OUT, 2001)
    err = float(np.max(np.abs(radial.profile(rr) - exact(rr))) / D0)
    print(f"radial model against the exact power-law solution: {err:.2e}")
    return err, fe


if __name__ == "__main__":
    main()
