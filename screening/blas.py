"""One BLAS thread for the package's many small dense products and solves.

The matrices of the radial collocation, the per-cell Q_p assembly and the κ fits are
too small to share between threads; with another job on the cores a multithreaded
OpenBLAS was measured 5-25× slower on them (spinning threads), one thread 1-2× faster
either way.  :func:`one_blas_thread` calls numpy's own OpenBLAS directly where it can:
threadpoolctl, the fallback for other BLAS builds, scans every loaded library
(0.15-0.5 s once per process), which a fresh ``screening solve`` cannot afford.
"""

from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import numpy as np

__all__ = ["one_blas_thread"]


@functools.cache
def _numpy_openblas():
    """(set, get) thread-count functions of the OpenBLAS that numpy's matmul uses
    (the scipy-openblas wheel library in ``numpy.libs``), or None."""
    try:
        import ctypes

        libs = Path(np.__file__).resolve().parent.parent / "numpy.libs"
        for lib in sorted(libs.glob("libscipy_openblas*.so*")):
            dll = ctypes.CDLL(str(lib))
            for suffix in ("64_", "_64_", ""):
                s = getattr(dll, f"scipy_openblas_set_num_threads{suffix}", None)
                g = getattr(dll, f"scipy_openblas_get_num_threads{suffix}", None)
                if s is not None and g is not None:
                    s.argtypes, g.restype = [ctypes.c_int], ctypes.c_int
                    return s, g
    except OSError:  # pragma: no cover - unusual numpy build
        pass
    return None


@functools.cache
def _threadpool_controller():
    """threadpoolctl's controller (None without threadpoolctl), made once LAPACK is loaded."""
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - optional speed-up
        return None
    np.linalg.solve(np.eye(2), np.ones(2))  # make sure LAPACK is loaded and seen
    return ThreadpoolController()


@contextlib.contextmanager
def one_blas_thread():
    """Context in which BLAS runs on one thread; the previous count is restored after."""
    fns = _numpy_openblas()
    if fns is None:  # pragma: no cover - other BLAS: threadpoolctl
        controller = _threadpool_controller()
        with controller.limit(limits=1, user_api="blas") if controller else contextlib.nullcontext():
            yield
        return
    set_, get = fns
    before = get()
    set_(1)
    try:
        yield
    finally:
        set_(before)
