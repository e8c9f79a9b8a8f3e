"""50-digit mpmath references for the closed forms (independent of screening.continuum.theory)."""

import mpmath as mp
import numpy as np

DPS = 50


def _basis(r_in, r_out, k2):
    """F(x) and (1/x) d(x F)/dx for the signed κ², at 50 digits."""
    r_out = mp.mpf(r_out)
    if k2 > 0:
        k = mp.sqrt(k2)

        def F(x):
            return mp.bessely(1, k * x) * mp.besselj(1, k * r_out) - mp.besselj(1, k * x) * mp.bessely(1, k * r_out)

        def G(x):
            return k * (mp.bessely(0, k * x) * mp.besselj(1, k * r_out) - mp.besselj(0, k * x) * mp.bessely(1, k * r_out))
    elif k2 < 0:
        q = mp.sqrt(-k2)

        def F(x):
            return mp.besselk(1, q * x) * mp.besseli(1, q * r_out) - mp.besseli(1, q * x) * mp.besselk(1, q * r_out)

        def G(x):
            return -q * (mp.besselk(0, q * x) * mp.besseli(1, q * r_out) + mp.besseli(0, q * x) * mp.besselk(1, q * r_out))
    else:
        def F(x):
            return (r_out**2 - x**2) / x

        def G(x):
            return mp.mpf(-2)
    return F, G


def profile(r, r_in, r_out, d0, kappa2):
    """(d(r), div d(r)) as float arrays from 50-digit arithmetic on the exact float inputs."""
    with mp.workdps(DPS):
        r_in_m, d0_m, k2 = mp.mpf(r_in), mp.mpf(d0), mp.mpf(kappa2)
        F, G = _basis(r_in_m, r_out, k2)
        D = F(r_in_m)
        d = [d0_m * F(mp.mpf(x)) / D for x in np.atleast_1d(r)]
        g = [d0_m * G(mp.mpf(x)) / D for x in np.atleast_1d(r)]
        return np.array([float(v) for v in d]), np.array([float(v) for v in g])


def determinant(kappa, r_in, r_out):
    k, a, b = mp.mpf(kappa), mp.mpf(r_in), mp.mpf(r_out)
    return mp.bessely(1, k * a) * mp.besselj(1, k * b) - mp.besselj(1, k * a) * mp.bessely(1, k * b)


def resonance(guess, r_in, r_out):
    """A resonance refined from ``guess`` by mpmath's root finder at 50 digits."""
    with mp.workdps(DPS):
        return mp.findroot(lambda k: determinant(k, r_in, r_out), mp.mpf(guess))
