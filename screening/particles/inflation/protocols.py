"""The inflation protocols: how the inflated state is reached.

The inflation: the central disk radius goes from ``r_c`` to ``r_c (1 + by)`` (the paper:
``by = 0.25``); the wall stays fixed.  The displacement of disk ``i`` is
``d_i = x_i(after) − x_i(before)`` and the boundary condition of docs/physics.md is
``d0 = by · r_c`` at ``r = r_c``.

How the inflated state is reached — the *protocol* (:data:`PROTOCOLS`) — is a choice
that a frictionless packing near jamming need not be indifferent to, so every result
file records it with all its parameters:

``staged-fire`` (default)
    ``stages`` equal radius steps (default 5), each relaxed by FIRE (the packing's
    method) to the force tolerance.
``step-fire``
    One step, relaxed by FIRE.
``step-damped``
    One step (the research group's ``set atom … diameter``), then their underdamped
    dynamics: Newtonian motion with ``fix viscous 0.9`` and normal contact damping
    ``γ_n = 500`` (method ``damped`` of :mod:`screening.particles.lammps.input`, time step
    ``dt``).  It ends at rest with max |contact force| < ``force_tol``; with
    ``handover > 0`` the dynamics hands over to FIRE once the avalanche is over
    (max |contact force| and √(kinetic energy per disk) below ``handover · P d̄``, P the
    smaller of the packing's and the current pressure), a
    finish shown to end where the all-damped run ends (docs/particles.md).  The damped
    run checkpoints positions, velocities and LAMMPS's atom order every block, and a
    resumed run continues it bit for bit (serial runs).

``kn_wall`` other than the packing's: the packing is first re-relaxed (FIRE) with the
new wall, and that state is the reference ``x_before``.

A frictionless packing in a circular frictionless wall has a rigid-rotation zero mode
(docs/physics.md).  ``x_after`` is stored as relaxed, unmodified; the best-fit rigid
rotation angle is reported (``rigid_rotation``) so that analyses can remove it.

An inflation at low pressure takes up to hours: every relaxed stage (and every block
of damped dynamics) is saved to ``inflation_state.npz`` (atomically), and calling
:func:`screening.particles.inflation.driver.inflate` again resumes from the last saved
state.

This module holds only the names (no imports): the CLI and the sweep import them.
"""

__all__ = ["DEFAULT_PROTOCOL", "PROTOCOLS", "STAGED_FIRE", "STEP_DAMPED", "STEP_FIRE"]

STAGED_FIRE, STEP_FIRE, STEP_DAMPED = "staged-fire", "step-fire", "step-damped"
PROTOCOLS = (STAGED_FIRE, STEP_FIRE, STEP_DAMPED)
DEFAULT_PROTOCOL = STAGED_FIRE
