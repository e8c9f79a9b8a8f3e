"""The continuum: closed-form radial solutions, materials, and the 1D radial model.

``theory``
    Eq. 1 (elastic), Eq. 2 (Bessel), κ² < 0 and κ → 0; divergence, dipole and
    displacement line integrals; resonances of the annulus.
``material``
    Isotropic screened materials, homogeneous or graded in r.
``radial``
    The 1D radial ODE of an axisymmetric scene (Chebyshev collocation).
"""
