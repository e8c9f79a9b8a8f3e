"""LAMMPS: input rendered by pure functions (``input``), the MPI runtime (``runtime``)
and the package's native plugin (``plugin``, its source ``screening_hertz.cpp``)."""
