"""Particle runs with LAMMPS: frictionless Hertzian disks in a circular wall.

``contacts``
    The independent numpy Hertz calculator (forces, pressure, contacts).
``lammps``
    Pure rendering of LAMMPS input, starting the runtime, and the package's plugin.
``engine``
    One LAMMPS instance holding a configuration, relaxed on request.
``packing``, ``pressure_search``
    Packings at a target pressure.
``inflation``
    Central-disk inflation and the displacement field.
"""
