"""Scenes (a frozen record of what to solve) and the model-choosing ``solve``.

``scene``
    :class:`Scene` and :class:`Result`, the frozen records.
``solve``
    :func:`solve`: picks the model, runs it (dispatch only).
``axisymmetric``
    The closed-form and radial models of an axisymmetric scene.
``fem2d``
    The fem2d model: plan, refine, wrap.
``planning``
    A priori meshes and orders of the polar-Q and triangle-P families, and the one
    refinement loop they share.
``estimate``
    Error checks of a fem2d field (reference or Richardson).
``calibration``
    The calibrated polar error/cost model, read from ``screening/data/polar_model.json``.
"""
