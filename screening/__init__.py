"""screening — elastic or dipole-screened response of 2D athermal granular solids.

Modules, one per concept of ``physics.md``:

``theory``
    Closed-form radial solutions (Eq. 1 elastic, Eq. 2 Bessel, κ² < 0, κ → 0),
    divergence, dipole line integrals and resonances.
"""

__version__ = "0.1.0"
