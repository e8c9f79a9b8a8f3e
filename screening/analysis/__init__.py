"""Analysis of a displacement field.

``coarse``
    Angular profiles in radial bins, per-sector sums, the rigid rotation removed.
``cg_field``
    Coarse-grained fields on a finite-element mesh (kernel average, projection).
``kappa``
    The κ estimator (a subpackage).
"""
