"""Synthetic inflation data: the exact field of Eq. 2 at random disk positions plus
non-affine noise of the size measured in real runs (docs/physics.md, field notes:
per-disk std of d_r ~0.6 next to the inflated disk falling to ~0.1 at the wall,
azimuthal std ~0.26; :mod:`screening.analysis.kappa.synthetic`), and a small rigid rotation (the
zero mode of the frictionless packing)."""

import numpy as np

from screening.analysis.kappa.synthetic import NOISE_THETA, noise_std
from screening.continuum.theory import RadialSolution

SCENE = dict(r_in=5.0, r_out=172.0, d0=1.25)


def inflation(kappa2, n=80000, r_in=5.0, r_out=172.0, d0=1.25, seed=0, noise=1.0,
              rotation=1e-4):
    """(x_before, x_after): uniform positions in the annulus, Eq. 2 displacement + noise."""
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    th = rng.uniform(-np.pi, np.pi, n)
    x = np.column_stack([r * np.cos(th), r * np.sin(th)])
    d_r = RadialSolution(r_in, r_out, d0, kappa2).displacement(r)
    d_r = d_r + noise * noise_std(r, r_in) * rng.standard_normal(n)
    d_t = noise * NOISE_THETA * rng.standard_normal(n)
    d = np.column_stack([d_r * np.cos(th) - d_t * np.sin(th), d_r * np.sin(th) + d_t * np.cos(th)])
    after = x + d
    c, s = np.cos(rotation), np.sin(rotation)
    return x, np.column_stack([c * after[:, 0] - s * after[:, 1], s * after[:, 0] + c * after[:, 1]])
