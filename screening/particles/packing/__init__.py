"""Mechanically stable disk packings at a target pressure, made with LAMMPS.

The scene (docs/physics.md): N frictionless disks, half of radius 0.45 and half 0.65
(times a common scale ``s``), mass 1, inside a fixed circular wall of radius ``r_out``
around a fixed central disk of radius ``r_c``; Hertz contacts
(:mod:`screening.particles.contacts`).

``params``
    :class:`~screening.particles.packing.params.PackParams`, the disk sizes and the
    container defaults.
``initial``
    The random overlap-free start (random sequential addition).
``search``
    The pressure search: which radius scale to relax next (pure functions).
``driver``
    :func:`~screening.particles.packing.driver.pack`: make, resume or reuse a packing.
``files``
    The files of a packing folder and their readers.
"""
