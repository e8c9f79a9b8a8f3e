"""Analysis of a displacement field: coarse-graining (``coarse``) and κ (``kappa``)."""
