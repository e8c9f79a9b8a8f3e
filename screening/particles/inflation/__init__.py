"""Inflate the central disk of a packing and record the displacement field.

``protocols``
    The protocol names (:data:`~screening.particles.inflation.protocols.PROTOCOLS`) and
    what each one does; the one definition the CLI and the sweep import.
``params``
    :class:`~screening.particles.inflation.params.InflateParams` and the identity of
    an inflated state.
``run``
    The records an inflation passes between its steps: the packing it starts from,
    the checkpoint, the run's context.
``fire``
    ``staged-fire`` / ``step-fire``, and FIRE from any state (the cascade of force levels).
``damped``
    ``step-damped``: the research group's damped dynamics, checkpointed, handed over to FIRE.
``driver``
    :func:`~screening.particles.inflation.driver.inflate` and
    :func:`~screening.particles.inflation.driver.relax_state`.
``files``
    The result files and their readers (:func:`~screening.particles.inflation.files.displacement`).
"""
