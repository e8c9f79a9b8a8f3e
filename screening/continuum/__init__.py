"""The continuum: closed-form radial solutions, materials, and the 1D radial model.

``theory``
    Eq. 1 (elastic), Eq. 2 (Bessel), κ² < 0 and κ → 0; divergence, dipole and
    displacement line integrals (:class:`RadialSolution`).
``eigenstrain``
    The classical annulus answering a radial eigenstrain (a distributed source).
``resonances``
    Resonances of the annulus: the determinant, its zeros, the amplification of
    rounding errors near one.
``material``
    Isotropic screened materials, homogeneous or graded in r.
``radial``
    The 1D radial ODE of an axisymmetric scene (Chebyshev collocation, adaptive in N).
``radial_field``
    Its solution record, :class:`RadialField`.
``chebyshev``
    Chebyshev–Lobatto points, differentiation matrix, barycentric interpolation.
``graded_operator``
    The flux-form collocation operator of a graded material.
"""
