"""Start LAMMPS from Python without any environment set-up by the user.

The PyPI ``lammps`` wheel links against ``libmpi.so.12``, which ships in the
``mpich`` wheel but is not on the loader path.  Loading it globally (``RTLD_GLOBAL``)
before ``import lammps`` makes the symbol resolution succeed; setting
``LD_LIBRARY_PATH`` from inside the running process would not (the loader reads it
once at start-up).
"""

from __future__ import annotations

import ctypes
import functools
import os
import sys
from importlib import metadata
from pathlib import Path

from screening.errors import ParameterError

__all__ = ["is_root", "in_pool_worker", "lammps_module", "mpich_file", "mpiexec", "new_lammps"]


def in_pool_worker() -> bool:
    """Whether this process is a worker of an :mod:`mpi4py.futures` pool.

    Such a worker runs whole tasks on its own: its LAMMPS runs on ``MPI.COMM_SELF``
    (on ``MPI_COMM_WORLD`` a one-rank LAMMPS in a many-rank world waits for the other
    ranks forever) and it is the root of its own run.  A pool worker has imported
    :mod:`mpi4py.futures`; it is a rank other than 0 of a shared pool (``mpiexec -n K
    python -m mpi4py.futures``) or a spawned process (it has a parent communicator).
    """
    if "mpi4py.futures" not in sys.modules:
        return False
    from mpi4py import MPI

    if not MPI.Is_initialized() or MPI.Is_finalized():
        return False
    return MPI.COMM_WORLD.Get_rank() != 0 or MPI.Comm.Get_parent() != MPI.COMM_NULL


def is_root() -> bool:
    """Whether this process is MPI rank 0 (or serial): the one that reports and writes.

    Under ``mpiexec`` every rank runs the same code on identical gathered data.  The
    launcher of the mpich wheel (the MPI library LAMMPS is linked against, see
    :func:`mpiexec`) gives each process its rank in ``PMI_RANK`` — the rank LAMMPS's
    ``MPI_COMM_WORLD`` reports; a serial run has none.  A worker of an
    :mod:`mpi4py.futures` pool is the root of its own one-rank run
    (:func:`in_pool_worker`).  Read on every call (not cached): the environment is
    the process's.
    """
    return os.environ.get("PMI_RANK", "0") == "0" or in_pool_worker()


def mpich_file(name: str, parent: str | None = None) -> Path | None:
    """A file of the installed ``mpich`` wheel by name (and parent folder name), or
    ``None``."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return None
    for f in files:
        p = Path(str(f))
        if p.name == name and (parent is None or p.parent.name == parent):
            return Path(f.locate()).resolve()
    return None


@functools.lru_cache(maxsize=None)
def _load_libmpi() -> str | None:
    lib = mpich_file("libmpi.so.12")
    if lib is None:
        return None
    ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    return str(lib)


def mpiexec() -> str:
    """Path of the ``mpiexec`` that matches the MPI library LAMMPS was loaded with."""
    exe = mpich_file("mpiexec", "bin")
    if exe is None:
        raise ParameterError("mpich", "the mpich wheel (pip install mpich) provides mpiexec; not found")
    return str(exe)


def lammps_module():
    """The ``lammps`` Python module, importable once ``libmpi.so.12`` is loaded.

    Idle OpenMP threads sleep instead of spinning (``OMP_WAIT_POLICY=passive`` unless
    set already; the wheel's OpenMP runtime reads it once, when LAMMPS loads): with
    ``omp_threads = 2`` on a loaded 2-core machine spinning threads made a force
    evaluation 8-40x slower, sleeping ones ~5 % faster than one thread
    (``benchmarks/results/particles_precondition.md``).  With one thread (the
    default) no thread is started and the setting changes nothing.
    """
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")
    _load_libmpi()
    import lammps

    return lammps


def new_lammps(log: str | os.PathLike | None = None, screen: bool = False, omp_threads: int = 1):
    """A fresh :class:`lammps.lammps` instance, quiet by default.

    Parameters
    ----------
    log : path, optional
        LAMMPS log file; ``None`` disables it.
    screen : bool
        Echo LAMMPS output on the terminal (off: LAMMPS would otherwise write to
        stdout, which must stay clean for ``--json``).
    omp_threads : int
        OpenMP threads for the OPENMP package styles (``-sf omp``); 1 disables it.
    """
    lm = lammps_module()
    args = ["-nocite", "-log", str(log) if log else "none"]
    if not screen:
        args += ["-screen", "none"]
    if omp_threads > 1:
        args += ["-pk", "omp", str(int(omp_threads)), "-sf", "omp"]
    if in_pool_worker():
        from mpi4py import MPI

        return lm.lammps(cmdargs=args, comm=MPI.COMM_SELF)
    return lm.lammps(cmdargs=args)
