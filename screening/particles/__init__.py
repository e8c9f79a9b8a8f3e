"""Particle runs with LAMMPS: frictionless Hertzian disks in a circular wall.

``container``
    :class:`~screening.particles.container.Container`: wall, central disk, stiffnesses.
``contacts``
    The independent numpy Hertz calculator (forces, pressure, contacts) and the
    contact summary record.
``lammps``
    Pure rendering of LAMMPS input, starting the runtime (and which process is MPI
    rank 0), and the package's plugin.
``engine``, ``boundary``
    One LAMMPS instance holding a configuration; its ``fix external`` callbacks.
``relax``
    Relaxing it to a force tolerance, judged in numpy.
``hessian``, ``newton``
    The sparse Hessian of the Hertz energy, and a Newton (Levenberg–Marquardt) finish
    from a near-balanced state at fixed radii (not yet used by ``pack``/``inflate``).
``tally``
    The cost of a run (force evaluations, iterations, wall time).
``packing``
    Packings at a target pressure (parameters, start, pressure search, driver, files).
``inflation``
    Central-disk inflation and the displacement field (protocols, parameters, FIRE,
    damped dynamics, driver, files).
"""
